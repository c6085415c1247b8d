#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Consistency checks after parsing (issue 9 §1-§2): input that reads but cannot be right is
//! refused with the file, field or row, or flagged in frames.csv and summary.json; never a
//! normal-looking result. Each test feeds one bad input (the demo child's files, altered) and
//! asserts the exact outcome.

mod common;

use common::{fixture, with_time_limit};
use kneeload::input::{InputFlagKind, MemorySource, load_trial};
use kneeload::model::database::Database;
use kneeload::pipeline::Results;
use kneeload::report;
use serde_json::{Value, json};

fn demo_files() -> MemorySource {
    let mut files = std::collections::BTreeMap::new();
    for name in ["static.txt", "motion.txt", "kinetics.txt", "forceplates.txt", "emg.txt"] {
        files.insert(name.to_string(), std::fs::read_to_string(fixture("demo-child").join(name)).unwrap());
    }
    MemorySource { files, ..Default::default() }
}

fn description(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture("demo-child").join(name)).unwrap()).unwrap()
}

/// Load and run, under a cap on a hang.
fn outcome(desc: &Value, files: &MemorySource) -> Result<Results, String> {
    let (text, files) = (serde_json::to_string(desc).unwrap(), files.clone());
    with_time_limit(300, move || {
        let t = load_trial(&text, "kneeload.json", &files).map_err(|e| e.to_string())?;
        kneeload::pipeline::run(&t, &Database::default_database(), Default::default()).map_err(|e| e.to_string())
    })
}

fn error_of(desc: &Value, files: &MemorySource) -> String {
    match outcome(desc, files) {
        Err(e) => e,
        Ok(_) => panic!("expected a refusal"),
    }
}

/// Replace cell (1-based line `row`, 1-based tab-separated `column`) of a file.
fn set_cell(files: &mut MemorySource, file: &str, row: usize, column: usize, value: &str) {
    let text = &files.files[file];
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, line)| {
            if i + 1 != row {
                return line.to_string();
            }
            let mut cells: Vec<&str> = line.split('\t').collect();
            cells[column - 1] = value;
            cells.join("\t")
        })
        .collect();
    files.files.insert(file.to_string(), out.join("\n") + "\n");
}

fn cell(files: &MemorySource, file: &str, row: usize, column: usize) -> f64 {
    files.files[file].lines().nth(row - 1).unwrap().split('\t').nth(column - 1).unwrap().parse().unwrap()
}

/// Apply `f` to every cell of the columns `columns` (1-based) on data rows (line 6 on).
fn map_columns(files: &mut MemorySource, file: &str, columns: &[usize], f: impl Fn(f64) -> f64) {
    let text = &files.files[file];
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, line)| {
            if i < 5 {
                return line.to_string();
            }
            let mut cells: Vec<String> = line.split('\t').map(String::from).collect();
            for &c in columns {
                cells[c - 1] = format!("{}", f(cells[c - 1].parse().unwrap()));
            }
            cells.join("\t")
        })
        .collect();
    files.files.insert(file.to_string(), out.join("\n") + "\n");
}

#[test]
fn a_huge_coordinate_is_refused_by_row_and_column_in_bounded_time() {
    for value in ["123456789012345678901234567890", "-1e100"] {
        let mut files = demo_files();
        set_cell(&mut files, "motion.txt", 20, 5, value);
        let e = error_of(&description("kneeload.json"), &files);
        assert!(e.starts_with("motion.txt, row 20, column 5: marker \"LTH2\" X = "), "{e}");
        assert!(e.contains("beyond any capture volume (10000 m): a corrupt cell, or a wrong motion.length_unit"), "{e}");
    }
    // The static trial too.
    let mut files = demo_files();
    set_cell(&mut files, "static.txt", 7, 3, "1e12");
    let e = error_of(&description("kneeload.json"), &files);
    assert!(e.starts_with("static.txt, row 7, column 3: marker \"LASIS\" Y = 1e12 is 1e12 m"), "{e}");
}

