//! Repetitions of a squat (method.md §11): found from the knee flexion angle, then time-normalised
//! to 0–100 % with the maximum knee flexion at 50 % (a piecewise-linear warp).
//!
//! Detection, every threshold a documented setting ([`RepetitionSettings`]):
//! 1. the angle (the mean of both knees where both are known) is smoothed by a centred moving
//!    average (`smoothing_s`, default 0.1 s) and its standing level and depth are the 5th and 95th
//!    percentiles over the trial;
//! 2. a repetition is a stretch above `enter` (default 30 % of the depth), closed only when the
//!    angle falls below `exit` (default 15 %): the hysteresis keeps noise and a pause at any depth
//!    from splitting one squat in two;
//! 3. its start and end are pushed outwards to where the angle comes back within `rest`
//!    (default 10 %) of the standing level or to a local minimum, and its peak is the maximum of
//!    the smoothed angle;
//! 4. a repetition whose peak does not reach `full` (default 70 %) of the depth, or that is cut by
//!    the trial's ends, is reported as partial and left out of the statistics.

use crate::settings::RepetitionSettings;
use serde::{Deserialize, Serialize};

/// One detected repetition: frame indices into the trial.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Repetition {
    /// First frame (standing, before the descent).
    pub start: usize,
    /// Frame of maximum knee flexion.
    pub peak: usize,
    /// Last frame (standing, after the ascent).
    pub end: usize,
    /// Peak knee flexion (smoothed), deg.
    pub peak_flexion_deg: f64,
    /// Whether it is complete (deep enough and inside the trial); partial ones are not used.
    pub complete: bool,
}

/// The knee flexion angle used for detection: the mean of both knees where both are finite,
/// else the one that is.
pub fn detection_angle(left: &[f64], right: &[f64]) -> Vec<f64> {
    left.iter()
        .zip(right)
        .map(|(l, r)| match (l.is_finite(), r.is_finite()) {
            (true, true) => 0.5 * (l + r),
            (true, false) => *l,
            (false, true) => *r,
            (false, false) => f64::NAN,
        })
        .collect()
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let pos = p * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() { sorted[i] * (1.0 - f) + sorted[i + 1] * f } else { sorted[i] }
}

/// Find the repetitions in a knee flexion angle (deg) sampled at `rate_hz`. Frames with a
/// non-finite angle are bridged by the neighbouring values for detection only.
pub fn detect(angle_deg: &[f64], rate_hz: f64, s: &RepetitionSettings) -> Vec<Repetition> {
    let n = angle_deg.len();
    let finite: Vec<f64> = angle_deg.iter().copied().filter(|x| x.is_finite()).collect();
    if n < 3 || finite.len() < 3 {
        return Vec::new();
    }
    // Fill gaps with the last finite value (or the first one at the start).
    let mut filled = Vec::with_capacity(n);
    let mut last = finite[0];
    for &a in angle_deg {
        if a.is_finite() {
            last = a;
        }
        filled.push(last);
    }
    let half = (s.smoothing_s * rate_hz / 2.0).round().max(0.0) as usize;
    let mut prefix = vec![0.0; n + 1];
    for i in 0..n {
        prefix[i + 1] = prefix[i] + filled[i];
    }
    let smooth: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect();
    let mut sorted = smooth.clone();
    sorted.sort_by(f64::total_cmp);
    let low = percentile(&sorted, 0.05);
    let high = percentile(&sorted, 0.95);
    let depth = high - low;
    // Less than a degree of squatting (or no finite angle): nothing to find.
    if depth.is_nan() || depth <= 1.0 {
        return Vec::new();
    }
    let level = |f: f64| low + f * depth;
    let mut reps = Vec::new();
    let mut i = 0;
    while i < n {
        if smooth[i] <= level(s.enter) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < n && smooth[j] >= level(s.exit) {
            j += 1;
        }
        // [i, j): the repetition's core. Extend outwards to rest or a local minimum.
        let mut start = i;
        while start > 0 && smooth[start - 1] < smooth[start] && smooth[start] > level(s.rest) {
            start -= 1;
        }
        let mut end = j.min(n - 1);
        while end + 1 < n && smooth[end + 1] < smooth[end] && smooth[end] > level(s.rest) {
            end += 1;
        }
        let peak = (start..=end).max_by(|&a, &b| smooth[a].total_cmp(&smooth[b])).expect("non-empty");
        let cut = start == 0 || j >= n;
        reps.push(Repetition { start, peak, end, peak_flexion_deg: smooth[peak], complete: !cut && smooth[peak] >= level(s.full) });
        i = j.max(end) + 1;
    }
    reps
}

/// A signal over a repetition, time-normalised: `points` values from 0 to 100 %, the start at
/// 0 %, the peak at 50 %, the end at 100 %, linear in time on each half. `None` if a value it
/// needs is not finite.
pub fn normalise(signal: &[f64], rep: &Repetition, points: usize) -> Option<Vec<f64>> {
    let points = points.max(3);
    let mut out = Vec::with_capacity(points);
    for k in 0..points {
        let pct = 100.0 * k as f64 / (points - 1) as f64;
        let t = if pct <= 50.0 {
            rep.start as f64 + (rep.peak - rep.start) as f64 * pct / 50.0
        } else {
            rep.peak as f64 + (rep.end - rep.peak) as f64 * (pct - 50.0) / 50.0
        };
        out.push(sample(signal, t)?);
    }
    Some(out)
}

/// The signal at fractional frame `t` (linear interpolation between frames); `None` outside
/// it or where a value it needs is missing.
pub fn sample(signal: &[f64], t: f64) -> Option<f64> {
    let (i, f) = (t.floor() as usize, t.fract());
    let v = if f == 0.0 || i + 1 >= signal.len() { *signal.get(i)? } else { signal[i] * (1.0 - f) + signal[i + 1] * f };
    v.is_finite().then_some(v)
}

/// Mean and sample SD curves over repetitions' normalised curves (all the same length).
pub fn mean_sd_curves(curves: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let len = curves.first().map_or(0, Vec::len);
    (0..len)
        .map(|k| {
            let col: Vec<f64> = curves.iter().map(|c| c[k]).collect();
            super::stats::mean_sd(&col)
        })
        .unzip()
}
