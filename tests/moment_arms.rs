#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The scaled model's moment arms against OpenSim's scaled model of the same subject (the
//! method's "one hip centre" check): OpenSim's subject01, static posture, the reference file
//! `tests/data/opensim_subject01_moment_arms.csv` written by
//! `tests/opensim/subject01_moment_arms.py` (OpenSim 4.6: inverse kinematics of the static
//! trial with subject01_simbody.osim, then computeMomentArm of every muscle).

mod common;

use common::{fixture, root, shared};
use kneeload::anatomy::Side;
use kneeload::geom::Vec3;
use kneeload::model::database::Database;
use kneeload::model::paths::{self, LegPoses, PathWorkspace};
use kneeload::model::scaling::ScaledModel;
use kneeload::settings::{HipCentreMethod, Settings};
use std::collections::BTreeMap;

/// The study's components and the gait2392 muscle whose geometry each one takes (the
/// database's source notes; the three components gait2392 lacks are left out).
const GAIT2392: [(&str, &str); 39] = [
    ("adductor brevis", "add_brev"),
    ("adductor longus", "add_long"),
    ("adductor magnus anterior-superior", "add_mag1"),
    ("adductor magnus middle", "add_mag2"),
    ("adductor magnus posterior-inferior", "add_mag3"),
    ("biceps femoris long head", "bifemlh"),
    ("biceps femoris short head", "bifemsh"),
    ("extensor digitorum longus", "ext_dig"),
    ("extensor hallucis longus", "ext_hal"),
    ("flexor digitorum longus", "flex_dig"),
    ("flexor hallucis longus", "flex_hal"),
    ("gastrocnemius lateral", "lat_gas"),
    ("gastrocnemius medial", "med_gas"),
    ("gemelli", "gem"),
    ("gluteus maximus inferior", "glut_max3"),
    ("gluteus maximus superior", "glut_max1"),
    ("gluteus medius anterior", "glut_med1"),
    ("gluteus medius posterior", "glut_med3"),
    ("gluteus minimus anterior", "glut_min1"),
    ("gluteus minimus posterior", "glut_min3"),
    ("gracilis", "grac"),
    ("iliacus", "iliacus"),
    ("pectineus", "pect"),
    ("peroneus brevis", "per_brev"),
    ("peroneus longus", "per_long"),
    ("piriformis", "peri"),
    ("psoas", "psoas"),
    ("quadratus femoris", "quad_fem"),
    ("rectus femoris", "rect_fem"),
    ("sartorius", "sar"),
    ("semimembranosus", "semimem"),
    ("semitendinosus", "semiten"),
    ("soleus", "soleus"),
    ("tensor fasciae latae", "tfl"),
    ("tibialis anterior", "tib_ant"),
    ("tibialis posterior", "tib_post"),
    ("vastus intermedius", "vas_int"),
    ("vastus lateralis", "vas_lat"),
    ("vastus medialis", "vas_med"),
];

/// Coordinates compared, OpenSim's names without the side suffix.
const COORDS: [&str; 5] = ["hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle"];

fn opensim_reference() -> BTreeMap<(String, String), f64> {
    let text = std::fs::read_to_string(root().join("tests/data/opensim_subject01_moment_arms.csv")).unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        out.insert((f[0].to_string(), f[1].to_string()), f[2].parse::<f64>().unwrap());
    }
    out
}

/// OpenSim's coordinate axes in the static posture, in the trial's lab frame (unit vectors).
fn opensim_axes() -> BTreeMap<String, Vec3> {
    let text = std::fs::read_to_string(root().join("tests/data/opensim_subject01_axes.csv")).unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let v: Vec<f64> = f[1..4].iter().map(|x| x.parse().unwrap()).collect();
        out.insert(f[0].to_string(), Vec3::new(v[0], v[1], v[2]));
    }
    out
}