/// OpenSim's walking trial with the cell: it hung forever in the rotation log.
#[test]
fn subject01_with_a_huge_coordinate_is_refused() {
    let Some(dir) = common::shared("subject01-walk") else { return };
    let mut files = MemorySource::default();
    for name in ["subject01_static.trc", "subject01_walk1.trc", "subject01_walk1_grf.mot"] {
        files.files.insert(name.to_string(), std::fs::read_to_string(dir.join(name)).unwrap());
    }
    set_cell(&mut files, "subject01_walk1.trc", 20, 36, "123456789012345678901234567890");
    let mut desc: Value = serde_json::from_str(&std::fs::read_to_string(fixture("subject01-walk").join("kneeload.json")).unwrap()).unwrap();
    desc["static"]["file"] = json!("subject01_static.trc");
    desc["motion"]["file"] = json!("subject01_walk1.trc");
    desc["force_plates"]["file"] = json!("subject01_walk1_grf.mot");
    let e = error_of(&desc, &files);
    assert!(e.starts_with("subject01_walk1.trc, row 20, column 36: marker \"R.Shank.Rear\" X12 = 1.2345678901234568e29"), "{e}");
}

#[test]
fn a_wrong_static_length_unit_is_diagnosed() {
    let mut d = description("kneeload.json");
    d["static"]["length_unit"] = json!("mm");
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: static.length_unit says mm; the markers of static.txt span a height of 0.764 mm, \
         0.00105x about half the subject's height of 1.32 m (subject.height_m): that suggests m; correct the unit"
    );
    // The other way: millimetre data declared as metres.
    let mut files = demo_files();
    let n = files.files["static.txt"].lines().nth(4).unwrap().split('\t').count();
    map_columns(&mut files, "static.txt", &(2..=n).collect::<Vec<_>>(), |v| v * 1000.0);
    let e = error_of(&description("kneeload.json"), &files);
    assert!(
        e.starts_with("kneeload.json: static.length_unit says m; the markers of static.txt span a height of 764 m, 1050x about half"),
        "{e}"
    );
    assert!(e.ends_with("that suggests mm; correct the unit"), "{e}");
}

#[test]
fn a_wrong_motion_length_unit_is_diagnosed() {
    let mut d = description("kneeload.json");
    d["motion"]["length_unit"] = json!("cm");
    let e = error_of(&d, &demo_files());
    assert!(e.starts_with("kneeload.json: motion.length_unit says cm; distances between markers of one segment in motion.txt are "), "{e}");
    assert!(e.ends_with(" cm, 0.00999x the same distances in the static trial static.txt: that suggests m; correct the unit"), "{e}");
}

#[test]
fn a_wrong_moment_unit_is_diagnosed_from_the_body_mass() {
    let mut d = description("kneeload.json");
    d["kinetics"]["moment_unit"] = json!("N.mm");
    let e = error_of(&d, &demo_files());
    assert!(e.starts_with("kneeload.json: kinetics.moment_unit says N.mm; the joint moments of kinetics.txt reach "), "{e}");
    assert!(e.ends_with("where walking and squatting give 0.5-3 N·m/kg: they suggest N.m"), "{e}");
    // Moments in N·mm declared as N·m.
    let mut files = demo_files();
    let moment_columns: Vec<usize> = [5, 11, 17, 23, 29, 35].iter().flat_map(|&c| c..c + 3).collect();
    map_columns(&mut files, "kinetics.txt", &moment_columns, |v| v * 1000.0);
    let e = error_of(&description("kneeload.json"), &files);
    assert!(e.starts_with("kneeload.json: kinetics.moment_unit says N.m;"), "{e}");
    assert!(e.ends_with("they suggest N.mm"), "{e}");
}

#[test]
fn frame_numbers_must_increase() {
    let mut files = demo_files();
    set_cell(&mut files, "kinetics.txt", 50, 1, "40");
    assert_eq!(
        error_of(&description("kneeload.json"), &files),
        "kinetics.txt, row 50, column 1: frame number 40 follows 44 on the row before: \
         frame numbers must increase strictly (a repeated, reordered or spliced row)"
    );
}

