//! The web page's bindings: a thin shell over the library, as the CLI is.
//!
//! The page's Web Worker calls [`demo_files`], [`inspect_file`] and [`run`] (then
//! [`frames_csv`] and [`muscles_csv`] for the exports: the very functions the CLI writes its
//! files with) and [`curves`] (the Model panel's moment-arm curves); the page's main thread
//! calls [`Plots`] and [`knee_curves_svg`] (plotters measures text through the document, which
//! a worker lacks) and the small lookup functions ([`version`], [`database_info`],
//! [`mapping_roles`]).
//!
//! Errors reach JavaScript as objects `{message, detail, file, row, column, path, kind}`: `message`
//! is the library's whole sentence (file, row and column included), the other fields let the
//! page point at the place. A panic calls the page's `globalThis.kneeloadPanic(message)` before
//! the module aborts, so the page can report it and start a fresh worker.

use crate::anatomy::{JointKind, Landmark, LandmarkKind, Side};
use crate::error::Error;
use crate::input::Trial;
use crate::input::{MemorySource, description::KineticsSignals, load_trial, presets};
use crate::io::FileFormat;
use crate::model::database::Database;
use crate::pipeline::Overrides;
use crate::pipeline::{self, Results, RunHooks};
use crate::plots::{self, MuscleLabel, RunSeries};
use crate::report;
use crate::settings::CostFunction;
use crate::settings::{KneeKinematics, PatellaMechanism, PatellarForceRatio, Settings};
use js_sys::{Array, Float64Array, Function, Object, Reflect, Uint8Array};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

mod analyses;
mod session;
pub use analyses::*;
pub mod sensitivity;

#[wasm_bindgen]
extern "C" {
    /// Defined by the page and its worker: receives a panic's message.
    #[wasm_bindgen(js_namespace = globalThis, js_name = kneeloadPanic)]
    fn kneeload_panic(message: &str);
    /// `performance.now()`, ms (the worker and the page both have it).
    #[wasm_bindgen(js_namespace = performance, js_name = now)]
    fn performance_now() -> f64;
}

/// What a run was made of and gave: kept in the worker for the exports and the analyses (one
/// run at a time per worker).
pub(crate) struct Session {
    /// The trial as loaded, carrying the settings in force (the description's, with the page's
    /// overrides).
    pub trial: Trial,
    /// The model database the run used (the built-in one unless the page loaded another).
    pub db: Database,
    /// The run's results.
    pub results: Results,
}

thread_local! {
    /// The last run's session.
    pub(crate) static LAST: RefCell<Option<Session>> = const { RefCell::new(None) };
}

/// The page's choices for a run, beside the description file. Every field is optional.
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunOptions {
    /// A model database file's text (the CLI's `--model FILE`); absent: the built-in one.
    #[serde(default)]
    pub database: Option<String>,
    /// That file's name, for its error messages (default `database.json`).
    #[serde(default)]
    pub database_name: Option<String>,
    /// The optimisation criterion, overriding the description's `settings.cost_function`
    /// (`sum_forces`, `squared_forces`, `sum_stresses`, `squared_stresses`, `cubed_stresses`).
    #[serde(default)]
    pub cost_function: Option<CostFunction>,
    /// The muscle strength set, overriding the description's `settings.muscle_strength` (one
    /// of the database's: `study`, `gait2392`, `rajagopal2016` in the built-in one).
    #[serde(default)]
    pub muscle_strength: Option<String>,
    /// The patellar mechanism, overriding the description's `settings.patella` (`cylinder`,
    /// `tendon`).
    #[serde(default)]
    pub patella: Option<PatellaMechanism>,
    /// The patellar ligament's force ratio, overriding `settings.patellar_force_ratio`
    /// (`published`, `pulley`).
    #[serde(default)]
    pub patellar_force_ratio: Option<PatellarForceRatio>,
    /// The knee's kinematics, overriding `settings.knee` (`hinge`, `rolling`).
    #[serde(default)]
    pub knee: Option<KneeKinematics>,
}

