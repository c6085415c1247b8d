//! Clarabel's polish (see [`super::clarabel`], "Polish"): from Clarabel's interior point, the
//! active set is guessed, the reduced equality-constrained problem on the free variables solved,
//! and the guess corrected by the bound multipliers' signs.
//!
//! The reference solver must not share code with the solver it checks: the `m × m` systems here
//! are factorised by nalgebra's Cholesky, not by the fast solver's own ([`super::fast`]).

// Index loops mirror the formulas (rows k, variables i) in this numerical code.
#![allow(clippy::needless_range_loop)]

use super::QpProblem;
use super::clarabel::{
    POLISH_ACTIVE, POLISH_CURVATURE_FLOOR, POLISH_NEWTON_CONVERGED, POLISH_NEWTON_STEPS, POLISH_PROXIMAL, POLISH_ROUNDS, POLISH_SIGN,
};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// The Cholesky factor of `H + shift I`, `H` the symmetric `m × m` row-major matrix of which
/// the lower triangle is filled (`hm[k * m + j]`, `j <= k`); `None` if it is not positive
/// definite.
fn factorise(hm: &[f64], m: usize, shift: f64) -> Option<Cholesky<f64, Dyn>> {
    let h = DMatrix::from_fn(m, m, |r, c| hm[r.max(c) * m + r.min(c)] + if r == c { shift } else { 0.0 });
    Cholesky::new(h)
}

/// `x ← H⁻¹ x` with the factor of [`factorise`].
fn solve_in_place(f: &Cholesky<f64, Dyn>, x: &mut [f64]) {
    let mut v = DVector::from_column_slice(x);
    f.solve_mut(&mut v);
    x.copy_from_slice(v.as_slice());
}

/// The outcome of [`active_set_rounds`].
pub(super) struct Attempt {
    pub q: Vec<f64>,
    pub lambda: Vec<f64>,
    /// The last round changed no regime (or the multipliers were not unique).
    pub settled: bool,
    /// The free columns span the rows (unique multipliers, sign test done).
    pub full_rank: bool,
}

/// Up to [`POLISH_ROUNDS`] rounds of the reduced solve from `regime` (Newton for cubic terms
/// starting at `start`), fixing free variables that leave the box and freeing fixed ones whose
/// bound multiplier `φ'(q) - Aᵀλ` has the wrong sign (`>= 0` at a lower bound, `<= 0` at an upper
/// one).
pub(super) fn active_set_rounds(p: &QpProblem, mut regime: Vec<i8>, mut start: Vec<f64>) -> Attempt {
    let n = p.n;
    let mut q = vec![0.0; n];
    let mut lambda = vec![0.0; p.m];
    let mut atl = vec![0.0; n];
    let mut mag = vec![0.0; n];
    let mut settled = false;
    let mut full_rank = true;
    for _ in 0..POLISH_ROUNDS {
        q.copy_from_slice(&start);
        full_rank = reduced_solve(p, &regime, &mut q, &mut lambda, &mut atl, &mut mag);
        if !full_rank {
            // Multipliers not unique: no sign test possible; feasibility and cost decide.
            settled = true;
            break;
        }
        settled = true;
        for i in 0..n {
            // A cubic term's Newton iteration approaches a bound where its curvature vanishes only
            // linearly (halving the distance per step): within POLISH_ACTIVE it is taken as there,
            // and the sign test decides.
            let near = if term(p, i) == Term::Cubic { POLISH_ACTIVE } else { 0.0 };
            let r = match regime[i] {
                0 if q[i] < p.lower[i] + near => -1,
                0 if q[i] > p.upper[i] - near => 1,
                0 => 0,
                r if f64::from(r) * (atl[i] - p.cost_derivative(i, q[i])) < -POLISH_SIGN * (1.0 + mag[i]) => {
                    // Freed: a cubic term's Newton starts at its Lagrangian minimiser, not at the
                    // bound (where it may have no curvature).
                    start[i] = lagrangian_minimiser(p, i, atl[i]);
                    0
                }
                r => r,
            };
            settled &= r == regime[i];
            regime[i] = r;
        }
        if settled {
            break;
        }
    }
    Attempt { q, lambda, settled, full_rank }
}

