#![cfg(not(target_arch = "wasm32"))] // reads files
//! The default musculoskeletal database (crate/data/gait2392-kneeload.json, embedded): its
//! content, geometry and the refusal of malformed databases (method.md §5-§7). Its converter
//! from OpenSim gait2392 is tested with the converter (crate/convert/tests/gait2392.rs).

mod common;

use common::{shared_path as shared, skip};
use kneeload::Error;
use kneeload::anatomy::{Landmark, LandmarkKind, SegmentKind, Side};
use kneeload::geom::{Vec3, v3};
use kneeload::model::database::{DEFAULT_DATABASE_JSON, Database, DbMuscle};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// method.md §6 PCSA table (Brand et al. 1982, as listed by the study), cm², with the study's
/// names as in the mapping table (model.md abbreviates "ant.-sup." and "post.-inf.").
#[allow(clippy::approx_constant)] // 6.28 cm² is a PCSA, not tau
const PCSA: [(&str, f64); 42] = [
    ("adductor brevis", 8.88),
    ("adductor longus", 7.91),
    ("adductor magnus anterior-superior", 8.66),
    ("adductor magnus middle", 8.66),
    ("adductor magnus posterior-inferior", 8.66),
    ("biceps femoris long head", 9.89),
    ("biceps femoris short head", 7.24),
    ("extensor digitorum longus", 2.85),
    ("extensor hallucis longus", 2.88),
    ("flexor digitorum longus", 1.96),
    ("flexor hallucis longus", 2.90),
    ("gastrocnemius lateral", 7.73),
    ("gastrocnemius medial", 9.88),
    ("gemelli", 6.44),
    ("gluteus maximus inferior", 25.065),
    ("gluteus maximus superior", 25.065),
    ("gluteus medius anterior", 14.54),
    ("gluteus medius posterior", 14.54),
    ("gluteus minimus anterior", 8.43),
    ("gluteus minimus posterior", 8.43),
    ("gracilis", 5.02),
    ("iliacus", 12.54),
    ("obturator externus", 3.22),
    ("obturator internus", 9.99),
    ("pectineus", 7.50),
    ("peroneus brevis", 2.97),
    ("peroneus longus", 4.61),
    ("piriformis", 8.66),
    ("psoas", 10.98),
    ("quadratus femoris", 7.67),
    ("rectus femoris", 9.03),
    ("sartorius", 4.17),
    ("semimembranosus", 9.96),
    ("semitendinosus", 7.99),
    ("soleus", 15.08),
    ("tensor fasciae latae", 8.23),
    ("tibialis anterior", 6.28),
    ("tibialis posterior", 3.41),
    ("vastus intermedius", 9.03),
    ("vastus lateralis", 17.76),
    ("vastus medialis", 7.02),
    ("vastus medialis oblique", 7.02),
];

/// The 14 knee-crossing components of the study and their 7 distal attachment sites.
const KNEE_SITES: [(&str, &str); 14] = [
    ("rectus femoris", "quadriceps tendon"),
    ("vastus lateralis", "quadriceps tendon"),
    ("vastus medialis", "quadriceps tendon"),
    ("vastus intermedius", "quadriceps tendon"),
    ("vastus medialis oblique", "quadriceps tendon"),
    ("biceps femoris long head", "biceps femoris"),
    ("biceps femoris short head", "biceps femoris"),
    ("semimembranosus", "semimembranosus"),
    ("semitendinosus", "semitendinosus"),
    ("gastrocnemius medial", "gastrocnemii"),
    ("gastrocnemius lateral", "gastrocnemii"),
    ("gracilis", "pes anserinus"),
    ("sartorius", "pes anserinus"),
    ("tensor fasciae latae", "iliotibial tract"),
];

const QUADRICEPS: [&str; 5] = ["rectus femoris", "vastus lateralis", "vastus medialis", "vastus intermedius", "vastus medialis oblique"];
const HAMSTRINGS: [&str; 4] = ["biceps femoris long head", "biceps femoris short head", "semimembranosus", "semitendinosus"];

fn db() -> Database {
    Database::default_database()
}

fn muscle<'a>(db: &'a Database, name: &str) -> &'a DbMuscle {
    db.muscles.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no muscle {name}"))
}

/// A landmark in the pelvis frame, reference posture.
fn lm(db: &Database, name: &str) -> Vec3 {
    let (seg, p) = db.landmark(Landmark::from_name(name).unwrap()).unwrap_or_else(|| panic!("no landmark {name}"));
    db.reference_posture.pose(seg).point_to_parent(&p)
}

