//! OpenSim's `SimmSpline`: the interpolating cubic spline SIMM and OpenSim use for joint
//! translations and moving path points.
//!
//! OpenSim documents the class as a "natural cubic spline", but its coefficient routine (from
//! SIMM, after Forsythe, Malcolm & Moler 1977, *Computer Methods for Mathematical
//! Computations*, routine SPLINE) does not use natural end conditions (zero second derivative at
//! the ends). With four or more knots it matches the spline's third derivative at each end to
//! that of the cubic through the four end knots; with three knots the second derivative is held
//! equal over both intervals (a parabola); with two knots the function is the straight line. So
//! the spline reproduces any cubic exactly. Outside the knot range the function continues as
//! the straight line with the end slope. This module implements that behaviour (written from the
//! mathematics, not copied), so that gait2392's knee translations and quadriceps moving points
//! evaluate exactly as in OpenSim.

/// Guard against zero-length knot intervals, as OpenSim does.
const TINY_INTERVAL: f64 = 1e-7;

/// A cubic spline through `(x[i], y[i])`, with per-interval coefficients
/// `s(t) = y[k] + b[k] (t - x[k]) + c[k] (t - x[k])^2 + d[k] (t - x[k])^3` on `[x[k], x[k+1]]`.
/// Units are those of the data (for gait2392: radians in, metres out).
#[derive(Clone, Debug, PartialEq)]
pub struct SimmSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

