//! Sessions run as a batch (native): a subject's trials, from a `kneeload-session.json`
//! ([`crate::input::session`]) or a folder of descriptions, each run by [`pipeline::run`] on a
//! pool of threads (one trial per thread at a time, as many threads as cores by default). A
//! trial that cannot be read or run is reported with its reason and the others go on.
//!
//! Each trial that ran is also reduced, on its thread, to its [`TrialReport`]; the session's
//! summary and the walks' pooled gait analysis are made from those ([`crate::report::session`],
//! as the page makes them from its workers' reports).

use crate::error::{Error, InputError, Result};
use crate::input::session::{self, SESSION_FILE};
use crate::input::{DirSource, FileSource, ParsedCache, Trial, load_trial};
use crate::model::database::Database;
use crate::pipeline::{self, Results};
use crate::report::session::{SessionEntry, TrialReport};
use crate::report::{self, Summary};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One trial of a batch: its description and where its files are.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchTrial {
    /// Its name (names its output files).
    pub name: String,
    /// How messages name its description.
    pub label: String,
    /// The description's JSON text.
    pub description: String,
    /// The folder its file names are relative to.
    pub dir: PathBuf,
}

/// The trials `input` names: a session file; a folder holding `kneeload-session.json`; or a
/// folder of descriptions (every `*.json` in it with a `"kneeload"` key, and every subfolder
/// holding a `kneeload.json`), in name order.
pub fn discover(input: &Path) -> Result<Vec<BatchTrial>> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| Error::Input(InputError::file(&p.display().to_string(), format!("cannot read it: {e}"))))
    };
    let from_session = |p: &Path| -> Result<Vec<BatchTrial>> {
        let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(session::parse(&read(p)?, &p.display().to_string())?
            .into_iter()
            .map(|t| BatchTrial { name: t.name, label: t.label, description: t.description, dir: dir.clone() })
            .collect())
    };
    if !input.is_dir() {
        return from_session(input);
    }
    if input.join(SESSION_FILE).is_file() {
        return from_session(&input.join(SESSION_FILE));
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(input)
        .map_err(|e| Error::Input(InputError::file(&input.display().to_string(), format!("cannot read the folder: {e}"))))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    let mut out = Vec::new();
    for p in entries {
        let (file, name, dir) = if p.is_dir() {
            let d = p.join("kneeload.json");
            if !d.is_file() {
                continue;
            }
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            (d, name, p.clone())
        } else if p.extension().is_some_and(|e| e == "json") {
            let name = p.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            (p.clone(), name, input.to_path_buf())
        } else {
            continue;
        };
        let text = read(&file)?;
        // A JSON file that is not a description (a what-if, a database) is not a trial.
        let is_description = serde_json::from_str::<serde_json::Value>(&text).ok().is_some_and(|v| v.get("kneeload").is_some());
        if is_description {
            if let Some(other) = out.iter().find(|t: &&BatchTrial| t.name == name) {
                return Err(Error::Input(InputError::file(
                    &file.display().to_string(),
                    format!(
                        "names the trial \"{name}\" as {} does (a description and a subfolder \
                         of one name): rename one, or list the trials in a {SESSION_FILE}",
                        other.label
                    ),
                )));
            }
            if name.starts_with('.') {
                continue; // a hidden file
            }
            out.push(BatchTrial { name, label: file.display().to_string(), description: text, dir });
        }
    }
    if out.is_empty() {
        return Err(Error::Input(InputError::file(
            &input.display().to_string(),
            format!(
                "holds no {SESSION_FILE}, no description (a *.json with \"kneeload\": \
                 1) and no subfolder with a kneeload.json: nothing to run"
            ),
        )));
    }
    Ok(out)
}

/// A trial that ran.
#[derive(Clone, Debug)]
pub struct TrialRun {
    /// The trial as read.
    pub trial: Trial,
    /// Its results.
    pub results: Results,
    /// Its summary.
    pub summary: Summary,
    /// Reading and running it took this long, s.
    pub seconds: f64,
    /// What the session summary keeps of it.
    pub report: TrialReport,
}

/// How one trial of a batch ended.
#[derive(Debug)]
pub struct TrialOutcome {
    /// Its name.
    pub name: String,
    /// The run, or why there is none.
    pub run: Result<TrialRun>,
}

/// Read and run one trial from `source` (its folder's files; a panic, a KneeLoad bug, becomes
/// this trial's error).
fn run_one(t: &BatchTrial, source: &(dyn FileSource + Sync), db: &Database) -> Result<TrialRun> {
    let t0 = std::time::Instant::now();
    let go = || -> Result<TrialRun> {
        let trial = load_trial(&t.description, &t.label, source)?;
        let results = pipeline::run(&trial, db, Default::default())?;
        let seconds = t0.elapsed().as_secs_f64();
        let summary = report::summary(&results, seconds);
        let report = TrialReport::new(&t.name, &trial, &results, &summary, seconds);
        Ok(TrialRun { trial, results, summary, seconds, report })
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(go)) {
        Ok(r) => r,
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(Error::Internal(format!("internal error while running {} (a KneeLoad bug; please report it): {what}", t.name)))
        }
    }
}

/// Run every trial on `threads` threads (at least 1); `progress(done, total, outcome)` is called
/// as each trial ends (from the thread that ran it). The outcomes are in the trials' order.
pub fn run(
    trials: &[BatchTrial],
    db: &Database,
    threads: usize,
    progress: &(dyn Fn(usize, usize, &TrialOutcome) + Sync),
) -> Vec<TrialOutcome> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<TrialOutcome>>> = Mutex::new((0..trials.len()).map(|_| None).collect());
    let threads = threads.clamp(1, trials.len().max(1));
    // One parse cache per folder: the trials' shared static trial is read once.
    let dirs: Vec<PathBuf> = trials.iter().map(|t| t.dir.clone()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    let sources: Vec<DirSource> = dirs.iter().map(|d| DirSource { dir: d.clone() }).collect();
    let caches: Vec<ParsedCache> = sources.iter().map(|s| ParsedCache::new(s)).collect();
    let source_of = |t: &BatchTrial| &caches[dirs.binary_search(&t.dir).expect("every trial's folder has a cache")];
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(t) = trials.get(i) else { break };
                    let outcome = TrialOutcome { name: t.name.clone(), run: run_one(t, source_of(t), db) };
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(n, trials.len(), &outcome);
                    slots.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(outcome);
                }
            });
        }
    });
    slots.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().map(|o| o.expect("every trial ran")).collect()
}

/// The outcomes as the session's entries
/// ([`session::SessionEntry`](crate::report::session::SessionEntry): each trial's report, or its
/// error message), for [`session::gait`](crate::report::session::gait) and
/// [`session::summary_csv`](crate::report::session::summary_csv).
pub fn entries(outcomes: &[TrialOutcome]) -> Vec<SessionEntry> {
    outcomes
        .iter()
        .map(|o| SessionEntry { name: o.name.clone(), report: o.run.as_ref().map(|r| r.report.clone()).map_err(|e| e.to_string()) })
        .collect()
}
