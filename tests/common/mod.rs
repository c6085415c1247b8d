//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod svg;

use kneeload::input::Trial;
use kneeload::model::database::Database;
use kneeload::pipeline::{self, Results, RunHooks};
use kneeload::settings::Settings;
use std::path::{Path, PathBuf};

/// The repository's root (the workspace's: these helpers also serve crate/convert's tests, whose
/// package root is two levels down).
pub fn root() -> PathBuf {
    let package = Path::new(env!("CARGO_MANIFEST_DIR"));
    package.ancestors().find(|p| p.join("crate/src/lib.rs").is_file()).unwrap_or(package).to_path_buf()
}

/// `fixtures/<name>`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("fixtures").join(name)
}

/// `../shared/<rel>` beside the package (the specification and the licensed reference data,
/// which the repository does not ship), or `None` with a printed notice when it is absent, so
/// that a developer without it can still run the rest. In CI (`CI=true`) it must be there: a
/// test that compares against OpenSim's outputs or the published tables must not pass by
/// checking nothing, so its absence fails the test, naming the path.
pub fn shared_path(rel: &str) -> Option<PathBuf> {
    let p = root().join("..").join("shared").join(rel);
    if p.exists() {
        return Some(p);
    }
    assert!(
        std::env::var("CI").map_or(true, |v| v != "true"),
        "{} is absent, and CI=true: the reference data this test compares against must be beside the repository (../shared)",
        p.display()
    );
    println!("NOTICE: {} is absent; skipping the part of this test that needs it", p.display());
    None
}

/// Says that a test's part needing ../shared was skipped ([`shared_path`] found it absent).
pub fn skip(what: &str) {
    println!("SKIPPED: ../shared is absent, so {what} was not checked");
}

/// `../shared/data/<name>` ([`shared_path`]).
pub fn shared(name: &str) -> Option<PathBuf> {
    shared_path(&format!("data/{name}"))
}

/// Load a trial from a fixture description (folder or file).
pub fn trial(path: &Path) -> Trial {
    kneeload::files::load_trial_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Run with the description's settings (optionally changed).
pub fn run(trial: &Trial, settings: Option<Settings>) -> Results {
    let db = Database::default_database();
    let r = match settings {
        Some(s) => pipeline::run(&trial.with_settings(s), &db, RunHooks::default()),
        None => pipeline::run(trial, &db, RunHooks::default()),
    };
    r.unwrap_or_else(|e| panic!("run failed: {e}"))
}

/// A copy of `fixtures/demo-child` in a new temporary folder named after `tag` (for tests that
/// rewrite some of its files in another format).
pub fn demo_copy(tag: &str) -> PathBuf {
    let demo = fixture("demo-child");
    let dir = std::env::temp_dir().join(format!("kneeload-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(&demo).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    dir
}

/// The largest difference of any joint contact-force component between two runs of the same
/// frames, ×BW.
pub fn max_jcf_difference(a: &Results, b: &Results) -> f64 {
    assert_eq!(a.frames.len(), b.frames.len());
    let mut worst: f64 = 0.0;
    for (x, y) in a.frames.iter().zip(&b.frames) {
        for side in 0..2 {
            for (p, q) in x[side].jcf.iter().zip(&y[side].jcf) {
                worst = worst.max((p.ap - q.ap).abs()).max((p.dp - q.dp).abs()).max((p.ml - q.ml).abs());
            }
        }
    }
    worst
}

/// The demo child prepared and run with its description's settings changed by `change`, with
/// `db` (returned with the results, for the tests that read its muscles).
pub fn demo_run_with(db: Database, change: impl FnOnce(&mut Settings)) -> (Database, pipeline::Prepared, Results) {
    let mut t = trial(&fixture("demo-child"));
    change(&mut t.description.settings);
    let p = pipeline::prepare(&t, &db).unwrap_or_else(|e| panic!("prepare failed: {e}"));
    let r = pipeline::run_prepared(&p, &db, RunHooks::default()).unwrap_or_else(|e| panic!("run failed: {e}"));
    (db, p, r)
}

/// Root-mean-square of a series.
pub fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// How a guarded call ended ([`within`]).
#[derive(Debug)]
pub enum Guarded<T> {
    /// It returned.
    Done(T),
    /// It panicked, with the panic's message.
    Panicked(String),
    /// It did not return within the limit (its thread is left running: a thread cannot be
    /// stopped, and the test fails anyway).
    TimedOut,
}

/// Run `f` on its own thread and wait at most `limit` for it: a cap on a hang, not a speed
/// assertion. Panics are caught and reported, not propagated.
pub fn within<T: Send + 'static>(limit: std::time::Duration, f: impl FnOnce() -> T + Send + 'static) -> Guarded<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .stack_size(16 << 20)
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
            let _ = tx.send(r);
        })
        .expect("spawn a guarded thread");
    match rx.recv_timeout(limit) {
        Ok(Ok(v)) => Guarded::Done(v),
        Ok(Err(p)) => Guarded::Panicked(
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into()),
        ),
        Err(_) => Guarded::TimedOut,
    }
}

/// [`within`] `seconds`, failing the test on a hang or a panic: for a test that expects an
/// answer.
pub fn with_time_limit<T: Send + 'static>(seconds: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    match within(std::time::Duration::from_secs(seconds), f) {
        Guarded::Done(v) => v,
        Guarded::Panicked(m) => panic!("the guarded code panicked: {m}"),
        Guarded::TimedOut => panic!("still running after {seconds} s: a hang"),
    }
}
