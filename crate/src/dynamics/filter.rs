//! Zero-lag (forward-backward) Butterworth filtering of sampled series, gap-aware.
//!
//! The filter is designed by `sci-rs` (`butter_dyn`, second-order sections, equivalent to
//! `scipy.signal.butter(order, wn, btype, output="sos", fs=fs)`) and run forward and backward as
//! `sci-rs`'s `sosfiltfilt_dyn` does (same operations in the same order, so the same bits; see
//! [`ZeroLagFilter::filter`]): each end padded by an odd (point-symmetric) extension of
//! `3 × (2 × sections + 1 − trailing zero taps)` samples, each pass started from the
//! steady-state initial conditions, exactly as `scipy.signal.sosfiltfilt` with its defaults.
//!
//! # Order and cutoff conventions (explicit, see [`ButterworthSettings`])
//!
//! * `order` is the order of ONE pass, as `scipy.signal.butter` takes it. Run forward and
//!   backward, the magnitude response is squared and the phase cancels: `order = 2` is the usual
//!   biomechanics "4th-order zero-lag (Winter) filter". For a band-pass, `order = N` gives `2N`
//!   poles per pass, as in scipy.
//! * [`CutoffConvention::PerPass`] (the default, what scipy's and MATLAB's `filtfilt` users
//!   get): the given cutoff is the −3 dB frequency of one pass, so the forward-backward filter
//!   is at −6 dB there (for a 2nd-order low-pass its −3 dB point falls at ≈ 0.80 × cutoff).
//! * [`CutoffConvention::DoublePassCorrected`] (Winter 2009, §3.4.4.3; Robertson et al.,
//!   Research Methods in Biomechanics): the design cutoff is moved so that the forward-backward
//!   filter is at −3 dB at the given cutoff. For one pass of order `n`, two passes are at −3 dB
//!   where `|H|² = 1/√2`, that is at the analogue frequency `Ωc · C` (low-pass) or `Ωc / C`
//!   (high-pass) with `C = (√2 − 1)^(1/(2n))` (0.802 for `n = 2`). The correction is applied
//!   on the pre-warped frequency `Ω = tan(π f / fs)` of the bilinear transform, so it is exact
//!   for the digital filter: low-pass `f_design = fs/π · atan(tan(π fc/fs) / C)`, high-pass
//!   `f_design = fs/π · atan(tan(π fc/fs) · C)`. It is refused for band-pass filters, whose
//!   edges interact, rather than approximated.
//!
//! # Gaps
//!
//! A non-finite sample (NaN, ±∞) is a gap: it splits the series into runs of finite samples,
//! each filtered on its own (so no value is ever carried across a gap), and is passed through
//! unchanged. A run not longer than the padding (`scipy` refuses such input) is returned
//! unfiltered and reported in [`Filtered::unfiltered_runs`], never silently.

use crate::error::{Error, Result};
use crate::settings::{Band, ButterworthSettings, CutoffConvention};
use sci_rs::signal::filter::design::{DigitalFilter, FilterBandType, FilterOutputType, Sos, butter_dyn};
use sci_rs::signal::filter::sosfilt_zi_dyn;

/// A contiguous run of finite samples: `start..start + len` (sample indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// Index of the first sample.
    pub start: usize,
    /// Number of samples.
    pub len: usize,
}

/// The result of filtering one series.
#[derive(Clone, Debug, PartialEq)]
pub struct Filtered {
    /// Filtered samples, same length as the input; gaps (non-finite input) passed through.
    pub values: Vec<f64>,
    /// Runs of finite samples too short to filter (length ≤ [`ZeroLagFilter::min_len`] − 1),
    /// returned unfiltered.
    pub unfiltered_runs: Vec<Run>,
}

/// A designed zero-lag Butterworth filter for one sampling rate.
#[derive(Clone, Debug)]
pub struct ZeroLagFilter {
    sos: Vec<Sos<f64>>,
    /// Per section, the steady-state initial conditions of a unit step (`sosfilt_zi`): the same
    /// for every series, so computed once (sci-rs recomputes them on every call).
    zi: Vec<[f64; 2]>,
    pad: usize,
    settings: ButterworthSettings,
    sample_rate_hz: f64,
}

/// The lowest cutoff, as a fraction of the Nyquist frequency, a filter is designed for: at
/// 1e-5 an order-8 low-pass still passes DC within 2e-7 (measured), and sEMG at 20 kHz with a
/// 1 Hz edge is 1e-4.
pub const MIN_NORMALISED_CUTOFF: f64 = 1e-5;

