//! Outputs of a run: `frames.csv`, `muscles.csv` and `summary.json`. The CLI and the web page
//! write them with these same functions, so their files are identical.
//!
//! Peaks (per side, over the frames the muscles balanced alone, i.e. status `exact` or
//! `relaxed_bounds`, and not marked as input outliers ([`Results::input_outliers`]); frames that needed reserve moments have muscle forces distorted by the
//! reserves' weight and are left out of the peaks, and counted in `reserve_used`; `unsolved` and
//! `skipped` frames have no forces): `knee_dp_bw` is the most negative distal-proximal component
//! (peak compression); `knee_ap_bw` and `knee_ml_bw` are the values of largest magnitude, with
//! their signs; `knee_total_bw` the largest magnitude of the whole force;
//! `knee_flexion_moment_bw_mm` the largest external knee flexion moment; `patellofemoral_bw` the
//! largest patellofemoral contact force magnitude. A peak taken from a
//! frame where muscles of that leg were at capacity (force = f_max, [`crate::pipeline::at_capacity`])
//! is listed in [`SidePeaks::at_capacity`] with those muscles, and the terminal summary warns
//! of it: the solution there was limited by muscle strength.
//!
//! Times in the CSVs are written at full precision ([`crate::io::exact`]), every other number
//! with fixed decimals ([`crate::io::fixed`]).

use crate::anatomy::{JointKind, Side};
use crate::pipeline::{BALANCED_NAMES, LegFrame, LegStatus, ModelInfo, Results};
use serde::{Deserialize, Serialize};

pub mod session;

fn num(v: f64, decimals: usize) -> String {
    crate::io::fixed(v, decimals)
}

/// `frames.csv`: time (s, full precision); per side the knee, hip and ankle contact force
/// components (×BW, distal frames: AP anterior +, DP compression -, ML medial +) and magnitude,
/// the patellofemoral contact force's magnitude (`left_patellofemoral_bw`, ×BW,
/// [`LegFrame::patellofemoral_bw`]), joint angles (deg), the external knee flexion, adduction and internal-rotation moments
/// (×BW·mm), the 5 balanced moment components the QP balances (`left_moment_knee_flexion_nm`
/// ...: the net internal joint moment on each balanced axis, N·m, [`LegFrame::balanced_moments_nm`]),
/// the reserve moment per component (`left_reserve_knee_flexion_nm` ..., N·m, zero unless the
/// frame needed reserves), the number of muscles at capacity (force = f_max,
/// [`LegFrame::muscles_at_capacity`]), the frame status and, for flagged frames, why; last,
/// `input_outliers`: for a frame an input flag leaves out of the peaks (a marker jump, a
/// kinetics value beyond the physical), which flags (`marker_jump: motion.trc: marker LKNE`,
/// separated by " | "). Cells are empty where a value does not exist (a skipped or unsolved
/// leg's forces, reserves and count).
pub fn frames_csv(r: &Results) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut header = vec!["time_s".to_string()];
    for side in Side::BOTH {
        let s = side.name();
        for j in [JointKind::Knee, JointKind::Hip, JointKind::Ankle] {
            for c in ["dp", "ap", "ml", "total"] {
                header.push(format!("{s}_{}_{c}_bw", j.name()));
            }
        }
        header.push(format!("{s}_patellofemoral_bw"));
        header.push(format!("{s}_knee_flexion_deg"));
        header.push(format!("{s}_hip_flexion_deg"));
        header.push(format!("{s}_ankle_dorsiflexion_deg"));
        header.push(format!("{s}_knee_flexion_moment_bw_mm"));
        header.push(format!("{s}_knee_adduction_moment_bw_mm"));
        header.push(format!("{s}_knee_rotation_moment_bw_mm"));
        for name in BALANCED_NAMES {
            header.push(format!("{s}_moment_{name}_nm"));
        }
        for name in BALANCED_NAMES {
            header.push(format!("{s}_reserve_{name}_nm"));
        }
        header.push(format!("{s}_muscles_at_capacity"));
        header.push(format!("{s}_status"));
        header.push(format!("{s}_note"));
    }
    header.push("input_outliers".to_string());
    w.write_record(&header).expect("in-memory CSV");
    let outliers = outlier_notes(r);
    for (f, pair) in r.frames.iter().enumerate() {
        let mut row = vec![crate::io::exact(r.time[f])];
        for leg in pair {
            for j in [JointKind::Knee, JointKind::Hip, JointKind::Ankle] {
                let c = &leg.jcf[j.index()];
                row.extend([num(c.dp, 6), num(c.ap, 6), num(c.ml, 6), num(c.total(), 6)]);
            }
            row.push(num(leg.patellofemoral_bw, 6));
            row.push(num(leg.knee_flexion_deg, 3));
            row.push(num(leg.hip_flexion_deg, 3));
            row.push(num(leg.ankle_dorsiflexion_deg, 3));
            row.push(num(leg.knee_flexion_moment_bw_mm, 3));
            row.push(num(leg.knee_adduction_moment_bw_mm, 3));
            row.push(num(leg.knee_rotation_moment_bw_mm, 3));
            row.extend(leg.balanced_moments_nm.iter().map(|v| num(*v, 6)));
            row.extend(leg.reserve_nm.iter().map(|v| num(*v, 6)));
            row.push(leg.muscles_at_capacity.map(|n| n.to_string()).unwrap_or_default());
            row.push(leg.status.label().to_string());
            row.push(note(leg));
        }
        row.push(outliers[f].join(" | "));
        w.write_record(&row).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("UTF-8")
}