/// KneeLoad's moment arms in the static posture, in OpenSim's coordinate conventions (m):
/// (side, database muscle, coordinate) -> arm.
/// `axes` `None`: about the model's own balanced axes (pelvis axes at the hip, the epicondylar
/// and malleolar axes), with OpenSim's sign conventions; `Some`: about OpenSim's coordinate
/// axes of the same posture, through the model's joint centres.
fn kneeload_arms(model: &ScaledModel, db: &Database, axes: Option<&BTreeMap<String, Vec3>>) -> Arms {
    let mut out = BTreeMap::new();
    for leg in &model.legs {
        let st = &leg.static_frames;
        let poses = LegPoses { pelvis: model.static_pelvis.frame, thigh: st.thigh, shank: st.shank, foot: st.foot };
        let angles = kneeload::model::anatomical::joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
        let mut lines = Vec::new();
        paths::leg_lines(leg, &poses, &angles, &mut PathWorkspace::default(), &mut lines).unwrap();
        let own = kneeload::pipeline::balanced_axes(leg, &poses);
        // Row order: ankle, knee, hip flexion, hip ab/adduction, hip rotation. OpenSim's left
        // hip adduction and rotation axes point the other way.
        let s = leg.side.sign();
        let sfx = if leg.side == Side::Right { "r" } else { "l" };
        let conv =
            [("ankle_angle", 0, 1.0), ("knee_angle", 1, 1.0), ("hip_flexion", 2, 1.0), ("hip_adduction", 3, s), ("hip_rotation", 4, s)];
        for (sm, l) in leg.muscles.iter().zip(&lines) {
            let name = &db.muscles[sm.index].name;
            for (coord, row, sign) in conv {
                let (joint, own_axis) = own[row];
                let axis = match axes {
                    Some(a) => a[&format!("{coord}_{sfx}")],
                    None => own_axis * sign,
                };
                let c = poses.joint_centre(joint);
                let arm = match &l.joints[joint.index()] {
                    Some(line) => (line.insertion - c).cross(&line.direction).dot(&axis),
                    None => 0.0,
                };
                out.insert((leg.side, name.clone(), coord), arm);
            }
        }
    }
    out
}

