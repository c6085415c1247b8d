//! Zero-lag Butterworth filter specifications: the settings of the marker, force-plate and
//! sEMG filters (what [`crate::dynamics::filter::ZeroLagFilter`] designs from), with their range
//! checks. Frequencies in Hz.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Which band the Butterworth filter passes. Frequencies in Hz.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Band {
    /// Passes frequencies below `cutoff_hz`.
    LowPass {
        /// Cutoff frequency, Hz (meaning set by [`CutoffConvention`]).
        cutoff_hz: f64,
    },
    /// Passes frequencies above `cutoff_hz`.
    HighPass {
        /// Cutoff frequency, Hz (meaning set by [`CutoffConvention`]).
        cutoff_hz: f64,
    },
    /// Passes frequencies between `low_hz` and `high_hz` (each the −3 dB edge of one pass).
    BandPass {
        /// Lower edge, Hz.
        low_hz: f64,
        /// Upper edge, Hz.
        high_hz: f64,
    },
}

/// What the cutoff frequency of a [`ButterworthSettings`] means; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CutoffConvention {
    /// The cutoff is the −3 dB point of ONE pass (the zero-lag filter is at −6 dB there), as
    /// `scipy.signal.sosfiltfilt(butter(order, fc))` gives. Default.
    #[default]
    PerPass,
    /// The cutoff is the −3 dB point of the whole forward-backward filter (Winter's
    /// correction, exact on the pre-warped frequency). Low-pass and high-pass only.
    DoublePassCorrected,
}

/// A zero-lag Butterworth filter specification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ButterworthSettings {
    /// Order of one pass (scipy's `N`); the forward-backward filter has twice the attenuation
    /// slope. `2` = the usual "4th-order zero-lag" filter of biomechanics.
    pub order: usize,
    /// Pass band and its frequencies, Hz.
    pub band: Band,
    /// What the cutoff means.
    #[serde(default)]
    pub cutoff: CutoffConvention,
}

impl ButterworthSettings {
    /// A low-pass filter of one-pass order `order`, cutoff `cutoff_hz` per pass.
    pub fn low_pass(order: usize, cutoff_hz: f64) -> Self {
        ButterworthSettings { order, band: Band::LowPass { cutoff_hz }, cutoff: CutoffConvention::PerPass }
    }
    /// A high-pass filter of one-pass order `order`, cutoff `cutoff_hz` per pass.
    pub fn high_pass(order: usize, cutoff_hz: f64) -> Self {
        ButterworthSettings { order, band: Band::HighPass { cutoff_hz }, cutoff: CutoffConvention::PerPass }
    }
    /// A band-pass filter of one-pass order `order` (`2 × order` poles), edges in Hz.
    pub fn band_pass(order: usize, low_hz: f64, high_hz: f64) -> Self {
        ButterworthSettings { order, band: Band::BandPass { low_hz, high_hz }, cutoff: CutoffConvention::PerPass }
    }
    /// The same filter with another cutoff convention.
    pub fn with_cutoff(mut self, cutoff: CutoffConvention) -> Self {
        self.cutoff = cutoff;
        self
    }
    /// Marker positions (method.md §10): 2nd order per pass, 6 Hz low-pass.
    pub fn markers() -> Self {
        Self::low_pass(2, 6.0)
    }
    /// Force-plate channels (method.md §10): 2nd order per pass, 10 Hz low-pass.
    pub fn force_plates() -> Self {
        Self::low_pass(2, 10.0)
    }
    /// sEMG band-pass before rectification (method.md §11): 2nd order per pass, 40–450 Hz.
    pub fn emg_band_pass() -> Self {
        Self::band_pass(2, 40.0, 450.0)
    }
    /// sEMG linear envelope after full-wave rectification (method.md §11): 2nd order per pass,
    /// 40 Hz low-pass.
    pub fn emg_envelope() -> Self {
        Self::low_pass(2, 40.0)
    }
}

