//! The page's analyses bindings (`crate/src/wasm/analyses.rs`) in headless Chrome
//! (`wasm-bindgen-test`, run by `bash build.sh test`), against the native library's numbers
//! (`tests/data/demo-analyses-reference.json`, kept up to date by the native
//! `tests/web_reference.rs`): Table 3.2 and the sEMG agreement, the tibial tubercle transfer
//! what-if, a run with its saved database, a bad database's error, and the figures drawn on the
//! main thread.
#![cfg(target_arch = "wasm32")]

mod reference;
mod web_fixture;

use kneeload::analysis::{self, whatif};
use kneeload::input::load_trial;
use kneeload::model::database::Database;
use serde_json::{Value, json};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::*;
use web_fixture::{field, fixture_object, fixture_source};

wasm_bindgen_test_configure!(run_in_browser);

const REFERENCE: &str = include_str!("data/demo-analyses-reference.json");
const DESCRIPTION: &str = include_str!("../fixtures/demo-child/kneeload.json");

fn text(v: &JsValue, key: &str) -> String {
    field(v, key).as_string().unwrap_or_else(|| panic!("{key} is not a string"))
}

/// A JS value (plain objects, arrays, strings, numbers) as JSON.
fn json_of(v: &JsValue) -> Value {
    serde_wasm_bindgen::from_value(v.clone()).unwrap()
}

fn reference() -> Value {
    serde_json::from_str(REFERENCE).unwrap()
}

/// The binding's run of the demo child with `options`.
fn run(options: &JsValue) -> Result<JsValue, JsValue> {
    kneeload::wasm::run(DESCRIPTION, "kneeload.json", &fixture_object(), options, None)
}

/// A JSON value as a plain JS object (as the page posts it).
fn options(v: Value) -> JsValue {
    use serde::Serialize;
    v.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).unwrap()
}

fn tt_choice() -> JsValue {
    options(json!({"kind": "procedure", "name": reference::WHATIF_PROCEDURE, "side": "right"}))
}

#[wasm_bindgen_test]
fn analyses_binding_gives_the_native_table_and_emg_agreement() {
    let want = reference();
    run(&JsValue::UNDEFINED).unwrap();
    let a = kneeload::wasm::analyses().unwrap();
    // Table 3.2: the native library's very strings.
    let table = json_of(&field(&a, "table"));
    assert_eq!(table, want["table_3_2"]);
    // And the library's own call in this build, through the CSV the CLI writes.
    let trial = load_trial(DESCRIPTION, "kneeload.json", &fixture_source()).unwrap();
    let r = kneeload::pipeline::run(&trial, &Database::default_database(), Default::default()).unwrap();
    let direct = analysis::study(&r, &trial).unwrap();
    assert_eq!(text(&a, "table_csv"), analysis::table_csv(&direct.repetitions));
    assert_eq!(text(&a, "curves_csv"), analysis::curves_csv(&direct.repetitions));
    assert_eq!(json_of(&field(&a, "table")), serde_json::to_value(analysis::table_records(&direct.repetitions)).unwrap());
    // The sEMG agreement (the demo has sEMG).
    let emg = field(&a, "emg");
    assert_eq!(json_of(&field(&emg, "records")), want["emg_agreement"]);
    assert_eq!(text(&emg, "csv"), analysis::emg::agreement_csv(direct.emg.as_deref().unwrap()));
    assert_eq!(field(&a, "complete").as_f64(), Some(5.0));
    // The figures, drawn on the main thread from the data posted by the worker, are the
    // library's figures of the same analyses (NaN survives the trip).
    let f = kneeload::wasm::AnalysisFigures::new(&field(&a, "figures")).unwrap();
    use kneeload::figures;
    assert_eq!(f.mean_sd_svg(1, 900, 640).unwrap(), figures::mean_sd_svg(&direct.repetitions, &figures::FIGURE_3_1, 2, 900, 640).unwrap());
    assert_eq!(f.mean_sd_svg(2, 900, 640).unwrap(), figures::mean_sd_svg(&direct.repetitions, &figures::FIGURE_3_2, 2, 900, 640).unwrap());
    assert!(f.mean_sd_svg(3, 900, 640).is_err());
    assert!(f.has_loops());
    assert_eq!(f.jcf_angle_svg(900, 1000).unwrap(), figures::jcf_angle_svg(&direct.loops, 900, 1000).unwrap());
    assert!(f.emg_channels() > 0);
    let emg_svg = f.emg_svg(900, f.emg_height()).unwrap();
    assert_eq!(
        emg_svg,
        figures::emg_svg(direct.emg.as_deref().unwrap(), 900, figures::emg_height(direct.emg.as_ref().unwrap().len())).unwrap()
    );
    assert!(emg_svg.contains("R = "), "Fig. 3.5 states R");
}

