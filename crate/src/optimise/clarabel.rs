//! Reference solver: Clarabel 0.11.1 (interior point) on the same problem, in activation units,
//! for every cost [`QpProblem`] carries: `Σ_i (c_i q_i + w_i q_i² + d_i |q_i|³)` (the criteria of
//! [`super::CostFunction`]: QPs, LPs, and the cubic one as a conic program).
//!
//! Standard form `min ½ xᵀ P x + cᵀ x`, `G x + s = h`, `s ∈ K`, with `x = (q, t)`:
//!
//! * `P = 2 diag(w)` on `q` (upper triangle; zero entries omitted, so an LP has `P = 0`);
//!   `c = (linear, d_i for each t_j)`;
//! * `m` rows `A q + s = b`, `s ∈ {0}` (a `ZeroConeT`), plus `q_i + s = l_i` for a variable whose
//!   bounds coincide;
//! * `-q_i + s = -l_i` and `q_i + s = u_i` for every finite bound, `s >= 0` (a `NonnegativeConeT`).
//!   Infinite bounds (reserve moments) get no row;
//! * for every variable with a cubic term, an epigraph variable `t_j` and three rows with
//!   `s = (t_j, 1, q_i) ∈ K_pow(1/3)` (a `PowerConeT(1/3)`: `x^α y^(1-α) >= |z|`, `x, y >= 0`),
//!   i.e. `t_j >= |q_i|³`, which equals `q_i³` on the activations' box `[0, 1]`; at the optimum
//!   `t_j = |q_i|³`, so `d_i t_j` is the cubic cost.
//!
//! Clarabel's dual `z` of the moment rows gives the multipliers `λ = -z[..m]` in the convention of
//! [`super::fast`] (`φ_i'(q_i) = (Aᵀλ)_i` for free variables, `φ_i` variable `i`'s cost).
//!
//! # Settings ([`clarabel_settings`])
//!
//! Gap and feasibility tolerances [`TOLERANCE`] = 1e-12 instead of Clarabel's 1e-8, because the
//! comparison needs activations equal to the exact solver's to 1e-6 relative on every frame.
//! Measured on 4000 realistic frames (n = 42, m = 5, bounds from activation dynamics at 200 Hz),
//! worst `|q_clarabel - q_exact| / max(1, |q_exact|)` of Clarabel's own answer:
//!
//! | tolerance | worst relative difference | status |
//! |-----------|---------------------------|--------|
//! | 1e-8 (default) | 4e-5 | `Solved` |
//! | 1e-10 | 5e-6 | `Solved` |
//! | 1e-12 (used) | 4e-7 | `Solved`, 13-22 iterations |
//! | 1e-14 | 3e-4 | `AlmostSolved` on 99 % of frames (stalls at rounding) |
//!
//! The interior point approaches active bounds only like the square root of its gap, which is
//! where the differences come from; the moment rows themselves it meets to ~1e-13 N·m at 1e-12.
//! Infeasibility tolerances stay at Clarabel's 1e-8 ([`INFEASIBILITY_TOLERANCE`]). Presolve stays
//! on: a new Clarabel solver is set up per call, so the data-update API (which needs
//! `presolve_enable = false`) is not used; `verbose(false)`.
//!
//! # Polish
//!
//! Clarabel alone reaches a moment residual far below 1e-9 N·m (worst 2.3e-13 N·m on the frames
//! above), so polish is not needed for the moment balance of ordinary frames. It is kept because
//! it brings the agreement with the exact solver from ~4e-7 to ~1e-14 (a margin of 1e-6 to 2.5
//! would otherwise be thin), and because on the ladder's reserve frames it is needed:
//!
//! * variables within [`POLISH_ACTIVE`] of a bound are fixed there, the reduced
//!   equality-constrained problem `min Σ_F φ_i(q_i)`, `A_F q_F = b - A_B q_B` is solved
//!   (`m × m` Cholesky; exactly in one step for quadratic costs, by Newton's method from
//!   Clarabel's point for cubic ones, by the smallest moment correction for linear ones, see
//!   [`POLISH_PROXIMAL`]), then `q_F` is refined twice on the moment residual (with reserve
//!   multipliers of 1e6 per N·m, `q_F = (A_Fᵀλ) / 2w` alone is a small difference of large terms
//!   and missed the moments by up to 1e-7 N·m);
//! * free variables that leave the box are fixed and fixed ones whose bound multiplier has the
//!   wrong sign (`φ'(q) - Aᵀλ`) are freed, at most [`POLISH_ROUNDS`] rounds (Clarabel leaves
//!   weakly active bounds up to ~2e-7 away and some inactive ones within 3e-8, so no single
//!   threshold classifies all); a cubic term's Newton iteration approaches a bound where its
//!   curvature vanishes only linearly, so it counts as at the bound within [`POLISH_ACTIVE`], and
//!   a freed one starts from the minimiser of its Lagrangian term;
//! * the result is accepted only if it stays inside the box, does not raise the cost beyond
//!   rounding (and beyond `2 Σ |λ_k| |residual_k|`, by which Clarabel's slightly infeasible point
//!   may undercut the optimum) and does not worsen the residual.
//!
//! Polish was accepted on all but 1 of 20000 realistic frames. On 3229 reserve frames (rung 3, in
//! `n + m` variables with scaled reserves) Clarabel with polish was optimal on 3213, within 8e-9
//! of the fast solver (before the refinement and a sign test relative to `Σ_k |a_ki λ_k|`, 92
//! failed). If polish is rejected, Clarabel's answer clipped to the box is kept, with its own
//! residual.
//!
//! # The other criteria (measured on the demo child's 4602 leg QPs, release)
//!
//! * Linear (`sum_forces`, `sum_stresses`): `Solved` in 12-17 iterations (median 12-13), polish
//!   accepted on all, exactly 5 muscles strictly between their bounds on every frame (a vertex);
//!   polish moves Clarabel's activations by at most 1.2e-10 and takes the residual from at most
//!   7.6e-14 to 1.1e-14 N·m.
//! * Cubic (`cubed_stresses`): at [`TOLERANCE`] Clarabel needs 42 iterations (median; measured
//!   with its default step settings) and ends `AlmostSolved` on about half the frames; so a first
//!   attempt runs at [`CONIC_FIRST_TOLERANCE`] (1e-8, with [`CONIC_MIN_SWITCH_STEP`]: `Solved` in
//!   20, at most 26, moments met to 1.4e-9 N·m,
//!   activations within 1.1e-4 of the optimum), and polish finds the optimum from its active set
//!   by Newton's method (verified: free columns of full rank, every bound multiplier's sign
//!   right; moments to 1.4e-14 N·m). Verified on all 4602; a problem where it is not is solved
//!   again at [`TOLERANCE`].
//! * Cubic reserve problems (rung 3; random real-shape legs beyond capacity by 0.5 to 50 N·m):
//!   there the reserves' cost `ρ r²` (up to 1e7) dwarfs the muscles'. With Clarabel's default
//!   step settings it stalled (`InsufficientProgress`, or `AlmostSolved` 4e-5 N·m off with
//!   polish rejected) on 7 of 300, with [`CONIC_MIN_SWITCH_STEP`] on none; should it fail, the
//!   ladder uses the primal [`super::fast::ReserveSolver`] (see [`super::LegSolver`]).
//!
//! # Limits
//!
//! Within ~1e-6 N·m of the muscles' capacity Clarabel may stop with a moment residual of 1e-10 to
//! 1e-7 N·m (reported as [`QpStatus::Failed`] when above `tolerance_nm`), and it often runs out of
//! iterations instead of proving infeasibility for moments beyond capacity by less than ~1e-3 N·m.
//! On 0.5 % of reserve frames it stalls (`InsufficientProgress`, `MaxIterations`).

