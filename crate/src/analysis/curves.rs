//! Knee moment-arm curves, as researchers check a model (method.md §7, §7b): for one
//! scaled leg posed at its static posture with only the knee flexed (the shank and foot turned
//! about the thigh's Z axis through the knee centre, the hip and ankle angles kept), every
//! knee-crossing muscle's knee flexion moment arm, the patellar tendon angle, the ligament's
//! force ratio r(θ) and the effective quadriceps moment arm, against knee flexion.
//!
//! - Knee flexion moment arm, mm: the moment about the knee centre (KJC, or with the rolling knee
//!   its instantaneous centre, [`paths::balance_centre`]) and the epicondylar axis per
//!   newton of muscle force, positive for a flexor (the quadriceps' is negative), the quantity
//!   the moment balance uses (with the tendon mechanism it includes r(θ)).
//! - Patellar tendon angle, deg: the angle of the quadriceps' line across the knee (with the
//!   tendon mechanism the patellar ligament, with the cylinder the tendon's last tangent to the
//!   tuberosity) against the shank's long axis in the shank's sagittal plane, positive when it
//!   leans anteriorly from the tuberosity up. The mean over the quadriceps components.
//! - Effective quadriceps moment arm, mm: the knee extension moment per newton of quadriceps
//!   force (r(θ) times the ligament's moment arm), the mean over the quadriceps components.
//!
//! [`model_curves`] gives the curves `kneeload curves` writes and the page's Model panel draws
//! ([`crate::figures::knee_curves_svg`]): a neutral subject's or a trial's, per mechanism.

use crate::anatomy::{JointKind, Side};
use crate::error::{Error, Result};
use crate::geom::{Mat3, Pose};
use crate::input::Trial;
use crate::model::anatomical;
use crate::model::database::Database;
use crate::model::landmarks::LandmarkPairs;
use crate::model::paths::{self, LegPoses, MuscleLines, PathWorkspace};
use crate::model::scaling::{self, ScaledLeg, ScaledModel};
use crate::settings::{HipCentreMethod, KneeKinematics, PatellaMechanism, Settings};
use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

/// The knee flexion angles the curves are drawn at by default: 0 to 120 deg in 1 deg steps.
pub fn default_angles() -> Vec<f64> {
    (0..=120).map(f64::from).collect()
}

/// One muscle's knee flexion moment arm against knee flexion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MuscleCurve {
    /// Full name.
    pub name: String,
    /// Short label.
    pub short: String,
    /// Group (`quadriceps` ...).
    pub group: String,
    /// Whether it runs over the patella (the quadriceps).
    pub over_patella: bool,
    /// Knee flexion moment arm, mm (flexor +), per angle.
    pub moment_arm_mm: Vec<f64>,
}

/// The curves of one leg with one patellar mechanism.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KneeCurves {
    /// The mechanism in force.
    pub mechanism: PatellaMechanism,
    /// The knee's kinematics in force (with `rolling` the moment arms are about the knee's
    /// instantaneous centre).
    pub knee: KneeKinematics,
    /// The leg.
    pub side: Side,
    /// Knee flexion, deg (as the model measures it: the Z rotation of the shank relative to
    /// the thigh).
    pub knee_flexion_deg: Vec<f64>,
    /// The knee-crossing muscles, in database order.
    pub muscles: Vec<MuscleCurve>,
    /// Patellar tendon angle, deg.
    pub tendon_angle_deg: Vec<f64>,
    /// The ligament's force over the quadriceps force (1 with the cylinder or the pulley).
    pub force_ratio: Vec<f64>,
    /// Effective quadriceps moment arm, mm (extensor +).
    pub effective_quadriceps_mm: Vec<f64>,
}

/// The leg's static poses with the knee flexed to `knee_deg`.
pub fn posed(leg: &ScaledLeg, pelvis: &Pose, knee_deg: f64) -> LegPoses {
    let s = &leg.static_frames;
    let now = anatomical::joint_angles(pelvis, &s.thigh, &s.shank, &s.foot).knee_flexion;
    // Knee flexion is minus the Z rotation of the shank relative to the thigh.
    let rz = Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), -(knee_deg - now).to_radians()).into_inner();
    let turn: Mat3 = s.thigh.rot * rz * s.thigh.rot.transpose();
    let centre = s.shank.origin;
    let about = |f: &Pose| Pose { rot: turn * f.rot, origin: centre + turn * (f.origin - centre) };
    LegPoses { pelvis: *pelvis, thigh: s.thigh, shank: about(&s.shank), foot: about(&s.foot) }
}

