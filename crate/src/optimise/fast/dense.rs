//! The dense algebra of the in-house solvers (`m × m` systems, `m` the balanced rows, 5): a
//! vectorisable dot product and an in-place Cholesky factorisation and solve.

/// `Σ_i x_i y_i` with four partial sums (lets the compiler vectorise the reduction).
#[inline]
pub(super) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for j in 0..4 {
            acc[j] += a[j] * b[j];
        }
    }
    let tail: f64 = xr.iter().zip(yr).map(|(a, b)| a * b).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// In-place Cholesky `H = L Lᵀ` of the symmetric `m × m` row-major matrix (lower triangle read
/// and overwritten). Returns false if a pivot is not above `threshold(k)`.
pub(super) fn cholesky(h: &mut [f64], m: usize, threshold: impl Fn(usize) -> f64) -> bool {
    for k in 0..m {
        let mut dkk = h[k * m + k];
        for j in 0..k {
            dkk -= h[k * m + j] * h[k * m + j];
        }
        if dkk.is_nan() || dkk <= threshold(k) || dkk <= 0.0 {
            return false;
        }
        let lkk = dkk.sqrt();
        h[k * m + k] = lkk;
        for i in k + 1..m {
            let mut s = h[i * m + k];
            for j in 0..k {
                s -= h[i * m + j] * h[k * m + j];
            }
            h[i * m + k] = s / lkk;
        }
    }
    true
}

/// Solve `L Lᵀ x = rhs` in place with the factor from [`cholesky`].
pub(super) fn cholesky_solve(l: &[f64], m: usize, x: &mut [f64]) {
    for i in 0..m {
        let mut s = x[i];
        for j in 0..i {
            s -= l[i * m + j] * x[j];
        }
        x[i] = s / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = x[i];
        for j in i + 1..m {
            s -= l[j * m + i] * x[j];
        }
        x[i] = s / l[i * m + i];
    }
}
