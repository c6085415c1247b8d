//! Exact solver for the per-leg QP: semismooth Newton on the `m` dual multipliers
//! ([`FastSolver`]); and a primal projected Newton solver for the ladder's reserve problem
//! ([`ReserveSolver`], documented there).
//!
//! # The dual
//!
//! The problem is `min Σ w_i q_i²` subject to `A q = b`, `l <= q <= u` (see [`QpProblem`]; the
//! squared-stress and squared-force criteria; problems with linear or cubic cost terms are
//! refused with [`QpStatus::Failed`] and belong to Clarabel). With
//! multipliers `λ` (one per moment row; units cost per N·m) the Lagrangian separates per variable,
//! and its minimiser over the box is explicit:
//!
//! ```text
//! q_i(λ) = clip((Aᵀλ)_i / (2 w_i), l_i, u_i).
//! ```
//!
//! The dual function `φ(λ) = bᵀλ + Σ_i min_{q ∈ [l_i, u_i]} (w_i q² - q (Aᵀλ)_i)` is concave and
//! continuously differentiable with `∇φ(λ) = b - A q(λ)`, a piecewise linear map. Its generalised
//! Hessian is `-H` with `H = A_F diag(1 / 2w_F) A_Fᵀ`, `F` the variables strictly inside their
//! bounds at `λ`. So:
//!
//! * a Newton step `H d = b - A q(λ)` taken from a `λ` whose free set is the optimal one lands
//!   exactly on the optimum: the step *is* the reduced KKT system (variables outside `F` fixed at
//!   their bounds, `A_F q_F = b - A_B q_B`, `q_F = diag(1/2w_F) A_Fᵀ λ`), so the moment balance
//!   then holds to rounding (1e-14 to 3e-12 N·m measured on the model's sizes);
//! * far from it, the step is globalised by a line search on the concave `φ` along `d` (strong
//!   Wolfe conditions on `φ` and the monotone, piecewise linear `ψ(t) = dᵀ∇φ(λ + t d)`, trial
//!   steps from Newton steps on the linear pieces of `ψ`, safeguarded by Illinois regula falsi;
//!   one or two evaluations of `O(n)` each as a rule);
//! * when the free set spans fewer than `m` directions `H` is singular; the step then uses
//!   `H + μ D` (`D` the diagonal `H` would have with every variable free, `μ` = [`REGULARISATION`]),
//!   which still ascends, and the line search sizes the (long) steps in the null directions.
//!
//! A returned [`QpStatus::Optimal`] is verified, not assumed: `q = q(λ)` minimises the Lagrangian
//! over the box by construction, and `max_k |(A q - b)_k| <= tolerance_nm` is checked, so `(q, λ)`
//! satisfies the KKT conditions to that tolerance.
//!
//! # Infeasibility
//!
//! If no point of the box reaches `b`, `φ` grows without bound along some ray `d` (a Farkas
//! certificate): `bᵀd > Σ_i max_{q ∈ [l_i, u_i]} q (Aᵀd)_i`. Every Newton direction is tested (the
//! line search's `ψ(∞)` is exactly this difference), and from the third iteration on the dual
//! gradient `b - A q(λ)` too, which tends to `b - Π(b)` (`Π` the projection on the reachable set)
//! as `λ` diverges. A certificate is accepted only with a margin of [`CERTIFICATE_MARGIN`] relative
//! to the magnitudes summed, far above rounding, and then [`QpStatus::Infeasible`] is returned; it
//! is available from [`FastSolver::certificate`]. When neither convergence nor a certificate is
//! reached within `max_iterations` the status is [`QpStatus::Failed`], never a guess.
//!
//! A solve starts from the multipliers of the last converged one (the previous frame), or, cold,
//! from those of the problem without bounds (`A D Aᵀ λ = b`).
//!
//! # Limits
//!
//! When `b` lies on the boundary of what the box can reach, or beyond it by less than the
//! certificate margin (about 1e-7 N·m), the multipliers grow without a usable certificate and the
//! solve can end [`QpStatus::Failed`] (the ladder then asks Clarabel). Within ~1e-6 N·m inside
//! that boundary convergence slows to tens of iterations.
//!
//! # Cost
//!
//! All buffers live in the [`FastSolver`]: a solve allocates nothing unless it fails (the message).
//! One iteration costs about `4 m n + m² n / 2` multiply-adds plus an `m × m` Cholesky
//! factorisation. Warm-started, realistic frames take 1 or 2 iterations (rarely up to 5), cold
//! 3 to 8; for n = 42, m = 5 that is about 1.5 µs per warm solve and 5 to 8 µs per cold one
//! (release build, median).

