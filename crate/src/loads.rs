//! Joint contact forces (method.md §9) and the report's sign conventions (§2).
//!
//! C_j = R_j - Σ_i f_i e_ij in the lab (R_j the net joint force on the distal segment, e_ij
//! the unit pull of muscle i across joint j on the distal side, times the force it carries per
//! newton: r(θ) for the quadriceps at the knee with the tendon mechanism), then expressed in the distal
//! segment's frame and divided by body weight: DP = y (compression negative), AP = x (anterior
//! positive), ML = medial positive (+z for the left limb, -z for the right). The contact force is
//! taken to act at the joint centre.

use crate::anatomy::Side;
use crate::geom::{Pose, Vec3};
use crate::model::paths::MuscleLines;

/// A joint contact force in the distal segment's frame, ×BW.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize)]
pub struct ContactForce {
    /// Anterior (+) / posterior (-) component, ×BW.
    pub ap: f64,
    /// Distal-proximal component, compression negative, ×BW.
    pub dp: f64,
    /// Medial (+) / lateral (-) component, ×BW.
    pub ml: f64,
}

impl ContactForce {
    /// Not computed (a skipped frame).
    pub const NAN: ContactForce = ContactForce { ap: f64::NAN, dp: f64::NAN, ml: f64::NAN };
    /// Magnitude, ×BW.
    pub fn total(&self) -> f64 {
        (self.ap * self.ap + self.dp * self.dp + self.ml * self.ml).sqrt()
    }
    /// From a lab-frame force on the distal segment, N.
    pub fn from_lab(c_lab: &Vec3, distal: &Pose, side: Side, body_weight_n: f64) -> ContactForce {
        let l = distal.vector_to_local(c_lab) / body_weight_n;
        ContactForce { ap: l.x, dp: l.y, ml: -side.sign() * l.z }
    }
}

/// The contact force at joint `j` (0 hip, 1 knee, 2 ankle) in the lab frame, N.
pub fn contact_force_lab(net_force: &Vec3, joint: usize, forces_n: &[f64], lines: &[MuscleLines]) -> Vec3 {
    let mut c = *net_force;
    for (f, l) in forces_n.iter().zip(lines) {
        if let Some(line) = &l.joints[joint] {
            c -= line.direction * (line.gain * *f);
        }
    }
    c
}

/// The femur's push on the patella (lab, N): the sum over the muscles over the patella of
/// their force times [`MuscleLines::patellofemoral`] (method.md §7b; with the cylinder,
/// the force the wrapped tendons press on it).
pub fn patellofemoral_force_lab(forces_n: &[f64], lines: &[MuscleLines]) -> Vec3 {
    forces_n.iter().zip(lines).map(|(f, l)| l.patellofemoral * *f).sum()
}
