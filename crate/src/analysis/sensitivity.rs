//! The study's sensitivity analyses (method.md §11).
//!
//! - **GRF**: each ground-reaction component (lab forward, vertical and medio-lateral, in turn)
//!   scaled by 1 ± `fraction` (default 5 %) on every plate, inverse dynamics and the model rerun;
//!   per side and knee contact-force component, the change in the repetitions' mean peak (and a
//!   paired t test over repetitions) and in the mean normalised profile (Tables 3.4, 3.5).
//! - **Muscle attachment sites (MAS)**: the 7 shared distal attachment sites of the knee-crossing
//!   components (the database's `distal_site`s) moved ±`delta_m` (default 1 cm) along each
//!   anatomical axis of their segment (anterior/posterior, proximal/distal, medial/lateral), one
//!   leg at a time, each on the first `trials` complete repetitions (default 5): 7 × 6 × 2 × 5 =
//!   420 simulations. Each simulation optimises one leg over one repetition (activation bounds
//!   from `[0, 1]` at its first frame; the baseline is run the same way). Outcomes per
//!   repetition: peak knee contact force components, peak force of every knee-crossing component
//!   and its knee flexion moment arm at the repetition's peak knee flexion; a Kruskal–Wallis test
//!   of the 5 deviated values against the 5 baseline ones (Tables 4.1–4.3), values equal to
//!   6 decimals counting as ties ([`MAS_RANK_RESOLUTION`]).

use super::repetitions::Repetition;
use super::stats;
use super::whatif;
use crate::anatomy::{SegmentKind, Side};
use crate::error::{Error, Result};
use crate::input::Trial;
use crate::model::database::Database;
use crate::pipeline::{self, LegStatus, Prepared};
use crate::settings::Range;
use serde::{Deserialize, Serialize};

/// [`grf`]'s `fraction` range: 0 (no deviation, every change 0: a check) to 0.5 (±50 %; at 1
/// a component vanishes, beyond it reverses). The study's is 0.05.
pub const GRF_FRACTION: Range = Range::closed(0.0, 0.5, "");
/// The attachment displacement's range, mm ([`mas`]'s `delta_m` in mm): 0 to 50 mm (the width
/// of a tendon's insertion area is about a centimetre or two). The study's is 10 mm.
pub const MAS_DELTA_MM: Range = Range::closed(0.0, 50.0, "mm");
/// [`mas`]'s `trials` range: 2 (a test needs two values a group) to 100 repetitions (8400
/// simulations with the default database). The study's is 5.
pub const MAS_TRIALS: (usize, usize) = (2, 100);

/// Check a GRF deviation (`name` names it in the message: the CLI's `--fraction`).
pub fn check_grf_fraction(name: &str, fraction: f64) -> Result<()> {
    GRF_FRACTION.check(name, fraction).map_err(Error::Setting)
}

/// Check an attachment displacement in mm (`name` names it in the message: `--delta-mm`).
pub fn check_mas_delta_mm(name: &str, delta_mm: f64) -> Result<()> {
    MAS_DELTA_MM.check(name, delta_mm).map_err(Error::Setting)
}

/// Check the number of repetitions simulated per deviation (`name` names it: `--trials`).
pub fn check_mas_trials(name: &str, trials: usize) -> Result<()> {
    crate::settings::check_count(name, trials, MAS_TRIALS.0, MAS_TRIALS.1).map_err(Error::Setting)
}

/// The knee contact-force components the studies report.
pub const JCF_COMPONENTS: [&str; 4] = ["knee_jcf_dp", "knee_jcf_ap", "knee_jcf_ml", "knee_jcf_total"];

fn jcf(l: &pipeline::LegFrame, c: usize) -> f64 {
    if !matches!(l.status, LegStatus::Exact | LegStatus::RelaxedBounds) {
        return f64::NAN;
    }
    let k = &l.knee_jcf();
    [k.dp, k.ap, k.ml, k.total()][c]
}

