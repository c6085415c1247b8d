//! Bad input gets a clear error naming the file, row and column (or field, landmark, marker)
//! and what was expected; never a panic. The demo child's files, altered one way each.

mod common;

use common::fixture;
use kneeload::input::{MemorySource, load_trial};
use kneeload::model::database::Database;

fn demo_files() -> MemorySource {
    let mut files = std::collections::BTreeMap::new();
    for name in ["static.txt", "motion.txt", "kinetics.txt", "forceplates.txt", "emg.txt"] {
        files.insert(name.to_string(), std::fs::read_to_string(fixture("demo-child").join(name)).unwrap());
    }
    MemorySource { files }
}

fn demo_description() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload.json")).unwrap()).unwrap()
}

/// The error message of loading and running `desc` over `files`.
fn error_of(desc: &serde_json::Value, files: &MemorySource) -> String {
    let text = serde_json::to_string(desc).unwrap();
    match load_trial(&text, "kneeload.json", files) {
        Err(e) => e.to_string(),
        Ok(t) => match kneeload::pipeline::run(&t, &Database::default_database(), &t.description.settings, Default::default()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("expected an error"),
        },
    }
}

#[test]
fn missing_body_mass() {
    let mut d = demo_description();
    d["subject"].as_object_mut().unwrap().remove("mass_kg");
    let e = error_of(&d, &demo_files());
    assert!(e.starts_with("kneeload.json, row 1, column "), "{e}");
    assert!(e.ends_with(": subject: missing field `mass_kg`"), "{e}");
}

#[test]
fn body_mass_out_of_range() {
    let mut d = demo_description();
    d["subject"]["mass_kg"] = serde_json::json!(0.35);
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: subject.mass_kg: expected a body mass in kg between 5 and 250, found 0.35");
}

#[test]
fn unknown_lab_axis() {
    let mut d = demo_description();
    d["lab"]["up"] = serde_json::json!("up");
    let e = error_of(&d, &demo_files());
    assert!(e.contains(": lab.up: unknown variant `up`, expected one of `+X`, `-X`, `+Y`, `-Y`, `+Z`, `-Z`"), "{e}");
}

#[test]
fn up_and_forward_on_one_axis() {
    let mut d = demo_description();
    d["lab"]["forward"] = serde_json::json!("-Z");
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: lab: up (+Z) and forward (-Z) must be different axes");
}

#[test]
fn unknown_landmark_preset() {
    let mut d = demo_description();
    d["landmarks"]["preset"] = serde_json::json!("vicon");
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: landmarks.preset: unknown preset \"vicon\" (expected one of: study, opensim-gait2392, plug-in-gait, cast-ior)"
    );
}

#[test]
fn file_not_provided() {
    let mut files = demo_files();
    files.files.remove("motion.txt");
    assert_eq!(
        error_of(&demo_description(), &files),
        "motion.txt: file not provided (the description names it; provided: emg.txt, forceplates.txt, kinetics.txt, static.txt)"
    );
}

#[test]
fn length_unit_not_stated() {
    let mut d = demo_description();
    d["static"].as_object_mut().unwrap().remove("length_unit");
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: static.length_unit: static.txt does not state its length unit; add \"length_unit\": \"m\" (or \"mm\", \"cm\")"
    );
}

#[test]
fn tracking_marker_not_in_the_motion_file() {
    let mut d = demo_description();
    d["tracking"]["left_thigh"] = serde_json::json!(["LTH1", "LTH2", "LTH9"]);
    let e = error_of(&d, &demo_files());
    assert!(e.starts_with("motion.txt: tracking.left_thigh: marker \"LTH9\" is not in the motion file (it has: "), "{e}");
}