use super::ARMIJO;
use super::dense::{cholesky, cholesky_solve, dot};
use crate::optimise::{QpProblem, QpStatus};
use crate::settings::SolverSettings;

/// Relative size of the Levenberg–Marquardt-like term `μ D` added to the generalised Hessian
/// when the free set does not span all `m` rows. Small, so the step stays a Newton step on the
/// spanned directions; any positive value keeps the step an ascent direction.
pub const REGULARISATION: f64 = 1e-10;

/// A Cholesky pivot below this fraction of the corresponding diagonal of the all-free Hessian
/// `Σ_i a_i a_iᵀ / 2w_i` marks the free set as rank deficient (regularisation is then used).
pub const PIVOT_THRESHOLD: f64 = 1e-12;

/// A Farkas certificate `d` is accepted when `bᵀd - Σ_i max_q q (Aᵀd)_i` exceeds this fraction of
/// `Σ_k |b_k d_k| + Σ_i |(Aᵀd)_i| max(|l_i|, |u_i|)`. Rounding in that sum is about 1e-14 of it,
/// so a certificate accepted with this margin cannot be an artefact of rounding; a problem
/// infeasible by less (about 1e-7 N·m for the model's sizes) ends as `Failed` instead.
pub const CERTIFICATE_MARGIN: f64 = 1e-10;

/// The message of [`QpStatus::Failed`] for a problem whose cost is not a diagonal quadratic.
const NOT_DIAGONAL_QP: &str =
    "fast solver: the cost has linear or cubic terms; only diagonal quadratic costs are solved here (use Clarabel)";

/// Most evaluations of `ψ` in one line search (it normally needs one or two).
const LINE_SEARCH_EVALUATIONS: usize = 60;

/// Curvature constant of the line search: accept `|ψ(t)| <= CURVATURE ψ(0)`.
const CURVATURE: f64 = 0.5;

/// Regime of a variable at a multiplier: clipped at its lower bound (-1), free (this), clipped at
/// its upper bound (1).
const FREE: i8 = 0;

///
/// Create once per leg (`m` rows, `n` variables) and call [`FastSolver::solve`] frame after
/// frame: each solve starts from the multipliers of the last one that converged.
#[derive(Clone, Debug)]
pub struct FastSolver {
    m: usize,
    n: usize,
    /// Multipliers of the last converged solve (the warm start), and whether there is one.
    warm: Vec<f64>,
    has_warm: bool,
    /// Current multipliers.
    lambda: Vec<f64>,
    /// `1 / (2 w_i)`.
    inv2w: Vec<f64>,
    /// Unclipped minimiser `(Aᵀλ)_i / (2 w_i)`.
    v: Vec<f64>,
    /// Activations `q(λ)`.
    q: Vec<f64>,
    /// Regime of each variable at `λ`, and two scratch arrays for the line search.
    reg: Vec<i8>,
    reg_t: Vec<i8>,
    reg_prev: Vec<i8>,
    /// `(Aᵀd)_i` and `(Aᵀd)_i / (2 w_i)` for the search direction `d`.
    ad: Vec<f64>,
    c: Vec<f64>,
    /// Dual gradient `b - A q(λ)`, N·m.
    g: Vec<f64>,
    /// Search direction.
    d: Vec<f64>,
    /// `m × m` generalised Hessian and its Cholesky factor (row-major, lower triangle used).
    h: Vec<f64>,
    chol: Vec<f64>,
    /// Diagonal of `Σ_i a_i a_iᵀ / 2w_i` (every variable free): the Hessian's natural scale.
    hfull: Vec<f64>,
    /// `1/2w_i` on free variables, 0 elsewhere, and the rows of `A` scaled by it (`m × n`).
    s: Vec<f64>,
    t: Vec<f64>,
    /// Whether the last Newton direction needed regularisation (then `t = 1` is not exact).
    regularised: bool,
    /// Farkas certificate of the last solve, if it was infeasible.
    cert: Vec<f64>,
    has_cert: bool,
    iterations: usize,
    residual: f64,
}

