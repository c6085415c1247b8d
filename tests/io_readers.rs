#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! File-format readers and writers (`kneeload::io`): round trips, OpenSim's example files,
//! malformed files with their exact messages, and robustness against arbitrary text.

mod common;

use kneeload::io::{FileFormat, Signal, SignalFile, WriteOptions, mot, trc, v3d};
use std::collections::BTreeMap;
use std::path::PathBuf;

// ---------------------------------------------------------------------------------------------
// Helpers

/// A file of OpenSim's example trial, read from `../shared` beside the package; `None` (with a
/// printed notice) when that folder is absent outside CI ([`common::shared`]), so the test skips.
fn shared(name: &str) -> Option<String> {
    let path = common::shared(&format!("subject01-walk/{name}"))?;
    Some(std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

/// A fixture under fixtures/io/.
fn fixture(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/io").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Deterministic pseudo-random numbers (xorshift64*), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// A sample with awkward digits: mostly ordinary magnitudes, sometimes tiny or huge, a
    /// negative zero, or a gap.
    fn sample(&mut self) -> f64 {
        match self.below(40) {
            0 => f64::NAN,
            1 => -0.0,
            2 => (self.unit() - 0.5) * 1e-9,
            3 => (self.unit() - 0.5) * 1e18,
            _ => (self.unit() - 0.5) * 2000.0,
        }
    }
}

fn signal(name: &str, kind: Option<&str>, folder: Option<&str>, source: Option<&str>, components: &[&str], first_column: usize) -> Signal {
    Signal {
        name: name.into(),
        kind: kind.map(Into::into),
        folder: folder.map(Into::into),
        source: source.map(Into::into),
        components: components.iter().map(|c| c.to_string()).collect(),
        columns: (first_column..first_column + components.len()).collect(),
        data: Vec::new(),
    }
}

/// Fill every signal with `frames` samples.
fn fill(signals: &mut [Signal], frames: usize, rng: &mut Rng) {
    for s in signals {
        s.data = (0..s.components.len()).map(|_| (0..frames).map(|_| rng.sample()).collect()).collect();
    }
}

/// Bitwise equality, NaN matching NaN (a gap reads back as a gap).
fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

fn assert_same_values(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(same(*x, *y), "{what}[{i}]: wrote {x:e} ({:#x}), read {y:e} ({:#x})", x.to_bits(), y.to_bits());
    }
}

fn assert_same_option_values(what: &str, a: &Option<Vec<f64>>, b: &Option<Vec<f64>>) {
    match (a, b) {
        (Some(a), Some(b)) => assert_same_values(what, a, b),
        (None, None) => {}
        _ => panic!("{what}: one is None: {:?} vs {:?}", a.is_some(), b.is_some()),
    }
}

/// Everything but `header`, values bitwise.
fn assert_same_file(expected: &SignalFile, got: &SignalFile) {
    assert_eq!(expected.file, got.file);
    assert_eq!(expected.format, got.format);
    assert_eq!(expected.frames, got.frames);
    assert_eq!(expected.rate_hz.map(f64::to_bits), got.rate_hz.map(f64::to_bits), "rate {:?} vs {:?}", expected.rate_hz, got.rate_hz);
    assert_same_option_values("time", &expected.time, &got.time);
    assert_same_option_values("items", &expected.items, &got.items);
    assert_eq!(expected.length_unit, got.length_unit);
    assert_eq!(expected.first_data_line, got.first_data_line);
    assert_eq!(expected.signals.len(), got.signals.len(), "signal count");
    for (e, g) in expected.signals.iter().zip(&got.signals) {
        assert_eq!(
            (&e.name, &e.kind, &e.folder, &e.source, &e.components, &e.columns),
            (&g.name, &g.kind, &g.folder, &g.source, &g.components, &g.columns)
        );
        assert_eq!(e.data.len(), g.data.len());
        for (c, (de, dg)) in e.data.iter().zip(&g.data).enumerate() {
            assert_same_values(&format!("{}[{c}]", e.name), de, dg);
        }
    }
}

/// `text` with its line `n` (1-based) replaced.
fn replace_line(text: &str, n: usize, line: &str) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    lines[n - 1] = line;
    lines.join("\n")
}

fn err_v3d(text: &str) -> String {
    v3d::parse(text, "static.txt").expect_err("expected an error").to_string()
}
fn err_trc(text: &str) -> String {
    trc::parse(text, "walk.trc").expect_err("expected an error").to_string()
}
fn err_mot(text: &str) -> String {
    mot::parse(text, "grf.mot").expect_err("expected an error").to_string()
}

/// A small valid Visual3D export (lines joined with `\n`).
fn small_v3d() -> String {
    [
        "\tC:\\data\\squat01.c3d\tC:\\data\\squat01.c3d\tC:\\data\\squat01.c3d\tC:\\data\\squat01.c3d",
        "\tRKNEE\tRKNEE\tRKNEE\tFP1",
        "\tLINK_MODEL_BASED\tLINK_MODEL_BASED\tLINK_MODEL_BASED\tFORCE",
        "\tPROCESSED\tPROCESSED\tPROCESSED\tORIGINAL",
        "ITEM\tX\tY\tZ\tZ",
        "1\t0.5\t-1.25\t3\t650.5",
        "2\t0.625\t\t3.5\tNaN",
        "3\t0.75\t-1.5\t4\t652",
        "",
    ]
    .join("\n")
}

/// A small valid TRC file.
fn small_trc() -> String {
    [
        "PathFileType\t4\t(X/Y/Z)\twalk.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        "100.00\t100.00\t3\t2\tmm\t100.00\t1\t3",
        "Frame#\tTime\tRASI\t\t\tLASI\t\t",
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2",
        "",
        "1\t0.00\t1\t2\t3\t4\t5\t6",
        "2\t0.01\t1.5\t2.5\t3.5\t\t\t",
        "3\t0.02\t2\t3\t4\t5\t6\t7",
        "",
    ]
    .join("\n")
}

/// A small valid MOT file.
/// A Qualisys TSV export (QTM 2.13+ layout) of one marker over two frames, unseen in the second.
fn small_qtsv() -> String {
    "NO_OF_FRAMES\t2\nNO_OF_MARKERS\t1\nFREQUENCY\t100\nDATA_INCLUDED\t3D\nMARKER_NAMES\tA\n\
     Frame\tTime\tA X\tA Y\tA Z\n1\t0.000\t1.5\t2\t3\n2\t0.010\t0.000\t0.000\t0.000\n"
        .to_string()
}