/// A database point in the pelvis frame, reference posture.
fn in_pelvis(db: &Database, seg: SegmentKind, p: [f64; 3]) -> Vec3 {
    db.reference_posture.pose(seg).point_to_parent(&v3(p))
}

// ---------------------------------------------------------------- content ----

#[test]
fn embedded_default_validates_and_has_the_42_study_components_with_their_pcsa() {
    let db = db();
    assert_eq!(db.muscles.len(), 42);
    let table: BTreeMap<&str, f64> = PCSA.iter().copied().collect();
    assert_eq!(table.len(), 42);
    for m in &db.muscles {
        let want = table.get(m.name.as_str()).unwrap_or_else(|| panic!("{} is not one of the study's components", m.name));
        assert_eq!(m.pcsa_cm2, *want, "{}", m.name);
        assert!(!m.short.is_empty() && !m.group.is_empty() && !m.source.is_empty(), "{}", m.name);
    }
    let shorts: std::collections::BTreeSet<&str> = db.muscles.iter().map(|m| m.short.as_str()).collect();
    assert_eq!(shorts.len(), 42, "short labels are unique");
    assert!(
        db.credits
            .iter()
            .any(|c| c.contains("CC BY 3.0") && c.contains("gait2392") && c.contains("Delp") && c.contains("Anderson & Pandy"))
    );
    assert!(db.credits.iter().any(|c| c.contains("opensim-models commit 20a888b9655e73fb84963d6e03eee3752cf6074b")));
    assert!(db.credits.iter().any(|c| c.contains("Brand") && c.contains("1982")));
}

#[test]
fn pcsa_table_is_model_md_s() {
    let Some(md) = shared("docs/model.md") else { return skip("the PCSA table against model.md") };
    let text = std::fs::read_to_string(md).unwrap();
    let section = &text[text.find("PCSA, cm2").expect("model.md PCSA table")..];
    let mut parsed = BTreeMap::new();
    for line in section.lines().skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        for pair in cells.chunks(2) {
            if let [name, value] = pair
                && let Ok(v) = value.parse::<f64>()
            {
                let name = name.replace("ant.-sup.", "anterior-superior").replace("post.-inf.", "posterior-inferior");
                parsed.insert(name, v);
            }
        }
    }
    let ours: BTreeMap<String, f64> = PCSA.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    assert_eq!(parsed, ours);
}

#[test]
fn component_names_are_the_mapping_table_s() {
    let Some(csv) = shared("data/mapping_42_components.csv") else { return skip("the names against the mapping table") };
    let mut r = csv::Reader::from_path(csv).unwrap();
    let names: Vec<String> = r.records().map(|rec| rec.unwrap()[0].to_string()).collect();
    let ours: Vec<String> = db().muscles.iter().map(|m| m.name.clone()).collect();
    assert_eq!(ours, names, "same names, in the mapping table's order");
}

#[test]
fn every_study_landmark_of_the_right_leg_and_pelvis_is_present_on_its_segment() {
    let db = db();
    let needed: Vec<Landmark> =
        Landmark::study29().into_iter().filter(|l| l.side != Some(Side::Left) || l.kind.segment() == SegmentKind::Pelvis).collect();
    assert_eq!(needed.len(), 17);
    for l in needed.iter().chain(&[Landmark::new(LandmarkKind::HJC, Side::Right)]) {
        let (seg, _) = db.landmark(*l).unwrap_or_else(|| panic!("{l} missing"));
        assert_eq!(seg, l.kind.segment(), "{l}");
        let d = db.landmarks.iter().find(|d| d.name == l.name()).unwrap();
        assert!(d.source.len() > 20, "{l} has a source note");
    }
    assert_eq!(db.landmarks.len(), 18);
}