impl RunOptions {
    /// The settings in force: the description's `settings` with these overrides, checked
    /// ([`Overrides::apply`]: every setting in range, the strength set one of `db`'s, the
    /// database of the run).
    pub fn apply(&self, settings: &Settings, db: &Database) -> crate::Result<Settings> {
        Overrides {
            cost_function: self.cost_function,
            muscle_strength: self.muscle_strength.clone(),
            patella: self.patella,
            patellar_force_ratio: self.patellar_force_ratio,
            knee: self.knee,
            ..Overrides::default()
        }
        .apply(settings, db)
    }

    /// From the page's options object (`undefined` or `null`: the defaults).
    pub fn from_js(v: &JsValue) -> Result<RunOptions, JsValue> {
        if v.is_undefined() || v.is_null() {
            return Ok(RunOptions::default());
        }
        from_js(v, "run options")
    }
}

/// Loads a trial, the database and the settings as [`run`] does: the one place the page's
/// options meet the description.
pub(crate) fn load_session_inputs(
    description_text: &str,
    description_name: &str,
    files: &Object,
    options: &RunOptions,
) -> Result<(Trial, Database), JsValue> {
    let mut trial = load_trial(description_text, description_name, &memory_source(files)?).map_err(|e| error_value(&e))?;
    let db = match &options.database {
        Some(text) => {
            Database::from_json(text, options.database_name.as_deref().unwrap_or("database.json")).map_err(|e| error_value(&e))?
        }
        None => Database::default_database(),
    };
    trial.description.settings = options.apply(&trial.description.settings, &db).map_err(|e| error_value(&e))?;
    Ok((trial, db))
}

/// Installs the panic hook (runs when the module is instantiated).
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        let message = format!("internal error (please report it with the input files' layout, not their data): {info}");
        kneeload_panic(&message);
    }));
}

/// The library's version (`Cargo.toml`).
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

#[derive(Serialize)]
struct DbInfo {
    name: String,
    version: String,
    description: String,
    credits: Vec<String>,
    muscles_per_leg: usize,
    /// The database's muscle strength sets, `study` first.
    strength_sets: Vec<StrengthInfo>,
}

/// A strength set of a database, for the page's selector.
#[derive(Serialize)]
struct StrengthInfo {
    /// Its name, as `settings.muscle_strength` and the run options take it.
    name: String,
    /// What it is (empty for `study`: the database's own PCSA).
    description: String,
    /// Whether it is the library's default.
    default: bool,
}

impl DbInfo {
    pub(crate) fn of(db: Database) -> DbInfo {
        let mut strength_sets = vec![StrengthInfo {
            name: crate::model::database::STUDY_STRENGTH.into(),
            description: "each muscle's own pcsa_cm2 (Brand et al. 1982 in the built-in database)".into(),
            default: crate::model::database::STUDY_STRENGTH == crate::settings::DEFAULT_MUSCLE_STRENGTH,
        }];
        strength_sets.extend(db.strength_sets.iter().map(|s| StrengthInfo {
            name: s.name.clone(),
            description: s.description.clone(),
            default: s.name == crate::settings::DEFAULT_MUSCLE_STRENGTH,
        }));
        DbInfo {
            muscles_per_leg: db.muscles.len(),
            name: db.name,
            version: db.version,
            description: db.description,
            credits: db.credits,
            strength_sets,
        }
    }
}

/// The built-in model database: `{name, version, description, credits, muscles_per_leg,
/// strength_sets: [{name, description, default}]}`.
#[wasm_bindgen]
pub fn database_info() -> Result<JsValue, JsValue> {
    to_js(&DbInfo::of(Database::default_database()))
}

/// An error as the page shows it.
#[derive(Serialize)]
struct ErrorInfo {
    /// The whole message, place included.
    message: String,
    /// What is wrong, without the place.
    detail: String,
    /// The error's variant: `input`, `database`, `data`, `setting`, `cancelled`, `io`, `plot`,
    /// `usage`, `internal` (the CLI's `output` never reaches the page).
    kind: &'static str,
    file: Option<String>,
    row: Option<usize>,
    column: Option<usize>,
    /// JSON path (database errors).
    path: Option<String>,
}

