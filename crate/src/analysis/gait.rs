//! Gait events and cycles of a walking trial, and the gait analyses over them: per side, each
//! cycle from a foot strike to the next foot strike of the same foot, normalised to 0–100 %
//! (linear in time), split into stance and swing at foot off; mean ± SD curves over cycles;
//! the first and second peak of the knee contact force in stance; a Table 3.2-like table.
//!
//! Events, every threshold a documented setting ([`GaitSettings`]):
//! 1. **force plates** (the run's [`GaitSignals::vertical_grf_n`]): a contact is a stretch of
//!    frames whose vertical ground reaction on the foot exceeds `threshold_n` (default 20 N);
//!    gaps and contacts shorter than `min_phase_s` (default 0.1 s) are noise and are closed or
//!    dropped (unless cut by the trial's end while the force rises into it, or by its start
//!    while the force falls); foot strike is the contact's first frame, foot off the first frame after it. An
//!    edge next to a frame the plates cannot tell (NaN) or at the trial's ends is no event.
//! 2. **kinematics** (Zeni et al. 2008, Gait Posture 27:710): foot strike where the heel is
//!    furthest ahead of the pelvis, foot off where the toe is furthest behind it, each a local
//!    extreme over ±`window_s` (default 0.25 s) that stands out by `min_excursion_m` (default
//!    0.05 m); used for steps off the plates: a kinematic event within `merge_s` (default
//!    0.15 s) of a plate event of the same foot and kind, or inside a plate contact, is dropped.
//!
//! A cycle needs exactly one foot off between its strikes and a duration between
//! `min_cycle_s` and `max_cycle_s` (0.4 to 3 s); others are listed with the reason and left
//! out of the statistics.

use super::{Curve, Quantity, TableRow, peak, stats};
use crate::anatomy::Side;
use crate::io::EventKind;
use crate::pipeline::{GaitSignals, Results};
use crate::settings::GaitSettings;
use serde::{Deserialize, Serialize};

/// Where an event was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventSource {
    /// The vertical ground reaction crossing the threshold.
    Plate,
    /// The heel or toe against the pelvis (Zeni et al. 2008).
    Kinematic,
    /// Marked in the motion file by the lab (a C3D's EVENT group).
    File,
}

/// One gait event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitEvent {
    /// The foot.
    pub side: Side,
    /// Strike or off.
    pub kind: EventKind,
    /// The frame (index into the run's frames).
    pub frame: usize,
    /// Its time, s.
    pub time_s: f64,
    /// How it was found.
    pub source: EventSource,
}

/// The force-plate events of one foot: `vertical` is its vertical ground reaction per frame, N
/// (NaN where unknown), `rate_hz` the frame rate.
pub fn plate_events(vertical: &[f64], side: Side, time: &[f64], rate_hz: f64, s: &GaitSettings) -> Vec<GaitEvent> {
    let n = vertical.len();
    let min = (s.min_phase_s * rate_hz).round() as usize;
    // Contact runs [start, end) of frames above the threshold.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut f = 0;
    while f < n {
        if vertical[f] > s.threshold_n {
            let start = f;
            while f < n && vertical[f] > s.threshold_n {
                f += 1;
            }
            runs.push((start, f));
        } else {
            f += 1;
        }
    }
    // Close short gaps (a dip below the threshold in mid-stance), then drop short contacts.
    let mut closed: Vec<(usize, usize)> = Vec::new();
    for r in runs {
        match closed.last_mut() {
            Some(last) if r.0 - last.1 < min && vertical[last.1..r.0].iter().all(|v| v.is_finite()) => last.1 = r.1,
            _ => closed.push(r),
        }
    }
    let known_free = |f: usize| vertical.get(f).is_some_and(|v| v.is_finite() && *v <= s.threshold_n);
    // A contact cut by the trial's end (or start) is kept however short when its force rises
    // into the end (falls from the start) frame by frame: a loading response (an unloading),
    // not a noise spike.
    let rising = |a: usize, b: usize| b - a >= 2 && vertical[a..b].windows(2).all(|w| w[1] > w[0]);
    let falling = |a: usize, b: usize| b - a >= 2 && vertical[a..b].windows(2).all(|w| w[1] < w[0]);
    let mut out = Vec::new();
    for (start, end) in closed.into_iter().filter(|&(a, b)| b - a >= min.max(1) || (b == n && rising(a, b)) || (a == 0 && falling(a, b))) {
        let event = |kind, frame: usize| GaitEvent { side, kind, frame, time_s: time[frame], source: EventSource::Plate };
        if start > 0 && known_free(start - 1) {
            out.push(event(EventKind::FootStrike, start));
        }
        if end < n && known_free(end) {
            out.push(event(EventKind::FootOff, end));
        }
    }
    out
}

