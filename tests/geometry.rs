#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Model geometry: scaling identity, the patellar wrap (tangency, continuity of the knee moment
//! arm across wrap onset, the wrapped moment arm equal to the cylinder radius), and frame rules.

mod common;

use kneeload::anatomy::{JointKind, Landmark, LandmarkKind, SegmentKind, Side};
use kneeload::geom::{Pose, Vec3, v3};
use kneeload::model::anatomical::{self, LandmarkSet};
use kneeload::model::database::Database;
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
    let about = |f: &Pose| Pose { rot: r * f.rot, origin: st.shank.origin + r * (f.origin - st.shank.origin) };
    LegPoses { pelvis: m.static_pelvis.frame, thigh: st.thigh, shank: about(&st.shank), foot: about(&st.foot) }
}

/// Knee flexion moment arm of each wrapping muscle, m (moment about the knee axis per unit force).
fn knee_arms(m: &ScaledModel, deg: f64) -> Vec<(f64, f64)> {
    let leg = &m.legs[1];
    let p = flexed(m, deg);
    let angles = anatomical::joint_angles(&p.pelvis, &p.thigh, &p.shank, &p.foot);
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
    let p = anatomical::pelvis(&set).unwrap();
    {
        let f = p.frame;
        assert!((f.rot.determinant() - 1.0).abs() < 1e-12);
    }
    let hjc = lm[&Landmark::new(LandmarkKind::HJC, Side::Right)];
    let leg = anatomical::leg(&set, Side::Right, hjc).unwrap();
    for f in [leg.thigh, leg.shank, leg.foot] {
        assert!((f.rot.transpose() * f.rot - nalgebra::Matrix3::identity()).norm() < 1e-12);
        assert!((f.rot.determinant() - 1.0).abs() < 1e-12);
        // Z points to the subject's right (+z in the database pelvis frame).
        assert!(f.z().z > 0.8, "{f:?}");
    }
    assert!(leg.thigh.y().y > 0.9 && leg.shank.y().y > 0.9, "segments point up in the reference posture");
    assert!(leg.foot.x().x > 0.9, "the foot points forward");
}

#[test]
fn an_end_point_inside_the_cylinder_shrinks_the_radius_for_the_frame_and_keeps_it() {
    let db = Database::default_database();
    let (lm, s) = identity_child(&db);
    // The knee at 60 deg; find how far the wrapping muscles' end points lie from the axis.
    let base = scale(&db, &lm, &s);
    let p = flexed(&base, 60.0);
    let angles = anatomical::joint_angles(&p.pelvis, &p.thigh, &p.shank, &p.foot);
    let mut ws = PathWorkspace::default();
    let mut lines = Vec::new();
    assert_eq!(
        paths::leg_lines(&base.legs[1], &p, &angles, &mut ws, &mut lines).unwrap(),
        None,
        "the database's own radius clears every end point"
    );
    // A radius factor large enough to swallow the nearest end point (the tibial tuberosity).
    let ew = base.legs[1].cylinder_in_thigh.radius / s.wrap_radius_factor;
    let big = Settings { wrap_radius_factor: 1.5, ..s.clone() };
    let m = scale(&db, &lm, &big);
    let r = paths::leg_lines(&m.legs[1], &p, &angles, &mut ws, &mut lines).unwrap().expect("an end point inside: the radius is reduced");
    assert!((r.radius_m - 1.5 * ew).abs() < 1e-12);
    assert!(r.reduced_to_m < r.radius_m && r.reduced_to_m > 0.0, "{r:?}");
    assert_eq!(db.muscles[m.legs[1].muscles[r.muscle].index].wrap, Some(kneeload::model::database::WrapSurface::PatellarCylinder));
    // Every wrapping muscle wraps over the reduced radius: its moment arm is at most that.
    let axis = p.thigh.vector_to_parent(&m.legs[1].knee_axis_in_thigh);
    let c = p.joint_centre(JointKind::Knee);
    for (sm, l) in m.legs[1].muscles.iter().zip(&lines).filter(|(sm, _)| sm.wraps) {
        let line = l.joints[1].unwrap();
        let arm = (line.insertion - c).cross(&line.direction).dot(&axis);
        assert!(arm > 0.0 && arm <= r.reduced_to_m * (1.0 + 1e-9), "{}: arm {arm} vs radius {}", db.muscles[sm.index].name, r.reduced_to_m);
    }
    // Continuity: a radius just below the end point's distance (no reduction) and one just
    // above it (reduced to 0.999 of the distance) give knee moment arms within 0.1 mm.
    let d = r.reduced_to_m / paths::REDUCED_RADIUS_FRACTION;
    let arms = |factor: f64| {
        let m = scale(&db, &lm, &Settings { wrap_radius_factor: factor, ..s.clone() });
        let mut lines = Vec::new();
        let red = paths::leg_lines(&m.legs[1], &p, &angles, &mut PathWorkspace::default(), &mut lines).unwrap();
        let arms: Vec<f64> =
            lines.iter().map(|l| l.joints[1].map_or(0.0, |line| (line.insertion - c).cross(&line.direction).dot(&axis))).collect();
        (red, arms)
    };
    let (below, a0) = arms(d * 0.9999 / ew);
    let (above, a1) = arms(d * 1.0001 / ew);
    assert!(below.is_none() && above.is_some());
    for (x, y) in a0.iter().zip(&a1) {
        assert!((x - y).abs() < 1e-4, "moment arm jumps {x} -> {y} m where the radius starts to be reduced");
    }
}