/// One row of a sensitivity table: a deviation, a side and an outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Change {
    /// The deviation (`vertical GRF +5%`, `quadriceps tendon anterior +10 mm`).
    pub deviation: String,
    /// Side.
    pub side: Side,
    /// Outcome (`knee_jcf_dp peak`, `vastus lateralis knee moment arm` ...).
    pub outcome: String,
    /// Unit of the values.
    pub unit: String,
    /// Baseline mean over repetitions.
    pub baseline: f64,
    /// Deviated mean over repetitions.
    pub deviated: f64,
    /// Mean change, deviated - baseline.
    pub change: f64,
    /// SD of the per-repetition changes.
    pub change_sd: f64,
    /// Change in % of |baseline|.
    pub change_pct: f64,
    /// p value (paired t over repetitions for GRF; Kruskal–Wallis for MAS).
    pub p: f64,
}

fn change_row(deviation: &str, side: Side, outcome: &str, unit: &str, base: &[f64], dev: &[f64], p: f64) -> Change {
    let (b, _) = stats::mean_sd(base);
    let (d, _) = stats::mean_sd(dev);
    let diffs: Vec<f64> = base.iter().zip(dev).map(|(x, y)| y - x).collect();
    let (c, csd) = stats::mean_sd(&diffs);
    Change {
        deviation: deviation.into(),
        side,
        outcome: outcome.into(),
        unit: unit.into(),
        baseline: b,
        deviated: d,
        change: c,
        change_sd: csd,
        change_pct: 100.0 * c / b.abs(),
        p,
    }
}

/// Rows as text records: the header `deviation, side, outcome, unit, baseline, deviated,
/// change, change_sd, change_pct, p`, then one record per row (values to 6 decimals, the change
/// in % to 3, p to 5 significant digits; empty when undefined; no minus sign on a value that
/// rounds to zero). The page shows these strings;
/// [`changes_csv`] writes them.
pub fn changes_records(rows: &[Change]) -> Vec<Vec<String>> {
    let header = ["deviation", "side", "outcome", "unit", "baseline", "deviated", "change", "change_sd", "change_pct", "p"];
    let mut out = vec![header.iter().map(|h| h.to_string()).collect()];
    let f = crate::io::fixed;
    for r in rows {
        out.push(vec![
            r.deviation.clone(),
            r.side.name().into(),
            r.outcome.clone(),
            r.unit.clone(),
            f(r.baseline, 6),
            f(r.deviated, 6),
            f(r.change, 6),
            f(r.change_sd, 6),
            f(r.change_pct, 3),
            if r.p.is_finite() { format!("{:.4e}", r.p) } else { String::new() },
        ]);
    }
    out
}

/// Rows as CSV ([`changes_records`]): `grf_sensitivity.csv`, `mas_sensitivity.csv`.
pub fn changes_csv(rows: &[Change]) -> String {
    super::records_csv(&changes_records(rows))
}

/// Per-repetition peaks of a knee contact-force component for one side (the repetitions given).
fn rep_peaks(r: &pipeline::Results, reps: &[Repetition], side: Side, c: usize) -> Vec<f64> {
    reps.iter()
        .map(|rep| super::peak(&r.frames[rep.start..=rep.end].iter().map(|p| jcf(&p[side.index()], c)).collect::<Vec<_>>()))
        .collect()
}