/// Local extremes of `values` (maxima with `sign` = 1, minima with -1): frames that are the
/// extreme of the whole window `±w` frames (all finite, inside the trial) and stand out from
/// the window's other extreme by `excursion`.
fn extremes(values: &[f64], w: usize, excursion: f64, sign: f64) -> Vec<usize> {
    let n = values.len();
    (w..n.saturating_sub(w))
        .filter(|&f| {
            let win = &values[f - w..=f + w];
            if !win.iter().all(|v| v.is_finite()) {
                return false;
            }
            let v = sign * values[f];
            // Strictly above the earlier frames, at least the later ones: one frame per plateau.
            let top = win[..w].iter().all(|x| sign * x < v) && win[w + 1..].iter().all(|x| sign * x <= v);
            let low = win.iter().map(|x| sign * x).fold(f64::INFINITY, f64::min);
            top && v - low >= excursion
        })
        .collect()
}

/// Zeni's kinematic events of one foot: strikes at the heel's maxima ahead of the pelvis, offs
/// at the toe's minima (m per frame, NaN where unknown).
pub fn kinematic_events(heel_ahead: &[f64], toe_ahead: &[f64], side: Side, time: &[f64], rate_hz: f64, s: &GaitSettings) -> Vec<GaitEvent> {
    let w = ((s.window_s * rate_hz).round() as usize).max(1);
    let event = |kind, frame: usize| GaitEvent { side, kind, frame, time_s: time[frame], source: EventSource::Kinematic };
    let mut out: Vec<GaitEvent> =
        extremes(heel_ahead, w, s.min_excursion_m, 1.0).into_iter().map(|f| event(EventKind::FootStrike, f)).collect();
    out.extend(extremes(toe_ahead, w, s.min_excursion_m, -1.0).into_iter().map(|f| event(EventKind::FootOff, f)));
    out.sort_by_key(|e| e.frame);
    out
}

/// A kinematic event and the plate event of the same foot and kind nearest to it: how well the
/// two methods agree where both see the step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventAgreement {
    /// The foot.
    pub side: Side,
    /// Strike or off.
    pub kind: EventKind,
    /// The plate event's frame.
    pub plate_frame: usize,
    /// Kinematic minus plate, s.
    pub difference_s: f64,
}

/// Every event of a run, and the agreement of the two methods.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Events {
    /// The events, sorted by frame: the plates' where they see the foot, the kinematic ones
    /// elsewhere.
    pub events: Vec<GaitEvent>,
    /// Kinematic events that a plate event of the same foot and kind confirmed, with the
    /// difference.
    pub agreement: Vec<EventAgreement>,
}