/// Files are aligned by frame number, not by row: kinetics that start at frame 11 are the
/// motion's frames 11 on, so the motion's first ten frames have no kinetics.
#[test]
fn kinetics_align_with_the_motion_by_frame_number() {
    let mut files = demo_files();
    let text = files.files["kinetics.txt"].clone();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for line in lines.iter_mut().skip(5) {
        let (item, rest) = line.split_once('\t').unwrap();
        *line = format!("{}\t{rest}", item.parse::<usize>().unwrap() + 10);
    }
    // Keep the record within the motion: drop the last ten rows.
    lines.truncate(lines.len() - 10);
    files.files.insert("kinetics.txt".into(), lines.join("\n") + "\n");
    let shifted = outcome(&description("kneeload.json"), &files).unwrap();
    for f in 0..10 {
        assert!(!shifted.frames[f][0].status.solved(), "frame {f} has no kinetics");
    }
    // The motion's frame 20 has the file's frame 10 kinetics (its 11th row, now numbered 21).
    let desc = serde_json::to_string(&description("kneeload.json")).unwrap();
    let (a, b) = (load_trial(&desc, "kneeload.json", &files).unwrap(), load_trial(&desc, "kneeload.json", &demo_files()).unwrap());
    let (ka, kb) = (a.kinetics.unwrap(), b.kinetics.unwrap());
    assert_eq!(ka.frames[20], kb.frames[10]);
    assert_ne!(ka.frames[20], kb.frames[20]);
}

#[test]
fn a_plate_rate_that_stretches_the_record_is_refused() {
    let mut d = description("kneeload-plates.json");
    d["force_plates"]["rate_hz"] = json!(100.0);
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: force_plates.rate_hz is 100 Hz, so the 23001 samples of forceplates.txt last 230 s, but the \
         motion (motion.txt) lasts 23 s; at 1000 Hz they would match: check force_plates.rate_hz (and the motion's rate)"
    );
}

#[test]
fn a_marker_jump_flags_its_frames_and_leaves_them_out_of_the_peaks() {
    let mut files = demo_files();
    // LTH1's X on frame 1000 (line 1005) moved by 0.3 m: a spike.
    let x = cell(&files, "motion.txt", 1005, 2);
    set_cell(&mut files, "motion.txt", 1005, 2, &format!("{}", x + 0.3));
    let r = outcome(&description("kneeload.json"), &files).unwrap();
    assert_eq!(r.input_flags.len(), 1, "{:?}", r.input_flags);
    let flag = &r.input_flags[0];
    assert_eq!(flag.kind, InputFlagKind::MarkerJump);
    assert_eq!(flag.signal, "motion.txt: marker LTH1");
    // Frames in messages are 1-based (the spike is frame 1000, row 1005); the worst step is the
    // one back.
    assert!(
        flag.message
            .starts_with("motion.txt: marker LTH1 jumps 301 mm between frames 1000 and 1001 (rows 1005 and 1006), more than the 50 mm"),
        "{}",
        flag.message
    );
    assert!(flag.message.ends_with("frames 990-1010 are input outliers, left out of the peaks"), "{}", flag.message);
    // The spike and its neighbours, spread by the 6 Hz filter (9 frames each side).
    assert_eq!(flag.frames, (989..=1009).collect::<Vec<_>>());
    let s = report::summary(&r, 0.0);
    assert_eq!(s.input_outlier_frames, 21);
    let csv = report::frames_csv(&r);
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].ends_with(",input_outliers"));
    assert!(rows[1 + 999].ends_with(",marker_jump: motion.txt: marker LTH1"), "{}", rows[1 + 999]);
    assert!(rows[1 + 988].ends_with(','), "{}", rows[1 + 988]);
    assert!(report::summary_text(&s, None).contains("input flag: 21 frame(s) with input outliers are left out of the peaks"));
    let json: Value = serde_json::from_str(&report::summary_json(&s)).unwrap();
    assert_eq!(json["input_flags"][0]["kind"], "marker_jump");
}