/// Moment arms of both sides: (side, database muscle, coordinate) -> arm, m.
type Arms = BTreeMap<(Side, String, &'static str), f64>;

/// Moment arms of one side: (database muscle, coordinate) -> (KneeLoad, OpenSim), m.
type Pairs = BTreeMap<(&'static str, &'static str), (f64, f64)>;

fn pairs(ours: &Arms, theirs: &BTreeMap<(String, String), f64>, side: Side) -> Pairs {
    let sfx = if side == Side::Right { "r" } else { "l" };
    let mut out = BTreeMap::new();
    for (name, g) in GAIT2392 {
        for coord in COORDS {
            let o = theirs[&(format!("{g}_{sfx}"), format!("{coord}_{sfx}"))];
            let k = ours[&(side, name.to_string(), coord)];
            out.insert((name, coord), (k, o));
        }
    }
    out
}

/// Capacity of the muscles about one coordinate in one direction: Σ F_max,i × arm_i over the
/// muscles whose arm has that sign (N·m), with gait2392's maximal forces for both models.
fn capacity(p: &Pairs, db: &Database, coord: &str, sign: f64, theirs: bool) -> f64 {
    p.iter()
        .filter(|((_, c), _)| *c == coord)
        .map(|((name, _), (k, o))| {
            let arm = if theirs { *o } else { *k };
            let f = db.muscles.iter().find(|m| m.name == *name).unwrap().pcsa_in("gait2392").unwrap() * 100.0;
            if arm * sign > 0.0 { f * arm.abs() } else { 0.0 }
        })
        .sum()
}

/// The share of the main arms (OpenSim's 15 mm or more) within 15 %, the median relative
/// difference, and the two directions' capacities (ours, OpenSim's).
fn compare(p: &Pairs, db: &Database, coord: &str) -> (usize, usize, f64, [(f64, f64); 2]) {
    let main: Vec<(f64, f64)> = p.iter().filter(|((_, c), (_, o))| *c == coord && o.abs() >= 0.015).map(|(_, v)| *v).collect();
    let within = main.iter().filter(|(k, o)| (k - o).abs() <= 0.15 * o.abs()).count();
    let mut d: Vec<f64> = main.iter().map(|(k, o)| ((k - o) / o).abs()).collect();
    d.sort_by(f64::total_cmp);
    let caps = [1.0, -1.0].map(|s| (capacity(p, db, coord, s, false), capacity(p, db, coord, s, true)));
    (within, main.len(), d[d.len() / 2], caps)
}

/// The scaled subject01 model's moment arms about OpenSim's coordinate axes (and, printed, about
/// its own balanced axes) with the hip centre `method`.
fn subject01_arms(method: HipCentreMethod) -> (Database, Arms, Arms) {
    let t = common::trial(&fixture("subject01-walk"));
    let db = Database::default_database();
    let settings = Settings { hip_centre: method, ..t.description.settings.clone() };
    let model = kneeload::pipeline::scaled_model(&t.with_settings(settings.clone()), &db).unwrap();
    let about_theirs = kneeload_arms(&model, &db, Some(&opensim_axes()));
    let about_own = kneeload_arms(&model, &db, None);
    (db, about_theirs, about_own)
}

fn print_comparison(method: HipCentreMethod, db: &Database, p: &Pairs, own: &Pairs, side: Side) {
    println!(
        "{side} leg, hip centre {}: muscle, coordinate, KneeLoad mm about OpenSim's axis, about its own axis, OpenSim mm",
        method.name()
    );
    for ((name, coord), (k, o)) in p {
        if o.abs() > 1e-4 || k.abs() > 1e-4 {
            println!("  {name:<36} {coord:<14} {:>7.1} {:>7.1} {:>7.1}", k * 1e3, own[&(*name, *coord)].0 * 1e3, o * 1e3);
        }
    }
    for (what, pp) in [("about OpenSim's axes", p), ("about the model's own axes", own)] {
        for coord in COORDS {
            let (within, n, median, caps) = compare(pp, db, coord);
            println!(
                "{side} {coord} {what}: {within} of {n} main arms within 15 %, median difference \
                 {:.1} %; capacity + {:.0} vs {:.0} N·m ({:+.1} %), - {:.0} vs {:.0} N·m ({:+.1} %)",
                median * 100.0,
                caps[0].0,
                caps[0].1,
                100.0 * (caps[0].0 / caps[0].1 - 1.0),
                caps[1].0,
                caps[1].1,
                100.0 * (caps[1].0 / caps[1].1 - 1.0)
            );
        }
    }
}

#[test]
fn subject01_hip_moment_arms_follow_opensim() {
    let Some(_) = shared("subject01-walk") else { return };
    let theirs = opensim_reference();
    // With OpenSim's own hip centre (the scaled database's), the scaled geometry is OpenSim's:
    // about the same axes, every direction's capacity within 15 %, the median muscle within
    // 15 %, and at least three quarters of the main arms within 15 %. The knee and ankle are
    // printed, not checked: the model's knee is a hinge at the epicondyles' midpoint and its
    // ankle axis the malleolar axis, where gait2392 has a translating knee and an oblique
    // talocrural axis.
    let (db, about_theirs, about_own) = subject01_arms(HipCentreMethod::ScaledDatabase);
    for side in Side::BOTH {
        let (p, own) = (pairs(&about_theirs, &theirs, side), pairs(&about_own, &theirs, side));
        print_comparison(HipCentreMethod::ScaledDatabase, &db, &p, &own, side);
        for coord in ["hip_flexion", "hip_adduction", "hip_rotation"] {
            let (within, n, median, caps) = compare(&p, &db, coord);
            for (dir, (k, o)) in ["+", "-"].iter().zip(caps) {
                assert!((k / o - 1.0).abs() <= 0.15, "{side} {coord} {dir} capacity {k:.0} vs OpenSim {o:.0} N·m");
            }
            assert!(median <= 0.15, "{side} {coord}: median difference {:.1} %", median * 100.0);
            assert!(4 * within >= 3 * n, "{side} {coord}: {within} of {n} main arms within 15 %");
        }
    }
    // With the default Harrington hip centre (3.8 cm from OpenSim's in this subject, whatever
    // the pelvis map does), the muscles near the hip move with the centre and the flexion and
    // ab/adduction capacities stay within 15 % of OpenSim's; the muscles from the ASIS
    // (sartorius, tensor fasciae latae) lose flexion arm, as they must when the centre moves
    // forward under them.
    let (db, about_theirs, about_own) = subject01_arms(HipCentreMethod::Harrington2007);
    for side in Side::BOTH {
        let (p, own) = (pairs(&about_theirs, &theirs, side), pairs(&about_own, &theirs, side));
        print_comparison(HipCentreMethod::Harrington2007, &db, &p, &own, side);
        for coord in ["hip_flexion", "hip_adduction"] {
            let (_, _, _, caps) = compare(&p, &db, coord);
            for (dir, (k, o)) in ["+", "-"].iter().zip(caps) {
                assert!((k / o - 1.0).abs() <= 0.15, "Harrington: {side} {coord} {dir} capacity {k:.0} vs OpenSim {o:.0} N·m");
            }
        }
    }
}

#[test]
fn a_subject_identical_to_the_database_keeps_every_moment_arm() {
    // The database's own landmarks as the subject's static trial, the hip centre the scaled
    // database's (the pelvis map is then the identity) or given as landmarks: every moment arm
    // of the scaled model about every balanced axis equals the database's own, computed on the
    // database's unscaled geometry in its reference posture.
    let db = Database::default_database();
    let lm = kneeload::model::scaling::database_landmarks(&db);
    // The database scaled onto its own landmarks, with the hip centre found by `method`.
    let identity = |method: HipCentreMethod| {
        let s = Settings { hip_centre: method, ..Default::default() };
        let pairs = kneeload::model::landmarks::LandmarkPairs::on_bone("db", &lm, &db);
        kneeload::model::scaling::scale_model(&pairs, db.body_mass_kg.unwrap(), &db, &s).unwrap()
    };
    let reference = kneeload_arms(&identity(HipCentreMethod::Landmarks), &db, None);
    for method in [HipCentreMethod::ScaledDatabase, HipCentreMethod::Landmarks] {
        let m = identity(method);
        assert!(
            (m.pelvis_map.linear - nalgebra::Matrix3::identity()).norm() < 1e-12 && m.pelvis_map.offset.norm() < 1e-15,
            "{method:?}: {:?}",
            m.pelvis_map
        );
        let arms = kneeload_arms(&m, &db, None);
        // The database's own moment arms, straight from its file: points placed by the
        // reference posture, about its own joint centres and axes.
        for ((side, name, coord), arm) in &arms {
            assert!((arm - reference[&(*side, name.clone(), *coord)]).abs() < 1e-12, "{method:?} {side} {name} {coord}");
        }
        let right_psoas_flexion = arms[&(Side::Right, "psoas".to_string(), "hip_flexion")];
        assert!((right_psoas_flexion - database_arm(&db, "psoas")).abs() < 1e-12, "{right_psoas_flexion}");
    }
}

/// Psoas's hip flexion moment arm on the database's own geometry (reference posture, pelvis Z
/// axis through the database's hip centre): its last pelvic point to its first femoral point.
fn database_arm(db: &Database, name: &str) -> f64 {
    let m = db.muscles.iter().find(|m| m.name == name).unwrap();
    let place =
        |p: &kneeload::model::database::DbPathPoint| db.reference_posture.pose(p.segment).point_to_parent(&kneeload::geom::v3(p.point));
    let k = m.path.iter().rposition(|p| p.segment == kneeload::anatomy::SegmentKind::Pelvis).unwrap();
    let (o, i) = (place(&m.path[k]), place(&m.path[k + 1]));
    let hjc = db
        .landmark(kneeload::anatomy::Landmark::new(kneeload::anatomy::LandmarkKind::HJC, Side::Right))
        .map(|(seg, p)| db.reference_posture.pose(seg).point_to_parent(&p))
        .unwrap();
    // The database pelvis frame's Z axis (ASIS to ASIS).
    let lm = kneeload::model::scaling::database_landmarks(db);
    let z = (lm[&kneeload::anatomy::Landmark::new(kneeload::anatomy::LandmarkKind::ASIS, Side::Right)]
        - lm[&kneeload::anatomy::Landmark::new(kneeload::anatomy::LandmarkKind::ASIS, Side::Left)])
        .normalize();
    (i - hjc).cross(&(o - i).normalize()).dot(&z)
}