/// `C = (√2 − 1)^(1/(2n))`: the ratio of the two-pass to the one-pass −3 dB analogue frequency
/// of an order-`n` Butterworth low-pass.
fn double_pass_factor(order: usize) -> f64 {
    (std::f64::consts::SQRT_2 - 1.0).powf(1.0 / (2.0 * order as f64))
}

impl ZeroLagFilter {
    /// Design the filter for samples at `sample_rate_hz` (Hz).
    ///
    /// Errors (never panics) on order 0, a non-positive or non-finite rate, frequencies not
    /// strictly between 0 and the Nyquist frequency (also after the double-pass correction), or
    /// below [`MIN_NORMALISED_CUTOFF`] of it.
    pub fn new(settings: ButterworthSettings, sample_rate_hz: f64) -> Result<Self> {
        let bad = |m: String| Err(Error::Setting(format!("Butterworth filter: {m}")));
        if settings.order == 0 || settings.order > 20 {
            return bad(format!("order {} must be between 1 and 20", settings.order));
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return bad(format!("sampling rate {sample_rate_hz} Hz must be positive"));
        }
        let nyq = sample_rate_hz / 2.0;
        let warp = |f: f64| (std::f64::consts::PI * f / sample_rate_hz).tan();
        let unwarp = |w: f64| w.atan() * sample_rate_hz / std::f64::consts::PI;
        let c = double_pass_factor(settings.order);
        let in_range = |f: f64| f.is_finite() && f > 0.0 && f < nyq;
        let (wn, btype) = match (settings.band, settings.cutoff) {
            (Band::LowPass { cutoff_hz: f }, _) | (Band::HighPass { cutoff_hz: f }, _) if !in_range(f) => {
                return bad(format!("cutoff {f} Hz must be between 0 and the Nyquist frequency {nyq} Hz"));
            }
            (Band::LowPass { cutoff_hz }, CutoffConvention::PerPass) => (vec![cutoff_hz], FilterBandType::Lowpass),
            (Band::LowPass { cutoff_hz }, CutoffConvention::DoublePassCorrected) => {
                (vec![unwarp(warp(cutoff_hz) / c)], FilterBandType::Lowpass)
            }
            (Band::HighPass { cutoff_hz }, CutoffConvention::PerPass) => (vec![cutoff_hz], FilterBandType::Highpass),
            (Band::HighPass { cutoff_hz }, CutoffConvention::DoublePassCorrected) => {
                (vec![unwarp(warp(cutoff_hz) * c)], FilterBandType::Highpass)
            }
            (Band::BandPass { .. }, CutoffConvention::DoublePassCorrected) => {
                return bad("the double-pass cutoff correction is defined here for low- and high-pass filters only".into());
            }
            (Band::BandPass { low_hz, high_hz }, CutoffConvention::PerPass) => {
                if !(in_range(low_hz) && in_range(high_hz) && low_hz < high_hz) {
                    return bad(format!("band {low_hz}-{high_hz} Hz must satisfy 0 < low < high < Nyquist frequency {nyq} Hz"));
                }
                (vec![low_hz, high_hz], FilterBandType::Bandpass)
            }
        };
        if wn.iter().any(|&f| !(f > 0.0 && f < nyq)) {
            return bad(format!("corrected cutoff {:?} Hz falls outside 0..{nyq} Hz", wn));
        }
        // Second-order sections lose precision as the cutoff nears 0 Hz relative to the rate
        // (a 6 Hz low-pass at 1 GHz passes DC with a gain of 1.14; sci-rs panics near 1e-15).
        if let Some(f) = wn.iter().find(|&&f| f < MIN_NORMALISED_CUTOFF * nyq) {
            let n = crate::settings::number;
            return bad(format!(
                "cutoff {} Hz is less than {} of the Nyquist frequency {} Hz, too \
                 narrow to design in double precision (check the sampling rate)",
                n(*f),
                n(MIN_NORMALISED_CUTOFF),
                n(nyq)
            ));
        }
        let sos = match butter_dyn(settings.order, wn, Some(btype), Some(false), Some(FilterOutputType::Sos), Some(sample_rate_hz)) {
            DigitalFilter::Sos(s) => s.sos,
            _ => return bad("the design did not return second-order sections".into()),
        };
        // The padding scipy's sosfiltfilt (and sci-rs) uses: 3 × ntaps, where sections whose
        // b2 and a2 are both zero (odd orders) shorten ntaps.
        let bz = sos.iter().filter(|s| s.b[2] == 0.0).count();
        let az = sos.iter().filter(|s| s.a[2] == 0.0).count();
        let pad = 3 * (2 * sos.len() + 1 - bz.min(az));
        let mut init = sos.clone();
        sosfilt_zi_dyn::<_, _, Sos<f64>>(init.iter_mut());
        let zi = init.iter().map(|s| [s.zi0, s.zi1]).collect();
        Ok(ZeroLagFilter { sos, zi, pad, settings, sample_rate_hz })
    }

