//! Force-plate processing: filtering, resampling to the motion frames, centre-of-pressure
//! reconstruction, contact threshold and foot-to-plate assignment (method.md §10).
//!
//! Input per plate ([`PlateRecord`]): samples at the plate rate of the force ON THE SUBJECT
//! (N), the centre of pressure (COP, m) and the free moment (N·m), in the canonical lab frame
//! (X forward, Y up, Z right). Processing, each step a setting of [`PlateSettings`]:
//!
//! 1. **Loaded samples**: raw vertical force `F_y ≥ contact_threshold_n` (default 20 N) with a
//!    finite COP. The plate surface height `h` is the mean raw COP `y` over them, and the
//!    reference point `p0` the mean raw COP (on that surface). A plate never loaded gives no
//!    force at all.
//! 2. **Moment about the lab origin** `M0 = COP × F + T` at loaded samples; at unloaded ones,
//!    where the COP is undefined, `M0 = p0 × F + T` (the small residual force acting at a fixed
//!    point), so no undefined COP ever enters the filter.
//! 3. **Low-pass** (`filter`, default 2nd order per pass at 10 Hz, zero lag) of the six
//!    channels `F` and `M0` at the plate rate ([`super::filter`]: gap-aware, short runs left
//!    unfiltered and reported).
//! 4. **Resampling** to the motion frame times by linear interpolation on time (the plate's
//!    sample `i` is at `start_time_s + i / sample_rate_hz`).
//! 5. **Threshold**: a frame whose filtered vertical force is below `contact_threshold_n`
//!    gets no force from that plate.
//! 6. **COP and free moment** on the surface plane `y = h`: `x = (M0_z + h F_x) / F_y`,
//!    `z = (h F_z − M0_x) / F_y`, free moment `T = M0 − COP × F` (vertical by construction).
//!
//! **Assignment**: each contiguous run of loaded frames of a plate goes to the foot whose
//! point (given per frame, e.g. the foot segment's mid-point) is closest to the COP in the
//! horizontal (X–Z) plane on average over the run, if that mean distance is at most
//! `max_assign_distance_m` (default 0.20 m: a child's foot mid-point stays within about a
//! half foot length of its COP). Otherwise the run is reported unassigned (plate and times
//! named) and, since it may be a foot the tracking lost, both feet's loads are unknown during
//! it. When the other foot is also within that distance and less than twice as far as the
//! nearer one, the assignment is ambiguous: the nearer still wins and a warning says so.
//!
//! **One plate per foot**: when a foot is assigned two plates at the same frame, with
//! [`DoublePlate::SumAndWarn`] (default) their loads are summed (forces added, moments about
//! the origin added, COP and free moment rebuilt from the sums on the force-weighted mean
//! surface height, which represents the summed load exactly) and a warning names the foot,
//! the plates and the times; with [`DoublePlate::Error`] processing fails with that message.
//!
//! A frame at which any plate has no data (outside its recording, or a gap) leaves both
//! feet's loads unknown ([`PlateOutput::unknown`]); inverse dynamics then gives `None` there.

use super::filter::{ZeroLagFilter, describe_unfiltered};
use super::newton_euler::Ground;
use crate::anatomy::Side;
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::kinetics::FootReaction;
use crate::settings::{DoublePlate, PlateSettings};

/// One force plate's record, canonical lab frame, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateRecord {
    /// The plate's name as the lab gave it (used in messages).
    pub name: String,
    /// Sampling rate, Hz.
    pub sample_rate_hz: f64,
    /// Time of the first sample, s, on the motion frames' clock.
    pub start_time_s: f64,
    /// Force the plate applies to the subject, N, per sample.
    pub force: Vec<Vec3>,
    /// Centre of pressure, m, per sample (may be non-finite when unloaded).
    pub cop: Vec<Vec3>,
    /// Free moment, N·m, per sample (a vector, usually vertical).
    pub free_moment: Vec<Vec3>,
    /// The foot the description says stands on this plate; `None` = assign from the foot
    /// positions. A forced plate skips the distance rule (the user said so).
    pub foot: Option<Side>,
}