#[test]
fn a_kinetics_value_beyond_the_physical_is_flagged_and_left_out_of_the_peaks() {
    let mut files = demo_files();
    // The left knee moment's X (column 11) on frame 1458 (the left knee peak's, 14.57 s).
    set_cell(&mut files, "kinetics.txt", 1463, 11, "1e6");
    let r = outcome(&description("kneeload.json"), &files).unwrap();
    let plain = outcome(&description("kneeload.json"), &demo_files()).unwrap();
    assert_eq!(r.input_flags.len(), 1, "{:?}", r.input_flags);
    let flag = &r.input_flags[0];
    assert_eq!(flag.kind, InputFlagKind::KineticsOutlier);
    assert_eq!(flag.signal, "kinetics.txt: the left knee moment (LKNEE_MOMENT)");
    assert_eq!(flag.frames, vec![1457]);
    assert!(
        flag.message
            .contains("beyond the 10 xBW·m a body can bear (settings.input_checks.max_moment_bw_m): frames 1458 are input outliers"),
        "{}",
        flag.message
    );
    // Without the frame the peak is what the clean data give elsewhere, never the outlier's.
    let (s, p) = (report::summary(&r, 0.0), report::summary(&plain, 0.0));
    assert!(s.peaks.left.knee_total_bw <= p.peaks.left.knee_total_bw + 1e-12);
    assert!(s.peaks.left.knee_total_bw.is_finite() && s.peaks.left.knee_total_bw > 1.0);
}

#[test]
fn dead_empty_and_unloaded_plates_are_refused() {
    let d = description("kneeload-plates.json");
    // FP2's force: columns 11-13.
    let mut files = demo_files();
    map_columns(&mut files, "forceplates.txt", &[11, 12, 13], |_| 0.0);
    assert_eq!(
        error_of(&d, &files),
        "forceplates.txt: plate 2 (FORCE:FP2) (force_plates.plates[1]) reads exactly zero throughout: \
         a dead or unconnected plate; remove it from force_plates.plates, or check its channels"
    );
    let mut files = demo_files();
    map_columns(&mut files, "forceplates.txt", &[11, 12, 13], |_| f64::NAN);
    assert!(
        error_of(&d, &files)
            .starts_with("forceplates.txt: plate 2 (FORCE:FP2) (force_plates.plates[1]) has no valid force sample (all NaN or empty)")
    );
    // Assigned to a foot but never loaded: a tenth of the force stays under the 20 N threshold.
    let mut files = demo_files();
    map_columns(&mut files, "forceplates.txt", &[11, 12, 13], |v| v * 0.01);
    let mut d2 = d.clone();
    d2["force_plates"]["plates"][1]["foot"] = json!("right");
    let e = error_of(&d2, &files);
    assert!(
        e.starts_with(
            "forceplates.txt: plate 2 (FORCE:FP2) (force_plates.plates[1]) is assigned \
             to the right foot but never reaches the contact threshold of 20 N"
        ),
        "{e}"
    );
}

#[test]
fn a_contact_threshold_above_the_body_weight_is_refused() {
    let mut d = description("kneeload-plates.json");
    d["subject"]["mass_kg"] = json!(18.0);
    d["settings"] = json!({ "inverse_dynamics": { "plates": { "contact_threshold_n": 190.0 } } });
    assert_eq!(
        error_of(&d, &demo_files()),
        "settings.inverse_dynamics.plates.contact_threshold_n: 190 N is at or above the subject's body weight \
         (177 N for 18 kg): no contact could ever be found; expected a threshold well below it (default 20 N)"
    );
}

#[test]
fn a_body_mass_the_plates_contradict_is_flagged_with_both_numbers() {
    let mut d = description("kneeload-plates.json");
    d["subject"]["mass_kg"] = json!(40.0);
    let r = outcome(&d, &demo_files()).unwrap();
    let flags: Vec<_> = r.input_flags.iter().filter(|f| f.kind == InputFlagKind::BodyMass).collect();
    assert_eq!(flags.len(), 1, "{:?}", r.input_flags);
    let m = &flags[0].message;
    assert!(m.starts_with("body mass: subject.mass_kg is 40 kg, but the force plates (forceplates.txt) carry "), "{m}");
    // The squat never leaves the plates: the whole trial's mean.
    assert!(
        m.contains(" N over the whole trial, i.e. 35 kg (-12 %, more than the 10 % of settings.input_checks.body_mass_tolerance)"),
        "{m}"
    );
    // The true mass passes.
    assert!(outcome(&description("kneeload-plates.json"), &demo_files()).unwrap().input_flags.is_empty());
}

