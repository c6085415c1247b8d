#![cfg(not(target_arch = "wasm32"))] // reads files and runs the command
//! The converter against its sources (OpenSim gait2392 in ../shared/data/gait2392): it gives the
//! committed default database byte for byte, its readers agree with the convenience tables
//! re-tabulated from the same files, and `kneeload-convert` refuses an `--out` it must not
//! write.

// The workspace's shared test helpers (../shared's absence fails under CI=true).
#[path = "../../../tests/common/mod.rs"]
mod common;

use common::{shared_path as shared, skip};
use kneeload::geom::{Vec3, v3};
use kneeload::model::database::{DEFAULT_DATABASE_JSON, Database};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

fn db() -> Database {
    Database::default_database()
}

// ----------------------------------------------------------- regeneration ----

#[test]
fn regenerating_from_gait2392_gives_the_committed_file_byte_for_byte() {
    let Some(dir) = shared("data/gait2392") else { return skip("regeneration from gait2392") };
    let db = kneeload_convert::convert_gait2392(&dir).unwrap();
    let fresh = db.to_json();
    if fresh != DEFAULT_DATABASE_JSON {
        let line = fresh.lines().zip(DEFAULT_DATABASE_JSON.lines()).position(|(a, b)| a != b);
        panic!(
            "crate/data/gait2392-kneeload.json is stale (first differing line {line:?}); regenerate with `cargo run \
             -p kneeload-convert -- gait2392 ../shared/data/gait2392 --out crate/data/gait2392-kneeload.json --force`"
        );
    }
    // And a second run is identical (no hidden state or ordering).
    assert_eq!(kneeload_convert::convert_gait2392(&dir).unwrap().to_json(), fresh);
}

/// The .osim reader against the convenience tables re-tabulated from the same files
/// (derived_*.csv): every right-leg path point, joint offset and marker.
#[test]
fn osim_and_marker_readers_agree_with_the_derived_csv_tables() {
    use kneeload_convert::osim::{Function, OsimModel, OsimPathPoint};
    let Some(dir) = shared("data/gait2392") else { return skip("the readers against derived_*.csv") };
    let model = OsimModel::parse(&std::fs::read_to_string(dir.join("gait2392_thelen2003muscle.osim")).unwrap(), "osim").unwrap();
    let num = |s: &str| s.parse::<f64>().unwrap();
    let mut rows = csv::Reader::from_path(dir.join("derived_gait2392_right_pathpoints.csv")).unwrap();
    let mut n = 0;
    for rec in rows.records() {
        let r = rec.unwrap();
        let m = &model.muscles[&r[0]];
        let p = &m.points[r[1].parse::<usize>().unwrap()];
        assert_eq!(p.body(), &r[3], "{} {}", &r[0], &r[1]);
        let want = Vec3::new(num(&r[4]), num(&r[5]), num(&r[6]));
        let got = match p {
            OsimPathPoint::Moving { functions, .. } => {
                // The table gives each coordinate function at its middle knot.
                let at_mid = |f: &Function| match f {
                    Function::Spline(s) => {
                        let (x, _) = s.knots();
                        f.eval(x[x.len() / 2])
                    }
                    _ => panic!("moving point without spline"),
                };
                Vec3::new(at_mid(&functions[0]), at_mid(&functions[1]), at_mid(&functions[2]))
            }
            _ => p.location(&BTreeMap::new()),
        };
        assert!((got - want).norm() < 1e-12, "{} {}: {got:?} vs {want:?}", &r[0], &r[1]);
        if let OsimPathPoint::Conditional { coordinate, range, .. } = p {
            assert_eq!(coordinate, &r[7]);
            let rr: Vec<f64> = r[8].split_whitespace().map(num).collect();
            assert_eq!(range.to_vec(), rr);
        }
        n += 1;
    }
    assert!(n > 150, "{n} path points compared");
    let mut joints = csv::Reader::from_path(dir.join("derived_gait2392_right_joints.csv")).unwrap();
    for rec in joints.records() {
        let r = rec.unwrap();
        let j = model.joints.iter().find(|j| j.name == r[0]).unwrap();
        let t: Vec<f64> = r[3].split_whitespace().map(num).collect();
        assert_eq!(j.parent_offset.origin, Vec3::new(t[0], t[1], t[2]), "{}", &r[0]);
        assert!(r[5].starts_with(j.child_body.as_str()), "{}", &r[0]);
    }
    let markers =
        kneeload_convert::markers::parse_marker_set(&std::fs::read_to_string(dir.join("gait2392_Scale_MarkerSet.xml")).unwrap(), "markers")
            .unwrap();
    let mut table = csv::Reader::from_path(dir.join("derived_gait2392_Scale_MarkerSet_markers.csv")).unwrap();
    for rec in table.records() {
        let r = rec.unwrap();
        let m = markers.iter().find(|m| m.name == r[0]).unwrap();
        assert_eq!(m.body, &r[1]);
        assert!((m.location - Vec3::new(num(&r[2]), num(&r[3]), num(&r[4]))).norm() < 1e-12, "{}", &r[0]);
    }
}

