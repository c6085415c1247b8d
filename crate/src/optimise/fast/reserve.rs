//! [`ReserveSolver`]: the ladder's last rung, primal projected Newton on activations plus free
//! reserve moments (documented on the type).

use super::ARMIJO;
use super::dense::{cholesky, cholesky_solve, dot};
use crate::optimise::{QpProblem, QpStatus};
use crate::settings::SolverSettings;

/// Most trial steps of the projected Armijo search in [`ReserveSolver`].
const ARC_TRIALS: usize = 60;

/// Stationarity tolerance of [`ReserveSolver`] on the gradient `g_i = 2 w_i q_i - Σ_k a_ki λ_k`
/// (`λ = 2ρ r`, `r = b - A q`), relative to the magnitude that rounding acts on,
/// `2 w_i |q_i| + 2ρ Σ_k |a_ki| (|r_k| + |b_k| + Σ_j |a_kj q_j|)`: `r`'s rounding is multiplied
/// by `2ρ`. Rounding is a few 1e-16 of it; plus [`RESERVE_KKT_FLOOR`].
pub const RESERVE_KKT_TOLERANCE: f64 = 1e-13;

/// Activation below which [`ReserveSolver`] takes a cubic term's curvature `6 d |q|` as at this
/// value (keeps the Newton step finite at 0; such a variable is held at its bound as a rule).
pub const RESERVE_CURVATURE_FLOOR: f64 = 1e-6;

/// Absolute floor of the stationarity tolerance of [`ReserveSolver`] (cost per unit activation).
pub const RESERVE_KKT_FLOOR: f64 = 1e-12;

/// Width (activation units) within which a variable near a bound, with the gradient pushing it
/// out, is held at the bound for the Newton step (Bertsekas' ε-active set; the actual width is
/// the smaller of this and the current distance to stationarity).
const EPSILON_ACTIVE: f64 = 1e-3;

/// Exact solver for the ladder's last rung: activations in their box plus a free reserve moment
/// on every row, `min Σ w_i q_i² + ρ Σ_k r_k²` subject to `A q + r = b`; also with any strictly
/// convex separable cost `φ_i(q_i) = c_i q_i + w_i q_i² + d_i |q_i|³` (`w_i > 0` or `d_i > 0`: the
/// cubed stresses), where the Hessian's diagonal `φ_i''(q_i) = 2 w_i + 6 d_i |q_i|` is refreshed
/// every iteration and `2 w_i` below reads `φ_i''`.
///
/// Eliminating `r = b - A q` leaves `f(q) = Σ w_i q_i² + ρ |b - A q|²` over the box, solved by
/// projected Newton (Bertsekas 1982): variables at (or within a shrinking `ε` of) a bound that
/// the gradient pushes outwards are held there, the others take the Newton step of their face,
/// `(2W + 2ρ A_Fᵀ A_F) d_F = -g_F`, solved in `m × m` form by the Woodbury identity (the matrix
/// is the dual Hessian of [`FastSolver`](super::FastSolver) plus `I / 2ρ`), and the step is projected onto the box
/// with an Armijo search along the projection arc.
///
/// The ladder tries [`FastSolver`](super::FastSolver) on the equivalent QP with `m` extra free variables first and
/// uses this solver when that fails: there the multipliers are `2 ρ r` (1e6 and more per N·m), a
/// muscle is free only inside a window of width `2 w_i` of `(Aᵀλ)_i`, and near the boundary of
/// what the muscles can reach the dual line search can crawl from one window to the next (12 of
/// 3229 reserve frames of the real shape did not finish in 100 iterations). In the primal the
/// variables are activations and a step can move many onto their bounds at once (3 of those
/// frames failed here, never the same ones), at the price of more iterations as a rule (2 to 15,
/// a long tail beyond); the moment balance `A q + r = b` holds by construction.
///
/// [`QpStatus::Optimal`] is returned when the KKT conditions hold to
/// [`RESERVE_KKT_TOLERANCE`]: gradient `φ_i'(q_i) - (Aᵀλ)_i` zero for free variables, `>= 0` at
/// a lower bound, `<= 0` at an upper one, with `λ = 2 ρ r`.
#[derive(Clone, Debug)]
pub struct ReserveSolver {
    m: usize,
    n: usize,
    q: Vec<f64>,
    /// Activations of the last optimal solve (warm start) and whether there is one.
    warm: Vec<f64>,
    has_warm: bool,
    r: Vec<f64>,
    lambda: Vec<f64>,
    grad: Vec<f64>,
    dir: Vec<f64>,
    trial: Vec<f64>,
    /// Free / held at the bound in the Newton step.
    free: Vec<bool>,
    /// Diagonal of the Hessian `2 w_i + 2ρ |a_i|²`, and the magnitude of the gradient's terms.
    qdiag: Vec<f64>,
    mag: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    h: Vec<f64>,
    y: Vec<f64>,
    ad: Vec<f64>,
    iterations: usize,
}