#[test]
fn too_few_tracking_markers() {
    let mut d = demo_description();
    d["tracking"]["right_foot"] = serde_json::json!(["RFT1", "RFT2"]);
    assert_eq!(
        error_of(&d, &demo_files()),
        "right foot: 2 tracking marker(s) (RFT1, RFT2) are in both the static trial static.txt and the motion trial motion.txt; at least 3 non-collinear are needed. List a cluster markers under \"tracking\": {\"right_foot\": [...]} in the description"
    );
}

#[test]
fn kinetics_signal_missing() {
    let mut files = demo_files();
    let k = files.files.get_mut("kinetics.txt").unwrap();
    *k = k.replace("LKNEE_MOMENT", "LKNEE_TORQUE");
    let e = error_of(&demo_description(), &files);
    assert!(e.starts_with("kinetics.txt: kinetics: the left knee moment (\"LKNEE_MOMENT\"): no 3-component signal \"LKNEE_MOMENT\""), "{e}");
}

#[test]
fn landmark_needed_for_a_frame_is_missing() {
    let mut files = demo_files();
    let s = files.files.get_mut("static.txt").unwrap();
    // Rename the landmark in the signal-name row (row 2), all three of its columns.
    let mut lines: Vec<String> = s.lines().map(String::from).collect();
    lines[1] = lines[1].split('\t').map(|c| if c == "RLE" { "RLEX" } else { c }).collect::<Vec<_>>().join("\t");
    *s = lines.join("\n") + "\n";
    assert_eq!(
        error_of(&demo_description(), &files),
        "static trial static.txt: landmark RLE (lateral femoral epicondyle) is missing; it is needed for the thigh frame and knee centre"
    );
}

#[test]
fn malformed_number_in_the_motion_file() {
    let mut files = demo_files();
    let m = files.files.get_mut("motion.txt").unwrap();
    // Row 10 (the 4th data row), 3rd value.
    let mut lines: Vec<String> = m.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[9].split('\t').map(String::from).collect();
    cells[3] = "0.12.5".into();
    lines[9] = cells.join("\t");
    *m = lines.join("\n") + "\n";
    let e = error_of(&demo_description(), &files);
    assert!(e.starts_with("motion.txt, row 10, column 4: \"0.12.5\" is not a number"), "{e}");
}

#[test]
fn negative_sampling_rate() {
    let mut d = demo_description();
    d["motion"]["rate_hz"] = serde_json::json!(-100);
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: motion.rate_hz: expected a positive sampling rate in Hz, found -100");
}

#[test]
fn neither_kinetics_nor_plates() {
    let mut d = demo_description();
    d.as_object_mut().unwrap().remove("kinetics");
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: kinetics: give joint kinetics (\"kinetics\") or force plates (\"force_plates\")");
}

/// What the page's form writes for a force-plate file it found no plates in.
#[test]
fn force_plates_without_a_plate() {
    let plates: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload-plates.json")).unwrap()).unwrap();
    let mut d = demo_description();
    d.as_object_mut().unwrap().remove("kinetics");
    d["force_plates"] = plates["force_plates"].clone();
    d["force_plates"]["plates"] = serde_json::json!([]);
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: force_plates.plates: expected at least one plate");
}

#[test]
fn unknown_setting() {
    let mut d = demo_description();
    d["settings"] = serde_json::json!({ "sigma_max": 1.0 });
    let e = error_of(&d, &demo_files());
    assert!(e.contains(": settings.sigma_max: unknown field `sigma_max`, expected one of `sigma_max_mpa`"), "{e}");
}

/// The warnings of loading and running `desc` over `files`.
fn warnings_of(desc: &serde_json::Value, files: &MemorySource) -> Vec<String> {
    let text = serde_json::to_string(desc).unwrap();
    let t = load_trial(&text, "kneeload.json", files).unwrap();
    kneeload::pipeline::run(&t, &Database::default_database(), &t.description.settings, Default::default()).unwrap().warnings
}

