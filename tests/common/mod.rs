//! Helpers shared by the integration tests.
#![allow(dead_code)]

use kneeload::input::Trial;
use kneeload::model::database::Database;
use kneeload::pipeline::{self, Results, RunHooks};
use kneeload::settings::Settings;
use std::path::{Path, PathBuf};

/// The package root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `fixtures/<name>`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("fixtures").join(name)
}

/// `../shared/data/<name>` beside the clone, or `None` (with a printed notice) when absent.
pub fn shared(name: &str) -> Option<PathBuf> {
    let p = root().join("..").join("shared").join("data").join(name);
    if p.exists() {
        Some(p)
    } else {
        println!("NOTICE: {} is absent; skipping the part of this test that needs it", p.display());
        None
    }
}

/// Load a trial from a fixture description (folder or file).
pub fn trial(path: &Path) -> Trial {
    kneeload::files::load_trial_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Run with the description's settings (optionally changed).
pub fn run(trial: &Trial, settings: Option<Settings>) -> Results {
    let s = settings.unwrap_or_else(|| trial.description.settings.clone());
    pipeline::run(trial, &Database::default_database(), &s, RunHooks::default()).unwrap_or_else(|e| panic!("run failed: {e}"))
}

/// Root-mean-square of a series.
pub fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// Run `f` on its own thread and return its result, failing the test if it takes longer than
/// `seconds`: a cap on a hang (bad input must be refused in bounded time), not a speed check.
pub fn with_time_limit<T: Send + 'static>(seconds: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(std::time::Duration::from_secs(seconds)) {
        Ok(v) => v,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("still running after {seconds} s: a hang"),
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => panic!("the guarded code panicked"),
    }
}