/// The GRF sensitivity study. `trial` must give force plates; `fraction` within
/// [`GRF_FRACTION`].
pub fn grf(trial: &Trial, db: &Database, reps: &[Repetition], fraction: f64) -> Result<Vec<Change>> {
    check_grf_fraction("GRF sensitivity fraction", fraction)?;
    if trial.plates.is_none() {
        return Err(Error::Data(
            "GRF sensitivity needs force plates (a description with \"force_plates\"); this one gives joint kinetics".into(),
        ));
    }
    let reps: Vec<Repetition> = reps.iter().copied().filter(|r| r.complete).collect();
    if reps.len() < 2 {
        return Err(Error::Data(format!("GRF sensitivity needs at least 2 complete repetitions; found {}", reps.len())));
    }
    let base = pipeline::run(trial, db, Default::default())?;
    let points = 101;
    // Lab axis names for the canonical components (forward, up, right).
    let lab = |c: usize| {
        let row = trial.lab_to_canonical.row(c);
        let (i, v) = row.iter().enumerate().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())).expect("3 columns");
        format!("{}{}", if *v < 0.0 { "-" } else { "" }, ["X", "Y", "Z"][i])
    };
    let names = ["anterior-posterior", "vertical", "medio-lateral"];
    let mut rows = Vec::new();
    for comp in 0..3 {
        for sign in [1.0, -1.0] {
            let mut t = trial.clone();
            for p in t.plates.as_mut().expect("checked") {
                for f in &mut p.force {
                    f[comp] *= 1.0 + sign * fraction;
                }
            }
            let dev = pipeline::run(&t, db, Default::default())?;
            let label = format!("{} GRF (lab {}) {}{:.0}%", names[comp], lab(comp), if sign > 0.0 { "+" } else { "-" }, 100.0 * fraction);
            for side in Side::BOTH {
                for (c, name) in JCF_COMPONENTS.iter().enumerate() {
                    let (b, d) = (rep_peaks(&base, &reps, side, c), rep_peaks(&dev, &reps, side, c));
                    let p = stats::paired_t(&d, &b).map_or(f64::NAN, |t| t.p);
                    rows.push(change_row(&label, side, &format!("{name} peak"), "xBW", &b, &d, p));
                    // Mean profile: mean over the normalised cycle of |deviated - baseline|.
                    let profile = |r: &pipeline::Results| {
                        let s: Vec<f64> = r.frames.iter().map(|p| jcf(&p[side.index()], c)).collect();
                        let curves: Vec<Vec<f64>> = reps.iter().filter_map(|rep| super::repetitions::normalise(&s, rep, points)).collect();
                        super::repetitions::mean_sd_curves(&curves).0
                    };
                    let (pb, pd) = (profile(&base), profile(&dev));
                    let diff: Vec<f64> = pb.iter().zip(&pd).map(|(x, y)| (y - x).abs()).collect();
                    let mad = stats::mean_sd(&diff).0;
                    let peak_b = super::peak(&pb).abs();
                    rows.push(Change {
                        deviation: label.clone(),
                        side,
                        outcome: format!("{name} mean profile"),
                        unit: "xBW".into(),
                        baseline: peak_b,
                        deviated: f64::NAN,
                        change: mad,
                        change_sd: f64::NAN,
                        change_pct: 100.0 * mad / peak_b,
                        p: f64::NAN,
                    });
                }
            }
        }
    }
    Ok(rows)
}

/// An attachment site: a name shared by muscles' `distal_site` and the segment of their
/// insertion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Site {
    /// Site name.
    pub name: String,
    /// Segment of the insertion.
    pub segment: SegmentKind,
    /// Database muscle indices.
    pub muscles: Vec<usize>,
}

/// The database's shared distal attachment sites, in database order.
pub fn sites(db: &Database) -> Vec<Site> {
    let mut out: Vec<Site> = Vec::new();
    for (i, m) in db.muscles.iter().enumerate() {
        if let Some(name) = &m.distal_site {
            let segment = m.path.last().expect("validated").segment;
            match out.iter_mut().find(|s| &s.name == name) {
                Some(s) => s.muscles.push(i),
                None => out.push(Site { name: name.clone(), segment, muscles: vec![i] }),
            }
        }
    }
    out
}

/// One MAS simulation: a site moved along one anatomical direction on one leg, one repetition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MasTask {
    /// Site index into [`sites`].
    pub site: usize,
    /// Anatomical axis: 0 anterior-posterior, 1 proximal-distal, 2 medial-lateral.
    pub axis: usize,
    /// +1 (anterior, proximal, medial) or -1.
    pub sign: f64,
    /// Leg.
    pub side: Side,
    /// Repetition index into the complete repetitions used.
    pub repetition: usize,
}

impl MasTask {
    /// The direction in words.
    pub fn direction(&self) -> &'static str {
        match (self.axis, self.sign > 0.0) {
            (0, true) => "anterior",
            (0, false) => "posterior",
            (1, true) => "proximal",
            (1, false) => "distal",
            (2, true) => "medial",
            _ => "lateral",
        }
    }
}

/// The outcomes of one leg over one repetition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MasOutcome {
    /// Peak knee contact force components (DP, AP, ML, total), ×BW.
    pub jcf_peaks: [f64; 4],
    /// Peak force of each knee-crossing component (the sites' muscles, site order), N.
    pub force_peaks: Vec<f64>,
    /// Knee flexion moment arm of each at the repetition's peak knee flexion, m.
    pub moment_arms: Vec<f64>,
    /// Frames not balanced by the muscles alone.
    pub flagged_frames: usize,
}

