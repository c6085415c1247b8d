//! What the data themselves say: the landmark naming preset (from the static trial's labels),
//! the lab's up and forward axes (from the force plates, the static trial and the motion) and
//! the task (squat, gait or other, from the motion). One implementation serves the run
//! ([`crate::input::load_trial`] checks stated values against it and fills in `"auto"`), the
//! page's form (`wasm::detect`) and later readers.
//!
//! Every position here is in the LAB frame (the file's own axes), m; forces are on the subject,
//! N. Nothing is guessed: a finding needs clear evidence (a direction within 30° of a lab axis,
//! distances and forces well above noise), else it is `None`.

use crate::anatomy::{Landmark, LandmarkKind, Side};
use crate::geom::Vec3;
use crate::input::description::{AxisSetting, LabAxis};
use crate::input::presets;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The value that asks for detection (`landmarks.preset`, `lab.up`, `lab.forward`, `task`).
pub const AUTO: &str = "auto";

/// A direction counts as along a lab axis when within this angle of it (cos 30°).
const AXIS_COS: f64 = 0.866;

/// How a preset's labels match a static trial's (case-insensitive, exact otherwise).
#[derive(Clone, Debug, PartialEq)]
pub struct PresetMatch {
    /// The preset's name.
    pub preset: String,
    /// Role -> the label as the file spells it, for every role found.
    pub found: BTreeMap<Landmark, String>,
    /// Role -> the label looked for, for every role the preset (or `landmarks.names`) names
    /// that the file lacks.
    pub missing: BTreeMap<Landmark, String>,
}

impl PresetMatch {
    /// Roles found.
    pub fn matched(&self) -> usize {
        self.found.len()
    }
    /// Roles the preset names.
    pub fn of(&self) -> usize {
        self.found.len() + self.missing.len()
    }
}

/// The label of `labels` that is `wanted`: the exact spelling first, else the one label with
/// the same letters in another case (none when two labels are: ambiguous).
pub fn find_label<'a>(labels: &'a [String], wanted: &str) -> Option<&'a String> {
    labels.iter().find(|l| *l == wanted).or_else(|| {
        let mut same = labels.iter().filter(|l| l.eq_ignore_ascii_case(wanted));
        match (same.next(), same.next()) {
            (Some(one), None) => Some(one),
            _ => None,
        }
    })
}

/// Match preset `name` (with the per-role overrides `names`, which win) against a file's
/// marker labels; `None` for an unknown preset.
pub fn match_preset(name: &str, labels: &[String], names: &BTreeMap<Landmark, String>) -> Option<PresetMatch> {
    let mut wanted = presets::preset(name)?;
    wanted.extend(names.iter().map(|(l, s)| (*l, s.clone())));
    let mut m = PresetMatch { preset: name.to_string(), found: BTreeMap::new(), missing: BTreeMap::new() };
    for (role, label) in wanted {
        match find_label(labels, &label) {
            Some(l) => m.found.insert(role, l.clone()),
            None => m.missing.insert(role, label),
        };
    }
    Some(m)
}

/// The preset naming most of `labels` (ties: the first of [`presets::PRESETS`], so a file that
/// names nothing gets `study`).
pub fn best_preset(labels: &[String], names: &BTreeMap<Landmark, String>) -> PresetMatch {
    let mut best: Option<PresetMatch> = None;
    for p in presets::PRESETS {
        let m = match_preset(p, labels, names).expect("listed preset");
        if best.as_ref().is_none_or(|b| m.matched() > b.matched()) {
            best = Some(m);
        }
    }
    best.expect("at least one preset")
}

/// The preset a description asks for (`"auto"`: [`best_preset`]), and whether it was detected.
/// A stated preset that finds almost nothing (at most 2 roles, or a tenth) while another finds
/// at least half of its roles (and 6 or more) is refused: the message is `landmarks.preset: ...`
/// with what the file names and what would fit.
pub fn resolve_preset(
    stated: &str,
    labels: &[String],
    names: &BTreeMap<Landmark, String>,
    static_file: &str,
) -> Result<(PresetMatch, bool), String> {
    if stated == AUTO {
        return Ok((best_preset(labels, names), true));
    }
    let m = match_preset(stated, labels, names).ok_or_else(|| {
        format!("landmarks.preset: unknown preset \"{stated}\" (expected one of: {}, or \"auto\")", presets::PRESETS.join(", "))
    })?;
    let best = best_preset(labels, names);
    let almost_nothing = m.matched() <= 2.max(m.of() / 10);
    if almost_nothing && best.preset != m.preset && best.matched() >= 6 && 2 * best.matched() >= best.of() {
        let mut shown: Vec<&String> = ordered(&m.missing).into_iter().map(|(_, l)| l).collect();
        let more = shown.len() > 3;
        shown.truncate(3);
        let list = shown.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ") + if more { ", ..." } else { "" };
        let names_what = if m.matched() == 0 {
            format!("names none of the \"{stated}\" labels ({list})")
        } else {
            format!("names only {} of the {} \"{stated}\" labels (not {list})", m.matched(), m.of())
        };
        return Err(format!(
            "landmarks.preset: {static_file} {names_what}; \"{}\" finds {} of {}: set landmarks.preset to \"{}\" or \"auto\"",
            best.preset,
            best.matched(),
            best.of(),
            best.preset
        ));
    }
    Ok((m, false))
}

