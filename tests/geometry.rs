//! Model geometry: scaling identity, the patellar wrap (tangency, continuity of the knee moment
//! arm across wrap onset, the wrapped moment arm equal to the cylinder radius), and frame rules.

use kneeload::anatomy::{JointKind, Landmark, LandmarkKind, SegmentKind, Side};
use kneeload::geom::{Frame, Vec3, v3};
use kneeload::model::database::Database;
use kneeload::model::frames::{self, LandmarkSet};
use kneeload::model::landmarks::LandmarkPairs;
use kneeload::model::paths::{self, LegPoses, PathWorkspace};
use kneeload::model::scaling::{self, ScaledModel, database_landmarks};
use kneeload::settings::{HipCentreMethod, Settings};
use nalgebra::Rotation3;
use std::collections::BTreeMap;

/// A "child" whose static landmarks are the database's own (reference posture, pelvis frame as
/// the lab), hip centres given as landmarks.
fn identity_child(db: &Database) -> (BTreeMap<Landmark, Vec3>, Settings) {
    let lm = database_landmarks(db);
    (lm, Settings { hip_centre: HipCentreMethod::Landmarks, ..Default::default() })
}

/// Scale to a child with the database's own mass (so `body_mass` PCSA scaling keeps every PCSA).
fn scale(db: &Database, lm: &BTreeMap<Landmark, Vec3>, s: &Settings) -> ScaledModel {
    scaling::scale_model(&LandmarkPairs::on_bone("test child", lm, db), db.body_mass_kg.unwrap(), db, s).unwrap()
}

#[test]
fn a_child_identical_to_the_database_scales_by_one_and_keeps_every_point() {
    let db = Database::default_database();
    let (lm, s) = identity_child(&db);
    let m = scale(&db, &lm, &s);
    for leg in &m.legs {
        for seg in SegmentKind::ALL {
            let f = leg.scale.of(seg);
            for v in [f.x, f.y, f.z] {
                assert!((v - 1.0).abs() < 1e-12, "{:?} {seg}: factor {v}", leg.side);
            }
        }
        assert!(leg.scale.fallbacks.is_empty(), "{:?}", leg.scale.fallbacks);
        for sm in &leg.muscles {
            let dm = &db.muscles[sm.index];
            assert!((sm.pcsa_cm2 - dm.pcsa_in(&s.muscle_strength).unwrap()).abs() < 1e-12);
            for (p, dp) in sm.points.iter().zip(&dm.path) {
                // Back to the database's pelvis frame through the child's static frames.
                let seg_frame = leg.static_frame(p.segment, &m.static_pelvis.frame);
                let child = seg_frame.point_to_parent(&p.local);
                let mut db_point = db.reference_posture.pose(dp.segment).point_to_parent(&v3(dp.point));
                if leg.side == Side::Left {
                    db_point.z = -db_point.z;
                }
                assert!((child - db_point).norm() < 1e-12, "{:?} {}: {child:?} vs {db_point:?}", leg.side, dm.name);
            }
        }
    }
}

#[test]
fn segment_scaling_follows_table_2_1() {
    let db = Database::default_database();
    let (mut lm, s) = identity_child(&db);
    // Stretch the right thigh length axis: move the epicondyles 10% further from the hip
    // centre along the thigh, and widen the foot.
    let hjc = lm[&Landmark::new(LandmarkKind::HJC, Side::Right)];
    for k in [LandmarkKind::LE, LandmarkKind::ME] {
        let p = lm.get_mut(&Landmark::new(k, Side::Right)).unwrap();
        *p = hjc + (*p - hjc) * 1.1;
    }
    let base = scale(&db, &identity_child(&db).0, &s);
    let m = scale(&db, &lm, &s);
    let (b, r) = (&base.legs[1].scale, &m.legs[1].scale);
    assert!(r.thigh.y > 1.0 && (r.thigh.x - r.thigh.z).abs() < 1e-15, "thigh {:?}", r.thigh);
    // Epicondylar width scaled by 1.1 too (both points moved radially from the hip centre).
    assert!((r.thigh.x - 1.1).abs() < 1e-9, "thigh width factor {}", r.thigh.x);
    assert_eq!(b.foot, r.foot);
    // The left leg is untouched.
    assert!((m.legs[0].scale.thigh.y - 1.0).abs() < 1e-12);
}