/// How polish treats a free variable: by the shape of its cost `c q + w q² + d |q|³`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Term {
    /// `d = 0`, `w > 0`: stationarity `c + 2 w q = (Aᵀλ)` is linear, solved exactly.
    Quadratic,
    /// `d = w = 0`: no curvature; a proximal step of weight [`POLISH_PROXIMAL`].
    Linear,
    /// `d > 0`: Newton steps on `c + 2 w q + 3 d q |q| = (Aᵀλ)`.
    Cubic,
}

/// The shape of variable `i`'s cost.
fn term(p: &QpProblem, i: usize) -> Term {
    if p.cubic[i] > 0.0 {
        Term::Cubic
    } else if p.w[i] > 0.0 {
        Term::Quadratic
    } else {
        Term::Linear
    }
}

/// The minimiser over `[l_i, u_i]` of variable `i`'s cost minus `s q` (its Lagrangian term at the
/// price `s = (Aᵀλ)_i`) for a cost with a cubic term: the root of `φ'(q) = s`, clipped.
fn lagrangian_minimiser(p: &QpProblem, i: usize, s: f64) -> f64 {
    let (c, w, d) = (p.linear[i], p.w[i], p.cubic[i]);
    let q = if term(p, i) != Term::Cubic {
        return p.lower[i].max(p.upper[i].min(if w > 0.0 { (s - c) / (2.0 * w) } else { 0.5 * (p.lower[i] + p.upper[i]) }));
    } else if s >= c {
        // c + 2 w q + 3 d q² = s on q >= 0.
        (-2.0 * w + (4.0 * w * w + 12.0 * d * (s - c)).sqrt()) / (6.0 * d)
    } else {
        // c + 2 w q - 3 d q² = s on q < 0.
        (2.0 * w - (4.0 * w * w + 12.0 * d * (c - s)).sqrt()) / (6.0 * d)
    };
    q.clamp(p.lower[i], p.upper[i])
}

/// Curvature polish uses for variable `i` at `q`: `φ''(q) = 2 w + 6 d |q|` (floored for a cubic
/// term at 0), or [`POLISH_PROXIMAL`] for a linear term.
fn curvature(p: &QpProblem, i: usize, q: f64) -> f64 {
    match term(p, i) {
        Term::Quadratic => 2.0 * p.w[i],
        Term::Linear => POLISH_PROXIMAL,
        Term::Cubic => (2.0 * p.w[i] + 6.0 * p.cubic[i] * q.abs()).max(POLISH_CURVATURE_FLOOR * p.cubic[i]),
    }
}