fn small_nexus() -> String {
    "Devices\n200\n,,FP1 - Force,,\nFrame,Sub Frame,Fx,Fy,Fz\n,,N,N,N\n1,0,1,2,3\n1,1,1,2,4\n2,0,1,2,5\n\n\
     Trajectories\n100\n,,S:A,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n1,,1.5,2,3\n2,,,,\n"
        .to_string()
}

fn small_mot() -> String {
    [
        "grf.mot",
        "version=1",
        "nRows=3",
        "nColumns=4",
        "inDegrees=yes",
        "endheader",
        "time\tground_force_vx\tground_force_vy\tground_force_vz",
        "0\t1.5\t700\t-3",
        "0.0017\t1.75\t701\t-3.5",
        "0.0033\t2\t702.5\tNaN",
        "",
    ]
    .join("\n")
}

// ---------------------------------------------------------------------------------------------
// Visual3D

#[test]
fn v3d_small_file_reads_as_written() {
    let f = v3d::parse(&small_v3d(), "squat.txt").unwrap();
    assert_eq!(f.format, FileFormat::V3d);
    assert_eq!(f.frames, 3);
    assert_eq!(f.rate_hz, None);
    assert_eq!(f.time, None);
    assert_eq!(f.items, Some(vec![1.0, 2.0, 3.0]));
    assert_eq!(f.first_data_line, 6);
    assert_eq!(f.signals.len(), 2);
    let knee = &f.signals[0];
    assert_eq!(knee.name, "RKNEE");
    assert_eq!(knee.kind.as_deref(), Some("LINK_MODEL_BASED"));
    assert_eq!(knee.folder.as_deref(), Some("PROCESSED"));
    assert_eq!(knee.source.as_deref(), Some("C:\\data\\squat01.c3d"));
    assert_eq!(knee.components, ["X", "Y", "Z"]);
    assert_eq!(knee.columns, [2, 3, 4]);
    assert_eq!(knee.data[0], [0.5, 0.625, 0.75]);
    assert!(knee.data[1][1].is_nan(), "an empty cell is a gap");
    assert!(f.signals[1].data[0][1].is_nan(), "NaN is a gap");
    assert_eq!(f.signals[1].columns, [5]);
    let v = f.vector3("RKNEE").unwrap();
    assert_eq!((v[2].x, v[2].y, v[2].z), (0.75, -1.5, 4.0));
}

#[test]
fn v3d_tolerates_crlf_bom_trailing_tabs_blank_end_and_empty_first_row() {
    let clean = v3d::parse(&small_v3d(), "squat.txt").unwrap();
    // CRLF, a BOM, trailing tabs on every line, blank lines at the end.
    let messy: String =
        "\u{feff}".to_string() + &small_v3d().lines().map(|l| format!("{l}\t\t\r\n")).collect::<String>() + "\r\n\t\t\r\n\n";
    let f = v3d::parse(&messy, "squat.txt").unwrap();
    assert_same_file(&clean, &f);

    // An entirely empty row 1 (no source files): same signals, without sources.
    let mut lines: Vec<String> = small_v3d().lines().map(String::from).collect();
    lines[0] = "\t\t\t\t".into();
    let f = v3d::parse(&lines.join("\n"), "squat.txt").unwrap();
    assert_eq!(f.signals.len(), 2);
    assert!(f.signals.iter().all(|s| s.source.is_none()));
    lines[0] = String::new();
    let g = v3d::parse(&lines.join("\n"), "squat.txt").unwrap();
    assert_same_file(&f, &g);
}

#[test]
fn v3d_same_name_with_other_type_is_a_separate_signal() {
    let text = [
        "\ta.c3d\ta.c3d\ta.c3d\ta.c3d\ta.c3d\ta.c3d",
        "\tFP1\tFP1\tFP1\tFP1\tFP1\tFP1",
        "\tFORCE\tFORCE\tFORCE\tCOFP\tCOFP\tCOFP",
        "\tORIGINAL\tORIGINAL\tORIGINAL\tORIGINAL\tORIGINAL\tORIGINAL",
        "ITEM\tX\tY\tZ\tX\tY\tZ",
        "1\t1\t2\t3\t0.1\t0.2\t0",
    ]
    .join("\n");
    let f = v3d::parse(&text, "fp.txt").unwrap();
    assert_eq!(f.signals.len(), 2);
    assert_eq!(f.find("COFP:FP1").unwrap().data[0], [0.1]);
    assert_eq!(f.find("FORCE:FP1").unwrap().columns, [2, 3, 4]);
    assert_eq!(
        f.find("FP1").unwrap_err().to_string(),
        "fp.txt: signal name \"FP1\" is ambiguous: it appears with types FORCE, COFP; write TYPE:NAME, for example \"FORCE:FP1\""
    );
}

/// A Visual3D file of several signals, 1500 frames, gaps and awkward values.
fn v3d_example(rng: &mut Rng) -> SignalFile {
    let src = Some("C:\\data\\squat01.c3d");
    let mut signals = vec![
        signal("RKNEE_MOMENT", Some("LINK_MODEL_BASED"), Some("PROCESSED"), src, &["X", "Y", "Z"], 2),
        signal("FP1", Some("FORCE"), Some("ORIGINAL"), src, &["X", "Y", "Z"], 5),
        signal("FP1", Some("COFP"), Some("ORIGINAL"), src, &["X", "Y", "Z"], 8),
        signal("EMG_VM", Some("ANALOG"), Some("ORIGINAL"), src, &["0"], 11),
        signal("R.ASIS", Some("TARGET"), Some("ORIGINAL"), None, &["X", "Y", "Z"], 12),
        signal("R.ASIS", Some("TARGET"), Some("ORIGINAL"), Some("D:\\other.c3d"), &["X", "Y", "Z"], 15),
        signal("NO_TYPE", None, None, src, &["X"], 18),
    ];
    let frames = 1500;
    fill(&mut signals, frames, rng);
    SignalFile::v3d("squat.txt", frames, signals)
}

#[test]
fn v3d_round_trip_is_exact() {
    let f = v3d_example(&mut Rng(7));
    let text = v3d::write(&f);
    let g = v3d::parse(&text, "squat.txt").unwrap();
    assert_same_file(&f, &g);
    assert_eq!(g.header, f.header);
    assert_eq!(FileFormat::detect(&text), Some(FileFormat::V3d));
    // Writing what was read gives the same text.
    assert_eq!(v3d::write(&g), text);
}