/// Per frame, the input flags that exclude it from the peaks, as `kind: signal`.
fn outlier_notes(r: &Results) -> Vec<Vec<String>> {
    let mut out = vec![Vec::new(); r.frames.len()];
    for flag in r.input_flags.iter().filter(|f| f.kind.excludes_frames()) {
        let words = format!(
            "{}: {}",
            serde_json::to_value(flag.kind).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
            flag.signal
        );
        for &f in &flag.frames {
            if let Some(o) = out.get_mut(f) {
                o.push(words.clone());
            }
        }
    }
    out
}

/// Why a leg-frame is flagged (empty for an exact frame with nothing to report): what was
/// relaxed, then the frame's other flags, separated by " | ".
pub fn note(leg: &LegFrame) -> String {
    let status = status_note(leg);
    let mut parts: Vec<&str> = Vec::with_capacity(1 + leg.flags.len());
    if !status.is_empty() {
        parts.push(&status);
    }
    parts.extend(leg.flags.iter().map(String::as_str));
    parts.join(" | ")
}

fn status_note(leg: &LegFrame) -> String {
    match &leg.status {
        LegStatus::Exact => String::new(),
        LegStatus::RelaxedBounds => "activation bounds dropped for this frame".into(),
        LegStatus::Reserve => {
            let parts: Vec<String> = BALANCED_NAMES
                .iter()
                .zip(&leg.reserve_nm)
                .filter(|(_, v)| v.abs() > 1e-9)
                .map(|(n, v)| format!("{n} {v:.3} N·m"))
                .collect();
            format!("reserve moments: {}", parts.join("; "))
        }
        LegStatus::Skipped(why) | LegStatus::Unsolved(why) => why.clone(),
    }
}

/// `muscles.csv`: time (s, full precision), then the 84 muscle forces in N (left leg's 42, then
/// the right's), columns named `left_rectus_femoris_N`; empty where the leg was skipped or
/// unsolved.
pub fn muscles_csv(r: &Results) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut header = vec!["time_s".to_string()];
    header.extend(r.muscles.iter().map(|m| format!("{}_{}_N", m.side.name(), m.name.replace([' ', '-', '.'], "_"))));
    w.write_record(&header).expect("in-memory CSV");
    for f in 0..r.frames.len() {
        let mut row = vec![crate::io::exact(r.time[f])];
        row.extend(r.frame_forces(f).iter().map(|v| num(*v, 4)));
        w.write_record(&row).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("UTF-8")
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

/// Per-side frame counts.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct Counts {
    /// Solved exactly.
    pub solved_exact: usize,
    /// Solved with the activation bounds dropped.
    pub relaxed_bounds: usize,
    /// Solved with reserve moments.
    pub reserve_used: usize,
    /// Not computed.
    pub skipped: usize,
    /// No optimum on any rung of the ladder: no forces.
    pub unsolved: usize,
}

/// A flagged leg-frame, for the summary's list.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Flagged {
    /// Frame index (0-based).
    pub frame: usize,
    /// Time, s.
    pub time_s: f64,
    /// Side.
    pub side: Side,
    /// Status label.
    pub status: String,
    /// Why.
    pub note: String,
}