impl SimmSpline {
    /// Build the spline. Needs at least two knots with strictly increasing `x`.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<SimmSpline, String> {
        let n = x.len();
        if n != y.len() {
            return Err(format!("SimmSpline has {} x values but {} y values", n, y.len()));
        }
        if n < 2 {
            return Err(format!("SimmSpline needs at least 2 knots, found {n}"));
        }
        if !x.iter().chain(&y).all(|v| v.is_finite()) {
            return Err("SimmSpline knots must be finite numbers".into());
        }
        if x.windows(2).any(|w| w[1] <= w[0]) {
            return Err("SimmSpline x values must increase strictly".into());
        }
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        if n == 2 {
            let slope = (y[1] - y[0]) / (x[1] - x[0]).max(TINY_INTERVAL);
            b.fill(slope);
            return Ok(SimmSpline { x, y, b, c, d });
        }
        let h: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).max(TINY_INTERVAL)).collect();
        let delta: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();

        // Symmetric tridiagonal system in sigma (= s''/6 at the knots): diagonal `diag`,
        // off-diagonal h, right-hand side `rhs`.
        let mut diag = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            rhs[i] = delta[i] - delta[i - 1];
        }
        // End rows: -h0 s0 + h0 s1 = r0 and h s(n-2) - h s(n-1) = r(n-1). With three knots
        // r = 0 (equal second derivatives: a parabola); with more, r makes the end third
        // derivatives equal to those of the cubics through the first and last four knots
        // (third divided differences).
        diag[0] = -h[0];
        diag[n - 1] = -h[n - 2];
        if n > 3 {
            let third_first =
                (rhs[2] / (x[3] - x[1]).max(TINY_INTERVAL) - rhs[1] / (x[2] - x[0]).max(TINY_INTERVAL)) / (x[3] - x[0]).max(TINY_INTERVAL);
            let third_last = (rhs[n - 2] / (x[n - 1] - x[n - 3]).max(TINY_INTERVAL)
                - rhs[n - 3] / (x[n - 2] - x[n - 4]).max(TINY_INTERVAL))
                / (x[n - 1] - x[n - 4]).max(TINY_INTERVAL);
            rhs[0] = third_first * h[0] * h[0];
            rhs[n - 1] = -third_last * h[n - 2] * h[n - 2];
        }
        // Thomas algorithm (forward elimination, back substitution).
        for i in 1..n {
            let t = h[i - 1] / diag[i - 1];
            diag[i] -= t * h[i - 1];
            rhs[i] -= t * rhs[i - 1];
        }
        let mut sigma = vec![0.0; n];
        sigma[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            sigma[i] = (rhs[i] - h[i] * sigma[i + 1]) / diag[i];
        }
        for i in 0..n - 1 {
            b[i] = delta[i] - h[i] * (sigma[i + 1] + 2.0 * sigma[i]);
            c[i] = 3.0 * sigma[i];
            d[i] = (sigma[i + 1] - sigma[i]) / h[i];
        }
        // Slope at the last knot, used to extrapolate beyond it.
        b[n - 1] = delta[n - 2] + h[n - 2] * (sigma[n - 2] + 2.0 * sigma[n - 1]);
        c[n - 1] = 3.0 * sigma[n - 1];
        d[n - 1] = d[n - 2];
        Ok(SimmSpline { x, y, b, c, d })
    }

    /// The knots `(x, y)` the spline was built from.
    pub fn knots(&self) -> (&[f64], &[f64]) {
        (&self.x, &self.y)
    }

    /// The spline's value at `t`; beyond the knots, the straight line with the end slope.
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        if t <= self.x[0] {
            return self.y[0] + (t - self.x[0]) * self.b[0];
        }
        if t >= self.x[n - 1] {
            return self.y[n - 1] + (t - self.x[n - 1]) * self.b[n - 1];
        }
        // The interval [x[k], x[k+1]] containing t.
        let k = self.x.partition_point(|&xi| xi <= t).saturating_sub(1).min(n - 2);
        let dx = t - self.x[k];
        self.y[k] + dx * (self.b[k] + dx * (self.c[k] + dx * self.d[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cubic(t: f64) -> f64 {
        1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t
    }

    #[test]
    #[allow(clippy::approx_constant)] // gait2392's knots, as written in the model file
    fn interpolates_its_knots() {
        let x = vec![-2.0944, -1.22173, -0.523599, -0.349066, -0.174533, 0.159149, 2.0944];
        let y = vec![-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396];
        let s = SimmSpline::new(x.clone(), y.clone()).unwrap();
        for (xi, yi) in x.iter().zip(&y) {
            assert!((s.eval(*xi) - yi).abs() < 1e-12, "{xi}");
        }
    }

    #[test]
    fn reproduces_a_cubic_exactly_unlike_a_natural_spline() {
        // The Forsythe-Malcolm-Moler end conditions reproduce cubics; natural end conditions
        // (zero curvature at the ends) would not, since this cubic's ends are curved.
        let x = vec![-1.0, -0.6, 0.1, 0.5, 1.3, 2.0];
        let y: Vec<f64> = x.iter().map(|&t| cubic(t)).collect();
        let s = SimmSpline::new(x, y).unwrap();
        for i in 0..=60 {
            let t = -1.0 + 3.0 * i as f64 / 60.0;
            assert!((s.eval(t) - cubic(t)).abs() < 1e-12, "t = {t}: {} vs {}", s.eval(t), cubic(t));
        }
    }

    #[test]
    fn three_knots_give_the_parabola_and_two_the_line() {
        let q = |t: f64| 2.0 - t + 0.75 * t * t;
        let s = SimmSpline::new(vec![0.0, 0.4, 1.5], vec![q(0.0), q(0.4), q(1.5)]).unwrap();
        for t in [0.1, 0.3, 0.9, 1.4] {
            assert!((s.eval(t) - q(t)).abs() < 1e-12);
        }
        let l = SimmSpline::new(vec![-2.0944, 2.0944], vec![-0.0146, 0.0046]).unwrap();
        assert!((l.eval(0.0) - (-0.005)).abs() < 1e-15);
    }

    #[test]
    fn extrapolates_linearly_with_the_end_slopes() {
        let x = vec![-1.0, -0.6, 0.1, 0.5, 1.3, 2.0];
        let y: Vec<f64> = x.iter().map(|&t| cubic(t)).collect();
        let s = SimmSpline::new(x, y).unwrap();
        let slope = |t: f64| 2.0 - 6.0 * t + 1.5 * t * t;
        assert!((s.eval(2.5) - (cubic(2.0) + 0.5 * slope(2.0))).abs() < 1e-12);
        assert!((s.eval(-1.5) - (cubic(-1.0) - 0.5 * slope(-1.0))).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_knots() {
        assert!(SimmSpline::new(vec![0.0], vec![1.0]).is_err());
        assert!(SimmSpline::new(vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
        assert!(SimmSpline::new(vec![0.0, 1.0], vec![1.0]).is_err());
    }
}
