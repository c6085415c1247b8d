//! The library through wasm, in headless Chrome (`wasm-bindgen-test`, run by `bash build.sh
//! test`): the demo child generated in the browser is byte for byte `fixtures/demo-child`, and
//! the model gives the native numbers (`tests/data/demo-reference.json`, kept up to date by the
//! native `tests/web_reference.rs`) to 1e-12. Also the page's bindings: structured errors,
//! cancellation, plots drawn on the main thread, the CSV exports.
#![cfg(target_arch = "wasm32")]

mod reference;
mod web_fixture;

use js_sys::{Function, Object, Reflect};
use kneeload::input::load_trial;
use kneeload::model::database::Database;
use kneeload::pipeline::{self, RunHooks};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::*;
use web_fixture::{FIXTURE, field, fixture_object, fixture_source, fixture_text};

wasm_bindgen_test_configure!(run_in_browser);

const REFERENCE: &str = include_str!("data/demo-reference.json");
const REFERENCE_TENDON: &str = include_str!("data/demo-reference-tendon.json");

#[wasm_bindgen_test]
fn demo_generated_in_wasm_is_the_fixture() {
    let files = kneeload::demo::generate().unwrap();
    assert_eq!(files.len(), FIXTURE.len(), "files: {:?}", files.keys().collect::<Vec<_>>());
    for (name, want) in FIXTURE {
        let got = files.get(name).unwrap_or_else(|| panic!("the generator made no {name}"));
        if got != want {
            let line = got.lines().zip(want.lines()).position(|(a, b)| a != b).map_or(0, |i| i + 1);
            panic!("{name} generated in wasm differs from fixtures/demo-child/{name} (first at line {line})");
        }
    }
}

#[wasm_bindgen_test]
fn quick_demo_in_wasm_is_the_fixture_too() {
    // What the page's "Load demo child" makes: the joint-kinetics trial only.
    let files = kneeload::demo::generate_kinetics_trial().unwrap();
    let names: Vec<&str> = files.keys().map(String::as_str).collect();
    assert_eq!(names, ["README.md", "emg.txt", "kinetics.txt", "kneeload.json", "motion.txt", "static.txt"]);
    for (name, text) in &files {
        let want = FIXTURE.iter().find(|(n, _)| n == name).unwrap().1;
        assert!(text == want, "{name} of the quick demo differs from fixtures/demo-child/{name}");
    }
}

#[wasm_bindgen_test]
fn pipeline_in_wasm_gives_the_native_numbers() {
    let trial = load_trial(fixture_text("kneeload.json"), "kneeload.json", &fixture_source()).unwrap();
    let r = pipeline::run(&trial, &Database::default_database(), RunHooks::default()).unwrap();
    let s = kneeload::report::summary(&r, 0.0);
    let got = reference::reference(&r, &s);
    let want: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    reference::compare(&got, &want, 1e-12, "reference").unwrap();
}

#[wasm_bindgen_test]
fn pipeline_in_wasm_gives_the_native_numbers_with_the_patellar_tendon() {
    let mut trial = load_trial(fixture_text("kneeload.json"), "kneeload.json", &fixture_source()).unwrap();
    trial.description.settings.patella = kneeload::settings::PatellaMechanism::Tendon;
    let r = pipeline::run(&trial, &Database::default_database(), RunHooks::default()).unwrap();
    let s = kneeload::report::summary(&r, 0.0);
    let want: serde_json::Value = serde_json::from_str(REFERENCE_TENDON).unwrap();
    reference::compare(&reference::reference(&r, &s), &want, 1e-12, "reference (tendon)").unwrap();
}

