//! The page's analyses: the study's analyses (method.md §11) and the surgical what-if on the
//! worker's last run ([`super::Session`]), the model database a page loads, and the figures of
//! both, drawn on the main thread (plotters measures text through the document).
//!
//! In the worker: [`analyses`] (Table 3.2, `repetitions.csv`, the sEMG agreement and the
//! figures' data, as `kneeload analyse` computes them), [`whatif_choices`] and [`run_whatif`]
//! (as `kneeload whatif`). On the main thread: [`AnalysisFigures`] (Fig. 3.1, 3.2, 3.3, 3.5),
//! [`whatif_svg`], [`inspect_database`] and [`cost_functions`].
//!
//! Every number is the library's; the CSV texts and table records are the very strings the CLI
//! writes.

use super::{error_value, from_js, series_from_js, series_to_js, set, to_js, usage_error, with_session};
use crate::analysis::{self, StudyAnalyses, sensitivity, whatif};
use crate::anatomy::{SegmentKind, Side};
use crate::error::Error;
use crate::figures;
use crate::model::database::Database;
use crate::plots::{self, RunSeries};
use crate::settings::CostFunction;
use js_sys::Object;
use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

/// The study's analyses of the last run (`kneeload analyse`'s computations, with the run's
/// settings): `{table, table_csv, curves_csv, emg, figures, repetitions, complete}`.
///
/// - `table`: Table 3.2 as text records ([`analysis::table_records`]: header row first);
///   `table_csv` the CLI's `table_3_2.csv` ([`analysis::table_csv`]), `curves_csv` its
///   `repetitions.csv` ([`analysis::curves_csv`]);
/// - `emg`: `null` without sEMG, else `{records, csv}` ([`analysis::emg::agreement_records`],
///   the CLI's `emg_agreement.csv`);
/// - `figures`: the [`StudyAnalyses`] as a plain object (NaN kept as NaN) for
///   [`AnalysisFigures`] on the main thread;
/// - `repetitions`, `complete`: repetitions found, complete ones.
///
/// A walking run (its task, stated or detected, is gait) gets the gait analyses instead, as
/// `kneeload analyse` writes them: `{task: "gait", table, table_csv, curves_csv, cycles,
/// cycles_csv, events_csv, muscles_csv, lines, figures}` ([`gait_analyses`]). A squat's object
/// has `task: "squat"`.
#[wasm_bindgen]
pub fn analyses() -> Result<JsValue, JsValue> {
    with_session(|s| {
        if s.results.detection.task.task == crate::input::detect::Task::Gait {
            return gait_analyses(&s.results, &s.trial);
        }
        let study = analysis::study(&s.results, &s.trial).map_err(|e| error_value(&e))?;
        let a = &study.repetitions;
        let out = Object::new();
        set(&out, "table", &to_js(&analysis::table_records(a))?);
        set(&out, "table_csv", &JsValue::from_str(&analysis::table_csv(a)));
        set(&out, "curves_csv", &JsValue::from_str(&analysis::curves_csv(a)));
        let emg = match &study.emg {
            Some(ag) => {
                let o = Object::new();
                set(&o, "records", &to_js(&analysis::emg::agreement_records(ag))?);
                set(&o, "csv", &JsValue::from_str(&analysis::emg::agreement_csv(ag)));
                o.into()
            }
            None => JsValue::NULL,
        };
        set(&out, "emg", &emg);
        set(&out, "repetitions", &JsValue::from(a.repetitions.len() as u32));
        set(&out, "complete", &JsValue::from(a.repetitions.iter().filter(|r| r.complete).count() as u32));
        set(&out, "figures", &to_js(&study)?);
        set(&out, "task", &JsValue::from_str("squat"));
        Ok(out.into())
    })
}

