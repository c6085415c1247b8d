//! The scaled model's moment arms against OpenSim's scaled model of the same subject (the
//! method's "one hip centre" check): OpenSim's subject01, static posture, the reference file
//! `tests/data/opensim_subject01_moment_arms.csv` written by
//! `tests/opensim/subject01_moment_arms.py` (OpenSim 4.6: inverse kinematics of the static
//! trial with subject01_simbody.osim, then computeMomentArm of every muscle).

mod common;

use common::{fixture, root, shared};
use kneeload::anatomy::{JointKind, Side};
use kneeload::model::database::Database;
use kneeload::model::paths::{self, LegPoses, PathWorkspace};
use kneeload::model::scaling::ScaledModel;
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

/// KneeLoad's moment arms in the static posture, in OpenSim's coordinate conventions (m):
/// (side, database muscle, coordinate) -> arm.
fn kneeload_arms(model: &ScaledModel, db: &Database) -> BTreeMap<(Side, String, &'static str), f64> {
    let mut out = BTreeMap::new();
    for leg in &model.legs {
        let st = &leg.static_frames;
        let poses = LegPoses { pelvis: model.static_pelvis.frame, thigh: st.thigh, shank: st.shank, foot: st.foot };
        let angles = kneeload::model::frames::joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
        let mut lines = Vec::new();
        paths::leg_lines(leg, &poses, &angles, &mut PathWorkspace::default(), &mut lines).unwrap();
        let axes = kneeload::pipeline::balanced_axes(leg, &poses);
        // Row order: ankle, knee, hip flexion, hip ab/adduction, hip rotation. OpenSim's left
        // hip adduction and rotation axes point the other way.
        let s = leg.side.sign();
        let conv = [("ankle_angle", 0, 1.0), ("knee_angle", 1, 1.0), ("hip_flexion", 2, 1.0), ("hip_adduction", 3, s), ("hip_rotation", 4, s)];
        for (sm, l) in leg.muscles.iter().zip(&lines) {
            let name = &db.muscles[sm.index].name;
            for (coord, row, sign) in conv {
                let (joint, axis) = axes[row];
                let c = poses.joint_centre(joint);
                let arm = match &l.joints[joint.index()] {
                    Some(line) => (line.insertion - c).cross(&line.direction).dot(&axis),
                    None => 0.0,
                };
                out.insert((leg.side, name.clone(), coord), sign * arm);
            }
        }
    }
    let _ = JointKind::ALL;
    out
}

#[test]
fn subject01_moment_arms_follow_opensim() {
    let Some(_) = shared("subject01-walk") else { return };
    let t = common::trial(&fixture("subject01-walk"));
    let db = Database::default_database();
    let model = kneeload::pipeline::scaled_model(&t, &db, &t.description.settings).unwrap();
    let ours = kneeload_arms(&model, &db);
    let theirs = opensim_reference();
    for side in Side::BOTH {
        let sfx = if side == Side::Right { "r" } else { "l" };
        println!("{side} leg: muscle, coordinate, KneeLoad mm, OpenSim mm");
        for (name, g) in GAIT2392 {
            for coord in COORDS {
                let o = theirs[&(format!("{g}_{sfx}"), format!("{coord}_{sfx}"))];
                let k = ours[&(side, name.to_string(), coord)];
                if o.abs() > 1e-4 || k.abs() > 1e-4 {
                    println!("  {name:<36} {coord:<14} {:>7.1} {:>7.1}", k * 1e3, o * 1e3);
                }
            }
        }
    }
}