/// Roles in reading order: the pelvis first, then the legs from the knee down.
fn ordered(m: &BTreeMap<Landmark, String>) -> Vec<(Landmark, &String)> {
    let rank = |l: &Landmark| {
        let k = match l.kind {
            LandmarkKind::ASIS => 0,
            LandmarkKind::PSIS => 1,
            LandmarkKind::SACRUM => 2,
            LandmarkKind::HJC => 3,
            k => 4 + LandmarkKind::LIMB.iter().rev().position(|x| *x == k).unwrap_or(0),
        };
        (k, l.side)
    };
    let mut v: Vec<(Landmark, &String)> = m.iter().map(|(l, s)| (*l, s)).collect();
    v.sort_by_key(|(l, _)| rank(l));
    v
}

/// A landmark the model needs that the static trial lacks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissingLandmark {
    /// The role (`LLE`; `SACRUM` stands for "the sacrum or both PSIS").
    pub role: String,
    /// What it is (`left lateral femoral epicondyle`).
    pub description: String,
    /// What it is needed for.
    pub needed_for: String,
    /// The label looked for (`None` when the preset names none for the role).
    pub label: Option<String>,
    /// The file's label nearest to it (edit distance, any case).
    pub nearest: Option<String>,
}

/// The roles the model cannot do without (method.md §4; no fallback in §5), with what each is
/// for: both ASIS; both PSIS or the sacrum; per leg the epicondyles, malleoli, calcaneus and
/// the 1st and 5th metatarsal heads; the hip centres when `settings.hip_centre` is
/// `landmarks`.
pub fn missing_required(
    found: &BTreeMap<Landmark, String>,
    looked_for: &BTreeMap<Landmark, String>,
    labels: &[String],
    hip_landmarks: bool,
) -> Vec<MissingLandmark> {
    use LandmarkKind::*;
    let mut need: Vec<(Landmark, &str)> =
        vec![(Landmark::new(ASIS, Side::Left), "the pelvis frame"), (Landmark::new(ASIS, Side::Right), "the pelvis frame")];
    let psis = Side::BOTH.iter().all(|s| found.contains_key(&Landmark::new(PSIS, *s)));
    if !psis {
        need.push((Landmark::SACRUM, "the pelvis frame (the sacrum, or both PSIS)"));
    }
    for side in Side::BOTH {
        if hip_landmarks {
            need.push((Landmark::new(HJC, side), "the hip joint centre (settings.hip_centre = landmarks)"));
        }
        for (k, what) in [
            (LE, "the thigh frame and knee centre"),
            (ME, "the thigh frame and knee centre"),
            (LM, "the shank frame and ankle centre"),
            (MM, "the shank frame and ankle centre"),
            (CALC, "the foot frame"),
            (MT1, "the foot frame"),
            (MT5H, "the foot frame"),
        ] {
            need.push((Landmark::new(k, side), what));
        }
    }
    // The nearest label among those no role took (any label when all were taken).
    let free: Vec<String> = labels.iter().filter(|l| !found.values().any(|f| f == *l)).cloned().collect();
    let candidates = if free.is_empty() { labels } else { &free };
    need.into_iter()
        .filter(|(l, _)| !found.contains_key(l))
        .map(|(l, what)| {
            let label = looked_for.get(&l).cloned();
            let nearest = nearest_label(label.as_deref().map_or_else(|| l.name(), String::from).as_str(), candidates);
            MissingLandmark {
                role: l.name(),
                description: format!("{}{}", l.side.map(|s| format!("{s} ")).unwrap_or_default(), l.kind.description()),
                needed_for: what.to_string(),
                label,
                nearest,
            }
        })
        .collect()
}