#[test]
fn mesh_landmarks_agree_with_nearby_gait2392_markers() {
    let Some(file) = shared("data/gait2392/gait2392_Scale_MarkerSet.xml") else { return skip("mesh landmarks against markers") };
    let markers = kneeload_convert::markers::parse_marker_set(&std::fs::read_to_string(file).unwrap(), "markers").unwrap();
    let marker = |n: &str| markers.iter().find(|m| m.name == n).unwrap().location;
    let db = db();
    let local = |n: &str| v3(db.landmarks.iter().find(|l| l.name == n).unwrap().point);
    // Skin markers lie 1-3 cm off the bone surface the mesh landmarks are on.
    assert!((local("RCALC") - marker("R.Heel")).norm() < 0.025);
    assert!((local("RMT1") - marker("R.Toe.Med")).norm() < 0.02);
    assert!((local("RFH") - marker("R.Shank.Upper")).norm() < 0.015);
    assert!((local("RTT") - marker("R.Shank.Front")).norm() < 0.015);
}

// ------------------------------------------------------------------ command ----

fn convert(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneeload-convert")).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn failed(o: &Output, message: &str) {
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(String::from_utf8_lossy(&o.stderr), format!("error: {message}\n"));
    assert_eq!(String::from_utf8_lossy(&o.stdout), "", "nothing written, nothing printed");
}

#[test]
fn the_command_refuses_an_out_it_must_not_write_and_names_a_missing_source() {
    let base = std::env::temp_dir().join(format!("kneeload-convert-{}", std::process::id()));
    std::fs::remove_dir_all(&base).ok();
    std::fs::create_dir_all(&base).unwrap();
    let out = base.join("db.json");
    std::fs::write(&out, "a user's file\n").unwrap();
    // --out checked before any source is read: a folder, an existing file without --force.
    failed(
        &convert(&["gait2392", "no-such-gait2392", "--out", s(&base)]),
        &format!("--out {}: is a folder; give a file name", base.display()),
    );
    failed(
        &convert(&["gait2392", "no-such-gait2392", "--out", s(&out)]),
        &format!("--out {}: already exists; add --force to replace it, or choose another --out", out.display()),
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "a user's file\n");
    // A missing source file is named, with the system's reason; the old file stays.
    let o = convert(&["gait2392", "no-such-gait2392", "--out", s(&out), "--force"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.starts_with("error: cannot read no-such-gait2392/gait2392_thelen2003muscle.osim: "), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "a user's file\n");
    let names: Vec<_> = std::fs::read_dir(&base).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "nothing else written: {names:?}");
    std::fs::remove_dir_all(&base).ok();
}