#[wasm_bindgen_test]
fn whatif_binding_gives_the_native_comparison() {
    let want = reference();
    run(&JsValue::UNDEFINED).unwrap();
    // The choices: the procedures, the shared sites (with their segment), every muscle.
    let choices = json_of(&kneeload::wasm::whatif_choices().unwrap());
    let procedures: Vec<&str> = choices["procedures"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(procedures, ["anteromedial tibial tubercle transfer", "rectus femoris transfer to the sartorius insertion"]);
    let targets = choices["targets"].as_array().unwrap();
    let qt = targets.iter().find(|t| t["name"] == "quadriceps tendon").expect("the quadriceps tendon site");
    assert_eq!((qt["kind"].as_str(), qt["segment"].as_str()), (Some("site"), Some("shank")));
    assert_eq!(targets.iter().filter(|t| t["kind"] == "muscle").count(), Database::default_database().muscles.len());

    let out = kneeload::wasm::run_whatif(&tt_choice()).unwrap();
    let w = &want["whatif"];
    assert_eq!(json_of(&field(&out, "peaks")), w["peak_records"]);
    assert_eq!(json_of(&field(&out, "sides")), json!(["right"]));
    // Every 50th row of whatif_comparison.csv, to 1e-12 of the native numbers.
    let rows: Vec<Value> = text(&out, "comparison_csv")
        .lines()
        .skip(1)
        .step_by(reference::STRIDE)
        .map(|l| Value::Array(l.split(',').map(|c| c.parse::<f64>().map_or(Value::Null, |v| json!(v))).collect()))
        .collect();
    reference::compare(&Value::Array(rows), &w["comparison"], 1e-12, "comparison").unwrap();
    // The saved database (the CLI's whatif_database.json).
    let db: Value = serde_json::from_str(&text(&out, "database_json")).unwrap();
    reference::compare(&db, &w["database"], 1e-12, "database").unwrap();
    // The what-if's own description, reusable as the CLI's --file.
    let spec = whatif::WhatIf::from_json(&text(&out, "whatif"), "whatif.json").unwrap();
    assert_eq!(spec, whatif::procedure(reference::WHATIF_PROCEDURE, kneeload::anatomy::Side::Right).unwrap());
    // The figure, drawn on the main thread.
    let svg = kneeload::wasm::whatif_svg(&field(&out, "baseline"), &field(&out, "modified"), &field(&out, "sides"), 900, 900).unwrap();
    assert!(svg.contains("right baseline") && svg.contains("right what-if"), "what-if figure legend");

    // The same move made by hand: the same peaks.
    let custom = options(json!({"kind": "move", "target": "quadriceps tendon", "sides": ["right"], "displacement_mm": [12.0, 0.0, 10.0]}));
    let by_hand = kneeload::wasm::run_whatif(&custom).unwrap();
    assert_eq!(json_of(&field(&by_hand, "peaks")), w["peak_records"]);
    // Bad choices say what is wrong.
    let err = kneeload::wasm::run_whatif(&options(
        json!({"kind": "move", "target": "patella", "sides": ["left"], "displacement_mm": [1.0, 0.0, 0.0]}),
    ))
    .unwrap_err();
    assert!(text(&err, "message").contains("\"patella\" is neither a muscle nor a distal attachment site"), "{:?}", err);
    let err = kneeload::wasm::run_whatif(&options(
        json!({"kind": "move", "target": "quadriceps tendon", "sides": [], "displacement_mm": [1.0, 0.0, 0.0]}),
    ))
    .unwrap_err();
    assert!(text(&err, "message").contains("at least one leg"));
    let err = kneeload::wasm::run_whatif(&options(json!({"kind": "procedure", "name": "knee replacement", "side": "left"}))).unwrap_err();
    assert!(text(&err, "message").contains("no what-if procedure \"knee replacement\""));
}

#[wasm_bindgen_test]
fn a_saved_whatif_database_runs_as_natively() {
    let want = reference();
    run(&JsValue::UNDEFINED).unwrap();
    let saved = text(&kneeload::wasm::run_whatif(&tt_choice()).unwrap(), "database_json");
    // The page's database check names it as the run will.
    let info = json_of(&kneeload::wasm::inspect_database(&saved, "whatif_database.json").unwrap());
    assert!(info["name"].as_str().unwrap().ends_with("+ anteromedial tibial tubercle transfer"));
    let out = run(&options(json!({"database": saved, "database_name": "whatif_database.json"}))).unwrap();
    let summary: Value = serde_json::from_str(&text(&out, "summary")).unwrap();
    reference::compare(&summary["peaks"], &want["whatif"]["saved_database_run_peaks"], 1e-12, "peaks").unwrap();
    assert_eq!(summary["model"]["name"], info["name"]);
    // A cost function chosen on the page is the one run.
    let out = run(&options(json!({"cost_function": "squared_forces"}))).unwrap();
    let summary: Value = serde_json::from_str(&text(&out, "summary")).unwrap();
    assert_eq!(summary["model"]["parameters"]["cost_function"], "squared_forces");
    let names: Vec<String> = json_of(&kneeload::wasm::cost_functions().unwrap())
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, ["sum_forces", "squared_forces", "sum_stresses", "squared_stresses", "cubed_stresses"]);
    // So is a strength set, and the database's sets are offered with the default marked.
    let out = run(&options(json!({"muscle_strength": "study"}))).unwrap();
    let summary: Value = serde_json::from_str(&text(&out, "summary")).unwrap();
    assert_eq!(summary["model"]["parameters"]["muscle_strength"], "study");
    let sets = json_of(&kneeload::wasm::database_info().unwrap())["strength_sets"].clone();
    let names: Vec<(String, bool)> =
        sets.as_array().unwrap().iter().map(|s| (s["name"].as_str().unwrap().to_string(), s["default"].as_bool().unwrap())).collect();
    assert_eq!(names, [("study".to_string(), false), ("gait2392".to_string(), true), ("rajagopal2016".to_string(), false)]);
    let err = run(&options(json!({"muscle_strength": "brand"}))).unwrap_err();
    assert_eq!(
        text(&err, "message"),
        "settings.muscle_strength: \"brand\" is not a strength set of database \
         gait2392 (KneeLoad default) (expected one of: study, gait2392, rajagopal2016)"
    );
}

#[wasm_bindgen_test]
fn a_bad_database_is_reported_with_its_json_path() {
    let mut db: Value = serde_json::from_str(&Database::default_database().to_json()).unwrap();
    db["muscles"][3]["pcsa_cm2"] = json!("large");
    let bad = serde_json::to_string_pretty(&db).unwrap();
    let err = run(&options(json!({"database": bad, "database_name": "my-model.json"}))).unwrap_err();
    assert_eq!(text(&err, "kind"), "database");
    assert_eq!(text(&err, "file"), "my-model.json");
    assert!(text(&err, "path").starts_with("muscles[3].pcsa_cm2"), "path {}", text(&err, "path"));
    assert!(text(&err, "message").contains("my-model.json"), "{}", text(&err, "message"));
    // The page's check before a run says the same.
    let err = kneeload::wasm::inspect_database(&bad, "my-model.json").unwrap_err();
    assert!(text(&err, "path").starts_with("muscles[3].pcsa_cm2"));
    // Not JSON at all: the place in the text.
    let err = kneeload::wasm::inspect_database("{\"name\": ", "my-model.json").unwrap_err();
    assert_eq!(text(&err, "file"), "my-model.json");
}
