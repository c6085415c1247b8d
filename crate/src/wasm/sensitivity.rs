//! The sensitivity studies' bindings (method.md §11; the CLI's `kneeload sensitivity grf|mas`).
//!
//! - **GRF** ([`grf_sensitivity`]): runs in the page's worker on the last run's session (a
//!   force-plate trial), as the CLI does: the repetitions of the run, each ground-reaction
//!   component ±`fraction`, [`sensitivity::grf`].
//! - **Attachment sites (MAS)**: the page spreads the 420 simulations over a pool of workers.
//!   Each pool worker prepares the trial itself once ([`mas_prepare`]: the CLI's preparation,
//!   baseline run and repetitions), keeps it here and runs any share of the plan
//!   ([`mas_run_tasks`], by plan index); one of them also gives the baseline
//!   ([`mas_baseline_outcomes`]) and, with every outcome in plan order, the summary
//!   ([`mas_summarise`]): the one-worker [`sensitivity::mas`] result bit for bit (the outcomes
//!   cross threads as JS numbers, which keep every f64 exactly; `tests/mas_pool.rs` shows the
//!   split does not matter). The figures (Fig. 4.1-4.4, [`mas_bars_svg`]) are drawn on the page's
//!   main thread (plotters measures text through the document).

use super::{RunOptions, error_value, from_js, load_session_inputs, set, to_js, usage_error, with_session};
use crate::analysis::sensitivity::{Change, MasOutcome, MasTask};
use crate::analysis::{self, repetitions::Repetition, sensitivity};
use crate::model::database::Database;
use crate::pipeline::{self, Prepared};
use js_sys::{Array, Function, Object};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

/// Repetitions simulated per deviation unless the page says otherwise (the CLI's `--trials`).
pub const MAS_DEFAULT_TRIALS: usize = 5;
/// Attachment displacement unless the page says otherwise, mm (the CLI's `--delta-mm`).
pub const MAS_DEFAULT_DELTA_MM: f64 = 10.0;
/// Ground-reaction deviation unless the page says otherwise, a fraction (the CLI's `--fraction`).
pub const GRF_DEFAULT_FRACTION: f64 = 0.05;

/// A pool worker's prepared trial.
struct MasWorker {
    prepared: Prepared,
    db: Database,
    /// The complete repetitions used (the first `trials`).
    reps: Vec<Repetition>,
    /// The plan ([`sensitivity::mas_plan`]).
    plan: Vec<MasTask>,
    /// Displacement, m.
    delta_m: f64,
}

thread_local! {
    /// This worker's MAS preparation (one at a time; [`mas_prepare`] replaces it).
    static MAS: RefCell<Option<MasWorker>> = const { RefCell::new(None) };
}

fn with_mas<T>(f: impl FnOnce(&MasWorker) -> Result<T, JsValue>) -> Result<T, JsValue> {
    MAS.with(|m| m.borrow().as_ref().map(f))
        .unwrap_or_else(|| Err(usage_error("attachment-site study: this worker has not prepared the trial (mas_prepare)")))
}

/// The rows as the page shows and exports them: `{records, csv, rows}`: `records` the text
/// records of [`sensitivity::changes_records`] (header first, the CLI's strings), `csv` the CLI's
/// file ([`sensitivity::changes_csv`]), `rows` the [`Change`]s themselves (numbers; NaN where
/// undefined) for the figures and the highlighting.
fn changes_to_js(rows: &[Change]) -> Result<JsValue, JsValue> {
    let out = Object::new();
    set(&out, "records", &to_js(&sensitivity::changes_records(rows))?);
    set(&out, "csv", &JsValue::from_str(&sensitivity::changes_csv(rows)));
    set(&out, "rows", &to_js(&rows)?);
    Ok(out.into())
}

/// Prepare this worker for the attachment-site study, as `kneeload sensitivity mas` does: load
/// the trial (`description_text` named `description_name`, its `files`, the page's
/// [`RunOptions`] as for [`super::run`]), [`pipeline::prepare`], the baseline run, the
/// repetitions ([`analysis::analyse`]), the first `trials` complete ones (default
/// [`MAS_DEFAULT_TRIALS`], within [`sensitivity::MAS_TRIALS`]), displacement `delta_mm` (mm,
/// default [`MAS_DEFAULT_DELTA_MM`], within [`sensitivity::MAS_DELTA_MM`]).
/// Returns `{tasks, repetitions, ms}`: the plan's size ([`sensitivity::mas_plan`]), the
/// repetitions used and the time taken, ms. An error if fewer than 2 complete repetitions.
#[wasm_bindgen]
pub fn mas_prepare(
    description_text: &str,
    description_name: &str,
    files: &Object,
    options: &JsValue,
    trials: Option<u32>,
    delta_mm: Option<f64>,
) -> Result<JsValue, JsValue> {
    MAS.with(|m| m.borrow_mut().take());
    let t0 = super::performance_now();
    let trials = trials.map_or(MAS_DEFAULT_TRIALS, |t| t as usize);
    let delta_mm = delta_mm.unwrap_or(MAS_DEFAULT_DELTA_MM);
    sensitivity::check_mas_trials("MAS sensitivity trials", trials).map_err(|e| error_value(&e))?;
    sensitivity::check_mas_delta_mm("MAS sensitivity displacement", delta_mm).map_err(|e| error_value(&e))?;
    let options = RunOptions::from_js(options)?;
    let (trial, db) = load_session_inputs(description_text, description_name, files, &options)?;
    let settings = &trial.description.settings;
    let prepared = pipeline::prepare(&trial, &db).map_err(|e| error_value(&e))?;
    let base = pipeline::run_prepared(&prepared, &db, Default::default()).map_err(|e| error_value(&e))?;
    let reps: Vec<Repetition> = analysis::analyse(&base, trial.motion.rate_hz, &settings.analysis.repetitions)
        .repetitions
        .into_iter()
        .filter(|r| r.complete)
        .take(trials)
        .collect();
    if reps.len() < 2 {
        return Err(error_value(&crate::Error::Data(format!(
            "MAS sensitivity needs at least 2 complete repetitions; found {}",
            reps.len()
        ))));
    }
    let plan = sensitivity::mas_plan(&db, reps.len());
    let delta_m = delta_mm / 1000.0;
    let out = Object::new();
    set(&out, "tasks", &JsValue::from(plan.len() as u32));
    set(&out, "repetitions", &JsValue::from(reps.len() as u32));
    MAS.with(|m| *m.borrow_mut() = Some(MasWorker { prepared, db, reps, plan, delta_m }));
    set(&out, "ms", &JsValue::from_f64(super::performance_now() - t0));
    Ok(out.into())
}