impl ReserveSolver {
    /// A solver for `m` rows and `n` activations (the reserves are extra).
    pub fn new(m: usize, n: usize) -> Self {
        ReserveSolver {
            m,
            n,
            q: vec![0.0; n],
            warm: vec![0.0; n],
            has_warm: false,
            r: vec![0.0; m],
            lambda: vec![0.0; m],
            grad: vec![0.0; n],
            dir: vec![0.0; n],
            trial: vec![0.0; n],
            free: vec![true; n],
            qdiag: vec![0.0; n],
            mag: vec![0.0; n],
            s: vec![0.0; n],
            t: vec![0.0; m * n],
            h: vec![0.0; m * m],
            y: vec![0.0; m],
            ad: vec![0.0; m],
            iterations: 0,
        }
    }

    /// Forget the warm start.
    pub fn reset_warm_start(&mut self) {
        self.has_warm = false;
    }

    /// Start the next solve from the activations `q` (length `n`; projected onto the box then).
    pub fn set_warm_start(&mut self, q: &[f64]) {
        assert_eq!(q.len(), self.n, "warm start has {} activations, the solver {}", q.len(), self.n);
        self.warm.copy_from_slice(q);
        self.has_warm = q.iter().all(|x| x.is_finite());
    }

    /// Activations of the last solve.
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Reserve moments `r = b - A q` of the last solve, N·m.
    pub fn reserve(&self) -> &[f64] {
        &self.r
    }

    /// Multipliers of the moment rows, `λ = 2 ρ r` (same convention as [`FastSolver::lambda`](super::FastSolver::lambda)).
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// Projected Newton iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Solve the reserve problem for `p`'s moments, weights and (finite) bounds, with reserve
    /// weight `reserve_weight` (> 0) and at most `settings.max_iterations` iterations. Starts from
    /// the last optimal activations, or from the box projection of the unbounded minimiser.
    ///
    /// # Panics
    /// If `p`'s dimensions differ from the solver's.
    pub fn solve(&mut self, p: &QpProblem, reserve_weight: f64, settings: &SolverSettings) -> QpStatus {
        let (m, n) = (self.m, self.n);
        assert!(p.m == m && p.n == n && p.a.len() == m * n, "problem is {}x{}, reserve solver {m}x{n}", p.m, p.n);
        self.iterations = 0;
        let rho = reserve_weight;
        let finite = p.a.iter().chain(&p.b).chain(&p.lower).chain(&p.upper).chain(&p.linear).all(|x| x.is_finite());
        // Every variable strictly convex: a quadratic term, or a cubic one (no linear-only cost).
        let convex = (0..n).all(|i| {
            p.w[i] >= 0.0 && p.cubic[i] >= 0.0 && p.w[i].is_finite() && p.cubic[i].is_finite() && (p.w[i] > 0.0 || p.cubic[i] > 0.0)
        });
        if !(finite && rho > 0.0 && rho.is_finite() && convex) {
            return QpStatus::Failed(
                "reserve solver: non-finite data, infinite bounds, or a variable without quadratic or cubic cost".into(),
            );
        }
        if p.lower.iter().zip(&p.upper).any(|(l, u)| l > u) {
            return QpStatus::Infeasible;
        }
        let cubic = p.cubic.iter().any(|d| *d > 0.0);
        for i in 0..n {
            // Cubic terms: curvature at the middle of the box for the start.
            let q = if cubic { 0.5 * (p.lower[i] + p.upper[i]) } else { 0.0 };
            self.curvature(p, rho, i, q);
        }
        if self.has_warm {
            self.q.copy_from_slice(&self.warm);
        } else {
            // Unbounded minimiser q = D Aᵀ M⁻¹ b, M = A D Aᵀ + I / 2ρ (Woodbury), projected.
            self.free.fill(true);
            self.y.copy_from_slice(&p.b);
            self.solve_m(p, rho);
            for i in 0..n {
                let atl: f64 = (0..m).map(|k| p.a[k * n + i] * self.y[k]).sum();
                self.q[i] = atl * self.s[i];
            }
        }
        for i in 0..n {
            self.q[i] = self.q[i].max(p.lower[i]).min(p.upper[i]);
        }
        for it in 0..=settings.max_iterations {
            self.iterations = it;
            if cubic {
                for i in 0..n {
                    self.curvature(p, rho, i, self.q[i]);
                }
            }
            self.gradient(p, rho);
            // Stationarity, and the distance to it: |q - P[q - g / Q_ii]|.
            let mut kkt = true;
            let mut dist: f64 = 0.0;
            for i in 0..n {
                let (q, g, l, u) = (self.q[i], self.grad[i], p.lower[i], p.upper[i]);
                let tol = RESERVE_KKT_TOLERANCE * self.mag[i] + RESERVE_KKT_FLOOR;
                kkt &= if q <= l {
                    g >= -tol
                } else if q >= u {
                    g <= tol
                } else {
                    g.abs() <= tol
                };
                dist = dist.max((q - (q - g / self.qdiag[i]).max(l).min(u)).abs());
            }
            if kkt {
                self.warm.copy_from_slice(&self.q);
                self.has_warm = true;
                return QpStatus::Optimal;
            }
            if it == settings.max_iterations {
                break;
            }
            let eps = EPSILON_ACTIVE.min(dist);
            for i in 0..n {
                let (q, g) = (self.q[i], self.grad[i]);
                let held = (q <= p.lower[i] + eps && g > 0.0) || (q >= p.upper[i] - eps && g < 0.0);
                self.free[i] = !held;
            }
            self.newton_direction(p, rho);
            if !self.arc_search(p, rho) {
                return QpStatus::Failed(format!("reserve solver: no descent along the projection arc at iteration {it}"));
            }
        }
        QpStatus::Failed(format!("reserve solver: not stationary after {} iterations", settings.max_iterations))
    }