impl FastSolver {
    /// A solver for problems of `m` rows and `n` variables, without warm start.
    pub fn new(m: usize, n: usize) -> Self {
        FastSolver {
            m,
            n,
            warm: vec![0.0; m],
            has_warm: false,
            lambda: vec![0.0; m],
            inv2w: vec![0.0; n],
            v: vec![0.0; n],
            q: vec![0.0; n],
            reg: vec![FREE; n],
            reg_t: vec![FREE; n],
            reg_prev: vec![FREE; n],
            ad: vec![0.0; n],
            c: vec![0.0; n],
            g: vec![0.0; m],
            d: vec![0.0; m],
            h: vec![0.0; m * m],
            chol: vec![0.0; m * m],
            hfull: vec![0.0; m],
            s: vec![0.0; n],
            t: vec![0.0; m * n],
            regularised: false,
            cert: vec![0.0; m],
            has_cert: false,
            iterations: 0,
            residual: f64::NAN,
        }
    }

    /// Number of rows `m` this solver was made for.
    pub fn rows(&self) -> usize {
        self.m
    }

    /// Number of variables `n` this solver was made for.
    pub fn cols(&self) -> usize {
        self.n
    }

    /// Forget the warm start: the next solve starts from `λ = 0`.
    pub fn reset_warm_start(&mut self) {
        self.has_warm = false;
    }

    /// The multipliers the next solve will start from, if any (those of the last converged solve
    /// or given to [`FastSolver::set_warm_start`]).
    pub fn warm_start(&self) -> Option<&[f64]> {
        self.has_warm.then_some(&self.warm[..])
    }

    /// Start the next solve from the multipliers `lambda` (length `m`), e.g. another solver's.
    pub fn set_warm_start(&mut self, lambda: &[f64]) {
        assert_eq!(lambda.len(), self.m, "warm start has {} multipliers, the solver {} rows", lambda.len(), self.m);
        self.warm.copy_from_slice(lambda);
        self.has_warm = lambda.iter().all(|x| x.is_finite());
    }

    /// Activations of the last solve (meaningful after [`QpStatus::Optimal`]).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Multipliers `λ` of the moment rows after the last solve, cost per N·m: at the optimum
    /// `2 w_i q_i = (Aᵀλ)_i` for every variable strictly inside its bounds.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// Farkas certificate `d` of the last solve if it returned [`QpStatus::Infeasible`] (scaled to
    /// unit max-norm): `bᵀd > Σ_i max_{q ∈ [l_i, u_i]} q (Aᵀd)_i`, so no point of the box reaches `b`.
    pub fn certificate(&self) -> Option<&[f64]> {
        self.has_cert.then_some(&self.cert[..])
    }

    /// Newton iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Max moment residual `|A q - b|` of the last solve, N·m.
    pub fn residual_nm(&self) -> f64 {
        self.residual
    }

