#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Vicon Nexus CSV exports (`format: "nexus"` for the Trajectories section, `"nexus-devices"`
//! for the Devices section): the layout Nexus writes, a catalogue of broken files with the row
//! and column each message names, and the invariance that matters: the demo child's markers and
//! force plates written as one Nexus export give the loads of the Visual3D files they came from.

mod common;

use common::{fixture, trial};
use kneeload::io::{FileFormat, SignalFile};
use std::fmt::Write as _;

/// Two plates' worth of devices at 1000 Hz (10 sub frames a frame) and two markers at 100 Hz.
fn small() -> String {
    let mut s = String::from(
        "Devices\n1000\n,,Force Plate #1 - Force,,,Force Plate #1 - CoP,,,EMG - Voltage,\n\
         Frame,Sub Frame,Fx,Fy,Fz,Cx,Cy,Cz,L_VL,R_VL\n,,N,N,N,mm,mm,mm,V,V\n",
    );
    for f in 1..=2 {
        for sub in 0..10 {
            writeln!(s, "{f},{sub},0.5,-1.25,{},210.5,300.25,0,0.001,-0.002", 300 + 10 * (f - 1) + sub).unwrap();
        }
    }
    s += "\nTrajectories\n100\n,,Jo:LASI,,,Jo:RASI,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n\
          1,,617.2,1055.3,170.8,639.6,1044.3,-88.9\n2,,618,1055,171,,,\n";
    s
}

fn parse(text: &str, f: FileFormat) -> SignalFile {
    f.parse(text, "walk01.csv").unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str, f: FileFormat) -> String {
    f.parse(text, "walk01.csv").unwrap_err().to_string()
}

#[test]
fn a_nexus_export_reads_both_sections_on_one_clock() {
    let text = small();
    assert_eq!(FileFormat::detect(&text), Some(FileFormat::Nexus));
    let t = parse(&text, FileFormat::Nexus);
    assert_eq!((t.frames, t.rate_hz, t.length_unit.as_deref()), (2, Some(100.0), Some("mm")));
    // Nexus's `Subject:` prefix is not part of a marker's label.
    assert_eq!(t.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(), ["LASI", "RASI"]);
    assert_eq!(t.signals[1].columns, [6, 7, 8]);
    assert_eq!(t.time.as_deref(), Some(&[0.0, 0.01][..]));
    assert_eq!(t.first_data_line, 32);
    let r = t.vector3("RASI").unwrap();
    assert!(r[1].iter().all(|c| c.is_nan()), "an empty cell is a gap");
    assert_eq!(t.vector3("LASI").unwrap()[1].x, 618.0);
    let d = parse(&text, FileFormat::NexusDevices);
    assert_eq!((d.frames, d.rate_hz, d.length_unit.as_deref()), (20, Some(1000.0), Some("mm")));
    assert_eq!(
        d.signals.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        ["Force Plate #1 - Force", "Force Plate #1 - CoP", "EMG - Voltage"]
    );
    assert_eq!(d.signals[2].components, ["L_VL", "R_VL"]);
    assert_eq!(d.header["UNITS Force Plate #1 - Force"], "N,N,N");
    // Frame 2, sub frame 3: 0.01 s + 3 ms, the trajectories' clock.
    assert!((d.time.as_ref().unwrap()[13] - 0.013).abs() < 1e-12);
    assert_eq!(d.vector3("Force Plate #1 - Force").unwrap()[13].z, 313.0);
    // A Devices-only export is read on the devices' own frames (10 sub frames a frame: 100 Hz).
    let only: String = text.split("\nTrajectories").next().unwrap().to_string() + "\n";
    assert_eq!(FileFormat::detect(&only), Some(FileFormat::NexusDevices));
    assert!((parse(&only, FileFormat::NexusDevices).time.unwrap()[13] - 0.013).abs() < 1e-12);
    // CRLF line ends and a BOM, as Windows writes them.
    let crlf = format!("\u{feff}{}", text.replace('\n', "\r\n"));
    assert_eq!(format!("{:?}", parse(&crlf, FileFormat::Nexus).signals), format!("{:?}", t.signals));
}

