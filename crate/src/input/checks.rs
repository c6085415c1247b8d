//! Consistency checks on input that parsed: each either refuses the input (an [`Error`] naming
//! the file, field or row, and what would fix it) or flags frames or the run ([`InputFlag`]).
//! A plausible wrong number is the worst outcome for a clinic, so every check here stands
//! between a readable file and a normal-looking result. The README lists what is checked and
//! what cannot be.
//!
//! Units are SI in the canonical lab frame (X forward, Y up, Z right) unless a name says
//! otherwise; frames are 0-based motion frames, rows 1-based file lines.

use super::description::LengthUnit;
use super::{InputFlag, InputFlagKind, PlateSamples};
use crate::anatomy::{JointKind, Side};
use crate::error::{Error, InputError, Result};
use crate::geom::Vec3;
use crate::io::SignalFile;
use crate::kinetics::JointLoad;
use crate::settings::{InputChecks, Settings, number};
use std::collections::BTreeMap;

/// Largest lab coordinate believed, m: capture volumes are tens of metres, so a coordinate of
/// kilometres is a corrupt cell (or, at a thousandth of that, a wrong unit, which the unit
/// checks diagnose).
pub const MAX_COORDINATE_M: f64 = 1e4;

/// Refuse a marker file with a coordinate beyond [`MAX_COORDINATE_M`] (after the unit `scale`,
/// m per file unit), naming its row and column.
pub fn coordinates(sf: &SignalFile, scale: f64, unit_field: &str) -> Result<()> {
    for s in sf.signals.iter().filter(|s| s.data.len() == 3) {
        for (axis, series) in s.data.iter().enumerate() {
            if let Some(f) = series.iter().position(|v| v.is_finite() && (v * scale).abs() > MAX_COORDINATE_M) {
                let v = series[f];
                return Err(Error::Input(InputError::cell(
                    &sf.file,
                    sf.line_of(f),
                    s.columns[axis],
                    format!(
                        "marker \"{}\" {} = {} is {} m from the lab origin, beyond any \
                         capture volume ({} m): a corrupt cell, or a wrong {unit_field}",
                        s.name,
                        s.components.get(axis).map_or("coordinate", String::as_str),
                        number(v),
                        number(v * scale),
                        number(MAX_COORDINATE_M)
                    ),
                )));
            }
        }
    }
    Ok(())
}

/// Who states a file's length unit, for messages: `static.length_unit says m` or
/// `subject01_static.trc states mm`.
pub fn unit_source(sf: &SignalFile, field: &str, unit: LengthUnit) -> String {
    if sf.length_unit.is_some() { format!("{} states {}", sf.file, unit.name()) } else { format!("{field} says {}", unit.name()) }
}

/// The length unit that would bring `ratio` (measured over expected, with the unit `declared`)
/// nearest 1, when it is another unit and brings it inside 0.5-2.
fn better_unit(ratio: f64, declared: LengthUnit) -> Option<LengthUnit> {
    let target = declared.to_m() / ratio;
    [LengthUnit::Mm, LengthUnit::Cm, LengthUnit::M]
        .into_iter()
        .filter(|u| *u != declared)
        .min_by(|a, b| (a.to_m() / target).ln().abs().total_cmp(&(b.to_m() / target).ln().abs()))
        .filter(|u| (0.5..=2.0).contains(&(ratio * u.to_m() / declared.to_m())))
}