/// Left and right.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BySide<T> {
    /// Left leg.
    pub left: T,
    /// Right leg.
    pub right: T,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Number of motion frames.
    pub frames: usize,
    /// Frames whose two legs were both solved exactly.
    pub solved_exact: usize,
    /// Frames where the worst leg had its activation bounds dropped.
    pub relaxed_bounds: usize,
    /// Frames where the worst leg needed reserve moments.
    pub reserve_used: usize,
    /// Frames where the worst leg was skipped.
    pub skipped: usize,
    /// Frames where a leg was unsolved (the worst status).
    pub unsolved: usize,
    /// The same counts per leg.
    pub per_side: BySide<Counts>,
    /// Largest moment-balance residual over solved leg-frames, N·m.
    pub max_moment_residual_nm: f64,
    /// Solver setting (`fast` or `clarabel`).
    pub solver: String,
    /// Leg-frames the fast solver handed to Clarabel.
    pub clarabel_fallbacks: usize,
    /// Wall time of the run, s.
    pub runtime_s: f64,
    /// Where the joint kinetics came from.
    pub kinetics_source: String,
    /// Body weight, N.
    pub body_weight_n: f64,
    /// The model as run.
    pub model: ModelInfo,
    /// Peaks per side.
    pub peaks: BySide<SidePeaks>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// The first 200 flagged leg-frames (any status but `exact`, or a flag), and every unsolved
    /// one, in frame order.
    pub flagged: Vec<Flagged>,
    /// Input problems that flag frames or the run (body mass against the plates, marker jumps,
    /// kinetics outliers, frozen joints), each with its frames and why.
    pub input_flags: Vec<crate::input::InputFlag>,
    /// Frames an input flag leaves out of the peaks (they count in the status counts as usual).
    pub input_outlier_frames: usize,
    /// The task of the motion trial: `squat`, `gait` or `other`.
    pub task: crate::input::detect::Task,
    /// Whether the task was detected from the motion (the description's `task` absent or
    /// `"auto"`), not stated.
    pub task_detected: bool,
    /// What the motion shows about the task.
    pub task_evidence: String,
    /// The lab axes in force: `{up, forward, up_detected, forward_detected, up_evidence,
    /// forward_evidence}`.
    pub lab: crate::input::detect::LabInfo,
    /// The landmark preset in force: `{name, detected, matched, of}`.
    pub landmark_preset: crate::input::detect::PresetInfo,
    /// The study's values to read the peaks beside ([`study_reference`]): only for a squat of a
    /// child (`subject.age_years` < 18); `null` otherwise.
    pub study_reference: Option<StudyReference>,
}

/// Values the study reported, to read a run's peaks beside (model.md §12: plausibility anchors
/// for a comparable child and task, not test oracles).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReference {
    /// Where the values come from.
    pub source: String,
    /// One row per peak.
    pub rows: Vec<ReferenceRow>,
}

/// One reported value: per side (`left`, `right`) or a range (`low`, `high`), in the unit of
/// the [`SidePeaks`] field `key`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceRow {
    /// The [`SidePeaks`] field (`knee_dp_bw`).
    pub key: String,
    /// In words, with the sign convention.
    pub label: String,
    /// Left leg's value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<f64>,
    /// Right leg's value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right: Option<f64>,
    /// Low end of a range (both legs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    /// High end of a range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
}

impl ReferenceRow {
    fn sides(key: &str, label: &str, left: f64, right: f64) -> ReferenceRow {
        ReferenceRow { key: key.into(), label: label.into(), left: Some(left), right: Some(right), low: None, high: None }
    }
    /// As the terminal summary prints it (`-2.50 / -1.94`, `2.7-3.5`).
    pub fn text(&self) -> String {
        let d = if self.key.ends_with("_bw_mm") { 1 } else { 2 };
        match (self.left, self.right, self.low, self.high) {
            (Some(l), Some(r), _, _) => format!("{l:.d$} / {r:.d$}"),
            (_, _, Some(lo), Some(hi)) => format!("{lo}-{hi}"),
            _ => String::new(),
        }
    }
}

/// The study's squat values of its child (model.md §12), when they apply: the task is a squat
/// and the subject a child (`age_years` given and under 18). `None` otherwise: the study's
/// squat is no reference for walking, nor for an adult or a subject of unknown age.
pub fn study_reference(task: crate::input::detect::Task, age_years: Option<f64>) -> Option<StudyReference> {
    let child = age_years.is_some_and(|a| a < 18.0);
    (task == crate::input::detect::Task::Squat && child).then(|| StudyReference {
        source: "the study's squats of one typically developing child (a boy of 9 years, 132 cm, 35 kg): mean peaks over his trials per leg, and the range of the total's peaks; a plausibility anchor for a comparable child and task, not a test oracle".into(),
        rows: vec![
            ReferenceRow::sides("knee_dp_bw", "knee DP, compression −", -2.50, -1.94),
            ReferenceRow::sides("knee_ap_bw", "knee AP, anterior +", 1.58, 1.05),
            ReferenceRow::sides("knee_ml_bw", "knee ML, medial +", 0.13, 0.30),
            ReferenceRow { key: "knee_total_bw".into(), label: "knee contact force, total".into(), left: None, right: None, low: Some(2.7), high: Some(3.5) },
            ReferenceRow::sides("knee_flexion_moment_bw_mm", "external knee flexion moment, xBW-mm", 56.7, 49.0),
        ],
    })
}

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