#[test]
fn the_three_added_components_exist_and_say_they_were_derived() {
    let db = db();
    for name in ["obturator externus", "obturator internus", "vastus medialis oblique"] {
        let m = muscle(&db, name);
        assert!(m.source.starts_with("Derived: gait2392 has no"), "{name}: {}", m.source);
    }
    // method.md §6: obturator externus pelvis -> thigh with two thigh vias; obturator internus
    // shares the gemelli's insertion; VMO ends at the tibial tuberosity with the other quadriceps.
    let oe = muscle(&db, "obturator externus");
    let segs: Vec<SegmentKind> = oe.path.iter().map(|p| p.segment).collect();
    assert_eq!(segs, [SegmentKind::Pelvis, SegmentKind::Thigh, SegmentKind::Thigh, SegmentKind::Thigh]);
    assert_eq!(muscle(&db, "obturator internus").path.last(), muscle(&db, "gemelli").path.last());
    let vmo = muscle(&db, "vastus medialis oblique");
    assert_eq!(vmo.path.last(), muscle(&db, "vastus medialis").path.last());
    assert_eq!(vmo.wrap, muscle(&db, "vastus medialis").wrap);
}

#[test]
fn the_knee_crossing_components_carry_the_study_s_seven_distal_sites() {
    let db = db();
    for (name, site) in KNEE_SITES {
        assert_eq!(muscle(&db, name).distal_site.as_deref(), Some(site), "{name}");
    }
    let with_site = db.muscles.iter().filter(|m| m.distal_site.is_some()).count();
    assert_eq!(with_site, 14);
    for m in &db.muscles {
        let quad = QUADRICEPS.contains(&m.name.as_str());
        assert_eq!(m.wrap.is_some(), quad, "{}: only the quadriceps wrap over the patellar cylinder", m.name);
    }
}

// ---------------------------------------------------------------- geometry ----

/// In the reference posture (upright, knee extended) the pelvis frame's axes are the limb's
/// anatomical directions: X anterior, Y superior, Z right (lateral for this right leg).
#[test]
fn reference_posture_lines_of_action_make_anatomical_sense() {
    let db = db();
    let kjc = (lm(&db, "RLE") + lm(&db, "RME")) / 2.0;
    // The patellar cylinder of method.md §7 at the default k = 0.5.
    let (le, me) = (lm(&db, "RLE"), lm(&db, "RME"));
    let radius = 0.5 * (le - me).norm();
    let axis = (le - me).normalize();
    let from_axis = |p: &Vec3| {
        let d = p - me;
        (d - axis * axis.dot(&d)).norm()
    };
    for name in QUADRICEPS {
        let m = muscle(&db, name);
        let ins = in_pelvis(&db, m.path.last().unwrap().segment, m.path.last().unwrap().point);
        assert!(ins.x > kjc.x + 0.02, "{name}: insertion anterior to the knee");
        assert!(ins.y < kjc.y, "{name}: insertion below the knee");
        // The effective origin at the knee (last point proximal to the shank) is outside the
        // patellar cylinder, as the wrap requires.
        let eo = m.path.iter().rev().find(|p| p.segment <= SegmentKind::Thigh).unwrap();
        let eo_p = in_pelvis(&db, eo.segment, eo.point);
        assert!(from_axis(&eo_p) > 1.2 * radius, "{name}: effective origin {:.1} mm from the axis", from_axis(&eo_p) * 1e3);
        assert!(m.path.iter().all(|p| p.active.is_none()), "{name}: condylar vias dropped");
    }
    for name in HAMSTRINGS {
        let m = muscle(&db, name);
        let first_shank = m.path.iter().find(|p| p.segment == SegmentKind::Shank).unwrap();
        let p = in_pelvis(&db, SegmentKind::Shank, first_shank.point);
        assert!(p.x < kjc.x - 0.015, "{name}: effective insertion posterior to the knee");
    }
    // Medial and lateral hamstrings on their sides.
    let side_of = |name: &str| in_pelvis(&db, SegmentKind::Shank, muscle(&db, name).path.last().unwrap().point).z - kjc.z;
    assert!(side_of("biceps femoris long head") > 0.02 && side_of("semimembranosus") < -0.01);
    for (name, _) in KNEE_SITES {
        let m = muscle(&db, name);
        if let Some(p) = m.path.iter().find(|p| p.segment == SegmentKind::Shank) {
            let d = (in_pelvis(&db, SegmentKind::Shank, p.point) - kjc).norm();
            assert!(d < 0.10, "{name}: effective insertion {:.1} cm from the knee centre", d * 100.0);
        } else {
            // The gastrocnemii cross the knee from the femoral condyles, posteriorly.
            let p = m.path.iter().rev().find(|p| p.segment == SegmentKind::Thigh).unwrap();
            let q = in_pelvis(&db, SegmentKind::Thigh, p.point);
            assert!((q - kjc).norm() < 0.05 && q.x < kjc.x - 0.015, "{name}: femoral attachment behind the knee");
        }
    }
    // Tibialis anterior runs in front of the ankle, soleus and the gastrocnemii behind it.
    let ajc = (lm(&db, "RLM") + lm(&db, "RMM")) / 2.0;
    let x_of_first_foot = |name: &str| {
        in_pelvis(&db, SegmentKind::Foot, muscle(&db, name).path.iter().find(|p| p.segment == SegmentKind::Foot).unwrap().point).x
    };
    assert!(x_of_first_foot("tibialis anterior") > ajc.x + 0.03);
    assert!(x_of_first_foot("soleus") < ajc.x - 0.03 && x_of_first_foot("gastrocnemius medial") < ajc.x - 0.03);
    // VMO pulls from medial: its origin is medial of vastus medialis' last femoral point.
    let vmo_o = in_pelvis(&db, SegmentKind::Thigh, muscle(&db, "vastus medialis oblique").path[0].point);
    assert!(vmo_o.z < kjc.z - 0.02 && vmo_o.y > kjc.y && vmo_o.y < kjc.y + 0.1);
}