    /// Solve `p` (of this solver's size) with `settings.tolerance_nm` and
    /// `settings.max_iterations`; read the answer with [`FastSolver::q`] and [`FastSolver::lambda`].
    ///
    /// Bounds may be infinite (a free variable, as for reserve moments). Returns
    /// [`QpStatus::Infeasible`] for an empty box (`l_i > u_i`) or with a certificate, and
    /// [`QpStatus::Failed`] for non-finite data, non-positive weights, a cost with linear or
    /// cubic terms (not [`QpProblem::is_diagonal_qp`]) or no decision in time.
    ///
    /// # Panics
    /// If `p`'s dimensions differ from the solver's.
    pub fn solve(&mut self, p: &QpProblem, settings: &SolverSettings) -> QpStatus {
        let (m, n) = (self.m, self.n);
        p.assert_dims(m, n);
        self.has_cert = false;
        self.iterations = 0;
        self.residual = f64::NAN;
        if let Some(status) = self.check_data(p) {
            return status;
        }
        for (x, w) in self.inv2w.iter_mut().zip(&p.w) {
            *x = 0.5 / w;
        }
        for k in 0..m {
            self.hfull[k] = weighted_square(p.row(k), &self.inv2w);
        }
        if !self.hfull.iter().all(|x| x.is_finite()) {
            return QpStatus::Failed("fast solver: non-finite moment arm matrix".into());
        }
        if self.has_warm {
            self.lambda.copy_from_slice(&self.warm);
        } else {
            self.cold_start(p);
        }
        let tol = settings.tolerance_nm;
        self.v_from_lambda(p);
        for it in 0..=settings.max_iterations {
            self.iterations = it;
            self.primal(p);
            self.residual = self.g.iter().fold(0.0, |r, x| r.max(x.abs()));
            if self.residual <= tol {
                self.warm.copy_from_slice(&self.lambda);
                self.has_warm = true;
                return QpStatus::Optimal;
            }
            if it == settings.max_iterations {
                break;
            }
            // The gradient as certificate: costs an extra Aᵀg, so not on the quick warm-started frames.
            if it >= 2 {
                self.ad_of(p, true);
                if self.try_certificate(p, true) {
                    return QpStatus::Infeasible;
                }
            }
            self.newton_direction(p);
            self.ad_of(p, false);
            let psi0: f64 = self.d.iter().zip(&self.g).map(|(d, g)| d * g).sum();
            if psi0.is_nan() || psi0 <= 0.0 {
                return QpStatus::Failed(format!(
                    "fast solver: no ascent direction at iteration {it} (moment residual {:.3e} N·m)",
                    self.residual
                ));
            }
            if self.try_certificate(p, false) {
                return QpStatus::Infeasible;
            }
            let t = self.line_search(p, psi0);
            if !(t > 0.0 && t.is_finite()) {
                return QpStatus::Failed(format!(
                    "fast solver: line search stalled at iteration {it} (moment residual {:.3e} N·m)",
                    self.residual
                ));
            }
            for (l, d) in self.lambda.iter_mut().zip(&self.d) {
                *l += t * d;
            }
            // v follows λ by the increment, not recomputed as D Aᵀλ: when λ is large (reserves
            // cost 2ρ r per N·m) D Aᵀλ of a free muscle is a small difference of large terms, and
            // recomputing it would cap the moment balance at that rounding (~1e-8 N·m).
            for (v, c) in self.v.iter_mut().zip(&self.c) {
                *v += t * c;
            }
        }
        QpStatus::Failed(format!(
            "fast solver: no convergence in {} iterations (moment residual {:.3e} N·m, tolerance {:.1e})",
            settings.max_iterations, self.residual, tol
        ))
    }

    /// `None` if the data are usable, else the status to return. (`A` is checked through `hfull`:
    /// a non-finite entry makes its row's sum non-finite.)
    fn check_data(&self, p: &QpProblem) -> Option<QpStatus> {
        let mut ok = p.b.iter().all(|x| x.is_finite());
        let mut empty = false;
        // In the one pass over the variables (this runs on every frame): no linear or cubic term.
        let mut quadratic = true;
        for i in 0..p.n {
            let (w, l, u) = (p.w[i], p.lower[i], p.upper[i]);
            ok &= w > 0.0 && w.is_finite() && l < f64::INFINITY && u > f64::NEG_INFINITY;
            quadratic &= (p.linear[i] == 0.0) & (p.cubic[i] == 0.0);
            empty |= l > u;
        }
        if !quadratic {
            return Some(QpStatus::Failed(NOT_DIAGONAL_QP.into()));
        }
        if !ok || p.lower.iter().chain(&p.upper).any(|x| x.is_nan()) {
            return Some(QpStatus::Failed("fast solver: non-finite data or non-positive weight".into()));
        }
        empty.then_some(QpStatus::Infeasible)
    }

    /// Cold start: the multipliers of the problem without bounds, `(A D Aᵀ) λ = b` with
    /// `D = diag(1/2w)`, or `λ = 0` if `A` is rank deficient.
    fn cold_start(&mut self, p: &QpProblem) {
        self.reg.fill(FREE);
        self.g.copy_from_slice(&p.b);
        self.newton_direction(p);
        if self.regularised {
            self.lambda.fill(0.0);
        } else {
            self.lambda.copy_from_slice(&self.d);
        }
    }

