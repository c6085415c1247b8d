//! Muscle lines of action at the hip, knee and ankle for one leg and frame (method.md §7).
//!
//! For joint j between proximal segment P and distal segment D, the active path (conditional
//! via points dropped when their joint angle is out of range; the quadriceps' wrap tangent
//! points, fixed to the thigh, inserted, or with `settings.patella = "tendon"` their patella
//! point) is walked from the origin: the effective origin is the last point on P or proximal to
//! it, the effective insertion the next point (on D or distal to it). The unit direction
//! e = (p_eo - p_ei) / |p_eo - p_ei| is the pull on the distal side; the moment about the joint
//! centre c is g (p_ei - c) × e, with g the force the line carries per newton of muscle force
//! (the patellar ligament's r(θ) for the quadriceps at the knee with the tendon, else 1).
//! With `settings.knee = "rolling"` every shank point is first moved by the knee's roll and the
//! knee's centre is its instantaneous centre ([`crate::model::knee`], [`balance_centre`]).
//! Everything here is in the lab frame, m.

use crate::anatomy::{JointKind, SegmentKind};
use crate::geom::{Pose, Vec3, unit};
use crate::model::anatomical::JointAngles;
use crate::model::scaling::ScaledLeg;
use crate::model::wrap::{Cylinder, Wrap};

/// The lab poses of one leg's segments in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegPoses {
    /// Pelvis.
    pub pelvis: Pose,
    /// Thigh.
    pub thigh: Pose,
    /// Shank.
    pub shank: Pose,
    /// Foot.
    pub foot: Pose,
}

impl LegPoses {
    /// The pose of a segment.
    #[inline]
    pub fn of(&self, seg: SegmentKind) -> &Pose {
        match seg {
            SegmentKind::Pelvis => &self.pelvis,
            SegmentKind::Thigh => &self.thigh,
            SegmentKind::Shank => &self.shank,
            SegmentKind::Foot => &self.foot,
        }
    }
    /// The joint centre of a joint: the distal segment's origin (HJC, KJC, AJC), m.
    #[inline]
    pub fn joint_centre(&self, j: JointKind) -> Vec3 {
        self.of(j.distal()).origin
    }
}

/// A muscle's line of action across one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Effective origin, m.
    pub origin: Vec3,
    /// Effective insertion, m.
    pub insertion: Vec3,
    /// Unit direction from the insertion towards the origin (the pull on the distal segment).
    pub direction: Vec3,
    /// Force carried along `direction` per newton of muscle force: the patellar ligament's
    /// r(θ) for a quadriceps component at the knee with `settings.patella = "tendon"`, 1
    /// otherwise. Moments and contact forces use `gain × direction`.
    pub gain: f64,
}

impl Line {
    /// The moment about `centre` per newton of muscle force, N·m/N (lab).
    #[inline]
    pub fn moment_arm(&self, centre: &Vec3) -> Vec3 {
        (self.insertion - centre).cross(&self.direction) * self.gain
    }
}

/// One muscle's lines across the hip, knee and ankle (`None` where it does not cross).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MuscleLines {
    /// Hip, knee, ankle.
    pub joints: [Option<Line>; 3],
    /// Wrap angle over the patellar cylinder, rad (0 when straight, not a wrapping muscle, or
    /// with the tendon mechanism).
    pub wrap_angle: f64,
    /// The femur's push on the patella per newton of this muscle's force (lab, N/N): with the
    /// tendon mechanism `-(u_q + r u_l)`, with the cylinder minus the wrapped tendon's pull on
    /// it at its two tangent points; zero for a muscle not over the patella or not wrapped.
    pub patellofemoral: Vec3,
}

/// Why a leg's geometry could not be computed for a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum PathError {
    /// Two consecutive active path points coincide, so the line of action is undefined.
    Degenerate {
        /// Muscle index.
        muscle: usize,
    },
}

/// The patellar cylinder of one leg in one frame, when a wrapping muscle's end point lay inside
/// the leg's cylinder: the radius was reduced for this frame to just inside that end point
/// (method.md §7: the frame is kept and flagged, never skipped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapReduction {
    /// The leg's cylinder radius, m.
    pub radius_m: f64,
    /// The radius used in this frame, m (0 when the end point lay on the axis: no wrap).
    pub reduced_to_m: f64,
    /// The muscle whose end point was nearest the axis.
    pub muscle: usize,
    /// `origin` (the effective origin on the thigh) or `insertion` (on the tibia).
    pub end: &'static str,
}

/// The fraction of the nearer end point's distance from the axis that a reduced radius takes.
pub const REDUCED_RADIUS_FRACTION: f64 = 0.999;

