//! The subject's segment poses per motion frame (method.md §4): each segment's tracking markers
//! (a technical cluster, or the landmarks themselves) are registered to its anatomical frame in
//! the static trial (CAST, Cappozzo et al. 1995), and in every motion frame a least-squares rigid
//! fit of those markers carries the anatomical frame. Fewer than three usable markers on a
//! segment in a frame leaves that segment's pose unknown for the frame (flagged, never
//! invented).

use crate::anatomy::{Segment, SegmentKind};
use crate::error::{Error, Result};
use crate::geom::{Pose, RigidFitter, Vec3, rigid_fit};
use crate::input::{Motion, Trial};
use crate::model::scaling::ScaledModel;

/// Poses of the seven segments (indexed as [`Segment::ALL`]) in every motion frame, lab frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentPoses {
    /// `frames[f][segment]`: the anatomical frame in the lab, or `None` when not trackable.
    pub frames: Vec<[Option<Pose>; 7]>,
    /// Largest RMS marker residual of the rigid fits over the trial, m (a soft-tissue and
    /// labelling check).
    pub max_fit_rms_m: f64,
}

/// The tracking markers of one segment: their static positions and the segment's static
/// anatomical frame.
#[derive(Clone, Debug, PartialEq)]
struct Tracker {
    labels: Vec<String>,
    statics: Vec<Vec3>,
    anatomical: Pose,
}

/// The static anatomical frame of a segment.
fn static_frame(model: &ScaledModel, seg: Segment) -> Pose {
    match seg.side {
        None => model.static_pelvis.frame,
        Some(side) => model.legs[side.index()].static_frame(seg.kind, &model.static_pelvis.frame),
    }
}

/// Register every segment's tracking markers and compute the poses of all motion frames.
/// `motion` is the (filtered) motion trial; `trial` supplies the static positions.
pub fn segment_poses(trial: &Trial, motion: &Motion, model: &ScaledModel) -> Result<SegmentPoses> {
    let mut trackers = Vec::with_capacity(7);
    for seg in Segment::ALL {
        let labels = &trial.tracking[seg.index()];
        let statics: Vec<Vec3> = labels.iter().map(|l| trial.static_markers[l]).collect();
        if labels.len() < 3 || rigid_fit(&statics, &statics).is_none() {
            let hint = if seg.kind == SegmentKind::Pelvis { "pelvis" } else { "a cluster" };
            return Err(Error::Data(format!(
                "{seg}: {} tracking marker(s) ({}) are in both the static trial {} and the motion trial {}; at least 3 \
                 non-collinear are needed. List {hint} markers under \"tracking\": {{\"{}\": [...]}} in the description",
                labels.len(),
                if labels.is_empty() { "none".to_string() } else { labels.join(", ") },
                trial.static_file,
                motion.file,
                seg.key()
            )));
        }
        trackers.push(Tracker { labels: labels.clone(), statics, anatomical: static_frame(model, seg) });
    }
    let n = motion.frames();
    let mut frames = vec![[None; 7]; n];
    let mut max_rms = 0.0f64;
    let mut cur = Vec::with_capacity(8);
    for (si, tr) in trackers.iter().enumerate() {
        let trajs: Vec<&Vec<Vec3>> = tr.labels.iter().map(|l| &motion.markers[l]).collect();
        let mut fitter = RigidFitter::new(&tr.statics);
        for (f, out) in frames.iter_mut().enumerate() {
            cur.clear();
            cur.extend(trajs.iter().map(|traj| traj[f]));
            if let Some((t, rms)) = fitter.fit(&cur) {
                out[si] = Some(t.compose(&tr.anatomical));
                max_rms = max_rms.max(rms);
            }
        }
    }
    Ok(SegmentPoses { frames, max_fit_rms_m: max_rms })
}

/// How far outside its segment a tracking marker may sit in the static trial, m, beyond the
/// segment's own width (a cluster plate stands off the skin by a few centimetres).
pub const CLUSTER_MARGIN_M: f64 = 0.05;

/// Distance from `p` to the line segment `a`-`b`, m.
fn to_segment(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).norm()
}

