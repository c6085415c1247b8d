//! Per-frame static optimisation of one leg (method.md §8), in activation units.
//!
//! The problem data ([`QpProblem`]), the settings ([`SolverSettings`](crate::settings::SolverSettings)) and the solvers are kept
//! apart, as in Clarabel: the pipeline fills a problem per leg and frame, and a [`LegSolver`]
//! per leg runs the fallback ladder with the chosen solver ([`LegSolver::solve`]):
//!
//! 1. the problem as given (activation bounds from the previous frame);
//! 2. if infeasible: the activation bounds dropped for this frame (box `[0, 1]`);
//! 3. if still infeasible: reserve moments added on every balanced axis, with a heavy quadratic
//!    weight ([`SolverSettings::reserve_weight`](crate::settings::SolverSettings::reserve_weight)), which is always feasible.
//!
//! Every frame that needed step 2 or 3 is flagged in its [`LegSolution`].
//!
//! Solvers: [`fast::FastSolver`] (semismooth Newton on the `m` dual multipliers, exact, warm
//! started, one or two microseconds per solve), [`fast::ReserveSolver`] (primal projected Newton,
//! the fallback for step 3) and [`clarabel::ClarabelSolver`] (the reference, interior point, a few
//! hundred microseconds). [`LegSolver::solve_with`] runs the fast or the Clarabel solver on one
//! problem without the ladder, for comparisons.
//!
//! Variables are activations `q_i = f_i / f_max,i` in `[0, 1]`. The cost is separable,
//! `Σ_i (c_i q_i + w_i q_i² + d_i |q_i|³)` ([`QpProblem::linear`], [`QpProblem::w`],
//! [`QpProblem::cubic`]), and its coefficients come from the criterion ([`CostFunction`], the
//! five of Glitsch & Baumann 1997; default the squared stress, `w_i = 1`). The equalities are
//! `Σ_i a_ki q_i = b_k`: `a_ki` is the moment (N·m) muscle `i` produces about balanced axis `k`
//! at full activation, `b_k` the net joint moment component (N·m).
//!
//! The fast solvers handle the diagonal quadratic costs (squared stresses, squared forces); a
//! problem with linear or cubic terms goes to Clarabel whatever [`SolverSettings::solver`](crate::settings::SolverSettings::solver) says
//! (see [`LegSolver`], also for the one exception).

pub mod clarabel;
pub mod fast;
mod polish;
mod ladder;

pub use ladder::LegSolver;

use crate::settings::{CostFunction, SolverKind};
use serde::{Deserialize, Serialize};

/// One leg's quadratic program for one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct QpProblem {
    /// Number of variables (muscles).
    pub n: usize,
    /// Number of equality rows (balanced moment components; 5 in the model).
    pub m: usize,
    /// Row-major `m × n` matrix: `a[k * n + i]`, N·m per unit activation.
    pub a: Vec<f64>,
    /// Right-hand side, N·m.
    pub b: Vec<f64>,
    /// Linear cost coefficients `c_i` (cost `c_i q_i`). Zero for the quadratic criteria.
    pub linear: Vec<f64>,
    /// Quadratic cost coefficients `w_i >= 0` (cost `w_i q_i²`); the fast solvers need them
    /// positive and the other terms zero ([`QpProblem::is_diagonal_qp`]).
    pub w: Vec<f64>,
    /// Cubic cost coefficients `d_i >= 0` (cost `d_i |q_i|³`, convex on the whole line; the
    /// activations are `>= 0`, so it is `d_i q_i³`). Zero except for the cubed stresses.
    pub cubic: Vec<f64>,
    /// Lower activation bound per variable (from the previous frame), in `[0, 1]`.
    pub lower: Vec<f64>,
    /// Upper activation bound per variable (from the previous frame), in `[0, 1]`.
    ///
    /// (The solvers accept any `lower <= upper`, infinite ones included: the ladder's reserve
    /// moments are free variables.)
    pub upper: Vec<f64>,
}

