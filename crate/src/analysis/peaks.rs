//! The peaks of a run, per side, as the summary reports them and the plots mark them.
//!
//! They are taken over the frames the muscles balanced alone (status `exact` or
//! `relaxed_bounds`) that no input flag marks as an outlier ([`Results::input_outliers`]).
//! Frames that needed reserve moments are left out (the reserves' weight distorts their muscle
//! forces; the summary counts them in `reserve_used`), and `unsolved` and `skipped` frames have
//! no forces.
//!
//! - `knee_dp_bw`: the most negative distal-proximal component (peak compression).
//! - `knee_ap_bw`, `knee_ml_bw`: the values of largest magnitude, with their signs.
//! - `knee_total_bw`: the largest magnitude of the whole force.
//! - `knee_flexion_moment_bw_mm`: the largest external knee flexion moment.
//! - `patellofemoral_bw`: the largest patellofemoral contact force magnitude.
//!
//! A peak taken from a frame where muscles of that leg were at capacity (force = f_max,
//! [`crate::pipeline::at_capacity`]) is listed in [`SidePeaks::at_capacity`] with those
//! muscles, and the terminal summary warns of it: the solution there was limited by muscle
//! strength.

use crate::anatomy::Side;
use crate::pipeline::{LegFrame, LegStatus, Results};
use serde::{Deserialize, Serialize};

fn num(v: f64, decimals: usize) -> String {
    crate::io::fixed(v, decimals)
}

/// Peaks of one side (see the module docs for definitions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SidePeaks {
    /// Most negative knee DP component (peak compression), ×BW.
    pub knee_dp_bw: f64,
    /// Knee AP component of largest magnitude, ×BW (anterior +).
    pub knee_ap_bw: f64,
    /// Knee ML component of largest magnitude, ×BW (medial +).
    pub knee_ml_bw: f64,
    /// Largest knee contact force magnitude, ×BW.
    pub knee_total_bw: f64,
    /// Largest external knee flexion moment, ×BW·mm.
    pub knee_flexion_moment_bw_mm: f64,
    /// Largest patellofemoral contact force magnitude, ×BW ([`LegFrame::patellofemoral_bw`]).
    pub patellofemoral_bw: f64,
    /// Largest hip contact force magnitude, ×BW.
    pub hip_total_bw: f64,
    /// Largest ankle contact force magnitude, ×BW.
    pub ankle_total_bw: f64,
    /// Peak knee flexion, deg.
    pub knee_flexion_max_deg: f64,
    /// Time of the peak knee contact force, s.
    pub knee_total_time_s: f64,
    /// The peaks above (all but the time) taken from a frame where muscles of this leg were at
    /// capacity, in field order; empty when none was.
    pub at_capacity: Vec<PeakAtCapacity>,
}

/// A peak of [`SidePeaks`] that comes from a frame where muscles were at capacity (force =
/// f_max, [`crate::pipeline::at_capacity`]): the optimisation there was limited by muscle
/// strength, so the peak depends on the strength assumed (σ_max, PCSA) more than elsewhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeakAtCapacity {
    /// The [`SidePeaks`] field (`knee_total_bw`, `knee_dp_bw`, ...).
    pub peak: String,
    /// The peak's value, in that field's unit (×BW, ×BW·mm or deg).
    pub value: f64,
    /// Frame the peak comes from (0-based).
    pub frame: usize,
    /// Its time, s.
    pub time_s: f64,
    /// That leg's muscles at capacity in that frame, database names (as many as
    /// [`LegFrame::muscles_at_capacity`] counts).
    pub muscles: Vec<String>,
    /// The warning in words, as the terminal summary and the page show it.
    pub note: String,
}

/// The peaks of [`SidePeaks`] (the field, words, unit, decimals), in field order.
const PEAKS: [(&str, &str, &str, usize); 9] = [
    ("knee_dp_bw", "knee contact force DP", "xBW", 3),
    ("knee_ap_bw", "knee contact force AP", "xBW", 3),
    ("knee_ml_bw", "knee contact force ML", "xBW", 3),
    ("knee_total_bw", "knee contact force total", "xBW", 3),
    ("knee_flexion_moment_bw_mm", "external knee flexion moment", "xBW-mm", 1),
    ("patellofemoral_bw", "patellofemoral contact force total", "xBW", 3),
    ("hip_total_bw", "hip contact force total", "xBW", 3),
    ("ankle_total_bw", "ankle contact force total", "xBW", 3),
    ("knee_flexion_max_deg", "knee flexion", "deg", 1),
];

/// How a series' peak is chosen (the module docs' definitions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PeakRule {
    /// The most negative value (DP: peak compression).
    MostNegative,
    /// The value of largest magnitude, with its sign (AP, ML).
    LargestMagnitude,
    /// The largest value (magnitudes, the flexion moment, knee flexion).
    Largest,
}