/// Ground reactions per motion frame and foot.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PlateOutput {
    /// `frames[f][side]` (0 left, 1 right): the reaction on that foot, `None` = no force.
    pub frames: Vec<[Option<FootReaction>; 2]>,
    /// `unknown[f][side]`: the foot's load is not known at that frame (plate data missing, or
    /// a loaded plate that could not be assigned); `frames` holds `None` there.
    pub unknown: Vec<[bool; 2]>,
    /// Everything the user should know: unassigned plates, doubled plates, filter gaps,
    /// frames outside a plate's recording. Each names the plate, side and time.
    pub warnings: Vec<String>,
}

impl PlateOutput {
    /// The per-frame ground state for [`super::newton_euler::inverse_dynamics`].
    pub fn ground(&self) -> Vec<[Ground; 2]> {
        self.frames
            .iter()
            .zip(&self.unknown)
            .map(|(r, u)| {
                let g = |s: usize| match (u[s], r[s]) {
                    (true, _) => Ground::Unknown,
                    (false, Some(x)) => Ground::Contact(x),
                    (false, None) => Ground::Free,
                };
                [g(0), g(1)]
            })
            .collect()
    }
}

/// A plate's state at one motion frame.
#[derive(Clone, Copy, Debug)]
enum PlateFrame {
    Missing,
    Unloaded,
    /// Force, moment about the lab origin, surface height.
    Loaded {
        force: Vec3,
        m0: Vec3,
        height: f64,
    },
}

/// A plate's load assigned to a foot at a frame: (plate index, force, moment about the lab
/// origin, surface height).
type Assigned = (usize, Vec3, Vec3, f64);

/// COP on the plane `y = height` and free moment of a load (`force`, moment `m0` about the lab
/// origin); `force.y` must be non-zero.
fn reaction_on_plane(force: &Vec3, m0: &Vec3, height: f64) -> FootReaction {
    let cop = Vec3::new((m0.z + height * force.x) / force.y, height, (height * force.z - m0.x) / force.y);
    FootReaction { force: *force, cop, free_moment: m0 - cop.cross(force) }
}

fn fmt_span(times: &[f64], a: usize, b: usize) -> String {
    format!("{:.3} s to {:.3} s", times[a], times[b])
}