/// The curves of `side` of `model` at the knee angles `angles_deg`.
pub fn knee_curves(model: &ScaledModel, db: &Database, side: Side, angles_deg: &[f64]) -> Result<KneeCurves> {
    let leg = &model.legs[side.index()];
    let pelvis = model.static_pelvis.frame;
    let mut muscles: Vec<MuscleCurve> = Vec::new();
    let mut crossing = Vec::new();
    let mut out = KneeCurves {
        mechanism: if leg.patella.is_some() { PatellaMechanism::Tendon } else { PatellaMechanism::Cylinder },
        knee: if leg.knee.is_some() { KneeKinematics::Rolling } else { KneeKinematics::Hinge },
        side,
        knee_flexion_deg: Vec::with_capacity(angles_deg.len()),
        muscles: Vec::new(),
        tendon_angle_deg: Vec::new(),
        force_ratio: Vec::new(),
        effective_quadriceps_mm: Vec::new(),
    };
    let (mut ws, mut lines) = (PathWorkspace::default(), Vec::<MuscleLines>::new());
    for (k, &deg) in angles_deg.iter().enumerate() {
        let p = posed(leg, &pelvis, deg);
        let angles = anatomical::joint_angles(&p.pelvis, &p.thigh, &p.shank, &p.foot);
        paths::leg_lines(leg, &p, &angles, &mut ws, &mut lines).map_err(|paths::PathError::Degenerate { muscle }| {
            Error::Data(format!(
                "{side} {}: two consecutive path points coincide at knee flexion {deg} deg",
                db.muscles[leg.muscles[muscle].index].name
            ))
        })?;
        let c = paths::balance_centre(leg, &p, angles.knee_flexion, JointKind::Knee);
        let axis = p.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
        if k == 0 {
            for (i, l) in lines.iter().enumerate() {
                if l.joints[JointKind::Knee.index()].is_some() {
                    let d = &db.muscles[leg.muscles[i].index];
                    crossing.push(i);
                    muscles.push(MuscleCurve {
                        name: d.name.clone(),
                        short: d.short.clone(),
                        group: d.group.clone(),
                        over_patella: leg.muscles[i].wraps,
                        moment_arm_mm: Vec::new(),
                    });
                }
            }
        }
        let (mut angle_sum, mut arm_sum, mut n_quad) = (0.0, 0.0, 0usize);
        for (curve, &i) in muscles.iter_mut().zip(&crossing) {
            let arm = lines[i].joints[JointKind::Knee.index()].as_ref().map_or(f64::NAN, |l| -l.moment_arm(&c).dot(&axis) * 1e3);
            curve.moment_arm_mm.push(arm);
            if let (true, Some(l)) = (curve.over_patella, lines[i].joints[JointKind::Knee.index()].as_ref()) {
                let d = p.shank.vector_to_local(&(l.origin - l.insertion));
                angle_sum += d.x.atan2(d.y).to_degrees();
                arm_sum += -arm;
                n_quad += 1;
            }
        }
        let n = n_quad.max(1) as f64;
        out.knee_flexion_deg.push(angles.knee_flexion);
        out.tendon_angle_deg.push(if n_quad > 0 { angle_sum / n } else { f64::NAN });
        out.effective_quadriceps_mm.push(if n_quad > 0 { arm_sum / n } else { f64::NAN });
        out.force_ratio.push(leg.patella.as_ref().map_or(1.0, |pat| pat.force_ratio(angles.knee_flexion)));
    }
    out.muscles = muscles;
    Ok(out)
}

impl KneeCurves {
    /// The patellar tendon angle's first sign change over the angles, deg of knee flexion,
    /// linearly interpolated between the two angles either side (an angle where it is exactly
    /// zero is itself the crossing); `None` when it keeps one sign.
    pub fn tendon_angle_zero_deg(&self) -> Option<f64> {
        first_zero(&self.knee_flexion_deg, &self.tendon_angle_deg)
    }

    /// The effective quadriceps moment arm at knee flexion `deg`, mm, linearly interpolated
    /// between the neighbouring angles; NaN outside the angles.
    pub fn effective_quadriceps_at(&self, deg: f64) -> f64 {
        interpolate(&self.knee_flexion_deg, &self.effective_quadriceps_mm, deg)
    }
}

/// `y` at `at` on the piecewise-linear curve through (`x`, `y`), `x` increasing; NaN outside.
/// An `x` within 1e-9 of `at` counts as `at` itself (the measured knee flexion of a posed leg
/// differs from the angle asked for by rounding).
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    for k in 0..x.len().min(y.len()) {
        if (x[k] - at).abs() <= 1e-9 {
            return y[k];
        }
        if k > 0 && x[k - 1] < at && at < x[k] {
            let t = (at - x[k - 1]) / (x[k] - x[k - 1]);
            return y[k - 1] + t * (y[k] - y[k - 1]);
        }
    }
    f64::NAN
}

