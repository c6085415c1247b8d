#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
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
    MemorySource { files, ..Default::default() }
}

fn demo_description() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload.json")).unwrap()).unwrap()
}

/// The error message of loading and running `desc` over `files`.
fn error_of(desc: &serde_json::Value, files: &MemorySource) -> String {
    let text = serde_json::to_string(desc).unwrap();
    match load_trial(&text, "kneeload.json", files) {
        Err(e) => e.to_string(),
        Ok(t) => match kneeload::pipeline::run(&t, &Database::default_database(), Default::default()) {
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
    assert!(e.ends_with(": subject: the field \"mass_kg\" is missing"), "{e}");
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
    assert!(e.contains(": lab.up: \"up\" is not one of +X, -X, +Y, -Y, +Z, -Z"), "{e}");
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
        "kneeload.json: landmarks.preset: unknown preset \"vicon\" (expected \
         one of: study, opensim-gait2392, plug-in-gait, cast-ior, or \"auto\")"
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
    assert!(
        e.starts_with(
            "motion.txt: tracking.left_thigh: marker(s) not in the motion file motion.txt: \"LTH9\"; nearest label: \"LTH1\"; \
             the left thigh keeps 2 (LTH1, LTH2), and a segment needs at least 3 markers not on one line (the motion file has: "
        ),
        "{e}"
    );
}

#[test]
fn a_cluster_missing_one_of_four_markers_runs_on_the_other_three() {
    // The demo's thigh clusters have four markers; a trial without one still runs, tracked by
    // the other three, and says so.
    let mut d = demo_description();
    d["tracking"]["left_thigh"] = serde_json::json!(["LTH1", "LTH2", "LTH3", "LTH9"]);
    let files = demo_files();
    let t = kneeload::input::load_trial(&d.to_string(), "kneeload.json", &files).unwrap();
    assert_eq!(
        t.tracking[kneeload::anatomy::Segment::new(kneeload::anatomy::SegmentKind::Thigh, kneeload::anatomy::Side::Left).index()],
        ["LTH1", "LTH2", "LTH3"]
    );
    assert!(
        t.warnings.iter().any(|w| w
            == "tracking.left_thigh: the left thigh is tracked by 3 of its 4 markers (LTH1, LTH2, \
                LTH3); marker(s) not in the motion file motion.txt: \"LTH9\"; nearest label: \"LTH1\""),
        "{:?}",
        t.warnings
    );
    // A label in another case is the same marker when only one label matches.
    d["tracking"]["left_thigh"] = serde_json::json!(["lth1", "LTH2", "Lth3", "LTH4"]);
    let t = kneeload::input::load_trial(&d.to_string(), "kneeload.json", &files).unwrap();
    assert_eq!(
        t.tracking[kneeload::anatomy::Segment::new(kneeload::anatomy::SegmentKind::Thigh, kneeload::anatomy::Side::Left).index()],
        ["LTH1", "LTH2", "LTH3", "LTH4"]
    );
}

#[test]
fn too_few_tracking_markers() {
    let mut d = demo_description();
    d["tracking"]["right_foot"] = serde_json::json!(["RFT1", "RFT2"]);
    assert_eq!(
        error_of(&d, &demo_files()),
        "right foot: 2 tracking marker(s) (RFT1, RFT2) are in both the static trial static.txt and the motion trial motion.txt; at \
         least 3 non-collinear are needed. List a cluster markers under \"tracking\": {\"right_foot\": [...]} in the description"
    );
}

#[test]
fn kinetics_signal_missing() {
    let mut files = demo_files();
    let k = files.files.get_mut("kinetics.txt").unwrap();
    *k = k.replace("LKNEE_MOMENT", "LKNEE_TORQUE");
    let e = error_of(&demo_description(), &files);
    assert!(
        e.starts_with("kinetics.txt: kinetics: the left knee moment (\"LKNEE_MOMENT\"): no 3-component signal \"LKNEE_MOMENT\""),
        "{e}"
    );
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
        "static trial static.txt: landmark RLE (lateral femoral epicondyle) is missing; it is needed for the thigh frame and knee centre \
         (looked for \"RLE\", nearest label in the file \"RLEX\"); map it with landmarks.names (role -> label) or choose landmarks.preset"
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
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: kinetics: give joint kinetics (\"kinetics\") or force plates (\"force_plates\")"
    );
}

/// What the page's form writes for a force-plate file it found no plates in.
#[test]
fn force_plates_without_a_plate() {
    let plates: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload-plates.json")).unwrap()).unwrap();
    let mut d = demo_description();
    d.as_object_mut().unwrap().remove("kinetics");
    d["force_plates"] = plates["force_plates"].clone();
    d["force_plates"]["plates"] = serde_json::json!([]);
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: force_plates.plates: expected at least one plate (only a C3D file describes its own plates)"
    );
}

#[test]
fn unknown_setting() {
    let mut d = demo_description();
    d["settings"] = serde_json::json!({ "sigma_max": 1.0 });
    let e = error_of(&d, &demo_files());
    assert!(e.contains(": settings: \"sigma_max\" is not a field here; the fields are sigma_max_mpa, "), "{e}");
}

/// The warnings of loading and running `desc` over `files`.
fn warnings_of(desc: &serde_json::Value, files: &MemorySource) -> Vec<String> {
    let text = serde_json::to_string(desc).unwrap();
    let t = load_trial(&text, "kneeload.json", files).unwrap();
    kneeload::pipeline::run(&t, &Database::default_database(), Default::default()).unwrap().warnings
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
                .map(
                    |(j, c)| {
                        if j == 0 { c.to_string() } else { c.parse::<f64>().map(|v| format!("{}", -v)).unwrap_or_else(|_| c.to_string()) }
                    },
                )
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
fn wrong_lab_axes_are_refused() {
    let files = demo_files();
    let mut d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload-plates.json")).unwrap()).unwrap();
    d["force_plates"]["force_on"] = serde_json::json!("plate");
    let text = serde_json::to_string(&d).unwrap();
    let e = load_trial(&text, "kneeload.json", &files).unwrap_err().to_string();
    assert!(e.starts_with("kneeload.json: force_plates.force_on: with force_on \"plate\" the plates push the subject DOWN"), "{e}");
    let mut d = demo_description();
    d["lab"]["forward"] = serde_json::json!("-Y");
    let text = serde_json::to_string(&d).unwrap();
    let e = load_trial(&text, "kneeload.json", &files).unwrap_err().to_string();
    assert!(
        e.starts_with("kneeload.json: lab.forward: \"-Y\" is contradicted by the data: static trial: heel to toe points along +Y"),
        "{e}"
    );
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
            .map(|p| {
                (
                    p["force"].as_str().unwrap().to_string(),
                    p["cop"].as_str().unwrap().to_string(),
                    p["free_moment"].as_str().map(String::from),
                )
            })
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

// ------------------------------------------------------------------ setting ranges ----

/// The demo description with `settings.<path>` (a dotted path) set to `value`.
fn with_setting(mut d: serde_json::Value, path: &str, value: serde_json::Value) -> serde_json::Value {
    let mut v = &mut d["settings"];
    for key in path.split('.') {
        v = &mut v[key];
    }
    *v = value;
    d
}

/// Every numeric setting out of its range, through a description: the description's error,
/// naming the field as the description writes it, the value and the allowed range.
#[test]
fn every_setting_out_of_range_is_refused_with_its_path_and_range() {
    use serde_json::json;
    let files = demo_files();
    let low_pass = |order: u32, hz: f64| json!({ "order": order, "band": { "low_pass": { "cutoff_hz": hz } } });
    let cases = [
        ("sigma_max_mpa", json!(0), "settings.sigma_max_mpa: 0 is out of range; expected 0.1 to 5 MPa"),
        ("sigma_max_mpa", json!(10), "settings.sigma_max_mpa: 10 is out of range; expected 0.1 to 5 MPa"),
        (
            "muscle_strength",
            json!(" "),
            "settings.muscle_strength: expected the name of one of the database's \
             strength sets (such as \"study\" or \"gait2392\"), found an empty name",
        ),
        ("activation.t_up_s", json!(0), "settings.activation.t_up_s: 0 is out of range; expected more than 0 and less than 1 s"),
        ("activation.t_down_s", json!(1.5), "settings.activation.t_down_s: 1.5 is out of range; expected more than 0 and less than 1 s"),
        ("wrap_radius_factor", json!(1.5), "settings.wrap_radius_factor: 1.5 is out of range; expected more than 0 and at most 1"),
        ("wrap_radius_factor", json!(0), "settings.wrap_radius_factor: 0 is out of range; expected more than 0 and at most 1"),
        ("pelvis_map_regularisation", json!(0), "settings.pelvis_map_regularisation: 0 is out of range; expected 0.001 to 1000"),
        ("markers.diameter_mm", json!(60), "settings.markers.diameter_mm: 60 is out of range; expected 0 to 50 mm"),
        ("markers.skin_offset_mm", json!(-1), "settings.markers.skin_offset_mm: -1 is out of range; expected 0 to 50 mm"),
        ("markers.asis_skin_offset_mm", json!(51), "settings.markers.asis_skin_offset_mm: 51 is out of range; expected 0 to 50 mm"),
        (
            "marker_filter.cutoff_hz",
            json!(0.5),
            "settings.marker_filter.cutoff_hz: 0.5 is out of range; expected 0 (no filtering) or 1 to 100 Hz",
        ),
        (
            "marker_filter.cutoff_hz",
            json!(-6),
            "settings.marker_filter.cutoff_hz: -6 is out of range; expected 0 (no filtering) or 1 to 100 Hz",
        ),
        ("marker_filter.order", json!(0), "settings.marker_filter.order: 0 is out of range; expected 1 to 8"),
        (
            "inverse_dynamics.plates.filter",
            low_pass(9, 10.0),
            "settings.inverse_dynamics.plates.filter.order: 9 is out of range; expected 1 to 8",
        ),
        (
            "inverse_dynamics.plates.filter",
            low_pass(2, 0.0),
            "settings.inverse_dynamics.plates.filter.band.low_pass.cutoff_hz: 0 is out of range; expected 1 to 500 Hz",
        ),
        (
            "inverse_dynamics.plates.contact_threshold_n",
            json!(0),
            "settings.inverse_dynamics.plates.contact_threshold_n: 0 is out of range; expected 1 to 200 N",
        ),
        (
            "inverse_dynamics.plates.max_assign_distance_m",
            json!(2),
            "settings.inverse_dynamics.plates.max_assign_distance_m: 2 is out of range; expected more than 0 and at most 1 m",
        ),
        ("solver.reserve_weight", json!(0), "settings.solver.reserve_weight: 0 is out of range; expected 1 to 1e8"),
        ("solver.tolerance_nm", json!(0), "settings.solver.tolerance_nm: 0 is out of range; expected 1e-12 to 0.001 N·m"),
        ("solver.tolerance_nm", json!(1e-20), "settings.solver.tolerance_nm: 1e-20 is out of range; expected 1e-12 to 0.001 N·m"),
        ("solver.max_iterations", json!(0), "settings.solver.max_iterations: 0 is out of range; expected 1 to 10000"),
        ("gravity", json!(-9.81), "settings.gravity: -9.81 is out of range; expected 9.7 to 9.9 m/s²"),
        ("gravity", json!(981), "settings.gravity: 981 is out of range; expected 9.7 to 9.9 m/s²"),
        ("analysis.repetitions.smoothing_s", json!(2), "settings.analysis.repetitions.smoothing_s: 2 is out of range; expected 0 to 1 s"),
        (
            "analysis.repetitions.enter",
            json!(0),
            "settings.analysis.repetitions.enter: 0 is out of range; expected more than 0 and less than 1",
        ),
        (
            "analysis.repetitions.exit",
            json!(0.5),
            "settings.analysis.repetitions.exit: 0.5 is out of range; expected 0 to 0.3 (at most enter)",
        ),
        (
            "analysis.repetitions.rest",
            json!(0.2),
            "settings.analysis.repetitions.rest: 0.2 is out of range; expected 0 to 0.15 (at most exit)",
        ),
        (
            "analysis.repetitions.full",
            json!(0.2),
            "settings.analysis.repetitions.full: 0.2 is out of range; expected 0.3 to 1 (at least enter)",
        ),
        ("analysis.repetitions.points", json!(2), "settings.analysis.repetitions.points: 2 is out of range; expected 3 to 1001"),
        (
            "analysis.emg.band_pass",
            json!({ "order": 2, "band": { "band_pass": { "low_hz": 40, "high_hz": 30 } } }),
            "settings.analysis.emg.band_pass.band.band_pass.high_hz: 30 is \
             out of range; expected more than low_hz (40) and at most 5000 Hz",
        ),
        (
            "analysis.emg.band_pass",
            json!({ "order": 2, "band": { "band_pass": { "low_hz": 40, "high_hz": 450 } }, "cutoff": "double_pass_corrected" }),
            "settings.analysis.emg.band_pass.cutoff: double_pass_corrected is defined \
             for low_pass and high_pass filters only; expected per_pass for a band_pass",
        ),
        (
            "analysis.emg.envelope",
            low_pass(2, 0.0),
            "settings.analysis.emg.envelope.band.low_pass.cutoff_hz: 0 is out of range; expected 1 to 5000 Hz",
        ),
    ];
    for (path, value, message) in cases {
        let d = with_setting(demo_description(), path, value.clone());
        assert_eq!(error_of(&d, &files), format!("kneeload.json: {message}"), "settings.{path} = {value}");
    }
}

/// Gravity 0 gave infinite ×BW values; now the description is refused, and so are the same
/// settings handed to the library directly (`pipeline::run`'s own check, the same message).
#[test]
fn zero_gravity_is_refused() {
    let d = with_setting(demo_description(), "gravity", serde_json::json!(0));
    assert_eq!(error_of(&d, &demo_files()), "kneeload.json: settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²");
    let t = load_trial(&serde_json::to_string(&demo_description()).unwrap(), "kneeload.json", &demo_files()).unwrap();
    let db = Database::default_database();
    for (g, shown) in [(0.0, "0"), (f64::INFINITY, "inf"), (f64::NAN, "NaN")] {
        let s = kneeload::settings::Settings { gravity: g, ..t.description.settings.clone() };
        let e = kneeload::pipeline::run(&t.with_settings(s.clone()), &db, Default::default()).unwrap_err().to_string();
        assert_eq!(e, format!("settings.gravity: {shown} is out of range; expected 9.7 to 9.9 m/s²"));
        let e = kneeload::pipeline::prepare(&t.with_settings(s.clone()), &db).unwrap_err().to_string();
        assert_eq!(e, format!("settings.gravity: {shown} is out of range; expected 9.7 to 9.9 m/s²"));
    }
}

/// Enumerated settings name their choices (serde's message at the field's path).
#[test]
fn an_unknown_setting_choice_is_refused_with_the_choices() {
    for (path, value, tail) in [
        ("pcsa_scaling", "mass", ": settings.pcsa_scaling: \"mass\" is not one of body_mass, transverse, none"),
        ("hip_centre", "davis", ": settings.hip_centre: \"davis\" is not one of harrington2007, landmarks, scaled_database"),
        ("solver.solver", "osqp", ": settings.solver.solver: \"osqp\" is not one of fast, clarabel"),
        (
            "inverse_dynamics.plates.double_plate",
            "average",
            ": settings.inverse_dynamics.plates.double_plate: \"average\" is not one of sum_and_warn, error",
        ),
    ] {
        let d = with_setting(demo_description(), path, serde_json::json!(value));
        let e = error_of(&d, &demo_files());
        assert!(e.starts_with("kneeload.json, row 1, column ") && e.ends_with(tail), "{e}");
    }
}

/// The checks that need the data: a filter's frequencies against its data's Nyquist frequency,
/// named by the setting's path and the file.
#[test]
fn a_filter_cutoff_at_or_above_the_nyquist_frequency_is_refused() {
    let files = demo_files();
    let d = with_setting(demo_description(), "marker_filter.cutoff_hz", serde_json::json!(60));
    assert_eq!(
        error_of(&d, &files),
        "settings.marker_filter.cutoff_hz: 60 Hz is not below the Nyquist frequency of motion.txt (50 Hz: half its 100 Hz sampling rate)"
    );
    let plates: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join("kneeload-plates.json")).unwrap()).unwrap();
    let d = with_setting(
        plates,
        "inverse_dynamics.plates.filter",
        serde_json::json!({ "order": 2, "band": { "low_pass": { "cutoff_hz": 500 } } }),
    );
    assert_eq!(
        error_of(&d, &files),
        "settings.inverse_dynamics.plates.filter.band.low_pass.cutoff_hz: 500 Hz is not below \
         the Nyquist frequency of forceplates.txt (500 Hz: half its 1000 Hz sampling rate)"
    );
    // The sEMG filters are checked by the analyses, against the EMG's rate.
    let d = with_setting(
        demo_description(),
        "analysis.emg.band_pass",
        serde_json::json!({ "order": 2, "band": { "band_pass": { "low_hz": 40, "high_hz": 600 } } }),
    );
    let t = load_trial(&serde_json::to_string(&d).unwrap(), "kneeload.json", &files).unwrap();
    let s = &t.description.settings;
    let r = kneeload::pipeline::run(&t.with_settings(s.clone()), &Database::default_database(), Default::default()).unwrap();
    let e = kneeload::analysis::study(&r, &t.with_settings(s.clone())).unwrap_err().to_string();
    assert_eq!(
        e,
        "settings.analysis.emg.band_pass.band.band_pass.high_hz: 600 Hz is not below \
         the Nyquist frequency of emg.txt (500 Hz: half its 1000 Hz sampling rate)"
    );
}

/// The strength set is checked against the database in use, by name, with the sets it has.
#[test]
fn a_strength_set_the_database_lacks_is_refused_with_its_sets() {
    let d = with_setting(demo_description(), "muscle_strength", serde_json::json!("brand1982"));
    assert_eq!(
        error_of(&d, &demo_files()),
        "settings.muscle_strength: \"brand1982\" is not a strength set of database \
         gait2392 (KneeLoad default) (expected one of: study, gait2392, rajagopal2016)"
    );
}

/// The overrides of the CLI (`run --solver`) and the page (the cost function, a database file)
/// meet the description's settings in `Overrides::apply`, which the CLI and the wasm `run`
/// call: the result is checked, with the database the run will use.
#[test]
fn overridden_settings_are_checked() {
    use kneeload::pipeline::Overrides;
    use kneeload::settings::Settings;
    use kneeload::settings::{CostFunction, SolverKind};
    let db = Database::default_database();
    let page = Overrides { cost_function: Some(CostFunction::CubedStresses), ..Overrides::default() };
    let s = page.apply(&Settings::default(), &db).unwrap();
    assert_eq!(s.cost_function, CostFunction::CubedStresses);
    let cli = Overrides { solver: Some(SolverKind::Clarabel), ..Overrides::default() };
    assert_eq!(cli.apply(&Settings::default(), &db).unwrap().solver.solver, SolverKind::Clarabel);
    let bad = Settings { wrap_radius_factor: 3.0, ..Settings::default() };
    assert_eq!(
        page.apply(&bad, &db).unwrap_err().to_string(),
        "settings.wrap_radius_factor: 3 is out of range; expected more than 0 and at most 1"
    );
    assert_eq!(
        cli.apply(&bad, &db).unwrap_err().to_string(),
        "settings.wrap_radius_factor: 3 is out of range; expected more than 0 and at most 1"
    );
    // A database the page loads without the description's strength set.
    let mut v: serde_json::Value = serde_json::from_str(kneeload::model::database::DEFAULT_DATABASE_JSON).unwrap();
    v.as_object_mut().unwrap().remove("strength_sets");
    for m in v["muscles"].as_array_mut().unwrap() {
        m.as_object_mut().unwrap().remove("strength");
    }
    v["name"] = serde_json::json!("plain");
    let plain = Database::from_json(&v.to_string(), "plain.json").unwrap();
    assert_eq!(
        page.apply(&Settings::default(), &plain).unwrap_err().to_string(),
        "settings.muscle_strength: \"gait2392\" is not a strength set of database plain (expected one of: study)"
    );
}

/// The sensitivity studies' and the benchmark's parameters, from the CLI's flags (checked
/// before any file is read) and through the library (the page's worker calls the same).
#[test]
fn study_parameters_out_of_range_are_refused() {
    use kneeload::analysis::sensitivity;
    let cli = env!("CARGO_BIN_EXE_kneeload");
    let demo = fixture("demo-child");
    let out = std::env::temp_dir().join(format!("kneeload-ranges-{}", std::process::id()));
    let (demo, out) = (demo.to_str().unwrap(), out.to_str().unwrap());
    for (args, message) in [
        (vec!["sensitivity", "grf", demo, "--out", out, "--fraction", "5"], "--fraction: 5 is out of range; expected 0 to 0.5"),
        (vec!["sensitivity", "mas", demo, "--out", out, "--trials", "0"], "--trials: 0 is out of range; expected 2 to 100"),
        (vec!["sensitivity", "mas", demo, "--out", out, "--delta-mm", "100"], "--delta-mm: 100 is out of range; expected 0 to 50 mm"),
        (vec!["bench", demo, "--repeats", "0"], "--repeats: 0 is out of range; expected 1 to 1000"),
    ] {
        let o = std::process::Command::new(cli).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(String::from_utf8_lossy(&o.stderr), format!("error: {message}\n"), "{args:?}");
    }
    assert!(!std::path::Path::new(out).exists(), "nothing written");
    // A description's bad setting through the CLI, with a flag overriding another setting.
    let dir = std::env::temp_dir().join(format!("kneeload-ranges-desc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = with_setting(demo_description(), "gravity", serde_json::json!(0));
    std::fs::write(dir.join("kneeload.json"), d.to_string()).unwrap();
    let o = std::process::Command::new(cli).args(["run", dir.to_str().unwrap(), "--out", out, "--solver", "clarabel"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "error: kneeload.json: settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²\n");
    std::fs::remove_dir_all(&dir).ok();
    // The library's own checks, which the page's worker reaches (`grf_sensitivity`,
    // `mas_prepare`).
    let t = load_trial(&serde_json::to_string(&demo_description()).unwrap(), "kneeload.json", &demo_files()).unwrap();
    let db = Database::default_database();
    let e = sensitivity::grf(&t, &db, &[], 5.0).unwrap_err().to_string();
    assert_eq!(e, "GRF sensitivity fraction: 5 is out of range; expected 0 to 0.5");
    assert_eq!(
        sensitivity::check_mas_trials("MAS sensitivity trials", 0).unwrap_err().to_string(),
        "MAS sensitivity trials: 0 is out of range; expected 2 to 100"
    );
    assert_eq!(
        sensitivity::check_mas_delta_mm("MAS sensitivity displacement", f64::NAN).unwrap_err().to_string(),
        "MAS sensitivity displacement: NaN is out of range; expected 0 to 50 mm"
    );
    let p = kneeload::pipeline::prepare(&t, &db).unwrap();
    let e = sensitivity::mas(&p, &db, &[], 1, 0.01, &mut |_, _| true).unwrap_err().to_string();
    assert_eq!(e, "MAS sensitivity trials: 1 is out of range; expected 2 to 100");
    let e = sensitivity::mas(&p, &db, &[], 5, 0.1, &mut |_, _| true).unwrap_err().to_string();
    assert_eq!(e, "MAS sensitivity displacement: 100 is out of range; expected 0 to 50 mm");
}

/// `kneeload run --muscle-strength`: the set run and stated in summary.json, an unknown one
/// refused with the database's sets before anything is written.
#[test]
fn the_cli_runs_the_muscle_strength_set_it_is_given() {
    let cli = env!("CARGO_BIN_EXE_kneeload");
    let demo = fixture("demo-child");
    let out = std::env::temp_dir().join(format!("kneeload-strength-{}", std::process::id()));
    let o = std::process::Command::new(cli)
        .args(["run", demo.to_str().unwrap(), "--out", out.to_str().unwrap(), "--muscle-strength", "brand"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "error: settings.muscle_strength: \"brand\" is not a strength set of database \
         gait2392 (KneeLoad default) (expected one of: study, gait2392, rajagopal2016)\n"
    );
    assert!(!out.exists(), "nothing written");
    let o = std::process::Command::new(cli)
        .args(["run", demo.to_str().unwrap(), "--out", out.to_str().unwrap(), "--muscle-strength", "rajagopal2016"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["model"]["parameters"]["muscle_strength"], "rajagopal2016");
    assert!(summary["model"]["credits"].as_array().unwrap().iter().any(|c| c.as_str().unwrap().starts_with("Rajagopal A., Dembia C.L.")));
    std::fs::remove_dir_all(&out).ok();
}