/// The events of a run from its gait signals.
pub fn events(g: &GaitSignals, time: &[f64], rate_hz: f64, s: &GaitSettings) -> Events {
    let mut all = Vec::new();
    let mut agreement = Vec::new();
    for side in Side::BOTH {
        // The lab's own marks, when the file has some for this foot, are its events: inside
        // the trial, at the nearest frame.
        let marked: Vec<GaitEvent> = g
            .marked
            .iter()
            .filter(|(s, ..)| *s == side)
            .filter(|(.., t)| time.first().is_some_and(|a| *t >= a - 0.5 / rate_hz) && time.last().is_some_and(|b| *t <= b + 0.5 / rate_hz))
            .map(|(_, kind, t)| {
                let frame = time.partition_point(|x| x < t).min(time.len() - 1);
                let frame = if frame > 0 && (time[frame - 1] - t).abs() < (time[frame] - t).abs() { frame - 1 } else { frame };
                GaitEvent { side, kind: *kind, frame, time_s: time[frame], source: EventSource::File }
            })
            .collect();
        if !marked.is_empty() {
            all.extend(marked);
            continue;
        }
        let column = |v: &[[f64; 2]]| -> Vec<f64> { v.iter().map(|p| p[side.index()]).collect() };
        let vertical = g.vertical_grf_n.as_deref().map(column);
        let plate = vertical.as_deref().map_or_else(Vec::new, |v| plate_events(v, side, time, rate_hz, s));
        let in_contact = |f: usize| vertical.as_deref().is_some_and(|v| v[f] > s.threshold_n);
        let kinematic = kinematic_events(&column(&g.heel_ahead_m), &column(&g.toe_ahead_m), side, time, rate_hz, s);
        for k in kinematic {
            let nearest = plate
                .iter()
                .filter(|p| p.kind == k.kind)
                .min_by(|a, b| (a.time_s - k.time_s).abs().total_cmp(&(b.time_s - k.time_s).abs()));
            match nearest {
                Some(p) if (p.time_s - k.time_s).abs() <= s.merge_s => {
                    agreement.push(EventAgreement { side, kind: k.kind, plate_frame: p.frame, difference_s: k.time_s - p.time_s });
                }
                // A strike inside a stance the plate sees, or an off inside one, is no event.
                _ if in_contact(k.frame) || (k.frame > 0 && in_contact(k.frame - 1)) => {}
                _ => all.push(k),
            }
        }
        all.extend(plate);
    }
    all.sort_by(|a, b| a.frame.cmp(&b.frame).then(a.side.index().cmp(&b.side.index())));
    Events { events: all, agreement }
}

/// One gait cycle of one foot: strike to the next strike of the same foot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitCycle {
    /// The foot.
    pub side: Side,
    /// Foot strike frame.
    pub start: usize,
    /// The next foot strike's frame.
    pub end: usize,
    /// Foot off frame, when exactly one lies between.
    pub foot_off: Option<usize>,
    /// Stance, % of the cycle (NaN without a foot off).
    pub stance_pct: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Whether it enters the statistics.
    pub complete: bool,
    /// Why not, when not.
    pub note: Option<String>,
}

/// The cycles of both feet from the events.
pub fn cycles(events: &[GaitEvent], time: &[f64], s: &GaitSettings) -> Vec<GaitCycle> {
    let mut out = Vec::new();
    for side in Side::BOTH {
        let mine: Vec<&GaitEvent> = events.iter().filter(|e| e.side == side).collect();
        let strikes: Vec<usize> = mine.iter().filter(|e| e.kind == EventKind::FootStrike).map(|e| e.frame).collect();
        for pair in strikes.windows(2) {
            let (start, end) = (pair[0], pair[1]);
            let offs: Vec<usize> =
                mine.iter().filter(|e| e.kind == EventKind::FootOff && e.frame > start && e.frame < end).map(|e| e.frame).collect();
            let duration_s = time[end] - time[start];
            let foot_off = (offs.len() == 1).then(|| offs[0]);
            let note = if offs.len() != 1 {
                Some(format!("{} foot offs between the strikes (one expected)", offs.len()))
            } else if !(s.min_cycle_s..=s.max_cycle_s).contains(&duration_s) {
                Some(format!("lasts {duration_s:.2} s (a cycle lasts {} to {} s)", s.min_cycle_s, s.max_cycle_s))
            } else {
                None
            };
            let stance_pct = foot_off.map_or(f64::NAN, |o| 100.0 * (o - start) as f64 / (end - start) as f64);
            out.push(GaitCycle { side, start, end, foot_off, stance_pct, duration_s, complete: note.is_none(), note });
        }
    }
    out
}

