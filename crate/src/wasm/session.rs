//! The page's sessions: many trials of one subject dropped at once, run on a pool of workers
//! (www/panels/session.js), summed up as `kneeload batch` sums them up
//! ([`crate::report::session`]).
//!
//! - [`session_trials`] (any worker): the trials, from a `kneeload-session.json` or found among
//!   the dropped files for the form's description ([`crate::input::session::from_files`]);
//! - [`session_trial`] (each pool worker, a trial at a time): read and run one trial, return its
//!   [`TrialReport`];
//! - [`session_summary`] (one worker, at the end): `session_summary.csv` and the walks' pooled
//!   gait analysis, from every trial's report or error.

use super::{RunOptions, error_value, from_js, load_session_inputs, performance_now, set, to_js};
use crate::input::session::{self, GivenFile, SessionTrial};
use crate::pipeline::{self, RunHooks};
use crate::report::{self, session::SessionEntry, session::TrialReport};
use js_sys::Object;
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

/// One trial as the page lists it.
#[derive(Serialize)]
struct TrialJs {
    name: String,
    label: String,
    description: String,
}

/// The trials of a session: `[{name, label, description}]`. When `description_text` is a
/// session file (it has `"kneeload_session"`), its trials ([`session::parse`]); else the
/// trials [`session::from_files`] finds among `files` (`[{name, format}]`, the dropped data
/// files with their detected formats) for that one trial's description. Errors as [`super::run`]'s.
#[wasm_bindgen]
pub fn session_trials(description_text: &str, description_name: &str, files: &JsValue) -> Result<JsValue, JsValue> {
    let is_session = serde_json::from_str::<serde_json::Value>(description_text).ok().is_some_and(|v| v.get("kneeload_session").is_some());
    let trials: Vec<SessionTrial> = if is_session {
        session::parse(description_text, description_name)
    } else {
        let files: Vec<GivenFile> = from_js(files, "session files")?;
        session::from_files(description_text, description_name, &files)
    }
    .map_err(|e| error_value(&e))?;
    to_js(&trials.into_iter().map(|t| TrialJs { name: t.name, label: t.label, description: t.description }).collect::<Vec<_>>())
}

/// Read and run trial `name` of a session (`description_text` its description, `label` how
/// messages name it, `files` its files as for [`super::run`], `options` the page's
/// [`RunOptions`]): its [`TrialReport`] (frame counts, peaks, a walk's normalised cycles; the
/// seconds it took here). The run is not kept: a pool worker runs trial after trial.
#[wasm_bindgen]
pub fn session_trial(name: &str, description_text: &str, label: &str, files: &Object, options: &JsValue) -> Result<JsValue, JsValue> {
    let t0 = performance_now();
    let options = RunOptions::from_js(options)?;
    let (trial, db) = load_session_inputs(description_text, label, files, &options)?;
    let results = pipeline::run(&trial, &db, RunHooks::default()).map_err(|e| error_value(&e))?;
    let seconds = (performance_now() - t0) / 1000.0;
    let summary = report::summary(&results, seconds);
    to_js(&TrialReport::new(name, &trial, &results, &summary, seconds))
}

/// One trial's outcome as the page sends it back: its report, or its error message.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EntryJs {
    name: String,
    #[serde(default)]
    report: Option<TrialReport>,
    #[serde(default)]
    error: Option<String>,
}

/// The session's summary from every trial's outcome (`entries`: `[{name, report}` or `{name,
/// error}]`, in the session's order): `{records, csv, gait}` with `records` the
/// `session_summary.csv` rows as text (header first) and `csv` that file, the CLI's byte for
/// byte but for the run times; `gait` null without a walk that ran, else the pooled gait
/// analysis as [`super::analyses`] gives one run's (`table`, `table_csv`, `curves_csv`,
/// `cycles_csv`, `events_csv`, `muscles_csv`, `lines`, `figures`).
#[wasm_bindgen]
pub fn session_summary(entries: &JsValue) -> Result<JsValue, JsValue> {
    let given: Vec<EntryJs> = from_js(entries, "session entries")?;
    let entries: Vec<SessionEntry> = given
        .into_iter()
        .map(|e| SessionEntry {
            report: match (e.report, e.error) {
                (Some(r), None) => Ok(r),
                (None, Some(m)) => Err(m),
                _ => Err(format!("trial {}: the page sent neither a report nor an error (a KneeLoad bug)", e.name)),
            },
            name: e.name,
        })
        .collect();
    let gait = report::session::gait(&entries).map_err(|e| error_value(&e))?;
    let records = report::session::summary_records(&entries, gait.as_ref());
    let out = Object::new();
    set(&out, "csv", &JsValue::from_str(&crate::analysis::records_csv(&records)));
    set(&out, "records", &to_js(&records)?);
    set(
        &out,
        "gait",
        &match &gait {
            Some(g) => super::analyses::gait_object(g)?,
            None => JsValue::NULL,
        },
    );
    Ok(out.into())
}