impl ButterworthSettings {
    /// The band's frequencies with their JSON paths below the settings' (`band.low_pass.cutoff_hz`).
    fn frequencies(&self) -> Vec<(&'static str, f64)> {
        match self.band {
            Band::LowPass { cutoff_hz } => vec![("band.low_pass.cutoff_hz", cutoff_hz)],
            Band::HighPass { cutoff_hz } => vec![("band.high_pass.cutoff_hz", cutoff_hz)],
            Band::BandPass { low_hz, high_hz } => vec![("band.band_pass.low_hz", low_hz), ("band.band_pass.high_hz", high_hz)],
        }
    }

    /// Range-check a filter of the settings (`path` is its own, e.g.
    /// `settings.inverse_dynamics.plates.filter`): the order of one pass 1 to 8
    /// ([`crate::settings::FILTER_ORDER`]), every frequency in `hz`, a band-pass's `low_hz` below
    /// its `high_hz`, and the double-pass correction only on low- and high-pass filters. The
    /// frequencies must also lie below the Nyquist frequency of the data, checked where the
    /// rate is known ([`ButterworthSettings::check_rate`]).
    pub fn check(&self, path: &str, hz: crate::settings::Range) -> std::result::Result<(), String> {
        let (lo, hi) = crate::settings::FILTER_ORDER;
        crate::settings::check_count(&format!("{path}.order"), self.order, lo, hi)?;
        for (field, f) in self.frequencies() {
            hz.check(&format!("{path}.{field}"), f)?;
        }
        if let Band::BandPass { low_hz, high_hz } = self.band {
            if high_hz <= low_hz {
                return Err(format!(
                    "{path}.band.band_pass.high_hz: {} is out of range; expected more than low_hz ({}) and at most {} {}",
                    crate::settings::number(high_hz),
                    crate::settings::number(low_hz),
                    crate::settings::number(hz.max),
                    hz.unit
                ));
            }
            if self.cutoff == CutoffConvention::DoublePassCorrected {
                return Err(format!(
                    "{path}.cutoff: double_pass_corrected is defined for low_pass \
                     and high_pass filters only; expected per_pass for a band_pass"
                ));
            }
        }
        Ok(())
    }

    /// Check that every frequency lies below the Nyquist frequency of data sampled at
    /// `sample_rate_hz` (`data` names them in the message: `motion.txt`):
    /// `settings.marker_filter.cutoff_hz: 60 Hz is not below the Nyquist frequency of motion.txt
    /// (50 Hz: half its 100 Hz sampling rate)`. `path` is the filter's, as for
    /// [`ButterworthSettings::check`].
    pub fn check_rate(&self, path: &str, sample_rate_hz: f64, data: &str) -> Result<()> {
        for (field, f) in self.frequencies() {
            check_below_nyquist(&format!("{path}.{field}"), f, sample_rate_hz, data)?;
        }
        Ok(())
    }
}

/// Check that the frequency `f_hz` of the setting at `path` lies below the Nyquist frequency of
/// `data`, sampled at `sample_rate_hz` (see [`ButterworthSettings::check_rate`]).
/// A rate that is not a positive number is refused first, naming the setting and the data.
pub fn check_below_nyquist(path: &str, f_hz: f64, sample_rate_hz: f64, data: &str) -> Result<()> {
    let n = crate::settings::number;
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(Error::Setting(format!(
            "{path}: cannot filter {data}: its sampling rate is {} Hz (expected a positive number of Hz)",
            n(sample_rate_hz)
        )));
    }
    let nyq = sample_rate_hz / 2.0;
    if f_hz < nyq {
        Ok(())
    } else {
        Err(Error::Setting(format!(
            "{path}: {} Hz is not below the Nyquist frequency of {data} ({} Hz: half its {} Hz sampling rate)",
            n(f_hz),
            n(nyq),
            n(sample_rate_hz)
        )))
    }
}