/// The error object the page receives for a library error.
pub fn error_value(e: &Error) -> JsValue {
    let message_only =
        |m: &String, kind| ErrorInfo { message: m.clone(), detail: m.clone(), kind, file: None, row: None, column: None, path: None };
    let info = match e {
        Error::Input(i) => ErrorInfo {
            message: e.to_string(),
            detail: i.message.clone(),
            kind: "input",
            file: Some(i.file.clone()),
            row: i.row,
            column: i.column,
            path: None,
        },
        Error::Database { file, path, message } => ErrorInfo {
            message: e.to_string(),
            detail: message.clone(),
            kind: "database",
            file: Some(file.clone()),
            row: None,
            column: None,
            path: Some(path.clone()),
        },
        Error::Data(m) => message_only(m, "data"),
        Error::Setting(m) => message_only(m, "setting"),
        Error::Cancelled(m) => message_only(m, "cancelled"),
        Error::Plot(m) => message_only(m, "plot"),
        Error::Usage(m) => message_only(m, "usage"),
        Error::Internal(m) => message_only(m, "internal"),
        Error::Io { path, message } => ErrorInfo {
            message: e.to_string(),
            detail: message.clone(),
            kind: "io",
            file: Some(path.clone()),
            row: None,
            column: None,
            path: None,
        },
        // The CLI's --out only; never raised in the page.
        Error::Output { path, message } => ErrorInfo {
            message: e.to_string(),
            detail: message.clone(),
            kind: "output",
            file: Some(path.clone()),
            row: None,
            column: None,
            path: None,
        },
    };
    serde_wasm_bindgen::to_value(&info).unwrap_or_else(|_| {
        // Serialising a struct of strings and numbers does not fail; if it ever did, the page
        // still gets the one shape of error.
        let o = Object::new();
        set(&o, "message", &JsValue::from_str(&e.to_string()));
        set(&o, "detail", &JsValue::from_str(&e.to_string()));
        set(&o, "kind", &JsValue::from_str("internal"));
        o.into()
    })
}

/// A call the bindings cannot serve as asked (an argument of the wrong shape, a figure that does
/// not exist, no run yet), as every error reaches JS: `{message, detail, kind: "usage"}`
/// ([`error_value`] of [`Error::Usage`]). The message names the argument and what was expected.
pub(crate) fn usage_error(message: impl Into<String>) -> JsValue {
    error_value(&Error::Usage(message.into()))
}

/// An argument from JS as `T`; `what` names it in the error ([`usage_error`]).
pub(crate) fn from_js<T: serde::de::DeserializeOwned>(v: &JsValue, what: &str) -> Result<T, JsValue> {
    serde_wasm_bindgen::from_value(v.clone()).map_err(|e| usage_error(format!("{what}: {e}")))
}

fn to_js<T: Serialize>(v: &T) -> Result<JsValue, JsValue> {
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| error_value(&Error::Internal(format!("a result could not be passed to the page: {e}"))))
}

fn set(o: &Object, key: &str, v: &JsValue) {
    // Setting a property on a plain object cannot fail.
    let _ = Reflect::set(o, &JsValue::from_str(key), v);
}

fn get(o: &JsValue, key: &str) -> Result<JsValue, JsValue> {
    let v = Reflect::get(o, &JsValue::from_str(key))?;
    if v.is_undefined() { Err(usage_error(format!("plot series: no field {key}"))) } else { Ok(v) }
}

/// The demo child's files, generated here (deterministic; the same bytes as
/// `fixtures/demo-child`): an object file name -> text. With `plates_too` false, only the
/// joint-kinetics trial ([`crate::demo::generate_kinetics_trial`], ten times faster).
#[wasm_bindgen]
pub fn demo_files(plates_too: bool) -> Result<Object, JsValue> {
    let files = if plates_too { crate::demo::generate() } else { crate::demo::generate_kinetics_trial() };
    let files = files.map_err(|e| error_value(&e))?;
    let o = Object::new();
    for (name, text) in files {
        set(&o, &name, &JsValue::from_str(&text));
    }
    Ok(o)
}