/// The label of `labels` nearest to `wanted` by edit distance (any case; at equal distance, one
/// containing `wanted` first: `RLEX` for `RLE`); `None` when there are no labels.
pub fn nearest_label(wanted: &str, labels: &[String]) -> Option<String> {
    let w = wanted.to_ascii_lowercase();
    labels
        .iter()
        .min_by_key(|l| {
            let l = l.to_ascii_lowercase();
            (strsim::levenshtein(&w, &l), !l.contains(&w))
        })
        .cloned()
}

/// The refusal of a run whose static trial lacks landmarks the model needs: every one, with
/// the label looked for and the nearest label in the file (an `Error::Data`, as the frame
/// builders' own message).
pub fn missing_message(static_file: &str, preset: &str, missing: &[MissingLandmark]) -> String {
    let one = |m: &MissingLandmark| {
        let kind = Landmark::from_name(&m.role).map_or("", |l| l.kind.description());
        let looked = match &m.label {
            Some(l) => format!("looked for \"{l}\""),
            None => format!("the preset \"{preset}\" names no label for it"),
        };
        let near = m.nearest.as_ref().map(|n| format!(", nearest label in the file \"{n}\"")).unwrap_or_default();
        format!("landmark {} ({kind}) is missing; it is needed for {} ({looked}{near})", m.role, m.needed_for)
    };
    let list: Vec<String> = missing.iter().map(one).collect();
    let fix = "map them with landmarks.names (role -> label) or choose landmarks.preset";
    if missing.len() == 1 {
        format!("static trial {static_file}: {}; {}", list[0], fix.replace("them", "it"))
    } else {
        format!(
            "static trial {static_file}: {} landmarks the model needs are missing (preset \"{preset}\"): {}; {fix}",
            missing.len(),
            list.join("; ")
        )
    }
}

/// A lab axis found from the data, with the evidence in words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisFinding {
    /// The signed lab axis.
    pub axis: LabAxis,
    /// What shows it (`force plates: mean 712 N along +Y on the subject`).
    pub evidence: String,
}

/// The signed lab axis `v` points along, when within 30° of one; `v` need not be unit.
pub fn snap(v: &Vec3) -> Option<LabAxis> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let i = (0..3).max_by(|a, b| v[*a].abs().total_cmp(&v[*b].abs())).expect("three axes");
    (v[i].abs() / n >= AXIS_COS).then(|| LabAxis::from_index_sign(i, v[i] > 0.0))
}

/// Up from the force plates: the mean force on the subject over the loaded samples (|F| > 50
/// N) of all plates, when there are at least 10 and it is clearly along an axis.
pub fn up_from_plates(forces: &[Vec<Vec3>]) -> Option<AxisFinding> {
    let loaded: Vec<&Vec3> = forces.iter().flatten().filter(|f| f.iter().all(|x| x.is_finite()) && f.norm() > 50.0).collect();
    if loaded.len() < 10 {
        return None;
    }
    let mean = loaded.iter().fold(Vec3::zeros(), |a, f| a + *f) / loaded.len() as f64;
    let axis = snap(&mean)?;
    Some(AxisFinding { axis, evidence: format!("force plates: mean {:.0} N along {} on the subject", mean.dot(&axis.unit()), axis.name()) })
}

/// Up from the static trial: the pelvis points (landmarks or markers) above the feet points,
/// by at least 0.25 m and clearly along an axis.
pub fn up_from_static(pelvis: &[Vec3], feet: &[Vec3], what: &str) -> Option<AxisFinding> {
    let d = centroid(pelvis)? - centroid(feet)?;
    let axis = snap(&d).filter(|_| d.norm() >= 0.25)?;
    Some(AxisFinding {
        axis,
        evidence: format!(
            "static trial: the pelvis {what} lie {:.2} m above the ankle and foot {what} along {}",
            d.dot(&axis.unit()),
            axis.name()
        ),
    })
}

/// Forward from the walk: the pelvis's horizontal travel (across `up`) from its first to its
/// last tracked frame, when over 0.5 m and clearly along an axis.
pub fn forward_from_walk(pelvis: &[Vec3], up: LabAxis) -> Option<AxisFinding> {
    let d = horizontal(&(*pelvis.iter().rev().find(|p| finite(p))? - *pelvis.iter().find(|p| finite(p))?), up);
    let axis = snap(&d).filter(|_| d.norm() > 0.5)?;
    Some(AxisFinding { axis, evidence: format!("motion: the pelvis travels {:.2} m along {}", d.dot(&axis.unit()), axis.name()) })
}