// Index loops mirror the formulas (rows k, variables i) in this numerical code.
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, PowerConeT, SolverStatus, SupportedConeT, ZeroConeT,
};

use super::polish::{Attempt, active_set_rounds};
use super::{QpProblem, QpStatus};
use crate::settings::SolverSettings;

/// Clarabel's gap (absolute and relative) and feasibility tolerances (see the module documentation).
pub const TOLERANCE: f64 = 1e-12;

/// Clarabel's gap and feasibility tolerances in the first attempt at a problem with cubic terms
/// (power cones), Clarabel's default: polish needs only the active set from it, and at
/// [`TOLERANCE`] Clarabel takes about twice the iterations (median 42 instead of 20 on the demo's
/// frames) and ends `AlmostSolved` on half of them.
pub const CONIC_FIRST_TOLERANCE: f64 = 1e-8;

/// Clarabel's `min_switch_step_length` for problems with power cones, instead of its 0.1: the
/// interior point keeps its primal-dual scaling of the (non-symmetric) cones down to steps of
/// this length before falling back to the dual scaling. With 0.1 Clarabel stalled
/// (`InsufficientProgress`) on 1 of the demo's 4602 cubic frames (a feasible one, which the
/// ladder would then flag as relaxed) and on 7 of 300 real-shape reserve frames; with 1e-3 on
/// none, in as many iterations (median 20, at most 26 on the demo).
pub const CONIC_MIN_SWITCH_STEP: f64 = 1e-3;