/// Filter and resample one plate to the frame times.
fn process_plate(p: &PlateRecord, times: &[f64], s: &PlateSettings, warnings: &mut Vec<String>) -> Result<Vec<PlateFrame>> {
    let n = p.force.len();
    if p.cop.len() != n || p.free_moment.len() != n {
        return Err(Error::Data(format!(
            "force plate {}: {} force, {} COP and {} free-moment samples differ",
            p.name,
            n,
            p.cop.len(),
            p.free_moment.len()
        )));
    }
    if !(p.sample_rate_hz.is_finite() && p.sample_rate_hz > 0.0 && p.start_time_s.is_finite()) {
        return Err(Error::Data(format!(
            "force plate {}: sampling rate {} Hz / start time {} s invalid",
            p.name, p.sample_rate_hz, p.start_time_s
        )));
    }
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let loaded = |i: usize| finite(&p.force[i]) && p.force[i].y >= s.contact_threshold_n && finite(&p.cop[i]);
    let (mut sum, mut count) = (Vec3::zeros(), 0usize);
    for i in (0..n).filter(|&i| loaded(i)) {
        sum += p.cop[i];
        count += 1;
    }
    let span_end = p.start_time_s + (n.max(1) - 1) as f64 / p.sample_rate_hz;
    let mut out = vec![PlateFrame::Unloaded; times.len()];
    let mut outside = Vec::new();
    for (f, &t) in times.iter().enumerate() {
        if n == 0 || t < p.start_time_s - 1e-9 || t > span_end + 1e-9 {
            out[f] = PlateFrame::Missing;
            outside.push(f);
        }
    }
    if let (Some(&a), Some(&b)) = (outside.first(), outside.last()) {
        warnings.push(format!(
            "force plate {}: recorded from {:.3} s to {:.3} s; {} motion frames \
             between {} lie outside it, and both feet's loads there are unknown",
            p.name,
            p.start_time_s,
            span_end,
            outside.len(),
            fmt_span(times, a, b)
        ));
    }
    if count == 0 {
        // Never loaded: gives no force anywhere (frames outside its record stay unknown).
        return Ok(out);
    }
    let p0 = sum / count as f64;
    let height = p0.y;
    // Six raw channels: force, then the moment about the lab origin.
    let mut ch: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    for i in 0..n {
        let (fv, t) = (p.force[i], p.free_moment[i]);
        let m0 = if loaded(i) { p.cop[i].cross(&fv) + t } else { p0.cross(&fv) + t };
        let ok = finite(&fv) && finite(&t);
        for k in 0..3 {
            ch[k].push(if ok { fv[k] } else { f64::NAN });
            ch[3 + k].push(if ok { m0[k] } else { f64::NAN });
        }
    }
    let filter =
        ZeroLagFilter::for_setting(s.filter, p.sample_rate_hz, "settings.inverse_dynamics.plates.filter", &p.name, "force_plates.rate_hz")?;
    let names = ["Fx", "Fy", "Fz", "M0x", "M0y", "M0z"];
    let mut filt: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::new());
    for k in 0..6 {
        let r = filter.filter(&ch[k]);
        warnings.extend(describe_unfiltered(
            &format!("force plate {} {}", p.name, names[k]),
            &r.unfiltered_runs,
            p.start_time_s,
            p.sample_rate_hz,
        ));
        filt[k] = r.values;
    }
    for (f, &t) in times.iter().enumerate() {
        if matches!(out[f], PlateFrame::Missing) {
            continue;
        }
        let u = ((t - p.start_time_s) * p.sample_rate_hz).clamp(0.0, (n - 1) as f64);
        let i = (u.floor() as usize).min(n - 1);
        let w = u - i as f64;
        let j = (i + 1).min(n - 1);
        let v: [f64; 6] = std::array::from_fn(|k| filt[k][i] * (1.0 - w) + filt[k][j] * w);
        // A sample's weight may be 0 yet NaN; NaN × 0 is NaN, so a gap neighbour is missing.
        if v.iter().any(|x| !x.is_finite()) {
            out[f] = PlateFrame::Missing;
            continue;
        }
        let force = Vec3::new(v[0], v[1], v[2]);
        out[f] = if force.y >= s.contact_threshold_n {
            PlateFrame::Loaded { force, m0: Vec3::new(v[3], v[4], v[5]), height }
        } else {
            PlateFrame::Unloaded
        };
    }
    let missing: Vec<usize> = (0..times.len()).filter(|&f| matches!(out[f], PlateFrame::Missing) && !outside.contains(&f)).collect();
    if let (Some(&a), Some(&b)) = (missing.first(), missing.last()) {
        warnings.push(format!(
            "force plate {}: {} motion frames between {} fall in gaps of its data, and both feet's loads there are unknown",
            p.name,
            missing.len(),
            fmt_span(times, a, b)
        ));
    }
    Ok(out)
}