/// Forward from the feet: heel to toe in the static trial, both feet averaged (so toe-out
/// cancels), across `up`, when over 50 mm and clearly along an axis.
pub fn forward_from_feet(heel_to_toe: &[Vec3], up: LabAxis) -> Option<AxisFinding> {
    let d = horizontal(&centroid(heel_to_toe)?, up);
    let axis = snap(&d).filter(|_| d.norm() > 0.05)?;
    Some(AxisFinding {
        axis,
        evidence: format!("static trial: heel to toe points along {} (mean {:.0} mm)", axis.name(), d.dot(&axis.unit()) * 1e3),
    })
}

fn finite(p: &Vec3) -> bool {
    p.iter().all(|x| x.is_finite())
}

fn centroid(p: &[Vec3]) -> Option<Vec3> {
    let ok: Vec<&Vec3> = p.iter().filter(|p| finite(p)).collect();
    (!ok.is_empty()).then(|| ok.iter().fold(Vec3::zeros(), |a, p| a + *p) / ok.len() as f64)
}

fn horizontal(v: &Vec3, up: LabAxis) -> Vec3 {
    let mut h = *v;
    h[up.index_sign().0] = 0.0;
    h
}

/// The lab's up and forward as used, whether each was detected, and the evidence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LabInfo {
    /// The lab axis pointing up.
    pub up: LabAxis,
    /// The lab axis pointing forward.
    pub forward: LabAxis,
    /// Whether `up` was detected (`lab.up` = `"auto"`).
    pub up_detected: bool,
    /// Whether `forward` was detected.
    pub forward_detected: bool,
    /// What the data show about up (or that nothing could be checked).
    pub up_evidence: String,
    /// What the data show about forward.
    pub forward_evidence: String,
}

/// The evidence about up: from the plates and from the static trial.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct UpEvidence {
    /// From the force plates ([`up_from_plates`]).
    pub plates: Option<AxisFinding>,
    /// From the static trial ([`up_from_static`]).
    pub statics: Option<AxisFinding>,
}

/// The up axis: the stated one checked against the evidence, or the detected one. The plates
/// decide when present; when they and the static trial disagree, the static trial (a pelvis is
/// above the feet whatever the plates' sign convention) says which field is wrong. Errors are
/// `field: message` (`lab.up: ...`, `force_plates.force_on: ...`).
pub fn resolve_up(stated: AxisSetting, e: &UpEvidence, force_on_plate: bool) -> Result<(LabAxis, bool, String), String> {
    if let (Some(p), Some(s)) = (&e.plates, &e.statics)
        && p.axis != s.axis
        && stated.stated().is_none_or(|a| a == s.axis)
    {
        let (now, other) = if force_on_plate { ("plate", "subject") } else { ("subject", "plate") };
        return Err(if p.axis.unit() == -s.axis.unit() {
            format!(
                "force_plates.force_on: with force_on \"{now}\" the plates push the subject DOWN ({}), while up \
                 is {} ({}): the signals are the force on the {other}; set force_plates.force_on to \"{other}\"",
                p.evidence,
                s.axis.name(),
                s.evidence
            )
        } else {
            format!(
                "force_plates.plates: the plates' force on the subject is horizontal \
                 ({}), while up is {} ({}): check the plates' force signals",
                p.evidence,
                s.axis.name(),
                s.evidence
            )
        });
    }
    let found = e.plates.as_ref().or(e.statics.as_ref());
    match (stated.stated(), found) {
        (Some(a), Some(f)) if a != f.axis => Err(format!(
            "lab.up: \"{}\" is contradicted by the data: {}, so up is {} in this lab ({} {}); set lab.up to \"{}\" (or \"auto\")",
            a.name(),
            f.evidence,
            f.axis.name(),
            a.name(),
            if a.unit() == -f.axis.unit() { "points down" } else { "is horizontal" },
            f.axis.name()
        )),
        (Some(a), Some(f)) => Ok((a, false, f.evidence.clone())),
        (Some(a), None) => Ok((a, false, "stated; no force plates or pelvis and foot landmarks to check it".into())),
        (None, Some(f)) => Ok((f.axis, true, f.evidence.clone())),
        (None, None) => Err("lab.up: \"auto\" found no evidence (no loaded force plates, no pelvis and foot landmarks or \
                             tracking markers in the static trial); state the lab axis that points up (\"+X\" ... \"-Z\")"
            .into()),
    }
}