#[test]
fn a_broken_nexus_export_is_refused_with_its_row_and_column() {
    let base = small();
    let cases: Vec<(String, FileFormat, &str)> = vec![
        (
            base.replace("Trajectories\n100", "Trajectories\nfast"),
            FileFormat::Nexus,
            "walk01.csv, row 28, column 1: found \"fast\" where the Trajectories section's sampling rate was expected",
        ),
        (
            base.replace("Frame,Sub Frame,X", "Frame,SubFrame,X"),
            FileFormat::Nexus,
            "row 30, column 1: found \"Frame,SubFrame\" where \"Frame,Sub Frame\" was expected",
        ),
        (base.replace("Jo:RASI", "Jo:LASI"), FileFormat::Nexus, "row 29, column 6: \"LASI\" appears twice, in columns 3 and 6"),
        (
            base.replace(",,Jo:LASI", ",,"),
            FileFormat::Nexus,
            "row 29, column 3: no name over the first signal column of the Trajectories section",
        ),
        (
            base.replace("\n2,,618,1055,171,,,", "\n2,,618,1055"),
            FileFormat::Nexus,
            "row 33, column 5: the row ends after 4 fields (expected 8 fields",
        ),
        (base.replace("2,,618,", "2,,6l8,"), FileFormat::Nexus, "row 33, column 3: \"6l8\" is not a number"),
        (base.replace("\n2,,618", "\n1,,618"), FileFormat::Nexus, "row 33, column 1"),
        (
            base.replace(",,Jo:LASI,,,Jo:RASI,,", ",,Jo:LASI,,Jo:RASI,,,"),
            FileFormat::Nexus,
            "row 29, column 3: marker \"LASI\" has 2 columns (expected X, Y, Z)",
        ),
        (
            base.split("\nTrajectories").next().unwrap().to_string(),
            FileFormat::Nexus,
            "walk01.csv: has no Trajectories section (it has: Devices); export \
             the trajectories too, or read this file as format \"nexus-devices\"",
        ),
        (
            base.replace("Trajectories\n100\n", "Trajectories\n100\n\n"),
            FileFormat::Nexus,
            "the Trajectories section ends before its names row",
        ),
    ];
    for (text, f, want) in cases {
        let e = err(&text, f);
        assert!(e.contains(want), "expected\n  {want}\ngot\n  {e}");
    }
    let trc = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n100\tmm\nFrame#\tTime\tLASI\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n";
    assert!(err(trc, FileFormat::Nexus).contains("this looks like a TRC marker file"), "{}", err(trc, FileFormat::Nexus));
}

/// The demo child's markers (a Visual3D export, m) as the Trajectories section of a Nexus export
/// (mm), and, when given, its plates (Visual3D FORCE and COFP of each plate) as the Devices
/// section at the plates' rate.
fn as_nexus(markers: &SignalFile, rate_hz: f64, plates: Option<(&SignalFile, f64)>) -> String {
    let mut s = String::new();
    if let Some((p, prate)) = plates {
        let per = (prate / rate_hz).round() as usize;
        let groups: Vec<_> = p.signals.iter().filter(|s| s.kind.as_deref() == Some("FORCE") || s.kind.as_deref() == Some("COFP")).collect();
        write!(s, "Devices\n{prate}\n,").unwrap();
        for g in &groups {
            let what = if g.kind.as_deref() == Some("FORCE") { "Force" } else { "CoP" };
            write!(s, ",{} - {what},,", g.name).unwrap();
        }
        s += "\nFrame,Sub Frame";
        for g in &groups {
            s += if g.kind.as_deref() == Some("FORCE") { ",Fx,Fy,Fz" } else { ",Cx,Cy,Cz" };
        }
        s += "\n,";
        for g in &groups {
            s += if g.kind.as_deref() == Some("FORCE") { ",N,N,N" } else { ",mm,mm,mm" };
        }
        s += "\n";
        for i in 0..p.frames {
            write!(s, "{},{}", i / per + 1, i % per).unwrap();
            for g in &groups {
                let scale = if g.kind.as_deref() == Some("COFP") { 1000.0 } else { 1.0 };
                for c in &g.data {
                    if c[i].is_nan() { s += "," } else { write!(s, ",{}", c[i] * scale).unwrap() }
                }
            }
            s += "\n";
        }
        s += "\n";
    }
    let ms: Vec<_> = markers.signals.iter().filter(|s| s.data.len() == 3).collect();
    write!(s, "Trajectories\n{rate_hz}\n,").unwrap();
    for m in &ms {
        write!(s, ",Demo:{},,", m.name).unwrap();
    }
    s += "\nFrame,Sub Frame";
    s += &",X,Y,Z".repeat(ms.len());
    s += "\n,";
    s += &",mm,mm,mm".repeat(ms.len());
    s += "\n";
    for i in 0..markers.frames {
        write!(s, "{},", i + 1).unwrap();
        for m in &ms {
            for c in &m.data {
                if c[i].is_nan() { s += "," } else { write!(s, ",{}", c[i] * 1000.0).unwrap() }
            }
        }
        s += "\n";
    }
    s
}