/// The gait analyses of a walking run: the gait table as text records (`table`, the layout of
/// Table 3.2) and the CLI's `gait_table.csv`; `curves_csv`, `cycles_csv`, `events_csv`,
/// `muscles_csv` the CLI's `gait_curves.csv`, `gait_cycles.csv`, `gait_events.csv`,
/// `gait_muscles.csv`; `cycles` the cycles' CSV as text records; `lines` the CLI's summary
/// lines (events, cycles, stance, the knee's stance peaks); `figures` the
/// [`analysis::gait::GaitAnalysis`] for [`GaitFigures`].
fn gait_analyses(r: &crate::pipeline::Results, trial: &crate::input::Trial) -> Result<JsValue, JsValue> {
    let g = analysis::gait::study(r, trial).map_err(|e| error_value(&e))?;
    gait_object(&g)
}

/// A gait analysis as the page receives it (see [`gait_analyses`]): one run's, or a session's
/// pooled cycles ([`super::session::session_summary`]).
pub(crate) fn gait_object(g: &analysis::gait::GaitAnalysis) -> Result<JsValue, JsValue> {
    use analysis::gait;
    let out = Object::new();
    set(&out, "task", &JsValue::from_str("gait"));
    let table = analysis::rows_records(&g.table, &[]);
    set(&out, "table", &to_js(&table)?);
    set(&out, "table_csv", &JsValue::from_str(&analysis::records_csv(&table)));
    set(&out, "curves_csv", &JsValue::from_str(&analysis::normalised_csv(&g.percent, &g.curves)));
    let cycles = gait::cycles_records(g);
    set(&out, "cycles", &to_js(&cycles)?);
    set(&out, "cycles_csv", &JsValue::from_str(&analysis::records_csv(&cycles)));
    set(&out, "events_csv", &JsValue::from_str(&gait::events_csv(g)));
    set(&out, "muscles_csv", &JsValue::from_str(&gait::muscles_csv(g)));
    set(&out, "lines", &to_js(&gait::summary_lines(g))?);
    set(&out, "figures", &to_js(g)?);
    Ok(out.into())
}

/// The gait figures of one run's gait analyses, drawn on the main thread (the CLI's
/// `gait_angle_moments.svg`, `gait_knee_jcf.svg`, `gait_hip_ankle_jcf.svg`).
#[wasm_bindgen]
pub struct GaitFigures {
    gait: analysis::gait::GaitAnalysis,
}

#[wasm_bindgen]
impl GaitFigures {
    /// From the `figures` of a gait [`analyses`].
    #[wasm_bindgen(constructor)]
    pub fn new(figures: &JsValue) -> Result<GaitFigures, JsValue> {
        let gait = from_js(figures, "gait figures")?;
        Ok(GaitFigures { gait })
    }

    /// Mean ± SD over the gait cycle per side: `figure` 1 knee flexion and the external knee
    /// moments, 2 the knee contact force components, 3 the hip and ankle contact forces.
    pub fn mean_sd_svg(&self, figure: u32, width: u32, height: u32) -> Result<String, JsValue> {
        if figures::gait_figure(figure).is_none() {
            return Err(usage_error(format!("no gait figure {figure} (1, 2 or 3)")));
        }
        figures::gait_mean_sd_svg(&self.gait, figure, width, height).map_err(|e| error_value(&e))
    }
}

/// The study's figures of one run's analyses, drawn as SVG text on the page's main thread, at the
/// sizes the CLI uses for its height (`width` is the page's).
#[wasm_bindgen]
pub struct AnalysisFigures {
    study: StudyAnalyses,
}

#[wasm_bindgen]
impl AnalysisFigures {
    /// From the `figures` of [`analyses`].
    #[wasm_bindgen(constructor)]
    pub fn new(figures: &JsValue) -> Result<AnalysisFigures, JsValue> {
        let study: StudyAnalyses = from_js(figures, "analysis figures")?;
        Ok(AnalysisFigures { study })
    }

