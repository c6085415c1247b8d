//! Segment anatomical frames and joint centres from landmarks (method.md §4).
//!
//! The same rules build the child's frames (static-trial landmarks in the lab) and the
//! database's (its landmarks placed in its pelvis frame by the reference posture), which is what
//! makes scaling consistent. All frames are right-handed with X anterior, Y proximal (superior)
//! and Z to the subject's right, on both sides.

use crate::anatomy::{Landmark, LandmarkKind, Side};
use crate::error::{Error, Result};
use crate::geom::{Pose, Vec3, perpendicular_unit, unit};
use crate::settings::HipCentreMethod;

/// Landmark positions in one common frame (lab or database pelvis), with a label for messages
/// (`static trial static.txt`, `database gait2392-kneeload`).
pub struct LandmarkSet<'a> {
    /// Where the landmarks come from, for messages.
    pub label: &'a str,
    /// Lookup.
    pub get: &'a dyn Fn(Landmark) -> Option<Vec3>,
}

impl LandmarkSet<'_> {
    /// A landmark or an error naming it.
    pub fn need(&self, l: Landmark, purpose: &str) -> Result<Vec3> {
        (self.get)(l).ok_or_else(|| {
            Error::Data(format!("{}: landmark {l} ({}) is missing; it is needed for {purpose}", self.label, l.kind.description()))
        })
    }
    /// A landmark if present.
    pub fn get(&self, l: Landmark) -> Option<Vec3> {
        (self.get)(l)
    }
}

/// The pelvis frame and the measures the hip-centre regression uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pelvis {
    /// Origin mid-ASIS; Z = unit(RASIS - LASIS); X anterior in the plane of the ASIS and the
    /// mid-PSIS (or sacrum); Y = Z × X.
    pub frame: Pose,
    /// Inter-ASIS width PW, m.
    pub width_m: f64,
    /// Mid-ASIS to mid-PSIS (or sacrum) depth PD, m.
    pub depth_m: f64,
    /// Whether the sacrum stood in for the PSIS.
    pub used_sacrum: bool,
}

/// Build the pelvis frame.
pub fn pelvis(lm: &LandmarkSet) -> Result<Pelvis> {
    let lasis = lm.need(Landmark::new(LandmarkKind::ASIS, Side::Left), "the pelvis frame")?;
    let rasis = lm.need(Landmark::new(LandmarkKind::ASIS, Side::Right), "the pelvis frame")?;
    let (back, used_sacrum) =
        match (lm.get(Landmark::new(LandmarkKind::PSIS, Side::Left)), lm.get(Landmark::new(LandmarkKind::PSIS, Side::Right))) {
            (Some(l), Some(r)) => ((l + r) / 2.0, false),
            _ => (
                lm.get(Landmark::SACRUM).ok_or_else(|| {
                    Error::Data(format!("{}: the pelvis frame needs both PSIS (LPSIS, RPSIS) or the sacrum (SACRUM); none found", lm.label))
                })?,
                true,
            ),
        };
    let origin = (lasis + rasis) / 2.0;
    let z = unit(&(rasis - lasis)).ok_or_else(|| Error::Data(format!("{}: LASIS and RASIS coincide", lm.label)))?;
    let x = perpendicular_unit(&(origin - back), &z)
        .ok_or_else(|| Error::Data(format!("{}: the PSIS/sacrum lies on the inter-ASIS line; the pelvis frame is undefined", lm.label)))?;
    let y = z.cross(&x);
    Ok(Pelvis { frame: Pose::from_axes(origin, x, y, z), width_m: (rasis - lasis).norm(), depth_m: (origin - back).norm(), used_sacrum })
}