/// The rule of each contact force component of [`crate::plots::COMPONENTS`] (DP, AP, ML, total).
pub const COMPONENT_RULES: [PeakRule; 4] =
    [PeakRule::MostNegative, PeakRule::LargestMagnitude, PeakRule::LargestMagnitude, PeakRule::Largest];

/// Whether a leg-frame counts for the peaks: the muscles balanced it alone (status `exact` or
/// `relaxed_bounds`, by [`LegStatus::severity`]) and no input flag marks the frame as an outlier.
pub fn in_peaks(status_severity: u8, input_outlier: bool) -> bool {
    status_severity <= LegStatus::RelaxedBounds.severity() && !input_outlier
}

/// The frame of the peak of `values` (one per frame) under `rule`, over the frames where
/// `counts(frame)`; the first of equal values; `None` when no counted frame has a number. The
/// summary's peaks and the plots' peak markers both come from here.
pub fn peak_frame(values: &[f64], counts: impl Fn(usize) -> bool, rule: PeakRule) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (f, v) in values.iter().enumerate() {
        if v.is_nan() || !counts(f) {
            continue;
        }
        let better = match best.map(|b| values[b]) {
            None => true,
            Some(now) => match rule {
                PeakRule::MostNegative => *v < now,
                PeakRule::LargestMagnitude => v.abs() > now.abs(),
                PeakRule::Largest => *v > now,
            },
        };
        if better {
            best = Some(f);
        }
    }
    best
}

/// The peaks of `side` of a run (`outliers`: [`Results::input_outliers`]).
pub fn side_peaks(r: &Results, side: Side, outliers: &[bool]) -> SidePeaks {
    let legs: Vec<&LegFrame> = r.frames.iter().map(|p| &p[side.index()]).collect();
    let counts = |f: usize| in_peaks(legs[f].status.severity(), outliers[f]);
    let column = |v: fn(&LegFrame) -> f64| legs.iter().map(|l| v(l)).collect::<Vec<f64>>();
    // Per peak (PEAKS order): the values per frame and the rule.
    let columns: [(Vec<f64>, PeakRule); 9] = [
        (column(|l| l.knee_jcf().dp), COMPONENT_RULES[0]),
        (column(|l| l.knee_jcf().ap), COMPONENT_RULES[1]),
        (column(|l| l.knee_jcf().ml), COMPONENT_RULES[2]),
        (column(|l| l.knee_jcf().total()), COMPONENT_RULES[3]),
        (column(|l| l.knee_flexion_moment_bw_mm), PeakRule::Largest),
        (column(|l| l.patellofemoral_bw), PeakRule::Largest),
        (column(|l| l.hip_jcf().total()), COMPONENT_RULES[3]),
        (column(|l| l.ankle_jcf().total()), COMPONENT_RULES[3]),
        (column(|l| l.knee_flexion_deg), PeakRule::Largest),
    ];
    // Per peak: value and frame.
    let best: [(f64, Option<usize>); 9] = columns.map(|(v, rule)| {
        let f = peak_frame(&v, counts, rule);
        (f.map_or(f64::NAN, |f| v[f]), f)
    });
    let mut at_capacity = Vec::new();
    for ((name, words, unit, decimals), (value, frame)) in PEAKS.iter().zip(best) {
        let Some(f) = frame else { continue };
        let muscles: Vec<String> = r.muscles_at_capacity(f, side).into_iter().map(|m| m.name.clone()).collect();
        if muscles.is_empty() {
            continue;
        }
        let n = muscles.len();
        let note = format!(
            "{side} peak {words} {} {unit} (at {:.3} s) comes from a frame with {n} muscle{} at \
             capacity (force = f_max): {}; the solution there was limited by muscle strength",
            num(value, *decimals),
            r.time[f],
            if n == 1 { "" } else { "s" },
            muscles.join(", ")
        );
        at_capacity.push(PeakAtCapacity { peak: name.to_string(), value, frame: f, time_s: r.time[f], muscles, note });
    }
    SidePeaks {
        knee_dp_bw: best[0].0,
        knee_ap_bw: best[1].0,
        knee_ml_bw: best[2].0,
        knee_total_bw: best[3].0,
        knee_flexion_moment_bw_mm: best[4].0,
        patellofemoral_bw: best[5].0,
        hip_total_bw: best[6].0,
        ankle_total_bw: best[7].0,
        knee_flexion_max_deg: best[8].0,
        knee_total_time_s: best[3].1.map_or(f64::NAN, |f| r.time[f]),
        at_capacity,
    }
}