#[test]
fn a_run_whose_cylinder_swallows_the_tuberosity_skips_no_frame_and_says_so() {
    // A cylinder three times the leg's (beyond what settings.wrap_radius_factor allows, so set
    // on the prepared model): the tibial tuberosity lies inside it in every frame.
    let t = common::trial(&common::fixture("demo-child"));
    let db = Database::default_database();
    let mut prep = kneeload::pipeline::prepare(&t, &db).unwrap();
    for leg in prep.model.legs.iter_mut() {
        leg.cylinder_in_thigh.radius *= 3.0;
    }
    let r = kneeload::pipeline::run_prepared(&prep, &db, Default::default()).unwrap();
    assert!(r.frames.iter().flatten().all(|l| l.status.solved()), "no frame is skipped");
    let flagged: Vec<&String> = r.frames.iter().flatten().flat_map(|l| &l.flags).collect();
    assert!(!flagged.is_empty());
    assert!(flagged[0].starts_with("patellar cylinder radius reduced from ") && flagged[0].contains(" lay inside it ("), "{}", flagged[0]);
    // The flag reaches frames.csv's note.
    assert!(kneeload::report::frames_csv(&r).contains("patellar cylinder radius reduced from "));
}

/// The database's landmarks as a skin-marker subject's: each role labelled as `labels` says,
/// the knee and ankle markers `offset` m outside the bone.
fn marker_child(db: &Database, offset: f64) -> BTreeMap<Landmark, Vec3> {
    let mut lm = database_landmarks(db);
    for side in Side::BOTH {
        for (a, b) in [(LandmarkKind::LE, LandmarkKind::ME), (LandmarkKind::LM, LandmarkKind::MM)] {
            let (pa, pb) = (lm[&Landmark::new(a, side)], lm[&Landmark::new(b, side)]);
            let u = (pa - pb).normalize();
            lm.insert(Landmark::new(a, side), pa + u * offset);
            lm.insert(Landmark::new(b, side), pb - u * offset);
        }
    }
    lm
}

#[test]
fn skin_marker_widths_are_brought_to_the_bone_for_scaling_and_the_wrap_radius() {
    use kneeload::model::landmarks::MarkerGeometry;
    let db = Database::default_database();
    let s = Settings { hip_centre: HipCentreMethod::Landmarks, ..Default::default() };
    // Plug-in-gait labels are not the database's markers: bone against bone, the subject's knee
    // and ankle widths brought in by 7 + 5 mm at each end.
    let lm = marker_child(&db, 0.012);
    let labels: BTreeMap<Landmark, String> = lm.keys().map(|l| (*l, format!("PIG_{}", l.name()))).collect();
    let pairs = LandmarkPairs::new("child", &lm, &labels, MarkerGeometry::SKIN_MARKERS, &db).unwrap();
    assert!(pairs.like_for_like.is_empty());
    let m = scaling::scale_model(&pairs, db.body_mass_kg.unwrap(), &db, &s).unwrap();
    for leg in &m.legs {
        assert!((leg.scale.thigh.x - 1.0).abs() < 1e-9 && (leg.scale.shank.x - 1.0).abs() < 1e-9, "{:?}", leg.scale);
        let bone = (database_landmarks(&db)[&Landmark::new(LandmarkKind::LE, Side::Right)]
            - database_landmarks(&db)[&Landmark::new(LandmarkKind::ME, Side::Right)])
            .norm();
        assert!((leg.cylinder_in_thigh.radius - 0.5 * bone).abs() < 1e-9, "radius from the bone");
    }
    // The same markers read as palpated landmarks (no offset) scale the widths up instead.
    let raw = scaling::scale_model(
        &LandmarkPairs::new("child", &lm, &labels, MarkerGeometry::ON_BONE, &db).unwrap(),
        db.body_mass_kg.unwrap(),
        &db,
        &s,
    )
    .unwrap();
    assert!(raw.legs[1].scale.thigh.x > 1.3, "{:?}", raw.legs[1].scale.thigh);
    // A pair narrower than its two offsets is refused by name.
    let mut narrow = lm.clone();
    let le = narrow[&Landmark::new(LandmarkKind::LE, Side::Left)];
    narrow.insert(Landmark::new(LandmarkKind::ME, Side::Left), le - Vec3::new(0.0, 0.0, -0.02));
    let e = LandmarkPairs::new("static trial s.trc", &narrow, &labels, MarkerGeometry::SKIN_MARKERS, &db).unwrap_err().to_string();
    assert_eq!(
        e,
        "static trial s.trc: LLE and LME are 20.0 mm apart, which leaves less than 10 mm of bone once each end is brought in by \
         its marker radius and skin offset (12.0 + 12.0 mm, settings.markers): check the marker settings and the landmark labels"
    );
}

