//! The fallback ladder of method.md §8 for one leg, with the solvers' workspaces and warm starts.

use super::clarabel::ClarabelSolver;
use super::fast::{FastSolver, ReserveSolver};
use super::{LegSolution, QpProblem, QpSolution, QpStatus, Relaxation};
use crate::settings::{SolverKind, SolverSettings};

/// Which problem of the ladder a solver call is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Given,
    Relaxed,
    Reserve,
}

/// Which solver produced rung 3's answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ReserveSource {
    Dual,
    Primal,
    Clarabel,
}

/// Outcome of one rung: solved (by which solver, in how many iterations), proven infeasible, or
/// undecided (every solver tried failed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rung {
    Solved(SolverKind, usize),
    Infeasible,
    Undecided,
}

/// Per-leg solver: runs the fallback ladder frame after frame, keeping the solvers' workspaces
/// and warm starts and the scratch problems of rungs 2 and 3, so a frame allocates only its
/// [`LegSolution`].
///
/// Rungs (method.md §8), each flagged in [`LegSolution::relaxation`]:
///
/// 1. the problem as given;
/// 2. if rung 1 is infeasible (or no solver could decide it): activation bounds replaced by
///    `[0, 1]` for this frame ([`Relaxation::ActivationBounds`]); skipped when the bounds already
///    are `[0, 1]` and rung 1 was proven infeasible;
/// 3. if rung 2 is infeasible too: bounds `[0, 1]` and a free reserve moment `r_k` on every row,
///    cost the muscles' (whatever the criterion) `+ reserve_weight Σ r_k²`, `A q + r = b`
///    ([`Relaxation::Reserve`]); always feasible.
///
/// The rungs are the same for every cost ([`super::CostFunction`]). With [`SolverKind::Fast`] and
/// a diagonal quadratic cost ([`QpProblem::is_diagonal_qp`]), rungs 1 and 2 use [`FastSolver`];
/// rung 3 uses [`FastSolver`] on the QP in `n + m` variables and, if that fails, [`ReserveSolver`]
/// (primal projected Newton:
/// on 3229 reserve frames of the real shape the first failed on 12, the second on 3, never both).
/// A rung they cannot finish ([`QpStatus::Failed`]) is handed to Clarabel, and
/// [`LegSolution::solver`] says which solver produced the answer. With [`SolverKind::Clarabel`],
/// or with a cost that has linear or cubic terms (whatever the setting), every rung is solved by
/// Clarabel (rung 3 as the problem in `n + m` variables). The one exception: if Clarabel fails on
/// rung 3 of a cost with cubic terms, [`ReserveSolver`] (which handles any strictly convex
/// separable cost) is tried, and [`LegSolution::solver`] says [`SolverKind::Fast`].
#[derive(Clone, Debug)]
pub struct LegSolver {
    m: usize,
    n: usize,
    fast: FastSolver,
    fast_relaxed: FastSolver,
    fast_reserve: FastSolver,
    reserve_fast: ReserveSolver,
    clarabel: ClarabelSolver,
    clarabel_reserve: ClarabelSolver,
    /// Rung 2's problem (also the box and data of rung 3).
    relaxed: QpProblem,
    /// Rung 3 as a QP in `n + m` variables: activations, then scaled reserves `s_k = √ρ r_k`
    /// (unit cost weight, column `e_k / √ρ`), so Clarabel's objective is well scaled.
    reserve: QpProblem,
    /// `√ρ` of the last rung 3.
    reserve_scale: f64,
    /// Solver of the last rung 3.
    reserve_source: ReserveSource,
}