/// A signal resampled over a cycle at `points` evenly spaced instants (linear interpolation
/// between frames); `None` when a value it needs is missing.
pub fn normalise(signal: &[f64], start: usize, end: usize, points: usize) -> Option<Vec<f64>> {
    let points = points.max(3);
    (0..points).map(|k| super::repetitions::sample(signal, start as f64 + (end - start) as f64 * k as f64 / (points - 1) as f64)).collect()
}

/// The first and second peak of the knee contact force in stance of one cycle: the largest
/// total force in the first and in the second half of stance, ×BW, with where they fall, % of
/// the cycle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StancePeaks {
    /// The foot.
    pub side: Side,
    /// The cycle's foot strike frame.
    pub start: usize,
    /// First peak, ×BW (NaN when a frame of that half is not balanced by the muscles).
    pub first_bw: f64,
    /// Where, % of the cycle.
    pub first_pct: f64,
    /// Second peak, ×BW.
    pub second_bw: f64,
    /// Where, % of the cycle.
    pub second_pct: f64,
}

/// Per side, mean ± SD of the stance peaks over complete cycles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StancePeakSummary {
    /// The foot.
    pub side: Side,
    /// First peak mean, ×BW.
    pub first_mean_bw: f64,
    /// Its SD.
    pub first_sd_bw: f64,
    /// Second peak mean, ×BW.
    pub second_mean_bw: f64,
    /// Its SD.
    pub second_sd_bw: f64,
    /// Cycles with both peaks.
    pub n: usize,
}

/// A muscle's force over the cycle, mean ± SD, N.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MuscleCurve {
    /// The muscle's name.
    pub muscle: String,
    /// Its leg.
    pub side: Side,
    /// Mean force at each percent point, N.
    pub mean: Vec<f64>,
    /// Sample SD, N.
    pub sd: Vec<f64>,
    /// Cycles that contributed.
    pub n: usize,
}

/// The events, cycles and knee stance peaks of one trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialGait {
    /// The trial's name (its motion file, or its name in a session).
    pub name: String,
    /// The events and the methods' agreement.
    pub events: Events,
    /// Every cycle (complete and not).
    pub cycles: Vec<GaitCycle>,
    /// The knee's first and second stance peaks per complete cycle.
    pub stance_peaks: Vec<StancePeaks>,
}

/// The gait analysis of one or more walking trials of a subject: each trial's events and
/// cycles, and the curves and peaks over every complete cycle of them all.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitAnalysis {
    /// Per trial, in the order given.
    pub trials: Vec<TrialGait>,
    /// Percent points of the normalised curves (0 to 100).
    pub percent: Vec<f64>,
    /// Mean stance per side over complete cycles, % (`[left, right]`, NaN without a cycle).
    pub stance_pct: [f64; 2],
    /// Mean and SD curves per quantity and side, over cycles and trials.
    pub curves: Vec<Curve>,
    /// Per muscle and side, the force over the cycle.
    pub muscles: Vec<MuscleCurve>,
    /// The peaks over the cycle, per quantity and side (as Table 3.2).
    pub table: Vec<TableRow>,
    /// Mean ± SD of the knee's stance peaks per side.
    pub stance_peak_summary: Vec<StancePeakSummary>,
}

/// The quantities with a gait-cycle curve: the knee's angle, moments and contact force, and
/// the hip's and ankle's contact force magnitude.
pub const CURVES: [Quantity; 10] = [
    Quantity::KneeFlexion,
    Quantity::KneeFlexionMoment,
    Quantity::KneeAdductionMoment,
    Quantity::KneeRotationMoment,
    Quantity::KneeDp,
    Quantity::KneeAp,
    Quantity::KneeMl,
    Quantity::KneeTotal,
    Quantity::HipTotal,
    Quantity::AnkleTotal,
];