/// The first `x` where `y` (piecewise linear) is zero: a sample that is exactly zero, or the
/// interpolated crossing of a sign change; `None` when there is none (NaN samples skipped).
fn first_zero(x: &[f64], y: &[f64]) -> Option<f64> {
    let mut prev: Option<(f64, f64)> = None;
    for (&a, &b) in x.iter().zip(y) {
        if !b.is_finite() {
            continue;
        }
        if b == 0.0 {
            return Some(a);
        }
        if let Some((pa, pb)) = prev
            && (pb < 0.0) != (b < 0.0)
        {
            return Some(pa + (a - pa) * pb / (pb - b));
        }
        prev = Some((a, b));
    }
    None
}

/// Body mass of the neutral subject when the database states none, kg (an adult's; the curves
/// do not depend on it).
pub const NEUTRAL_MASS_KG: f64 = 75.0;

/// The neutral subject of the curves: the database scaled onto its own landmarks (every scale
/// factor 1, the database's reference posture as the static one, hip centres the database's:
/// `settings.hip_centre` is replaced by `landmarks`), body mass the database's (else
/// [`NEUTRAL_MASS_KG`]).
pub fn neutral_model(db: &Database, settings: &Settings) -> Result<ScaledModel> {
    let s = Settings { hip_centre: HipCentreMethod::Landmarks, ..settings.clone() };
    let pairs = LandmarkPairs::on_bone("the database itself", &scaling::database_landmarks(db), db);
    scaling::scale_model(&pairs, db.body_mass_kg.unwrap_or(NEUTRAL_MASS_KG), db, &s)
}

/// The model's moment-arm curves at [`default_angles`], as `kneeload curves` writes them and
/// the page's Model panel draws them: once per patellar mechanism, always the cylinder first,
/// then the tendon when the database has a `patella` block (each with `settings`, its
/// `patella` replaced; the caller's `patellar_force_ratio` kept).
///
/// - `trial` `None`: the [`neutral_model`]; the right leg only (the left is its mirror image).
/// - `trial` given: the child of its static trial ([`crate::pipeline::scaled_model`]), both
///   legs, left then right, each posed at its own static posture.
pub fn model_curves(db: &Database, trial: Option<&Trial>, settings: &Settings) -> Result<Vec<KneeCurves>> {
    settings.validate()?;
    let mut mechanisms = vec![PatellaMechanism::Cylinder];
    if db.patella.is_some() {
        mechanisms.push(PatellaMechanism::Tendon);
    }
    let angles = default_angles();
    let mut out = Vec::new();
    for patella in mechanisms {
        let s = Settings { patella, ..settings.clone() };
        let (model, sides): (ScaledModel, &[Side]) = match trial {
            None => (neutral_model(db, &s)?, &[Side::Right]),
            Some(t) => (crate::pipeline::scaled_model(&t.with_settings(s.clone()), db)?, &Side::BOTH),
        };
        for &side in sides {
            out.push(knee_curves(&model, db, side, &angles)?);
        }
    }
    Ok(out)
}

/// The curves as CSV: one row per mechanism and angle; the muscles' columns are
/// `<short>_knee_flexion_moment_arm_mm`.
pub fn curves_csv(curves: &[KneeCurves]) -> String {
    let mut s = String::from(
        "mechanism,knee,side,knee_flexion_deg,patellar_tendon_angle_deg,patellar_force_ratio,effective_quadriceps_moment_arm_mm",
    );
    if let Some(first) = curves.first() {
        for m in &first.muscles {
            s += &format!(",{}_knee_flexion_moment_arm_mm", m.short);
        }
    }
    s.push('\n');
    for c in curves {
        for k in 0..c.knee_flexion_deg.len() {
            s += &format!(
                "{},{},{},{:.3},{:.3},{:.4},{:.3}",
                c.mechanism.name(),
                c.knee.name(),
                c.side.name(),
                c.knee_flexion_deg[k],
                c.tendon_angle_deg[k],
                c.force_ratio[k],
                c.effective_quadriceps_mm[k]
            );
            for m in &c.muscles {
                s += &format!(",{:.3}", m.moment_arm_mm[k]);
            }
            s.push('\n');
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_the_zero_crossing() {
        let x = [0.0, 10.0, 20.0, 30.0];
        let y = [2.0, 1.0, -1.0, -3.0];
        assert_eq!(interpolate(&x, &y, 15.0), 0.0);
        assert_eq!(interpolate(&x, &y, 10.0 + 1e-12), 1.0);
        assert!(interpolate(&x, &y, 31.0).is_nan() && interpolate(&x, &y, -1.0).is_nan());
        assert_eq!(first_zero(&x, &y), Some(15.0));
        assert_eq!(first_zero(&x, &[2.0, 0.0, -1.0, 1.0]), Some(10.0));
        assert_eq!(first_zero(&x, &[-2.0, f64::NAN, 2.0, 1.0]), Some(10.0));
        assert_eq!(first_zero(&x, &[1.0, 2.0, 3.0, 4.0]), None);
    }
}