    /// `v = Aᵀλ / 2w` from scratch.
    fn v_from_lambda(&mut self, p: &QpProblem) {
        let n = self.n;
        self.v.fill(0.0);
        for (k, lk) in self.lambda.iter().enumerate() {
            for (v, a) in self.v.iter_mut().zip(&p.a[k * n..(k + 1) * n]) {
                *v += a * lk;
            }
        }
        for (v, s) in self.v.iter_mut().zip(&self.inv2w) {
            *v *= s;
        }
    }

    /// `q = clip(v)`, regimes, and `g = b - A q`.
    fn primal(&mut self, p: &QpProblem) {
        let n = self.n;
        // Branch-free clip: the regimes are unpredictable from one variable to the next.
        let (v, q, reg) = (&self.v[..n], &mut self.q[..n], &mut self.reg[..n]);
        let (lower, upper) = (&p.lower[..n], &p.upper[..n]);
        for i in 0..n {
            let x = v[i];
            let (l, u) = (lower[i], upper[i]);
            q[i] = x.max(l).min(u);
            reg[i] = regime(x, l, u);
        }
        for k in 0..self.m {
            self.g[k] = p.b[k] - dot(p.row(k), &self.q);
        }
    }

    /// `ad = Aᵀx` and `c = ad / 2w` for `x` = the gradient `g` (`use_g`) or the direction `d`.
    fn ad_of(&mut self, p: &QpProblem, use_g: bool) {
        let n = self.n;
        let x = if use_g { &self.g } else { &self.d };
        self.ad.fill(0.0);
        for (k, xk) in x.iter().enumerate() {
            for (ad, a) in self.ad.iter_mut().zip(&p.a[k * n..(k + 1) * n]) {
                *ad += a * xk;
            }
        }
        for ((c, ad), s) in self.c.iter_mut().zip(&self.ad).zip(&self.inv2w) {
            *c = ad * s;
        }
    }

    /// Test `x` (`g` or `d`, whose `Aᵀx` is in `ad`) as a Farkas certificate; store it if it is one.
    fn try_certificate(&mut self, p: &QpProblem, use_g: bool) -> bool {
        let x = if use_g { &self.g } else { &self.d };
        let mut value: f64 = x.iter().zip(&p.b).map(|(x, b)| x * b).sum();
        let mut scale: f64 = x.iter().zip(&p.b).map(|(x, b)| (x * b).abs()).sum();
        for i in 0..self.n {
            let (ad, l, u) = (self.ad[i], p.lower[i], p.upper[i]);
            // max over [l, u] of q·ad: +∞ for an infinite bound that way, and then no certificate
            // (value -∞). Selects rather than branches: the signs are unpredictable.
            let best = if ad > 0.0 {
                u * ad
            } else if ad < 0.0 {
                l * ad
            } else {
                0.0
            };
            value -= best;
            scale += if ad != 0.0 { ad.abs() * l.abs().max(u.abs()) } else { 0.0 };
        }
        if value > CERTIFICATE_MARGIN * scale && value > 0.0 {
            let norm = x.iter().fold(0.0, |r: f64, x| r.max(x.abs()));
            for (c, x) in self.cert.iter_mut().zip(x) {
                *c = x / norm;
            }
            self.has_cert = true;
            true
        } else {
            false
        }
    }