impl LegSolver {
    /// A solver for a leg with `m` balanced moment rows and `n` muscles.
    pub fn new(m: usize, n: usize) -> Self {
        let mut reserve = QpProblem::new(m, n + m);
        for k in 0..m {
            reserve.lower[n + k] = f64::NEG_INFINITY;
            reserve.upper[n + k] = f64::INFINITY;
        }
        LegSolver {
            m,
            n,
            fast: FastSolver::new(m, n),
            fast_relaxed: FastSolver::new(m, n),
            fast_reserve: FastSolver::new(m, n + m),
            reserve_fast: ReserveSolver::new(m, n),
            clarabel: ClarabelSolver::new(m, n),
            clarabel_reserve: ClarabelSolver::new(m, n + m),
            relaxed: QpProblem::new(m, n),
            reserve,
            reserve_scale: 1.0,
            reserve_source: ReserveSource::Dual,
        }
    }

    /// Solve one frame of this leg through the ladder with `settings.solver` (Clarabel if the
    /// cost is not a diagonal quadratic).
    ///
    /// The result always balances the moments to the solver tolerance: either with muscles alone
    /// (rungs 1, 2) or with reserves (rung 3). Should every solver fail even on rung 3 (not
    /// observed with valid data; that problem is convex, bounded and always feasible), or the
    /// data be invalid (NaN), the result is `q = 0`, `r = b`, with [`LegSolution::optimal`] false
    /// and [`LegSolution::failure`] saying what each solver of rung 3 reported.
    ///
    /// # Panics
    /// If `p` is not `m × n` as given to [`LegSolver::new`].
    pub fn solve(&mut self, p: &QpProblem, settings: &SolverSettings) -> LegSolution {
        assert!(p.m == self.m && p.n == self.n, "problem is {}x{}, leg solver {}x{}", p.m, p.n, self.m, self.n);
        // The fast solvers handle diagonal quadratic costs only; anything else goes to Clarabel.
        // (Tested once here, where the fast solvers would repeat it; `has_linear_or_cubic_terms`
        // is branch-free: this runs on every frame.)
        let kind = if p.has_linear_or_cubic_terms() { SolverKind::Clarabel } else { settings.solver };
        let rung1 = self.rung(Step::Given, p, kind, settings);
        if let Rung::Solved(solver, iterations) = rung1 {
            return self.solution(Step::Given, p, solver, iterations);
        }
        self.relaxed.a.copy_from_slice(&p.a);
        self.relaxed.b.copy_from_slice(&p.b);
        self.relaxed.linear.copy_from_slice(&p.linear);
        self.relaxed.w.copy_from_slice(&p.w);
        self.relaxed.cubic.copy_from_slice(&p.cubic);
        self.relaxed.lower.fill(0.0);
        self.relaxed.upper.fill(1.0);
        // Rung 2 is pointless if the bounds already were [0, 1] and rung 1 is proven infeasible.
        let unit_box = p.lower.iter().all(|l| *l == 0.0) && p.upper.iter().all(|u| *u == 1.0);
        if !(unit_box && rung1 == Rung::Infeasible) {
            // Same moments as rung 1: its multipliers are the best start there is.
            if let Some(l) = self.fast.warm_start() {
                self.fast_relaxed.set_warm_start(l);
            }
            let relaxed = std::mem::replace(&mut self.relaxed, QpProblem::new(0, 0));
            let rung2 = self.rung(Step::Relaxed, &relaxed, kind, settings);
            self.relaxed = relaxed;
            if let Rung::Solved(solver, iterations) = rung2 {
                // The next frame's rung 1 has bounds from this answer: start it from here.
                if let Some(l) = self.fast_relaxed.warm_start() {
                    self.fast.set_warm_start(l);
                }
                return self.solution(Step::Relaxed, p, solver, iterations);
            }
        }
        match self.reserve_rung(kind, settings) {
            Ok((solver, iterations)) => self.solution(Step::Reserve, p, solver, iterations),
            Err(failure) => {
                let q = vec![0.0; self.n];
                let reserve = p.b.clone();
                LegSolution {
                    residual_nm: p.residual(&q, &reserve),
                    q,
                    reserve,
                    relaxation: Relaxation::Reserve,
                    solver: kind,
                    iterations: 0,
                    optimal: false,
                    failure: Some(failure),
                }
            }
        }
    }