#[derive(Serialize)]
struct FileInfo {
    /// `v3d`, `trc`, `mot`, or `None` when not recognised.
    format: Option<&'static str>,
    /// Data rows.
    frames: usize,
    /// Sampling rate stated by the file, Hz.
    rate_hz: Option<f64>,
    /// Length unit stated by the file.
    length_unit: Option<String>,
    /// Signal references (`NAME`, or `TYPE:NAME` where a name has several types).
    signals: Vec<String>,
    /// Names of the signals with three components (markers, forces, moments).
    vectors: Vec<String>,
    /// The force plates the file names ([`presets::plates_in`]), as description entries.
    plates: Vec<crate::input::description::PlateSignals>,
    /// For a marker file: the landmark preset naming most of its labels
    /// ([`crate::input::detect::best_preset`]); `None` for a file of no 3-component signals.
    landmark_preset: Option<FilePreset>,
    /// For a marker file: how every preset of [`presets::PRESETS`] matches its labels, in that
    /// order ([`crate::input::detect::match_preset`]); empty for other files.
    landmark_presets: Vec<FilePreset>,
    /// The reading error, when the file is recognised but cannot be read (set on the JS
    /// object after serialising).
    #[serde(skip)]
    error: Option<JsValue>,
}

impl FileInfo {
    /// A file that gave nothing: not recognised (`format` `None`), or recognised and refused
    /// with `error`.
    fn unread(format: Option<&'static str>, error: Option<JsValue>) -> FileInfo {
        FileInfo {
            format,
            frames: 0,
            rate_hz: None,
            length_unit: None,
            signals: vec![],
            vectors: vec![],
            plates: vec![],
            landmark_preset: None,
            landmark_presets: vec![],
            error,
        }
    }
}

/// How a landmark preset matches a marker file's labels.
#[derive(Serialize)]
struct FilePreset {
    /// Its name.
    preset: String,
    /// Roles whose labels the file has.
    matched: usize,
    /// Roles the preset names.
    of: usize,
    /// The roles it names that the file lacks (`LLE` ...).
    missing: Vec<String>,
}

impl FilePreset {
    fn from_match(m: &crate::input::detect::PresetMatch) -> FilePreset {
        FilePreset { preset: m.preset.clone(), matched: m.matched(), of: m.of(), missing: m.missing.keys().map(|l| l.name()).collect() }
    }

    /// A file's marker labels; none for a file of no markers or of force plates.
    fn labels(sf: &crate::io::SignalFile) -> Vec<String> {
        if !presets::plates_in(sf).is_empty() {
            return Vec::new();
        }
        sf.signals.iter().filter(|s| s.data.len() == 3).map(|s| s.name.clone()).collect()
    }

    /// The best preset for a marker file ([`crate::input::detect::best_preset`]).
    fn best(labels: &[String]) -> Option<FilePreset> {
        (!labels.is_empty()).then(|| FilePreset::from_match(&crate::input::detect::best_preset(labels, &Default::default())))
    }

    /// Every preset's match, in [`presets::PRESETS`] order.
    fn every(labels: &[String]) -> Vec<FilePreset> {
        if labels.is_empty() {
            return Vec::new();
        }
        presets::PRESETS
            .iter()
            .filter_map(|p| crate::input::detect::match_preset(p, labels, &Default::default()))
            .map(|m| FilePreset::from_match(&m))
            .collect()
    }
}

/// What a dropped export holds, for the page's "which file is what" and mapping steps:
/// `{format, frames, rate_hz, length_unit, signals, vectors, plates, landmark_preset,
/// landmark_presets, error}`
/// (`landmark_preset`: `{preset, matched, of, missing: [role]}` for a marker file, else null;
/// `landmark_presets`: the same for every preset, empty for other files). The format is detected from
/// the header ([`FileFormat::detect`]); `format: null` when it is none of the readers'.
#[wasm_bindgen]
pub fn inspect_file(name: &str, text: &str) -> Result<JsValue, JsValue> {
    inspect(name, text.as_bytes(), FileFormat::detect(text))
}

/// [`inspect_file`] for a file given as bytes (C3D; text files too): a C3D's markers give its
/// signals and presets, its analog section the plates (none when it has no readable plates:
/// a run then reports why).
#[wasm_bindgen]
pub fn inspect_file_bytes(name: &str, bytes: &[u8]) -> Result<JsValue, JsValue> {
    inspect(name, bytes, FileFormat::detect_bytes(bytes))
}

