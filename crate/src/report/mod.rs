//! Outputs of a run: `frames.csv`, `muscles.csv` and `summary.json`. The CLI and the web page
//! write them with these same functions, so their files are identical.
//!
//! The summary's peaks are defined in [`crate::analysis::peaks`].
//!
//! Times in the CSVs are written at full precision ([`crate::io::exact`]), every other number
//! with fixed decimals ([`crate::io::fixed`]).

use crate::analysis::peaks::{SidePeaks, side_peaks};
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

/// Values the study reported, to read a run's peaks beside (method.md §12: plausibility anchors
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

/// The study's squat values of its child (method.md §12), when they apply: the task is a squat
/// and the subject a child (`age_years` given and under 18). `None` otherwise: the study's
/// squat is no reference for walking, nor for an adult or a subject of unknown age.
pub fn study_reference(task: crate::input::detect::Task, age_years: Option<f64>) -> Option<StudyReference> {
    let child = age_years.is_some_and(|a| a < 18.0);
    (task == crate::input::detect::Task::Squat && child).then(|| StudyReference {
        source: "the study's squats of one typically developing child (a boy of 9 years, 132 cm, 35 kg): mean peaks over his trials \
                 per leg, and the range of the total's peaks; a plausibility anchor for a comparable child and task, not a test oracle"
            .into(),
        rows: vec![
            ReferenceRow::sides("knee_dp_bw", "knee DP, compression −", -2.50, -1.94),
            ReferenceRow::sides("knee_ap_bw", "knee AP, anterior +", 1.58, 1.05),
            ReferenceRow::sides("knee_ml_bw", "knee ML, medial +", 0.13, 0.30),
            ReferenceRow {
                key: "knee_total_bw".into(),
                label: "knee contact force, total".into(),
                left: None,
                right: None,
                low: Some(2.7),
                high: Some(3.5),
            },
            ReferenceRow::sides("knee_flexion_moment_bw_mm", "external knee flexion moment, xBW-mm", 56.7, 49.0),
        ],
    })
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
            if l.solver == Some(crate::settings::SolverKind::Clarabel)
                && r.model.parameters.solver.solver == crate::settings::SolverKind::Fast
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
        peaks: BySide { left: side_peaks(r, Side::Left, &outliers), right: side_peaks(r, Side::Right, &outliers) },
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

/// The summary as a few lines for a terminal; the study's values (method.md §12: plausibility
/// anchors for a comparable child and task, not test oracles) in a column only when they apply
/// ([`Summary::study_reference`]).
pub fn summary_text(s: &Summary, subject: Option<&str>) -> String {
    let mut t = String::new();
    let who = subject.map(|id| format!(" ({id})")).unwrap_or_default();
    t += &format!(
        "KneeLoad{who}: {} frames; exact {}, relaxed bounds {}, reserve {}, skipped \
         {}, unsolved {}; max moment residual {:.2e} N·m; solver {}; {:.2} s\n",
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
                "warning: {n} {side} {what} unsolved: no solver reached an optimum, so there are \
                 no muscle or contact forces (status `unsolved` in frames.csv, the note says why)\n"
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
