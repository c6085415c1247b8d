//! Validation of a run against OpenSim's static optimisation and joint reaction analysis of the
//! same trial (the project's method document, "Validation"): OpenSim's example walking trial
//! subject01, whose knee, hip and ankle reactions of both legs OpenSim 4.6 computed from its
//! own static-optimisation forces.
//!
//! What is compared, per leg, on the frames of the run that fall inside the reference's time
//! span (the reference is interpolated linearly to the run's frame times):
//! - knee contact force magnitude and compression, hip contact force magnitude: peak, peak
//!   ratio (ours / OpenSim's), RMSE (×BW) and Pearson r, over every frame the run solved
//!   (status `exact`, `relaxed_bounds` or `reserve`) and over the frames the muscles balanced
//!   alone (`exact` or `relaxed_bounds`);
//! - the frame status counts of the whole trial;
//! - the summed force of seven muscle groups (soleus, gastrocnemii, vasti, rectus femoris,
//!   hamstrings, gluteus medius, iliopsoas): r and peak ratio against OpenSim's forces.
//!
//! Frames and signs: OpenSim's `knee_r_on_tibia_r_in_tibia_r_f{x,y,z}` is the reaction of the
//! femur on the tibia in the tibia's frame (Y proximal), the run's knee contact force is the
//! femur's push on the shank in the shank's anatomical frame (Y proximal): compression is
//! `-fy` in both, and the magnitudes compare directly. Both are divided by the run's body
//! weight.

use crate::anatomy::Side;
use crate::error::{Error, Result};
use crate::io::SignalFile;
use crate::pipeline::{LegStatus, Results};
use serde::Serialize;

/// One muscle group compared: the run's database muscles and OpenSim gait2392's muscles
/// (without the `_r` / `_l` suffix) whose forces are summed.
#[derive(Clone, Copy, Debug)]
pub struct MuscleGroup {
    /// Name shown in the table.
    pub name: &'static str,
    /// Database muscle names (KneeLoad's default database).
    pub ours: &'static [&'static str],
    /// gait2392 muscle names.
    pub opensim: &'static [&'static str],
}

/// The groups of the validation table. The biceps femoris short head is left out of the
/// hamstrings (it does not cross the hip); the study's two gluteus medius parts are compared
/// with gait2392's three.
pub const MUSCLE_GROUPS: [MuscleGroup; 7] = [
    MuscleGroup { name: "soleus", ours: &["soleus"], opensim: &["soleus"] },
    MuscleGroup { name: "gastrocnemii", ours: &["gastrocnemius medial", "gastrocnemius lateral"], opensim: &["med_gas", "lat_gas"] },
    MuscleGroup {
        name: "vasti",
        ours: &["vastus lateralis", "vastus medialis", "vastus medialis oblique", "vastus intermedius"],
        opensim: &["vas_lat", "vas_med", "vas_int"],
    },
    MuscleGroup { name: "rectus femoris", ours: &["rectus femoris"], opensim: &["rect_fem"] },
    MuscleGroup {
        name: "hamstrings",
        ours: &["biceps femoris long head", "semimembranosus", "semitendinosus"],
        opensim: &["bifemlh", "semimem", "semiten"],
    },
    MuscleGroup {
        name: "gluteus medius",
        ours: &["gluteus medius anterior", "gluteus medius posterior"],
        opensim: &["glut_med1", "glut_med2", "glut_med3"],
    },
    MuscleGroup { name: "iliopsoas", ours: &["iliacus", "psoas"], opensim: &["iliacus", "psoas"] },
];

/// Agreement of one series with the reference over a set of frames.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Agreement {
    /// Frames compared.
    pub frames: usize,
    /// The run's peak over those frames (×BW, or N for muscle groups).
    pub peak: f64,
    /// The reference's peak over the same frames.
    pub reference_peak: f64,
    /// `peak / reference_peak`.
    pub peak_ratio: f64,
    /// Root-mean-square difference (same unit as the peaks).
    pub rmse: f64,
    /// Pearson correlation coefficient.
    pub r: f64,
}