#[test]
fn v3d_fixed_decimals_round_to_the_decimals() {
    let f = v3d_example(&mut Rng(8));
    let text = v3d::write_with(&f, &WriteOptions { decimals: Some(6) });
    assert!(text.lines().nth(5).unwrap().split('\t').nth(1).unwrap().split('.').nth(1).unwrap().len() == 6);
    let g = v3d::parse(&text, "squat.txt").unwrap();
    for (s, t) in f.signals.iter().zip(&g.signals) {
        for (a, b) in s.data.iter().flatten().zip(t.data.iter().flatten()) {
            assert!((a.is_nan() && b.is_nan()) || (a - b).abs() <= 0.5e-6 * (1.0 + 1e-9 * a.abs()), "{a} vs {b}");
        }
    }
}

#[test]
fn v3d_writer_numbers_missing_items() {
    let mut f = v3d_example(&mut Rng(9));
    let items = f.items.take();
    let g = v3d::parse(&v3d::write(&f), "squat.txt").unwrap();
    assert_eq!(g.items, items);
}

// ---------------------------------------------------------------------------------------------
// TRC

#[test]
fn trc_small_file_reads_as_written() {
    let f = trc::parse(&small_trc(), "walk.trc").unwrap();
    assert_eq!(f.format, FileFormat::Trc);
    assert_eq!((f.frames, f.rate_hz, f.length_unit.as_deref(), f.first_data_line), (3, Some(100.0), Some("mm"), 7));
    assert_eq!(f.time, Some(vec![0.0, 0.01, 0.02]));
    assert_eq!(f.items, Some(vec![1.0, 2.0, 3.0]));
    assert_eq!(f.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(), ["RASI", "LASI"]);
    assert_eq!(f.signals[1].components, ["X2", "Y2", "Z2"]);
    assert_eq!(f.signals[1].columns, [6, 7, 8]);
    assert!(f.signals[1].data.iter().all(|c| c[1].is_nan()), "a missing marker is a gap");
    assert_eq!(f.signals[1].data[2][2], 7.0);
    assert_eq!(f.header["Units"], "mm");
    assert_eq!(f.header["DataRate"], "100.00");
    assert_eq!(f.header[trc::KEY_FILE_NAME], "walk.trc");
    assert_eq!(f.header[trc::KEY_PATH_FILE_TYPE], "4");
    // Without the blank line after the header, and with CRLF.
    let no_blank = small_trc().replacen("Z2\n\n", "Z2\n", 1).replace('\n', "\r\n");
    let g = trc::parse(&no_blank, "walk.trc").unwrap();
    assert_eq!(g.first_data_line, 6);
    let mut f6 = f.clone();
    f6.first_data_line = 6;
    assert_same_file(&f6, &g);
}

fn trc_example(rng: &mut Rng, markers: usize, frames: usize) -> SignalFile {
    let mut signals: Vec<Signal> = (0..markers)
        .map(|k| {
            let n = k + 1;
            signal(&format!("M{n}.Marker"), None, None, None, &[&format!("X{n}"), &format!("Y{n}"), &format!("Z{n}")], 3 + 3 * k)
        })
        .collect();
    fill(&mut signals, frames, rng);
    // A marker missing for a stretch: all three coordinates are gaps.
    for c in 0..3 {
        for i in frames / 4..frames / 4 + frames / 10 {
            signals[1].data[c][i] = f64::NAN;
        }
    }
    SignalFile {
        file: "walk.trc".into(),
        format: FileFormat::Trc,
        frames,
        rate_hz: Some(120.0),
        time: Some((0..frames).map(|i| i as f64 / 120.0).collect()),
        items: Some((1..=frames).map(|i| i as f64).collect()),
        length_unit: Some("mm".into()),
        first_data_line: 7,
        signals,
        header: BTreeMap::new(),
        events: Vec::new(),
    }
}

#[test]
fn trc_round_trip_is_exact() {
    let f = trc_example(&mut Rng(11), 12, 1300);
    let text = trc::write(&f).unwrap();
    let g = trc::parse(&text, "walk.trc").unwrap();
    assert_same_file(&f, &g);
    assert_eq!(g.header["NumFrames"], "1300");
    assert_eq!(g.header["NumMarkers"], "12");
    assert_eq!(g.header["DataRate"], "120");
    assert_eq!(g.header["OrigNumFrames"], "1300");
    assert_eq!(FileFormat::detect(&text), Some(FileFormat::Trc));
    assert_eq!(trc::write(&g).unwrap(), text, "header fields read back are written the same");
}

