//! The catalogue of bad inputs (`tests/bad_inputs/`), natively: every case run as the CLI would
//! (`load_trial`, `pipeline::run`, the what-if path), each under a wall-time guard; every
//! failing case is reported, then the test fails.

mod catalogue;
mod common;

use catalogue::Base;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

/// The cap on one case (a hang, not a speed check).
const CASE_LIMIT: Duration = Duration::from_secs(120);

#[test]
fn every_catalogued_bad_input_has_its_outcome() {
    let cases = catalogue::cases();
    assert!(cases.len() >= 100, "the catalogue has {} cases; issue 9 asks for at least 100", cases.len());
    let mut seen = std::collections::BTreeSet::new();
    for (_, c) in &cases {
        assert!(seen.insert(c.name.clone()), "two cases are named \"{}\"", c.name);
    }
    let demo = |n: &str| std::fs::read_to_string(common::fixture("demo-child").join(n)).unwrap();
    let mut bases: BTreeMap<String, Arc<(Base, Option<String>)>> = BTreeMap::new();
    let mut failures = Vec::new();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut any_failed_bases = Vec::new();
    for (file, case) in cases {
        let base = bases
            .entry(case.base.clone())
            .or_insert_with(|| {
                let b = catalogue::base(&case.base, &demo);
                let csv = catalogue::base_csv(&b);
                if let Err(e) = &csv {
                    any_failed_bases.push(format!("base {}: {e}", case.base));
                }
                Arc::new((b, csv.ok()))
            })
            .clone();
        let (name, expect) = (case.name.clone(), case.expect);
        let outcome = common::within(CASE_LIMIT, move || {
            let got = catalogue::run(&case, &base.0)?;
            catalogue::check(&case, &base.0, &got, base.1.as_deref())
        });
        let verdict = match outcome {
            common::Guarded::Done(Ok(())) => None,
            common::Guarded::Done(Err(e)) => Some(e),
            common::Guarded::Panicked(p) => Some(format!("panicked: {p}")),
            common::Guarded::TimedOut => Some(format!("did not finish within {} s", CASE_LIMIT.as_secs())),
        };
        *counts.entry(format!("{expect:?}").to_lowercase()).or_default() += 1;
        if let Some(v) = verdict {
            failures.push(format!("{file}: \"{name}\" (expected {expect:?}): {v}"));
        }
    }
    println!("catalogue cases by expected outcome: {counts:?}");
    assert!(any_failed_bases.is_empty(), "{any_failed_bases:#?}");
    assert!(failures.is_empty(), "{} catalogue case(s) failed:\n{}", failures.len(), failures.join("\n"));
}
