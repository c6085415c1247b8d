#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Detection from the data (crate/src/input/detect.rs): the landmark preset, the lab axes and the
//! task; the refusals of stated values the data contradict; the summary's new fields. On the
//! demo child (fixtures/demo-child: +Z up, +Y forward, the study's names, squats) and on
//! OpenSim's subject01 walk (../shared, +Y up, +X forward, gait2392 names; skipped if absent).

mod common;

use common::{fixture, shared};
use kneeload::error::Error;
use kneeload::input::detect::Task;
use kneeload::input::{DirSource, detect_files, load_trial};
use kneeload::report;
use serde_json::{Value, json};
use std::path::Path;

fn description(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The demo child's description (joint kinetics) and plates description.
fn demo(plates: bool) -> Value {
    description(&fixture("demo-child").join(if plates { "kneeload-plates.json" } else { "kneeload.json" }))
}

fn demo_source() -> DirSource {
    DirSource { dir: fixture("demo-child") }
}

/// subject01's description with absolute file names (so it reads from any folder).
fn subject01() -> Option<(Value, DirSource)> {
    let dir = shared("subject01-walk")?;
    let mut d = description(&fixture("subject01-walk").join("kneeload.json"));
    for key in ["static", "motion", "force_plates"] {
        let name = d[key]["file"].as_str().unwrap().rsplit('/').next().unwrap().to_string();
        d[key]["file"] = json!(name);
    }
    Some((d, DirSource { dir }))
}

fn load(d: &Value, source: &DirSource) -> kneeload::Result<kneeload::input::Trial> {
    load_trial(&d.to_string(), "kneeload.json", source)
}

/// An input error of the description whose message starts with `field: `.
fn refusal(r: kneeload::Result<kneeload::input::Trial>, field: &str) -> String {
    match r {
        Err(Error::Input(e)) => {
            assert_eq!(e.file, "kneeload.json", "{e:?}");
            assert!(e.message.starts_with(&format!("{field}: ")), "{}", e.message);
            println!("{field}: {}", e.message);
            e.message
        }
        Err(e) => panic!("expected an input error of kneeload.json, got {e}"),
        Ok(_) => panic!("expected a refusal of {field}"),
    }
}

#[test]
fn the_demo_child_detects_the_study_preset_its_axes_and_a_squat() {
    let mut d = demo(false);
    d["lab"] = json!({"up": "auto", "forward": "auto"});
    d.as_object_mut().unwrap().remove("landmarks");
    let auto = load(&d, &demo_source()).unwrap();
    let stated = load(&demo(false), &demo_source()).unwrap();
    let det = &auto.detection;
    assert_eq!((det.lab.up.name(), det.lab.forward.name()), ("+Z", "+Y"));
    assert!(det.lab.up_detected && det.lab.forward_detected);
    assert!(det.lab.up_evidence.starts_with("static trial: the pelvis landmarks lie"), "{}", det.lab.up_evidence);
    assert_eq!(det.landmark_preset.name, "study");
    assert!(det.landmark_preset.detected);
    assert_eq!(det.task.task, Task::Squat, "{}", det.task.evidence);
    // Detected or stated, the same trial.
    assert_eq!(auto.lab_to_canonical, stated.lab_to_canonical);
    assert_eq!(auto.static_landmarks, stated.static_landmarks);
    assert_eq!(auto.landmark_labels, stated.landmark_labels);
    assert!(!stated.detection.lab.up_detected && !stated.detection.landmark_preset.detected);
    // With plates, up comes from them: the ground pushes the child up along +Z.
    let mut p = demo(true);
    p["lab"] = json!({"up": "auto", "forward": "auto"});
    let t = load(&p, &demo_source()).unwrap();
    assert_eq!(t.detection.lab.up.name(), "+Z");
    assert!(t.detection.lab.up_evidence.starts_with("force plates: mean "), "{}", t.detection.lab.up_evidence);
}

#[test]
fn subject01_detects_gait2392_its_axes_and_gait_and_runs_the_same_with_its_mot_in_metres() {
    let Some((d, source)) = subject01() else { return };
    let mut a = d.clone();
    a["lab"] = json!({"up": "auto", "forward": "auto"});
    a["landmarks"] = json!({"preset": "auto"});
    // A MOT file states no length unit: OpenSim's storage files are in metres by definition.
    assert_eq!(d["force_plates"]["length_unit"], "m");
    a["force_plates"].as_object_mut().unwrap().remove("length_unit");
    let auto = load(&a, &source).unwrap();
    let stated = load(&d, &source).unwrap();
    let det = &auto.detection;
    assert_eq!((det.lab.up.name(), det.lab.forward.name()), ("+Y", "+X"));
    assert!(
        det.lab.up_evidence.starts_with("force plates: mean ") && det.lab.up_evidence.ends_with("N along +Y on the subject"),
        "{}",
        det.lab.up_evidence
    );
    assert_eq!((det.landmark_preset.name.as_str(), det.landmark_preset.matched, det.landmark_preset.of), ("opensim-gait2392", 17, 17));
    assert_eq!(det.task.task, Task::Gait, "{}", det.task.evidence);
    let (ra, rs) = (common::run(&auto, None), common::run(&stated, None));
    assert_eq!(report::frames_csv(&ra), report::frames_csv(&rs));
    // An adult's walk: no study reference; the summary says what was used.
    let s: Value = serde_json::from_str(&report::summary_json(&report::summary(&ra, 0.0))).unwrap();
    assert_eq!(s["task"], "gait");
    assert_eq!(s["task_detected"], true);
    assert_eq!(s["study_reference"], Value::Null);
    assert_eq!(s["lab"]["up"], "+Y");
    assert_eq!(s["lab"]["forward"], "+X");
    assert_eq!(s["lab"]["up_detected"], true);
    assert_eq!(s["landmark_preset"], json!({"name": "opensim-gait2392", "detected": true, "matched": 17, "of": 17}));
    let text = report::summary_text(&report::summary(&ra, 0.0), None);
    assert!(!text.contains("study") && !text.contains("2.7-3.5"), "{text}");
}

#[test]
fn a_preset_that_names_nothing_is_refused_with_the_one_that_fits() {
    let Some((mut d, source)) = subject01() else { return };
    d["landmarks"] = json!({"preset": "study"});
    let m = refusal(load(&d, &source), "landmarks.preset");
    assert_eq!(
        m,
        "landmarks.preset: subject01_static.trc names none of the \"study\" labels (LASIS, RASIS, LPSIS, \
         ...); \"opensim-gait2392\" finds 17 of 17: set landmarks.preset to \"opensim-gait2392\" or \"auto\""
    );
    // And the other way round on the demo child.
    let mut d = demo(false);
    d["landmarks"] = json!({"preset": "opensim-gait2392"});
    let m = refusal(load(&d, &demo_source()), "landmarks.preset");
    assert!(m.contains("\"study\" finds 29 of 31"), "{m}");
}

#[test]
fn every_missing_landmark_is_reported_at_once_with_the_nearest_label() {
    let mut d = demo(false);
    d["landmarks"]["names"] = json!({"LLE": "L.LE", "RMM": "RMMAL", "RASIS": "R_ASIS"});
    let e = load(&d, &demo_source()).unwrap_err();
    let Error::Data(m) = &e else { panic!("expected the data error, got {e}") };
    println!("{m}");
    assert!(m.starts_with("static trial static.txt: 3 landmarks the model needs are missing (preset \"study\"): "), "{m}");
    for (role, label, nearest) in [("RASIS", "R_ASIS", "RASIS"), ("LLE", "L.LE", "LLE"), ("RMM", "RMMAL", "RMM")] {
        assert!(m.contains(&format!("landmark {role} (")), "{role}: {m}");
        assert!(m.contains(&format!("looked for \"{label}\", nearest label in the file \"{nearest}\"")), "{role}: {m}");
    }
    // Labels in another case are the same labels.
    let text = std::fs::read_to_string(fixture("demo-child").join("static.txt")).unwrap().replace("\tLLE", "\tlle");
    let mut src = kneeload::input::MemorySource::default();
    for n in ["motion.txt", "kinetics.txt", "emg.txt"] {
        src.files.insert(n.into(), std::fs::read_to_string(fixture("demo-child").join(n)).unwrap());
    }
    src.files.insert("static.txt".into(), text);
    let t = load_trial(&demo(false).to_string(), "kneeload.json", &src).unwrap();
    assert_eq!(t.landmark_labels[&kneeload::anatomy::Landmark::from_name("LLE").unwrap()], "lle");
}

#[test]
fn stated_axes_the_demo_contradicts_are_refused() {
    let source = demo_source();
    // Up: the child stands along +Z (static trial; with plates, the plates too).
    for (plates, up) in [(false, "-Z"), (false, "+X"), (true, "+Y"), (true, "-Z")] {
        let mut d = demo(plates);
        d["lab"]["up"] = json!(up);
        if up == "+Y" {
            d["lab"]["forward"] = json!("+X");
        }
        let m = refusal(load(&d, &source), "lab.up");
        assert!(m.contains("so up is +Z in this lab") && m.ends_with("set lab.up to \"+Z\" (or \"auto\")"), "{m}");
    }
    // Forward: the feet point along +Y.
    let mut d = demo(false);
    d["lab"]["forward"] = json!("-Y");
    let m = refusal(load(&d, &source), "lab.forward");
    assert!(
        m.contains("static trial: heel to toe points along +Y")
            && m.contains("-Y points backward")
            && m.ends_with("set lab.forward to \"+Y\" (or \"auto\")"),
        "{m}"
    );
    d["lab"]["forward"] = json!("+X");
    let m = refusal(load(&d, &source), "lab.forward");
    assert!(m.contains("+X points sideways"), "{m}");
    // Plates giving the force on the plate, read as on the subject: the sign, not the axis.
    let mut d = demo(true);
    d["force_plates"]["force_on"] = json!("plate");
    let m = refusal(load(&d, &source), "force_plates.force_on");
    assert!(m.contains("set force_plates.force_on to \"subject\""), "{m}");
}

#[test]
fn stated_axes_subject01_contradicts_are_refused() {
    let Some((d, source)) = subject01() else { return };
    let mut up = d.clone();
    up["lab"] = json!({"up": "+Z", "forward": "+Y"});
    let m = refusal(load(&up, &source), "lab.up");
    assert!(
        m.starts_with("lab.up: \"+Z\" is contradicted by the data: force plates: mean ")
            && m.ends_with("(+Z is horizontal); set lab.up to \"+Y\" (or \"auto\")"),
        "{m}"
    );
    let mut down = d.clone();
    down["lab"]["up"] = json!("-Y");
    let m = refusal(load(&down, &source), "lab.up");
    assert!(m.contains("(-Y points down)"), "{m}");
    let mut back = d.clone();
    back["lab"]["forward"] = json!("-X");
    let m = refusal(load(&back, &source), "lab.forward");
    assert!(m.contains("heel to toe points along +X") && m.ends_with("set lab.forward to \"+X\" (or \"auto\")"), "{m}");
}

#[test]
fn the_study_reference_is_for_a_squat_of_a_child_only() {
    let t = load(&demo(false), &demo_source()).unwrap();
    let r = common::run(&t, None);
    let s = report::summary(&r, 0.0);
    let v: Value = serde_json::from_str(&report::summary_json(&s)).unwrap();
    assert_eq!(v["task"], "squat");
    let rows = v["study_reference"]["rows"].as_array().unwrap();
    let row = |k: &str| rows.iter().find(|r| r["key"] == k).unwrap().clone();
    assert_eq!((row("knee_dp_bw")["left"].as_f64(), row("knee_dp_bw")["right"].as_f64()), (Some(-2.50), Some(-1.94)));
    assert_eq!((row("knee_total_bw")["low"].as_f64(), row("knee_total_bw")["high"].as_f64()), (Some(2.7), Some(3.5)));
    assert_eq!(row("knee_flexion_moment_bw_mm")["right"].as_f64(), Some(49.0));
    assert!(v["study_reference"]["source"].as_str().unwrap().contains("a boy of 9 years, 132 cm, 35 kg"));
    let text = report::summary_text(&s, None);
    assert!(text.contains("the study's squat (children)") && text.contains("-2.50 / -1.94") && text.contains("2.7-3.5"), "{text}");
    // No age, an adult, or a stated gait: none.
    assert_eq!(report::study_reference(Task::Squat, None), None);
    assert_eq!(report::study_reference(Task::Squat, Some(30.0)), None);
    assert_eq!(report::study_reference(Task::Gait, Some(9.0)), None);
    assert!(report::study_reference(Task::Squat, Some(9.0)).is_some());
    let mut d = demo(false);
    d["task"] = json!("gait");
    let t = load(&d, &demo_source()).unwrap();
    assert_eq!((t.detection.task.task, t.detection.task.detected), (Task::Gait, false));
    assert!(t.warnings.iter().any(|w| w.starts_with("task: stated \"gait\", but the motion looks like squat")), "{:?}", t.warnings);
}

#[test]
fn detect_files_reports_what_the_data_show_whatever_the_description_states() {
    let mut d = demo(true);
    d["lab"] = json!({"up": "-X", "forward": "+Z"});
    d["landmarks"] = json!({"preset": "cast-ior"});
    let r = detect_files(&d.to_string(), "kneeload.json", &demo_source()).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["lab"]["up"], "+Z");
    assert_eq!(v["lab"]["forward"], "+Y");
    assert_eq!(v["landmarks"]["preset"], "study");
    assert_eq!(v["landmarks"]["missing"], json!([]));
    assert_eq!(v["task"], "squat");
    let Some((mut s, source)) = subject01() else { return };
    s["lab"] = json!({"up": "+Z", "forward": "+Y"});
    s["landmarks"] = json!({"preset": "study"});
    let v = serde_json::to_value(detect_files(&s.to_string(), "kneeload.json", &source).unwrap()).unwrap();
    assert_eq!((v["lab"]["up"].as_str(), v["lab"]["forward"].as_str()), (Some("+Y"), Some("+X")));
    assert_eq!((v["landmarks"]["preset"].as_str(), v["landmarks"]["matched"].as_u64()), (Some("opensim-gait2392"), Some(17)));
    assert_eq!(v["task"], "gait");
}