/// The gait analyses of a run of `trial` with the settings it carries (`analysis.gait`). A trial
/// whose task (stated or detected, [`Results::detection`]) is not walking is refused: its
/// "cycles" would be whatever the foot signals do.
pub fn study(r: &Results, trial: &crate::input::Trial) -> crate::error::Result<GaitAnalysis> {
    let settings = &trial.description.settings;
    settings.validate()?;
    let task = &r.detection.task;
    if task.task != crate::input::detect::Task::Gait {
        return Err(crate::error::Error::Data(format!(
            "the gait analyses (events, cycles, the gait table) need a walking trial, and this \
             trial's task is {}. If the trial is a walk, state \"task\": \"gait\" in its description",
            task.described()
        )));
    }
    // The motion file's own name (the description may give a path).
    let file = &trial.description.motion.file;
    let name = file.rsplit(['/', '\\']).next().unwrap_or(file);
    Ok(analyse(r, name, trial.motion.rate_hz, &settings.analysis.gait))
}

/// What the analysis found, in lines (the CLI prints them, the page shows them): the events and
/// their sources, the kinematic-plate agreement, per side the cycles, stance and the knee's
/// stance peaks, and the cycles left out with why.
pub fn summary_lines(g: &GaitAnalysis) -> Vec<String> {
    let mut out = Vec::new();
    let events: Vec<&GaitEvent> = g.trials.iter().flat_map(|t| &t.events.events).collect();
    let count = |source| events.iter().filter(|e| e.source == source).count();
    let trials = if g.trials.len() > 1 { format!(" in {} trials", g.trials.len()) } else { String::new() };
    out.push(format!(
        "{} gait events{trials} ({} marked in the motion file, {} from the force plates, {} from the kinematics)",
        events.len(),
        count(EventSource::File),
        count(EventSource::Plate),
        count(EventSource::Kinematic)
    ));
    let agreement: Vec<&EventAgreement> = g.trials.iter().flat_map(|t| &t.events.agreement).collect();
    if let Some(worst) = agreement.iter().map(|a| a.difference_s.abs()).reduce(f64::max) {
        out.push(format!("the kinematic events agree with {} plate events within {worst:.3} s", agreement.len()));
    }
    for side in Side::BOTH {
        let mine: Vec<(&str, &GaitCycle)> =
            g.trials.iter().flat_map(|t| t.cycles.iter().filter(|c| c.side == side).map(move |c| (t.name.as_str(), c))).collect();
        let complete = mine.iter().filter(|(_, c)| c.complete).count();
        out.push(format!(
            "{side}: {} gait cycles ({complete} complete), stance {} % of the cycle",
            mine.len(),
            crate::io::fixed(g.stance_pct[side.index()], 1)
        ));
        for (name, c) in mine.iter().filter(|(_, c)| !c.complete) {
            let of = if g.trials.len() > 1 { format!(" of {name}") } else { String::new() };
            out.push(format!("{side}: the cycle from frame {}{of} is left out: {}", c.start, c.note.as_deref().unwrap_or("")));
        }
        if let Some(p) = g.stance_peak_summary.iter().find(|p| p.side == side && p.n > 0) {
            let sd = |v: f64| if p.n > 1 { format!(" (SD {v:.2})") } else { String::new() };
            out.push(format!(
                "{side}: knee contact force in stance: first peak {:.2}{} xBW, second peak {:.2}{} xBW (n = {})",
                p.first_mean_bw,
                sd(p.first_sd_bw),
                p.second_mean_bw,
                sd(p.second_sd_bw),
                p.n
            ));
        }
    }
    if g.trials.iter().flat_map(|t| &t.cycles).all(|c| !c.complete) {
        out.push(
            "no complete gait cycle: the table and curves are empty (a cycle runs from a \
             foot strike to the next strike of the same foot, with its foot off between)"
                .into(),
        );
    }
    out
}

/// The muscle forces over the cycle as CSV: the percent, then each muscle's mean and SD per
/// side (`left_<muscle>_mean_N`, `left_<muscle>_sd_N` ...).
pub fn muscles_csv(a: &GaitAnalysis) -> String {
    let mut rows = vec![
        std::iter::once("percent".to_string())
            .chain(
                a.muscles
                    .iter()
                    .flat_map(|m| [format!("{}_{}_mean_N", m.side.name(), m.muscle), format!("{}_{}_sd_N", m.side.name(), m.muscle)]),
            )
            .collect::<Vec<_>>(),
    ];
    let num = |v: Option<&f64>| v.map_or(String::new(), |v| crate::io::fixed(*v, 3));
    for (k, p) in a.percent.iter().enumerate() {
        rows.push(
            std::iter::once(crate::io::fixed(*p, 1)).chain(a.muscles.iter().flat_map(|m| [num(m.mean.get(k)), num(m.sd.get(k))])).collect(),
        );
    }
    super::records_csv(&rows)
}

