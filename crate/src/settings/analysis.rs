//! Settings of the analyses: squat repetitions, sEMG processing and gait events and cycles
//! ([`crate::analysis`] runs them).

use super::ButterworthSettings;
use serde::{Deserialize, Serialize};

/// Repetition detection settings (fractions of the trial's squat depth). The fractions must
/// keep their order, `0 <= rest <= exit <= enter <= full <= 1` (the hysteresis and the
/// extension outwards need it), with `enter` strictly between 0 and 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RepetitionSettings {
    /// Moving-average window of the angle before detection, s. Default 0.1. Range: 0 (no
    /// smoothing) to 1 s (a squat lasts a few seconds).
    pub smoothing_s: f64,
    /// A repetition starts above this fraction of the depth. Default 0.30. Range: more than 0
    /// and less than 1.
    pub enter: f64,
    /// It ends below this fraction. Default 0.15. Range: 0 to `enter`.
    pub exit: f64,
    /// Start and end extend outwards while the angle is above this fraction. Default 0.10.
    /// Range: 0 to `exit`.
    pub rest: f64,
    /// A repetition must reach this fraction of the depth to count. Default 0.70. Range:
    /// `enter` to 1.
    pub full: f64,
    /// Points of a normalised curve (0 to 100 %). Default 101 (1 % steps). Range: 3 to 1001.
    pub points: usize,
}

impl RepetitionSettings {
    /// Range-check the fields (`path` is this struct's, `settings.analysis.repetitions`).
    pub fn check(&self, path: &str) -> Result<(), String> {
        use crate::settings::{Range, check_count};
        Range::closed(0.0, 1.0, "s").check(&format!("{path}.smoothing_s"), self.smoothing_s)?;
        Range::open(0.0, 1.0, "").check(&format!("{path}.enter"), self.enter)?;
        // The others' bounds are their neighbours' values: the message names the neighbour.
        let within =
            |field: &str, v: f64, r: Range, bound: &str| r.check(&format!("{path}.{field}"), v).map_err(|e| format!("{e} ({bound})"));
        within("exit", self.exit, Range::closed(0.0, self.enter, ""), "at most enter")?;
        within("rest", self.rest, Range::closed(0.0, self.exit, ""), "at most exit")?;
        within("full", self.full, Range::closed(self.enter, 1.0, ""), "at least enter")?;
        check_count(&format!("{path}.points"), self.points, 3, 1001)
    }
}

impl Default for RepetitionSettings {
    fn default() -> Self {
        RepetitionSettings { smoothing_s: 0.1, enter: 0.30, exit: 0.15, rest: 0.10, full: 0.70, points: 101 }
    }
}

/// EMG processing settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmgSettings {
    /// Band-pass before rectification. Default order 2 per pass (zero lag), 40–450 Hz. Range:
    /// order 1 to 8, frequencies 1 to 5000 Hz ([`EMG_FILTER_HZ`]) and below the EMG's Nyquist
    /// frequency.
    pub band_pass: ButterworthSettings,
    /// Low-pass of the rectified signal (the linear envelope). Default order 2 per pass, 40 Hz.
    /// Range as `band_pass`.
    pub envelope: ButterworthSettings,
}

/// The frequency range of the [`EmgSettings`] filters: surface EMG carries power up to about
/// 500 Hz and is sampled at up to about 10 kHz.
pub const EMG_FILTER_HZ: crate::settings::Range = crate::settings::Range::closed(1.0, 5000.0, "Hz");

impl EmgSettings {
    /// Range-check both filters (`path` is this struct's, `settings.analysis.emg`); against the
    /// EMG's sampling rate they are checked in [`agreement`](crate::analysis::emg::agreement).
    pub fn check(&self, path: &str) -> std::result::Result<(), String> {
        self.band_pass.check(&format!("{path}.band_pass"), EMG_FILTER_HZ)?;
        self.envelope.check(&format!("{path}.envelope"), EMG_FILTER_HZ)
    }
}

impl Default for EmgSettings {
    fn default() -> Self {
        EmgSettings { band_pass: ButterworthSettings::emg_band_pass(), envelope: ButterworthSettings::emg_envelope() }
    }
}

/// Gait event and cycle settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitSettings {
    /// Vertical ground reaction above which a foot is on a plate, N. Default 20. Range: 5 to
    /// 200 N (below 5 N plate noise, above 200 N a child's loading response is missed).
    pub threshold_n: f64,
    /// Shortest contact, and shortest gap between two contacts, that counts, s. Default 0.1.
    /// Range: 0 to 0.5 s (a child's stance lasts about 0.4 to 0.7 s).
    pub min_phase_s: f64,
    /// Half-width of the window in which a kinematic event is a local extreme, s. Default
    /// 0.25. Range: 0.05 to 1 s.
    pub window_s: f64,
    /// How far a kinematic extreme must stand out from the rest of its window, m. Default
    /// 0.05. Range: 0 to 0.5 m.
    pub min_excursion_m: f64,
    /// A kinematic event this close to a plate event of the same foot and kind is the same
    /// event (the plate's is kept), s. Default 0.15. Range: 0 to 0.5 s.
    pub merge_s: f64,
    /// Shortest gait cycle, s. Default 0.4. Range: 0.1 to `max_cycle_s`.
    pub min_cycle_s: f64,
    /// Longest gait cycle, s. Default 3. Range: `min_cycle_s` to 10 s.
    pub max_cycle_s: f64,
    /// Points of a normalised cycle (0 to 100 %). Default 101 (1 % steps). Range: 3 to 1001.
    pub points: usize,
}

impl Default for GaitSettings {
    fn default() -> Self {
        GaitSettings {
            threshold_n: 20.0,
            min_phase_s: 0.1,
            window_s: 0.25,
            min_excursion_m: 0.05,
            merge_s: 0.15,
            min_cycle_s: 0.4,
            max_cycle_s: 3.0,
            points: 101,
        }
    }
}

impl GaitSettings {
    /// Range-check the fields (`path` is this struct's, `settings.analysis.gait`).
    pub fn check(&self, path: &str) -> Result<(), String> {
        use crate::settings::{Range, check_count};
        Range::closed(5.0, 200.0, "N").check(&format!("{path}.threshold_n"), self.threshold_n)?;
        Range::closed(0.0, 0.5, "s").check(&format!("{path}.min_phase_s"), self.min_phase_s)?;
        Range::closed(0.05, 1.0, "s").check(&format!("{path}.window_s"), self.window_s)?;
        Range::closed(0.0, 0.5, "m").check(&format!("{path}.min_excursion_m"), self.min_excursion_m)?;
        Range::closed(0.0, 0.5, "s").check(&format!("{path}.merge_s"), self.merge_s)?;
        Range::closed(0.1, 10.0, "s").check(&format!("{path}.min_cycle_s"), self.min_cycle_s)?;
        Range::closed(self.min_cycle_s, 10.0, "s")
            .check(&format!("{path}.max_cycle_s"), self.max_cycle_s)
            .map_err(|e| format!("{e} (at least min_cycle_s)"))?;
        check_count(&format!("{path}.points"), self.points, 3, 1001)
    }
}