fn inspect(name: &str, bytes: &[u8], format: Option<FileFormat>) -> Result<JsValue, JsValue> {
    let Some(format) = format else {
        return to_js(&FileInfo::unread(None, None));
    };
    // A C3D is parsed once and read both ways: its markers, and its analog section's plates.
    let read = match format {
        FileFormat::C3d => crate::io::c3d::Parsed::new(bytes, name).map(|p| {
            let plates = p.analog(Default::default()).map(|a| presets::plates_in(&a)).unwrap_or_default();
            (p.markers(), Some(plates))
        }),
        _ => format.parse_bytes(bytes, name).map(|sf| (sf, None)),
    };
    let info = match read {
        Ok((sf, c3d_plates)) => {
            let labels = FilePreset::labels(&sf);
            let plates = c3d_plates.unwrap_or_else(|| presets::plates_in(&sf));
            FileInfo {
                format: Some(format.name()),
                frames: sf.frames,
                rate_hz: sf.rate_hz,
                length_unit: sf.length_unit.clone(),
                signals: sf.references(),
                vectors: sf.references_with_components(3),
                plates,
                landmark_preset: FilePreset::best(&labels),
                landmark_presets: FilePreset::every(&labels),
                error: None,
            }
        }
        Err(e) => FileInfo::unread(Some(format.name()), Some(error_value(&Error::Input(e)))),
    };
    let v = to_js(&info)?;
    Reflect::set(&v, &JsValue::from_str("error"), info.error.as_ref().unwrap_or(&JsValue::NULL))?;
    Ok(v)
}

/// What the files of a description show, for the page's form before Run (whatever the
/// description's own `lab`, `landmarks.preset` and `task` say): `{lab: {up, forward,
/// up_evidence, forward_evidence}, landmarks: {preset, matched, of, missing: [{role,
/// description, needed_for, label, nearest}]}, task}` ([`crate::input::detect_files`]); an entry
/// is null when the data cannot tell. Errors (a file that cannot be read) as [`run`]'s.
#[wasm_bindgen]
pub fn detect(description_text: &str, description_name: &str, files: &Object) -> Result<JsValue, JsValue> {
    let d = crate::input::detect_files(description_text, description_name, &memory_source(files)?).map_err(|e| error_value(&e))?;
    to_js(&d)
}

#[derive(Serialize)]
struct Role {
    /// Canonical name (`LLE`).
    role: String,
    /// What it is (`left lateral femoral epicondyle`).
    description: String,
}

#[derive(Serialize)]
struct Roles {
    /// Landmark roles, the study's 29 and the hip centres.
    landmarks: Vec<Role>,
    /// Preset name -> role -> label.
    presets: std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>>,
    /// Joint kinetics roles (`left_knee_force`) with the `v3d` preset's signal names.
    kinetics: Vec<(String, String)>,
}

/// The names the mapping step maps: `{landmarks: [{role, description}], presets: {name: {role:
/// label}}, kinetics: [[role, v3d name]]}`.
#[wasm_bindgen]
pub fn mapping_roles() -> Result<JsValue, JsValue> {
    let mut landmarks: Vec<Landmark> = Landmark::study29();
    landmarks.extend(Side::BOTH.map(|s| Landmark::new(LandmarkKind::HJC, s)));
    let landmarks = landmarks
        .into_iter()
        .map(|l| Role {
            role: l.name(),
            description: format!("{}{}", l.side.map(|s| format!("{s} ")).unwrap_or_default(), l.kind.description()),
        })
        .collect();
    let presets = presets::PRESETS
        .iter()
        .map(|p| (p.to_string(), presets::preset(p).expect("listed preset").into_iter().map(|(l, label)| (l.name(), label)).collect()))
        .collect();
    let v3d = KineticsSignals::Preset("v3d".into());
    let mut kinetics = Vec::new();
    for side in Side::BOTH {
        for joint in JointKind::ALL {
            for q in ["force", "moment"] {
                let name = v3d.reference(side, joint, q).map_err(|e| error_value(&e))?;
                kinetics.push((format!("{}_{}_{q}", side.name(), joint.name()), name));
            }
        }
    }
    to_js(&Roles { landmarks, presets, kinetics })
}