    /// Fig. 3.1 (`figure` 1: knee flexion and the external knee moments) or 3.2 (`figure` 2: the
    /// knee contact force components): normalised mean ± SD curves per side, two panels a row.
    pub fn mean_sd_svg(&self, figure: u32, width: u32, height: u32) -> Result<String, JsValue> {
        let q: &[analysis::Quantity] = match figure {
            1 => &figures::FIGURE_3_1,
            2 => &figures::FIGURE_3_2,
            _ => return Err(usage_error(format!("no mean ± SD figure 3.{figure} (1 or 2)"))),
        };
        figures::mean_sd_svg(&self.study.repetitions, q, 2, width, height).map_err(|e| error_value(&e))
    }

    /// Whether there is a complete repetition to draw against the knee angle.
    pub fn has_loops(&self) -> bool {
        !self.study.loops.is_empty()
    }

    /// Fig. 3.3: knee contact force components against knee flexion, descent and ascent apart.
    pub fn jcf_angle_svg(&self, width: u32, height: u32) -> Result<String, JsValue> {
        figures::jcf_angle_svg(&self.study.loops, width, height).map_err(|e| error_value(&e))
    }

    /// sEMG channels with an agreement (0 without sEMG).
    pub fn emg_channels(&self) -> u32 {
        self.study.emg.as_ref().map_or(0, |a| a.len() as u32)
    }

    /// The height (px) the CLI gives Fig. 3.5 ([`figures::emg_height`]).
    pub fn emg_height(&self) -> u32 {
        figures::emg_height(self.emg_channels() as usize)
    }

    /// Fig. 3.5: the normalised sEMG envelope against the model's force per channel.
    pub fn emg_svg(&self, width: u32, height: u32) -> Result<String, JsValue> {
        let ag = self.study.emg.as_deref().unwrap_or(&[]);
        figures::emg_svg(ag, width, height).map_err(|e| error_value(&e))
    }
}

#[derive(Serialize)]
struct ProcedureInfo {
    name: String,
    description: String,
}

#[derive(Serialize)]
struct Target {
    /// Muscle or site name, as [`whatif::resolve`] reads it.
    name: String,
    /// `site` (a shared distal attachment site) or `muscle`.
    kind: &'static str,
    /// The segment of its distal attachment (the one moved).
    segment: SegmentKind,
    /// The database muscles it stands for.
    muscles: Vec<String>,
}

#[derive(Serialize)]
struct Choices {
    procedures: Vec<ProcedureInfo>,
    targets: Vec<Target>,
}

/// What a what-if can be made of on the last run's database: `{procedures: [{name, description}],
/// targets: [{name, kind, segment, muscles}]}`: the procedures ([`whatif::procedures`]), then the
/// shared distal attachment sites ([`sensitivity::sites`], `kind: "site"`) and every muscle
/// (`kind: "muscle"`), each with the segment its distal attachment is on.
#[wasm_bindgen]
pub fn whatif_choices() -> Result<JsValue, JsValue> {
    with_session(|s| {
        let db = &s.db;
        let procedures =
            whatif::procedures(Side::Right).into_iter().map(|w| ProcedureInfo { name: w.name, description: w.description }).collect();
        let mut targets: Vec<Target> = sensitivity::sites(db)
            .into_iter()
            .map(|site| Target {
                name: site.name,
                kind: "site",
                segment: site.segment,
                muscles: site.muscles.iter().map(|&i| db.muscles[i].name.clone()).collect(),
            })
            .collect();
        for m in &db.muscles {
            let segment = whatif::distal_segment(db, &m.name).map_err(|e| error_value(&e))?;
            targets.push(Target { name: m.name.clone(), kind: "muscle", segment, muscles: vec![m.name.clone()] });
        }
        to_js(&Choices { procedures, targets })
    })
}

/// The page's what-if choice.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum Choice {
    /// A named procedure ([`whatif::procedure`]) on one leg.
    Procedure { name: String, side: Side },
    /// A moved attachment ([`whatif::move_attachment`]): displacement anterior, proximal,
    /// medial, mm, in the child's segment frame.
    Move { target: String, sides: Vec<Side>, displacement_mm: [f64; 3] },
}