#[test]
fn the_demo_child_from_nexus_exports_has_the_loads_of_its_visual3d_files() {
    let demo = fixture("demo-child");
    let dir = common::demo_copy("nexus");
    // The force-plate description: the plates' force and centre of pressure from the Devices
    // section of the motion's own export; Nexus exports no free moment, so the Visual3D run it
    // is compared with goes without its free moment too.
    let mut d: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(demo.join("kneeload-plates.json")).unwrap()).unwrap();
    let read = |part: &str| {
        let from = d[part]["file"].as_str().unwrap().to_string();
        FileFormat::V3d.parse(&std::fs::read_to_string(demo.join(&from)).unwrap(), &from).unwrap()
    };
    let (st, mo, pl) = (read("static"), read("motion"), read("force_plates"));
    let rate = d["motion"]["rate_hz"].as_f64().unwrap();
    let prate = d["force_plates"]["rate_hz"].as_f64().unwrap();
    std::fs::write(dir.join("static.csv"), as_nexus(&st, rate, None)).unwrap();
    std::fs::write(dir.join("walk.csv"), as_nexus(&mo, rate, Some((&pl, prate)))).unwrap();
    let mut v3d = d.clone();
    for p in v3d["force_plates"]["plates"].as_array_mut().unwrap() {
        p.as_object_mut().unwrap().remove("free_moment");
    }
    std::fs::write(dir.join("v3d.json"), serde_json::to_string(&v3d).unwrap()).unwrap();
    for (part, file, format) in
        [("static", "static.csv", "nexus"), ("motion", "walk.csv", "nexus"), ("force_plates", "walk.csv", "nexus-devices")]
    {
        d[part]["file"] = file.into();
        d[part]["format"] = format.into();
        let o = d[part].as_object_mut().unwrap();
        // The export states its rates and mm; the description's would only repeat them.
        o.remove("length_unit");
        o.remove("rate_hz");
    }
    for p in d["force_plates"]["plates"].as_array_mut().unwrap() {
        let o = p.as_object_mut().unwrap();
        o.remove("free_moment");
        // Visual3D's `FORCE:FP1` is the plate FP1's force: Nexus names it `FP1 - Force`.
        let plate = |k: &str| o[k].as_str().unwrap().rsplit(':').next().unwrap().to_string();
        let (force, cop) = (plate("force"), plate("cop"));
        o.insert("force".into(), format!("{force} - Force").into());
        o.insert("cop".into(), format!("{cop} - CoP").into());
    }
    std::fs::write(dir.join("kneeload.json"), serde_json::to_string(&d).unwrap()).unwrap();
    let (a, b) = (common::run(&trial(&dir.join("v3d.json")), None), common::run(&trial(&dir), None));
    std::fs::remove_dir_all(&dir).ok();
    for (x, y) in a.frames.iter().zip(&b.frames) {
        assert_eq!((&x[0].status, &x[1].status), (&y[0].status, &y[1].status));
    }
    let worst = common::max_jcf_difference(&a, &b);
    assert!(worst <= 1e-9, "largest difference of a joint contact force: {worst:e} xBW");
    println!("demo child from a Nexus export: largest JCF difference {worst:.2e} xBW");
}
