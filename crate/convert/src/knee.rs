//! The database's rolling-knee block (`knee_kinematics`, used by `settings.knee = "rolling"`):
//! gait2392's knee_r, whose tibia translates on the femur with flexion (SimmSpline functions of
//! knee_angle_r, the planar knee of Yamaguchi & Zajac 1989), tabulated against knee flexion as
//! the hinge-tracked shank needs it: the tibia's roll relative to the knee joint centre KJC since
//! full extension, and the tibia's instantaneous centre of rotation relative to KJC, both in the
//! tibia_r axes.

use super::Gait2392;
use super::landmarks::KeyPoints;
use super::{OSIM_FILE, round_m};
use kneeload::geom::{Pose, Vec3};
use kneeload::model::database::DbKneeKinematics;
use std::collections::BTreeMap;

/// The knee's coordinate in gait2392.
const KNEE_COORDINATE: &str = "knee_angle_r";
/// The knee flexion angles tabulated, deg: gait2392's knee_r splines span -10 to 120 deg.
const FIRST_DEG: i32 = -10;
const LAST_DEG: i32 = 120;
const STEP_DEG: i32 = 5;
/// Half-step of the central differences for the instantaneous centre, rad.
const H: f64 = 1e-6;

/// The tibia_r frame in the femur_r frame at knee flexion `deg` (gait2392's sign: knee_angle_r
/// is minus the flexion, checked by the caller).
fn tibia_in_femur(g: &Gait2392, q_per_deg: f64, deg: f64) -> Result<Pose, String> {
    let j = g.model.joint_to("tibia_r").ok_or_else(|| format!("{OSIM_FILE}: no joint to tibia_r"))?;
    let q = BTreeMap::from([(KNEE_COORDINATE.to_string(), deg * q_per_deg)]);
    j.child_in_parent(&q).map_err(|e| format!("{OSIM_FILE}: {e}"))
}

/// The block for the default database.
pub fn knee_kinematics(g: &Gait2392, keys: &KeyPoints) -> Result<DbKneeKinematics, String> {
    let j = g.model.joint_to("tibia_r").ok_or_else(|| format!("{OSIM_FILE}: no joint to tibia_r"))?;
    if j.parent_body != "femur_r" {
        return Err(format!("{OSIM_FILE}: joint {} connects tibia_r to {}, not femur_r", j.name, j.parent_body));
    }
    let (_, slope) = j.rotation_of(KNEE_COORDINATE).ok_or_else(|| format!("{OSIM_FILE}: {KNEE_COORDINATE} drives no linear rotation"))?;
    // Flexion is the rotation that swings the ankle backwards: find the coordinate's sign
    // from the model rather than assume it.
    let mut q_per_deg = (1.0f64).to_radians() / slope;
    let ankle = Vec3::new(0.0, -0.4, 0.0);
    if tibia_in_femur(g, q_per_deg, 30.0)?.point_to_parent(&ankle).x > tibia_in_femur(g, q_per_deg, 0.0)?.point_to_parent(&ankle).x {
        q_per_deg = -q_per_deg;
    }
    let kjc_femur = keys.kjc();
    let kjc_in_tibia = |deg: f64| -> Result<Vec3, String> { Ok(tibia_in_femur(g, q_per_deg, deg)?.point_to_local(&kjc_femur)) };
    let kjc0 = kjc_in_tibia(0.0)?;
    let mut rows = Vec::new();
    for deg in (FIRST_DEG..=LAST_DEG).step_by(STEP_DEG as usize).map(f64::from) {
        let kjc = kjc_in_tibia(deg)?;
        let roll = -(kjc - kjc0);
        // The instantaneous centre: the tibial point x whose femoral position T(q) x does not
        // move with q, dR/dq x + dp/dq = 0, solved in the sagittal (X-Y) plane.
        let h_deg = H / q_per_deg.abs();
        let (a, b) = (tibia_in_femur(g, q_per_deg, deg - h_deg)?, tibia_in_femur(g, q_per_deg, deg + h_deg)?);
        let dr = (b.rot - a.rot) / (2.0 * h_deg);
        let dp = (b.origin - a.origin) / (2.0 * h_deg);
        let det = dr[(0, 0)] * dr[(1, 1)] - dr[(0, 1)] * dr[(1, 0)];
        if det.abs() < 1e-12 {
            return Err(format!("{OSIM_FILE}: knee_r does not rotate in the sagittal plane at {deg} deg"));
        }
        let icr = Vec3::new((-dp.x * dr[(1, 1)] + dp.y * dr[(0, 1)]) / det, (-dp.y * dr[(0, 0)] + dp.x * dr[(1, 0)]) / det, 0.0);
        let centre = icr - Vec3::new(kjc.x, kjc.y, 0.0);
        if roll.z.abs() > 1e-9 {
            return Err(format!(
                "{OSIM_FILE}: knee_r translates the tibia mediolaterally ({:.3} mm at {deg} deg); a planar knee is expected",
                roll.z * 1e3
            ));
        }
        rows.push([deg, round_m(roll.x), round_m(roll.y), round_m(centre.x), round_m(centre.y)]);
    }
    let at = |deg: f64| rows.iter().find(|r| r[0] == deg).copied().unwrap_or([f64::NAN; 5]);
    let (r90, c0, c90) = (at(90.0), at(0.0), at(90.0));
    Ok(DbKneeKinematics {
        rows,
        source: format!(
            "gait2392's knee_r (the planar knee of Yamaguchi G.T. & Zajac F.E. (1989) A planar model of the knee joint to characterize \
             the knee extensor mechanism, J Biomech 22:1-10, as in {OSIM_FILE}): its SimmSpline translations of {KNEE_COORDINATE} \
             evaluated by KneeLoad's converter every {STEP_DEG} deg of flexion from {FIRST_DEG} to {LAST_DEG} deg. Roll: how far a \
             tibial point moves relative to the knee joint centre (the midpoint of the database's epicondyles) since full extension, \
             in tibia_r axes (x anterior, y proximal: ({:.1}, {:.1}) mm at 90 deg). Centre: the tibia's instantaneous centre of \
             rotation on the femur relative to that centre (({:.1}, {:.1}) mm at 0 deg, ({:.1}, {:.1}) mm at 90 deg). OpenSim 4.6 \
             gives the same values (tests/opensim/gait2392_knee_kinematics.py writes tests/data/opensim_gait2392_knee_kinematics.csv).",
            r90[1] * 1e3,
            r90[2] * 1e3,
            c0[3] * 1e3,
            c0[4] * 1e3,
            c90[3] * 1e3,
            c90[4] * 1e3
        ),
    })
}