/// The MAS plan: every task, sites × 6 directions × 2 legs × `trials` repetitions.
pub fn mas_plan(db: &Database, trials: usize) -> Vec<MasTask> {
    let mut tasks = Vec::new();
    for side in Side::BOTH {
        for site in 0..sites(db).len() {
            for axis in 0..3 {
                for sign in [1.0, -1.0] {
                    for repetition in 0..trials {
                        tasks.push(MasTask { site, axis, sign, side, repetition });
                    }
                }
            }
        }
    }
    tasks
}

/// The knee-crossing components of the sites, in site order.
fn site_muscles(db: &Database) -> Vec<usize> {
    sites(db).into_iter().flat_map(|s| s.muscles).collect()
}

/// Simulate one leg over one repetition with the leg as given.
fn outcome(p: &Prepared, db: &Database, leg: &crate::model::scaling::ScaledLeg, rep: &Repetition) -> MasOutcome {
    let run = pipeline::simulate_leg(p, leg, rep.start..rep.end + 1, db, true);
    let n = leg.muscles.len();
    let mut jcf_peaks = [f64::NAN; 4];
    for (c, v) in jcf_peaks.iter_mut().enumerate() {
        *v = super::peak(&run.frames.iter().map(|l| jcf(l, c)).collect::<Vec<_>>());
    }
    let idx = site_muscles(db);
    let k_peak = rep.peak - rep.start;
    MasOutcome {
        force_peaks: idx.iter().map(|&i| (0..run.frames.len()).map(|k| run.forces_n[k * n + i]).fold(f64::NAN, f64::max)).collect(),
        moment_arms: idx.iter().map(|&i| run.knee_moment_arms_m[k_peak * n + i]).collect(),
        jcf_peaks,
        flagged_frames: run.frames.iter().filter(|l| l.status != LegStatus::Exact).count(),
    }
}

/// The baseline outcomes: per side, per repetition.
pub fn mas_baseline(p: &Prepared, db: &Database, reps: &[Repetition]) -> [Vec<MasOutcome>; 2] {
    Side::BOTH.map(|side| reps.iter().map(|r| outcome(p, db, &p.model.legs[side.index()], r)).collect())
}

/// Run one MAS task.
pub fn mas_run(p: &Prepared, db: &Database, reps: &[Repetition], task: &MasTask, delta_m: f64) -> Result<MasOutcome> {
    let site = &sites(db)[task.site];
    let mut leg = p.model.legs[task.side.index()].clone();
    let mut apm = [0.0; 3];
    apm[task.axis] = task.sign * delta_m;
    let d = whatif::anatomical(task.side, apm);
    for &i in &site.muscles {
        whatif::move_points(&mut leg, i, site.segment, &d)?;
    }
    let rep = reps.get(task.repetition).ok_or_else(|| Error::Data(format!("MAS: repetition {} not found", task.repetition + 1)))?;
    Ok(outcome(p, db, &leg, rep))
}

/// The six MAS directions, in the plan's order (axis-major, positive first).
pub const MAS_DIRECTIONS: [&str; 6] = ["anterior", "posterior", "proximal", "distal", "medial", "lateral"];

/// A MAS deviation's label: `quadriceps tendon anterior 10 mm` (site, direction, displacement in
/// whole mm).
pub fn mas_deviation_label(site: &str, direction: &str, delta_m: f64) -> String {
    format!("{site} {direction} {:.0} mm", delta_m * 1000.0)
}

/// The site and direction of a [`mas_deviation_label`] (`None` for any other text).
pub fn parse_mas_deviation(label: &str) -> Option<(&str, &str)> {
    let rest = label.strip_suffix(" mm")?;
    let (rest, mm) = rest.rsplit_once(' ')?;
    mm.parse::<f64>().ok()?;
    let (site, direction) = rest.rsplit_once(' ')?;
    (MAS_DIRECTIONS.contains(&direction) && !site.is_empty()).then_some((site, direction))
}

/// The resolution at which MAS outcomes are ranked for the Kruskal–Wallis test, in the
/// outcome's unit (×BW, N, mm): the CSV's 6 decimals. A deviation often leaves a repetition's
/// outcome unchanged but for the solver's round-off (1e-12 and below); ranked as they are, such
/// values would order at random (differently natively and in the browser, whose maths library
/// rounds differently in the last bit); at this resolution they are ties, as the table shows them.
pub const MAS_RANK_RESOLUTION: f64 = 1e-6;

