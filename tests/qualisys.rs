#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Qualisys Track Manager 3D TSV exports (`format: "qtsv"`): the layout QTM writes (with and
//! without the Frame / Time columns of QTM 2.13 and later), its "not seen" zeros as gaps, a
//! catalogue of broken files with the row and column each message names, and the invariance that
//! matters: the demo child's markers written as a QTM export give the same loads as the
//! Visual3D files they came from.

mod common;

use common::{fixture, trial};
use kneeload::io::{FileFormat, SignalFile};
use std::fmt::Write as _;

/// A QTM 2.13+ export of two markers over three frames at 100 Hz, RASI unseen in frame 2.
fn small(frame_columns: bool) -> String {
    let mut s = String::from(
        "NO_OF_FRAMES\t3\nNO_OF_CAMERAS\t8\nNO_OF_MARKERS\t2\nFREQUENCY\t100\nNO_OF_ANALOG\t0\nANALOG_FREQUENCY\t0\nDESCRIPTION\t--\n\
         TIME_STAMP\t2026-12-21, 10:26:20.123\t12345.678\nDATA_INCLUDED\t3D\nEVENT\tRHS\t2\t0.010\nEVENT\tLTO\t3\t0.020\n\
         MARKER_NAMES\tLASI\tRASI\nTRAJECTORY_TYPES\tMeasured\tMeasured\n",
    );
    let rows = [
        [617.2, 1055.3, 170.8, 639.6, 1044.3, -88.9],
        [618.0, 1055.0, 171.0, 0.0, 0.0, 0.0],
        [619.25, 1054.5, 171.5, 641.0, 1044.0, -88.5],
    ];
    if frame_columns {
        s += "Frame\tTime\tLASI X\tLASI Y\tLASI Z\tRASI X\tRASI Y\tRASI Z\n";
    }
    for (i, r) in rows.iter().enumerate() {
        if frame_columns {
            write!(s, "{}\t{:.5}\t", i + 1, i as f64 / 100.0).unwrap();
        }
        s += &r.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join("\t");
        s += "\n";
    }
    s
}