    /// `s_i = 1 / φ_i''(q)` and the Hessian diagonal `φ_i''(q) + 2ρ |a_i|²` of variable `i` at
    /// `q` (`φ'' = 2 w + 6 d |q|`, floored for a cubic term near 0 at
    /// [`RESERVE_CURVATURE_FLOOR`] `× 6 d`).
    fn curvature(&mut self, p: &QpProblem, rho: f64, i: usize, q: f64) {
        let n = self.n;
        let h = if p.cubic[i] > 0.0 { 2.0 * p.w[i] + 6.0 * p.cubic[i] * q.abs().max(RESERVE_CURVATURE_FLOOR) } else { 2.0 * p.w[i] };
        self.s[i] = if p.cubic[i] > 0.0 { 1.0 / h } else { 0.5 / p.w[i] };
        self.qdiag[i] = h + 2.0 * rho * (0..self.m).map(|k| p.a[k * n + i].powi(2)).sum::<f64>();
    }

    /// `r = b - A q`, `λ = 2ρ r`, gradient `φ'(q) - Aᵀλ` and the magnitude rounding acts on
    /// (see [`RESERVE_KKT_TOLERANCE`]).
    fn gradient(&mut self, p: &QpProblem, rho: f64) {
        let (m, n) = (self.m, self.n);
        for k in 0..m {
            let row = p.row(k);
            self.r[k] = p.b[k] - dot(row, &self.q);
            self.lambda[k] = 2.0 * rho * self.r[k];
            let rmag = p.b[k].abs() + row.iter().zip(&self.q).map(|(a, q)| (a * q).abs()).sum::<f64>();
            self.y[k] = 2.0 * rho * (self.r[k].abs() + rmag);
        }
        for i in 0..n {
            self.grad[i] = p.cost_derivative(i, self.q[i]);
            self.mag[i] = self.grad[i].abs();
        }
        for k in 0..m {
            let (lk, sk) = (self.lambda[k], self.y[k]);
            for ((g, mg), a) in self.grad.iter_mut().zip(self.mag.iter_mut()).zip(p.row(k)) {
                *g -= a * lk;
                *mg += a.abs() * sk;
            }
        }
    }

