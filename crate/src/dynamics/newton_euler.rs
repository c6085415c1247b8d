//! Bottom-up Newton–Euler inverse dynamics of each leg (Winter 2009, ch. 5; method.md §10).
//!
//! Per leg and motion frame, foot, then shank, then thigh. For each segment of mass `m`, COM
//! `c`, inertia `I_G` about the COM (rotated into the lab: `R I_local Rᵀ`), COM acceleration
//! `a`, angular velocity `ω` and acceleration `α` (all lab frame), with a distal load `F_d`,
//! `M_d` applied at `r_d` and the proximal joint centre `r_p` (the segment's origin):
//!
//! ```text
//! F_p = m a − m g − F_d
//! M_p = I_G α + ω × (I_G ω) − (r_p − c) × F_p − (r_d − c) × F_d − M_d
//! ```
//!
//! `F_p`, `M_p` are the force and the moment (about `r_p`) that the proximal segment applies
//! to this one: exactly the [`JointLoad`] convention (method.md §2), so the ankle load is the
//! foot's `(F_p, M_p)`, the knee load the shank's, the hip load the thigh's. For the foot,
//! `F_d`, `M_d` are the ground reaction at the centre of pressure plus the free moment (zero
//! without contact); the shank's distal load is minus the foot's proximal load, at the ankle
//! joint centre (Newton's third law), and likewise for the thigh. So a standing subject's knee
//! force on the shank points DOWN (−Y): the femur compresses the tibia.
//!
//! # Kinematic derivatives (at the motion rate `fs`, `h = 1/fs`)
//!
//! * COM acceleration: `(c[t+1] − 2c[t] + c[t−1]) / h²`; at the first and last frame the
//!   second-order one-sided `(2c0 − 5c1 + 4c2 − c3) / h²` (mirrored at the end).
//! * Angular velocity (lab frame): `ω[t] = vee(log(R[t+1] R[t−1]ᵀ)) / 2h`; at the ends the
//!   second-order one-sided `(4 φ(h) − φ(2h)) / 2h` with `φ(k) = vee(log(R[t0±k] R[t0]ᵀ))`
//!   (signs mirrored at the end).
//! * Angular acceleration, from the same rotation logs about frame `t`
//!   (`φ(k) = vee(log(R[t+k] R[t]ᵀ)) = ω kh + ½ α (kh)² + O(h³)`): `(φ(1) + φ(−1)) / h²`; at the
//!   ends `(−5φ(±1) + 4φ(±2) − φ(±3)) / h²`. (Differencing ω instead would mix the one-sided
//!   and central ω errors near the ends and fall to first order there.)
//!
//! Every formula is second-order accurate (error ∝ h²) and needs the poses at `t−1`, `t`,
//! `t+1` (the first and last three frames at the ends). A frame whose pose, or a neighbour
//! pose a formula needs, is missing gets `None` (one-sided formulas are used only at the
//! trial's first and last frames, not at gap edges), as does a frame whose ground reaction is
//! [`Ground::Unknown`]. The loads of a joint need the segments distal to it: a missing foot
//! leaves the whole leg `None`, a missing thigh only the hip.

use super::inertia::SegmentInertia;
use crate::error::{Error, Result};
use crate::geom::{Mat3, Pose, Vec3};
use crate::kinetics::{FootReaction, JointKinetics, JointLoad};
use serde::{Deserialize, Serialize};

/// Index of the hip in a `[Option<JointLoad>; 3]`.
pub const HIP: usize = 0;
/// Index of the knee in a `[Option<JointLoad>; 3]`.
pub const KNEE: usize = 1;
/// Index of the ankle in a `[Option<JointLoad>; 3]`.
pub const ANKLE: usize = 2;

/// What the ground does to one foot at one frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Ground {
    /// No contact: no external load on the foot.
    #[default]
    Free,
    /// A ground reaction (lab frame).
    Contact(FootReaction),
    /// The load is not known (plate data missing): the leg's joint loads are `None`.
    Unknown,
}

/// Poses of one leg's segments at one frame (lab frame), `None` where not trackable.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LegPose {
    /// Thigh frame (origin HJC).
    pub thigh: Option<Pose>,
    /// Shank frame (origin KJC).
    pub shank: Option<Pose>,
    /// Foot frame (origin AJC).
    pub foot: Option<Pose>,
}

/// Inertial parameters of one leg's segments, each in its own segment frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegInertia {
    /// Thigh.
    pub thigh: SegmentInertia,
    /// Shank.
    pub shank: SegmentInertia,
    /// Foot.
    pub foot: SegmentInertia,
}

/// Settings of the inverse dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NewtonEulerSettings {
    /// Gravitational acceleration in the lab frame, m/s². Default `(0, −9.81, 0)` (Y up).
    pub gravity: [f64; 3],
}