/// Refuse a thigh, shank or foot tracking marker that, in the static trial, lies outside its
/// segment: farther from the segment's bone line (hip to knee centre, knee to ankle centre, heel
/// to the metatarsal heads) than the segment's width (the bony epicondylar width; for the foot
/// the metatarsal width) plus [`CLUSTER_MARGIN_M`]. Such a marker belongs to another segment (a
/// cluster listed under the wrong side or segment) and would make that segment follow it. Pelvis
/// markers are not checked (the pelvis has no bone line).
pub fn check_cluster_placement(trial: &Trial, model: &ScaledModel) -> Result<()> {
    use crate::anatomy::{Landmark, LandmarkKind};
    for leg in &model.legs {
        let fr = &leg.static_frames;
        let lm = |k| trial.static_landmarks.get(&Landmark::new(k, leg.side)).copied();
        let foot = match (lm(LandmarkKind::CALC), lm(LandmarkKind::MT1), lm(LandmarkKind::MT5H)) {
            (Some(c), Some(a), Some(b)) => Some((c, (a + b) / 2.0, (a - b).norm())),
            _ => None,
        };
        for kind in [SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot] {
            let (a, b, width) = match kind {
                SegmentKind::Thigh => (fr.thigh.origin, fr.shank.origin, fr.epicondylar_width_m),
                SegmentKind::Shank => (fr.shank.origin, fr.foot.origin, fr.epicondylar_width_m),
                _ => match foot {
                    Some(f) => f,
                    None => continue,
                },
            };
            let seg = Segment::new(kind, leg.side);
            for label in &trial.tracking[seg.index()] {
                let Some(p) = trial.static_markers.get(label) else { continue };
                let d = to_segment(p, &a, &b);
                if d > width + CLUSTER_MARGIN_M {
                    return Err(Error::Data(format!(
                        "tracking.{}: marker \"{label}\" lies {:.0} mm from the {seg}'s bone line in \
                         the static trial {} (at most {:.0} mm: the segment's width {:.0} mm plus {:.0} \
                         mm): it is not on the {seg}; check the tracking lists and the marker labels",
                        seg.key(),
                        d * 1e3,
                        trial.static_file,
                        (width + CLUSTER_MARGIN_M) * 1e3,
                        width * 1e3,
                        CLUSTER_MARGIN_M * 1e3
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Flag a joint whose angle never changes while the segments move: the two segments' tracked
/// poses stay rigidly together (relative rotation within 0.5° over the trial) while the proximal
/// one turns more than 10° in the lab. Real joints always move a little; markers of one cluster
/// listed for both segments, or a cluster on the wrong segment, move as one.
pub fn frozen_joints(poses: &SegmentPoses, motion: &Motion) -> Vec<crate::input::InputFlag> {
    use crate::anatomy::Side;
    let mut flags = Vec::new();
    for side in Side::BOTH {
        let chain = [
            Segment::PELVIS,
            Segment::new(SegmentKind::Thigh, side),
            Segment::new(SegmentKind::Shank, side),
            Segment::new(SegmentKind::Foot, side),
        ];
        for w in chain.windows(2) {
            let (p, d) = (w[0], w[1]);
            let mut first: Option<(crate::geom::Mat3, crate::geom::Mat3)> = None;
            let (mut relative, mut moved, mut n) = (0.0f64, 0.0f64, 0usize);
            for fr in &poses.frames {
                let (Some(fp), Some(fd)) = (fr[p.index()], fr[d.index()]) else { continue };
                let rel = fp.rot.transpose() * fd.rot;
                match &first {
                    None => first = Some((fp.rot, rel)),
                    Some((p0, r0)) => {
                        relative = relative.max(angle_between(r0, &rel));
                        moved = moved.max(angle_between(p0, &fp.rot));
                    }
                }
                n += 1;
            }
            if n > 10 && relative < 0.5f64.to_radians() && moved > 10f64.to_radians() {
                let joint = match d.kind {
                    SegmentKind::Thigh => "hip",
                    SegmentKind::Shank => "knee",
                    _ => "ankle",
                };
                flags.push(crate::input::InputFlag {
                    kind: crate::input::InputFlagKind::FrozenJoint,
                    signal: format!("{side} {joint}"),
                    frames: Vec::new(),
                    message: format!(
                        "the {side} {joint} angle stays within {:.2} deg over {} frames of {} while the {p} \
                         turns {:.0} deg: the {p} and the {d} move as one rigid body, so their tracking \
                         markers probably follow the same segment; check tracking.{} and tracking.{}",
                        relative.to_degrees(),
                        n,
                        motion.file,
                        moved.to_degrees(),
                        p.key(),
                        d.key()
                    ),
                });
            }
        }
    }
    flags
}

/// The angle of the rotation taking `a` to `b`, rad.
fn angle_between(a: &crate::geom::Mat3, b: &crate::geom::Mat3) -> f64 {
    let c = (((a.transpose() * b).trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    c.acos()
}