#[wasm_bindgen_test]
fn bindings_run_export_and_plot() {
    let out = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &fixture_object(), &JsValue::UNDEFINED, None).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&field(&out, "summary").as_string().unwrap()).unwrap();
    let want: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    reference::compare(&summary["peaks"], &want["peaks"], 1e-12, "peaks").unwrap();
    // The exports are report.rs's text: header and one row per frame.
    let csv = kneeload::wasm::frames_csv().unwrap();
    assert!(csv.starts_with("time_s,left_knee_dp_bw,"), "{}", &csv[..80]);
    assert_eq!(csv.lines().count(), want["frames"].as_u64().unwrap() as usize + 1);
    let muscles = kneeload::wasm::muscles_csv().unwrap();
    assert_eq!(muscles.lines().next().unwrap().split(',').count(), 85);
    // Plots on the main thread (plotters measures text through the document).
    let plots = kneeload::wasm::Plots::new(&field(&out, "series")).unwrap();
    let svg = plots.jcf_svg("knee", 900, 700, 1).unwrap();
    for text in ["<svg", "time (s)", "DP (×BW), compression −", "left", "right", "#0072B2", "#D55E00"] {
        assert!(svg.contains(text), "knee plot lacks {text:?}");
    }
    assert!(plots.jcf_svg("elbow", 900, 700, 1).is_err());
    assert!(plots.jcf_svg("knee", 1000, 720, 2).unwrap().contains("table peak, left"));
    assert!(plots.jcf_svg("knee", 1000, 720, 3).is_err());
    let pf = plots.patellofemoral_svg("cylinder", 900, 300).unwrap();
    assert!(pf.contains("patella: cylinder") && pf.contains("table peak, left") && pf.contains("table peak, right"));
    let m = plots.muscles_svg(&[0, 42], 900, 300).unwrap();
    assert!(m.contains("force (N)") && m.contains("left ") && m.contains("right "));
    assert!(plots.status_svg(900, 200).unwrap().contains("frame status"));
    assert!(plots.knee_flexion_svg(900, 200).unwrap().contains("knee flexion (deg)"));
}

#[wasm_bindgen_test]
fn bindings_report_the_place_of_an_input_problem() {
    let files = fixture_object();
    // Row 20 of motion.txt, 4th field: not a number.
    let motion = fixture_text("motion.txt");
    let mut lines: Vec<String> = motion.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[19].split('\t').map(str::to_string).collect();
    cells[3] = "1,5".into();
    lines[19] = cells.join("\t");
    Reflect::set(&files, &JsValue::from_str("motion.txt"), &JsValue::from_str(&(lines.join("\n") + "\n"))).unwrap();
    let err = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &files, &JsValue::UNDEFINED, None).unwrap_err();
    assert_eq!(field(&err, "kind").as_string().unwrap(), "input");
    assert_eq!(field(&err, "file").as_string().unwrap(), "motion.txt");
    assert_eq!(field(&err, "row").as_f64().unwrap(), 20.0);
    assert_eq!(field(&err, "column").as_f64().unwrap(), 4.0);
    let message = field(&err, "message").as_string().unwrap();
    assert!(message.starts_with("motion.txt, row 20, column 4: \"1,5\" is not a number"), "{message}");
    assert!(message.contains("decimal separator must be a point"), "{message}");
    // A description naming a file that was not given.
    let err = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &Object::new(), &JsValue::UNDEFINED, None).unwrap_err();
    assert_eq!(field(&err, "file").as_string().unwrap(), "static.txt");
}

#[wasm_bindgen_test]
fn progress_reports_frames_and_can_cancel() {
    let seen = js_sys::Array::new();
    // Record (done, total) and cancel at the first report.
    let cb = Function::new_with_args("done, total", "this.push([done, total]); return false;");
    let cb = cb.bind0(&seen);
    let err =
        kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &fixture_object(), &JsValue::UNDEFINED, Some(cb)).unwrap_err();
    let message = field(&err, "message").as_string().unwrap();
    assert!(message.starts_with("cancelled after 100 of "), "{message}");
    assert_eq!(seen.length(), 1);
    // A callback that lets the run go on sees every hundredth frame and the last.
    let seen = js_sys::Array::new();
    let cb = Function::new_with_args("done, total", "this.push([done, total]); return true;").bind0(&seen);
    kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &fixture_object(), &JsValue::UNDEFINED, Some(cb)).unwrap();
    let last = js_sys::Array::from(&seen.get(seen.length() - 1));
    assert_eq!(last.get(0), last.get(1));
}