/// Clarabel's infeasibility tolerances (absolute and relative), its default: tightening them
/// only delays the certificate (at 1e-12 Clarabel ran out of iterations on most problems
/// infeasible by 1e-3 N·m instead of reporting them).
pub const INFEASIBILITY_TOLERANCE: f64 = 1e-8;

/// Clarabel iteration limit (feasible frames take 11-22 iterations).
pub const MAX_ITERATIONS: u32 = 200;

/// Polish: a variable within this distance (activation units) of a bound starts fixed at it
/// (the correction rounds then fix or free the few it misclassifies).
pub const POLISH_ACTIVE: f64 = 1e-7;

/// Most active-set corrections polish makes (fix variables that leave the box, free fixed ones
/// whose bound multiplier has the wrong sign) before giving up.
pub const POLISH_ROUNDS: usize = 4;

/// Tolerance on a bound multiplier's sign in polish, relative to `1 + Σ_k |a_ki λ_k|`.
pub const POLISH_SIGN: f64 = 1e-9;

/// Polish is not refused for a residual below this (N·m) that is merely a rounding step above
/// Clarabel's own.
pub const POLISH_RESIDUAL_FLOOR: f64 = 1e-12;

/// Curvature polish gives a free variable whose cost is linear (no curvature of its own), in
/// cost per unit activation squared: the reduced step is then the smallest correction, in this
/// metric, that meets the moments. Its size does not matter where the free columns are
/// independent (the free variables are then fixed by the moments alone, a vertex); on a
/// non-unique optimal face (ties, more free variables than rows) the point moves by
/// `(Aᵀλ - c) / POLISH_PROXIMAL`, which is zero on that face up to Clarabel's dual residual. 1 is
/// the order of the normalised cost coefficients ([`super::CostFunction`]).
pub const POLISH_PROXIMAL: f64 = 1.0;

/// Newton steps polish takes at most on the reduced system when a free variable has a cubic cost
/// (from Clarabel's point it converges quadratically, in 2 to 4 steps).
pub const POLISH_NEWTON_STEPS: usize = 20;

/// Polish's Newton iteration stops when no free activation moves by more than this.
pub const POLISH_NEWTON_CONVERGED: f64 = 1e-14;

/// Smallest curvature polish uses for a cubic term, times its coefficient `d`: `6 d |q|` at
/// `|q|` = [`POLISH_ACTIVE`] (a free variable is at least that far from a bound at 0). Keeps the
/// step finite at `q = 0` and the reduced system's conditioning bounded.
pub const POLISH_CURVATURE_FLOOR: f64 = 6e-7;