#[test]
fn a_plate_assignment_the_centres_of_pressure_contradict_is_refused() {
    // FP1 is under the left foot, FP2 under the right.
    let mut d = description("kneeload-plates.json");
    d["force_plates"]["plates"][0]["foot"] = json!("left");
    d["force_plates"]["plates"][1]["foot"] = json!("right");
    assert!(outcome(&d, &demo_files()).is_ok());
    d["force_plates"]["plates"][0]["foot"] = json!("right");
    let e = error_of(&d, &demo_files());
    assert!(
        e.starts_with(
            "forceplates.txt: plate 1 (FORCE:FP1) (force_plates.plates[0]) is \
             assigned to the right foot, but while loaded its centre of pressure lies "
        ),
        "{e}"
    );
    assert!(
        e.ends_with(
            " mm nearer the left foot (median): the assignment contradicts the centres of pressure; set \"foot\": \"left\" or \"auto\""
        ),
        "{e}"
    );
}

#[test]
fn a_marker_listed_for_two_segments_is_refused() {
    let mut d = description("kneeload.json");
    d["tracking"]["left_shank"] = json!(["LSH1", "LSH2", "LTH1"]);
    assert_eq!(
        error_of(&d, &demo_files()),
        "kneeload.json: tracking.left_thigh and tracking.left_shank both list \
         marker \"LTH1\": a marker is fixed to one segment; remove it from one list"
    );
}

#[test]
fn a_cluster_on_the_wrong_segment_is_refused() {
    let mut d = description("kneeload.json");
    d["tracking"]["left_thigh"] = json!(["RTH1", "RTH2", "RTH3", "RTH4"]);
    d["tracking"]["right_thigh"] = json!(["LTH1", "LTH2", "LTH3", "LTH4"]);
    let e = error_of(&d, &demo_files());
    assert!(e.starts_with("tracking.left_thigh: marker \"RTH1\" lies "), "{e}");
    assert!(e.contains(" mm from the left thigh's bone line in the static trial static.txt (at most "), "{e}");
}

/// A shank whose markers move rigidly with the thigh (the knee never bends though the thigh
/// turns): the knee is flagged for the whole run.
#[test]
fn a_frozen_joint_is_flagged() {
    use kneeload::anatomy::{Segment, SegmentKind, Side};
    use kneeload::geom::{Mat3, Pose};
    let t = common::trial(&fixture("demo-child"));
    let db = Database::default_database();
    let prep = kneeload::pipeline::prepare(&t, &db).unwrap();
    assert!(kneeload::subject::frozen_joints(&prep.poses, &prep.motion).is_empty());
    let mut poses = prep.poses.clone();
    let (thigh, shank) = (Segment::new(SegmentKind::Thigh, Side::Left).index(), Segment::new(SegmentKind::Shank, Side::Left).index());
    let offset: Pose = {
        let (a, b) = (poses.frames[0][thigh].unwrap(), poses.frames[0][shank].unwrap());
        a.inverse().compose(&b)
    };
    for fr in poses.frames.iter_mut() {
        fr[shank] = fr[thigh].map(|a| a.compose(&offset));
    }
    let flags = kneeload::subject::frozen_joints(&poses, &prep.motion);
    assert_eq!(flags.len(), 1, "{flags:?}");
    assert_eq!(flags[0].kind, InputFlagKind::FrozenJoint);
    assert_eq!(flags[0].signal, "left knee");
    assert!(flags[0].message.contains("check tracking.left_thigh and tracking.left_shank"), "{}", flags[0].message);
    let _ = Mat3::identity();
}