/// Ground reactions on each foot at each motion frame from force plates; see the module docs.
///
/// `frame_times_s`: motion frame times, s (same clock as the plates' start times).
/// `foot_points[f][side]`: a point on each foot at each frame (lab frame, m), `None` when
/// unknown; used only to assign plates to feet.
pub fn process_plates(
    plates: &[PlateRecord],
    frame_times_s: &[f64],
    foot_points: &[[Option<Vec3>; 2]],
    settings: &PlateSettings,
) -> Result<PlateOutput> {
    let nf = frame_times_s.len();
    if foot_points.len() != nf {
        return Err(Error::Data(format!("force plates: {} frame times but {} frames of foot points", nf, foot_points.len())));
    }
    let mut warnings = Vec::new();
    let mut unknown = vec![[false; 2]; nf];
    // Per frame and side: the loads assigned.
    let mut assigned: Vec<[Vec<Assigned>; 2]> = vec![[Vec::new(), Vec::new()]; nf];
    let horizontal = |a: &Vec3, b: &Vec3| ((a.x - b.x).powi(2) + (a.z - b.z).powi(2)).sqrt();
    for (pi, plate) in plates.iter().enumerate() {
        let states = process_plate(plate, frame_times_s, settings, &mut warnings)?;
        let mut f = 0;
        while f < nf {
            match states[f] {
                PlateFrame::Missing => {
                    unknown[f] = [true; 2];
                    f += 1;
                    continue;
                }
                PlateFrame::Unloaded => {
                    f += 1;
                    continue;
                }
                PlateFrame::Loaded { .. } => {}
            }
            let start = f;
            while f < nf && matches!(states[f], PlateFrame::Loaded { .. }) {
                f += 1;
            }
            let end = f; // exclusive
            let mut mean = [f64::INFINITY; 2];
            for side in 0..2 {
                let (mut sum, mut cnt) = (0.0, 0usize);
                for k in start..end {
                    if let (PlateFrame::Loaded { force, m0, height }, Some(pt)) = (states[k], foot_points[k][side]) {
                        sum += horizontal(&reaction_on_plane(&force, &m0, height).cop, &pt);
                        cnt += 1;
                    }
                }
                if cnt > 0 {
                    mean[side] = sum / cnt as f64;
                }
            }
            let span = fmt_span(frame_times_s, start, end - 1);
            let dist = |d: f64| if d.is_finite() { format!("{d:.3} m") } else { "unknown".into() };
            if let Some(forced) = plate.foot {
                for k in start..end {
                    if let PlateFrame::Loaded { force, m0, height } = states[k] {
                        assigned[k][forced.index()].push((pi, force, m0, height));
                    }
                }
                continue;
            }
            let side = if mean[0] <= mean[1] { 0 } else { 1 };
            // `mean` is +inf (never NaN) for a foot with no point, so `>` also catches that.
            if mean[side] > settings.max_assign_distance_m {
                warnings.push(format!(
                    "force plate {} loaded from {span}: no foot within {} m of its centre of pressure (mean \
                     distance left {}, right {}); the load is not assigned and both feet's loads are unknown there",
                    plate.name,
                    settings.max_assign_distance_m,
                    dist(mean[0]),
                    dist(mean[1])
                ));
                for u in &mut unknown[start..end] {
                    *u = [true; 2];
                }
                continue;
            }
            if mean[1 - side] <= settings.max_assign_distance_m && mean[1 - side] < 2.0 * mean[side] {
                warnings.push(format!(
                    "force plate {} loaded from {span}: both feet are within {} m of its centre \
                     of pressure (mean left {}, right {}); assigned to the nearer, {} foot",
                    plate.name,
                    settings.max_assign_distance_m,
                    dist(mean[0]),
                    dist(mean[1]),
                    Side::BOTH[side]
                ));
            }
            for k in start..end {
                if let PlateFrame::Loaded { force, m0, height } = states[k] {
                    assigned[k][side].push((pi, force, m0, height));
                }
            }
        }
    }
    let mut frames = vec![[None; 2]; nf];
    for side in 0..2 {
        let mut f = 0;
        while f < nf {
            let list = &assigned[f][side];
            if list.len() <= 1 {
                if let (Some(&(_, force, m0, h)), false) = (list.first(), unknown[f][side]) {
                    frames[f][side] = Some(reaction_on_plane(&force, &m0, h));
                }
                f += 1;
                continue;
            }
            // A run of frames with the same set of plates under this foot.
            let set: Vec<usize> = list.iter().map(|x| x.0).collect();
            let start = f;
            while f < nf && assigned[f][side].iter().map(|x| x.0).collect::<Vec<_>>() == set {
                let l = &assigned[f][side];
                let force: Vec3 = l.iter().map(|x| x.1).sum();
                let m0: Vec3 = l.iter().map(|x| x.2).sum();
                let h = l.iter().map(|x| x.1.y * x.3).sum::<f64>() / force.y;
                if !unknown[f][side] {
                    frames[f][side] = Some(reaction_on_plane(&force, &m0, h));
                }
                f += 1;
            }
            let names: Vec<&str> = set.iter().map(|&i| plates[i].name.as_str()).collect();
            let msg = format!(
                "the {} foot bears on force plates {} at the same time from {} ({} frames)",
                Side::BOTH[side],
                names.join(" and "),
                fmt_span(frame_times_s, start, f - 1),
                f - start
            );
            match settings.double_plate {
                DoublePlate::SumAndWarn => warnings.push(format!("{msg}: their loads were summed")),
                DoublePlate::Error => return Err(Error::Data(format!("{msg}; a foot must bear on one plate at a time"))),
            }
        }
    }
    Ok(PlateOutput { frames, unknown, warnings })
}
