//! The study's analyses (method.md §11) on the results of a run: repetitions and their
//! normalised mean and SD curves, Table 3.2, and (in submodules) statistics, sEMG agreement and
//! the sensitivity studies.

pub mod curves;
pub mod emg;
pub mod gait;
pub mod peaks;
pub mod repetitions;
pub mod sensitivity;
pub mod stats;
pub mod validation;
pub mod whatif;

use crate::anatomy::Side;
use crate::pipeline::{LegFrame, LegStatus, Results};
use crate::settings::RepetitionSettings;
use repetitions::Repetition;
use serde::{Deserialize, Serialize};

/// A per-frame quantity of one leg that the analyses summarise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// External knee flexion moment, ×BW·mm.
    KneeFlexionMoment,
    /// External knee adduction moment, ×BW·mm.
    KneeAdductionMoment,
    /// External knee internal-rotation moment, ×BW·mm.
    KneeRotationMoment,
    /// Knee contact force, distal-proximal (compression -), ×BW.
    KneeDp,
    /// Knee contact force, anterior-posterior (anterior +), ×BW.
    KneeAp,
    /// Knee contact force, medial-lateral (medial +), ×BW.
    KneeMl,
    /// Knee contact force magnitude, ×BW.
    KneeTotal,
    /// Knee flexion angle, deg.
    KneeFlexion,
    /// Hip contact force magnitude, ×BW.
    HipTotal,
    /// Ankle contact force magnitude, ×BW.
    AnkleTotal,
}

impl Quantity {
    /// Those of Table 3.2, in its order.
    pub const TABLE: [Quantity; 7] = [
        Quantity::KneeFlexionMoment,
        Quantity::KneeAdductionMoment,
        Quantity::KneeRotationMoment,
        Quantity::KneeDp,
        Quantity::KneeAp,
        Quantity::KneeMl,
        Quantity::KneeTotal,
    ];
    /// Every quantity with a normalised curve.
    pub const CURVES: [Quantity; 8] = [
        Quantity::KneeFlexion,
        Quantity::KneeFlexionMoment,
        Quantity::KneeAdductionMoment,
        Quantity::KneeRotationMoment,
        Quantity::KneeDp,
        Quantity::KneeAp,
        Quantity::KneeMl,
        Quantity::KneeTotal,
    ];
    /// Column-friendly name.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::KneeFlexionMoment => "knee_flexion_moment",
            Quantity::KneeAdductionMoment => "knee_adduction_moment",
            Quantity::KneeRotationMoment => "knee_rotation_moment",
            Quantity::KneeDp => "knee_jcf_dp",
            Quantity::KneeAp => "knee_jcf_ap",
            Quantity::KneeMl => "knee_jcf_ml",
            Quantity::KneeTotal => "knee_jcf_total",
            Quantity::KneeFlexion => "knee_flexion",
            Quantity::HipTotal => "hip_jcf_total",
            Quantity::AnkleTotal => "ankle_jcf_total",
        }
    }
    /// Unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::KneeFlexionMoment | Quantity::KneeAdductionMoment | Quantity::KneeRotationMoment => "xBW-mm",
            Quantity::KneeFlexion => "deg",
            _ => "xBW",
        }
    }
    /// Its value in one leg-frame (NaN unless the frame was balanced by the muscles, for the
    /// contact forces).
    pub fn of(self, l: &LegFrame) -> f64 {
        let balanced = matches!(l.status, LegStatus::Exact | LegStatus::RelaxedBounds);
        let jcf = |v: f64| if balanced { v } else { f64::NAN };
        match self {
            Quantity::KneeFlexionMoment => l.knee_flexion_moment_bw_mm,
            Quantity::KneeAdductionMoment => l.knee_adduction_moment_bw_mm,
            Quantity::KneeRotationMoment => l.knee_rotation_moment_bw_mm,
            Quantity::KneeDp => jcf(l.knee_jcf().dp),
            Quantity::KneeAp => jcf(l.knee_jcf().ap),
            Quantity::KneeMl => jcf(l.knee_jcf().ml),
            Quantity::KneeTotal => jcf(l.knee_jcf().total()),
            Quantity::KneeFlexion => l.knee_flexion_deg,
            Quantity::HipTotal => jcf(l.hip_jcf().total()),
            Quantity::AnkleTotal => jcf(l.ankle_jcf().total()),
        }
    }
    /// The whole trial's series for one side.
    pub fn series(self, r: &Results, side: Side) -> Vec<f64> {
        r.frames.iter().map(|p| self.of(&p[side.index()])).collect()
    }
}