/// The reduced KKT system with the variables of nonzero `regime` fixed at their bound (`-1`
/// lower, `1` upper): `A_F q_F = b - A_B q_B` and `φ_i'(q_i) = (A_Fᵀλ)_i` on the free set.
///
/// Each step linearises stationarity at the current `q` (curvature `h_i`, [`curvature`]):
/// `q_i ← q_i + ((Aᵀλ)_i - φ_i'(q_i)) / h_i` with `(A_F diag(1/h_F) A_Fᵀ) λ = b - A_B q_B - Σ_F
/// a_i (q_i - φ_i'(q_i) / h_i)`. For quadratic terms that is exact in one step, `q_i = ((Aᵀλ)_i -
/// c_i) / 2 w_i` whatever the start; for linear terms it is the smallest correction (in the
/// proximal metric) that meets the moments, plus a step of `-(c - Aᵀλ) / h` along the free
/// set's null space, which vanishes on an optimal face; for cubic terms Newton's method from
/// Clarabel's point (`q` on entry), at most [`POLISH_NEWTON_STEPS`] steps.
///
/// Writes `q`, `λ`, `Aᵀλ` and `Σ_k |a_ki λ_k|`. Returns whether the free columns span the rows; if
/// not, `λ` is one solution of the (consistent, if the guess is right) singular system, from the
/// regularised system and iterative refinement, and only `q` is meaningful.
fn reduced_solve(p: &QpProblem, regime: &[i8], q: &mut [f64], lambda: &mut [f64], atl: &mut [f64], mag: &mut [f64]) -> bool {
    let (m, n) = (p.m, p.n);
    let mut rhs0 = p.b.clone();
    for i in 0..n {
        if regime[i] != 0 {
            q[i] = if regime[i] < 0 { p.lower[i] } else { p.upper[i] };
            for k in 0..m {
                rhs0[k] -= p.a[k * n + i] * q[i];
            }
        }
    }
    // Only cubic terms need more than one step.
    let newton = (0..n).any(|i| regime[i] == 0 && term(p, i) == Term::Cubic);
    let steps = if newton { POLISH_NEWTON_STEPS } else { 1 };
    let mut s = vec![0.0; n]; // 1 / h_i
    let mut base = vec![0.0; n]; // q_i - φ'(q_i) / h_i
    let mut hm = vec![0.0; m * m];
    let mut factor = None;
    let mut diag = vec![0.0; m];
    let mut rhs = vec![0.0; m];
    for _ in 0..steps {
        hm.fill(0.0);
        diag.fill(0.0);
        rhs.copy_from_slice(&rhs0);
        for i in 0..n {
            s[i] = 1.0 / curvature(p, i, q[i]);
            // The rank test's scale: a cubic term's curvature at full activation, since near 0
            // (where the fixed ones are) it vanishes and would make every pivot look small.
            let scale = if term(p, i) == Term::Cubic { 1.0 / curvature(p, i, q[i].abs().max(1.0)) } else { s[i] };
            for k in 0..m {
                diag[k] += p.a[k * n + i] * p.a[k * n + i] * scale;
            }
            if regime[i] != 0 {
                continue;
            }
            base[i] = match term(p, i) {
                Term::Quadratic => -p.linear[i] * 0.5 / p.w[i],
                _ => q[i] - p.cost_derivative(i, q[i]) * s[i],
            };
            for k in 0..m {
                rhs[k] -= p.a[k * n + i] * base[i];
                for j in 0..=k {
                    hm[k * m + j] += p.a[k * n + i] * p.a[j * n + i] * s[i];
                }
            }
        }
        factor = factorise(&hm, m, 0.0).filter(|f| (0..m).all(|k| f.l_dirty()[(k, k)].powi(2) > 1e-12 * diag[k]));
        lambda.copy_from_slice(&rhs);
        if let Some(f) = &factor {
            solve_in_place(f, lambda);
        } else {
            let top = diag.iter().fold(0.0_f64, |r, x| r.max(*x)).max(f64::MIN_POSITIVE);
            match factorise(&hm, m, 1e-10 * top) {
                None => lambda.fill(0.0),
                Some(f) => {
                    // λ ← λ + (H + εI)⁻¹ (rhs - H λ): converges on the range of H.
                    lambda.fill(0.0);
                    let mut r = vec![0.0; m];
                    for _ in 0..20 {
                        for k in 0..m {
                            r[k] = rhs[k] - (0..m).map(|j| hm[k.max(j) * m + k.min(j)] * lambda[j]).sum::<f64>();
                        }
                        solve_in_place(&f, &mut r);
                        for k in 0..m {
                            lambda[k] += r[k];
                        }
                    }
                }
            }
        }
        let mut step: f64 = 0.0;
        for i in 0..n {
            atl[i] = (0..m).map(|k| p.a[k * n + i] * lambda[k]).sum();
            mag[i] = (0..m).map(|k| (p.a[k * n + i] * lambda[k]).abs()).sum();
            if regime[i] == 0 {
                let new = match term(p, i) {
                    Term::Quadratic => (atl[i] - p.linear[i]) * 0.5 / p.w[i],
                    _ => base[i] + atl[i] * s[i],
                };
                step = step.max((new - q[i]).abs());
                q[i] = new;
            }
        }
        if step <= POLISH_NEWTON_CONVERGED {
            break;
        }
    }
    // With large multipliers (reserves: 2ρ r per N·m) a free q_i = (Aᵀλ)_i / 2w_i is a small
    // difference of large terms; refine q itself on the moment residual, whose corrections are
    // small (no cancellation).
    if let Some(f) = &factor {
        let mut e = vec![0.0; m];
        for _ in 0..2 {
            for k in 0..m {
                e[k] = rhs0[k] - (0..n).filter(|&i| regime[i] == 0).map(|i| p.a[k * n + i] * q[i]).sum::<f64>();
            }
            solve_in_place(f, &mut e);
            for i in (0..n).filter(|&i| regime[i] == 0) {
                q[i] += s[i] * (0..m).map(|k| p.a[k * n + i] * e[k]).sum::<f64>();
            }
            for k in 0..m {
                lambda[k] += e[k];
            }
        }
    }
    factor.is_some()
}