    /// [`ZeroLagFilter::new`] for the filter of the settings at `path`
    /// (`settings.marker_filter`) applied to `data` (a file name) sampled at the rate
    /// `rate_field` gives (`motion.rate_hz`), every error naming all three:
    /// `settings.marker_filter: Butterworth filter for motion.txt at 0 Hz (motion.rate_hz):
    /// sampling rate 0 Hz must be positive`. The design's own messages name none of them, and a
    /// user must know which setting or file to change.
    pub fn for_setting(settings: ButterworthSettings, sample_rate_hz: f64, path: &str, data: &str, rate_field: &str) -> Result<Self> {
        ZeroLagFilter::new(settings, sample_rate_hz).map_err(|e| match e {
            Error::Setting(m) => Error::Setting(format!(
                "{path}: {}",
                m.replacen(
                    "Butterworth filter:",
                    &format!("Butterworth filter for {data} at {} Hz ({rate_field}):", crate::settings::number(sample_rate_hz)),
                    1
                )
            )),
            other => other,
        })
    }

    /// The settings it was designed from.
    pub fn settings(&self) -> &ButterworthSettings {
        &self.settings
    }
    /// The sampling rate it was designed for, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }
    /// The second-order sections `[b0, b1, b2, a0, a1, a2]` (scipy's `sos` rows).
    pub fn sections(&self) -> Vec<[f64; 6]> {
        self.sos.iter().map(|s| [s.b[0], s.b[1], s.b[2], s.a[0], s.a[1], s.a[2]]).collect()
    }
    /// The shortest run of finite samples that is filtered (`padding + 1`); shorter runs are
    /// returned unfiltered and reported.
    pub fn min_len(&self) -> usize {
        self.pad + 1
    }

    /// Filter one series; see the module docs for gaps and short runs.
    pub fn filter(&self, x: &[f64]) -> Filtered {
        let mut values = x.to_vec();
        let mut unfiltered_runs = Vec::new();
        self.filter_into(x, &mut values, &mut Vec::new(), &mut unfiltered_runs);
        Filtered { values, unfiltered_runs }
    }

    /// [`ZeroLagFilter::filter`] without allocating: `values` (same length as `x`) receives the
    /// filtered runs (samples outside them are left as they are: a caller passes a copy of `x`),
    /// `unfiltered` the short runs (appended), `scratch` is the padded series' buffer.
    pub fn filter_into(&self, x: &[f64], values: &mut [f64], scratch: &mut Vec<f64>, unfiltered: &mut Vec<Run>) {
        assert_eq!(x.len(), values.len(), "filter_into: {} samples into {}", x.len(), values.len());
        let mut i = 0;
        while i < x.len() {
            if !x[i].is_finite() {
                i += 1;
                continue;
            }
            let start = i;
            while i < x.len() && x[i].is_finite() {
                i += 1;
            }
            let run = &x[start..i];
            if run.len() > self.pad {
                self.filtfilt_run(run, &mut values[start..i], scratch);
            } else {
                unfiltered.push(Run { start, len: run.len() });
            }
        }
    }

    /// One run of finite samples (longer than the padding) forward and backward, into `out`:
    /// `sci-rs`'s `sosfiltfilt_dyn` (scipy's `sosfiltfilt`) with one buffer, the same
    /// floating-point operations in the same order, so the same result bit for bit.
    fn filtfilt_run(&self, x: &[f64], out: &mut [f64], ext: &mut Vec<f64>) {
        // The sections' one-sample step, started in the steady state of a step of height x0.
        if let ([s], [zi]) = (&self.sos[..], &self.zi[..]) {
            // One section (the 2nd-order low-pass of markers and plates): its state in registers.
            let (b0, b1, b2, a1, a2) = (s.b[0], s.b[1], s.b[2], s.a[1], s.a[2]);
            let start = |x0: f64| {
                let (mut z0, mut z1) = (zi[0] * x0, zi[1] * x0);
                move |x: f64| {
                    let x_new = b0 * x + z0;
                    z0 = b1 * x - a1 * x_new + z1;
                    z1 = b2 * x - a2 * x_new;
                    x_new
                }
            };
            filtfilt_with(x, out, ext, self.pad, start);
        } else {
            let start = |x0: f64| {
                let mut state: Vec<[f64; 2]> = self.zi.iter().map(|z| [z[0] * x0, z[1] * x0]).collect();
                move |x: f64| {
                    self.sos.iter().zip(state.iter_mut()).fold(x, |x, (s, z)| {
                        let x_new = s.b[0] * x + z[0];
                        z[0] = s.b[1] * x - s.a[1] * x_new + z[1];
                        z[1] = s.b[2] * x - s.a[2] * x_new;
                        x_new
                    })
                }
            };
            filtfilt_with(x, out, ext, self.pad, start);
        }
    }
}