    /// Solve `H d = g` for the free set at `λ`, regularised when the free set is rank deficient.
    fn newton_direction(&mut self, p: &QpProblem) {
        let (m, n) = (self.m, self.n);
        // H_kj = Σ_i a_ki s_i a_ji with s_i = 1/2w_i on free variables, 0 elsewhere: contiguous rows.
        for i in 0..n {
            self.s[i] = if self.reg[i] == FREE { self.inv2w[i] } else { 0.0 };
        }
        for k in 0..m {
            let row_k = &p.a[k * n..(k + 1) * n];
            let t = &mut self.t[k * n..(k + 1) * n];
            for ((t, a), s) in t.iter_mut().zip(row_k).zip(&self.s) {
                *t = a * s;
            }
            for j in 0..=k {
                self.h[k * m + j] = dot(&self.t[k * n..(k + 1) * n], &p.a[j * n..(j + 1) * n]);
            }
        }
        self.chol.copy_from_slice(&self.h);
        self.regularised = !cholesky(&mut self.chol, m, |k| PIVOT_THRESHOLD * self.hfull[k]);
        if self.regularised {
            // Rank deficient: H + μ D. Rows no variable reaches (hfull = 0) get a scale from the others.
            let top = self.hfull.iter().fold(0.0, |r: f64, x| r.max(*x));
            let floor = if top > 0.0 { 1e-3 * top } else { 1.0 };
            self.chol.copy_from_slice(&self.h);
            for k in 0..m {
                self.chol[k * m + k] += REGULARISATION * self.hfull[k].max(floor);
            }
            let ok = cholesky(&mut self.chol, m, |_| 0.0);
            debug_assert!(ok, "regularised Hessian is positive definite");
        }
        self.d.copy_from_slice(&self.g);
        cholesky_solve(&self.chol, m, &mut self.d);
    }

    /// Line search along `d` on the concave `φ`: returns a step `t` satisfying the strong Wolfe
    /// conditions `φ(t) >= φ(0) + ARMIJO t ψ(0)`, `|ψ(t)| <= CURVATURE ψ(0)`, or the exact
    /// maximiser when a Newton step on a linear piece of `ψ` stays on it (always the case for the
    /// full step near the solution). `ψ(0) = psi0 > 0`.
    fn line_search(&mut self, p: &QpProblem, psi0: f64) -> f64 {
        let dtb: f64 = self.d.iter().zip(&p.b).map(|(d, b)| d * b).sum();
        let ltb: f64 = self.lambda.iter().zip(&p.b).map(|(l, b)| l * b).sum();
        // φ(0) (for the Armijo test) and the last breakpoint are needed only when the full step is
        // not exact: computed on first use.
        let mut phi0 = f64::NAN;
        let mut tmax = f64::NAN;
        // Bracket: `lo` satisfies Armijo with ψ > CURVATURE ψ0 (too short), `hi` is too long.
        let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
        // ψ at the bracket ends as used by the interpolation (Illinois: halved at an end that is
        // kept twice in a row, so regula falsi does not stall on one side).
        let (mut psi_lo, mut psi_hi) = (psi0, f64::NEG_INFINITY);
        let mut last_side = 0i8;
        // Regime of the point the last Newton step was taken from (t = 0 for the full step, which
        // is that piece's Newton step unless regularised).
        self.reg_prev.copy_from_slice(&self.reg);
        let mut newton = !self.regularised;
        let mut t = 1.0;
        for _ in 0..LINE_SEARCH_EVALUATIONS {
            let e = psi_at(t, dtb, &self.v, &self.c, &self.ad, p, &mut self.reg_t);
            // A Newton step that stayed on its linear piece hit that piece's root exactly.
            if newton && self.reg_t == self.reg_prev {
                return t;
            }
            if phi0.is_nan() {
                phi0 = ltb + self.cost_at_lambda(p);
            }
            let phi = ltb + t * dtb + e.cost;
            let rounding = 1e-15 * (e.cost_scale + ltb.abs() + t * dtb.abs() + phi0.abs());
            let armijo = phi >= phi0 + ARMIJO * t * psi0 - rounding;
            // Too long (+1), too short (-1), or acceptable.
            let side = if !armijo || e.psi < -CURVATURE * psi0 {
                1
            } else if e.psi > CURVATURE * psi0 {
                -1
            } else {
                return t;
            };
            if side > 0 {
                (hi, psi_hi) = (t, e.psi);
                if last_side > 0 {
                    psi_lo *= 0.5;
                }
            } else {
                (lo, psi_lo) = (t, e.psi);
                if last_side < 0 {
                    psi_hi *= 0.5;
                }
            }
            last_side = side;
            let mut next = if e.slope < 0.0 { t - e.psi / e.slope } else { f64::NAN };
            newton = next > lo && next < hi;
            if newton {
                self.reg_prev.copy_from_slice(&self.reg_t);
            } else if hi.is_finite() {
                next = lo + psi_lo * (hi - lo) / (psi_lo - psi_hi);
                if !(next > lo && next < hi) {
                    next = 0.5 * (lo + hi);
                }
            } else {
                if tmax.is_nan() {
                    tmax = self.last_breakpoint(p);
                }
                if t < tmax {
                    // Too short on a flat piece: the last breakpoint bounds the search.
                    next = tmax;
                } else {
                    // Beyond every breakpoint and flat: φ grows (at most by the certificate margin).
                    return t;
                }
            }
            t = next;
        }
        lo
    }