/// Run the model on a description (`description_text`, named `description_name` in messages)
/// and the files it names (`files`: an object file name -> text), with the page's
/// [`RunOptions`] (`options`: `{database, database_name, cost_function}`, each optional;
/// `undefined` for none).
///
/// `progress(done, total)` is called every 100 frames and at the end; returning `false` cancels
/// the run (an error "cancelled after ..."). Returns `{summary, series, runtime_s, frames,
/// timings_ms: {load, pipeline, report}}`:
/// `summary` is `summary.json`'s text ([`report::summary_json`]), `series` the plot series
/// (typed arrays, see [`RunSeries`]). The session (trial, database, settings, results) stays
/// here for [`frames_csv`], [`muscles_csv`] and the analyses.
#[wasm_bindgen]
pub fn run(
    description_text: &str,
    description_name: &str,
    files: &Object,
    options: &JsValue,
    progress: Option<Function>,
) -> Result<JsValue, JsValue> {
    LAST.with(|l| l.borrow_mut().take());
    let t0 = performance_now();
    let options = RunOptions::from_js(options)?;
    let (trial, db) = load_session_inputs(description_text, description_name, files, &options)?;
    let mut cb = |done: usize, total: usize| -> bool {
        match &progress {
            // A callback that throws or returns anything but `false` lets the run go on.
            Some(f) => f
                .call2(&JsValue::NULL, &JsValue::from(done as u32), &JsValue::from(total as u32))
                .map(|v| v != JsValue::FALSE)
                .unwrap_or(true),
            None => true,
        }
    };
    let hooks = RunHooks { progress: Some(&mut cb), problems: None };
    let t1 = performance_now();
    let results = pipeline::run(&trial, &db, hooks).map_err(|e| error_value(&e))?;
    let t2 = performance_now();
    let runtime_s = (t2 - t0) / 1000.0;
    let summary = report::summary(&results, runtime_s);
    let out = Object::new();
    set(&out, "summary", &JsValue::from_str(&report::summary_json(&summary)));
    set(&out, "series", &series_to_js(&RunSeries::from_results(&results))?);
    set(&out, "runtime_s", &JsValue::from_f64(runtime_s));
    set(&out, "frames", &JsValue::from(results.frames.len() as u32));
    // Where the time went, ms: reading the files, the model, the summary and plot series.
    let timings = Object::new();
    set(&timings, "load", &JsValue::from_f64(t1 - t0));
    set(&timings, "pipeline", &JsValue::from_f64(t2 - t1));
    set(&timings, "report", &JsValue::from_f64(performance_now() - t2));
    set(&out, "timings_ms", &timings);
    LAST.with(|l| *l.borrow_mut() = Some(Session { trial, db, results }));
    Ok(out.into())
}

/// The model's knee moment-arm curves, as `kneeload curves` computes them
/// ([`crate::analysis::curves::model_curves`]; called in the worker). With `description_text`
/// null: a neutral subject (the database scaled onto its own landmarks, right leg, default
/// settings); else the trial of that description and its `files` (an object file name ->
/// text, as for [`run`]): its static's child, both legs, its settings. `options` are [`run`]'s
/// ([`RunOptions`]): the database is `options.database`'s or the built-in one, and the settings
/// are checked as a run checks them. Returns `{csv, curves}`: `csv` the CLI's
/// `knee_moment_arms.csv` ([`crate::analysis::curves::curves_csv`]); `curves` the curves per
/// mechanism (the cylinder, then the tendon when the database has its patella block) and leg,
/// `[{mechanism, side, knee_flexion_deg, muscles: [{name, short, group, over_patella,
/// moment_arm_mm}], tendon_angle_deg, force_ratio, effective_quadriceps_mm}]` (NaN kept), for
/// [`knee_curves_svg`] on the main thread. Errors as [`run`]'s.
#[wasm_bindgen]
pub fn curves(
    description_text: Option<String>,
    description_name: &str,
    files: Option<Object>,
    options: &JsValue,
) -> Result<JsValue, JsValue> {
    use crate::analysis::curves;
    let options = RunOptions::from_js(options)?;
    let (trial, db, settings) = match description_text {
        Some(text) => {
            let (trial, db) = load_session_inputs(&text, description_name, &files.unwrap_or_default(), &options)?;
            let settings = trial.description.settings.clone();
            (Some(trial), db, settings)
        }
        None => {
            let db = match &options.database {
                Some(text) => {
                    Database::from_json(text, options.database_name.as_deref().unwrap_or("database.json")).map_err(|e| error_value(&e))?
                }
                None => Database::default_database(),
            };
            let settings = options.apply(&Settings::default(), &db).map_err(|e| error_value(&e))?;
            (None, db, settings)
        }
    };
    let all = curves::model_curves(&db, trial.as_ref(), &settings).map_err(|e| error_value(&e))?;
    let out = Object::new();
    set(&out, "csv", &JsValue::from_str(&curves::curves_csv(&all)));
    set(&out, "curves", &to_js(&all)?);
    Ok(out.into())
}

