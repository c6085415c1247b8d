//! Surface-EMG agreement (method.md §11): each raw channel is band-pass filtered (default
//! 40–450 Hz), full-wave rectified and low-pass filtered (default 40 Hz) to a linear envelope,
//! all zero-lag Butterworth filters whose orders and cut-offs are settings ([`EmgSettings`]);
//! the envelope is sampled at the motion frames. For every complete repetition, the envelope and
//! the model's force of the mapped muscle are time-normalised (0–100 %, peak knee flexion at
//! 50 %) and amplitude-normalised to each curve's maximum, and the envelope is regressed on the
//! force: R, %SEE = 100 × SEE (both curves peak at 1, so the SEE is a fraction of the peak) and
//! the slope's p value.

use super::repetitions::{self, Repetition};
use super::stats;
use crate::dynamics::filter::ZeroLagFilter;
use crate::error::{Error, Result};
use crate::input::{Emg, interpolate};
use crate::pipeline::Results;
use crate::settings::EmgSettings;
use serde::{Deserialize, Serialize};

/// The linear envelope of a raw EMG signal sampled at `rate_hz` (same units as the input).
pub fn envelope(raw: &[f64], rate_hz: f64, s: &EmgSettings) -> Result<Vec<f64>> {
    envelope_of(raw, rate_hz, s, "sEMG")
}

/// [`envelope`] of a channel of `data` (a file name), errors naming the setting and the file.
fn envelope_of(raw: &[f64], rate_hz: f64, s: &EmgSettings, data: &str) -> Result<Vec<f64>> {
    let band = ZeroLagFilter::for_setting(s.band_pass, rate_hz, "settings.analysis.emg.band_pass", data, "emg.rate_hz")?.filter(raw);
    let rectified: Vec<f64> = band.values.iter().map(|v| v.abs()).collect();
    Ok(ZeroLagFilter::for_setting(s.envelope, rate_hz, "settings.analysis.emg.envelope", data, "emg.rate_hz")?.filter(&rectified).values)
}

/// One muscle's agreement over one repetition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepAgreement {
    /// Index among the complete repetitions (0-based).
    pub repetition: usize,
    /// Regression of the normalised envelope on the normalised force.
    pub regression: stats::Regression,
    /// %SEE.
    pub see_pct: f64,
}

/// One channel's agreement with its muscle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// Side.
    pub side: crate::anatomy::Side,
    /// Database muscle name.
    pub muscle: String,
    /// Channel name.
    pub channel: String,
    /// Per repetition.
    pub repetitions: Vec<RepAgreement>,
    /// Mean R over repetitions.
    pub mean_r: f64,
    /// Mean %SEE over repetitions.
    pub mean_see_pct: f64,
    /// Mean normalised envelope over the cycle (0–100 %).
    pub envelope_curve: Vec<f64>,
    /// Mean normalised model force over the cycle (empty when the model predicts no force).
    pub force_curve: Vec<f64>,
    /// Why there is no agreement, when there is none (the model predicts no force for the
    /// muscle in any repetition).
    pub note: Option<String>,
}

fn unit_max(v: &[f64]) -> Option<Vec<f64>> {
    let m = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (m > 0.0 && m.is_finite()).then(|| v.iter().map(|x| x / m).collect())
}