/// Events, cycles, curves and peaks of a walking run (`name`: the trial's, for the tables).
pub fn analyse(r: &Results, name: &str, rate_hz: f64, s: &GaitSettings) -> GaitAnalysis {
    analyse_trials(&[GaitRun { results: r, name, rate_hz }], s).expect("one run has one muscle set")
}

/// One walking run for [`analyse_trials`].
#[derive(Clone, Copy)]
pub struct GaitRun<'a> {
    /// Its results.
    pub results: &'a Results,
    /// Its name in the tables.
    pub name: &'a str,
    /// Its frame rate, Hz.
    pub rate_hz: f64,
}

/// One walking run's share of a pooled gait analysis: its events, cycles and stance peaks, and
/// every complete cycle's curves already normalised (with the peaks of the quantities over the
/// cycle). Small and serialisable, so that trials run apart (on the page's workers, or
/// threads) pool in one place ([`pool`]) to the numbers [`analyse_trials`] gives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialCycles {
    /// Events, cycles and the knee's stance peaks.
    pub gait: TrialGait,
    /// The run's muscles (leg, database name), in the results' order: pooled runs must share them.
    pub muscles: Vec<(Side, String)>,
    /// Per [`CURVES`] quantity and side (`2 q + side index`), the complete cycles' curves in
    /// the cycles' order, at the settings' `points` percent points (a cycle missing a value it
    /// needs is left out).
    pub curves: Vec<Vec<CycleCurve>>,
    /// Per muscle (the order of `muscles`), its leg's complete cycles' force curves, N.
    pub muscle_curves: Vec<Vec<Vec<f64>>>,
}

/// One cycle's normalised curve of one quantity, and the quantity's peak over the cycle
/// ([`peak`]: largest magnitude, with its sign), in the quantity's unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CycleCurve {
    /// Values at the percent points.
    pub values: Vec<f64>,
    /// Peak over the cycle's frames.
    pub peak: f64,
}

/// A run's [`TrialCycles`]: its events and cycles found, its complete cycles normalised.
pub fn trial_cycles(g: &GaitRun, s: &GaitSettings) -> TrialCycles {
    let points = s.points.max(3);
    let r = g.results;
    let events = events(&r.gait_signals, &r.time, g.rate_hz, s);
    let cycles = cycles(&events.events, &r.time, s);
    let stance_peaks = stance_peaks(r, &cycles);
    let used = |side: Side| -> Vec<&GaitCycle> { cycles.iter().filter(|c| c.complete && c.side == side).collect() };
    let mut curves = Vec::new();
    for q in CURVES {
        for side in Side::BOTH {
            let used = used(side);
            if used.is_empty() {
                curves.push(Vec::new());
                continue;
            }
            let series = q.series(r, side);
            curves.push(
                used.iter()
                    .filter_map(|c| {
                        normalise(&series, c.start, c.end, points).map(|values| CycleCurve { values, peak: peak(&series[c.start..=c.end]) })
                    })
                    .collect(),
            );
        }
    }
    let muscle_curves = r
        .muscles
        .iter()
        .enumerate()
        .map(|(m, info)| {
            let used = used(info.side);
            if used.is_empty() {
                return Vec::new();
            }
            let series: Vec<f64> = (0..r.frames.len()).map(|f| r.frame_forces(f)[m]).collect();
            used.iter().filter_map(|c| normalise(&series, c.start, c.end, points)).collect()
        })
        .collect();
    TrialCycles {
        gait: TrialGait { name: g.name.to_string(), events, cycles, stance_peaks },
        muscles: r.muscles.iter().map(|m| (m.side, m.name.clone())).collect(),
        curves,
        muscle_curves,
    }
}

