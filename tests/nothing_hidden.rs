//! Nothing hidden (issue 8 §4): the optimisation ladder says why it found no optimum.

use kneeload::optimise::{LegSolver, QpProblem, Relaxation, SolverSettings};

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