#[test]
fn conditional_vias_use_the_clinical_sign_convention() {
    let db = db();
    // gait2392's hamstring and gastrocnemius wrapping vias are active near full extension, so
    // in flexion-positive degrees their ranges hold 0 and end at a positive flexion.
    for (name, max) in [
        ("semimembranosus", 32.0),
        ("semitendinosus", 19.0),
        ("gracilis", 25.0),
        ("gastrocnemius medial", 45.0),
        ("gastrocnemius lateral", 45.0),
    ] {
        let r = muscle(&db, name).path.iter().find_map(|p| p.active).unwrap();
        assert_eq!((r.joint.name(), r.min_deg, r.max_deg), ("knee", -10.0, max), "{name}");
    }
    // Iliopsoas' brim via: hip flexion -90 to 45 deg, same sign as hip_flexion_r.
    for name in ["iliacus", "psoas"] {
        let r = muscle(&db, name).path.iter().find_map(|p| p.active).unwrap();
        assert_eq!(r.joint.name(), "hip");
        assert!((r.min_deg + 90.0).abs() < 0.001 && (r.max_deg - 45.0).abs() < 0.001, "{name}: {r:?}");
    }
}

#[test]
fn landmarks_lie_where_anatomy_puts_them_with_adult_dimensions() {
    let db = db();
    let d = |a: &str, b: &str| (lm(&db, a) - lm(&db, b)).norm();
    let kjc = (lm(&db, "RLE") + lm(&db, "RME")) / 2.0;
    let tt = lm(&db, "RTT");
    assert!(
        tt.x > kjc.x + 0.02 && tt.y < kjc.y - 0.03 && tt.y > kjc.y - 0.10,
        "TT anterior and distal of the epicondyle midpoint: {tt:?} vs {kjc:?}"
    );
    let gt = lm(&db, "RGT");
    let hjc = lm(&db, "RHJC");
    assert!(gt.z > hjc.z + 0.04 && gt.z < hjc.z + 0.09 && (gt.y - hjc.y).abs() < 0.04, "GT lateral of the hip centre, near its level");
    let fh = lm(&db, "RFH");
    assert!(fh.z > kjc.z + 0.03 && fh.y < kjc.y && fh.x < tt.x, "fibular head lateral, below the knee, behind the TT");
    assert!(lm(&db, "RPSIS").x < lm(&db, "RASIS").x - 0.12 && lm(&db, "RPSIS").y > hjc.y);
    assert_eq!(lm(&db, "LPSIS").z, -lm(&db, "RPSIS").z);
    assert!(lm(&db, "RCALC").x < lm(&db, "RMM").x && lm(&db, "RMT1").z < lm(&db, "RMT5H").z && lm(&db, "RNT").z < lm(&db, "RMT5").z);
    // Adult (gait2392 is a ~1.8 m adult) dimensions, m.
    for (a, b, lo, hi) in [
        ("RLE", "RME", 0.07, 0.12),     // epicondylar width (bone)
        ("RLM", "RMM", 0.06, 0.11),     // malleolar width
        ("RGT", "RLE", 0.33, 0.48),     // thigh length
        ("RTT", "RMM", 0.27, 0.40),     // shank length
        ("RASIS", "LASIS", 0.20, 0.30), // pelvis width
        ("RASIS", "RPSIS", 0.13, 0.20), // pelvis depth
        ("RCALC", "RMT5", 0.06, 0.12),  // heel to 5th metatarsal base
        ("RNT", "RMT5", 0.06, 0.10),    // midfoot width
        ("RMT1", "RMT5H", 0.06, 0.10),  // forefoot width
    ] {
        let v = d(a, b);
        assert!(v > lo && v < hi, "{a}-{b} = {:.1} cm", v * 100.0);
    }
    let foot_len = (lm(&db, "RCALC") - (lm(&db, "RMT1") + lm(&db, "RMT5H")) / 2.0).norm();
    assert!(foot_len > 0.14 && foot_len < 0.22, "heel to metatarsal heads {:.1} cm", foot_len * 100.0);
}