/// Reusable buffers for [`leg_lines`].
#[derive(Clone, Debug, Default)]
pub struct PathWorkspace {
    pts: Vec<(SegmentKind, Vec3)>,
    /// The wrapping muscles' active points as the cylinder's reduction found them (`leg_lines`
    /// takes them from here instead of computing them twice), and per muscle its `(start, end)`
    /// in that list (empty for the others).
    wrapping: Vec<(SegmentKind, Vec3)>,
    wrapping_at: Vec<(usize, usize)>,
}

/// The patellar cylinder of a leg in the lab.
pub fn cylinder_in_lab(leg: &ScaledLeg, thigh: &Pose) -> Cylinder {
    let c = &leg.cylinder_in_thigh;
    Cylinder {
        centre: thigh.point_to_parent(&c.centre),
        axis: thigh.vector_to_parent(&c.axis),
        anterior: thigh.vector_to_parent(&c.anterior),
        radius: c.radius,
    }
}

/// The effective origin P (last active point on the thigh or proximal) and the next point S
/// (the tibial insertion) of a wrapping muscle's active path in `pts`, by index.
fn wrap_ends(pts: &[(SegmentKind, Vec3)]) -> Option<usize> {
    pts.iter().rposition(|(s, _)| *s <= SegmentKind::Thigh).filter(|k| k + 1 < pts.len())
}

/// The centre the moments about `joint` are balanced about, lab, m: the distal segment's origin
/// (HJC, KJC, AJC), except the knee's with the rolling knee, its instantaneous centre at knee
/// flexion `knee_deg`.
pub fn balance_centre(leg: &ScaledLeg, poses: &LegPoses, knee_deg: f64, joint: JointKind) -> Vec3 {
    match (&leg.knee, joint) {
        (Some(k), JointKind::Knee) => poses.shank.point_to_parent(&k.centre(knee_deg)),
        _ => poses.joint_centre(joint),
    }
}

/// The muscle's active path points (lab). With the rolling knee, a muscle that crosses the knee
/// has its shank points moved by `roll` (shank frame, m): the roll is the tibia's motion on the
/// femur, so it changes what spans the knee; a shank-to-foot muscle keeps the ankle's geometry
/// the shank and foot markers give.
fn active_points(
    m: &crate::model::scaling::ScaledMuscle,
    poses: &LegPoses,
    angles: &JointAngles,
    roll: &Vec3,
    pts: &mut Vec<(SegmentKind, Vec3)>,
) {
    pts.clear();
    let spans_knee = m.points.first().is_some_and(|p| p.segment <= SegmentKind::Thigh)
        && m.points.last().is_some_and(|p| p.segment >= SegmentKind::Shank);
    let roll = if spans_knee { *roll } else { Vec3::zeros() };
    for p in &m.points {
        if let Some(r) = &p.active
            && !r.contains(angles.of(r.joint))
        {
            continue;
        }
        let local = if p.segment == SegmentKind::Shank { p.local + roll } else { p.local };
        pts.push((p.segment, poses.of(p.segment).point_to_parent(&local)));
    }
}

/// The knee's roll at this frame's flexion (zero with the hinge), shank frame, m.
fn roll_of(leg: &ScaledLeg, angles: &JointAngles) -> Vec3 {
    leg.knee.as_ref().map_or_else(Vec3::zeros, |k| k.roll(angles.knee_flexion))
}