impl Agreement {
    fn of(ours: &[f64], theirs: &[f64]) -> Agreement {
        let max = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
        let (peak, reference_peak) = (max(ours), max(theirs));
        let n = ours.len();
        let rmse = (ours.iter().zip(theirs).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n as f64).sqrt();
        Agreement { frames: n, peak, reference_peak, peak_ratio: peak / reference_peak, rmse, r: pearson(ours, theirs) }
    }
}

/// Pearson's correlation coefficient of two series of equal length (NaN when either is
/// constant or there are fewer than 2 values).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let nf = n as f64;
    let (ma, mb) = (a[..n].iter().sum::<f64>() / nf, b[..n].iter().sum::<f64>() / nf);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a[..n].iter().zip(&b[..n]) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

/// A quantity compared on two frame sets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Compared {
    /// Every frame the run solved (exact, relaxed bounds or reserve) inside the reference span.
    pub solved: Agreement,
    /// The frames the muscles balanced alone (exact or relaxed bounds).
    pub muscles_alone: Agreement,
}

/// Frame status counts of one leg over the whole trial.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct StatusCounts {
    /// All frames.
    pub frames: usize,
    /// `exact`.
    pub exact: usize,
    /// `relaxed_bounds`.
    pub relaxed_bounds: usize,
    /// `reserve`.
    pub reserve: usize,
    /// `unsolved` or `skipped`.
    pub not_solved: usize,
}

impl StatusCounts {
    /// Percentage of frames balanced by muscles alone (exact or relaxed bounds).
    pub fn muscles_alone_pct(&self) -> f64 {
        100.0 * (self.exact + self.relaxed_bounds) as f64 / self.frames.max(1) as f64
    }
}

/// A muscle group compared over the frames the run solved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupAgreement {
    /// Group name.
    pub group: String,
    /// Summed force, N.
    pub agreement: Agreement,
}

/// One leg's validation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegValidation {
    /// Side.
    pub side: Side,
    /// Frame status counts.
    pub status: StatusCounts,
    /// Knee contact force magnitude, ×BW.
    pub knee_total: Compared,
    /// Knee compression (minus the proximal component), ×BW.
    pub knee_compression: Compared,
    /// Hip contact force magnitude, ×BW.
    pub hip_total: Compared,
    /// Muscle groups (every solved frame).
    pub muscles: Vec<GroupAgreement>,
}

/// The validation of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    /// A label for the run (settings that differ from the defaults, the strength set ...).
    pub label: String,
    /// Left, right.
    pub legs: [LegValidation; 2],
}

/// The reference's time span and its signals interpolated to `t`.
struct Interp<'a> {
    time: &'a [f64],
}

impl Interp<'_> {
    fn covers(&self, t: f64) -> bool {
        !self.time.is_empty() && t >= self.time[0] - 1e-9 && t <= self.time[self.time.len() - 1] + 1e-9
    }
    fn at(&self, v: &[f64], t: f64) -> f64 {
        let n = self.time.len();
        if n == 1 {
            return v[0];
        }
        let k = self.time.partition_point(|x| *x < t).clamp(1, n - 1);
        let w = ((t - self.time[k - 1]) / (self.time[k] - self.time[k - 1])).clamp(0.0, 1.0);
        v[k - 1] * (1.0 - w) + v[k] * w
    }
}

/// A muscle group with the run's muscle indices and OpenSim's force columns.
type GroupColumns<'a> = (MuscleGroup, Vec<usize>, Vec<&'a [f64]>);

fn column<'a>(f: &'a SignalFile, name: &str) -> Result<&'a [f64]> {
    let s = f.find(name).map_err(Error::Input)?;
    Ok(&s.data[0])
}