    /// Solve `p` once with the chosen solver: no ladder, no hand-off (for comparing solvers on
    /// the same frames). The fast solver used is rung 1's, so it warm-starts from the previous
    /// call as in the pipeline.
    pub fn solve_with(&mut self, kind: SolverKind, p: &QpProblem, settings: &SolverSettings) -> QpSolution {
        let (status, q, lambda, residual_nm, iterations) = match kind {
            SolverKind::Fast => {
                let s = self.fast.solve(p, settings);
                (s, self.fast.q(), self.fast.lambda(), self.fast.residual_nm(), self.fast.iterations())
            }
            SolverKind::Clarabel => {
                let s = self.clarabel.solve(p, settings);
                (s, self.clarabel.q(), self.clarabel.lambda(), self.clarabel.residual_nm(), self.clarabel.iterations())
            }
        };
        QpSolution { status, q: q.to_vec(), lambda: lambda.to_vec(), residual_nm, iterations, solver: kind }
    }

    /// Rung 1 or 2 with solver `kind`, handing a fast failure to Clarabel.
    fn rung(&mut self, step: Step, p: &QpProblem, kind: SolverKind, settings: &SolverSettings) -> Rung {
        let fast = if step == Step::Given { &mut self.fast } else { &mut self.fast_relaxed };
        if kind == SolverKind::Fast {
            match fast.solve(p, settings) {
                QpStatus::Optimal => return Rung::Solved(SolverKind::Fast, fast.iterations()),
                QpStatus::Infeasible => return Rung::Infeasible,
                QpStatus::Failed(_) => {}
            }
        }
        match self.clarabel.solve(p, settings) {
            QpStatus::Optimal => {
                // Start the fast solver's next frame from Clarabel's multipliers.
                fast.set_warm_start(self.clarabel.lambda());
                Rung::Solved(SolverKind::Clarabel, self.clarabel.iterations())
            }
            QpStatus::Infeasible => Rung::Infeasible,
            QpStatus::Failed(_) => Rung::Undecided,
        }
    }

    /// Rung 3 on `self.relaxed`'s data with solver `kind`: with the fast solvers the dual one,
    /// then the primal one, then Clarabel. `Ok((solver, iterations))`, or what every solver tried
    /// said, in the order tried (`"fast solver: ...; reserve solver: ...; clarabel: ..."`).
    fn reserve_rung(&mut self, kind: SolverKind, settings: &SolverSettings) -> Result<(SolverKind, usize), String> {
        let (m, n) = (self.m, self.n);
        let nr = n + m;
        self.reserve_scale = settings.reserve_weight.sqrt();
        for k in 0..m {
            self.reserve.a[k * nr..k * nr + n].copy_from_slice(self.relaxed.row(k));
            self.reserve.a[k * nr + n + k] = 1.0 / self.reserve_scale;
        }
        self.reserve.b.copy_from_slice(&self.relaxed.b);
        // Muscles keep their cost; the scaled reserves cost s_k² (= ρ r_k²).
        self.reserve.linear[..n].copy_from_slice(&self.relaxed.linear);
        self.reserve.linear[n..].fill(0.0);
        self.reserve.w[..n].copy_from_slice(&self.relaxed.w);
        self.reserve.w[n..].fill(1.0);
        self.reserve.cubic[..n].copy_from_slice(&self.relaxed.cubic);
        self.reserve.cubic[n..].fill(0.0);
        // Only filled on the way to a failure (never seen with valid data).
        let mut failed: Vec<String> = Vec::new();
        if kind == SolverKind::Fast {
            match self.fast_reserve.solve(&self.reserve, settings) {
                QpStatus::Optimal => {
                    self.reserve_source = ReserveSource::Dual;
                    return Ok((SolverKind::Fast, self.fast_reserve.iterations()));
                }
                other => failed.push(failure_text(other, "fast solver")),
            }
            match self.reserve_fast.solve(&self.relaxed, settings.reserve_weight, settings) {
                QpStatus::Optimal => {
                    // Same multipliers λ = 2ρr in both formulations: the dual's next start.
                    self.fast_reserve.set_warm_start(self.reserve_fast.lambda());
                    self.reserve_source = ReserveSource::Primal;
                    return Ok((SolverKind::Fast, self.reserve_fast.iterations()));
                }
                other => failed.push(failure_text(other, "reserve solver")),
            }
        }
        match self.clarabel_reserve.solve(&self.reserve, settings) {
            QpStatus::Optimal => {
                self.fast_reserve.set_warm_start(self.clarabel_reserve.lambda());
                self.reserve_source = ReserveSource::Clarabel;
                return Ok((SolverKind::Clarabel, self.clarabel_reserve.iterations()));
            }
            // A cubic cost: on this badly scaled problem (the reserves' ρ r² dwarfs the muscles'
            // cost) Clarabel's power cones can stall (7 of 300 real-shape reserve frames with its
            // default step settings, none seen with CONIC_MIN_SWITCH_STEP); the primal projected
            // Newton solver takes any strictly convex separable cost.
            QpStatus::Failed(why) if self.relaxed.has_linear_or_cubic_terms() => {
                failed.push(why);
                match self.reserve_fast.solve(&self.relaxed, settings.reserve_weight, settings) {
                    QpStatus::Optimal => {
                        self.reserve_source = ReserveSource::Primal;
                        return Ok((SolverKind::Fast, self.reserve_fast.iterations()));
                    }
                    other => failed.push(failure_text(other, "reserve solver")),
                }
            }
            other => failed.push(failure_text(other, "clarabel")),
        }
        Err(failed.join("; "))
    }