/// Refuse lengths whose size, against what they should be, says the unit is wrong. `ratios`:
/// measured over expected distances (with the declared unit); `what` words them (`distances
/// between markers of one segment in motion.txt are`, followed by the lengths), `expected` says
/// against what.
pub fn length_unit(
    ratios: &[f64],
    declared: LengthUnit,
    source: &str,
    what: &str,
    expected: &str,
    lengths_m: (f64, f64),
    file: &str,
) -> Result<()> {
    let mut r: Vec<f64> = ratios.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    if r.is_empty() {
        return Ok(());
    }
    r.sort_by(f64::total_cmp);
    let median = r[r.len() / 2];
    if (0.5..=2.0).contains(&median) {
        return Ok(());
    }
    let (lo, hi) = lengths_m;
    let shown = |m: f64| m / declared.to_m();
    let range = if round3(lo) == round3(hi) {
        number(round3(shown(lo)))
    } else {
        format!("{}-{}", number(round3(shown(lo))), number(round3(shown(hi))))
    };
    let base = format!("{source}; {what} {range} {}, {}x {expected}", declared.name(), number(round3(median)));
    match better_unit(median, declared) {
        Some(u) => Err(Error::Input(InputError::file(file, format!("{base}: that suggests {}; correct the unit", u.name())))),
        // No unit explains a factor this large: refuse rather than scale by it.
        None if !(0.2..=5.0).contains(&median) => Err(Error::Input(InputError::file(
            file,
            format!("{base}, which no length unit explains: check the file and the landmark labels"),
        ))),
        None => Ok(()),
    }
}

fn round3(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let p = 10f64.powf(2.0 - v.abs().log10().floor());
    (v * p).round() / p
}

/// Distances between markers fixed to one segment (its tracking markers), static against
/// motion: the motion's unit must match the static trial's. Returns ratios and the motion
/// distances (m).
pub fn cluster_ratios(
    static_markers: &BTreeMap<String, Vec3>,
    motion: &BTreeMap<String, Vec<Vec3>>,
    clusters: &[Vec<String>],
) -> (Vec<f64>, Vec<f64>) {
    let mut ratios = Vec::new();
    let mut lengths = Vec::new();
    for names in clusters {
        for (i, a) in names.iter().enumerate() {
            for b in &names[i + 1..] {
                let (Some(sa), Some(sb), Some(ma), Some(mb)) = (static_markers.get(a), static_markers.get(b), motion.get(a), motion.get(b))
                else {
                    continue;
                };
                let d_static = (sa - sb).norm();
                if d_static < 1e-6 {
                    continue;
                }
                // The first frame where both are seen.
                if let Some((pa, pb)) = ma.iter().zip(mb).find(|(p, q)| p.iter().chain(q.iter()).all(|x| x.is_finite())) {
                    let d = (pa - pb).norm();
                    ratios.push(d / d_static);
                    lengths.push(d);
                }
            }
        }
    }
    (ratios, lengths)
}

/// Refuse a tracking list that names one marker for two segments.
pub fn tracking_lists(tracking: &BTreeMap<String, Vec<String>>, description_file: &str) -> Result<()> {
    let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
    for (seg, list) in tracking {
        for m in list {
            if let Some(other) = seen.insert(m, seg)
                && other != seg
            {
                return Err(Error::Input(InputError::file(
                    description_file,
                    format!(
                        "tracking.{seg} and tracking.{other} both list marker \"{m}\": \
                         a marker is fixed to one segment; remove it from one list"
                    ),
                )));
            }
            if list.iter().filter(|x| *x == m).count() > 1 {
                return Err(Error::Input(InputError::file(
                    description_file,
                    format!("tracking.{seg}: marker \"{m}\" is listed twice; list each marker once"),
                )));
            }
        }
    }
    Ok(())
}

/// Refuse a moment unit the body mass contradicts: the 95th percentile of the joint moments,
/// per kg, lies far outside what walking or squatting produce (0.02 to 20 N·m/kg; peaks are
/// 0.5 to 3) and a factor 1000 would bring it inside.
pub fn moment_unit(
    moments_nm: &[f64],
    mass_kg: f64,
    declared: super::description::MomentUnit,
    file: &str,
    description_file: &str,
) -> Result<()> {
    use super::description::MomentUnit;
    let mut m: Vec<f64> = moments_nm.iter().filter(|x| x.is_finite()).map(|x| x.abs()).collect();
    if m.len() < 10 {
        return Ok(());
    }
    m.sort_by(f64::total_cmp);
    let p95 = m[m.len() * 95 / 100];
    let per_kg = p95 / mass_kg;
    let (other, factor) = match declared {
        MomentUnit::Nm => (MomentUnit::Nmm, 1e-3),
        MomentUnit::Nmm => (MomentUnit::Nm, 1e3),
    };
    let name = |u: MomentUnit| match u {
        MomentUnit::Nm => "N.m",
        MomentUnit::Nmm => "N.mm",
    };
    if !(0.02..=20.0).contains(&per_kg) {
        let hint = if (0.05..=10.0).contains(&(per_kg * factor)) {
            format!("they suggest {}", name(other))
        } else {
            "no moment unit explains them: check the file and the signal mapping".to_string()
        };
        return Err(Error::Input(InputError::file(
            description_file,
            format!(
                "kinetics.moment_unit says {}; the joint moments of {file} reach {} N·m (95th percentile), \
                 {} N·m/kg for the {} kg subject, where walking and squatting give 0.5-3 N·m/kg: {hint}",
                name(declared),
                number(round3(p95)),
                number(round3(per_kg)),
                number(mass_kg)
            ),
        )));
    }
    Ok(())
}