/// The peak of a repetition: the value of largest magnitude, with its sign (for the
/// compressive DP component, the most negative value).
pub fn peak(values: &[f64]) -> f64 {
    values.iter().copied().filter(|v| v.is_finite()).fold(f64::NAN, |a, v| if a.is_nan() || v.abs() > a.abs() { v } else { a })
}

/// Normalised mean and SD curves of one quantity and side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Quantity.
    pub quantity: Quantity,
    /// Side.
    pub side: Side,
    /// Mean over complete repetitions, at each percent point.
    pub mean: Vec<f64>,
    /// Sample SD over repetitions.
    pub sd: Vec<f64>,
    /// Repetitions that contributed.
    pub n: usize,
}

/// One row of Table 3.2: a quantity on one side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Quantity.
    pub quantity: Quantity,
    /// Side.
    pub side: Side,
    /// Mean of the repetitions' peaks.
    pub mean_peak: f64,
    /// SD of the peaks.
    pub sd_peak: f64,
    /// Coefficient of variation of the peak, 100 SD / |mean|, %.
    pub cv_peak_pct: f64,
    /// Smallest SD over the normalised cycle.
    pub min_sd: f64,
    /// Largest SD over the normalised cycle.
    pub max_sd: f64,
    /// Repetitions used.
    pub n: usize,
}

impl TableRow {
    /// The row of `q` on `side` from each cycle's peak (NaN peaks left out) and the SD curve.
    pub fn of(quantity: Quantity, side: Side, peaks: &[f64], sd: &[f64]) -> TableRow {
        let good: Vec<f64> = peaks.iter().copied().filter(|v| v.is_finite()).collect();
        let (mean_peak, sd_peak) = stats::mean_sd(&good);
        let fin = |f: fn(f64, f64) -> f64, init: f64| sd.iter().copied().filter(|v| v.is_finite()).fold(init, f);
        TableRow {
            quantity,
            side,
            mean_peak,
            sd_peak,
            cv_peak_pct: 100.0 * sd_peak / mean_peak.abs(),
            min_sd: fin(f64::min, f64::INFINITY),
            max_sd: fin(f64::max, f64::NEG_INFINITY),
            n: good.len(),
        }
    }
}

/// The between-limb comparison of one quantity's peaks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimbComparison {
    /// Quantity.
    pub quantity: Quantity,
    /// Paired t test of left against right peaks (same repetitions); `None` if undefined.
    pub test: Option<stats::PairedT>,
}

/// The repetition analysis of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepetitionAnalysis {
    /// Every detected repetition (complete and partial).
    pub repetitions: Vec<Repetition>,
    /// Percent points of the normalised curves (0 to 100).
    pub percent: Vec<f64>,
    /// Mean and SD curves, per quantity and side.
    pub curves: Vec<Curve>,
    /// Table 3.2 rows.
    pub table: Vec<TableRow>,
    /// Paired between-limb t tests, per Table 3.2 quantity.
    pub limbs: Vec<LimbComparison>,
}

/// Everything `kneeload analyse` computes from a run, as the page gets it too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyAnalyses {
    /// Repetitions, normalised curves, Table 3.2 (method.md §11).
    pub repetitions: RepetitionAnalysis,
    /// Knee contact force against knee angle per complete repetition and side (Fig. 3.3).
    pub loops: Vec<AngleLoop>,
    /// The sEMG agreement per channel, when the trial has sEMG (Fig. 3.5).
    pub emg: Option<Vec<emg::Agreement>>,
}