fn parse(text: &str) -> SignalFile {
    FileFormat::Qtsv.parse(text, "walk01.tsv").unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> String {
    FileFormat::Qtsv.parse(text, "walk01.tsv").unwrap_err().to_string()
}

#[test]
fn a_qtm_export_reads_as_written_with_its_zeros_as_gaps() {
    for frame_columns in [true, false] {
        let text = small(frame_columns);
        assert_eq!(FileFormat::detect(&text), Some(FileFormat::Qtsv));
        let f = parse(&text);
        assert_eq!((f.frames, f.rate_hz, f.length_unit.as_deref()), (3, Some(100.0), Some("mm")));
        assert_eq!(f.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(), ["LASI", "RASI"]);
        assert_eq!(f.signals[0].components, ["X", "Y", "Z"]);
        assert_eq!(f.time.as_deref(), Some(&[0.0, 0.01, 0.02][..]));
        assert_eq!(f.items.as_deref(), Some(&[1.0, 2.0, 3.0][..]));
        let lead = if frame_columns { 2 } else { 0 };
        assert_eq!(f.signals[1].columns, [lead + 4, lead + 5, lead + 6]);
        assert_eq!(f.first_data_line, if frame_columns { 15 } else { 14 });
        let v = f.vector3("LASI").unwrap();
        assert_eq!((v[2].x, v[2].y, v[2].z), (619.25, 1054.5, 171.5));
        let r = f.vector3("RASI").unwrap();
        assert!(r[1].iter().all(|c| c.is_nan()), "QTM's 0 0 0 is a gap: {:?}", r[1]);
        assert_eq!(r[2].x, 641.0);
        assert_eq!(f.header["EVENT 1"], "RHS\t2\t0.010");
        assert_eq!(f.header["EVENT 2"], "LTO\t3\t0.020");
        assert_eq!(f.header["TIME_STAMP"], "2026-12-21, 10:26:20.123\t12345.678");
    }
    // A zero on one or two axes is a coordinate, not a gap.
    let f = parse(&small(true).replace("641.000\t1044.000", "0.000\t1044.000"));
    assert_eq!(f.vector3("RASI").unwrap()[2].x, 0.0);
    // CRLF line ends and a BOM, as Windows tools write.
    let crlf = format!("\u{feff}{}", small(true).replace('\n', "\r\n"));
    assert_eq!(format!("{:?}", parse(&crlf).signals), format!("{:?}", parse(&small(true)).signals), "NaN gaps compare by their text");
}

#[test]
fn a_broken_qtm_export_is_refused_with_its_row_and_column() {
    let base = small(true);
    let cases: Vec<(String, &str)> = vec![
        (
            base.replacen("NO_OF_FRAMES\t3", "FRAMES\t3", 1),
            "walk01.tsv, row 1, column 1: found \"FRAMES\" where \"NO_OF_FRAMES\" was expected",
        ),
        (base.replace("DATA_INCLUDED\t3D", "DATA_INCLUDED\t6D"), "row 9, column 2: DATA_INCLUDED is \"6D\" (expected 3D"),
        (
            base.replace("NO_OF_FRAMES\t3", "NO_OF_FRAMES\t4"),
            "row 1, column 2: NO_OF_FRAMES is 4 but the file has 3 data rows (rows 15-17)",
        ),
        (
            base.replace("NO_OF_MARKERS\t2", "NO_OF_MARKERS\t3"),
            "row 3, column 2: NO_OF_MARKERS is 3 but MARKER_NAMES (row 12) names 2 markers",
        ),
        (base.replace("FREQUENCY\t100\n", ""), "no FREQUENCY line in the header"),
        (base.replace("FREQUENCY\t100", "FREQUENCY\tfast"), "row 4, column 2: FREQUENCY \"fast\" is not a number"),
        (base.replace("FREQUENCY\t100", "FREQUENCY\t0"), "row 4, column 2: FREQUENCY is 0"),
        (base.replace("MARKER_NAMES\tLASI\tRASI", "MARKER_NAMES\tLASI\tLASI"), "row 12, column 3: marker \"LASI\" appears twice"),
        (base.replace("RASI X\tRASI Y", "RASI X\tRASIY"), "row 14, column 7: found \"RASIY\" where \"RASI Y\" was expected"),
        (
            base.replace("\t1054.500\t", "\t1054,500\t"),
            "row 17, column 4: \"1054,500\" is not a number (expected a decimal number, or an \
             empty cell / NaN for a gap; the decimal separator must be a point, not a comma)",
        ),
        (
            base.replace("\t-88.500\n", "\n"),
            "row 17, column 8: the row ends after 7 fields (expected 8 fields: Frame, Time and X Y Z for each of the 2 markers)",
        ),
        (base.replace("3\t0.02000\t", "3\t0.01000\t"), "row 17, column 2: time 0.01 s is not after the previous row's 0.01 s"),
        (base.replace("TRAJECTORY_TYPES", "trajectory types"), "row 13, column 1: found \"trajectory types\" in the header"),
        (base.replace("EVENT\tLTO", "DESCRIPTION\tLTO"), "header key \"DESCRIPTION\" appears twice, in rows 7 and 11"),
        (
            base.lines().take(14).map(|l| format!("{l}\n")).collect(),
            "the file has no data rows (expected rows of numbers after the header, which ends at row 14)",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "expected\n  {want}\ngot\n  {e}");
    }
    // Another format's file read as QTM says what it looks like.
    let trc = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n100\tmm\nFrame#\tTime\tLASI\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n";
    assert!(err(trc).contains("this looks like a TRC marker file"), "{}", err(trc));
}

/// The demo child's marker signals of a Visual3D export, as a QTM 2.13+ export in mm.
fn as_qtm(v3d: &SignalFile, rate_hz: f64) -> String {
    let markers: Vec<_> = v3d.signals.iter().filter(|s| s.data.len() == 3).collect();
    let mut s = format!(
        "NO_OF_FRAMES\t{}\nNO_OF_CAMERAS\t10\nNO_OF_MARKERS\t{}\nFREQUENCY\t{rate_hz}\nDATA_INCLUDED\t3D\nMARKER_NAMES",
        v3d.frames,
        markers.len()
    );
    for m in &markers {
        s += "\t";
        s += &m.name;
    }
    s += "\nFrame\tTime";
    for m in &markers {
        write!(s, "\t{0} X\t{0} Y\t{0} Z", m.name).unwrap();
    }
    s += "\n";
    for i in 0..v3d.frames {
        write!(s, "{}\t{}", i + 1, i as f64 / rate_hz).unwrap();
        for m in &markers {
            for c in &m.data {
                // The gaps as QTM writes them: all three axes 0.
                let v = if m.data.iter().any(|c| c[i].is_nan()) { 0.0 } else { c[i] * 1000.0 };
                write!(s, "\t{v}").unwrap();
            }
        }
        s += "\n";
    }
    s
}

#[test]
fn the_demo_child_from_qtm_exports_has_the_loads_of_its_visual3d_files() {
    let demo = fixture("demo-child");
    let dir = common::demo_copy("qtsv");
    let mut d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(demo.join("kneeload.json")).unwrap()).unwrap();
    for (part, file) in [("static", "static.tsv"), ("motion", "motion.tsv")] {
        let from = d[part]["file"].as_str().unwrap().to_string();
        let v3d = FileFormat::V3d.parse(&std::fs::read_to_string(demo.join(&from)).unwrap(), &from).unwrap();
        std::fs::write(dir.join(file), as_qtm(&v3d, d["motion"]["rate_hz"].as_f64().unwrap())).unwrap();
        d[part]["file"] = file.into();
        d[part]["format"] = "qtsv".into();
        // The export states mm; the description's metres would contradict it.
        d[part].as_object_mut().unwrap().remove("length_unit");
    }
    std::fs::write(dir.join("kneeload.json"), serde_json::to_string(&d).unwrap()).unwrap();
    let (v3d, qtm) = (common::run(&trial(&demo), None), common::run(&trial(&dir), None));
    std::fs::remove_dir_all(&dir).ok();
    let worst = common::max_jcf_difference(&qtm, &v3d);
    // mm and back is exact to a few ulps; the loads agree to far below anything printed.
    assert!(worst <= 1e-9, "largest difference of a joint contact force: {worst:e} xBW");
    let f = qtm.forces_n.iter().zip(&v3d.forces_n).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(f <= 1e-6, "largest difference of a muscle force: {f:e} N");
    println!("demo child from QTM exports: largest JCF difference {worst:.2e} xBW, muscle force {f:.2e} N");
}