/// Refuse a record whose duration, at the rate the description states, cannot be the motion's:
/// a wrong `rate_hz` stretches or squeezes it onto the motion. Files with their own time
/// column are exempt (their times are what they are).
pub fn record_duration(
    sf: &SignalFile,
    rate_hz: f64,
    motion_duration_s: f64,
    motion_file: &str,
    field: &str,
    description_file: &str,
) -> Result<()> {
    if sf.time.is_some() || sf.frames < 2 || motion_duration_s <= 0.0 {
        return Ok(());
    }
    let duration = (sf.frames - 1) as f64 / rate_hz;
    let ratio = duration / motion_duration_s;
    if (0.67..=1.5).contains(&ratio) {
        return Ok(());
    }
    let matching = (sf.frames - 1) as f64 / motion_duration_s;
    Err(Error::Input(InputError::file(
        description_file,
        format!(
            "{field} is {} Hz, so the {} samples of {} last {} s, but the motion ({motion_file}) \
             lasts {} s; at {} Hz they would match: check {field} (and the motion's rate)",
            number(rate_hz),
            sf.frames,
            sf.file,
            number(round3(duration)),
            number(round3(motion_duration_s)),
            number(round3(matching))
        ),
    )))
}

/// Frames `f` ± `widen` (within `0..n`) for each `f` of `frames`, sorted, without repeats.
fn widened(frames: &[usize], widen: usize, n: usize) -> Vec<usize> {
    let mut out: Vec<usize> = frames.iter().flat_map(|&f| f.saturating_sub(widen)..(f + widen + 1).min(n)).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// `frames 3-7, 12` (1-based frame numbers as a user counts them) for messages.
pub fn frame_list(frames: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < frames.len() {
        let mut j = i;
        while j + 1 < frames.len() && frames[j + 1] == frames[j] + 1 {
            j += 1;
        }
        parts.push(if i == j { format!("{}", frames[i] + 1) } else { format!("{}-{}", frames[i] + 1, frames[j] + 1) });
        i = j + 1;
        if parts.len() == 8 && i < frames.len() {
            parts.push(format!("... ({} frames in all)", frames.len()));
            break;
        }
    }
    parts.join(", ")
}

/// How far a low-pass filter spreads one bad sample, frames: half the cut-off's period.
pub fn filter_spread(rate_hz: f64, cutoff_hz: f64) -> usize {
    if cutoff_hz > 0.0 { (0.5 * rate_hz / cutoff_hz).ceil() as usize } else { 0 }
}

/// Flag markers that move further between two frames than a body can
/// ([`InputChecks::marker_jump_mm_at_100_hz`], scaled by the rate): the frames around each jump
/// (spread by the filter, `spread` frames) are input outliers.
pub fn marker_jumps(
    sf: &SignalFile,
    markers: &BTreeMap<String, Vec<Vec3>>,
    used: &[&str],
    rate_hz: f64,
    checks: &InputChecks,
    spread: usize,
) -> Vec<InputFlag> {
    let limit_m = checks.marker_jump_mm_at_100_hz * 1e-3 * 100.0 / rate_hz;
    let mut flags = Vec::new();
    for name in used {
        let Some(traj) = markers.get(*name) else { continue };
        let mut jumps = Vec::new();
        let mut worst = (0.0f64, 0usize);
        for f in 1..traj.len() {
            let d = (traj[f] - traj[f - 1]).norm();
            if d.is_finite() && d > limit_m {
                jumps.push(f - 1);
                jumps.push(f);
                if d > worst.0 {
                    worst = (d, f);
                }
            }
        }
        if jumps.is_empty() {
            continue;
        }
        let frames = widened(&jumps, spread, traj.len());
        let (d, f) = worst;
        flags.push(InputFlag {
            kind: InputFlagKind::MarkerJump,
            signal: format!("{}: marker {name}", sf.file),
            message: format!(
                "{}: marker {name} jumps {} mm between frames {} and {} (rows {} and {}), more than the {} \
                 mm a marker can move in one frame at {} Hz (settings.input_checks.marker_jump_mm_at_100_hz \
                 = {} at 100 Hz): frames {} are input outliers, left out of the peaks",
                sf.file,
                number(round3(d * 1e3)),
                f,
                f + 1,
                sf.line_of(f - 1),
                sf.line_of(f),
                number(round3(limit_m * 1e3)),
                number(rate_hz),
                number(checks.marker_jump_mm_at_100_hz),
                frame_list(&frames)
            ),
            frames,
        });
    }
    flags
}

/// Flag frames whose joint force or moment exceeds what a body can bear
/// ([`InputChecks::max_force_bw`], [`InputChecks::max_moment_bw_m`]). `series[f][side][joint]`
/// holds the joint force (N) and moment (N·m); `source` names where they come from (`kinetics.txt`, or
/// `inverse dynamics from force plates`), `names` each side's and joint's signal.
pub fn kinetics_outliers(
    series: &[[[Option<JointLoad>; 3]; 2]],
    body_weight_n: f64,
    checks: &InputChecks,
    source: &str,
    names: &dyn Fn(Side, JointKind, &str) -> String,
) -> Vec<InputFlag> {
    let mut flags = Vec::new();
    for side in Side::BOTH {
        for joint in JointKind::ALL {
            for (q, limit, unit) in
                [("force", checks.max_force_bw * body_weight_n, "xBW"), ("moment", checks.max_moment_bw_m * body_weight_n, "xBW·m")]
            {
                let mut frames = Vec::new();
                let mut worst = 0.0f64;
                for (f, fr) in series.iter().enumerate() {
                    if let Some(load) = fr[side.index()][joint.index()] {
                        let v = if q == "force" { load.force.norm() } else { load.moment.norm() };
                        // NaN or infinite from the file is a gap elsewhere; here only magnitudes.
                        if v > limit {
                            frames.push(f);
                            worst = worst.max(v);
                        }
                    }
                }
                if frames.is_empty() {
                    continue;
                }
                let max_allowed = if q == "force" { checks.max_force_bw } else { checks.max_moment_bw_m };
                let signal = names(side, joint, q);
                flags.push(InputFlag {
                    kind: InputFlagKind::KineticsOutlier,
                    signal: format!("{source}: {signal}"),
                    message: format!(
                        "{source}: {signal} reaches {} {unit}, beyond the {} {unit} a body can bear \
                         (settings.input_checks.max_{q}_{}): frames {} are input outliers, left out of the peaks",
                        number(round3(worst / body_weight_n)),
                        number(max_allowed),
                        if q == "force" { "bw" } else { "bw_m" },
                        frame_list(&frames)
                    ),
                    frames,
                });
            }
        }
    }
    flags
}

/// The checks on the force plates against the body weight and the feet:
/// - a plate whose force is all NaN, or all zero (a dead channel), is refused;
/// - a plate assigned to a foot that never reaches the contact threshold is refused;
/// - a contact threshold at or above the body weight is refused;
/// - a plate assigned to a foot while its centre of pressure lies under the other foot is refused;
/// - the stated body mass is compared with the plates' mean vertical force in quiet standing
///   (or over the whole trial when the subject never leaves the plates) and flagged when more
///   than [`InputChecks::body_mass_tolerance`] off.
///
/// `feet(side, t)`: the foot's centre (lab frame, m) at time `t`, when known.
pub fn plates(
    plates: &[PlateSamples],
    file: &str,
    mass_kg: f64,
    settings: &Settings,
    feet: &dyn Fn(Side, f64) -> Option<Vec3>,
    warnings: &mut Vec<String>,
) -> Result<Vec<InputFlag>> {
    use super::description::PlateFoot;
    let (gravity, threshold_n, checks) = (settings.gravity, settings.inverse_dynamics.plates.contact_threshold_n, &settings.input_checks);
    let bw = mass_kg * gravity;
    let refuse = |m: String| Err(Error::Input(InputError::file(file, m)));
    if threshold_n >= bw {
        return Err(Error::Setting(format!(
            "settings.inverse_dynamics.plates.contact_threshold_n: {} N is at or above the subject's body weight \
             ({} N for {} kg): no contact could ever be found; expected a threshold well below it (default 20 N)",
            number(threshold_n),
            number(round3(bw)),
            number(mass_kg)
        )));
    }
    for (i, p) in plates.iter().enumerate() {
        let field = format!("force_plates.plates[{i}]");
        if p.force.iter().all(|f| !f.iter().all(|x| x.is_finite())) {
            return refuse(format!(
                "{} ({field}) has no valid force sample (all NaN or empty): remove it from force_plates.plates, or check its channels",
                p.name
            ));
        }
        if p.force.iter().all(|f| f.iter().all(|x| *x == 0.0 || !x.is_finite())) {
            return refuse(format!(
                "{} ({field}) reads exactly zero throughout: a dead or unconnected \
                 plate; remove it from force_plates.plates, or check its channels",
                p.name
            ));
        }
        let loaded: Vec<usize> = (0..p.force.len()).filter(|&k| p.force[k].y > threshold_n).collect();
        let side = match p.foot {
            PlateFoot::Left => Some(Side::Left),
            PlateFoot::Right => Some(Side::Right),
            PlateFoot::Auto => None,
        };
        if loaded.is_empty() {
            let max = p.force.iter().map(|f| f.y).filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max);
            match side {
                Some(s) => {
                    return refuse(format!(
                        "{} ({field}) is assigned to the {s} foot but never reaches the contact threshold of {} N (largest vertical \
                         force {} N): the foot is not on it; check the plate's channels, force_plates.force_on and lab.up, or remove it",
                        p.name,
                        number(threshold_n),
                        number(round3(max))
                    ));
                }
                None => warnings.push(format!(
                    "{file}: {} is never loaded above the contact threshold ({} N): it is not used",
                    p.name,
                    number(threshold_n)
                )),
            }
            continue;
        }
        // The centre of pressure must lie under the assigned foot, not under the other one.
        if let Some(s) = side {
            let other = if s == Side::Left { Side::Right } else { Side::Left };
            let horiz = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
            let mut margins: Vec<f64> = loaded
                .iter()
                .filter_map(|&k| {
                    let c = p.cop[k];
                    if !c.iter().all(|x| x.is_finite()) {
                        return None;
                    }
                    let (a, b) = (feet(s, p.time[k])?, feet(other, p.time[k])?);
                    Some((horiz(c - a)).norm() - (horiz(c - b)).norm())
                })
                .collect();
            if margins.len() >= 5 {
                margins.sort_by(f64::total_cmp);
                let median = margins[margins.len() / 2];
                if median > 0.05 {
                    return refuse(format!(
                        "{} ({field}) is assigned to the {s} foot, but while loaded its centre of pressure lies {} mm nearer the \
                         {other} foot (median): the assignment contradicts the centres of pressure; set \"foot\": \"{}\" or \"auto\"",
                        p.name,
                        number(round3(median * 1e3)),
                        other.name()
                    ));
                }
            }
        }
    }
    Ok(body_mass(plates, file, mass_kg, gravity, threshold_n, checks).into_iter().collect())
}