impl QpProblem {
    /// Panics unless every array has the length an `m` x `n` problem needs (a solver is built
    /// for one size; a mismatch is a programming error, not bad input).
    pub(crate) fn assert_dims(&self, m: usize, n: usize) {
        let p = self;
        assert!(
            p.m == m
                && p.n == n
                && p.a.len() == m * n
                && p.b.len() == m
                && p.w.len() == n
                && p.linear.len() == n
                && p.cubic.len() == n
                && p.lower.len() == n
                && p.upper.len() == n,
            "problem is {}x{} (a: {}, b: {}, w: {}, linear: {}, cubic: {}, bounds: {}/{}), solver {m}x{n}",
            p.m,
            p.n,
            p.a.len(),
            p.b.len(),
            p.w.len(),
            p.linear.len(),
            p.cubic.len(),
            p.lower.len(),
            p.upper.len()
        );
    }

    /// A problem of `m` rows and `n` variables, all zero, bounds `[0, 1]`, cost `Σ q_i²` (unit
    /// quadratic weights, no linear or cubic terms).
    pub fn new(m: usize, n: usize) -> Self {
        QpProblem {
            n,
            m,
            a: vec![0.0; m * n],
            b: vec![0.0; m],
            linear: vec![0.0; n],
            w: vec![1.0; n],
            cubic: vec![0.0; n],
            lower: vec![0.0; n],
            upper: vec![1.0; n],
        }
    }
    /// Whether the cost is a positive diagonal quadratic `Σ w_i q_i²` (every `w_i > 0`, no
    /// linear or cubic term): the problems the fast solvers handle.
    pub fn is_diagonal_qp(&self) -> bool {
        !self.has_linear_or_cubic_terms() && self.w.iter().fold(true, |ok, w| ok & (*w > 0.0))
    }
    /// Whether any linear or cubic coefficient is nonzero (or NaN).
    pub(crate) fn has_linear_or_cubic_terms(&self) -> bool {
        // OR of the bit patterns without sign: branch-free, so it vectorises (it runs on every
        // frame, before the fast solver's 1-2 µs).
        let bits = |v: &[f64]| v.iter().fold(0u64, |acc, x| acc | (x.to_bits() & !(1u64 << 63)));
        (bits(&self.linear) | bits(&self.cubic)) != 0
    }
    /// The cost `Σ_i (c_i q_i + w_i q_i² + d_i |q_i|³)` at `q`.
    pub fn cost(&self, q: &[f64]) -> f64 {
        (0..self.n).map(|i| cost_term(self.linear[i], self.w[i], self.cubic[i], q[i])).sum()
    }
    /// The cost's derivative in variable `i` at `q_i`: `c_i + 2 w_i q_i + 3 d_i q_i |q_i|`.
    pub fn cost_derivative(&self, i: usize, q: f64) -> f64 {
        self.linear[i] + 2.0 * self.w[i] * q + 3.0 * self.cubic[i] * q * q.abs()
    }
    /// Row `k` of the matrix.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.a[k * self.n..(k + 1) * self.n]
    }
    /// Max over rows of `|Σ_i a_ki q_i + r_k - b_k|`, N·m (`reserve` may be empty).
    pub fn residual(&self, q: &[f64], reserve: &[f64]) -> f64 {
        (0..self.m)
            .map(|k| {
                let s: f64 = self.row(k).iter().zip(q).map(|(a, x)| a * x).sum();
                (s + reserve.get(k).copied().unwrap_or(0.0) - self.b[k]).abs()
            })
            .fold(0.0, f64::max)
    }
}

/// One variable's cost `c q + w q² + d |q|³`.
fn cost_term(c: f64, w: f64, d: f64, q: f64) -> f64 {
    q * (c + q * (w + d * q.abs()))
}