/// The forward axis: the stated one checked against the walk (when the pelvis clearly travels)
/// or else the feet, or the detected one. Errors are `lab.forward: message`.
pub fn resolve_forward(
    stated: AxisSetting,
    walk: Option<AxisFinding>,
    feet: Option<AxisFinding>,
    up: LabAxis,
) -> Result<(LabAxis, bool, String), String> {
    if let Some(a) = stated.stated()
        && a.index_sign().0 == up.index_sign().0
    {
        return Err(format!(
            "lab.forward: \"{}\" lies along the up axis {}: set lab.forward to a horizontal axis (or \"auto\")",
            a.name(),
            up.name()
        ));
    }
    let found = walk.or(feet);
    match (stated.stated(), found) {
        (Some(a), Some(f)) if a != f.axis => Err(format!(
            "lab.forward: \"{}\" is contradicted by the data: {}, so forward is \
             {} in this lab ({} {}); set lab.forward to \"{}\" (or \"auto\")",
            a.name(),
            f.evidence,
            f.axis.name(),
            a.name(),
            if a.unit() == -f.axis.unit() { "points backward" } else { "points sideways" },
            f.axis.name()
        )),
        (Some(a), Some(f)) => Ok((a, false, f.evidence)),
        (Some(a), None) => Ok((a, false, "stated; no walk and no heel and toe landmarks to check it".into())),
        (None, Some(f)) => Ok((f.axis, true, f.evidence)),
        (None, None) => Err("lab.forward: \"auto\" found no evidence (the pelvis does not travel 0.5 m, and the static \
                             trial has no heel and toe landmarks); state the lab axis the subject faces (\"+X\" ... \"-Z\")"
            .into()),
    }
}

/// What the motion trial records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// Repeated squats: the pelvis goes down and up, over the feet.
    Squat,
    /// Walking: the pelvis travels.
    Gait,
    /// Anything else (standing, a single dip, a turn ...).
    Other,
}

impl Task {
    /// As written (`squat`, `gait`, `other`).
    pub fn name(self) -> &'static str {
        match self {
            Task::Squat => "squat",
            Task::Gait => "gait",
            Task::Other => "other",
        }
    }
}

/// The task of a run: what it is, whether detected, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskInfo {
    /// The task.
    pub task: Task,
    /// Whether it was detected (`task` absent or `"auto"`).
    pub detected: bool,
    /// What the motion shows.
    pub evidence: String,
}

impl TaskInfo {
    /// `gait (detected: motion: the pelvis travels 7.10 m horizontally)`, as messages give it.
    pub fn described(&self) -> String {
        format!("{} ({}: {})", self.task.name(), if self.detected { "detected" } else { "stated" }, self.evidence)
    }
}