    /// `y ← M⁻¹ y` with `M = A_F D A_Fᵀ + I / 2ρ`, `D = diag(1/2w)` over the free variables.
    fn solve_m(&mut self, p: &QpProblem, rho: f64) {
        let (m, n) = (self.m, self.n);
        for k in 0..m {
            let t = &mut self.t[k * n..(k + 1) * n];
            for (((t, a), s), free) in t.iter_mut().zip(p.row(k)).zip(&self.s).zip(&self.free) {
                *t = if *free { a * s } else { 0.0 };
            }
            for j in 0..=k {
                self.h[k * m + j] = dot(&self.t[k * n..(k + 1) * n], p.row(j));
            }
            self.h[k * m + k] += 0.5 / rho;
        }
        let ok = cholesky(&mut self.h, m, |_| 0.0);
        debug_assert!(ok, "A D Aᵀ + I/2ρ is positive definite");
        cholesky_solve(&self.h, m, &mut self.y);
    }

    /// Newton direction on the free set, `-g_i / Q_ii` on the held one.
    fn newton_direction(&mut self, p: &QpProblem, rho: f64) {
        let (m, n) = (self.m, self.n);
        // Q_FF⁻¹ = E - E A_Fᵀ M⁻¹ A_F E with E = diag(1/2w) = D.
        for k in 0..m {
            self.y[k] = (0..n).filter(|&i| self.free[i]).map(|i| p.a[k * n + i] * self.s[i] * self.grad[i]).sum();
        }
        self.solve_m(p, rho);
        for i in 0..n {
            self.dir[i] = if self.free[i] {
                let aty: f64 = (0..m).map(|k| p.a[k * n + i] * self.y[k]).sum();
                -self.s[i] * (self.grad[i] - aty)
            } else {
                -self.grad[i] / self.qdiag[i]
            };
        }
    }

    /// Armijo search along `α ↦ P[q + α d]`; moves `q` and returns true on sufficient decrease.
    fn arc_search(&mut self, p: &QpProblem, rho: f64) -> bool {
        let (m, n) = (self.m, self.n);
        let mut alpha = 1.0;
        for _ in 0..ARC_TRIALS {
            // δ = P[q + α d] - q; decrease predicted as in Bertsekas (Newton part on the free set,
            // projected-gradient part on the held one).
            let mut predicted = 0.0;
            for i in 0..n {
                let x = (self.q[i] + alpha * self.dir[i]).max(p.lower[i]).min(p.upper[i]);
                let delta = x - self.q[i];
                self.trial[i] = delta;
                predicted += if self.free[i] { -alpha * self.grad[i] * self.dir[i] } else { -self.grad[i] * delta };
            }
            // f(q + δ) - f(q) without cancellation: Σ Δφ_i + ρ Σ (Aδ)((Aδ) - 2r), with
            // Δφ = c δ + w δ (2q + δ) + d δ (3q² + 3qδ + δ²) for q, q + δ >= 0.
            let mut change: f64 = (0..n).map(|i| cost_change(p, i, self.q[i], self.trial[i])).sum();
            for k in 0..m {
                self.ad[k] = dot(p.row(k), &self.trial);
                change += rho * self.ad[k] * (self.ad[k] - 2.0 * self.r[k]);
            }
            if change <= -ARMIJO * predicted {
                for i in 0..n {
                    self.q[i] = (self.q[i] + self.trial[i]).max(p.lower[i]).min(p.upper[i]);
                }
                return true;
            }
            alpha *= 0.5;
        }
        false
    }
}

/// `φ_i(q + δ) - φ_i(q)` for variable `i`'s cost `c q + w q² + d |q|³`, without the cancellation
/// of subtracting the two values.
fn cost_change(p: &QpProblem, i: usize, q: f64, delta: f64) -> f64 {
    let quadratic = p.w[i] * delta * (2.0 * q + delta);
    if p.linear[i] == 0.0 && p.cubic[i] == 0.0 {
        return quadratic;
    }
    let x = q + delta;
    let cubic =
        if q >= 0.0 && x >= 0.0 { delta * (3.0 * q * q + 3.0 * q * delta + delta * delta) } else { x.abs().powi(3) - q.abs().powi(3) };
    p.linear[i] * delta + quadratic + p.cubic[i] * cubic
}