impl CostFunction {
    /// Write the criterion's coefficients ([`QpProblem::linear`], [`QpProblem::w`],
    /// [`QpProblem::cubic`]) for muscles of maximal forces `f_max_n` (N, `σ_max × PCSA`), normalised
    /// as in the type's documentation. The stress criteria do not depend on `f_max_n` (only its
    /// length is used); the coefficients stay fixed from frame to frame, so a pipeline sets them
    /// once per leg.
    ///
    /// # Panics
    /// If `f_max_n` does not have `p.n` entries or (force criteria) an entry is not positive and
    /// finite.
    pub fn set_cost(self, f_max_n: &[f64], p: &mut QpProblem) {
        assert_eq!(f_max_n.len(), p.n, "{} maximal forces for {} variables", f_max_n.len(), p.n);
        if matches!(self, CostFunction::SumForces | CostFunction::SquaredForces) {
            assert!(f_max_n.iter().all(|f| f.is_finite() && *f > 0.0), "maximal forces must be positive: {f_max_n:?}");
        }
        let n = p.n.max(1) as f64;
        p.linear.fill(0.0);
        p.w.fill(0.0);
        p.cubic.fill(0.0);
        match self {
            CostFunction::SumForces => {
                let mean = f_max_n.iter().sum::<f64>() / n;
                for (c, f) in p.linear.iter_mut().zip(f_max_n) {
                    *c = f / mean;
                }
            }
            CostFunction::SquaredForces => {
                let mean = f_max_n.iter().map(|f| f * f).sum::<f64>() / n;
                for (w, f) in p.w.iter_mut().zip(f_max_n) {
                    *w = f * f / mean;
                }
            }
            CostFunction::SumStresses => p.linear.fill(1.0),
            CostFunction::SquaredStresses => p.w.fill(1.0),
            CostFunction::CubedStresses => p.cubic.fill(1.0),
        }
    }
}

/// What one solver call found.
#[derive(Clone, Debug, PartialEq)]
pub enum QpStatus {
    /// Optimal to tolerance.
    Optimal,
    /// Proven infeasible (the fast solver: a Farkas certificate; Clarabel: its infeasibility status).
    Infeasible,
    /// The solver stopped without an answer (iteration limit, numerical trouble): the message says why.
    Failed(String),
}

/// Which step of the ladder produced a leg's solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relaxation {
    /// Solved exactly with the activation bounds.
    None,
    /// The activation bounds were dropped for this frame.
    ActivationBounds,
    /// Reserve moments were added (and the activation bounds dropped).
    Reserve,
}

/// The solution of one leg for one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LegSolution {
    /// Activations, one per muscle, in `[0, 1]`.
    pub q: Vec<f64>,
    /// Reserve moment per balanced axis, N·m (all zero unless `relaxation == Reserve`).
    pub reserve: Vec<f64>,
    /// What had to be relaxed.
    pub relaxation: Relaxation,
    /// Max moment-balance residual `|A q + r - b|`, N·m.
    pub residual_nm: f64,
    /// Solver that produced the answer (the fast solver hands a frame it cannot finish to
    /// Clarabel, and says so here).
    pub solver: SolverKind,
    /// Iterations of the last solver call.
    pub iterations: usize,
    /// True for every answer a solver produced. False only in the last resort of
    /// [`LegSolver::solve`] (every solver failed on the always-feasible reserve problem): then
    /// `q = 0` and `reserve = b`, balanced but not optimal: not a solution to report.
    pub optimal: bool,
    /// Why the answer is not optimal (`Some` exactly when [`LegSolution::optimal`] is false):
    /// what each solver tried on the last rung reported, in the order tried, separated by `"; "`
    /// (`"fast solver: non-finite data or non-positive weight; reserve solver: ...; clarabel: ..."`).
    pub failure: Option<String>,
}

/// The result of one solver call on one problem, without the ladder ([`LegSolver::solve_with`]).
#[derive(Clone, Debug, PartialEq)]
pub struct QpSolution {
    /// What the solver found; `q` and `lambda` are meaningful only if [`QpStatus::Optimal`].
    pub status: QpStatus,
    /// Activations, one per variable, inside the problem's bounds.
    pub q: Vec<f64>,
    /// Multipliers of the moment rows (cost per N·m): the cost's derivative
    /// ([`QpProblem::cost_derivative`]; `2 w_i q_i` for a quadratic cost) equals `(Aᵀλ)_i` for
    /// every variable strictly inside its bounds, is `>=` it at a lower bound, `<=` at an upper
    /// one.
    pub lambda: Vec<f64>,
    /// Max moment residual `|A q - b|`, N·m.
    pub residual_nm: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Solver used.
    pub solver: SolverKind,
}