/// The task from the motion. `gait` when the pelvis travels more than 1 m horizontally, or
/// when it stays put while each foot swings more than 0.5 m back and forth under it (a
/// treadmill). `squat` when the pelvis travels less than 0.5 m and its height above the feet
/// (above the floor when no foot markers are tracked) drops at least twice, and comes back, by
/// 10 % of its standing height above the feet (at least 60 mm): a pelvis cannot drop over
/// planted feet without flexing the knees. Otherwise `other`. `pelvis` and each foot (`feet`,
/// left and right) are per-frame centroids (NaN where untracked; a foot may be empty), lab
/// frame, m.
pub fn task(pelvis: &[Vec3], feet: [&[Vec3]; 2], up: LabAxis) -> (Task, String) {
    let ok: Vec<(usize, &Vec3)> = pelvis.iter().enumerate().filter(|(_, p)| finite(p)).collect();
    let (Some(first), Some(last)) = (ok.first(), ok.last()) else {
        return (Task::Other, "motion: the pelvis is not tracked".into());
    };
    let travel = horizontal(&(last.1 - first.1), up).norm();
    if travel > 1.0 {
        return (Task::Gait, format!("motion: the pelvis travels {travel:.2} m horizontally"));
    }
    // Each foot's horizontal swing relative to the pelvis (the larger horizontal range).
    let swing = |foot: &[Vec3]| -> f64 {
        let rel: Vec<Vec3> = ok.iter().filter_map(|(f, p)| foot.get(*f).filter(|q| finite(q)).map(|q| horizontal(&(q - *p), up))).collect();
        (0..3)
            .map(|i| rel.iter().map(|v| v[i]).fold(f64::NEG_INFINITY, f64::max) - rel.iter().map(|v| v[i]).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    };
    let swings = [swing(feet[0]), swing(feet[1])];
    if swings.iter().all(|s| *s > 0.5) {
        return (
            Task::Gait,
            format!(
                "motion: the pelvis travels {travel:.2} m while the feet swing {:.2} / {:.2} m \
                 (left / right) back and forth under it (walking on the spot or a treadmill)",
                swings[0], swings[1]
            ),
        );
    }
    let u = up.unit();
    let foot_mid = |f: usize| -> Option<Vec3> { centroid(&feet.iter().filter_map(|t| t.get(f).copied()).collect::<Vec<_>>()) };
    let have_feet = ok.iter().filter(|(f, _)| foot_mid(*f).is_some()).count() * 2 > ok.len();
    let height: Vec<f64> = ok
        .iter()
        .map(|(f, p)| if have_feet { foot_mid(*f).map_or(f64::NAN, |q| (*p - q).dot(&u)) } else { p.dot(&u) })
        .filter(|h| h.is_finite())
        .collect();
    let top = height.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let depth = if have_feet { (0.1 * top).max(0.06) } else { 0.06 };
    // Hysteresis: down below top - depth, back up above top - depth / 2.
    let (mut down, mut count, mut lowest) = (false, 0usize, f64::INFINITY);
    for h in &height {
        lowest = lowest.min(*h);
        if !down && *h < top - depth {
            down = true;
        } else if down && *h > top - depth / 2.0 {
            down = false;
            count += 1;
        }
    }
    let dip = top - lowest;
    let over = if have_feet { "its height above the feet" } else { "its height" };
    if travel < 0.5 && count >= 2 {
        (
            Task::Squat,
            format!(
                "motion: the pelvis goes down and up {count} times ({over} drops by up to {:.0} mm) and travels {travel:.2} m",
                dip * 1e3
            ),
        )
    } else {
        (
            Task::Other,
            format!(
                "motion: the pelvis travels {travel:.2} m and goes down and up {count} \
                 time(s) by at least {:.0} mm ({over} drops by up to {:.0} mm)",
                depth * 1e3,
                dip * 1e3
            ),
        )
    }
}

/// The preset in force, for the summary: `{name, detected, matched, of}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PresetInfo {
    /// The preset's name.
    pub name: String,
    /// Whether it was detected (`landmarks.preset` = `"auto"`).
    pub detected: bool,
    /// Roles whose label the static trial has.
    pub matched: usize,
    /// Roles the preset (with `landmarks.names`) names.
    pub of: usize,
}

impl PresetInfo {
    /// Of a match.
    pub fn of_match(m: &PresetMatch, detected: bool) -> PresetInfo {
        PresetInfo { name: m.preset.clone(), detected, matched: m.matched(), of: m.of() }
    }
}

/// What a run used, stated or detected: the lab axes, the landmark preset and the task.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Detection {
    /// The lab axes.
    pub lab: LabInfo,
    /// The landmark preset.
    pub landmark_preset: PresetInfo,
    /// The task.
    pub task: TaskInfo,
}

/// The data the lab and task detection look at, all in the lab frame, m.
pub struct LabData<'a> {
    /// Static-trial markers, averaged: label -> position.
    pub static_markers: &'a BTreeMap<String, Vec3>,
    /// Landmark roles found -> their labels.
    pub landmarks: &'a BTreeMap<Landmark, String>,
    /// The description's `tracking` lists (segment key -> marker labels).
    pub tracking: &'a BTreeMap<String, Vec<String>>,
    /// Motion-trial markers: label -> position per frame (NaN in gaps).
    pub motion: &'a BTreeMap<String, Vec<Vec3>>,
    /// Each plate's force on the subject per sample, N.
    pub plate_forces: &'a [Vec<Vec3>],
}

/// Landmark kinds of the ankle and foot (the "feet" of the up and task detection).
const FOOT_KINDS: [LandmarkKind; 7] =
    [LandmarkKind::LM, LandmarkKind::MM, LandmarkKind::CALC, LandmarkKind::MT1, LandmarkKind::MT5H, LandmarkKind::MT5, LandmarkKind::NT];