/// The figure of [`curves`]' `curves` ([`crate::figures::knee_curves_svg`]), drawn on the
/// page's main thread: 2 × 2 panels of one leg (the right one when there are both).
#[wasm_bindgen]
pub fn knee_curves_svg(curves: &JsValue, width: u32, height: u32) -> Result<String, JsValue> {
    let c: Vec<crate::analysis::curves::KneeCurves> = from_js(curves, "knee curves")?;
    crate::figures::knee_curves_svg(&c, width, height).map_err(|e| error_value(&e))
}

/// The files of an object file name -> text, or -> bytes (a `Uint8Array`: C3D).
fn memory_source(files: &Object) -> Result<MemorySource, JsValue> {
    let mut source = MemorySource::default();
    for entry in Object::entries(files).iter() {
        let pair = Array::from(&entry);
        let Some(name) = pair.get(0).as_string() else {
            return Err(usage_error("files: expected an object of file name -> text or bytes"));
        };
        let value = pair.get(1);
        if let Some(text) = value.as_string() {
            source.files.insert(name, text);
        } else if value.is_instance_of::<Uint8Array>() {
            source.binary.insert(name, Uint8Array::from(value).to_vec());
        } else {
            return Err(usage_error(format!("files: \"{name}\" is neither text nor bytes (a Uint8Array)")));
        }
    }
    Ok(source)
}

/// `f` on the last run's session (an error before the first run).
pub(crate) fn with_session<T>(f: impl FnOnce(&Session) -> Result<T, JsValue>) -> Result<T, JsValue> {
    LAST.with(|l| l.borrow().as_ref().map(f)).unwrap_or_else(|| Err(usage_error("no results yet: run the model first")))
}

fn with_last(f: impl FnOnce(&Results) -> String) -> Result<String, JsValue> {
    with_session(|s| Ok(f(&s.results)))
}

/// The last run's `frames.csv` ([`report::frames_csv`], the CLI's very text).
#[wasm_bindgen]
pub fn frames_csv() -> Result<String, JsValue> {
    with_last(report::frames_csv)
}

/// The last run's `muscles.csv` ([`report::muscles_csv`]).
#[wasm_bindgen]
pub fn muscles_csv() -> Result<String, JsValue> {
    with_last(report::muscles_csv)
}

/// [`RunSeries`] as a JS object of typed arrays (cheap to post between threads).
fn series_to_js(s: &RunSeries) -> Result<JsValue, JsValue> {
    let o = Object::new();
    let pair = |v: &[Vec<f64>; 2]| Array::of2(&Float64Array::from(v[0].as_slice()), &Float64Array::from(v[1].as_slice()));
    set(&o, "time_s", &Float64Array::from(s.time_s.as_slice()));
    set(&o, "jcf", &pair(&s.jcf));
    set(&o, "knee_flexion_deg", &pair(&s.knee_flexion_deg));
    set(&o, "patellofemoral_bw", &pair(&s.patellofemoral_bw));
    set(&o, "status", &Array::of2(&Uint8Array::from(s.status[0].as_slice()), &Uint8Array::from(s.status[1].as_slice())));
    set(&o, "muscles", &to_js(&s.muscles)?);
    set(&o, "forces_n", &Float64Array::from(s.forces_n.as_slice()));
    set(&o, "input_outliers", &Uint8Array::from(s.input_outliers.as_slice()));
    Ok(o.into())
}