/// Harrington et al. 2007 hip joint centre, in the pelvis frame, m:
/// x = -0.24 PD - 9.9 mm, y = -0.30 PW - 10.9 mm, z = ±(0.33 PW + 7.3) mm (+ right).
pub fn harrington_hjc_local(p: &Pelvis, side: Side) -> Vec3 {
    let pw = p.width_m * 1000.0;
    let pd = p.depth_m * 1000.0;
    Vec3::new(-0.24 * pd - 9.9, -0.30 * pw - 10.9, side.sign() * (0.33 * pw + 7.3)) / 1000.0
}

/// The hip joint centre of one side, in the landmarks' frame. `scaled_database` is the
/// database's hip centre carried into this pelvis by its per-axis scale factors, in the pelvis
/// frame (m): the centre the `scaled_database` method uses.
pub fn hip_centre(lm: &LandmarkSet, pelvis: &Pelvis, side: Side, method: HipCentreMethod, scaled_database: &Vec3) -> Result<Vec3> {
    match method {
        HipCentreMethod::Harrington2007 => Ok(pelvis.frame.point_to_parent(&harrington_hjc_local(pelvis, side))),
        HipCentreMethod::Landmarks => {
            lm.need(Landmark::new(LandmarkKind::HJC, side), "the hip joint centre (settings.hip_centre = landmarks)")
        }
        HipCentreMethod::ScaledDatabase => Ok(pelvis.frame.point_to_parent(scaled_database)),
    }
}

/// One leg's frames, joint centres and joint axes, in the landmarks' frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// Thigh: origin HJC, Y = unit(HJC - KJC), Z ⟂ Y in the plane of HJC, LE, ME pointing right.
    pub thigh: Pose,
    /// Shank: origin KJC, Y = unit(KJC - AJC), Z ⟂ Y in the plane of KJC, LM, MM pointing right.
    pub shank: Pose,
    /// Foot: origin AJC, X = unit(mid(MT1, MT5H) - CALC), Z ⟂ X in the plane of CALC, MT1, MT5H
    /// pointing right, Y = Z × X.
    pub foot: Pose,
    /// Knee flexion axis: unit(LE - ME) oriented to +Z (the epicondylar axis).
    pub knee_axis: Vec3,
    /// Ankle flexion axis: the malleolar axis, oriented to +Z.
    pub ankle_axis: Vec3,
    /// Epicondylar width |LE - ME|, m.
    pub epicondylar_width_m: f64,
}

/// Build one leg's frames given its hip centre.
pub fn leg(lm: &LandmarkSet, side: Side, hjc: Vec3) -> Result<Leg> {
    use LandmarkKind::*;
    let g = |k: LandmarkKind, purpose: &str| lm.need(Landmark::new(k, side), purpose);
    let le = g(LE, "the thigh frame and knee centre")?;
    let me = g(ME, "the thigh frame and knee centre")?;
    let lmal = g(LM, "the shank frame and ankle centre")?;
    let mmal = g(MM, "the shank frame and ankle centre")?;
    let calc = g(CALC, "the foot frame")?;
    let mt1 = g(MT1, "the foot frame")?;
    let mt5h = g(MT5H, "the foot frame")?;
    let s = side.sign();
    let undefined =
        |what: &str| Error::Data(format!("{}: the {side} {what} frame is undefined (its landmarks are collinear or coincide)", lm.label));

    let kjc = (le + me) / 2.0;
    let ajc = (lmal + mmal) / 2.0;
    // "Pointing right": lateral is right for the right leg, medial is right for the left.
    let epi_right = (le - me) * s;
    let mal_right = (lmal - mmal) * s;
    let foot_right = (mt5h - mt1) * s;

    let ty = unit(&(hjc - kjc)).ok_or_else(|| undefined("thigh"))?;
    let tz = perpendicular_unit(&epi_right, &ty).ok_or_else(|| undefined("thigh"))?;
    let thigh = Pose::from_axes(hjc, ty.cross(&tz), ty, tz);

    let sy = unit(&(kjc - ajc)).ok_or_else(|| undefined("shank"))?;
    let sz = perpendicular_unit(&mal_right, &sy).ok_or_else(|| undefined("shank"))?;
    let shank = Pose::from_axes(kjc, sy.cross(&sz), sy, sz);

    let fx = unit(&((mt1 + mt5h) / 2.0 - calc)).ok_or_else(|| undefined("foot"))?;
    let fz = perpendicular_unit(&foot_right, &fx).ok_or_else(|| undefined("foot"))?;
    let foot = Pose::from_axes(ajc, fx, fz.cross(&fx), fz);

    Ok(Leg {
        thigh,
        shank,
        foot,
        knee_axis: unit(&epi_right).ok_or_else(|| undefined("thigh"))?,
        ankle_axis: unit(&mal_right).ok_or_else(|| undefined("shank"))?,
        epicondylar_width_m: (le - me).norm(),
    })
}