/// A what-if on the last run's trial, database and settings ([`whatif::compare`], as `kneeload
/// whatif`). `choice` is `{kind: "procedure", name, side}` (a procedure on the `left` or `right` leg)
/// or `{kind: "move", target, sides, displacement_mm: [anterior, proximal, medial]}` (mm, in
/// the child's frame of the segment the target's distal attachment is on; medial means medial
/// on either leg). Returns `{whatif, sides, peaks, comparison_csv, database_json, baseline,
/// modified}`: `whatif` the what-if as JSON text (a `--file` for the CLI), `peaks` the peak
/// changes as text records ([`whatif::peak_records`], ×BW), `comparison_csv` the CLI's
/// `whatif_comparison.csv`, `database_json` its `whatif_database.json` (the changed database,
/// made on the first leg; loadable as a database), `baseline` and `modified` the runs' plot
/// series for [`whatif_svg`].
#[wasm_bindgen]
pub fn run_whatif(choice: &JsValue) -> Result<JsValue, JsValue> {
    let choice: Choice = from_js(choice, "what-if choice")?;
    with_session(|s| {
        let w = match &choice {
            Choice::Procedure { name, side } => whatif::procedure(name, *side),
            Choice::Move { target, sides, displacement_mm } => whatif::move_attachment(&s.db, target, sides, *displacement_mm),
        }
        .map_err(|e| error_value(&e))?;
        let cmp = whatif::compare(&s.trial, &s.db, &w).map_err(|e| error_value(&e))?;
        let database = cmp.saved_database(&s.db).map_err(|e| error_value(&e))?;
        let out = Object::new();
        let whatif_json = serde_json::to_string_pretty(&w)
            .map_err(|e| error_value(&Error::Internal(format!("the what-if could not be written as JSON: {e}"))))?;
        set(&out, "whatif", &JsValue::from_str(&(whatif_json + "\n")));
        set(&out, "sides", &to_js(&w.sides)?);
        set(&out, "peaks", &to_js(&whatif::peak_records(&cmp))?);
        set(&out, "comparison_csv", &JsValue::from_str(&whatif::comparison_csv(&cmp)));
        set(&out, "database_json", &JsValue::from_str(&database.to_json()));
        set(&out, "baseline", &series_to_js(&RunSeries::from_results(&cmp.baseline))?);
        set(&out, "modified", &series_to_js(&RunSeries::from_results(&cmp.modified))?);
        Ok(out.into())
    })
}

/// The what-if figure (main thread): baseline against modified knee contact force components
/// for `sides` (`["left"]`, `["right"]` or both), from the series [`run_whatif`] returned.
#[wasm_bindgen]
pub fn whatif_svg(baseline: &JsValue, modified: &JsValue, sides: &JsValue, width: u32, height: u32) -> Result<String, JsValue> {
    let sides: Vec<Side> = from_js(sides, "what-if sides")?;
    let (b, m): (RunSeries, RunSeries) = (series_from_js(baseline)?, series_from_js(modified)?);
    plots::whatif_svg(&b, &m, &sides, width, height).map_err(|e| error_value(&e))
}

/// A model database file the page is given (its text, named `name` in messages), checked as a
/// run would check it ([`Database::from_json`]): `{name, version, description, credits,
/// muscles_per_leg}`, or the error naming the file and the JSON path of the first bad field.
#[wasm_bindgen]
pub fn inspect_database(text: &str, name: &str) -> Result<JsValue, JsValue> {
    let db = Database::from_json(text, name).map_err(|e| error_value(&e))?;
    to_js(&super::DbInfo::of(db))
}

#[derive(Serialize)]
struct CostInfo {
    /// Snake-case name (`squared_stresses`), as in the settings and the run options.
    name: &'static str,
    /// Whether it is the default.
    default: bool,
}

/// The optimisation criteria ([`CostFunction::ALL`]): `[{name, default}]`.
#[wasm_bindgen]
pub fn cost_functions() -> Result<JsValue, JsValue> {
    to_js(&CostFunction::ALL.iter().map(|c| CostInfo { name: c.name(), default: *c == CostFunction::default() }).collect::<Vec<_>>())
}
