#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Keeps `tests/data/demo-reference.json` (the numbers the wasm test `tests/web.rs` checks the
//! browser build against) up to date with the native library: it fails when the model's numbers
//! on the demo child change and the file was not regenerated. Regenerate with
//! `KNEELOAD_WRITE_REFERENCE=1 cargo test --test web_reference`.

mod common;
mod reference;

use common::{fixture, root, run, trial};

/// The committed reference file `rel` (from the repository root) against `got`, the native
/// numbers now: native against native, anything beyond rounding noise (1e-12) is a change of
/// the model and fails. With `KNEELOAD_WRITE_REFERENCE=1` the file is rewritten instead, and
/// what changed against the file it replaces is printed (comparing the new file with itself
/// would check nothing). Returns the reference in force.
fn up_to_date(rel: &str, got: &serde_json::Value, what: &str) -> serde_json::Value {
    let path = root().join(rel);
    let old = std::fs::read_to_string(&path).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    if std::env::var_os("KNEELOAD_WRITE_REFERENCE").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(got).unwrap() + "\n").unwrap();
        match old.map(|o| reference::compare(got, &o, 1e-12, what)) {
            None => println!("wrote {} (new)", path.display()),
            Some(Ok(())) => println!("wrote {}: unchanged", path.display()),
            Some(Err(e)) => println!("wrote {}: changed ({e})", path.display()),
        }
        return got.clone();
    }
    let want = old.unwrap_or_else(|| panic!("{}: missing or not JSON; create it with KNEELOAD_WRITE_REFERENCE=1 cargo test --test web_reference", path.display()));
    if let Err(e) = reference::compare(got, &want, 1e-12, what) {
        panic!("{rel} is stale ({e}); regenerate it with KNEELOAD_WRITE_REFERENCE=1 cargo test --test web_reference");
    }
    want
}

#[test]
fn demo_reference_is_up_to_date() {
    let t = trial(&fixture("demo-child"));
    let r = run(&t, None);
    let s = kneeload::report::summary(&r, 0.0);
    let got = reference::reference(&r, &s);
    let want = up_to_date("tests/data/demo-reference.json", &got, "reference");
    // The reference holds what it claims.
    assert_eq!(want["frames"].as_u64().unwrap() as usize, r.frames.len());
    assert_eq!(want["per_frame"].as_array().unwrap().len(), r.frames.len().div_ceil(reference::STRIDE));
}

#[test]
fn demo_reference_with_the_patellar_tendon_is_up_to_date() {
    // The same numbers with settings.patella = "tendon" (tests/web.rs runs it in the browser).
    let mut t = trial(&fixture("demo-child"));
    t.description.settings.patella = kneeload::settings::PatellaMechanism::Tendon;
    let r = run(&t, None);
    let s = kneeload::report::summary(&r, 0.0);
    let want = up_to_date("tests/data/demo-reference-tendon.json", &reference::reference(&r, &s), "reference (tendon)");
    assert_eq!(want["frames"].as_u64().unwrap() as usize, r.frames.len());
}

#[test]
fn quick_demo_is_the_fixture_subset() {
    // The page's "Load demo child" generates the joint-kinetics trial only: the same bytes.
    let files = kneeload::demo::generate_kinetics_trial().unwrap();
    assert_eq!(files.keys().map(String::as_str).collect::<Vec<_>>(), ["README.md", "emg.txt", "kinetics.txt", "kneeload.json", "motion.txt", "static.txt"]);
    for (name, text) in files {
        let committed = std::fs::read_to_string(fixture("demo-child").join(&name)).unwrap();
        assert!(committed == text, "fixtures/demo-child/{name} differs from generate_kinetics_trial()");
    }
}

#[test]
fn analyses_reference_is_up_to_date() {
    // The page's analyses (tests/web_analyses.rs checks the wasm bindings against this file).
    let t = trial(&fixture("demo-child"));
    let got = reference::analyses_reference(&t, &kneeload::model::database::Database::default_database());
    let want = up_to_date("tests/data/demo-analyses-reference.json", &got, "analyses");
    // What the reference claims: the demo's five repetitions, sEMG channels, a what-if that changes the right knee.
    assert_eq!(want["table_3_2"].as_array().unwrap().len(), 15);
    assert!(want["emg_agreement"].as_array().unwrap().len() > 1);
    let peaks = want["whatif"]["peaks"].as_array().unwrap();
    assert!(peaks.iter().any(|p| p["side"] == "right" && p["outcome"] == "knee_total_bw" && p["baseline"] != p["modified"]));
}