/// The Clarabel settings used, documented:
///
/// * `verbose(false)`: the library prints nothing;
/// * `max_iter` = [`MAX_ITERATIONS`];
/// * `tol_gap_abs`, `tol_gap_rel`, `tol_feas`, `tol_infeas_abs`, `tol_infeas_rel` = [`TOLERANCE`]
///   (see the module documentation for why);
/// * everything else Clarabel's default (equilibration on, presolve on, direct LDLᵀ, iterative
///   refinement, reduced-accuracy fallbacks `AlmostSolved` / `AlmostPrimalInfeasible`).
///
/// Problems with cubic terms (power cones) change two of them in [`ClarabelSolver::solve`]: the
/// gap and feasibility tolerances of the first attempt ([`CONIC_FIRST_TOLERANCE`]) and
/// `min_switch_step_length` ([`CONIC_MIN_SWITCH_STEP`]).
pub fn clarabel_settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(MAX_ITERATIONS)
        .tol_gap_abs(TOLERANCE)
        .tol_gap_rel(TOLERANCE)
        .tol_feas(TOLERANCE)
        .tol_infeas_abs(INFEASIBILITY_TOLERANCE)
        .tol_infeas_rel(INFEASIBILITY_TOLERANCE)
        .build()
        .expect("valid Clarabel settings")
}

/// Whether polish ran and what it did, for the last solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Polish {
    /// Not attempted (Clarabel reported no solution).
    NotRun,
    /// The polished point was accepted.
    Accepted,
    /// The polished point failed a check; Clarabel's own answer was kept.
    Rejected,
}

/// Clarabel-based solver for one leg's QP (keeps its last answer; no warm start: Clarabel has
/// none).
#[derive(Clone, Debug)]
pub struct ClarabelSolver {
    m: usize,
    n: usize,
    q: Vec<f64>,
    raw_q: Vec<f64>,
    lambda: Vec<f64>,
    iterations: usize,
    residual: f64,
    raw_residual: f64,
    polish: Polish,
    status: SolverStatus,
}

impl ClarabelSolver {
    /// A solver for problems of `m` rows and `n` variables.
    pub fn new(m: usize, n: usize) -> Self {
        ClarabelSolver {
            m,
            n,
            q: vec![0.0; n],
            raw_q: vec![0.0; n],
            lambda: vec![0.0; m],
            iterations: 0,
            residual: f64::NAN,
            raw_residual: f64::NAN,
            polish: Polish::NotRun,
            status: SolverStatus::Unsolved,
        }
    }

    /// Activations of the last solve (meaningful after [`QpStatus::Optimal`]); inside the box.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Multipliers of the moment rows, cost per N·m, same convention as the fast solver.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// Clarabel iterations of the last solve (both attempts, for a cubic cost that needed two).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Max moment residual `|A q - b|` of the returned activations, N·m.
    pub fn residual_nm(&self) -> f64 {
        self.residual
    }

    /// Clarabel's own activations of the last solve, before polish (clipped to the box).
    pub fn raw_q(&self) -> &[f64] {
        &self.raw_q
    }

    /// What polish did in the last solve.
    pub fn polish(&self) -> Polish {
        self.polish
    }