/// A value as the Kruskal–Wallis test ranks it: in units of [`MAS_RANK_RESOLUTION`], rounded.
fn mas_rank_value(v: f64) -> f64 {
    (v / MAS_RANK_RESOLUTION).round()
}

/// Summarise MAS outcomes against the baseline: one row per deviation (site, direction, side)
/// and outcome, with the Kruskal–Wallis p value of deviated against baseline values (ranked at
/// [`MAS_RANK_RESOLUTION`]; the means and changes are of the values themselves).
pub fn mas_summary(
    db: &Database,
    tasks: &[MasTask],
    outcomes: &[MasOutcome],
    baseline: &[Vec<MasOutcome>; 2],
    delta_m: f64,
) -> Vec<Change> {
    let site_list = sites(db);
    let idx = site_muscles(db);
    let mut rows = Vec::new();
    let mut keys: Vec<(Side, usize, usize, i32)> = tasks.iter().map(|t| (t.side, t.site, t.axis, t.sign as i32)).collect();
    keys.dedup();
    for (side, site, axis, sign) in keys {
        let sel: Vec<(&MasTask, &MasOutcome)> = tasks
            .iter()
            .zip(outcomes)
            .filter(|(t, _)| t.side == side && t.site == site && t.axis == axis && t.sign as i32 == sign)
            .collect();
        let base: Vec<&MasOutcome> = sel.iter().map(|(t, _)| &baseline[side.index()][t.repetition]).collect();
        let label = mas_deviation_label(&site_list[site].name, sel[0].0.direction(), delta_m);
        let mut push = |outcome: String, unit: &str, b: Vec<f64>, d: Vec<f64>| {
            let (rb, rd) =
                (b.iter().map(|&v| mas_rank_value(v)).collect::<Vec<_>>(), d.iter().map(|&v| mas_rank_value(v)).collect::<Vec<_>>());
            let p = stats::kruskal_wallis(&[&rb, &rd]).map_or(f64::NAN, |k| k.p);
            rows.push(change_row(&label, side, &outcome, unit, &b, &d, p));
        };
        for (c, name) in JCF_COMPONENTS.iter().enumerate() {
            push(
                format!("{name} peak"),
                "xBW",
                base.iter().map(|o| o.jcf_peaks[c]).collect(),
                sel.iter().map(|(_, o)| o.jcf_peaks[c]).collect(),
            );
        }
        for (k, &i) in idx.iter().enumerate() {
            let name = &db.muscles[i].name;
            push(
                format!("{name} peak force"),
                "N",
                base.iter().map(|o| o.force_peaks[k]).collect(),
                sel.iter().map(|(_, o)| o.force_peaks[k]).collect(),
            );
            push(
                format!("{name} knee moment arm"),
                "mm",
                base.iter().map(|o| o.moment_arms[k] * 1000.0).collect(),
                sel.iter().map(|(_, o)| o.moment_arms[k] * 1000.0).collect(),
            );
        }
    }
    rows
}

/// The whole MAS study on a prepared trial: plan, baseline, every simulation, summary.
/// `trials` within [`MAS_TRIALS`], `delta_m` (m) within [`MAS_DELTA_MM`].
/// `progress(done, total)` returns false to cancel.
pub fn mas(
    p: &Prepared,
    db: &Database,
    reps: &[Repetition],
    trials: usize,
    delta_m: f64,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<(Vec<MasTask>, Vec<Change>)> {
    check_mas_trials("MAS sensitivity trials", trials)?;
    check_mas_delta_mm("MAS sensitivity displacement", delta_m * 1000.0)?;
    let complete: Vec<Repetition> = reps.iter().copied().filter(|r| r.complete).take(trials).collect();
    if complete.len() < 2 {
        return Err(Error::Data(format!("MAS sensitivity needs at least 2 complete repetitions; found {}", complete.len())));
    }
    let tasks = mas_plan(db, complete.len());
    let baseline = mas_baseline(p, db, &complete);
    let mut outcomes = Vec::with_capacity(tasks.len());
    for (k, t) in tasks.iter().enumerate() {
        outcomes.push(mas_run(p, db, &complete, t, delta_m)?);
        if !progress(k + 1, tasks.len()) {
            return Err(Error::Cancelled(format!("cancelled after {} of {} simulations", k + 1, tasks.len())));
        }
    }
    let rows = mas_summary(db, &tasks, &outcomes, &baseline, delta_m);
    Ok((tasks, rows))
}