/// Joint angles of one leg in the clinical convention, degrees: the first rotation of a
/// Z-X-Y Cardan sequence of the distal frame relative to the proximal (flexion-extension about
/// the proximal segment's Z). Hip flexion positive, knee flexion positive, ankle dorsiflexion
/// positive. Used for conditional via points and reported.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointAngles {
    /// Hip flexion, deg.
    pub hip_flexion: f64,
    /// Knee flexion, deg.
    pub knee_flexion: f64,
    /// Ankle dorsiflexion, deg.
    pub ankle_dorsiflexion: f64,
}

impl JointAngles {
    /// The angle of a joint, deg.
    pub fn of(&self, j: crate::anatomy::JointKind) -> f64 {
        match j {
            crate::anatomy::JointKind::Hip => self.hip_flexion,
            crate::anatomy::JointKind::Knee => self.knee_flexion,
            crate::anatomy::JointKind::Ankle => self.ankle_dorsiflexion,
        }
    }
}

/// The Z rotation of a Z-X-Y Cardan decomposition of `distal` relative to `proximal`, deg.
pub fn cardan_z_deg(proximal: &Pose, distal: &Pose) -> f64 {
    let r = proximal.rot.tr_mul(&distal.rot);
    // R = Rz(a) Rx(b) Ry(c): its second column is (-sin a cos b, cos a cos b, sin b).
    (-r[(0, 1)]).atan2(r[(1, 1)]).to_degrees()
}

/// Hip, knee and ankle angles from segment poses.
pub fn joint_angles(pelvis: &Pose, thigh: &Pose, shank: &Pose, foot: &Pose) -> JointAngles {
    JointAngles {
        hip_flexion: cardan_z_deg(pelvis, thigh),
        // Knee flexion moves the shank posteriorly: a negative rotation about +Z.
        knee_flexion: -cardan_z_deg(thigh, shank),
        ankle_dorsiflexion: cardan_z_deg(shank, foot),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn cardan_z_recovers_a_pure_flexion() {
        let a = Pose::identity();
        for deg in [-30.0f64, 0.0, 45.0, 100.0] {
            let b = Pose { rot: Rotation3::from_axis_angle(&Vec3::z_axis(), deg.to_radians()).into_inner(), origin: Vec3::zeros() };
            assert!((cardan_z_deg(&a, &b) - deg).abs() < 1e-12);
        }
    }

    #[test]
    fn harrington_is_symmetric_and_in_millimetres() {
        let p = Pelvis { frame: Pose::identity(), width_m: 0.2, depth_m: 0.15, used_sacrum: false };
        let r = harrington_hjc_local(&p, Side::Right);
        let l = harrington_hjc_local(&p, Side::Left);
        assert!((r.x - (-0.24 * 150.0 - 9.9) / 1000.0).abs() < 1e-15);
        assert!((r.y - (-0.30 * 200.0 - 10.9) / 1000.0).abs() < 1e-15);
        assert!((r.z - (0.33 * 200.0 + 7.3) / 1000.0).abs() < 1e-15);
        assert_eq!(l.z, -r.z);
        assert_eq!(l.x, r.x);
    }
}