/// The gait analysis of several walking runs of one subject: every run's events and cycles, and
/// the curves, the table and the stance peaks over the complete cycles of them all (mean ± SD
/// over cycles and trials). The runs must share their muscles (one database).
pub fn analyse_trials(runs: &[GaitRun], s: &GaitSettings) -> crate::error::Result<GaitAnalysis> {
    pool(runs.iter().map(|g| trial_cycles(g, s)).collect(), s)
}

/// Pool runs' [`TrialCycles`] (in the order given) into one gait analysis: curves, table and
/// stance peaks over every complete cycle of them all. Refused when the runs' muscles differ
/// (pooling needs one model) or their curves have other lengths than `s.points` gives.
pub fn pool(runs: Vec<TrialCycles>, s: &GaitSettings) -> crate::error::Result<GaitAnalysis> {
    let points = s.points.max(3);
    let percent: Vec<f64> = (0..points).map(|k| 100.0 * k as f64 / (points - 1) as f64).collect();
    if let Some(first) = runs.first()
        && let Some(other) = runs.iter().find(|g| g.muscles != first.muscles)
    {
        return Err(crate::error::Error::Data(format!(
            "the gait analyses pool cycles of one model: trials {} and {} have different muscles",
            first.gait.name, other.gait.name
        )));
    }
    let shape_ok = |t: &TrialCycles| {
        t.curves.len() == 2 * CURVES.len()
            && t.muscle_curves.len() == t.muscles.len()
            && t.curves.iter().flatten().all(|c| c.values.len() == points)
            && t.muscle_curves.iter().flatten().all(|c| c.len() == points)
    };
    if let Some(bad) = runs.iter().find(|t| !shape_ok(t)) {
        return Err(crate::error::Error::Data(format!(
            "trial {}'s normalised cycles do not have {points} points per curve for \
             the {} curves and {} muscles (were they made with other gait settings?)",
            bad.gait.name,
            CURVES.len(),
            bad.muscles.len()
        )));
    }
    let mut curves = Vec::new();
    let mut table = Vec::new();
    for (k, q) in CURVES.into_iter().enumerate() {
        for side in Side::BOTH {
            let cycles: Vec<&CycleCurve> = runs.iter().flat_map(|t| &t.curves[2 * k + side.index()]).collect();
            let normalised: Vec<Vec<f64>> = cycles.iter().map(|c| c.values.clone()).collect();
            let peaks: Vec<f64> = cycles.iter().map(|c| c.peak).collect();
            let (mean, sd) = super::repetitions::mean_sd_curves(&normalised);
            if q != Quantity::KneeFlexion {
                table.push(TableRow::of(q, side, &peaks, &sd));
            }
            curves.push(Curve { quantity: q, side, n: normalised.len(), mean, sd });
        }
    }
    let muscles = runs.first().map_or_else(Vec::new, |first| {
        first
            .muscles
            .iter()
            .enumerate()
            .map(|(m, (side, name))| {
                let normalised: Vec<Vec<f64>> = runs.iter().flat_map(|t| t.muscle_curves[m].iter().cloned()).collect();
                let (mean, sd) = super::repetitions::mean_sd_curves(&normalised);
                MuscleCurve { muscle: name.clone(), side: *side, mean, sd, n: normalised.len() }
            })
            .collect()
    });
    let trials: Vec<TrialGait> = runs.into_iter().map(|t| t.gait).collect();
    let stance_peak_summary = Side::BOTH
        .iter()
        .map(|&side| {
            let both: Vec<&StancePeaks> = trials
                .iter()
                .flat_map(|t| &t.stance_peaks)
                .filter(|p| p.side == side && p.first_bw.is_finite() && p.second_bw.is_finite())
                .collect();
            let (first_mean_bw, first_sd_bw) = stats::mean_sd(&both.iter().map(|p| p.first_bw).collect::<Vec<_>>());
            let (second_mean_bw, second_sd_bw) = stats::mean_sd(&both.iter().map(|p| p.second_bw).collect::<Vec<_>>());
            StancePeakSummary { side, first_mean_bw, first_sd_bw, second_mean_bw, second_sd_bw, n: both.len() }
        })
        .collect();
    let stance_pct = Side::BOTH.map(|side| {
        stats::mean_sd(
            &trials.iter().flat_map(|t| t.cycles.iter().filter(|c| c.complete && c.side == side).map(|c| c.stance_pct)).collect::<Vec<_>>(),
        )
        .0
    });
    Ok(GaitAnalysis { trials, percent, stance_pct, curves, muscles, table, stance_peak_summary })
}