/// Lines of action of every muscle of `leg`, written into `out` (resized to the muscle count).
/// With the cylinder (`leg.patella` is `None`), returns the frame's wrap reduction when a
/// wrapping muscle's end point lay inside the cylinder: the radius of every wrapping muscle of
/// the leg is then reduced, for this frame, to [`REDUCED_RADIUS_FRACTION`] of the smallest
/// end-point distance from the axis. With the tendon mechanism the quadriceps run to the
/// patella point instead ([`crate::model::patella`]).
pub fn leg_lines(
    leg: &ScaledLeg,
    poses: &LegPoses,
    angles: &JointAngles,
    ws: &mut PathWorkspace,
    out: &mut Vec<MuscleLines>,
) -> Result<Option<WrapReduction>, PathError> {
    // Every entry is overwritten below (a no-op resize frame after frame: the buffer is reused).
    out.resize(leg.muscles.len(), MuscleLines::default());
    let roll = roll_of(leg, angles);
    let mut cylinder = cylinder_in_lab(leg, &poses.thigh);
    ws.wrapping.clear();
    ws.wrapping_at.clear();
    let reduction = match leg.patella {
        Some(_) => None,
        None => cylinder_reduction(leg, poses, angles, &roll, ws, &mut cylinder),
    };
    for (mi, m) in leg.muscles.iter().enumerate() {
        match ws.wrapping_at.get(mi) {
            Some(&(a, b)) if a < b => {
                ws.pts.clear();
                ws.pts.extend_from_slice(&ws.wrapping[a..b]);
            }
            _ => active_points(m, poses, angles, &roll, &mut ws.pts),
        }
        let (mut wrap_angle, mut patellofemoral, mut knee_gain) = (0.0, Vec3::zeros(), 1.0);
        if m.wraps
            && let Some(k) = wrap_ends(&ws.pts)
        {
            let (p, s) = (ws.pts[k].1, ws.pts[k + 1].1);
            match &leg.patella {
                Some(pat) => {
                    let knee = angles.knee_flexion;
                    // The ligament inserts at its own point on the tuberosity, offset from the
                    // quadriceps' tibial point (method.md §7b).
                    let s = pat.insertion(&s, &poses.shank);
                    ws.pts[k + 1].1 = s;
                    let patella = pat.patella_point(&s, &poses.shank, knee);
                    let r = pat.force_ratio(knee);
                    let u_q = unit(&(p - patella)).ok_or(PathError::Degenerate { muscle: mi })?;
                    let u_l = unit(&(s - patella)).ok_or(PathError::Degenerate { muscle: mi })?;
                    patellofemoral = -(u_q + u_l * r);
                    knee_gain = r;
                    // Tagged as the thigh's so that it is the knee's effective origin and the
                    // hip's effective insertion.
                    ws.pts.insert(k + 1, (SegmentKind::Thigh, patella));
                }
                None => {
                    if cylinder.radius > 0.0
                        && let Wrap::Wrapped { q, t, angle } = cylinder.wrap(&p, &s)
                    {
                        let towards = |to: Vec3, from: Vec3| unit(&(to - from)).unwrap_or_else(Vec3::zeros);
                        patellofemoral = -(towards(p, q) + towards(s, t));
                        ws.pts.insert(k + 1, (SegmentKind::Thigh, t));
                        ws.pts.insert(k + 1, (SegmentKind::Thigh, q));
                        wrap_angle = angle;
                    }
                }
            }
        }
        // Per joint, the last point on its proximal segment or above (one pass: the path's
        // segments are compared with the pelvis, thigh and shank at once).
        let mut last = [None; 3];
        for (k, (s, _)) in ws.pts.iter().enumerate() {
            for (j, l) in last.iter_mut().enumerate() {
                if *s <= JointKind::ALL[j].proximal() {
                    *l = Some(k);
                }
            }
        }
        let lines = &mut out[mi];
        lines.wrap_angle = wrap_angle;
        lines.patellofemoral = patellofemoral;
        for j in JointKind::ALL {
            lines.joints[j.index()] = match last[j.index()] {
                Some(k) if k + 1 < ws.pts.len() => {
                    let (o, i) = (ws.pts[k].1, ws.pts[k + 1].1);
                    let direction = unit(&(o - i)).ok_or(PathError::Degenerate { muscle: mi })?;
                    let gain = if j == JointKind::Knee && m.wraps { knee_gain } else { 1.0 };
                    Some(Line { origin: o, insertion: i, direction, gain })
                }
                _ => None,
            };
        }
    }
    Ok(reduction)
}

/// The cylinder's reduction for this frame (see [`leg_lines`]), applied to `cylinder`.
fn cylinder_reduction(
    leg: &ScaledLeg,
    poses: &LegPoses,
    angles: &JointAngles,
    roll: &Vec3,
    ws: &mut PathWorkspace,
    cylinder: &mut Cylinder,
) -> Option<WrapReduction> {
    // The wrapping muscles' end points: the smallest distance from the axis decides the
    // frame's radius.
    let mut nearest: Option<(f64, usize, &'static str)> = None;
    ws.wrapping_at.resize(leg.muscles.len(), (0, 0));
    for (mi, m) in leg.muscles.iter().enumerate().filter(|(_, m)| m.wraps) {
        active_points(m, poses, angles, roll, &mut ws.pts);
        ws.wrapping_at[mi] = (ws.wrapping.len(), ws.wrapping.len() + ws.pts.len());
        ws.wrapping.extend_from_slice(&ws.pts);
        if let Some(k) = wrap_ends(&ws.pts) {
            for (end, p) in [("origin", ws.pts[k].1), ("insertion", ws.pts[k + 1].1)] {
                let d = cylinder.radial_distance(&p);
                if nearest.is_none_or(|(n, _, _)| d < n) {
                    nearest = Some((d, mi, end));
                }
            }
        }
    }
    match nearest {
        Some((d, muscle, end)) if d <= cylinder.radius => {
            let to = REDUCED_RADIUS_FRACTION * d;
            let r = WrapReduction { radius_m: cylinder.radius, reduced_to_m: if to > 1e-6 { to } else { 0.0 }, muscle, end };
            cylinder.radius = r.reduced_to_m;
            Some(r)
        }
        _ => None,
    }
}