impl LabData<'_> {
    /// The pelvis's labels: `tracking.pelvis` when given, else the pelvic landmarks' labels;
    /// and what they are (`markers` / `landmarks`).
    fn pelvis_labels(&self, landmarks_first: bool) -> (Vec<String>, &'static str) {
        let lms: Vec<String> = self
            .landmarks
            .iter()
            .filter(|(l, _)| matches!(l.kind, LandmarkKind::ASIS | LandmarkKind::PSIS | LandmarkKind::SACRUM))
            .map(|(_, s)| s.clone())
            .collect();
        let tracked = self.tracking.get("pelvis").cloned().unwrap_or_default();
        match (landmarks_first, lms.len() >= 2, tracked.is_empty()) {
            (true, true, _) | (false, true, true) => (lms, "landmarks"),
            _ => (tracked, "markers"),
        }
    }

    /// The feet's labels in the static trial: the ankle and foot landmarks', else
    /// `tracking.*_foot`.
    fn feet_labels(&self) -> (Vec<String>, &'static str) {
        let lms: Vec<String> = self.landmarks.iter().filter(|(l, _)| FOOT_KINDS.contains(&l.kind)).map(|(_, s)| s.clone()).collect();
        if lms.len() >= 2 {
            return (lms, "landmarks");
        }
        (["left_foot", "right_foot"].iter().filter_map(|k| self.tracking.get(*k)).flatten().cloned().collect(), "markers")
    }

    /// The evidence about up ([`up_from_plates`], [`up_from_static`]).
    pub fn up(&self) -> UpEvidence {
        let at = |labels: &[String]| -> Vec<Vec3> { labels.iter().filter_map(|l| self.static_markers.get(l).copied()).collect() };
        let (pelvis, pw) = self.pelvis_labels(true);
        let (feet, fw) = self.feet_labels();
        let what = if pw == fw { pw } else { "landmarks and markers" };
        UpEvidence { plates: up_from_plates(self.plate_forces), statics: up_from_static(&at(&pelvis), &at(&feet), what) }
    }

    /// Per motion frame, the centroid of the labels present in the motion (NaN in a frame where
    /// one is missing, or all of them when `all` is false); empty when none is in the motion.
    fn track(&self, labels: &[String], all: bool) -> Vec<Vec3> {
        let trajs: Vec<&Vec<Vec3>> = labels.iter().filter_map(|l| self.motion.get(l)).collect();
        let n = trajs.first().map_or(0, |t| t.len());
        (0..n)
            .map(|f| {
                let ok: Vec<Vec3> = trajs.iter().map(|t| t[f]).filter(finite).collect();
                if ok.is_empty() || (all && ok.len() < trajs.len()) {
                    Vec3::repeat(f64::NAN)
                } else {
                    ok.iter().sum::<Vec3>() / ok.len() as f64
                }
            })
            .collect()
    }

    /// The evidence about forward: the walk ([`forward_from_walk`]) and the feet
    /// ([`forward_from_feet`]).
    pub fn forward(&self, up: LabAxis) -> (Option<AxisFinding>, Option<AxisFinding>) {
        let (pelvis, _) = self.pelvis_labels(false);
        let walk = forward_from_walk(&self.track(&pelvis, true), up);
        let mut heel_to_toe = Vec::new();
        for side in Side::BOTH {
            let at = |k| self.landmarks.get(&Landmark::new(k, side)).and_then(|l| self.static_markers.get(l)).copied();
            let toes: Vec<Vec3> = [LandmarkKind::MT1, LandmarkKind::MT5H].into_iter().filter_map(at).collect();
            if let (Some(heel), Some(toe)) = (at(LandmarkKind::CALC), centroid(&toes)) {
                heel_to_toe.push(toe - heel);
            }
        }
        (walk, forward_from_feet(&heel_to_toe, up))
    }

    /// The task ([`task`]): the pelvis, and each foot's `tracking` markers (else its ankle and
    /// foot landmarks) in the motion.
    pub fn task(&self, up: LabAxis) -> (Task, String) {
        let (pelvis, _) = self.pelvis_labels(false);
        let foot = |side: Side| -> Vec<Vec3> {
            let labels = match self.tracking.get(&format!("{}_foot", side.name())) {
                Some(t) => t.clone(),
                None => self
                    .landmarks
                    .iter()
                    .filter(|(l, _)| l.side == Some(side) && FOOT_KINDS.contains(&l.kind))
                    .map(|(_, s)| s.clone())
                    .collect(),
            };
            self.track(&labels, false)
        };
        let (left, right) = (foot(Side::Left), foot(Side::Right));
        task(&self.track(&pelvis, true), [&left, &right], up)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapping_needs_a_direction_within_30_degrees() {
        assert_eq!(snap(&Vec3::new(0.1, 0.9, 0.2)), Some(LabAxis::PosY));
        assert_eq!(snap(&Vec3::new(0.0, 0.0, -3.0)), Some(LabAxis::NegZ));
        assert_eq!(snap(&Vec3::new(1.0, 1.0, 0.0)), None);
        assert_eq!(snap(&Vec3::zeros()), None);
    }

    #[test]
    fn plug_in_gait_full_body_and_lower_body_statics_pick_plug_in_gait() {
        // Vicon's Plug-in Gait full-body marker set (head, trunk, arms, then the lower body; no
        // sacrum marker, the PSIS pair instead; no medial knee or ankle markers).
        let full: Vec<String> =
            "LFHD RFHD LBHD RBHD C7 T10 CLAV STRN RBAK LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO RUPA RELB RFRM RWRA RWRB RFIN \
             LASI RASI LPSI RPSI LTHI LKNE LTIB LANK LHEE LTOE RTHI RKNE RTIB RANK RHEE RTOE"
                .split_whitespace()
                .map(String::from)
                .collect();
        let m = best_preset(&full, &BTreeMap::new());
        assert_eq!(m.preset, "plug-in-gait");
        assert_eq!((m.matched(), m.of()), (10, 15));
        let mut missing: Vec<String> = m.missing.keys().map(|l| l.name()).collect();
        missing.sort();
        assert_eq!(missing, ["LME", "LMM", "RME", "RMM", "SACRUM"]);
        // Lower body with the medial extension and a sacrum, labels in lower case: every role.
        let lower: Vec<String> = "sacr lasi rasi lpsi rpsi lthi lkne lknm ltib lank lmed lhee ltoe rthi rkne rknm rtib rank rmed rhee rtoe"
            .split_whitespace()
            .map(String::from)
            .collect();
        let m = best_preset(&lower, &BTreeMap::new());
        assert_eq!((m.preset.as_str(), m.matched(), m.of()), ("plug-in-gait", 15, 15));
        // A CAST / IOR static picks cast-ior.
        let cast: Vec<String> = ["IAS", "IPS", "FTC", "FLE", "FME", "FAX", "TTC", "FAL", "TAM", "FCC", "FM1", "FM5"]
            .iter()
            .flat_map(|l| [format!("L{l}"), format!("R{l}")])
            .collect();
        assert_eq!(best_preset(&cast, &BTreeMap::new()).preset, "cast-ior");
    }

    #[test]
    fn nearest_label_is_by_edit_distance_in_any_case() {
        let labels: Vec<String> = ["L.ASIS", "R.ASIS", "V.Sacral"].map(String::from).to_vec();
        assert_eq!(nearest_label("LASIS", &labels).as_deref(), Some("L.ASIS"));
        assert_eq!(nearest_label("sacrum", &labels).as_deref(), Some("V.Sacral"));
        assert_eq!(nearest_label("x", &[]), None);
    }

    #[test]
    fn a_squat_a_walk_and_standing_are_told_apart() {
        let up = LabAxis::PosZ;
        let n = 400;
        let feet = vec![Vec3::new(0.0, 0.0, 0.05); n];
        let squat: Vec<Vec3> =
            (0..n).map(|i| Vec3::new(0.0, 0.0, 0.7 - 0.15 * (1.0 - (i as f64 / 100.0 * std::f64::consts::TAU).cos()))).collect();
        assert_eq!(task(&squat, [&feet, &feet], up).0, Task::Squat);
        let walk: Vec<Vec3> = (0..n).map(|i| Vec3::new(0.0, 1.3 * i as f64 / 100.0, 0.9)).collect();
        assert_eq!(task(&walk, [&feet, &feet], up).0, Task::Gait);
        // On a treadmill: the pelvis stays, the feet swing 0.7 m in antiphase.
        let stay = vec![Vec3::new(0.0, 0.0, 0.9); n];
        let swing = |phase: f64| -> Vec<Vec3> {
            (0..n).map(|i| Vec3::new(0.0, 0.35 * (i as f64 / 100.0 * std::f64::consts::TAU + phase).sin(), 0.05)).collect()
        };
        let (l, r) = (swing(0.0), swing(std::f64::consts::PI));
        assert_eq!(task(&stay, [&l, &r], up).0, Task::Gait);
        assert_eq!(task(&stay, [&feet, &feet], up).0, Task::Other);
        // A single dip is no repeated squat.
        let one: Vec<Vec3> = (0..n).map(|i| Vec3::new(0.0, 0.0, if (100..200).contains(&i) { 0.4 } else { 0.7 })).collect();
        assert_eq!(task(&one, [&feet, &feet], up).0, Task::Other);
    }
}