#[test]
fn markers_of_the_database_s_marker_set_are_compared_like_for_like() {
    use kneeload::model::landmarks::MarkerGeometry;
    let db = Database::default_database();
    // A subject whose landmarks ARE gait2392's virtual markers, labelled as the
    // opensim-gait2392 preset labels them: scaled by one, frames and all, whatever the offset.
    let preset = kneeload::input::presets::preset("opensim-gait2392").unwrap();
    let mut lm = database_landmarks(&db);
    for (role, label) in &preset {
        lm.insert(*role, db.marker_in_pelvis(label).unwrap());
    }
    let pairs = LandmarkPairs::new("child", &lm, &preset, MarkerGeometry::SKIN_MARKERS, &db).unwrap();
    assert_eq!(pairs.like_for_like.len(), preset.len());
    let s = Settings { hip_centre: HipCentreMethod::ScaledDatabase, ..Default::default() };
    let m = scaling::scale_model(&pairs, db.body_mass_kg.unwrap(), &db, &s).unwrap();
    for leg in &m.legs {
        for seg in SegmentKind::ALL {
            let f = leg.scale.of(seg);
            // The foot length falls back to CALC-mid(MT1, MT5H), on markers both sides.
            for v in [f.x, f.y, f.z] {
                assert!((v - 1.0).abs() < 1e-9, "{:?} {seg}: {v}", leg.side);
            }
        }
        // The radius still follows the bone: the markers' 100 mm knee width less 2 x 12 mm.
        let markers = (db.marker_in_pelvis("R.Knee.Lat").unwrap() - db.marker_in_pelvis("R.Knee.Med").unwrap()).norm();
        assert!((leg.cylinder_in_thigh.radius - 0.5 * (markers - 0.024)).abs() < 1e-9, "{}", leg.cylinder_in_thigh.radius);
    }
    assert!(m.like_for_like.contains(&"LLE = L.Knee.Lat".to_string()), "{:?}", m.like_for_like);
}

#[test]
fn implausible_and_asymmetric_scale_factors_are_reported_with_their_landmarks() {
    let db = Database::default_database();
    let (mut lm, s) = identity_child(&db);
    // The left knee markers 40 % further apart, the right foot 2.5 times as long.
    let kjc = (lm[&Landmark::new(LandmarkKind::LE, Side::Left)] + lm[&Landmark::new(LandmarkKind::ME, Side::Left)]) / 2.0;
    for k in [LandmarkKind::LE, LandmarkKind::ME] {
        let p = lm.get_mut(&Landmark::new(k, Side::Left)).unwrap();
        *p = kjc + (*p - kjc) * 1.4;
    }
    let calc = lm[&Landmark::new(LandmarkKind::CALC, Side::Right)];
    let mt5 = lm.get_mut(&Landmark::new(LandmarkKind::MT5, Side::Right)).unwrap();
    *mt5 = calc + (*mt5 - calc) * 2.5;
    let m = scale(&db, &lm, &s);
    let w = &m.warnings;
    assert!(
        w.iter().any(|x| x.starts_with("scaling: right foot length (foot, axis X) factor 2.50 is outside 0.5-2.0: CALC-MT5 measures ")),
        "{w:?}"
    );
    assert!(
        w.iter().any(|x| x
            .starts_with("scaling: thigh width (thigh, axis X and Z) differs left to right by more than 15 %: left 1.40 (ME-LE measures ")),
        "{w:?}"
    );
    assert!(scale(&db, &identity_child(&db).0, &s).warnings.is_empty());
}
