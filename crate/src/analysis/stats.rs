//! The study's statistics (method.md §11): paired t test, Kruskal–Wallis H test with the tie
//! correction, and simple linear regression with R, the standard error of the estimate and the
//! slope's p value. Distributions from `statrs`.

use statrs::distribution::{ChiSquared, ContinuousCDF, StudentsT};

/// A paired t test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairedT {
    /// Mean of the differences `a - b`.
    pub mean_difference: f64,
    /// t statistic.
    pub t: f64,
    /// Degrees of freedom, n - 1.
    pub df: f64,
    /// Two-sided p value.
    pub p: f64,
}

/// Paired t test of `a` against `b` (same length, at least 2 pairs). `None` when undefined
/// (fewer than 2 pairs, or differences with no spread and a zero mean).
pub fn paired_t(a: &[f64], b: &[f64]) -> Option<PairedT> {
    let n = a.len();
    if n < 2 || b.len() != n {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let df = (n - 1) as f64;
    if var == 0.0 {
        // Identical differences: no spread; p is 1 for a zero mean, 0 otherwise.
        return (mean != 0.0).then_some(PairedT { mean_difference: mean, t: mean.signum() * f64::INFINITY, df, p: 0.0 });
    }
    let t = mean / (var / n as f64).sqrt();
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(PairedT { mean_difference: mean, t, df, p: 2.0 * dist.sf(t.abs()) })
}

/// A Kruskal–Wallis H test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KruskalWallis {
    /// H statistic, corrected for ties.
    pub h: f64,
    /// Degrees of freedom, groups - 1.
    pub df: f64,
    /// p value from the chi-squared approximation.
    pub p: f64,
}

/// Kruskal–Wallis test of `groups` (at least 2 non-empty groups): ranks with ties averaged,
/// H divided by 1 - Σ(t³ - t) / (N³ - N). `None` when undefined (all values equal, or fewer than
/// two non-empty groups).
pub fn kruskal_wallis(groups: &[&[f64]]) -> Option<KruskalWallis> {
    let groups: Vec<&[f64]> = groups.iter().copied().filter(|g| !g.is_empty()).collect();
    if groups.len() < 2 {
        return None;
    }
    let mut all: Vec<(f64, usize)> = groups.iter().enumerate().flat_map(|(g, v)| v.iter().map(move |x| (*x, g))).collect();
    if all.iter().any(|(x, _)| !x.is_finite()) {
        return None;
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let n = all.len();
    let mut rank_sum = vec![0.0; groups.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        // Ranks i+1 ..= j+1 share their mean.
        let r = (i + j) as f64 / 2.0 + 1.0;
        for item in &all[i..=j] {
            rank_sum[item.1] += r;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    let nf = n as f64;
    let correction = 1.0 - ties / (nf * nf * nf - nf);
    if correction <= 0.0 {
        return None;
    }
    let h0 = 12.0 / (nf * (nf + 1.0)) * groups.iter().zip(&rank_sum).map(|(g, r)| r * r / g.len() as f64).sum::<f64>() - 3.0 * (nf + 1.0);
    let h = h0 / correction;
    let df = (groups.len() - 1) as f64;
    let p = ChiSquared::new(df).ok()?.sf(h.max(0.0));
    Some(KruskalWallis { h, df, p })
}

/// A simple linear regression y = intercept + slope x.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Regression {
    /// Slope.
    pub slope: f64,
    /// Intercept.
    pub intercept: f64,
    /// Pearson correlation coefficient R.
    pub r: f64,
    /// Standard error of the estimate, sqrt(Σ residual² / (n - 2)), in y's units.
    pub see: f64,
    /// Two-sided p value of the slope (t test with n - 2 degrees of freedom).
    pub p: f64,
}

/// Least-squares regression of `y` on `x` (same length, at least 3 points, x not constant).
pub fn regression(x: &[f64], y: &[f64]) -> Option<Regression> {
    let n = x.len();
    if n < 3 || y.len() != n {
        return None;
    }
    let nf = n as f64;
    let (mx, my) = (x.iter().sum::<f64>() / nf, y.iter().sum::<f64>() / nf);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = x.iter().zip(y).map(|(a, b)| (b - intercept - slope * a).powi(2)).sum();
    let see = (sse / (nf - 2.0)).sqrt();
    let r = if syy == 0.0 { 0.0 } else { sxy / (sxx * syy).sqrt() };
    let df = nf - 2.0;
    let p = if sse == 0.0 {
        0.0
    } else {
        let t = slope / (see / sxx.sqrt());
        2.0 * StudentsT::new(0.0, 1.0, df).ok()?.sf(t.abs())
    };
    Some(Regression { slope, intercept, r, see, p })
}

/// Mean and sample standard deviation (n - 1); SD is 0 for one value.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, 0.0);
    }
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt())
}