/// The knee's first and second stance peaks of each complete cycle of a run.
fn stance_peaks(r: &Results, cycles: &[GaitCycle]) -> Vec<StancePeaks> {
    let mut out = Vec::new();
    for side in Side::BOTH {
        let total = Quantity::KneeTotal.series(r, side);
        for c in cycles.iter().filter(|c| c.complete && c.side == side) {
            let off = c.foot_off.expect("a complete cycle has its foot off");
            let mid = (c.start + off) / 2;
            let best = |a: usize, b: usize| -> (f64, f64) {
                let part = &total[a..=b];
                if !part.iter().all(|v| v.is_finite()) {
                    return (f64::NAN, f64::NAN);
                }
                let (i, v) = part.iter().enumerate().fold((0, f64::NEG_INFINITY), |acc, (i, v)| if *v > acc.1 { (i, *v) } else { acc });
                (v, 100.0 * (a + i - c.start) as f64 / (c.end - c.start) as f64)
            };
            let (first_bw, first_pct) = best(c.start, mid);
            let (second_bw, second_pct) = best(mid, off);
            out.push(StancePeaks { side, start: c.start, first_bw, first_pct, second_bw, second_pct });
        }
    }
    out
}

/// The events as CSV: `trial,side,event,frame,time_s,source`.
pub fn events_csv(a: &GaitAnalysis) -> String {
    let mut rows = vec![["trial", "side", "event", "frame", "time_s", "source"].map(String::from).to_vec()];
    for t in &a.trials {
        for e in &t.events.events {
            let source = match e.source {
                EventSource::Plate => "force_plate",
                EventSource::Kinematic => "kinematic_zeni",
                EventSource::File => "marked_in_file",
            };
            rows.push(vec![
                t.name.clone(),
                e.side.name().into(),
                e.kind.name().into(),
                e.frame.to_string(),
                crate::io::fixed(e.time_s, 4),
                source.into(),
            ]);
        }
    }
    super::records_csv(&rows)
}

/// The cycles and their knee stance peaks as text records (header first), as `gait_cycles.csv`
/// holds them and the page shows them.
pub fn cycles_records(a: &GaitAnalysis) -> Vec<Vec<String>> {
    let header = [
        "trial",
        "side",
        "start_frame",
        "end_frame",
        "foot_off_frame",
        "duration_s",
        "stance_pct",
        "complete",
        "knee_first_peak_xbw",
        "knee_first_peak_pct",
        "knee_second_peak_xbw",
        "knee_second_peak_pct",
        "note",
    ];
    let mut rows = vec![header.map(String::from).to_vec()];
    let num = |v: Option<f64>| v.filter(|v| v.is_finite()).map_or(String::new(), |v| crate::io::fixed(v, 4));
    for t in &a.trials {
        for c in &t.cycles {
            let p = t.stance_peaks.iter().find(|p| p.side == c.side && p.start == c.start);
            rows.push(vec![
                t.name.clone(),
                c.side.name().into(),
                c.start.to_string(),
                c.end.to_string(),
                c.foot_off.map_or(String::new(), |f| f.to_string()),
                crate::io::fixed(c.duration_s, 4),
                num(Some(c.stance_pct)),
                c.complete.to_string(),
                num(p.map(|p| p.first_bw)),
                num(p.map(|p| p.first_pct)),
                num(p.map(|p| p.second_bw)),
                num(p.map(|p| p.second_pct)),
                c.note.clone().unwrap_or_default(),
            ]);
        }
    }
    rows
}

/// `gait_cycles.csv`: [`cycles_records`] as CSV.
pub fn cycles_csv(a: &GaitAnalysis) -> String {
    super::records_csv(&cycles_records(a))
}