    /// `Σ_i w_i q_i (q_i - 2 v_i)` at the current `λ`: `φ(λ) - λᵀb`.
    fn cost_at_lambda(&self, p: &QpProblem) -> f64 {
        let n = self.n;
        let (w, q, v) = (&p.w[..n], &self.q[..n], &self.v[..n]);
        (0..n).map(|i| w[i] * q[i] * (q[i] - 2.0 * v[i])).sum()
    }

    /// Largest `t` at which a variable changes regime along `d`: beyond it `ψ` is linear.
    fn last_breakpoint(&self, p: &QpProblem) -> f64 {
        let mut tmax: f64 = 0.0;
        for i in 0..self.n {
            let c = self.c[i];
            let bound = if c > 0.0 {
                p.upper[i]
            } else if c < 0.0 {
                p.lower[i]
            } else {
                continue;
            };
            if bound.is_finite() {
                tmax = tmax.max((bound - self.v[i]) / c);
            }
        }
        tmax
    }
}

/// `ψ(t)` and what the line search needs with it.
struct LineEval {
    /// `ψ(t) = dᵀ(b - A q(λ + t d))`.
    psi: f64,
    /// Right derivative of `ψ` at `t` (<= 0).
    slope: f64,
    /// `Σ_i w_i q_i (q_i - 2 x_i)`, the part of `φ(λ + t d)` besides `(λ + t d)ᵀ b`.
    cost: f64,
    /// Magnitude of the terms summed in `cost`, for rounding.
    cost_scale: f64,
}

/// `Σ_i (x_i s_i) x_i`: [`dot`] of `x ∘ s` with `x` (the same partial sums, so the same bits),
/// without storing `x ∘ s`.
#[inline]
fn weighted_square(x: &[f64], s: &[f64]) -> f64 {
    let n = x.len().min(s.len());
    let (x, s) = (&x[..n], &s[..n]);
    let mut acc = [0.0; 4];
    let (xc, sc) = (x.chunks_exact(4), s.chunks_exact(4));
    let (xr, sr) = (xc.remainder(), sc.remainder());
    for (a, w) in xc.zip(sc) {
        for j in 0..4 {
            acc[j] += (a[j] * w[j]) * a[j];
        }
    }
    let tail: f64 = xr.iter().zip(sr).map(|(a, w)| (a * w) * a).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Regime of the unclipped value `x` in `[l, u]` (at a bound counts as clipped).
#[inline]
fn regime(x: f64, l: f64, u: f64) -> i8 {
    (x >= u) as i8 - (x <= l) as i8
}

/// `ψ(t)` at `λ + t d` (`x = v + t c` unclipped); writes the regimes at `t` into `reg`.
#[inline]
fn psi_at(t: f64, dtb: f64, v: &[f64], c: &[f64], ad: &[f64], p: &QpProblem, reg: &mut [i8]) -> LineEval {
    let mut acc = 0.0;
    let mut slope = 0.0;
    let mut cost = 0.0;
    let mut cost_scale = 0.0;
    let n = v.len();
    let (c, ad, w, lower, upper, reg) = (&c[..n], &ad[..n], &p.w[..n], &p.lower[..n], &p.upper[..n], &mut reg[..n]);
    for i in 0..n {
        let x = v[i] + t * c[i];
        let (l, u) = (lower[i], upper[i]);
        let q = x.max(l).min(u);
        let r = regime(x, l, u);
        reg[i] = r;
        let free = if r == FREE { 1.0 } else { 0.0 };
        slope += free * ad[i] * c[i];
        acc += ad[i] * q;
        let ci = w[i] * q * (q - 2.0 * x);
        cost += ci;
        cost_scale += ci.abs();
    }
    LineEval { psi: dtb - acc, slope: -slope, cost, cost_scale }
}