impl Default for NewtonEulerSettings {
    fn default() -> Self {
        NewtonEulerSettings { gravity: [0.0, -9.81, 0.0] }
    }
}

/// `vee(log(r))`: the rotation vector (axis × angle, rad) of a rotation matrix.
///
/// `atan2` of the skew part and the trace keeps full precision at the small angles of one or
/// two frames' rotation (an `acos` of the trace would lose half the digits).
pub fn rotation_log(r: &Mat3) -> Vec3 {
    let v = 0.5 * Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    // libm's atan2 gives the same bits on every target (the demo generator differentiates
    // rotations with this, natively and in the browser).
    let theta = libm::atan2(s, c);
    if theta > 3.0 {
        // Near a half turn the skew part vanishes: the axis is the dominant column of the
        // symmetric part R + Rᵀ - (tr R - 1) I = 2 (1 - cos θ) a aᵀ, its sign from the skew part.
        // Closed form, so bounded for any input (nalgebra's `from_matrix` iterates until it
        // converges, which a non-rotation never does).
        let sym = r + r.transpose() - Mat3::identity() * (r.trace() - 1.0);
        let col = (0..3).max_by(|&i, &j| sym[(i, i)].total_cmp(&sym[(j, j)])).unwrap_or(0);
        let Some(mut axis) = sym.column(col).into_owned().try_normalize(1e-300) else {
            return Vec3::from_element(f64::NAN);
        };
        if axis.dot(&v) < 0.0 {
            axis = -axis;
        }
        return axis * theta;
    }
    if s < 1e-300 {
        return v;
    }
    v * (theta / s)
}

/// Kinematics of one segment over the trial, lab frame.
struct SegmentMotion {
    com: Vec<Option<Vec3>>,
    acc: Vec<Option<Vec3>>,
    omega: Vec<Option<Vec3>>,
    alpha: Vec<Option<Vec3>>,
}

fn all<const N: usize>(xs: [Option<Vec3>; N]) -> Option<[Vec3; N]> {
    let mut out = [Vec3::zeros(); N];
    for (o, x) in out.iter_mut().zip(xs) {
        *o = x?;
    }
    Some(out)
}

/// Second derivative by central differences, one-sided second order at the ends.
fn second_derivative(x: &[Option<Vec3>], h: f64) -> Vec<Option<Vec3>> {
    let n = x.len();
    let ih2 = 1.0 / (h * h);
    (0..n)
        .map(|t| {
            if t == 0 {
                let [a, b, c, d] = all([x[0], x[1], x[2], x[3]])?;
                Some((2.0 * a - 5.0 * b + 4.0 * c - d) * ih2)
            } else if t == n - 1 {
                let [a, b, c, d] = all([x[n - 1], x[n - 2], x[n - 3], x[n - 4]])?;
                Some((2.0 * a - 5.0 * b + 4.0 * c - d) * ih2)
            } else {
                let [a, b, c] = all([x[t - 1], x[t], x[t + 1]])?;
                Some((a - 2.0 * b + c) * ih2)
            }
        })
        .collect()
}

/// Angular velocity and acceleration (lab frame) from consecutive rotations; see the module
/// docs.
fn angular_motion(r: &[Option<Mat3>], h: f64) -> (Vec<Option<Vec3>>, Vec<Option<Vec3>>) {
    let n = r.len();
    // phi(a, b) = vee(log(R[a] R[b]ᵀ)) = ω (a−b)h + ½ α ((a−b)h)² + O(h³) about frame b.
    let phi = |a: usize, b: usize| -> Option<Vec3> { Some(rotation_log(&(r[a]? * r[b]?.transpose()))) };
    let (mut omega, mut alpha) = (vec![None; n], vec![None; n]);
    let one_sided = |t: usize, dir: isize| -> Option<(Vec3, Vec3)> {
        let at = |k: isize| (t as isize + dir * k) as usize;
        let (p1, p2, p3) = (phi(at(1), t)?, phi(at(2), t)?, phi(at(3), t)?);
        let s = dir as f64;
        Some((s * (4.0 * p1 - p2) / (2.0 * h), (-5.0 * p1 + 4.0 * p2 - p3) / (h * h)))
    };
    // The one-frame logs `step[t] = φ(t+1, t)`, each used at two frames: `φ(t−1, t) = −step[t−1]`
    // bit for bit (R[t−1] R[t]ᵀ is the transpose of R[t] R[t−1]ᵀ, the same products summed in
    // the same order, and the log of the transpose is the negated log).
    let step: Vec<Option<Vec3>> = (0..n.saturating_sub(1)).map(|t| phi(t + 1, t)).collect();
    for t in 0..n {
        let wa = if t == 0 {
            one_sided(0, 1)
        } else if t == n - 1 {
            one_sided(n - 1, -1)
        } else {
            (|| {
                let w = phi(t + 1, t - 1)? / (2.0 * h);
                let a = (step[t]? - step[t - 1]?) / (h * h);
                Some((w, a))
            })()
        };
        if let Some((w, a)) = wa {
            omega[t] = Some(w);
            alpha[t] = Some(a);
        }
    }
    (omega, alpha)
}