    /// The leg solution of a solved rung.
    fn solution(&self, step: Step, p: &QpProblem, solver: SolverKind, iterations: usize) -> LegSolution {
        let n = self.n;
        let (q, reserve) = match (step, solver) {
            (Step::Given, SolverKind::Fast) => (self.fast.q().to_vec(), vec![0.0; self.m]),
            (Step::Relaxed, SolverKind::Fast) => (self.fast_relaxed.q().to_vec(), vec![0.0; self.m]),
            (Step::Reserve, _) => {
                let x = match self.reserve_source {
                    ReserveSource::Primal => return self.primal_reserve_solution(p, iterations),
                    ReserveSource::Dual => self.fast_reserve.q(),
                    ReserveSource::Clarabel => self.clarabel_reserve.q(),
                };
                (x[..n].to_vec(), x[n..].iter().map(|s| s / self.reserve_scale).collect())
            }
            (_, SolverKind::Clarabel) => (self.clarabel.q().to_vec(), vec![0.0; self.m]),
        };
        let relaxation = match step {
            Step::Given => Relaxation::None,
            Step::Relaxed => Relaxation::ActivationBounds,
            Step::Reserve => Relaxation::Reserve,
        };
        LegSolution { residual_nm: p.residual(&q, &reserve), q, reserve, relaxation, solver, iterations, optimal: true, failure: None }
    }

    /// The leg solution of rung 3 solved by [`ReserveSolver`].
    fn primal_reserve_solution(&self, p: &QpProblem, iterations: usize) -> LegSolution {
        let (q, reserve) = (self.reserve_fast.q().to_vec(), self.reserve_fast.reserve().to_vec());
        LegSolution {
            residual_nm: p.residual(&q, &reserve),
            q,
            reserve,
            relaxation: Relaxation::Reserve,
            solver: SolverKind::Fast,
            iterations,
            optimal: true,
            failure: None,
        }
    }
}

/// What a solver that did not reach an optimum on rung 3 said (its own message names it; an
/// infeasibility verdict on that always-feasible problem gets `who`).
fn failure_text(status: QpStatus, who: &str) -> String {
    match status {
        QpStatus::Failed(why) => why,
        QpStatus::Infeasible => format!("{who}: reported the reserve problem (always feasible) infeasible"),
        QpStatus::Optimal => format!("{who}: optimal"),
    }
}
