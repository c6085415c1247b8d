#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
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

/// The filter design's own errors, which the range and Nyquist checks normally pre-empt, still
/// name the setting and the data (a library caller's settings, a rate no file states).
#[test]
fn butterworth_errors_name_their_setting_and_data() {
    use kneeload::dynamics::filter::ZeroLagFilter;
    use kneeload::settings::{ButterworthSettings, CutoffConvention, check_below_nyquist};
    let named = |s: ButterworthSettings, rate: f64| {
        ZeroLagFilter::for_setting(s, rate, "settings.marker_filter", "motion.txt", "motion.rate_hz").unwrap_err().to_string()
    };
    assert_eq!(
        named(ButterworthSettings::low_pass(0, 6.0), 100.0),
        "settings.marker_filter: Butterworth filter for motion.txt at 100 Hz (motion.rate_hz): order 0 must be between 1 and 20"
    );
    assert_eq!(
        named(ButterworthSettings::low_pass(2, 6.0), 0.0),
        "settings.marker_filter: Butterworth filter for motion.txt at 0 Hz (motion.rate_hz): sampling rate 0 Hz must be positive"
    );
    assert_eq!(
        named(ButterworthSettings::low_pass(2, 50.0), 100.0),
        "settings.marker_filter: Butterworth filter for motion.txt at 100 Hz \
         (motion.rate_hz): cutoff 50 Hz must be between 0 and the Nyquist frequency 50 Hz"
    );
    assert_eq!(
        named(ButterworthSettings::emg_band_pass().with_cutoff(CutoffConvention::DoublePassCorrected), 1000.0),
        "settings.marker_filter: Butterworth filter for motion.txt at 1000 Hz (motion.rate_hz): \
         the double-pass cutoff correction is defined here for low- and high-pass filters only"
    );
    assert!(
        ZeroLagFilter::for_setting(ButterworthSettings::markers(), 100.0, "settings.marker_filter", "motion.txt", "motion.rate_hz").is_ok()
    );
    // Found by the fuzzer: a motion rate of 1e17 Hz made sci-rs panic; 1e9 Hz gave a DC gain of 1.14.
    for rate in [1e9, 1e17, 1e300] {
        let e = named(ButterworthSettings::markers(), rate);
        assert!(
            e.starts_with(&format!(
                "settings.marker_filter: Butterworth filter for motion.txt at {} Hz \
                 (motion.rate_hz): cutoff 6 Hz is less than 1e-5 of the Nyquist frequency",
                kneeload::settings::number(rate)
            )),
            "{e}"
        );
        assert!(e.ends_with("too narrow to design in double precision (check the sampling rate)"), "{e}");
    }
    assert!(
        ZeroLagFilter::for_setting(ButterworthSettings::markers(), 1e6, "settings.marker_filter", "motion.txt", "motion.rate_hz").is_ok()
    );
    assert_eq!(
        check_below_nyquist("settings.analysis.emg.band_pass.band.band_pass.low_hz", 40.0, -1000.0, "emg.txt").unwrap_err().to_string(),
        "settings.analysis.emg.band_pass.band.band_pass.low_hz: cannot filter \
         emg.txt: its sampling rate is -1000 Hz (expected a positive number of Hz)"
    );
}

/// A database file with a BOM reads as without; the page's custom what-if (`move_attachment`)
/// gets the what-if file's checks.
#[test]
fn database_bom_and_the_pages_custom_whatif() {
    use kneeload::analysis::whatif;
    use kneeload::anatomy::Side;
    use kneeload::model::database::{DEFAULT_DATABASE_JSON, Database};
    let db = Database::default_database();
    assert_eq!(Database::from_json(&format!("\u{feff}{DEFAULT_DATABASE_JSON}"), "db.json").unwrap(), db);
    let e = whatif::move_attachment(&db, "quadriceps tendon", &[Side::Right], [60.0, 0.0, 0.0]).unwrap_err().to_string();
    assert_eq!(e, "what-if: changes[0].displacement_mm: [60, 0, 0] is 60 mm long; expected at most 50 mm");
    let e = whatif::move_attachment(&db, "quadriceps tendon", &[Side::Left, Side::Left], [6.0, 0.0, 0.0]).unwrap_err().to_string();
    assert_eq!(e, "what-if: sides[1]: the left leg is listed twice (also sides[0]); list each leg once");
    let e = whatif::move_attachment(&db, "quadriceps tendon", &[Side::Left], [0.0, 0.0, 0.0]).unwrap_err().to_string();
    assert_eq!(
        e,
        "what-if: changes[0].displacement_mm: [0, 0, 0] moves the attachment onto itself (expected a displacement other than zero)"
    );
    let e = whatif::move_attachment(&db, "gastrocnemius", &[Side::Left], [5.0, 0.0, 0.0]).unwrap_err().to_string();
    assert_eq!(
        e,
        "what-if: \"gastrocnemius\" is neither a muscle nor a distal attachment site of the database \
         (did you mean \"gastrocnemius lateral\", \"gastrocnemius medial\", \"gastrocnemii\"?)"
    );
}