fn series_from_js(v: &JsValue) -> Result<RunSeries, JsValue> {
    let f64s = |v: JsValue| Float64Array::from(v).to_vec();
    let pair = |key: &str| -> Result<[Vec<f64>; 2], JsValue> {
        let a = Array::from(&get(v, key)?);
        Ok([f64s(a.get(0)), f64s(a.get(1))])
    };
    let status = Array::from(&get(v, "status")?);
    let muscles: Vec<MuscleLabel> = from_js(&get(v, "muscles")?, "plot series muscles")?;
    let s = RunSeries {
        time_s: f64s(get(v, "time_s")?),
        jcf: pair("jcf")?,
        knee_flexion_deg: pair("knee_flexion_deg")?,
        patellofemoral_bw: pair("patellofemoral_bw")?,
        status: [Uint8Array::from(status.get(0)).to_vec(), Uint8Array::from(status.get(1)).to_vec()],
        muscles,
        forces_n: f64s(get(v, "forces_n")?),
        input_outliers: Uint8Array::from(get(v, "input_outliers")?).to_vec(),
    };
    s.validate().map_err(|e| error_value(&e))?;
    Ok(s)
}

/// The plots of one run, drawn as SVG text on the page's main thread.
#[wasm_bindgen]
pub struct Plots {
    series: RunSeries,
}

#[wasm_bindgen]
impl Plots {
    /// From the `series` a [`run`] returned.
    #[wasm_bindgen(constructor)]
    pub fn new(series: &JsValue) -> Result<Plots, JsValue> {
        Ok(Plots { series: series_from_js(series)? })
    }

    /// A joint's (`hip`, `knee`, `ankle`) contact force components against time, both legs,
    /// the four panels in `columns` columns (1: stacked, 2: a 2 × 2 grid for the printed report).
    pub fn jcf_svg(&self, joint: &str, width: u32, height: u32, columns: u32) -> Result<String, JsValue> {
        let j = JointKind::ALL.into_iter().find(|j| j.name() == joint).ok_or_else(|| usage_error(format!("unknown joint {joint}")))?;
        plots::jcf_svg(&self.series, j, width, height, columns).map_err(|e| error_value(&e))
    }

    /// Knee flexion against time.
    pub fn knee_flexion_svg(&self, width: u32, height: u32) -> Result<String, JsValue> {
        plots::knee_flexion_svg(&self.series, width, height).map_err(|e| error_value(&e))
    }

    /// The patellofemoral contact force against time, both legs; `mechanism` (`cylinder`,
    /// `tendon`) names the run's patella in the title.
    pub fn patellofemoral_svg(&self, mechanism: &str, width: u32, height: u32) -> Result<String, JsValue> {
        plots::patellofemoral_svg(&self.series, mechanism, width, height).map_err(|e| error_value(&e))
    }

    /// Forces of the chosen muscles (indices into the series' muscles).
    pub fn muscles_svg(&self, muscles: &[u32], width: u32, height: u32) -> Result<String, JsValue> {
        let m: Vec<usize> = muscles.iter().map(|&i| i as usize).collect();
        plots::muscles_svg(&self.series, &m, width, height).map_err(|e| error_value(&e))
    }

    /// Frame status of both legs against time.
    pub fn status_svg(&self, width: u32, height: u32) -> Result<String, JsValue> {
        plots::status_svg(&self.series, width, height).map_err(|e| error_value(&e))
    }
}

/// Time [`pipeline::run`] alone (no parsing, no summary) `repeats` times after one warm-up run,
/// on a description and its files as for [`run`]; returns each run's wall time, ms. The page's
/// bench (`bash build.sh bench-web`) calls it in the worker.
#[wasm_bindgen]
pub fn bench_pipeline(description_text: &str, description_name: &str, files: &Object, repeats: u32) -> Result<Vec<f64>, JsValue> {
    let trial = load_trial(description_text, description_name, &memory_source(files)?).map_err(|e| error_value(&e))?;
    let db = Database::default_database();
    pipeline::run(&trial, &db, RunHooks::default()).map_err(|e| error_value(&e))?;
    let mut out = Vec::with_capacity(repeats as usize);
    for _ in 0..repeats.max(1) {
        let t0 = performance_now();
        let r = pipeline::run(&trial, &db, RunHooks::default()).map_err(|e| error_value(&e))?;
        out.push(performance_now() - t0);
        std::hint::black_box(r.forces_n.len());
    }
    Ok(out)
}

/// Panics on purpose. It exists so that the page's handling of a panic in the worker (report it,
/// start a fresh worker, stay usable) can be tested end to end with a real panic.
#[wasm_bindgen]
pub fn panic_for_test() {
    panic!("panic_for_test: a deliberate panic to test the page's error handling");
}