fn segment_motion(poses: &[Option<Pose>], inertia: &SegmentInertia, h: f64) -> SegmentMotion {
    let com: Vec<Option<Vec3>> = poses.iter().map(|p| p.map(|f| f.point_to_parent(&inertia.com))).collect();
    let rot: Vec<Option<Mat3>> = poses.iter().map(|p| p.map(|f| f.rot)).collect();
    let acc = second_derivative(&com, h);
    let (omega, alpha) = angular_motion(&rot, h);
    SegmentMotion { com, acc, omega, alpha }
}

/// One Newton–Euler step: the proximal load of a segment given its distal load `(f_d, m_d)`
/// applied at `r_d`; see the module docs.
#[allow(clippy::too_many_arguments)]
#[inline]
fn proximal_load(
    m: f64,
    i_lab: &Mat3,
    c: &Vec3,
    a: &Vec3,
    w: &Vec3,
    al: &Vec3,
    r_p: &Vec3,
    r_d: &Vec3,
    f_d: &Vec3,
    m_d: &Vec3,
    g: &Vec3,
) -> JointLoad {
    let f_p = m * (a - g) - f_d;
    let m_p = i_lab * al + w.cross(&(i_lab * w)) - (r_p - c).cross(&f_p) - (r_d - c).cross(f_d) - m_d;
    JointLoad { force: f_p, moment: m_p }
}

/// Joint loads of both legs at every frame, by bottom-up Newton–Euler.
///
/// `sample_rate_hz`: motion rate, Hz. `poses[f][side]` and `ground[f][side]` (side 0 left,
/// 1 right) for each frame `f`; `inertia[side]` per leg. Needs at least 4 frames. Output:
/// `frames[f][side][joint]` with joint [`HIP`], [`KNEE`], [`ANKLE`], in the [`JointLoad`]
/// convention (lab frame, N and N·m, about the joint centre).
pub fn inverse_dynamics(
    sample_rate_hz: f64,
    poses: &[[LegPose; 2]],
    ground: &[[Ground; 2]],
    inertia: &[LegInertia; 2],
    settings: &NewtonEulerSettings,
) -> Result<JointKinetics> {
    let n = poses.len();
    if ground.len() != n {
        return Err(Error::Data(format!("inverse dynamics: {} frames of poses but {} frames of ground reactions", n, ground.len())));
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(Error::Data(format!("inverse dynamics: motion rate {sample_rate_hz} Hz is not positive")));
    }
    if n < 4 {
        return Err(Error::Data(format!("inverse dynamics needs at least 4 frames, got {n}")));
    }
    let h = 1.0 / sample_rate_hz;
    let g = Vec3::from(settings.gravity);
    let mut frames = vec![[[None; 3]; 2]; n];
    for side in 0..2 {
        let leg = &inertia[side];
        let pick = |k: usize| -> Vec<Option<Pose>> { poses.iter().map(|p| [p[side].thigh, p[side].shank, p[side].foot][k]).collect() };
        let (thigh_p, shank_p, foot_p) = (pick(0), pick(1), pick(2));
        let motion =
            [segment_motion(&thigh_p, &leg.thigh, h), segment_motion(&shank_p, &leg.shank, h), segment_motion(&foot_p, &leg.foot, h)];
        let params = [&leg.thigh, &leg.shank, &leg.foot];
        let segment_poses = [&thigh_p, &shank_p, &foot_p];
        for t in 0..n {
            let (mut f_d, mut m_d, mut r_d) = match ground[t][side] {
                Ground::Unknown => continue,
                Ground::Free => (Vec3::zeros(), Vec3::zeros(), Vec3::zeros()),
                Ground::Contact(r) => (r.force, r.free_moment, r.cop),
            };
            // Foot (k = 2) then shank (1) then thigh (0); joint index == segment index.
            for k in (0..3).rev() {
                let sm = &motion[k];
                let (Some(frame), Some(c), Some(a), Some(w), Some(al)) =
                    (segment_poses[k][t], sm.com[t], sm.acc[t], sm.omega[t], sm.alpha[t])
                else {
                    break;
                };
                let p = params[k];
                let i_lab = frame.rot * p.inertia * frame.rot.transpose();
                let load = proximal_load(p.mass_kg, &i_lab, &c, &a, &w, &al, &frame.origin, &r_d, &f_d, &m_d, &g);
                frames[t][side][k] = Some(load);
                f_d = -load.force;
                m_d = -load.moment;
                r_d = frame.origin;
            }
        }
    }
    Ok(JointKinetics { frames })
}