/// The body-mass flag of [`plates`]: quiet standing is the 0.5 s window with the steadiest total
/// vertical force (varying less than 2 %, and above half the stated weight); without one, the
/// whole trial when the subject never leaves the plates; otherwise no check can be made.
fn body_mass(plates: &[PlateSamples], file: &str, mass_kg: f64, gravity: f64, threshold_n: f64, checks: &InputChecks) -> Option<InputFlag> {
    let p0 = plates.first()?;
    let n = p0.force.len();
    if plates.iter().any(|p| p.force.len() != n) || n < 10 {
        return None;
    }
    let total: Vec<f64> = (0..n).map(|k| plates.iter().map(|p| if p.force[k].y.is_finite() { p.force[k].y } else { 0.0 }).sum()).collect();
    let bw = mass_kg * gravity;
    let win = ((0.5 * p0.rate_hz).round() as usize).max(5);
    let mut best: Option<(f64, f64, usize)> = None; // (relative spread, mean, start)
    if n >= win {
        let step = (win / 5).max(1);
        let mut k = 0;
        while k + win <= n {
            let w = &total[k..k + win];
            let mean = w.iter().sum::<f64>() / win as f64;
            let (lo, hi) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
            if mean > 0.5 * bw {
                let spread = (hi - lo) / mean;
                if spread < 0.02 && best.is_none_or(|b| spread < b.0) {
                    best = Some((spread, mean, k));
                }
            }
            k += step;
        }
    }
    let (mean, how) = match best {
        Some((_, mean, k)) => {
            (mean, format!("in quiet standing ({}-{} s)", number(round3(p0.time[k])), number(round3(p0.time[k + win - 1]))))
        }
        None if total.iter().filter(|x| **x > threshold_n).count() * 100 >= 98 * n => {
            (total.iter().sum::<f64>() / n as f64, "over the whole trial".to_string())
        }
        None => return None,
    };
    let plate_mass = mean / gravity;
    let off = plate_mass / mass_kg - 1.0;
    if off.abs() <= checks.body_mass_tolerance {
        return None;
    }
    Some(InputFlag {
        kind: InputFlagKind::BodyMass,
        signal: format!("{file}: total vertical force"),
        frames: Vec::new(),
        message: format!(
            "body mass: subject.mass_kg is {} kg, but the force plates ({file}) carry {} N {how}, \
             i.e. {} kg ({:+.0} %, more than the {} % of settings.input_checks.body_mass_tolerance): \
             every ×BW value depends on the mass; check subject.mass_kg and the plates' calibration",
            number(mass_kg),
            number(round3(mean)),
            number(round3(plate_mass)),
            off * 100.0,
            number(checks.body_mass_tolerance * 100.0)
        ),
    })
}