#[test]
fn external_moments_read_as_internal_are_flagged() {
    let mut files = demo_files();
    // Flip every kinetics value, as a lab exporting external moments would (our demo's are
    // internal), and keep the description's "internal".
    let k = files.files.get_mut("kinetics.txt").unwrap();
    let flipped: Vec<String> = k
        .lines()
        .enumerate()
        .map(|(i, line)| {
            if i < 5 {
                return line.to_string();
            }
            line.split('\t')
                .enumerate()
                .map(|(j, c)| if j == 0 { c.to_string() } else { c.parse::<f64>().map(|v| format!("{}", -v)).unwrap_or_else(|_| c.to_string()) })
                .collect::<Vec<_>>()
                .join("\t")
        })
        .collect();
    *k = flipped.join("\n") + "\n";
    let w = warnings_of(&demo_description(), &files);
    assert!(w.iter().any(|w| w.starts_with("the left knee has a net FLEXOR moment") && w.contains("\"moments\": \"external\"")), "{w:?}");
    // Saying so in the description reads them correctly: no warning.
    let mut d = demo_description();
    d["kinetics"]["moments"] = serde_json::json!("external");
    let w = warnings_of(&d, &files);
    assert!(!w.iter().any(|w| w.contains("FLEXOR")), "{w:?}");
}

#[test]
fn wrong_lab_axes_are_flagged() {
    let files = demo_files();
    let mut d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload-plates.json")).unwrap()).unwrap();
    d["force_plates"]["force_on"] = serde_json::json!("plate");
    let text = serde_json::to_string(&d).unwrap();
    let t = load_trial(&text, "kneeload.json", &files).unwrap();
    assert!(
        t.warnings.iter().any(|w| w.starts_with("forceplates.txt: plate 1 (FORCE:FP1) pushes DOWN on the subject while loaded")),
        "{:?}",
        t.warnings
    );
    let mut d = demo_description();
    d["lab"]["forward"] = serde_json::json!("-Y");
    let text = serde_json::to_string(&d).unwrap();
    let t = load_trial(&text, "kneeload.json", &files).unwrap();
    assert!(t.warnings.iter().any(|w| w.starts_with("static.txt: the left foot points backward in the lab frame")), "{:?}", t.warnings);
}

/// The page's form finds the plates a force-plate export names: the demo's Visual3D file (two
/// plates, with free moments) and OpenSim's MOT (two plates), exactly as the hand-written
/// descriptions name them; a marker file has none.
#[test]
fn force_plates_are_found_in_visual3d_and_opensim_exports() {
    use kneeload::input::presets::plates_in;
    use kneeload::io::FileFormat;
    let parse = |path: &std::path::Path| {
        let text = std::fs::read_to_string(path).unwrap();
        FileFormat::detect(&text).unwrap().parse(&text, &path.file_name().unwrap().to_string_lossy()).unwrap()
    };
    let plates_of = |desc: &std::path::Path| -> Vec<(String, String, Option<String>)> {
        let d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(desc).unwrap()).unwrap();
        d["force_plates"]["plates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p["force"].as_str().unwrap().to_string(), p["cop"].as_str().unwrap().to_string(), p["free_moment"].as_str().map(String::from)))
            .collect()
    };
    let found = |f: &kneeload::io::SignalFile| plates_in(f).into_iter().map(|p| (p.force, p.cop, p.free_moment)).collect::<Vec<_>>();
    let demo = fixture("demo-child");
    assert_eq!(found(&parse(&demo.join("forceplates.txt"))), plates_of(&demo.join("kneeload-plates.json")));
    assert!(plates_in(&parse(&demo.join("motion.txt"))).is_empty());
    assert!(plates_in(&parse(&demo.join("kinetics.txt"))).is_empty());
    if let Some(dir) = common::shared("subject01-walk") {
        let mut want = plates_of(&fixture("subject01-walk").join("kneeload.json"));
        want.sort();
        let mut got = found(&parse(&dir.join("subject01_walk1_grf.mot")));
        got.sort();
        assert_eq!(got, want);
    }
}