    /// Solve `p` (of this solver's size), with any of [`QpProblem`]'s costs: diagonal quadratic,
    /// linear, cubic (power cones) or a mix. `settings.tolerance_nm` is the moment residual an
    /// answer must reach to be [`QpStatus::Optimal`]; Clarabel's own tolerances are
    /// [`clarabel_settings`]. `PrimalInfeasible` / `AlmostPrimalInfeasible` (and an empty box) map
    /// to [`QpStatus::Infeasible`]; anything else without a solution within tolerance (non-finite
    /// data, a negative quadratic or cubic coefficient, an unbounded linear cost) to
    /// [`QpStatus::Failed`].
    ///
    /// # Panics
    /// If `p`'s dimensions differ from the solver's.
    pub fn solve(&mut self, p: &QpProblem, settings: &SolverSettings) -> QpStatus {
        let (m, n) = (self.m, self.n);
        p.assert_dims(m, n);
        self.iterations = 0;
        self.residual = f64::NAN;
        self.raw_residual = f64::NAN;
        self.polish = Polish::NotRun;
        self.status = SolverStatus::Unsolved;
        if p.lower.iter().zip(&p.upper).any(|(l, u)| l > u) {
            return QpStatus::Infeasible;
        }
        let finite = p.a.iter().chain(&p.b).chain(&p.linear).all(|x| x.is_finite())
            && p.w.iter().chain(&p.cubic).all(|x| *x >= 0.0 && x.is_finite());
        if !finite || p.lower.iter().chain(&p.upper).any(|x| x.is_nan()) {
            return QpStatus::Failed("clarabel: non-finite data or a negative (non-convex) cost coefficient".into());
        }

        // Variables: q, then one epigraph variable t_j >= |q_i|³ per cubic term.
        let cubic: Vec<usize> = (0..n).filter(|&i| p.cubic[i] > 0.0).collect();
        let nx = n + cubic.len();
        // Rows: m moment rows and fixed variables (zero cone), then lower and upper bounds
        // (nonnegative cone), then three rows (t_j, 1, q_i) per power cone.
        let fixed: Vec<usize> = (0..n).filter(|&i| p.lower[i] == p.upper[i]).collect();
        let lower: Vec<usize> = (0..n).filter(|&i| p.lower[i] < p.upper[i] && p.lower[i].is_finite()).collect();
        let upper: Vec<usize> = (0..n).filter(|&i| p.lower[i] < p.upper[i] && p.upper[i].is_finite()).collect();
        let n_eq = m + fixed.len();
        let n_box = lower.len() + upper.len();
        let pow0 = n_eq + n_box;
        let rows = pow0 + 3 * cubic.len();
        let mut row_of = vec![[usize::MAX; 4]; n]; // fixed, lower, upper, power-cone z row of each variable
        let mut h = Vec::with_capacity(rows);
        h.extend_from_slice(&p.b);
        for (r, &i) in fixed.iter().enumerate() {
            row_of[i][0] = m + r;
            h.push(p.lower[i]);
        }
        for (r, &i) in lower.iter().enumerate() {
            row_of[i][1] = n_eq + r;
            h.push(-p.lower[i]);
        }
        for (r, &i) in upper.iter().enumerate() {
            row_of[i][2] = n_eq + lower.len() + r;
            h.push(p.upper[i]);
        }
        for (j, &i) in cubic.iter().enumerate() {
            row_of[i][3] = pow0 + 3 * j + 2;
            h.extend_from_slice(&[0.0, 1.0, 0.0]);
        }
        // G by columns, rows ascending; the cone rows read s = h - G x = (t_j, 1, q_i).
        let mut colptr = Vec::with_capacity(nx + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for i in 0..n {
            for k in 0..m {
                let a = p.a[k * n + i];
                if a != 0.0 {
                    rowval.push(k);
                    nzval.push(a);
                }
            }
            for (slot, sign) in [(0, 1.0), (1, -1.0), (2, 1.0), (3, -1.0)] {
                if row_of[i][slot] != usize::MAX {
                    rowval.push(row_of[i][slot]);
                    nzval.push(sign);
                }
            }
            colptr.push(rowval.len());
        }
        for j in 0..cubic.len() {
            rowval.push(pow0 + 3 * j);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        let g = CscMatrix::new(rows, nx, colptr, rowval, nzval);
        // P = 2 diag(w) on q (zero entries left out: a linear cost has an empty P).
        let mut pcol = Vec::with_capacity(nx + 1);
        let mut prow = Vec::new();
        let mut pval = Vec::new();
        pcol.push(0);
        for i in 0..nx {
            if i < n && p.w[i] > 0.0 {
                prow.push(i);
                pval.push(2.0 * p.w[i]);
            }
            pcol.push(prow.len());
        }
        let pm = CscMatrix::new(nx, nx, pcol, prow, pval);
        let mut c = p.linear.clone();
        c.extend(cubic.iter().map(|&i| p.cubic[i]));
        let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n_eq)];
        if n_box > 0 {
            cones.push(NonnegativeConeT(n_box));
        }
        cones.extend(cubic.iter().map(|_| PowerConeT(1.0 / 3.0)));
        // The cubic program first at Clarabel's default accuracy: polish then finds the exact
        // optimum from its active set and verifies it (KKT), at half the interior-point
        // iterations; only if that fails, again at the full accuracy (see the module docs).
        let stages: &[f64] = if cubic.is_empty() { &[TOLERANCE] } else { &[CONIC_FIRST_TOLERANCE, TOLERANCE] };
        self.iterations = 0;
        let mut status = QpStatus::Failed("clarabel: not run".into());
        for (stage, &tol) in stages.iter().enumerate() {
            let mut cs = clarabel_settings();
            (cs.tol_gap_abs, cs.tol_gap_rel, cs.tol_feas) = (tol, tol, tol);
            if !cubic.is_empty() {
                cs.min_switch_step_length = CONIC_MIN_SWITCH_STEP;
            }
            let mut solver = match DefaultSolver::new(&pm, &c, &g, &h, &cones, cs) {
                Ok(s) => s,
                Err(e) => return QpStatus::Failed(format!("clarabel: setup failed: {e}")),
            };
            solver.solve();
            let sol = &solver.solution;
            self.status = sol.status;
            self.iterations += sol.iterations as usize;
            let last = stage + 1 == stages.len();
            match sol.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {}
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => return QpStatus::Infeasible,
                other => {
                    status = QpStatus::Failed(format!("clarabel: {other:?} after {} iterations", sol.iterations));
                    if last {
                        return status;
                    }
                    continue;
                }
            }
            for i in 0..n {
                self.q[i] = sol.x[i].clamp(p.lower[i], p.upper[i]);
            }
            for k in 0..m {
                self.lambda[k] = -sol.z[k];
            }
            self.raw_q.copy_from_slice(&self.q);
            self.raw_residual = p.residual(&self.q, &[]);
            self.residual = self.raw_residual;
            let (accepted, verified) = self.polish_step(p);
            self.polish = if accepted { Polish::Accepted } else { Polish::Rejected };
            status = if self.residual <= settings.tolerance_nm {
                QpStatus::Optimal
            } else {
                QpStatus::Failed(format!(
                    "clarabel: {:?}, moment residual {:.3e} N·m above tolerance {:.1e} (polish {:?})",
                    sol.status, self.residual, settings.tolerance_nm, self.polish
                ))
            };
            if last || (verified && status == QpStatus::Optimal) {
                break;
            }
        }
        status
    }

    /// Active-set polish of `self.q` (see the module documentation). Returns whether accepted,
    /// and whether the accepted point is verified optimal: the free columns span the rows, so the
    /// multipliers are unique and every bound multiplier passed the sign test.
    fn polish_step(&mut self, p: &QpProblem) -> (bool, bool) {
        let n = self.n;
        if !self.q.iter().all(|x| x.is_finite()) {
            return (false, false);
        }
        // -1: fixed at lower, 1: fixed at upper, 0: free.
        let regime: Vec<i8> = (0..n)
            .map(|i| {
                if self.q[i] - p.lower[i] <= POLISH_ACTIVE {
                    -1
                } else if p.upper[i] - self.q[i] <= POLISH_ACTIVE {
                    1
                } else {
                    0
                }
            })
            .collect();
        let Attempt { q, lambda, settled, full_rank } = active_set_rounds(p, regime, self.q.clone());
        let inside = (0..n).all(|i| q[i] >= p.lower[i] && q[i] <= p.upper[i]);
        let (c_new, c_old) = (p.cost(&q), p.cost(&self.q));
        // Clarabel's point misses the moments by its residual, which can make its cost lower than
        // the optimum's by up to about Σ |λ_k| |residual_k|: allowed, besides rounding.
        let slack: f64 = (0..self.m)
            .map(|k| {
                let s: f64 = p.row(k).iter().zip(&self.q).map(|(a, x)| a * x).sum();
                2.0 * self.lambda[k].abs() * (s - p.b[k]).abs()
            })
            .sum();
        let residual = p.residual(&q, &[]);
        // Residual no worse than Clarabel's, up to rounding (both are ~1e-13 N·m when Clarabel's is good).
        let residual_ok = residual <= self.residual.max(POLISH_RESIDUAL_FLOOR);
        if settled && inside && c_new <= c_old + 1e-9 * (1.0 + c_old.abs()) + slack && residual_ok {
            self.q.copy_from_slice(&q);
            if full_rank {
                self.lambda.copy_from_slice(&lambda);
            }
            self.residual = residual;
            (true, full_rank)
        } else {
            (false, false)
        }
    }
}