/// Plate force samples beyond [`crate::settings::InputChecks::max_force_bw`] flag the motion
/// frames they fall in (spread by the marker filter, as the kinetics computed from them are).
pub fn plate_outliers(
    plates: &[PlateSamples],
    file: &str,
    motion_time: &[f64],
    body_weight: f64,
    checks: &InputChecks,
    spread: usize,
) -> Vec<InputFlag> {
    let limit = checks.max_force_bw * body_weight;
    let mut flags = Vec::new();
    for p in plates {
        let mut hit = Vec::new();
        let mut worst = 0.0f64;
        for (k, f) in p.force.iter().enumerate() {
            let v = f.norm();
            if v > limit {
                worst = worst.max(v);
                // The two motion frames around the sample.
                let mf = motion_time.partition_point(|x| *x < p.time[k]).min(motion_time.len().saturating_sub(1));
                hit.extend([mf.saturating_sub(1), mf]);
            }
        }
        if hit.is_empty() {
            continue;
        }
        let frames = widened(&hit, spread, motion_time.len());
        flags.push(InputFlag {
            kind: InputFlagKind::KineticsOutlier,
            signal: format!("{file}: {} force", p.name),
            message: format!(
                "{file}: {} force reaches {} xBW, beyond the {} xBW a body can bear \
                 (settings.input_checks.max_force_bw): frames {} are input outliers, left out of the peaks",
                p.name,
                number((worst / body_weight * 100.0).round() / 100.0),
                number(checks.max_force_bw),
                frame_list(&frames)
            ),
            frames,
        });
    }
    flags
}
