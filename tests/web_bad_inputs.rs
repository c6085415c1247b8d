//! The catalogue of bad inputs (`tests/bad_inputs/`) through the library compiled to wasm, in
//! headless Chrome (`wasm-bindgen-test`, run by `bash build.sh test`): every case has the same
//! outcome and message as natively (`tests/bad_inputs.rs`). No wall-time guard here (the
//! browser has no threads to guard with); the native runner caps every case.
#![cfg(target_arch = "wasm32")]

mod catalogue;
mod web_fixture;

use std::collections::BTreeMap;
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen_test]
fn every_catalogued_bad_input_has_its_outcome_in_wasm() {
    let cases = catalogue::cases();
    assert!(cases.len() >= 100, "the catalogue has {} cases", cases.len());
    let demo = |n: &str| web_fixture::fixture_text(n).to_string();
    let mut bases: BTreeMap<String, (catalogue::Base, Option<String>)> = BTreeMap::new();
    let mut failures = Vec::new();
    for (file, case) in &cases {
        let (base, csv) = bases.entry(case.base.clone()).or_insert_with(|| {
            let b = catalogue::base(&case.base, &demo);
            let csv = catalogue::base_csv(&b).unwrap_or_else(|e| panic!("base {}: {e}", case.base));
            (b, Some(csv))
        });
        let verdict = catalogue::run(case, base).and_then(|got| catalogue::check(case, base, &got, csv.as_deref()));
        if let Err(e) = verdict {
            failures.push(format!("{file}: \"{}\" (expected {:?}): {e}", case.name, case.expect));
        }
    }
    assert!(failures.is_empty(), "{} of {} catalogue case(s) failed in wasm:\n{}", failures.len(), cases.len(), failures.join("\n"));
}
