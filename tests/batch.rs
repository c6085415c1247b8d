#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! `kneeload batch`: sessions on a thread pool. The pool must not change a number (each trial's
//! files equal `kneeload run`'s of the same description), a trial that fails is reported while
//! the others run, and the walks' cycles pool into the session's gait analysis.

mod common;

use common::{fixture, shared};
use std::path::Path;
use std::process::Command;

fn kneeload(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kneeload")).args(args).output().unwrap()
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("kneeload-batch-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_folder_of_descriptions_runs_in_parallel_with_the_numbers_of_single_runs() {
    // fixtures/demo-child holds two descriptions of the demo child's squats: kinetics from the
    // file (kneeload.json) and from the force plates (kneeload-plates.json).
    let trials = kneeload::batch::discover(&fixture("demo-child")).unwrap();
    // (In the order of their file names: '-' sorts before '.'.)
    assert_eq!(trials.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["kneeload-plates", "kneeload"]);
    let out = temp("demo");
    let o = kneeload(&["batch", fixture("demo-child").to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "2"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{}", stdout, String::from_utf8_lossy(&o.stderr));
    let last = stdout.lines().last().unwrap();
    assert!(last.starts_with("batch_trials=2 batch_frames="), "{last}");
    assert!(stdout.contains("2 trials on 2 threads: 2 ran, 0 failed"), "{stdout}");
    // Not a progress bar on a pipe: a line per trial.
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("batch: ")).count(), 2);
    for (name, description) in [("kneeload", "kneeload.json"), ("kneeload-plates", "kneeload-plates.json")] {
        let single = temp(&format!("single-{name}"));
        let s = kneeload(&["run", fixture("demo-child").join(description).to_str().unwrap(), "--out", single.to_str().unwrap()]);
        assert!(s.status.success());
        assert_eq!(read(&out.join(format!("{name}.frames.csv"))), read(&single.join("frames.csv")), "{name}: frames.csv");
        assert_eq!(read(&out.join(format!("{name}.muscles.csv"))), read(&single.join("muscles.csv")), "{name}: muscles.csv");
        let (a, b): (serde_json::Value, serde_json::Value) = (
            serde_json::from_str(&read(&out.join(format!("{name}.summary.json")))).unwrap(),
            serde_json::from_str(&read(&single.join("summary.json"))).unwrap(),
        );
        assert_eq!(a["peaks"], b["peaks"], "{name}: peaks");
        std::fs::remove_dir_all(&single).ok();
    }
    let summary = read(&out.join("session_summary.csv"));
    let rows: Vec<&str> = summary.lines().collect();
    assert_eq!(rows.len(), 1 + 2 + 3, "{summary}");
    assert!(rows[2].starts_with("kneeload,ok,squat,"), "{}", rows[2]);
    assert!(rows[3].starts_with("mean,"), "{}", rows[3]);
    assert!(rows[5].starts_with("total,2 of 2 ran,"), "{}", rows[5]);
    // Squats: no pooled gait analysis.
    assert!(!out.join("session_gait_table.csv").exists());
    // Rerunning into the same folder needs --force, and then works.
    let again = kneeload(&["batch", fixture("demo-child").to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("add --force"), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(
        kneeload(&["batch", fixture("demo-child").to_str().unwrap(), "--out", out.to_str().unwrap(), "--force", "--threads", "1"])
            .status
            .success()
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_session_pools_its_walks_and_reports_the_trial_that_fails() {
    let Some(dir) = shared("subject01-walk") else { return };
    let d = |f: &str| dir.join(f).display().to_string().replace('\\', "/");
    let base: serde_json::Value = serde_json::from_str(&read(&fixture("subject01-walk").join("kneeload.json"))).unwrap();
    let mut shared_keys = base.clone();
    let o = shared_keys.as_object_mut().unwrap();
    o.remove("motion");
    o.remove("force_plates");
    o.insert("static".into(), serde_json::json!({ "file": d("subject01_static.trc"), "format": "trc" }));
    let plates = |file: String| {
        let mut p = base["force_plates"].clone();
        p["file"] = file.into();
        p
    };
    let walk = |name: &str| {
        serde_json::json!({
            "name": name,
            "motion": { "file": d("subject01_walk1.trc"), "format": "trc" },
            "force_plates": plates(d("subject01_walk1_grf.mot"))
        })
    };
    let session = serde_json::json!({
        "kneeload_session": 1,
        "shared": shared_keys,
        "trials": [
            walk("walk1"),
            walk("walk1-again"),
            { "name": "walk2", "motion": { "file": "walk2.trc", "format": "trc" }, "force_plates": plates(d("subject01_walk1_grf.mot")) },
            walk("walk1-third")
        ],
    });
    let sdir = temp("s01-session");
    std::fs::create_dir_all(&sdir).unwrap();
    std::fs::write(sdir.join("kneeload-session.json"), serde_json::to_string_pretty(&session).unwrap()).unwrap();
    let out = temp("s01-out");
    let o = kneeload(&["batch", sdir.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    // One trial's file is missing: reported, the run fails as a whole, the others are written.
    assert!(!o.status.success());
    assert!(stderr.contains("1 of 4 trials failed"), "{stderr}");
    assert!(stdout.contains("walk2 failed: "), "{stdout}");
    assert!(stdout.contains("walk2.trc"), "the message names the missing file: {stdout}");
    assert_eq!(stdout.lines().last().unwrap().split(' ').take(2).collect::<Vec<_>>(), ["batch_trials=4", "batch_frames=453"]);
    for name in ["walk1", "walk1-again", "walk1-third"] {
        assert!(out.join(format!("{name}.frames.csv")).exists(), "{name}");
    }
    assert!(!out.join("walk2.frames.csv").exists());
    // The same walk three times: three cycles a side, the pooled means the trial's own, SD 0.
    let cycles = read(&out.join("session_gait_cycles.csv"));
    assert_eq!(cycles.lines().count(), 1 + 6, "{cycles}");
    let table = read(&out.join("session_gait_table.csv"));
    let knee: Vec<&str> = table.lines().filter(|l| l.starts_with("knee_jcf_total,")).collect();
    assert_eq!(knee.len(), 2);
    for row in knee {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[8], "3", "{row}");
        assert_eq!(f[4], "0.0000", "{row}");
    }
    let summary = read(&out.join("session_summary.csv"));
    let walk2 = summary.lines().find(|l| l.starts_with("walk2,")).unwrap();
    assert!(walk2.starts_with("walk2,error,"), "{walk2}");
    // Means of counts to a tenth (frames, column 4), of loads to 1e-4 ×BW (the left knee, 11).
    let mean: Vec<&str> = summary.lines().find(|l| l.starts_with("mean,")).unwrap().split(',').collect();
    assert!(mean[3].split_once('.').is_some_and(|(_, d)| d.len() == 1), "frames mean {}", mean[3]);
    assert!(mean[10].split_once('.').is_some_and(|(_, d)| d.len() == 4), "knee mean {}", mean[10]);
    // The same walk three times: no spread but in the run times (column 10).
    let sd: Vec<&str> = summary.lines().find(|l| l.starts_with("sd,")).unwrap().split(',').collect();
    for (c, v) in sd.iter().enumerate().skip(3).filter(|(c, v)| *c != 9 && !v.is_empty()) {
        assert_eq!(v.parse::<f64>().unwrap(), 0.0, "column {c}");
    }
    assert!(summary.lines().any(|l| l.starts_with("total,3 of 4 ran,,453,453,")), "{summary}");
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(&sdir).ok();
}

#[test]
fn a_folder_with_nothing_to_run_says_so() {
    let d = temp("empty");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("notes.json"), "{\"what\": 1}").unwrap();
    let e = kneeload::batch::discover(&d).unwrap_err().to_string();
    assert!(e.contains("holds no kneeload-session.json, no description"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}
