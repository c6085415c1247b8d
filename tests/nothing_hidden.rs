//! Nothing hidden (issue 8 §4): the optimisation ladder says why it found no optimum; times
//! are written at full precision.

mod common;

use common::{fixture, run, trial};
use kneeload::optimise::{LegSolver, QpProblem, Relaxation, SolverSettings};
use kneeload::report;

/// frames.csv as a header and rows of cells.
fn table(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|rec| rec.unwrap().iter().map(str::to_string).collect()).collect();
    (header, rows)
}

/// What the solvers say on a problem whose moments are NaN (fast, reserve and Clarabel, in the
/// order the ladder tries them).
const NAN_FAILURE: &str = "fast solver: non-finite data or non-positive weight; reserve solver: non-finite data, infinite bounds, or a variable without quadratic or cubic cost; clarabel: non-finite data or a negative (non-convex) cost coefficient";

#[test]
fn the_ladder_says_why_it_found_no_optimum() {
    let mut p = QpProblem::new(1, 2);
    p.a.copy_from_slice(&[40.0, -25.0]);
    p.b[0] = f64::NAN;
    let s = LegSolver::new(1, 2).solve(&p, &SolverSettings::default());
    assert!(!s.optimal && s.relaxation == Relaxation::Reserve);
    assert_eq!(s.failure.as_deref(), Some(NAN_FAILURE));
    // An optimum has no failure.
    p.b[0] = 10.0;
    let s = LegSolver::new(1, 2).solve(&p, &SolverSettings::default());
    assert!(s.optimal && s.failure.is_none(), "{s:?}");
}

#[test]
fn times_are_written_at_full_precision() {
    assert_eq!(kneeload::io::exact(1.0 / 120.0), "0.008333333333333333");
    assert_eq!(kneeload::io::exact(1.0 / 60.0), "0.016666666666666666");
    assert_eq!(kneeload::io::exact(0.0), "0");
    assert_eq!(kneeload::io::exact(-0.0), "0");
    assert_eq!(kneeload::io::exact(2.5), "2.5");
    assert_eq!(kneeload::io::exact(f64::NAN), "");
    let t = trial(&fixture("demo-child"));
    let r = run(&t, None);
    for csv in [report::frames_csv(&r), report::muscles_csv(&r)] {
        let (header, rows) = table(&csv);
        assert_eq!(header[0], "time_s");
        assert_eq!(rows.len(), r.time.len());
        for (row, t) in rows.iter().zip(&r.time) {
            assert_eq!(row[0].parse::<f64>().unwrap(), *t, "{}", row[0]);
            assert_eq!(row[0], format!("{t}"));
        }
    }
}