/// The agreement of every mapped channel with the model's force of its muscle.
pub fn agreement(r: &Results, emg: &Emg, reps: &[Repetition], s: &EmgSettings, points: usize) -> Result<Vec<Agreement>> {
    let complete: Vec<&Repetition> = reps.iter().filter(|r| r.complete).collect();
    s.band_pass.check_rate("settings.analysis.emg.band_pass", emg.rate_hz, &emg.file)?;
    s.envelope.check_rate("settings.analysis.emg.envelope", emg.rate_hz, &emg.file)?;
    let n = r.muscles.len();
    let mut out = Vec::new();
    for ch in &emg.channels {
        let mi = r.muscles.iter().position(|m| m.side == ch.side && m.name == ch.muscle).ok_or_else(|| {
            Error::Setting(format!(
                "{}: emg.channels maps \"{}\" to \"{} {}\", which is not a muscle of the model",
                emg.file, ch.label, ch.side, ch.muscle
            ))
        })?;
        let env = envelope_of(&ch.samples, emg.rate_hz, s, &emg.file)?;
        let env_pts: Vec<crate::geom::Vec3> = env.iter().map(|v| crate::geom::Vec3::new(*v, 0.0, 0.0)).collect();
        let at_frames: Vec<f64> = r.time.iter().map(|t| interpolate(&emg.time, &env_pts, *t).map_or(f64::NAN, |p| p.x)).collect();
        let force: Vec<f64> = (0..r.frames.len()).map(|f| r.forces_n[f * n + mi]).collect();
        let mut per = Vec::new();
        let (mut ecurves, mut fcurves) = (Vec::new(), Vec::new());
        for (k, rep) in complete.iter().enumerate() {
            let Some(e) = repetitions::normalise(&at_frames, rep, points).and_then(|e| unit_max(&e)) else { continue };
            // A repetition in which the model predicts no force has nothing to agree with.
            if let Some(fo) = repetitions::normalise(&force, rep, points).and_then(|f| unit_max(&f)) {
                if let Some(reg) = stats::regression(&fo, &e) {
                    per.push(RepAgreement { repetition: k, see_pct: 100.0 * reg.see, regression: reg });
                }
                fcurves.push(fo);
            }
            ecurves.push(e);
        }
        let mean_r = stats::mean_sd(&per.iter().map(|a| a.regression.r).collect::<Vec<_>>()).0;
        let mean_see_pct = stats::mean_sd(&per.iter().map(|a| a.see_pct).collect::<Vec<_>>()).0;
        let note = per.is_empty().then(|| {
            if fcurves.is_empty() {
                format!("the model predicts no force for the {} {} in any repetition: no agreement can be computed", ch.side, ch.muscle)
            } else {
                format!("no repetition gives a regression of the {} envelope on the {} {} force", ch.label, ch.side, ch.muscle)
            }
        });
        out.push(Agreement {
            side: ch.side,
            muscle: ch.muscle.clone(),
            channel: ch.label.clone(),
            repetitions: per,
            mean_r,
            mean_see_pct,
            envelope_curve: repetitions::mean_sd_curves(&ecurves).0,
            force_curve: if fcurves.is_empty() { Vec::new() } else { repetitions::mean_sd_curves(&fcurves).0 },
            note,
        });
    }
    Ok(out)
}

/// The sEMG agreement as text records: the header (`side`, `muscle`, `channel`, `repetition`,
/// `r`, `see_pct`, `p`), then per channel one record per repetition (numbered from 1) and a
/// `mean` record (mean R and %SEE over the repetitions, no p; empty with a `note` when there is
/// no agreement). The page shows these very strings;
/// [`agreement_csv`] writes them.
pub fn agreement_records(a: &[Agreement]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> =
        vec![["side", "muscle", "channel", "repetition", "r", "see_pct", "p", "note"].iter().map(|h| h.to_string()).collect()];
    for ag in a {
        for rep in &ag.repetitions {
            out.push(vec![
                ag.side.name().to_string(),
                ag.muscle.clone(),
                ag.channel.clone(),
                (rep.repetition + 1).to_string(),
                format!("{:.4}", rep.regression.r),
                format!("{:.2}", rep.see_pct),
                format!("{:.4e}", rep.regression.p),
                String::new(),
            ]);
        }
        let (r, see) = if ag.repetitions.is_empty() {
            (String::new(), String::new())
        } else {
            (format!("{:.4}", ag.mean_r), format!("{:.2}", ag.mean_see_pct))
        };
        out.push(vec![
            ag.side.name().to_string(),
            ag.muscle.clone(),
            ag.channel.clone(),
            "mean".into(),
            r,
            see,
            String::new(),
            ag.note.clone().unwrap_or_default(),
        ]);
    }
    out
}

/// `emg_agreement.csv`: [`agreement_records`] as CSV.
pub fn agreement_csv(a: &[Agreement]) -> String {
    super::records_csv(&agreement_records(a))
}
