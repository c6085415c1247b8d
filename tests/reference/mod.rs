//! The demo child's reference numbers, shared by the native test that keeps
//! `tests/data/demo-reference.json` up to date (`tests/web_reference.rs`) and the wasm test that
//! checks the browser build against it (`tests/web.rs`).
#![allow(dead_code)]

use kneeload::pipeline::Results;
use kneeload::report::Summary;
use serde_json::{Value, json};

/// Every this many frames, the per-frame values are kept.
pub const STRIDE: usize = 50;

/// The numbers compared: frame counts, peaks (with the peaks from frames with muscles at
/// capacity), the largest residual and, every [`STRIDE`] frames, both legs' status, contact
/// forces (hip, knee, ankle: DP, AP, ML), joint angles, knee moment, the 5 balanced moments, the
/// number of muscles at capacity and all 84 muscle forces.
pub fn reference(r: &Results, s: &Summary) -> Value {
    let mut frames = Vec::new();
    for f in (0..r.frames.len()).step_by(STRIDE) {
        let legs: Vec<Value> = r.frames[f]
            .iter()
            .map(|l| {
                json!({
                    "status": l.status.label(),
                    "jcf": l.jcf.iter().flat_map(|c| [c.dp, c.ap, c.ml]).collect::<Vec<f64>>(),
                    "angles_deg": [l.hip_flexion_deg, l.knee_flexion_deg, l.ankle_dorsiflexion_deg],
                    "knee_flexion_moment_bw_mm": l.knee_flexion_moment_bw_mm,
                    "balanced_moments_nm": l.balanced_moments_nm,
                    "muscles_at_capacity": l.muscles_at_capacity,
                })
            })
            .collect();
        frames.push(json!({ "frame": f, "time_s": r.time[f], "legs": legs, "forces_n": r.frame_forces(f) }));
    }
    json!({
        "frames": s.frames,
        "solved_exact": s.solved_exact,
        "body_weight_n": s.body_weight_n,
        "peaks": serde_json::to_value(&s.peaks).expect("peaks serialise"),
        "max_moment_residual_nm": s.max_moment_residual_nm,
        "per_frame": frames,
    })
}

/// Compare two reference values: same shape, strings and integers equal, numbers within
/// `tol` relative to max(1, |expected|). Returns the first difference.
pub fn compare(got: &Value, want: &Value, tol: f64, at: &str) -> Result<(), String> {
    match (got, want) {
        (Value::Object(a), Value::Object(b)) => {
            if a.len() != b.len() {
                return Err(format!("{at}: keys {:?} vs {:?}", a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>()));
            }
            for (k, w) in b {
                let g = a.get(k).ok_or_else(|| format!("{at}.{k}: missing"))?;
                compare(g, w, tol, &format!("{at}.{k}"))?;
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(format!("{at}: length {} vs {}", a.len(), b.len()));
            }
            for (i, (g, w)) in a.iter().zip(b).enumerate() {
                compare(g, w, tol, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (a.as_f64().unwrap_or(f64::NAN), b.as_f64().unwrap_or(f64::NAN));
            if (x - y).abs() <= tol * y.abs().max(1.0) { Ok(()) } else { Err(format!("{at}: {x} vs {y} (difference {:e})", x - y)) }
        }
        _ if got == want => Ok(()),
        _ => Err(format!("{at}: {got} vs {want}")),
    }
}

/// The what-if the analyses reference holds: this procedure on the right leg.
pub const WHATIF_PROCEDURE: &str = "anteromedial tibial tubercle transfer";

/// The page's analyses on the demo child, as the library computes them (kept natively in
/// `tests/data/demo-analyses-reference.json` by `tests/web_reference.rs`, checked against the
/// wasm bindings by `tests/web_analyses.rs`): Table 3.2 and the sEMG agreement as text records;
/// the [`WHATIF_PROCEDURE`] what-if on the right leg (its peak records and values, every
/// [`STRIDE`]-th row of its comparison, the saved modified database) and the peaks of a run with
/// that saved database.
pub fn analyses_reference(trial: &kneeload::input::Trial, db: &kneeload::model::database::Database) -> Value {
    use kneeload::analysis::{self, emg, whatif};
    let settings = &trial.description.settings;
    let r = kneeload::pipeline::run(&trial.with_settings(settings.clone()), db, Default::default()).expect("the demo runs");
    let study = analysis::study(&r, &trial.with_settings(settings.clone())).expect("the demo's analyses");
    let w = whatif::procedure(WHATIF_PROCEDURE, kneeload::anatomy::Side::Right).expect("a procedure");
    let cmp = whatif::compare(&trial.with_settings(settings.clone()), db, &w).expect("the what-if runs");
    let saved = cmp.saved_database(db).expect("the changed database");
    let again =
        kneeload::pipeline::run(&trial.with_settings(settings.clone()), &saved, Default::default()).expect("the saved database runs");
    let comparison: Vec<Value> = whatif::comparison_csv(&cmp)
        .lines()
        .skip(1)
        .step_by(STRIDE)
        .map(|l| Value::Array(l.split(',').map(|c| c.parse::<f64>().map_or(Value::Null, |v| json!(v))).collect()))
        .collect();
    json!({
        "table_3_2": analysis::table_records(&study.repetitions),
        "emg_agreement": emg::agreement_records(study.emg.as_deref().unwrap_or(&[])),
        "whatif": {
            "procedure": WHATIF_PROCEDURE,
            "side": "right",
            "peak_records": whatif::peak_records(&cmp),
            "peaks": serde_json::to_value(&cmp.peaks).expect("peaks serialise"),
            "comparison": comparison,
            "database": serde_json::from_str::<Value>(&saved.to_json()).expect("the database is JSON"),
            "saved_database_run_peaks": serde_json::to_value(&kneeload::report::summary(&again, 0.0).peaks).expect("peaks serialise"),
        },
    })
}