/// The study's analyses of a run of `trial` with the settings it carries (`analysis`): the
/// repetition analysis, the angle loops and, with an `emg` section, the sEMG agreement.
///
/// A walking trial is refused: its "repetitions" would be steps cut at knee-flexion minima and
/// its Table 3.2 a squat table of a gait trial, a plausible wrong result. The task is the run's
/// (`Results::detection`), stated or detected.
pub fn study(r: &Results, trial: &crate::input::Trial) -> crate::error::Result<StudyAnalyses> {
    let settings = &trial.description.settings;
    settings.validate()?;
    let task = &r.detection.task;
    if task.task == crate::input::detect::Task::Gait {
        return Err(crate::error::Error::Data(format!(
            "the study's squat analyses (repetitions, Table 3.2, Fig. 3.1-3.3) need a squat trial, and \
             this trial's task is {}; a walk gets the gait analyses instead (events, cycles, the gait \
             table: analysis::gait). If the trial is a squat, state \"task\": \"squat\" in its description",
            task.described()
        )));
    }
    let repetitions = analyse(r, trial.motion.rate_hz, &settings.analysis.repetitions);
    let loops = angle_loops(r, &repetitions.repetitions);
    let emg = match &trial.emg {
        Some(e) => Some(emg::agreement(r, e, &repetitions.repetitions, &settings.analysis.emg, settings.analysis.repetitions.points)?),
        None => None,
    };
    Ok(StudyAnalyses { repetitions, loops, emg })
}

/// Detect the repetitions and compute the curves and Table 3.2.
pub fn analyse(r: &Results, rate_hz: f64, s: &RepetitionSettings) -> RepetitionAnalysis {
    let angle = repetitions::detection_angle(&Quantity::KneeFlexion.series(r, Side::Left), &Quantity::KneeFlexion.series(r, Side::Right));
    let reps = repetitions::detect(&angle, rate_hz, s);
    let complete: Vec<&Repetition> = reps.iter().filter(|r| r.complete).collect();
    let points = s.points.max(3);
    let percent = (0..points).map(|k| 100.0 * k as f64 / (points - 1) as f64).collect();
    let mut curves = Vec::new();
    let mut table = Vec::new();
    let mut peaks_by = std::collections::BTreeMap::new();
    for q in Quantity::CURVES {
        for side in Side::BOTH {
            let series = q.series(r, side);
            let mut normalised = Vec::new();
            let mut peaks = Vec::new();
            for rep in &complete {
                // A repetition with a missing value in this quantity is left out of it.
                if let Some(c) = repetitions::normalise(&series, rep, points) {
                    peaks.push(peak(&series[rep.start..=rep.end]));
                    normalised.push(c);
                } else {
                    peaks.push(f64::NAN);
                }
            }
            let (mean, sd) = repetitions::mean_sd_curves(&normalised);
            if Quantity::TABLE.contains(&q) {
                table.push(TableRow::of(q, side, &peaks, &sd));
                peaks_by.insert((q.name(), side), peaks);
            }
            curves.push(Curve { quantity: q, side, n: normalised.len(), mean, sd });
        }
    }
    let limbs = Quantity::TABLE
        .iter()
        .map(|q| {
            let (l, rr) = (&peaks_by[&(q.name(), Side::Left)], &peaks_by[&(q.name(), Side::Right)]);
            // Pairs where both limbs have a peak.
            let (a, b): (Vec<f64>, Vec<f64>) =
                l.iter().zip(rr).filter(|(x, y)| x.is_finite() && y.is_finite()).map(|(x, y)| (*x, *y)).unzip();
            LimbComparison { quantity: *q, test: stats::paired_t(&a, &b) }
        })
        .collect();
    RepetitionAnalysis { repetitions: reps, percent, curves, table, limbs }
}

fn num(v: f64, decimals: usize) -> String {
    crate::io::fixed(v, decimals)
}

/// Table 3.2 as text records: the header, then one record per quantity and side (mean peak, SD,
/// CV %, min and max SD over the cycle, repetitions) with the paired between-limb t test (t, df,
/// p) of its quantity. The page shows these very strings; [`table_csv`] writes them.
pub fn table_records(a: &RepetitionAnalysis) -> Vec<Vec<String>> {
    rows_records(&a.table, &a.limbs)
}