/// `sosfiltfilt` of one run `x` (longer than `n`, the padding) into `out`, with the cascade's
/// step from `start(x0)`: the forward pass over the odd extension (`2 x[0] − x[n − i]` before,
/// `2 x[last] − x[last − 1 − j]` after) into `ext`, then the backward pass from its end, stopped
/// at the run's first sample (scipy filters the left padding too, and drops it).
fn filtfilt_with<S: FnMut(f64) -> f64>(x: &[f64], out: &mut [f64], ext: &mut Vec<f64>, n: usize, start: impl Fn(f64) -> S) {
    let len = x.len();
    debug_assert!(len > n && out.len() == len);
    let (first, last) = (x[0], x[len - 1]);
    ext.clear();
    let mut step = start(2.0 * first - x[n]);
    ext.extend((0..n).map(|i| step(2.0 * first - x[n - i])));
    ext.extend(x.iter().map(|&v| step(v)));
    ext.extend((0..n).map(|j| step(2.0 * last - x[len - 2 - j])));
    let mut step = start(ext[ext.len() - 1]);
    for &v in ext[n + len..].iter().rev() {
        step(v);
    }
    for (o, &v) in out.iter_mut().zip(&ext[n..n + len]).rev() {
        *o = step(v);
    }
}

/// Filter `x` (samples at `sample_rate_hz`, Hz) with a newly designed filter: a convenience
/// for one-off use; design once with [`ZeroLagFilter::new`] to filter many channels.
pub fn filtfilt(settings: ButterworthSettings, sample_rate_hz: f64, x: &[f64]) -> Result<Filtered> {
    Ok(ZeroLagFilter::new(settings, sample_rate_hz)?.filter(x))
}

/// Describe the short runs of a [`Filtered`] for a report: `what` names the channel, times are
/// `t0 + index / rate` seconds.
pub fn describe_unfiltered(what: &str, runs: &[Run], t0: f64, sample_rate_hz: f64) -> Vec<String> {
    runs.iter()
        .map(|r| {
            format!(
                "{what}: {} samples from {:.3} s to {:.3} s between gaps are too few to filter and were left unfiltered",
                r.len,
                t0 + r.start as f64 / sample_rate_hz,
                t0 + (r.start + r.len - 1) as f64 / sample_rate_hz
            )
        })
        .collect()
}

/// Fill every gap (a run of frames with a missing component) of at most `max` frames inside
/// `traj` by the cubic through the two known samples on each side (Lagrange), or the line
/// through the one on each side where a side has only one; gaps at the ends, and longer ones,
/// are left. Returns the filled runs as (first, last) frames.
pub fn fill_gaps(traj: &mut [crate::geom::Vec3], max: usize) -> Vec<(usize, usize)> {
    let known = |p: &crate::geom::Vec3| p.iter().all(|x| x.is_finite());
    let n = traj.len();
    let mut filled = Vec::new();
    if max == 0 {
        return filled;
    }
    let mut f = 0;
    while f < n {
        if known(&traj[f]) {
            f += 1;
            continue;
        }
        let start = f;
        while f < n && !known(&traj[f]) {
            f += 1;
        }
        let end = f; // first known frame after the gap, or n
        if start == 0 || end == n || end - start > max {
            continue;
        }
        // Knots: up to two known frames each side, contiguous with the gap.
        let mut knots: Vec<usize> = vec![start - 1, end];
        if start >= 2 && known(&traj[start - 2]) && end + 1 < n && known(&traj[end + 1]) {
            knots = vec![start - 2, start - 1, end, end + 1];
        }
        for g in start..end {
            let x = g as f64;
            let mut p = crate::geom::Vec3::zeros();
            for (i, &ki) in knots.iter().enumerate() {
                let w: f64 =
                    knots.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, &kj)| (x - kj as f64) / (ki as f64 - kj as f64)).product();
                p += traj[ki] * w;
            }
            traj[g] = p;
        }
        filled.push((start, end - 1));
    }
    filled
}