#[test]
fn trc_writer_fills_missing_time_and_frames_and_keeps_extra_header_fields() {
    let mut f = trc_example(&mut Rng(12), 2, 50);
    f.time = None;
    f.items = None;
    f.header.insert("CameraRate".into(), "240".into());
    f.header.insert("Subject".into(), "child 07".into());
    let g = trc::parse(&trc::write(&f).unwrap(), "walk.trc").unwrap();
    assert_eq!(g.items.unwrap(), (1..=50).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(g.time.unwrap(), (0..50).map(|i| i as f64 / 120.0).collect::<Vec<_>>());
    assert_eq!(g.header["CameraRate"], "240");
    assert_eq!(g.header["Subject"], "child 07");
}

#[test]
fn trc_writer_refuses_what_the_format_cannot_hold() {
    let f = trc_example(&mut Rng(13), 2, 5);
    let mut no_rate = f.clone();
    no_rate.rate_hz = None;
    assert_eq!(
        trc::write(&no_rate).unwrap_err().to_string(),
        "walk.trc: cannot write a TRC file without a positive sampling rate (rate_hz, written as DataRate, is missing)"
    );
    let mut no_unit = f.clone();
    no_unit.length_unit = Some("in".into());
    assert_eq!(
        trc::write(&no_unit).unwrap_err().to_string(),
        "walk.trc: cannot write a TRC file with length unit Some(\"in\") \
         (expected Some(\"mm\"), Some(\"cm\") or Some(\"m\"), written as Units)"
    );
    let mut scalar = f.clone();
    scalar.signals[1].components.pop();
    assert_eq!(
        trc::write(&scalar).unwrap_err().to_string(),
        "walk.trc: cannot write signal \"M2.Marker\" as a TRC marker: it has 2 components (expected 3: X, Y, Z)"
    );
}

#[test]
fn trc_units_and_fixed_decimals() {
    for (written, read) in [("m", "m"), ("CM", "cm"), ("mm", "mm")] {
        let text = small_trc().replace("\tmm\t", &format!("\t{written}\t"));
        assert_eq!(trc::parse(&text, "walk.trc").unwrap().length_unit.as_deref(), Some(read));
    }
    let f = trc_example(&mut Rng(14), 3, 20);
    let text = trc::write_with(&f, &WriteOptions { decimals: Some(5) }).unwrap();
    let row = text.lines().nth(7).unwrap();
    assert!(row.starts_with("2\t0.00833\t"), "{row}");
}

// ---------------------------------------------------------------------------------------------
// MOT / STO

#[test]
fn mot_small_file_reads_as_written() {
    let f = mot::parse(&small_mot(), "grf.mot").unwrap();
    assert_eq!(f.format, FileFormat::Mot);
    assert_eq!((f.frames, f.first_data_line, f.items.clone(), f.length_unit.clone()), (3, 8, None, None));
    assert_eq!(f.time, Some(vec![0.0, 0.0017, 0.0033]));
    assert_eq!(f.rate_hz, Some(600.0));
    assert_eq!(f.signals.len(), 3);
    assert_eq!(f.signals[0].name, "ground_force_vx");
    assert_eq!(f.signals[0].components, ["ground_force_vx"]);
    assert_eq!(f.signals[2].columns, [4]);
    assert!(f.signals[2].data[0][2].is_nan());
    let v = f.vector3("ground_force_v").unwrap();
    assert_eq!((v[1].x, v[1].y, v[1].z), (1.75, 701.0, -3.5));
    assert_eq!(
        f.header,
        [("name", "grf.mot"), ("version", "1"), ("nRows", "3"), ("nColumns", "4"), ("inDegrees", "yes")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    );
}

#[test]
fn mot_space_separated_and_opensim4_sto_header() {
    let text = "DataRate=100.000000\nDataType=double\nversion=3\n\
                OpenSimVersion=4.2\nendheader\n  TIME   knee_angle_r  hip_flexion_r\n 1.00  10.5 20\n 1.01  11 21.25\n 1.02 12 22\n";
    let f = mot::parse(text, "ik.sto").unwrap();
    assert_eq!(f.time, Some(vec![1.0, 1.01, 1.02]));
    assert_eq!(f.rate_hz, Some(100.0));
    assert_eq!(f.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(), ["knee_angle_r", "hip_flexion_r"]);
    assert_eq!(f.signals[1].data[0], [20.0, 21.25, 22.0]);
    assert_eq!(f.header["OpenSimVersion"], "4.2");
    assert!(!f.header.contains_key("name"), "no name line");
}

#[test]
fn mot_rate_only_when_uniform() {
    let table = |times: &[&str]| {
        let mut t = format!("x\nnRows={}\nendheader\ntime\ta\n", times.len());
        for (i, time) in times.iter().enumerate() {
            t.push_str(&format!("{time}\t{i}\n"));
        }
        mot::parse(&t, "t.mot").unwrap().rate_hz
    };
    assert_eq!(table(&["0", "0.0017", "0.0033", "0.005", "0.0067", "0.0083", "0.01"]), Some(600.0));
    assert_eq!(table(&["0.00000000", "0.00170000", "0.00330000", "0.00500000"]), Some(600.0), "zero-padded decimals");
    assert_eq!(table(&["0", "0.01", "0.02", "0.04"]), None, "a dropped frame");
    let dropped: Vec<String> = (0..200).filter(|&i| i != 120).map(|i| format!("{:.2}", i as f64 / 100.0)).collect();
    assert_eq!(table(&dropped.iter().map(String::as_str).collect::<Vec<_>>()), None, "a dropped frame among 200");
    assert_eq!(table(&["0.000", "0.010", "0.020", "0.030"]), Some(100.0));
    assert_eq!(table(&["0", "0.0017", "0.0033"]), Some(600.0), "3 samples: the roundest rate that fits");
    assert_eq!(table(&["0", "0.01", "0.0205", "0.03"]), None, "jitter beyond the printed precision");
    assert_eq!(table(&["0"]), None, "one row");
    // Not a whole number of Hz, printed to 8 decimals: the estimate itself.
    let times: Vec<String> = (0..50).map(|i| format!("{:.8}", 0.4 + i as f64 / 59.97)).collect();
    let rate = table(&times.iter().map(String::as_str).collect::<Vec<_>>()).unwrap();
    assert!((rate - 59.97).abs() < 1e-5, "{rate}");
}

fn mot_example(rng: &mut Rng, frames: usize) -> SignalFile {
    let names = [
        "ground_force_vx",
        "ground_force_vy",
        "ground_force_vz",
        "ground_force_px",
        "ground_force_py",
        "ground_force_pz",
        "1_ground_force_vx",
        "1_ground_force_vy",
        "1_ground_force_vz",
        "ground_torque_x",
        "ground_torque_y",
        "ground_torque_z",
    ];
    let mut signals: Vec<Signal> = names.iter().enumerate().map(|(j, n)| signal(n, None, None, None, &[n], j + 2)).collect();
    fill(&mut signals, frames, rng);
    SignalFile {
        file: "grf.mot".into(),
        format: FileFormat::Mot,
        frames,
        rate_hz: Some(600.0),
        time: Some((0..frames).map(|i| i as f64 / 600.0).collect()),
        items: None,
        length_unit: None,
        first_data_line: 8,
        signals,
        header: [("name", "grf.mot"), ("version", "1"), ("nRows", "1200"), ("nColumns", "13"), ("inDegrees", "no")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        events: Vec::new(),
    }
}

#[test]
fn mot_round_trip_is_exact() {
    let f = mot_example(&mut Rng(21), 1200);
    let text = mot::write(&f);
    let g = mot::parse(&text, "grf.mot").unwrap();
    assert_same_file(&f, &g);
    assert_eq!(g.header, f.header);
    assert_eq!(FileFormat::detect(&text), Some(FileFormat::Mot));
    assert_eq!(mot::write(&g), text);
}

#[test]
fn mot_writer_splits_vectors_and_derives_time() {
    let mut rng = Rng(22);
    let mut signals = vec![signal("ground_force_v", None, None, None, &["X", "Y", "Z"], 2), signal("knee", None, None, None, &["knee"], 5)];
    fill(&mut signals, 30, &mut rng);
    let f = SignalFile {
        file: "out.mot".into(),
        format: FileFormat::V3d,
        frames: 30,
        rate_hz: Some(100.0),
        time: None,
        items: None,
        length_unit: None,
        first_data_line: 6,
        signals: signals.clone(),
        header: BTreeMap::new(),
        events: Vec::new(),
    };
    let g = mot::parse(&mot::write(&f), "out.mot").unwrap();
    assert_eq!(g.rate_hz, Some(100.0));
    assert_eq!(g.time.as_ref().unwrap()[7], 0.07);
    assert_eq!(
        g.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        ["ground_force_v_X", "ground_force_v_Y", "ground_force_v_Z", "knee"]
    );
    let v = g.vector3("ground_force_v").unwrap();
    assert!(same(v[3].y, signals[0].data[1][3]));
    assert_eq!(g.header["name"], "out.mot");
}

// ---------------------------------------------------------------------------------------------
// OpenSim's example files (../shared)

#[test]
fn opensim_walk_trc() {
    let Some(text) = shared("subject01_walk1.trc") else { return };
    let f = trc::parse(&text, "subject01_walk1.trc").unwrap();
    assert_eq!(f.frames, 151);
    assert_eq!(f.signals.len(), 41);
    assert_eq!(f.rate_hz, Some(60.0));
    assert_eq!(f.length_unit.as_deref(), Some("mm"));
    assert_eq!(f.first_data_line, 7);
    assert_eq!(f.signals[0].name, "R.ASIS");
    assert_eq!(f.signals[0].components, ["X1", "Y1", "Z1"]);
    assert_eq!((f.signals[0].data[0][0], f.signals[0].data[1][0], f.signals[0].data[2][0]), (617.24762, 1055.27502, 170.78198));
    let time = f.time.as_ref().unwrap();
    assert_eq!((time[1], time[150]), (0.017, 2.5));
    assert_eq!(f.items.as_ref().unwrap()[150], 151.0);
    assert!(f.signals.iter().all(|s| s.data.iter().all(|c| c.len() == 151)));
    // Written and read again: the same markers, bit for bit.
    let g = trc::parse(&trc::write(&f).unwrap(), "subject01_walk1.trc").unwrap();
    assert_same_file(&f, &g);
}

#[test]
fn opensim_static_trc() {
    let Some(text) = shared("subject01_static.trc") else { return };
    let f = trc::parse(&text, "subject01_static.trc").unwrap();
    assert_eq!((f.frames, f.signals.len(), f.rate_hz, f.length_unit.as_deref()), (300, 49, Some(60.0), Some("mm")));
    assert_eq!(f.time.as_ref().unwrap()[299], 4.983);
    assert!(f.has("R.Knee.Lat"));
}

#[test]
fn opensim_grf_mot_is_600_hz() {
    let Some(text) = shared("subject01_walk1_grf.mot") else { return };
    let f = mot::parse(&text, "subject01_walk1_grf.mot").unwrap();
    assert_eq!(f.frames, 1501);
    assert_eq!(f.signals.len(), 18);
    assert_eq!(f.rate_hz, Some(600.0));
    assert_eq!(f.first_data_line, 8);
    assert_eq!(&f.time.as_ref().unwrap()[..4], &[0.0, 0.0017, 0.0033, 0.005]);
    assert_eq!(f.header["inDegrees"], "yes");
    assert_eq!(f.header["name"], "subject01_walk1_grf.mot");
    let force = f.vector3("ground_force_v").unwrap();
    assert_eq!((force[0].x, force[0].y, force[0].z), (101.5119767, 745.4661142, -47.44870554));
    assert!(f.has("1_ground_force_p"));
    assert!(f.vector3("ground_torque_").is_ok());
}

#[test]
fn opensim_simm_style_grf_and_sto_tables() {
    let Some(text) = shared("reference_SO_JR/subject01_walk1_grf.mot") else { return };
    let f = mot::parse(&text, "grf.mot").unwrap();
    assert_eq!((f.frames, f.signals.len(), f.rate_hz), (9009, 18, Some(600.0)));
    assert_eq!(f.header["datarows"], "9009");
    assert_eq!(f.header["range"], "0.000000 15.013300");
    assert_eq!(f.signals[0].name, "right_foot_force_vx");

    let Some(text) = shared("subject01_walk1_ik.mot") else { return };
    let f = mot::parse(&text, "ik.mot").unwrap();
    assert_eq!((f.frames, f.signals.len(), f.rate_hz, f.first_data_line), (211, 23, Some(60.0), 12));
    assert_eq!(f.header["name"], "Coordinates");

    let Some(text) = shared("InverseDynamicsOutput.sto") else { return };
    let f = mot::parse(&text, "id.sto").unwrap();
    assert_eq!((f.frames, f.signals.len()), (73, 23));
    assert!(f.has("knee_angle_r_moment"));
    // Times 0.39999934 ... 1.59999886: uniform, but not at a whole 60 Hz.
    let rate = f.rate_hz.unwrap();
    assert!((rate - 60.000024).abs() < 1e-6, "{rate}");

    let Some(text) = shared("reference_SO_JR/subject01_walk1_Kinematics.sto") else { return };
    assert_eq!(mot::parse(&text, "k.sto").unwrap().rate_hz, Some(1000.0));
}

// ---------------------------------------------------------------------------------------------
// Malformed files: exact messages

#[test]
fn v3d_malformed_messages() {
    let base = small_v3d();
    let with_line = |n: usize, line: &str| replace_line(&base, n, line);
    // The example of the brief: a bad number in row 9.
    let mut long: Vec<String> = base.lines().map(String::from).collect();
    long.push("4\t1\t2\t1.2.3\t4".into());
    assert_eq!(
        err_v3d(&long.join("\n")),
        "static.txt, row 9, column 4: \"1.2.3\" is not a number (expected a decimal number, or an empty cell / NaN for a gap)"
    );
    assert_eq!(
        err_v3d(&with_line(7, "2\t0,625\t1\t1\t1")),
        "static.txt, row 7, column 2: \"0,625\" is not a number (expected a decimal number, \
         or an empty cell / NaN for a gap; the decimal separator must be a point, not a comma)"
    );
    assert_eq!(
        err_v3d(&with_line(5, "FRAME\tX\tY\tZ\tZ")),
        "static.txt, row 5, column 1: found \"FRAME\" where \"ITEM\" was expected (a Visual3D export has 5 \
         header rows: source files, signal names, signal types, folders, then ITEM and the component labels)"
    );
    // Row 1 (source files) left out entirely.
    let four_rows: String = base.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(
        err_v3d(&four_rows),
        "static.txt, row 5, column 1: found \"1\" where \"ITEM\" was expected (a Visual3D export has 5 header rows: source \
         files, signal names, signal types, folders, then ITEM and the component labels); row 4 starts with ITEM, so this \
         file has 4 header rows where Visual3D writes 5 (the 1st, with the source files, may be empty but must be there)"
    );
    assert_eq!(
        err_v3d(&with_line(3, "\tLINK_MODEL_BASED\tLINK_MODEL_BASED\tLINK_MODEL_BASED\tFORCE\tFORCE")),
        "static.txt, row 3, column 6: \"FORCE\" lies beyond the last component label (row \
         5 has ITEM and 4 labels, up to column 5); the header rows must have the same width"
    );
    assert_eq!(
        err_v3d(&with_line(2, "\tRKNEE\tRKNEE\tRKNEE")),
        "static.txt, row 2, column 5: empty signal name (expected the name of the signal \
         whose component \"Z\" is in column 5; the header rows must have the same width)"
    );
    assert_eq!(
        err_v3d(&with_line(7, "2\t0.625\t1")),
        "static.txt, row 7, column 4: the row ends after 3 fields (expected 5 fields: ITEM and 4 data columns, as in the header)"
    );
    assert_eq!(
        err_v3d(&with_line(7, "2\t0.625\t1\t1\t1\t\t7")),
        "static.txt, row 7, column 7: unexpected value \"7\" after the last \
         column (expected 5 fields: ITEM and 4 data columns, as in the header)"
    );
    assert_eq!(
        err_v3d(&with_line(7, "\t0.625\t1\t1\t1")),
        "static.txt, row 7, column 1: found an empty cell where the frame number (ITEM) was expected (this column cannot have gaps)"
    );
    assert_eq!(
        err_v3d(&with_line(7, "")),
        "static.txt, row 7: blank line between data rows (row 8 holds more data; blank lines are allowed only at the end of the file)"
    );
    // The same signal in two places.
    let twice = [
        "\ta.c3d\ta.c3d\ta.c3d",
        "\tRKNEE\tFP1\tRKNEE",
        "\tLINK_MODEL_BASED\tFORCE\tLINK_MODEL_BASED",
        "\tPROCESSED\tORIGINAL\tPROCESSED",
        "ITEM\tX\tZ\tY",
        "1\t1\t2\t3",
    ]
    .join("\n");
    assert_eq!(
        err_v3d(&twice),
        "static.txt, row 2, column 4: signal \"RKNEE\" (LINK_MODEL_BASED, PROCESSED, from a.c3d) repeats \
         the signal that starts in column 2 (expected each signal once, its columns side by side)"
    );
    assert_eq!(
        err_v3d(&with_line(5, "ITEM\tX\tY\tX\tZ")),
        "static.txt, row 5, column 4: component \"X\" of signal \"RKNEE\" (LINK_MODEL_BASED, PROCESSED, from \
         C:\\data\\squat01.c3d) appears twice, in columns 2 and 4 (expected each component once per signal)"
    );
    assert_eq!(
        err_v3d("\tC:\\a.c3d\n\tRKNEE\n\tLINK_MODEL_BASED\n"),
        "static.txt: the file ends after row 3, inside the header (expected 5 header rows: source files, \
         signal names, signal types, folders, then ITEM and the component labels, then one row per frame)"
    );
    assert_eq!(
        err_v3d(&base.lines().take(5).collect::<Vec<_>>().join("\n")),
        "static.txt: the file has no data rows (expected rows of numbers after the header, which ends at row 5)"
    );
    assert_eq!(
        err_v3d("\u{feff}\r\n \t\r\n"),
        "static.txt: the file is empty (expected a Visual3D ASCII export: 5 header rows: source files, \
         signal names, signal types, folders, then ITEM and the component labels, then one row per frame)"
    );
    assert_eq!(
        err_v3d(&small_trc()),
        "static.txt, row 1, column 1: found \"PathFileType\" where an empty cell was expected (the first 4 header \
         rows of a Visual3D export start with an empty cell, above ITEM); this looks like a TRC marker file"
    );
}

#[test]
fn trc_malformed_messages() {
    let base = small_trc();
    let with_line = |n: usize, line: &str| replace_line(&base, n, line);
    assert_eq!(
        err_trc(&with_line(1, "PathFileType\t3\t(X/Y/Z)\twalk.trc")),
        "walk.trc, row 1, column 2: PathFileType \"3\" is not supported (expected 4, the TRC layout OpenSim and Motion Analysis write)"
    );
    assert_eq!(
        err_trc(&small_mot()),
        "walk.trc, row 1, column 1: found \"grf.mot\" where \"PathFileType\" was expected (a TRC \
         file starts with PathFileType, 4, (X/Y/Z) and the file name); this looks like a MOT/STO file"
    );
    assert_eq!(
        err_trc(&with_line(3, "100.00\t100.00\t3\t2\tinch\t100.00\t1\t3")),
        "walk.trc, row 3, column 5: unknown length unit \"inch\" (expected mm, cm or m)"
    );
    assert_eq!(
        err_trc(&with_line(3, "100.00\t100.00\t3\t3\tmm\t100.00\t1\t3")),
        "walk.trc, row 3, column 4: NumMarkers is 3 but row 4 names 2 markers (expected them to agree)"
    );
    assert_eq!(
        err_trc(&with_line(3, "100.00\t100.00\t4\t2\tmm\t100.00\t1\t3")),
        "walk.trc, row 3, column 3: NumFrames is 4 but the file has 3 data rows (rows 7-9); expected them to agree"
    );
    assert_eq!(
        err_trc(&with_line(3, "100.00\t100.00\tmany\t2\tmm\t100.00\t1\t3")),
        "walk.trc, row 3, column 3: NumFrames \"many\" is not a whole number (expected the number of frames)"
    );
    assert_eq!(
        err_trc(&with_line(3, "100.00\t100.00\t3\t2\tmm\t100.00\t1")),
        "walk.trc, row 3, column 8: no value for OrigNumFrames (expected a value below each header name of row 2)"
    );
    assert_eq!(
        err_trc(
            &with_line(2, "CameraRate\tNumFrames\tNumMarkers\tUnits").replace("100.00\t100.00\t3\t2\tmm\t100.00\t1\t3", "100\t3\t2\tmm")
        ),
        "walk.trc, row 2: no DataRate header (expected the marker sampling rate in Hz; the header names are \
         DataRate, CameraRate, NumFrames, NumMarkers, Units, OrigDataRate, OrigDataStartFrame, OrigNumFrames)"
    );
    assert_eq!(
        err_trc(&with_line(4, "Frame#\tTime\tRASI\t\tLASI\t")),
        "walk.trc, row 4, column 5: marker name \"LASI\" is not in a marker's first column \
         (expected a name every 3 columns: 3, 6, 9, ..., with 2 empty cells after each)"
    );
    assert_eq!(
        err_trc(&with_line(4, "Frame#\tTime\tRASI\t\t\tRASI\t\t")),
        "walk.trc, row 4, column 6: marker \"RASI\" appears twice, in columns 3 and 6 (expected marker names to be unique)"
    );
    assert_eq!(
        err_trc(&with_line(8, "2\t0.00\t1.5\t2.5\t3.5\t4\t5\t6")),
        "walk.trc, row 8, column 2: time 0 s is not after the previous row's 0 s (expected strictly increasing times)"
    );
    // The X/Y/Z label row left out: the first data row would be taken for labels.
    let no_labels: String = base.lines().enumerate().filter(|(i, _)| *i != 4 && *i != 5).map(|(_, l)| l).collect::<Vec<_>>().join("\n");
    assert_eq!(
        err_trc(&no_labels),
        "walk.trc, row 5, column 1: found \"1\" where an empty cell was expected (row 5 of a TRC \
         file holds the X Y Z labels under the marker names, and nothing under Frame# and Time)"
    );
    assert_eq!(
        err_trc(&with_line(5, "")),
        "walk.trc, row 5, column 3: empty component label under marker \"RASI\" (expected X1, Y1, Z1 or similar labels)"
    );
    assert_eq!(
        err_trc(&with_line(9, "3\t0.02\t2\t3\t4\t5\t6")),
        "walk.trc, row 9, column 8: the row ends after 7 fields (expected 8 \
         fields: Frame#, Time and 3 coordinates for each of the 2 markers)"
    );
    assert_eq!(
        err_trc(&with_line(4, "Frame\tTime\tRASI\t\t\tLASI")),
        "walk.trc, row 4, column 1: found \"Frame\" where \"Frame#\" was expected \
         (row 4 of a TRC file names the columns: Frame#, Time, then the markers)"
    );
    assert_eq!(
        err_trc("PathFileType\t4\t(X/Y/Z)\twalk.trc\nDataRate\n"),
        "walk.trc: the file ends after row 2, inside the header (expected a TRC file: PathFileType, the \
         header names and values, Frame# Time and the marker names, the X Y Z labels, then one row per frame)"
    );
}

#[test]
fn mot_malformed_messages() {
    let base = small_mot();
    let with_line = |n: usize, line: &str| replace_line(&base, n, line);
    assert_eq!(
        err_mot(&base.replace("endheader\n", "")),
        "grf.mot: no \"endheader\" line (expected an OpenSim MOT/STO file: header lines, \
         a line \"endheader\", the column names, then one row of numbers per time)"
    );
    assert_eq!(
        err_mot(&small_trc()),
        "grf.mot: no \"endheader\" line (expected an OpenSim MOT/STO file: header lines, a line \
         \"endheader\", the column names, then one row of numbers per time); this looks like a TRC marker file"
    );
    assert_eq!(
        err_mot(&with_line(3, "nRows=1501")),
        "grf.mot, row 3, column 1: nRows is 1501 but the file has 3 data rows (rows 8-10); expected them to agree"
    );
    assert_eq!(
        err_mot(&with_line(4, "nColumns=19")),
        "grf.mot, row 4, column 1: nColumns is 19 but the column-name row (row 7) has 4 columns (expected them to agree)"
    );
    assert_eq!(err_mot(&with_line(3, "nRows=three")), "grf.mot, row 3, column 1: nRows \"three\" is not a whole number (expected a count)");
    assert_eq!(
        err_mot(&with_line(10, "0.0017\t2\t702.5\t1")),
        "grf.mot, row 10, column 1: time 0.0017 s is not after the previous row's 0.0017 s (expected strictly increasing times)"
    );
    assert_eq!(
        err_mot(&with_line(9, "NaN\t1.75\t701\t-3.5")),
        "grf.mot, row 9, column 1: found \"NaN\" where the time in s was expected (this column cannot have gaps)"
    );
    assert_eq!(
        err_mot(&with_line(7, "time\tground_force_vx\tground_force_vy\tground_force_vx")),
        "grf.mot, row 7, column 4: column name \"ground_force_vx\" appears twice, in columns 2 and 4 (expected unique column names)"
    );
    assert_eq!(
        err_mot(&with_line(7, "Time\tground_force_vx\ttime\tground_force_vz")),
        "grf.mot, row 7, column 3: column name \"time\" appears twice, in columns 1 and 3 (expected unique column names)"
    );
    assert_eq!(
        err_mot(&with_line(9, "0.0017 1.75 701")),
        "grf.mot, row 9, column 4: the row ends after 3 fields (expected 4 fields: 4 columns, as named in row 7)"
    );
    assert_eq!(
        err_mot(&with_line(9, "0.0017\t1.75\t701\t-3.5\t9")),
        "grf.mot, row 9, column 5: unexpected value \"9\" after the last column (expected 4 fields: 4 columns, as named in row 7)"
    );
    assert_eq!(
        err_mot(&with_line(8, "0\t1.5\t7OO\t-3")),
        "grf.mot, row 8, column 3: \"7OO\" is not a number (expected a decimal number, or an empty cell / NaN for a gap)"
    );
    assert_eq!(
        err_mot(&with_line(7, "0\t1\t2\t3")),
        "grf.mot, row 7, column 1: found the number \"0\" where a column name was expected (the row after \"endheader\" names the columns)"
    );
    assert_eq!(
        err_mot(&with_line(5, "version=2")),
        "grf.mot, row 5: header key \"version\" appears twice, in rows 2 and 5 (expected each key once)"
    );
    assert_eq!(
        err_mot("name\nversion=1\nendheader\n\n  \n"),
        "grf.mot: nothing after \"endheader\" in row 3 (expected the column names, then the numbers)"
    );
    assert_eq!(
        err_mot("\n\n"),
        "grf.mot: the file is empty (expected an OpenSim MOT/STO file: header lines, \
         a line \"endheader\", the column names, then one row of numbers per time)"
    );
}

// ---------------------------------------------------------------------------------------------
// Robustness: no panic, errors point inside the file

/// Parse `text` with every reader; every error must name a row inside the text.
fn parse_all(text: &str) {
    let lines = text.split('\n').count();
    for format in [FileFormat::V3d, FileFormat::Trc, FileFormat::Mot, FileFormat::Qtsv, FileFormat::Nexus, FileFormat::NexusDevices] {
        if let Err(e) = format.parse(text, "fuzz.txt") {
            assert_eq!(e.file, "fuzz.txt");
            assert!(!e.message.is_empty());
            if let Some(row) = e.row {
                assert!(row >= 1 && row <= lines, "{}: row {row} of a {lines}-line text: {e}", format.name());
            }
            assert!(e.column.is_none() || e.row.is_some(), "a column without a row: {e}");
        }
    }
}

#[test]
fn every_truncation_of_valid_files_is_handled() {
    for text in [small_v3d(), small_trc(), small_mot(), small_qtsv(), small_nexus(), fixture("squat_crlf.txt")] {
        for (i, _) in text.char_indices() {
            parse_all(&text[..i]);
        }
    }
}

#[test]
fn random_text_is_handled() {
    let tokens = [
        "\t",
        "\t",
        "\n",
        "\r\n",
        " ",
        "1",
        "-2.5",
        "1e3",
        "NaN",
        "nan",
        "",
        ".",
        ",",
        "=",
        "ITEM",
        "PathFileType",
        "4",
        "endheader",
        "time",
        "Frame#",
        "Time",
        "X1",
        "mm",
        "nRows=3",
        "nColumns=2",
        "\u{feff}",
        "é",
        "\u{0}",
        "inf",
        "1e999",
        "NO_OF_FRAMES",
        "FREQUENCY",
        "MARKER_NAMES",
        "DATA_INCLUDED",
        "3D",
        "Frame",
        "A X",
        "0.000",
        "Trajectories",
        "Devices",
        ",",
        "Sub Frame",
        ",,",
    ];
    let mut rng = Rng(99);
    for _ in 0..3000 {
        let n = rng.below(120);
        let text: String = (0..n).map(|_| tokens[rng.below(tokens.len())]).collect();
        parse_all(&text);
        // Splice random tokens into a valid file, which gets far deeper into each reader.
        for base in [small_v3d(), small_trc(), small_mot(), small_qtsv(), small_nexus()] {
            let mut s = base.clone();
            for _ in 0..1 + rng.below(3) {
                let mut at = rng.below(s.len() + 1);
                while !s.is_char_boundary(at) {
                    at -= 1;
                }
                s.insert_str(at, tokens[rng.below(tokens.len())]);
            }
            parse_all(&s);
        }
    }
}

#[test]
fn huge_rows_are_handled() {
    let wide = "\t1".repeat(200_000);
    parse_all(&format!("{}\n{}\n", small_v3d(), wide));
    parse_all(&format!("{wide}\n{wide}\n{wide}\n{wide}\nITEM{wide}\n1{wide}\n"));
    let f = v3d::parse(&format!("{wide}\n{wide}\n{wide}\n{wide}\nITEM{wide}\n1{wide}\n").replace("\t1", "\tA"), "wide.txt");
    // 200 000 columns of one signal, all with the same component: found without quadratic work.
    assert_eq!(
        f.unwrap_err().to_string(),
        "wide.txt, row 5, column 3: component \"A\" of signal \"A\" (A, A, from A) \
         appears twice, in columns 2 and 3 (expected each component once per signal)"
    );
    let header = format!("x\nendheader\ntime{}\n", (0..100_000).map(|j| format!("\tc{j}")).collect::<String>());
    let row = format!("0{}\n", "\t1.5".repeat(100_000));
    let f = mot::parse(&(header + &row), "wide.mot").unwrap();
    assert_eq!(f.signals.len(), 100_000);
}

#[test]
fn crlf_fixture_matches_its_lf_twin() {
    // fixtures/io/squat_crlf.txt: the small export as Visual3D writes it on Windows (CRLF, BOM,
    // trailing tab per row, empty row 1).
    let f = v3d::parse(&fixture("squat_crlf.txt"), "squat.txt").unwrap();
    assert_eq!(f.frames, 3);
    assert_eq!(f.signals.len(), 2);
    assert!(f.signals.iter().all(|s| s.source.is_none()));
    let mut lf: Vec<String> = small_v3d().lines().map(String::from).collect();
    lf[0] = String::new();
    assert_same_file(&v3d::parse(&lf.join("\n"), "squat.txt").unwrap(), &f);
}

#[test]
fn detect_names_each_format() {
    assert_eq!(FileFormat::detect(&small_v3d()), Some(FileFormat::V3d));
    assert_eq!(FileFormat::detect(&small_trc()), Some(FileFormat::Trc));
    assert_eq!(FileFormat::detect(&small_mot()), Some(FileFormat::Mot));
    assert_eq!(FileFormat::detect(&small_qtsv()), Some(FileFormat::Qtsv));
    assert_eq!(FileFormat::detect(&small_nexus()), Some(FileFormat::Nexus));
    assert_eq!(FileFormat::detect("a,b,c\n1,2,3\n"), None);
    if let Some(t) = shared("subject01_walk1_grf.mot") {
        assert_eq!(FileFormat::detect(&t), Some(FileFormat::Mot));
    }
}

/// Parse speed on a force-plate-sized export (25 000 rows, ITEM + 18 columns). Prints the time;
/// run with `cargo test --release --test io_readers -- --ignored --nocapture parse_speed`.
#[test]
#[ignore = "timing report, not a check"]
fn parse_speed() {
    let mut rng = Rng(5);
    let mut signals = Vec::new();
    for (p, plate) in ["FP1", "FP2"].iter().enumerate() {
        for (k, kind) in ["FORCE", "COFP", "FREEMOMENT"].iter().enumerate() {
            signals.push(signal(plate, Some(kind), Some("ORIGINAL"), Some("C:\\data\\squat01.c3d"), &["X", "Y", "Z"], 2 + 9 * p + 3 * k));
        }
    }
    let frames = 25_000;
    fill(&mut signals, frames, &mut rng);
    let f = SignalFile {
        file: "fp.txt".into(),
        format: FileFormat::V3d,
        frames,
        rate_hz: None,
        time: None,
        items: None,
        length_unit: None,
        first_data_line: 6,
        signals,
        header: BTreeMap::new(),
        events: Vec::new(),
    };
    for (label, text) in [("6 decimals", v3d::write_with(&f, &WriteOptions { decimals: Some(6) })), ("full precision", v3d::write(&f))] {
        let start = std::time::Instant::now();
        let runs = 5;
        for _ in 0..runs {
            assert_eq!(v3d::parse(&text, "fp.txt").unwrap().frames, frames);
        }
        let per = start.elapsed() / runs;
        println!(
            "v3d {label}: {:.1} MB, {per:?} per parse ({:.2} us per row)",
            text.len() as f64 / 1e6,
            per.as_secs_f64() * 1e6 / frames as f64
        );
    }
}

/// Every CSV writes numbers through `io::fixed`: a value that rounds to zero has no sign (its
/// sign is round-off), anything else keeps it; a missing value is an empty cell.
#[test]
fn fixed_decimals_drop_only_a_round_off_sign() {
    use kneeload::io::fixed;
    assert_eq!(fixed(-1e-17, 6), "0.000000");
    assert_eq!(fixed(-4e-7, 6), "0.000000");
    assert_eq!(fixed(-0.0, 3), "0.000");
    assert_eq!(fixed(-6e-7, 6), "-0.000001");
    assert_eq!(fixed(-2.5, 0), "-2");
    assert_eq!(fixed(1.23456, 2), "1.23");
    assert_eq!(fixed(f64::NAN, 3), "");
    assert_eq!(fixed(f64::INFINITY, 3), "");
}