/// Poses of the right leg of the identity child with the knee flexed by `deg` about the knee
/// axis (through KJC), everything else at the static posture.
fn flexed(m: &ScaledModel, deg: f64) -> LegPoses {
    let leg = &m.legs[1];
    let st = &leg.static_frames;
    let axis = nalgebra::Unit::new_normalize(st.knee_axis);
    // Flexion is a negative rotation about the +Z (right-pointing) knee axis.
    let r = Rotation3::from_axis_angle(&axis, -deg.to_radians()).into_inner();
    let about = |f: &Frame| Frame { rot: r * f.rot, origin: st.shank.origin + r * (f.origin - st.shank.origin) };
    LegPoses { pelvis: m.static_pelvis.frame, thigh: st.thigh, shank: about(&st.shank), foot: about(&st.foot) }
}

/// Knee flexion moment arm of each wrapping muscle, m (moment about the knee axis per unit force).
fn knee_arms(m: &ScaledModel, deg: f64) -> Vec<(f64, f64)> {
    let leg = &m.legs[1];
    let p = flexed(m, deg);
    let angles = frames::joint_angles(&p.pelvis, &p.thigh, &p.shank, &p.foot);
    let mut ws = PathWorkspace::default();
    let mut lines = Vec::new();
    paths::leg_lines(leg, &p, &angles, &mut ws, &mut lines).unwrap();
    let axis = p.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
    let c = p.joint_centre(JointKind::Knee);
    leg.muscles
        .iter()
        .zip(&lines)
        .filter(|(sm, _)| sm.wraps)
        .map(|(_, l)| {
            let line = l.joints[1].unwrap();
            ((line.insertion - c).cross(&line.direction).dot(&axis), l.wrap_angle)
        })
        .collect()
}

#[test]
fn knee_moment_arm_is_continuous_across_wrap_onset_and_equals_the_radius_when_wrapped() {
    let db = Database::default_database();
    let (lm, s) = identity_child(&db);
    let m = scale(&db, &lm, &s);
    let radius = m.legs[1].cylinder_in_thigh.radius;
    let step = 0.05;
    // The adult database's quadriceps already wrap at full extension: start in hyperextension.
    let mut prev = knee_arms(&m, -40.0);
    let mut onsets = 0;
    let mut deg = -40.0 + step;
    while deg <= 110.0 {
        let cur = knee_arms(&m, deg);
        for (i, ((a0, w0), (a1, w1))) in prev.iter().zip(&cur).enumerate() {
            // Extensors: a positive arm about the +Z axis is an extensor moment on the shank.
            assert!(*a1 > 0.0, "muscle {i} at {deg} deg: arm {a1}");
            assert!((a1 - a0).abs() < 2e-4, "muscle {i}: knee moment arm jumps {a0} -> {a1} m at {deg} deg");
            if *w0 == 0.0 && *w1 > 0.0 {
                onsets += 1;
            }
            if *w1 > 0.05 {
                // The line T -> S is tangent to the cylinder: its moment arm about the axis is
                // R times the in-plane share of the direction (<= R, close to R).
                assert!(*a1 <= radius * (1.0 + 1e-9) && *a1 > 0.9 * radius, "muscle {i} at {deg} deg: arm {a1} vs R {radius}");
            }
        }
        prev = cur;
        deg += step;
    }
    assert!(onsets >= 5, "expected every quadriceps component to start wrapping between -40 and 110 deg, saw {onsets} onsets");
}

#[test]
fn frames_follow_the_rules_on_the_database() {
    let db = Database::default_database();
    let lm = database_landmarks(&db);
    let get = |l: Landmark| lm.get(&l).copied();
    let set = LandmarkSet { label: "db", get: &get };
    let p = frames::pelvis(&set).unwrap();
    {
        let f = p.frame;
        assert!((f.rot.determinant() - 1.0).abs() < 1e-12);
    }
    let hjc = lm[&Landmark::new(LandmarkKind::HJC, Side::Right)];
    let leg = frames::leg(&set, Side::Right, hjc).unwrap();
    for f in [leg.thigh, leg.shank, leg.foot] {
        assert!((f.rot.transpose() * f.rot - nalgebra::Matrix3::identity()).norm() < 1e-12);
        assert!((f.rot.determinant() - 1.0).abs() < 1e-12);
        // Z points to the subject's right (+z in the database pelvis frame).
        assert!(f.z().z > 0.8, "{f:?}");
    }
    assert!(leg.thigh.y().y > 0.9 && leg.shank.y().y > 0.9, "segments point up in the reference posture");
    assert!(leg.foot.x().x > 0.9, "the foot points forward");
}