/// Compare a run with OpenSim's joint reactions (`jr`: a JointReaction `.sto` with
/// `knee_{r,l}_on_tibia_{r,l}_in_tibia_{r,l}_f{x,y,z}` and `hip_{r,l}_on_femur_{r,l}_in_femur_{r,l}_f{x,y,z}`)
/// and static-optimisation forces (`so`: a `.sto` with gait2392 muscle columns, N).
pub fn compare(r: &Results, jr: &SignalFile, so: &SignalFile, label: &str) -> Result<Validation> {
    let jr_time = jr.time.as_deref().ok_or_else(|| Error::Data(format!("{}: no time column", jr.file)))?;
    let so_time = so.time.as_deref().ok_or_else(|| Error::Data(format!("{}: no time column", so.file)))?;
    let bw = r.body_weight_n;
    let mut legs = Vec::with_capacity(2);
    let n = r.muscles.len() / 2;
    for side in Side::BOTH {
        let s = if side == Side::Right { "r" } else { "l" };
        let knee: Vec<&[f64]> =
            ["x", "y", "z"].iter().map(|a| column(jr, &format!("knee_{s}_on_tibia_{s}_in_tibia_{s}_f{a}"))).collect::<Result<_>>()?;
        let hip: Vec<&[f64]> =
            ["x", "y", "z"].iter().map(|a| column(jr, &format!("hip_{s}_on_femur_{s}_in_femur_{s}_f{a}"))).collect::<Result<_>>()?;
        let mag = |c: &[&[f64]], i: usize| (c[0][i].powi(2) + c[1][i].powi(2) + c[2][i].powi(2)).sqrt() / bw;
        let knee_total: Vec<f64> = (0..jr.frames).map(|i| mag(&knee, i)).collect();
        let knee_comp: Vec<f64> = (0..jr.frames).map(|i| -knee[1][i] / bw).collect();
        let hip_total: Vec<f64> = (0..jr.frames).map(|i| mag(&hip, i)).collect();
        let groups: Vec<GroupColumns> = MUSCLE_GROUPS
            .iter()
            .map(|g| {
                let ours = g
                    .ours
                    .iter()
                    .map(|m| {
                        r.muscles[side.index() * n..(side.index() + 1) * n]
                            .iter()
                            .position(|x| x.name == *m)
                            .map(|i| i + side.index() * n)
                            .ok_or_else(|| Error::Data(format!("validation: the database has no muscle \"{m}\" (group {})", g.name)))
                    })
                    .collect::<Result<Vec<_>>>()?;
                let theirs = g.opensim.iter().map(|m| column(so, &format!("{m}_{s}"))).collect::<Result<Vec<_>>>()?;
                Ok((*g, ours, theirs))
            })
            .collect::<Result<_>>()?;

        let (ij, is) = (Interp { time: jr_time }, Interp { time: so_time });
        let mut status = StatusCounts::default();
        // [quantity][frame set] -> (ours, theirs)
        let mut series: [[(Vec<f64>, Vec<f64>); 2]; 3] = Default::default();
        let mut mus: Vec<(Vec<f64>, Vec<f64>)> = vec![Default::default(); groups.len()];
        for (f, pair) in r.frames.iter().enumerate() {
            let leg = &pair[side.index()];
            status.frames += 1;
            match leg.status {
                LegStatus::Exact => status.exact += 1,
                LegStatus::RelaxedBounds => status.relaxed_bounds += 1,
                LegStatus::Reserve => status.reserve += 1,
                LegStatus::Skipped(_) | LegStatus::Unsolved(_) => status.not_solved += 1,
            }
            let t = r.time[f];
            if !leg.status.solved() || !ij.covers(t) {
                continue;
            }
            let alone = matches!(leg.status, LegStatus::Exact | LegStatus::RelaxedBounds);
            let ours = [leg.knee_jcf().total(), -leg.knee_jcf().dp, leg.hip_jcf().total()];
            let theirs = [ij.at(&knee_total, t), ij.at(&knee_comp, t), ij.at(&hip_total, t)];
            for q in 0..3 {
                series[q][0].0.push(ours[q]);
                series[q][0].1.push(theirs[q]);
                if alone {
                    series[q][1].0.push(ours[q]);
                    series[q][1].1.push(theirs[q]);
                }
            }
            if is.covers(t) {
                let forces = r.frame_forces(f);
                for ((_, ours, theirs), m) in groups.iter().zip(mus.iter_mut()) {
                    m.0.push(ours.iter().map(|&i| forces[i]).sum());
                    m.1.push(theirs.iter().map(|c| is.at(c, t)).sum());
                }
            }
        }
        let compared = |q: usize| Compared {
            solved: Agreement::of(&series[q][0].0, &series[q][0].1),
            muscles_alone: Agreement::of(&series[q][1].0, &series[q][1].1),
        };
        legs.push(LegValidation {
            side,
            status,
            knee_total: compared(0),
            knee_compression: compared(1),
            hip_total: compared(2),
            muscles: groups
                .iter()
                .zip(&mus)
                .map(|((g, _, _), m)| GroupAgreement { group: g.name.to_string(), agreement: Agreement::of(&m.0, &m.1) })
                .collect(),
        });
    }
    let right = legs.pop().expect("two legs");
    let left = legs.pop().expect("two legs");
    Ok(Validation { label: label.to_string(), legs: [left, right] })
}