/// Table rows (and the between-limb tests, where there are some) as text records: the squat's
/// Table 3.2 and the gait table share the layout.
pub fn rows_records(table: &[TableRow], limbs: &[LimbComparison]) -> Vec<Vec<String>> {
    let header =
        ["quantity", "unit", "side", "mean_peak", "sd_peak", "cv_peak_pct", "min_sd", "max_sd", "n", "limbs_t", "limbs_df", "limbs_p"];
    let mut out = vec![header.iter().map(|h| h.to_string()).collect()];
    for row in table {
        let t = limbs.iter().find(|l| l.quantity == row.quantity).and_then(|l| l.test);
        out.push(vec![
            row.quantity.name().to_string(),
            row.quantity.unit().to_string(),
            row.side.name().to_string(),
            num(row.mean_peak, 4),
            num(row.sd_peak, 4),
            num(row.cv_peak_pct, 2),
            num(row.min_sd, 4),
            num(row.max_sd, 4),
            row.n.to_string(),
            t.map_or(String::new(), |t| num(t.t, 4)),
            t.map_or(String::new(), |t| num(t.df, 0)),
            t.map_or(String::new(), |t| format!("{:.4e}", t.p)),
        ]);
    }
    out
}

/// Text records as CSV (`\n` line ends), as every CSV of the analyses is written.
pub fn records_csv(records: &[Vec<String>]) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    for r in records {
        w.write_record(r).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("UTF-8")
}

/// `table_3_2.csv`: [`table_records`] as CSV.
pub fn table_csv(a: &RepetitionAnalysis) -> String {
    records_csv(&table_records(a))
}

/// `repetitions.csv`: the percent of the cycle, then for every quantity and side its normalised
/// mean and SD (columns `left_knee_jcf_dp_mean_xBW`, `left_knee_jcf_dp_sd_xBW` ...).
pub fn curves_csv(a: &RepetitionAnalysis) -> String {
    normalised_csv(&a.percent, &a.curves)
}

/// Normalised curves as CSV: the percent, then each curve's mean and SD (the repetitions' and
/// the gait cycles' share the layout).
pub fn normalised_csv(percent: &[f64], curves: &[Curve]) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut header = vec!["percent".to_string()];
    for c in curves {
        let u = c.quantity.unit().replace('-', "_");
        header.push(format!("{}_{}_mean_{u}", c.side.name(), c.quantity.name()));
        header.push(format!("{}_{}_sd_{u}", c.side.name(), c.quantity.name()));
    }
    w.write_record(&header).expect("in-memory CSV");
    for (k, pct) in percent.iter().enumerate() {
        let mut row = vec![num(*pct, 1)];
        for c in curves {
            row.push(c.mean.get(k).map_or(String::new(), |v| num(*v, 5)));
            row.push(c.sd.get(k).map_or(String::new(), |v| num(*v, 5)));
        }
        w.write_record(&row).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("UTF-8")
}

/// One frame of a repetition for the contact force against knee angle plot (Fig. 3.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnglePoint {
    /// Frame index into the trial.
    pub frame: usize,
    /// This leg's knee flexion, deg.
    pub knee_flexion_deg: f64,
    /// Knee contact force DP, AP, ML and magnitude, ×BW (NaN unless the muscles balanced the
    /// frame, as in [`Quantity::of`]).
    pub jcf: [f64; 4],
}

/// One leg's knee contact force against knee angle over one complete repetition, split at the
/// repetition's peak knee flexion: the descent (flexing, start to peak) and the ascent
/// (extending, peak to end). Both halves hold the peak frame, so the drawn loop is closed there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleLoop {
    /// Side.
    pub side: Side,
    /// Index among the complete repetitions (0-based).
    pub repetition: usize,
    /// Frames `start..=peak`.
    pub descent: Vec<AnglePoint>,
    /// Frames `peak..=end`.
    pub ascent: Vec<AnglePoint>,
}

/// The descent and ascent of every complete repetition, per side (left first, then right;
/// repetitions in order).
pub fn angle_loops(r: &Results, reps: &[Repetition]) -> Vec<AngleLoop> {
    let point = |f: usize, side: Side| {
        let l = &r.frames[f][side.index()];
        AnglePoint {
            frame: f,
            knee_flexion_deg: l.knee_flexion_deg,
            jcf: [Quantity::KneeDp.of(l), Quantity::KneeAp.of(l), Quantity::KneeMl.of(l), Quantity::KneeTotal.of(l)],
        }
    };
    let mut out = Vec::new();
    for side in Side::BOTH {
        for (k, rep) in reps.iter().filter(|r| r.complete).enumerate() {
            out.push(AngleLoop {
                side,
                repetition: k,
                descent: (rep.start..=rep.peak).map(|f| point(f, side)).collect(),
                ascent: (rep.peak..=rep.end).map(|f| point(f, side)).collect(),
            });
        }
    }
    out
}