/// Run the plan's tasks `indices` (into [`sensitivity::mas_plan`], any order, any share) on this
/// worker's preparation; returns their [`MasOutcome`]s in the order asked (peaks ×BW, forces N,
/// moment arms m). `progress(done, of)` is called after each task (`of` = `indices.len()`).
#[wasm_bindgen]
pub fn mas_run_tasks(indices: &[u32], progress: Option<Function>) -> Result<JsValue, JsValue> {
    with_mas(|w| {
        let out = Array::new();
        for (k, &i) in indices.iter().enumerate() {
            let task = w
                .plan
                .get(i as usize)
                .ok_or_else(|| usage_error(format!("attachment-site study: no task {i} in a plan of {}", w.plan.len())))?;
            let o = sensitivity::mas_run(&w.prepared, &w.db, &w.reps, task, w.delta_m).map_err(|e| error_value(&e))?;
            out.push(&to_js(&o)?);
            if let Some(f) = &progress {
                // A callback that throws changes nothing.
                let _ = f.call2(&JsValue::NULL, &JsValue::from((k + 1) as u32), &JsValue::from(indices.len() as u32));
            }
        }
        Ok(out.into())
    })
}

/// The baseline outcomes of this worker's preparation ([`sensitivity::mas_baseline`]): per side
/// (left, right), per repetition used.
#[wasm_bindgen]
pub fn mas_baseline_outcomes() -> Result<JsValue, JsValue> {
    with_mas(|w| to_js(&sensitivity::mas_baseline(&w.prepared, &w.db, &w.reps)))
}

/// The study's summary ([`sensitivity::mas_summary`]) from every task's outcome in plan order
/// (`outcomes`, as [`mas_run_tasks`] gave them, from any worker) and the baseline
/// ([`mas_baseline_outcomes`]): `{records, csv, rows}` (see the GRF's [`grf_sensitivity`]); `csv`
/// is the CLI's `mas_sensitivity.csv`, byte for byte.
#[wasm_bindgen]
pub fn mas_summarise(outcomes: &JsValue, baseline: &JsValue) -> Result<JsValue, JsValue> {
    let outcomes: Vec<MasOutcome> = from_js(outcomes, "attachment-site outcomes")?;
    let baseline: [Vec<MasOutcome>; 2] = from_js(baseline, "attachment-site baseline")?;
    with_mas(|w| {
        if outcomes.len() != w.plan.len() {
            return Err(usage_error(format!("attachment-site study: {} outcomes for a plan of {}", outcomes.len(), w.plan.len())));
        }
        changes_to_js(&sensitivity::mas_summary(&w.db, &w.plan, &outcomes, &baseline, w.delta_m))
    })
}

/// One of Fig. 4.1-4.4 ([`crate::figures::mas_bars_svg`]) as SVG text, drawn on the page's main
/// thread from the `rows` [`mas_summarise`] returned; `outcome` is e.g. `knee_jcf_dp peak`;
/// `width`, `height` in px.
#[wasm_bindgen]
pub fn mas_bars_svg(rows: &JsValue, outcome: &str, width: u32, height: u32) -> Result<String, JsValue> {
    let rows: Vec<Change> = from_js(rows, "attachment-site rows")?;
    crate::figures::mas_bars_svg(&rows, outcome, width, height).map_err(|e| error_value(&e))
}

/// The GRF sensitivity study on the last run's session, as `kneeload sensitivity grf` does:
/// the run's repetitions, each ground-reaction component scaled by 1 ± `fraction` (default
/// [`GRF_DEFAULT_FRACTION`]), [`sensitivity::grf`]. Returns `{records, csv, rows}` (peak changes
/// ×BW with paired t tests, Table 3.4; mean-profile changes, Table 3.5); `csv` is the CLI's
/// `grf_sensitivity.csv`. An error for a trial with joint kinetics instead of force plates.
#[wasm_bindgen]
pub fn grf_sensitivity(fraction: Option<f64>) -> Result<JsValue, JsValue> {
    with_session(|s| {
        let reps = analysis::analyse(&s.results, s.trial.motion.rate_hz, &s.trial.description.settings.analysis.repetitions).repetitions;
        let rows = sensitivity::grf(&s.trial, &s.db, &reps, fraction.unwrap_or(GRF_DEFAULT_FRACTION)).map_err(|e| error_value(&e))?;
        changes_to_js(&rows)
    })
}