impl Validation {
    /// Largest knee-total RMSE of the two legs over every solved frame, ×BW.
    pub fn knee_rmse_bw(&self) -> f64 {
        self.legs.iter().map(|l| l.knee_total.solved.rmse).fold(f64::NAN, f64::max)
    }
    /// Smallest knee-total r of the two legs over every solved frame.
    pub fn knee_r(&self) -> f64 {
        self.legs.iter().map(|l| l.knee_total.solved.r).fold(f64::NAN, f64::min)
    }
    /// Smallest percentage of frames balanced by muscles alone of the two legs.
    pub fn exact_pct(&self) -> f64 {
        self.legs.iter().map(|l| l.status.muscles_alone_pct()).fold(f64::NAN, f64::min)
    }

    /// The table for a terminal or a note; its last line is
    /// `validate_knee_rmse_bw=<max of legs> validate_knee_r=<min> validate_exact_pct=<min>`.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut t = String::new();
        let _ = writeln!(t, "validation against OpenSim static optimisation + joint reaction: {}", self.label);
        for l in &self.legs {
            let s = &l.status;
            let _ = writeln!(
                t,
                "{} leg: {} frames: exact {}, relaxed bounds {}, reserve {}, unsolved or skipped {}; balanced by muscles alone {:.1} %",
                l.side,
                s.frames,
                s.exact,
                s.relaxed_bounds,
                s.reserve,
                s.not_solved,
                s.muscles_alone_pct()
            );
            let _ = writeln!(
                t,
                "  {:<22} {:<14} {:>6} {:>9} {:>9} {:>7} {:>8} {:>7}",
                "quantity (xBW)", "frames", "n", "peak", "OpenSim", "ratio", "RMSE", "r"
            );
            for (name, c) in [("knee total", &l.knee_total), ("knee compression", &l.knee_compression), ("hip total", &l.hip_total)] {
                for (set, a) in [("all solved", &c.solved), ("muscles alone", &c.muscles_alone)] {
                    let _ = writeln!(
                        t,
                        "  {:<22} {:<14} {:>6} {:>9.3} {:>9.3} {:>7.3} {:>8.3} {:>7.3}",
                        name, set, a.frames, a.peak, a.reference_peak, a.peak_ratio, a.rmse, a.r
                    );
                }
            }
            let _ = writeln!(
                t,
                "  {:<22} {:<14} {:>6} {:>9} {:>9} {:>7} {:>8} {:>7}",
                "muscle group (N)", "frames", "n", "peak", "OpenSim", "ratio", "RMSE", "r"
            );
            for g in &l.muscles {
                let a = &g.agreement;
                let _ = writeln!(
                    t,
                    "  {:<22} {:<14} {:>6} {:>9.0} {:>9.0} {:>7.3} {:>8.0} {:>7.3}",
                    g.group, "all solved", a.frames, a.peak, a.reference_peak, a.peak_ratio, a.rmse, a.r
                );
            }
        }
        let _ = writeln!(
            t,
            "validate_knee_rmse_bw={:.3} validate_knee_r={:.3} validate_exact_pct={:.1}",
            self.knee_rmse_bw(),
            self.knee_r(),
            self.exact_pct()
        );
        t
    }
}