/// Settings out of range are refused wherever the page lets them in: the description (an input
/// error on its file), a database the page loads (the strength set the description names),
/// the sensitivity studies' parameters; with the library's messages.
#[wasm_bindgen_test]
fn bindings_refuse_settings_out_of_range() {
    let files = fixture_object();
    let mut d: serde_json::Value = serde_json::from_str(fixture_text("kneeload.json")).unwrap();
    d["settings"] = serde_json::json!({ "gravity": 0 });
    let err = kneeload::wasm::run(&d.to_string(), "kneeload.json", &files, &JsValue::UNDEFINED, None).unwrap_err();
    assert_eq!(field(&err, "kind").as_string().unwrap(), "input");
    assert_eq!(field(&err, "file").as_string().unwrap(), "kneeload.json");
    assert_eq!(field(&err, "message").as_string().unwrap(), "kneeload.json: settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²");
    // A database without the strength set the settings name (the default, gait2392).
    let mut db: serde_json::Value = serde_json::from_str(kneeload::model::database::DEFAULT_DATABASE_JSON).unwrap();
    db.as_object_mut().unwrap().remove("strength_sets");
    for m in db["muscles"].as_array_mut().unwrap() {
        m.as_object_mut().unwrap().remove("strength");
    }
    db["name"] = serde_json::json!("plain");
    let options = Object::new();
    Reflect::set(&options, &JsValue::from_str("database"), &JsValue::from_str(&db.to_string())).unwrap();
    Reflect::set(&options, &JsValue::from_str("cost_function"), &JsValue::from_str("sum_forces")).unwrap();
    let err = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &files, &options, None).unwrap_err();
    assert_eq!(
        field(&err, "message").as_string().unwrap(),
        "settings.muscle_strength: \"gait2392\" is not a strength set of database plain (expected one of: study)"
    );
    // The studies' parameters.
    let mas = |trials: Option<u32>, delta_mm: Option<f64>| {
        let err = kneeload::wasm::sensitivity::mas_prepare(
            fixture_text("kneeload.json"),
            "kneeload.json",
            &files,
            &JsValue::UNDEFINED,
            trials,
            delta_mm,
        )
        .unwrap_err();
        field(&err, "message").as_string().unwrap()
    };
    assert_eq!(mas(Some(0), None), "MAS sensitivity trials: 0 is out of range; expected 2 to 100");
    assert_eq!(mas(None, Some(100.0)), "MAS sensitivity displacement: 100 is out of range; expected 0 to 50 mm");
    kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &files, &JsValue::UNDEFINED, None).unwrap();
    let err = kneeload::wasm::sensitivity::grf_sensitivity(Some(5.0)).unwrap_err();
    assert_eq!(field(&err, "message").as_string().unwrap(), "GRF sensitivity fraction: 5 is out of range; expected 0 to 0.5");
}

/// Every error reaches JS in one shape, `{message, detail, kind, ...}`, never a bare string: a
/// call the bindings cannot serve as asked is kind "usage", naming the argument.
#[wasm_bindgen_test]
fn a_malformed_argument_is_a_usage_error_object_naming_it() {
    let files = fixture_object();
    let options = Object::new();
    Reflect::set(&options, &JsValue::from_str("cost_function"), &JsValue::from_str("sum_of_everything")).unwrap();
    let err = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &files, &options, None).unwrap_err();
    assert!(err.as_string().is_none(), "an object, not a string");
    assert_eq!(field(&err, "kind").as_string().unwrap(), "usage");
    let message = field(&err, "message").as_string().unwrap();
    assert!(message.starts_with("run options: ") && message.contains("sum_of_everything"), "the message: {message:?}");
    assert_eq!(field(&err, "detail").as_string().unwrap(), message);
    // Files that are neither text nor bytes.
    let bad = Object::new();
    Reflect::set(&bad, &JsValue::from_str("motion.txt"), &JsValue::from_f64(3.0)).unwrap();
    let err = kneeload::wasm::run(fixture_text("kneeload.json"), "kneeload.json", &bad, &JsValue::UNDEFINED, None).unwrap_err();
    assert_eq!(field(&err, "kind").as_string().unwrap(), "usage");
    assert_eq!(field(&err, "message").as_string().unwrap(), "files: \"motion.txt\" is neither text nor bytes (a Uint8Array)");
}
