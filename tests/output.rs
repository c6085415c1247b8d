#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Nothing lost on write: `--out` is checked before the run, results appear only when complete,
//! existing results are replaced only with `--force`, and never a folder holding other files.

mod common;

use common::fixture;
use kneeload::output::{OutputDir, OutputFile, Results};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh, empty folder of this test's own under the system's temporary folder.
fn scratch(tag: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("kneeload-output-{}-{tag}", std::process::id()));
    std::fs::remove_dir_all(&p).ok();
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kneeload")).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every file of a folder, name -> bytes (subfolders as `name/`).
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            if e.file_type().unwrap().is_dir() { (name + "/", Vec::new()) } else { (name, std::fs::read(e.path()).unwrap()) }
        })
        .collect()
}

/// The hidden partial or old folders (or files) of `out` left in its parent.
fn hidden(out: &Path) -> Vec<String> {
    let prefix = format!(".{}.kneeload-", out.file_name().unwrap().to_string_lossy());
    std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

fn refused(o: &Output, message: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(String::from_utf8_lossy(&o.stderr), format!("error: {message}\n"));
    assert_eq!(String::from_utf8_lossy(&o.stdout), "", "refused before the run: nothing printed");
}

fn run_files(frames: &str) -> Vec<(&'static str, String)> {
    vec![("frames.csv", frames.to_string()), ("muscles.csv", "old muscles\n".into()), ("summary.json", "{\"old\": true}\n".into())]
}

#[test]
fn an_out_that_is_a_file_is_refused_before_the_run() {
    let base = scratch("file");
    let out = base.join("results");
    std::fs::write(&out, "a user's file\n").unwrap();
    let demo = fixture("demo-child");
    let message = format!("--out {}: is a file; give a folder", out.display());
    for args in [
        vec!["run", s(&demo), "--out", s(&out)],
        vec!["run", s(&demo), "--out", s(&out), "--force"],
        vec!["analyse", s(&demo), "--out", s(&out), "--force"],
        vec!["sensitivity", "mas", s(&demo), "--out", s(&out)],
        vec!["sensitivity", "grf", s(&demo), "--out", s(&out)],
        vec!["whatif", s(&demo), "--out", s(&out), "--procedure", "anteromedial tibial tubercle transfer"],
        // `--preset`, the former name, is still read.
        vec!["whatif", s(&demo), "--out", s(&out), "--preset", "anteromedial tibial tubercle transfer"],
        vec!["demo", "--out", s(&out), "--force"],
    ] {
        refused(&cli(&args), &message);
    }
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "a user's file\n");
    assert_eq!(snapshot(&base).len(), 1, "nothing else written: {:?}", snapshot(&base).keys());
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn existing_results_are_kept_without_force_and_replaced_with_it() {
    let base = scratch("force");
    let demo = fixture("demo-child");
    let fresh = base.join("fresh");
    let o = cli(&["run", s(&demo), "--out", s(&fresh)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().last().unwrap(),
        format!("wrote {}/frames.csv, muscles.csv, summary.json", fresh.display())
    );
    // Old results, recognisably not the new ones.
    let out = base.join("out");
    std::fs::create_dir(&out).unwrap();
    for (name, text) in run_files("old frames\n") {
        std::fs::write(out.join(name), text).unwrap();
    }
    let before = snapshot(&out);
    let o = cli(&["run", s(&demo), "--out", s(&out)]);
    refused(
        &o,
        &format!(
            "--out {}: already holds results (frames.csv, muscles.csv, summary.json); add --force to replace them, or choose another --out",
            out.display()
        ),
    );
    assert_eq!(snapshot(&out), before, "byte for byte unchanged");
    // Another command's results: refused even with --force, and kept.
    let o = cli(&["analyse", s(&demo), "--out", s(&out), "--force"]);
    refused(
        &o,
        &format!(
            "--out {}: holds results of another command (frames.csv of kneeload run, muscles.csv of kneeload run, summary.json of kneeload \
             run), which kneeload analyse does not write; --force replaces only kneeload analyse's own results: choose another --out",
            out.display()
        ),
    );
    std::fs::write(out.join("validation.json"), "{}\n").unwrap();
    let o = cli(&["run", s(&demo), "--out", s(&out), "--force"]);
    refused(
        &o,
        &format!(
            "--out {}: holds results of another command (validation.json of kneeload validate), which kneeload \
             run does not write; --force replaces only kneeload run's own results: choose another --out",
            out.display()
        ),
    );
    std::fs::remove_file(out.join("validation.json")).unwrap();
    assert_eq!(snapshot(&out), before);
    // A crashed earlier run's hidden folder (another process id) does not get in the way.
    let leftover = base.join(".out.kneeload-partial-1");
    std::fs::create_dir(&leftover).unwrap();
    std::fs::write(leftover.join("frames.csv"), "half a file").unwrap();
    // --force: the whole folder replaced; the new frames are a fresh run's, byte for byte.
    let o = cli(&["run", s(&demo), "--out", s(&out), "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = snapshot(&out);
    assert_eq!(after.keys().collect::<Vec<_>>(), ["frames.csv", "muscles.csv", "summary.json"]);
    assert_eq!(after["frames.csv"], std::fs::read(fresh.join("frames.csv")).unwrap());
    assert_eq!(after["muscles.csv"], std::fs::read(fresh.join("muscles.csv")).unwrap());
    assert!(serde_json::from_slice::<serde_json::Value>(&after["summary.json"]).unwrap()["model"].is_object());
    assert_eq!(hidden(&out), [".out.kneeload-partial-1"], "only the other process's leftover remains");
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn a_folder_holding_other_files_is_never_replaced() {
    let base = scratch("foreign");
    let out = base.join("out");
    std::fs::create_dir_all(out.join("data")).unwrap();
    for (name, text) in run_files("old frames\n") {
        std::fs::write(out.join(name), text).unwrap();
    }
    std::fs::write(out.join("notes.txt"), "a user's notes\n").unwrap();
    let before = snapshot(&out);
    let demo = fixture("demo-child");
    for force in [false, true] {
        let mut args = vec!["run", s(&demo), "--out", s(&out)];
        if force {
            args.push("--force");
        }
        refused(
            &cli(&args),
            &format!(
                "--out {}: holds files kneeload run does not write (data/, notes.txt); \
                 --force never replaces such a folder: choose another --out",
                out.display()
            ),
        );
    }
    // The input folder itself is such a folder.
    let o = cli(&["run", s(&demo), "--out", s(&demo), "--force"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(
        "holds files kneeload run does not write (README.md, emg.txt, forceplates.txt, kinetics.txt, kneeload-plates.json and 3 more)"
    ));
    assert_eq!(snapshot(&out), before);
    assert!(hidden(&out).is_empty());
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn a_failed_run_writes_nothing() {
    let base = scratch("failed");
    let out = base.join("out");
    let o = cli(&["run", s(&base.join("no-such-input")), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists(), "no results folder");
    assert!(hidden(&out).is_empty(), "no hidden folder: {:?}", hidden(&out));
    std::fs::remove_dir_all(&base).ok();
}

/// The demo folder holds exactly the files `kneeload demo` writes, so `--force` regenerates it.
#[test]
fn demo_force_regenerates_a_copy_of_the_fixture() {
    let mut names: Vec<String> = snapshot(&fixture("demo-child")).into_keys().collect();
    names.sort();
    assert_eq!(names, kneeload::demo::FILES);
    let base = scratch("demo");
    let out = base.join("demo-child");
    std::fs::create_dir(&out).unwrap();
    let fixture_files = snapshot(&fixture("demo-child"));
    for (name, bytes) in &fixture_files {
        std::fs::write(out.join(name), bytes).unwrap();
    }
    std::fs::write(out.join("motion.txt"), "stale").unwrap();
    let o = cli(&["demo", "--out", s(&out)]);
    refused(
        &o,
        &format!(
            "--out {}: already holds results (README.md, emg.txt, forceplates.txt, kinetics.txt, \
             kneeload-plates.json and 3 more); add --force to replace them, or choose another --out",
            out.display()
        ),
    );
    let o = cli(&["demo", "--out", s(&out), "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(snapshot(&out), fixture_files);
    assert!(hidden(&out).is_empty());
    std::fs::remove_dir_all(&base).ok();
}

/// A write failing halfway through the commit (here the second file's name is taken by a
/// folder: root can write anywhere, so permissions cannot make it fail) leaves the previous
/// results as they were and no hidden folder.
#[test]
fn a_commit_failing_halfway_leaves_the_old_results() {
    let base = scratch("halfway");
    let out = base.join("out");
    std::fs::create_dir(&out).unwrap();
    for (name, text) in run_files("old frames\n") {
        std::fs::write(out.join(name), text).unwrap();
    }
    let before = snapshot(&out);
    let new = run_files("new frames\n");
    let dir = OutputDir::check(&out, true, Results::Run).unwrap();
    assert_eq!(hidden(&out).len(), 1, "the hidden folder is made before the run");
    std::fs::create_dir(dir.partial().join("muscles.csv")).unwrap();
    let e = dir.commit(&new).unwrap_err().to_string();
    let start = format!("--out {}: cannot write muscles.csv: ", out.display());
    assert!(e.starts_with(&start) && e.ends_with("; the results already there are unchanged"), "{e}");
    assert_eq!(snapshot(&out), before);
    assert!(hidden(&out).is_empty(), "{:?}", hidden(&out));
    // Into a new folder: nothing appears at all.
    let fresh = base.join("fresh");
    let dir = OutputDir::check(&fresh, false, Results::Run).unwrap();
    std::fs::create_dir(dir.partial().join("summary.json")).unwrap();
    let e = dir.commit(&new).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("--out {}: cannot write summary.json: ", fresh.display())) && e.ends_with("; nothing was written"),
        "{e}"
    );
    assert!(!fresh.exists());
    assert!(hidden(&fresh).is_empty());
    // A name the command does not write is refused before anything is written.
    let dir = OutputDir::check(&out, true, Results::Run).unwrap();
    let e = dir.commit(&[("frames.csv", "x"), ("table_3_2.csv", "x")]).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("--out {}: kneeload run does not write table_3_2.csv (a KneeLoad bug: add it to output::Results::files)", out.display())
    );
    assert_eq!(snapshot(&out), before);
    // Dropped without a commit (the run failed): no trace.
    drop(OutputDir::check(&fresh, false, Results::Run).unwrap());
    assert!(!fresh.exists() && hidden(&fresh).is_empty());
    std::fs::remove_dir_all(&base).ok();
}

/// Leftovers of a crashed run with this very process id are cleared; the commit then replaces
/// the results and leaves no hidden folder.
#[test]
fn leftovers_of_a_crashed_run_do_not_break_the_next() {
    let base = scratch("leftover");
    let out = base.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("frames.csv"), "old").unwrap();
    let pid = std::process::id();
    for kind in ["partial", "old"] {
        let p = base.join(format!(".out.kneeload-{kind}-{pid}"));
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("frames.csv"), "half").unwrap();
    }
    OutputDir::check(&out, true, Results::Run).unwrap().commit(&run_files("new frames\n")).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("frames.csv")).unwrap(), "new frames\n");
    assert_eq!(snapshot(&out).len(), 3);
    assert!(hidden(&out).is_empty(), "{:?}", hidden(&out));
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn a_single_file_is_replaced_whole_and_only_with_force() {
    let base = scratch("single");
    let out = base.join("db").join("database.json");
    OutputFile::check(&out, false).unwrap().commit("first\n").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "first\n");
    let e = OutputFile::check(&out, false).unwrap_err().to_string();
    assert_eq!(e, format!("--out {}: already exists; add --force to replace it, or choose another --out", out.display()));
    // Dropped without a commit: the file as it was, no hidden file.
    drop(OutputFile::check(&out, true).unwrap());
    OutputFile::check(&out, true).unwrap().commit("second\n").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "second\n");
    assert_eq!(snapshot(&base.join("db")).into_keys().collect::<Vec<_>>(), ["database.json"]);
    std::fs::remove_dir_all(&base).ok();
}