fn peaks(r: &Results, side: Side, outliers: &[bool]) -> SidePeaks {
    let legs: Vec<&LegFrame> = r.frames.iter().map(|p| &p[side.index()]).collect();
    let counts = |f: usize| in_peaks(legs[f].status.severity(), outliers[f]);
    let column = |v: fn(&LegFrame) -> f64| legs.iter().map(|l| v(l)).collect::<Vec<f64>>();
    // Per peak (PEAKS order): the values per frame and the rule.
    let columns: [(Vec<f64>, PeakRule); 9] = [
        (column(|l| l.jcf[1].dp), COMPONENT_RULES[0]),
        (column(|l| l.jcf[1].ap), COMPONENT_RULES[1]),
        (column(|l| l.jcf[1].ml), COMPONENT_RULES[2]),
        (column(|l| l.jcf[1].total()), COMPONENT_RULES[3]),
        (column(|l| l.knee_flexion_moment_bw_mm), PeakRule::Largest),
        (column(|l| l.patellofemoral_bw), PeakRule::Largest),
        (column(|l| l.jcf[0].total()), COMPONENT_RULES[3]),
        (column(|l| l.jcf[2].total()), COMPONENT_RULES[3]),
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
            "{side} peak {words} {} {unit} (at {:.3} s) comes from a frame with {n} muscle{} at capacity (force = f_max): {}; the solution there was limited by muscle strength",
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

/// Build the summary of a run.
pub fn summary(r: &Results, runtime_s: f64) -> Summary {
    let outliers = r.input_outliers();
    let mut per = [Counts::default(), Counts::default()];
    let mut whole = Counts::default();
    let mut max_res = 0.0f64;
    let mut fallbacks = 0;
    let mut flagged = Vec::new();
    for (f, pair) in r.frames.iter().enumerate() {
        for (s, l) in pair.iter().enumerate() {
            bump(&mut per[s], &l.status);
            if l.status.solved() {
                max_res = max_res.max(l.residual_nm);
            }
            if l.solver == Some(crate::optimise::SolverKind::Clarabel)
                && r.model.parameters.solver.solver == crate::optimise::SolverKind::Fast
            {
                fallbacks += 1;
            }
            let unsolved = matches!(l.status, LegStatus::Unsolved(_));
            if ((l.status != LegStatus::Exact || !l.flags.is_empty()) && flagged.len() < 200) || unsolved {
                flagged.push(Flagged { frame: f, time_s: r.time[f], side: Side::BOTH[s], status: l.status.label().into(), note: note(l) });
            }
        }
        let worst = pair.iter().max_by_key(|l| l.status.severity()).expect("two legs");
        bump(&mut whole, &worst.status);
    }
    let [left, right] = per;
    Summary {
        frames: r.frames.len(),
        solved_exact: whole.solved_exact,
        relaxed_bounds: whole.relaxed_bounds,
        reserve_used: whole.reserve_used,
        skipped: whole.skipped,
        unsolved: whole.unsolved,
        per_side: BySide { left, right },
        max_moment_residual_nm: max_res,
        solver: r.model.parameters.solver.solver.name().into(),
        clarabel_fallbacks: fallbacks,
        runtime_s,
        kinetics_source: r.kinetics_source.clone(),
        body_weight_n: r.body_weight_n,
        model: r.model.clone(),
        peaks: BySide { left: peaks(r, Side::Left, &outliers), right: peaks(r, Side::Right, &outliers) },
        warnings: r.warnings.clone(),
        flagged,
        input_flags: r.input_flags.clone(),
        input_outlier_frames: r.input_outliers().iter().filter(|o| **o).count(),
        task: r.detection.task.task,
        task_detected: r.detection.task.detected,
        task_evidence: r.detection.task.evidence.clone(),
        lab: r.detection.lab.clone(),
        landmark_preset: r.detection.landmark_preset.clone(),
        study_reference: study_reference(r.detection.task.task, r.age_years),
    }
}

fn bump(c: &mut Counts, s: &LegStatus) {
    match s {
        LegStatus::Exact => c.solved_exact += 1,
        LegStatus::RelaxedBounds => c.relaxed_bounds += 1,
        LegStatus::Reserve => c.reserve_used += 1,
        LegStatus::Skipped(_) => c.skipped += 1,
        LegStatus::Unsolved(_) => c.unsolved += 1,
    }
}

/// The summary as pretty JSON (NaN written as null).
pub fn summary_json(s: &Summary) -> String {
    let mut out = serde_json::to_string_pretty(s).expect("summary serialises");
    out.push('\n');
    out
}

/// The summary as a few lines for a terminal; the study's values (model.md §12: plausibility
/// anchors for a comparable child and task, not test oracles) in a column only when they apply
/// ([`Summary::study_reference`]).
pub fn summary_text(s: &Summary, subject: Option<&str>) -> String {
    let mut t = String::new();
    let who = subject.map(|id| format!(" ({id})")).unwrap_or_default();
    t += &format!(
        "KneeLoad{who}: {} frames; exact {}, relaxed bounds {}, reserve {}, skipped {}, unsolved {}; max moment residual {:.2e} N·m; solver {}; {:.2} s\n",
        s.frames, s.solved_exact, s.relaxed_bounds, s.reserve_used, s.skipped, s.unsolved, s.max_moment_residual_nm, s.solver, s.runtime_s
    );
    t += &format!(
        "model: {} {}; patella: {}; knee: {}; kinetics: {}\n",
        s.model.name,
        s.model.version,
        s.model.patella.short(),
        s.model.knee.kinematics.name(),
        s.kinetics_source
    );
    let det = |d: bool| if d { "detected" } else { "stated" };
    let lab = &s.lab;
    t += &format!(
        "lab: up {} ({}: {}), forward {} ({}: {}); landmarks: preset {} ({}, {} of {} labels); task: {} ({}: {})\n",
        lab.up.name(),
        det(lab.up_detected),
        lab.up_evidence,
        lab.forward.name(),
        det(lab.forward_detected),
        lab.forward_evidence,
        s.landmark_preset.name,
        det(s.landmark_preset.detected),
        s.landmark_preset.matched,
        s.landmark_preset.of,
        s.task.name(),
        det(s.task_detected),
        s.task_evidence
    );
    let study = |key: &str| {
        s.study_reference.as_ref().and_then(|r| r.rows.iter().find(|row| row.key == key)).map(ReferenceRow::text).unwrap_or_default()
    };
    t += "peak knee JCF (xBW)      left     right";
    t += if s.study_reference.is_some() { "    the study's squat (children)\n" } else { "\n" };
    let row = |name: &str, l: f64, r: f64, study: &str| {
        let line = format!("  {name:<22}{l:>7.2}  {r:>7.2}    {study}");
        format!("{}\n", line.trim_end())
    };
    let (l, r) = (&s.peaks.left, &s.peaks.right);
    t += &row("DP (compression -)", l.knee_dp_bw, r.knee_dp_bw, &study("knee_dp_bw"));
    t += &row("AP (anterior +)", l.knee_ap_bw, r.knee_ap_bw, &study("knee_ap_bw"));
    t += &row("ML (medial +)", l.knee_ml_bw, r.knee_ml_bw, &study("knee_ml_bw"));
    t += &row("total", l.knee_total_bw, r.knee_total_bw, &study("knee_total_bw"));
    t += &row("knee flex. moment xBW-mm", l.knee_flexion_moment_bw_mm, r.knee_flexion_moment_bw_mm, &study("knee_flexion_moment_bw_mm"));
    t += &row("patellofemoral total", l.patellofemoral_bw, r.patellofemoral_bw, "");
    t += &row("hip JCF total", l.hip_total_bw, r.hip_total_bw, "");
    t += &row("ankle JCF total", l.ankle_total_bw, r.ankle_total_bw, "");
    for p in l.at_capacity.iter().chain(&r.at_capacity) {
        t += &format!("warning: {}\n", p.note);
    }
    for (side, c) in [(Side::Left, &s.per_side.left), (Side::Right, &s.per_side.right)] {
        if c.unsolved > 0 {
            let (n, what) = if c.unsolved == 1 { (1, "leg-frame is") } else { (c.unsolved, "leg-frames are") };
            t += &format!(
                "warning: {n} {side} {what} unsolved: no solver reached an optimum, so there are no muscle or contact forces (status `unsolved` in frames.csv, the note says why)\n"
            );
        }
    }
    for w in &s.warnings {
        t += &format!("warning: {w}\n");
    }
    for flag in &s.input_flags {
        t += &format!("input flag: {}\n", flag.message);
    }
    if s.input_outlier_frames > 0 {
        t += &format!(
            "input flag: {} frame(s) with input outliers are left out of the peaks (input_outliers in frames.csv)\n",
            s.input_outlier_frames
        );
    }
    t
}