// -------------------------------------------------------- malformed files ----

fn default_value() -> Value {
    serde_json::from_str(DEFAULT_DATABASE_JSON).unwrap()
}

fn index_of(v: &Value, list: &str, name: &str) -> usize {
    v[list].as_array().unwrap().iter().position(|m| m["name"] == name).unwrap()
}

/// The JSON path and message of the error reading `v` (pretty-printed as the converter does).
fn error_of(v: &Value) -> (String, String, String) {
    let text = serde_json::to_string_pretty(v).unwrap();
    match Database::from_json(&text, "edited.json") {
        Err(Error::Database { file, path, message }) => (file, path, message),
        other => panic!("expected a database error, got {other:?}"),
    }
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(v: &Value, needle: &str) -> usize {
    serde_json::to_string_pretty(v).unwrap().lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn a_non_positive_pcsa_is_reported_at_its_path() {
    let mut v = default_value();
    v["muscles"][3]["pcsa_cm2"] = json!(-2.5);
    let (file, path, message) = error_of(&v);
    assert_eq!(file, "edited.json");
    assert_eq!(path, "muscles[3].pcsa_cm2");
    assert_eq!(message, "-2.5 is out of range; expected more than 0 and at most 500 cm²");
}

#[test]
fn a_wrong_segment_name_is_reported_with_the_expected_names() {
    let mut v = default_value();
    v["muscles"][7]["path"][1]["segment"] = json!("tibia");
    let (_, path, message) = error_of(&v);
    assert_eq!(path, "muscles[7].path[1].segment");
    let line = line_of(&v, "\"tibia\"");
    let col = serde_json::to_string_pretty(&v).unwrap().lines().nth(line - 1).unwrap().find("\"tibia\"").unwrap() + "\"tibia\"".len();
    assert_eq!(message, format!("\"tibia\" is not one of pelvis, thigh, shank, foot (line {line}, column {col})"));
}

#[test]
fn a_path_running_distal_to_proximal_is_refused() {
    let mut v = default_value();
    let i = index_of(&v, "muscles", "soleus");
    v["muscles"][i]["path"].as_array_mut().unwrap().reverse();
    let (_, path, message) = error_of(&v);
    assert_eq!(path, format!("muscles[{i}].path[1].segment"));
    assert_eq!(message, "muscle \"soleus\": the path must run proximal to distal, but a shank point follows a foot point");
}

#[test]
fn a_conditional_origin_is_refused() {
    let mut v = default_value();
    let i = index_of(&v, "muscles", "semimembranosus");
    v["muscles"][i]["path"][0]["active"] = json!({"joint": "knee", "min_deg": 0.0, "max_deg": 30.0});
    let (_, path, message) = error_of(&v);
    assert_eq!(path, format!("muscles[{i}].path[0].active"));
    assert_eq!(message, "the origin and insertion cannot be conditional; only via points can");
}

#[test]
fn a_missing_required_landmark_is_named() {
    let mut v = default_value();
    let i = index_of(&v, "landmarks", "RMT5H");
    v["landmarks"].as_array_mut().unwrap().remove(i);
    let (_, path, message) = error_of(&v);
    assert_eq!(path, "landmarks");
    assert_eq!(message, "landmark RMT5H is required to build the segment frames and is missing");
}

#[test]
fn an_unknown_field_is_refused() {
    let mut v = default_value();
    v["muscles"][5]["colour"] = json!("red");
    let (_, path, message) = error_of(&v);
    assert_eq!(path, "muscles[5]", "the path of the object the field is in");
    let line = line_of(&v, "\"colour\"");
    assert!(
        message.starts_with(
            "\"colour\" is not a field here; the fields are name, short, group, pcsa_cm2, belly_segment, wrap, distal_site, path, source"
        ) && message.ends_with(&format!("(line {line}, column 14)")),
        "{message}"
    );
}

#[test]
fn a_left_limb_landmark_and_a_landmark_on_the_wrong_segment_are_refused() {
    let mut v = default_value();
    let i = index_of(&v, "landmarks", "RGT");
    v["landmarks"][i]["name"] = json!("LGT");
    let (_, path, message) = error_of(&v);
    assert_eq!(path, format!("landmarks[{i}].name"));
    assert_eq!(message, "\"LGT\" is a left-limb landmark; the database describes the right leg (the left is its mirror)");

    let mut v = default_value();
    let i = index_of(&v, "landmarks", "RTT");
    v["landmarks"][i]["segment"] = json!("thigh");
    let (_, path, message) = error_of(&v);
    assert_eq!(path, format!("landmarks[{i}].segment"));
    assert_eq!(message, "RTT is fixed to the shank, found \"thigh\"");
}

#[test]
fn a_patellar_wrap_on_a_muscle_that_does_not_reach_the_shank_from_above_is_refused() {
    let mut v = default_value();
    let i = index_of(&v, "muscles", "soleus");
    v["muscles"][i]["wrap"] = json!("patellar_cylinder");
    let (_, path, message) = error_of(&v);
    assert_eq!(path, format!("muscles[{i}].wrap"));
    assert_eq!(message, "muscle \"soleus\": the patellar cylinder needs a path from the pelvis or thigh to the shank");
}

#[test]
fn a_wrong_format_version_and_a_duplicated_muscle_are_refused() {
    let mut v = default_value();
    v["format_version"] = json!(2);
    let (_, path, message) = error_of(&v);
    assert_eq!((path.as_str(), message.as_str()), ("format_version", "expected 1, found 2 (this build reads version 1)"));

    let mut v = default_value();
    v["muscles"][10]["name"] = v["muscles"][9]["name"].clone();
    let (_, path, message) = error_of(&v);
    assert_eq!(path, "muscles[10].name");
    assert_eq!(message, "muscle \"flexor digitorum longus\" is listed twice");
}

#[test]
fn the_committed_file_is_the_pretty_form_the_converter_writes() {
    // Editing tools may reformat; the committed file must be exactly `to_json` of itself.
    assert_eq!(db().to_json(), DEFAULT_DATABASE_JSON);
}

#[test]
fn the_marker_set_sits_one_marker_radius_and_the_skin_off_the_bony_landmarks() {
    // gait2392's virtual knee and ankle markers lie 9-15 mm outside the epicondyles and
    // malleoli located on the meshes, 12 mm on average: a 14 mm marker's radius plus 5 mm of
    // skin, the method's defaults for skin markers (settings.markers).
    let db = db();
    let m = |n: &str| db.marker_in_pelvis(n).unwrap_or_else(|| panic!("marker {n}"));
    let mut sum = 0.0;
    for (marker, bone, lateral) in
        [("R.Knee.Lat", "RLE", 1.0), ("R.Knee.Med", "RME", -1.0), ("R.Ankle.Lat", "RLM", 1.0), ("R.Ankle.Med", "RMM", -1.0)]
    {
        let off = (m(marker).z - lm(&db, bone).z) * lateral;
        assert!((0.008..=0.016).contains(&off), "{marker} lies {:.1} mm outside {bone}", off * 1e3);
        sum += off;
    }
    assert!((sum / 4.0 - 0.012).abs() < 0.001, "mean offset {:.1} mm", sum / 4.0 * 1e3);
    // Left-limb labels mirror the right's; pelvic markers are their own; others are unknown.
    let (l, r) = (m("L.Heel"), m("R.Heel"));
    assert_eq!((l.x, l.y, l.z), (r.x, r.y, -r.z));
    assert!(m("L.ASIS").z < 0.0 && m("R.ASIS").z > 0.0);
    assert_eq!(db.marker_in_pelvis("L.Sternum"), None);
    assert_eq!(db.marker_in_pelvis("LKNE"), None);
}

#[test]
fn every_muscle_has_a_pcsa_in_every_strength_set_with_its_source() {
    let db = db();
    assert_eq!(db.strength_set_names(), ["study", "gait2392", "rajagopal2016"]);
    for m in &db.muscles {
        for set in db.strength_set_names() {
            let v = m.pcsa_in(set).unwrap();
            assert!(v > 0.5 && v < 120.0, "{} {set}: {v} cm²", m.name);
        }
        for v in m.strength.values() {
            assert!(!v.source.is_empty());
        }
    }
    // gait2392's maximal forces at 1 MPa, and Rajagopal et al.'s PCSA.
    let soleus = muscle(&db, "soleus");
    assert_eq!(soleus.pcsa_in("gait2392"), Some(35.49));
    assert_eq!(soleus.pcsa_in("rajagopal2016"), Some(103.247));
    // Vastus medialis shared with the oblique part in the study's proportion (half each).
    assert_eq!(muscle(&db, "vastus medialis").pcsa_in("gait2392"), muscle(&db, "vastus medialis oblique").pcsa_in("gait2392"));
    assert_eq!(muscle(&db, "vastus medialis").pcsa_in("gait2392"), Some(6.47));
    // A gluteal part takes its middle part's share in proportion: 819 + 573 * 819 / (819 + 653).
    let expected = ((819.0 + 573.0 * 819.0 / (819.0 + 653.0)) / 100.0 * 1000.0_f64).round() / 1000.0;
    assert_eq!(muscle(&db, "gluteus medius anterior").pcsa_in("gait2392"), Some(expected));
    assert!(
        muscle(&db, "obturator internus").strength["gait2392"].source.starts_with("not in the source: the study's PCSA 9.99 cm² times ")
    );
    assert_eq!(db.body_mass_kg, Some(75.1646));
}

#[test]
fn bad_strength_values_and_markers_are_reported_at_their_paths() {
    let mut v = default_value();
    v["muscles"][2]["strength"]["gait2392"]["pcsa_cm2"] = json!(0.0);
    assert_eq!(error_of(&v).1, "muscles[2].strength.gait2392.pcsa_cm2");
    assert_eq!(error_of(&v).2, "0 is out of range; expected more than 0 and at most 500 cm²");
    let mut v = default_value();
    v["muscles"][4]["strength"].as_object_mut().unwrap().remove("rajagopal2016");
    assert_eq!(error_of(&v).1, "muscles[4].strength");
    assert_eq!(error_of(&v).2, "muscle \"adductor magnus posterior-inferior\" has no value for strength set \"rajagopal2016\"");
    let mut v = default_value();
    v["muscles"][0]["strength"]["mine"] = json!({"pcsa_cm2": 3.0, "source": "x"});
    assert_eq!(error_of(&v).1, "muscles[0].strength.mine");
    assert_eq!(error_of(&v).2, "\"mine\" is not listed in strength_sets");
    let mut v = default_value();
    v["strength_sets"][0]["name"] = json!("study");
    assert_eq!(error_of(&v).1, "strength_sets[0].name");
    let mut v = default_value();
    let first = v["marker_set"]["markers"][0].clone();
    v["marker_set"]["markers"].as_array_mut().unwrap().push(first);
    assert_eq!(error_of(&v).1, "marker_set.markers[19].name");
    assert_eq!(error_of(&v).2, "marker R.ASIS is listed twice");
    let mut v = default_value();
    v["body_mass_kg"] = json!(-75.0);
    assert_eq!((error_of(&v).1, error_of(&v).2), ("body_mass_kg".to_string(), "-75 is out of range; expected 5 to 250 kg".to_string()));
}

#[test]
fn an_unknown_strength_set_and_a_database_without_a_mass_are_refused_by_name() {
    let t = kneeload::files::load_trial_path(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/demo-child")).unwrap();
    let db = db();
    let s = kneeload::settings::Settings { muscle_strength: "brand".into(), ..t.description.settings.clone() };
    let e = kneeload::pipeline::run(&t.with_settings(s.clone()), &db, Default::default()).unwrap_err().to_string();
    assert_eq!(
        e,
        "settings.muscle_strength: \"brand\" is not a strength set of database \
         gait2392 (KneeLoad default) (expected one of: study, gait2392, rajagopal2016)"
    );
    let mut no_mass = db.clone();
    no_mass.body_mass_kg = None;
    let e = kneeload::pipeline::run(&t, &no_mass, Default::default()).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "settings.pcsa_scaling = body_mass needs the database's body mass, and database gait2392 (KneeLoad default) has no body_mass_kg"
        ),
        "{e}"
    );
    let s = kneeload::settings::Settings { pcsa_scaling: kneeload::settings::PcsaScaling::Transverse, ..t.description.settings.clone() };
    assert!(kneeload::pipeline::run(&t.with_settings(s.clone()), &no_mass, Default::default()).is_ok());
}

/// Every number of a database file within its range (`--model FILE`, the page's database):
/// the path, the value and the range, as the settings' messages give them.
#[test]
fn numbers_out_of_range_are_refused_at_their_path() {
    let check = |edit: &dyn Fn(&mut Value), want_path: &str, want: &str| {
        let mut v = default_value();
        edit(&mut v);
        let (_, path, message) = error_of(&v);
        assert_eq!((path.as_str(), message.as_str()), (want_path, want));
    };
    check(&|v| v["body_mass_kg"] = json!(0), "body_mass_kg", "0 is out of range; expected 5 to 250 kg");
    check(
        &|v| v["muscles"][3]["pcsa_cm2"] = json!(2500),
        "muscles[3].pcsa_cm2",
        "2500 is out of range; expected more than 0 and at most 500 cm²",
    );
    check(
        &|v| v["muscles"][3]["strength"]["gait2392"]["pcsa_cm2"] = json!(0),
        "muscles[3].strength.gait2392.pcsa_cm2",
        "0 is out of range; expected more than 0 and at most 500 cm²",
    );
    // The patellar ligament's insertion offset in mm instead of m.
    check(
        &|v| v["patella"]["ligament_insertion_offset_m"][1] = json!(32.9),
        "patella.ligament_insertion_offset_m[1]",
        "32.9 is out of range; expected -0.1 to 0.1 m",
    );
    // A point in mm instead of m.
    check(
        &|v| v["muscles"][3]["path"][0]["point"][1] = json!(-120.5),
        "muscles[3].path[0].point",
        "a coordinate of -120.5 is out of range; expected -1 to 1 m from the segment frame's origin",
    );
    check(
        &|v| v["landmarks"][0]["point"][0] = json!(1.5),
        "landmarks[0].point",
        "a coordinate of 1.5 is out of range; expected -1 to 1 m from the segment frame's origin",
    );
    check(
        &|v| v["marker_set"]["markers"][0]["point"][2] = json!(-30),
        "marker_set.markers[0].point",
        "a coordinate of -30 is out of range; expected -1 to 1 m from the segment frame's origin",
    );
    check(
        &|v| v["reference_posture"]["foot"]["origin"][1] = json!(-933.8),
        "reference_posture.foot.origin",
        "-933.8 is out of range; expected -2 to 2 m",
    );
    let (i, j) = {
        let v = default_value();
        let muscles = v["muscles"].as_array().unwrap();
        muscles
            .iter()
            .enumerate()
            .find_map(|(i, m)| m["path"].as_array().unwrap().iter().position(|p| p.get("active").is_some()).map(|j| (i, j)))
            .unwrap()
    };
    check(
        &|v| v["muscles"][i]["path"][j]["active"]["max_deg"] = json!(400),
        &format!("muscles[{i}].path[{j}].active.max_deg"),
        "400 is out of range; expected -180 to 180 deg",
    );
    check(&|v| v["muscles"][i]["path"][j]["active"]["min_deg"] = json!(170), &format!("muscles[{i}].path[{j}].active"), &{
        let v = default_value();
        format!("expected min_deg < max_deg, found 170 and {}", v["muscles"][i]["path"][j]["active"]["max_deg"].as_f64().unwrap())
    });
}

#[test]
fn a_database_written_before_the_ligament_insertion_loads_with_the_ligament_at_the_quadriceps_point() {
    // Files saved before the offset existed (a what-if's whatif_database.json) keep their
    // meaning: the ligament inserting where the quadriceps do.
    let mut v = default_value();
    let p = v["patella"].as_object_mut().unwrap();
    p.remove("ligament_insertion_offset_m");
    p.remove("ligament_insertion_source");
    let db = Database::from_json(&serde_json::to_string_pretty(&v).unwrap(), "old.json").unwrap();
    assert_eq!(db.patella.unwrap().ligament_insertion_offset_m, [0.0; 3]);
    // The default's: proximal of RTT, within the tuberosity's few centimetres.
    let offset = Database::default_database().patella.unwrap().ligament_insertion_offset_m;
    assert!(offset[1] > 0.02 && offset[1] < 0.05 && offset[0] < 0.0 && offset[0] > -0.02, "{offset:?}");
}
