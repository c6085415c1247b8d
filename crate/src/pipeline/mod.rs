//! The whole model, frame by frame: the one library entry point the CLI, the bench and the web
//! worker call.
//!
//! [`run`]: filter the motion, scale the database to the child, track the segments, get joint
//! kinetics (given, or by inverse dynamics from force plates), then for every frame and leg
//! compute the lines of action, solve the static-optimisation QP with its fallback ladder, and
//! the joint contact forces.

mod inverse_dynamics;

pub use inverse_dynamics::{from_plates, heel_and_toe};

use crate::anatomy::{JointKind, Segment, SegmentKind, Side};
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::input::{InputFlag, Motion, Trial};
use crate::kinetics::JointLoad;
use crate::loads::{ContactForce, contact_force_lab, patellofemoral_force_lab};
use crate::model::anatomical::{self, JointAngles};
use crate::model::database::Database;
use crate::model::landmarks::LandmarkPairs;
use crate::model::paths::{self, LegPoses, MuscleLines, PathError, PathWorkspace};
use crate::model::scaling::{self, LegScale, PelvisScale, ScaledLeg, ScaledModel};
use crate::optimise::{LegSolver, QpProblem, Relaxation};
use crate::settings::{CostFunction, KneeKinematics, PatellaMechanism, PatellarForceRatio, Settings, SolverKind};
use crate::subject::{self, SegmentPoses};
use serde::Serialize;

/// Number of balanced moment components per leg (method.md §8): ankle flexion, knee flexion,
/// hip flexion, hip ab/adduction, hip rotation.
pub const BALANCED: usize = 5;
/// Names of the balanced components, in row order.
pub const BALANCED_NAMES: [&str; BALANCED] = ["ankle_flexion", "knee_flexion", "hip_flexion", "hip_abduction", "hip_rotation"];

/// What happened to one leg in one frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LegStatus {
    /// Solved with the activation bounds, moment balance exact.
    Exact,
    /// Solved after dropping the activation bounds for this frame.
    RelaxedBounds,
    /// Solved only with reserve moments (see `reserve_nm`).
    Reserve,
    /// Not computed; the reason names the segment, muscle or missing data.
    Skipped(String),
    /// The QP was set up but no solver reached an optimum on any rung of the fallback ladder,
    /// reserve moments included ([`crate::optimise::LegSolution::optimal`] false): no muscle
    /// forces or contact forces are reported (NaN). The reason says what each solver of the
    /// last rung reported.
    Unsolved(String),
}

impl LegStatus {
    /// Short label for CSV files: `exact`, `relaxed_bounds`, `reserve`, `skipped`, `unsolved`.
    pub fn label(&self) -> &'static str {
        match self {
            LegStatus::Exact => "exact",
            LegStatus::RelaxedBounds => "relaxed_bounds",
            LegStatus::Reserve => "reserve",
            LegStatus::Skipped(_) => "skipped",
            LegStatus::Unsolved(_) => "unsolved",
        }
    }
    /// Severity for "worst of both legs": exact 0 < relaxed 1 < reserve 2 < skipped 3 <
    /// unsolved 4. Unsolved is the worst: a skipped leg lacks data (a routine gap), an unsolved
    /// one means the always-feasible last rung failed (invalid data or a solver fault), which a
    /// whole-frame count must not hide behind a skipped other leg.
    pub fn severity(&self) -> u8 {
        match self {
            LegStatus::Exact => 0,
            LegStatus::RelaxedBounds => 1,
            LegStatus::Reserve => 2,
            LegStatus::Skipped(_) => 3,
            LegStatus::Unsolved(_) => 4,
        }
    }
    /// Whether muscle forces were computed (not for skipped or unsolved leg-frames).
    pub fn solved(&self) -> bool {
        !matches!(self, LegStatus::Skipped(_) | LegStatus::Unsolved(_))
    }
}

/// Tolerance of "at capacity", in activation: a muscle is at capacity when its force is at
/// least `(1 - CAPACITY_TOLERANCE) f_max` (activation `q >= 1 - 1e-6`).
pub const CAPACITY_TOLERANCE: f64 = 1e-6;

/// Whether a muscle force (N) is at the muscle's capacity `f_max_n` (N, `σ_max × PCSA`): full
/// activation to [`CAPACITY_TOLERANCE`]. Only full activation counts, not a frame's lower
/// activation upper bound (method.md §8): a muscle at `f_max` cannot help more whatever the
/// bounds, which is what limits the solution clinically. False for NaN.
pub fn at_capacity(force_n: f64, f_max_n: f64) -> bool {
    force_n >= (1.0 - CAPACITY_TOLERANCE) * f_max_n
}

/// One leg in one frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegFrame {
    /// Status.
    pub status: LegStatus,
    /// Joint angles, deg (NaN when the poses are missing).
    pub hip_flexion_deg: f64,
    /// Knee flexion, deg.
    pub knee_flexion_deg: f64,
    /// Ankle dorsiflexion, deg.
    pub ankle_dorsiflexion_deg: f64,
    /// Joint contact forces at hip, knee, ankle ([`JointKind::index`]; by name
    /// [`LegFrame::hip_jcf`], [`LegFrame::knee_jcf`], [`LegFrame::ankle_jcf`]), in the distal segment frames, ×BW.
    pub jcf: [ContactForce; 3],
    /// Patellofemoral contact force, its magnitude, ×BW: the femur's push on the patella
    /// balancing the quadriceps tendon and the patellar ligament (with the cylinder, on the
    /// cylinder). NaN unless solved.
    pub patellofemoral_bw: f64,
    /// Net knee moment about the flexion axis as an EXTERNAL flexion moment (= internal
    /// extensor moment), ×BW·mm.
    pub knee_flexion_moment_bw_mm: f64,
    /// External knee adduction (varus) moment about the shank's anterior axis, ×BW·mm
    /// (positive when the external load would adduct the tibia).
    pub knee_adduction_moment_bw_mm: f64,
    /// External knee internal-rotation moment about the shank's long axis, ×BW·mm (positive
    /// when the external load would rotate the tibia internally).
    pub knee_rotation_moment_bw_mm: f64,
    /// Max moment-balance residual of the QP, N·m (NaN unless solved).
    pub residual_nm: f64,
    /// The QP's right-hand side `b`: the net internal joint moment (on the distal segment)
    /// projected on each balanced axis, N·m, in [`BALANCED_NAMES`] order (ankle flexion about
    /// the malleolar axis, knee flexion about the epicondylar axis, hip flexion, ab/adduction and
    /// rotation about the pelvis's Z, X and Y axes; see [`balanced_axes`], [`fill_problem`]),
    /// positive by the right-hand rule about the axis as it points in those segment frames.
    /// NaN when skipped.
    pub balanced_moments_nm: [f64; BALANCED],
    /// Reserve moments per balanced component, N·m, in [`BALANCED_NAMES`] order: zero unless
    /// status is `Reserve`; NaN where the leg was not solved (skipped or unsolved).
    pub reserve_nm: [f64; BALANCED],
    /// Muscles at capacity: how many of the leg's muscles have a force equal to their `f_max`
    /// ([`at_capacity`]: activation `>= 1 - 1e-6`). `None` where the leg was not solved.
    pub muscles_at_capacity: Option<usize>,
    /// Solver that produced the answer.
    pub solver: Option<SolverKind>,
    /// What this frame needed that did not change its status, in words (a patellar cylinder
    /// radius reduced for the frame ...). Empty for most frames.
    pub flags: Vec<String>,
}

impl LegFrame {
    /// The hip's contact force (thigh frame, ×BW).
    pub fn hip_jcf(&self) -> ContactForce {
        self.jcf[JointKind::Hip.index()]
    }

    /// The knee's contact force (shank frame, ×BW).
    pub fn knee_jcf(&self) -> ContactForce {
        self.jcf[JointKind::Knee.index()]
    }

    /// The ankle's contact force (foot frame, ×BW).
    pub fn ankle_jcf(&self) -> ContactForce {
        self.jcf[JointKind::Ankle.index()]
    }

    fn skipped(reason: String, angles: Option<JointAngles>) -> LegFrame {
        let a = angles.unwrap_or(JointAngles { hip_flexion: f64::NAN, knee_flexion: f64::NAN, ankle_dorsiflexion: f64::NAN });
        LegFrame {
            status: LegStatus::Skipped(reason),
            hip_flexion_deg: a.hip_flexion,
            knee_flexion_deg: a.knee_flexion,
            ankle_dorsiflexion_deg: a.ankle_dorsiflexion,
            jcf: [ContactForce::NAN; 3],
            patellofemoral_bw: f64::NAN,
            knee_flexion_moment_bw_mm: f64::NAN,
            knee_adduction_moment_bw_mm: f64::NAN,
            knee_rotation_moment_bw_mm: f64::NAN,
            residual_nm: f64::NAN,
            balanced_moments_nm: [f64::NAN; BALANCED],
            reserve_nm: [f64::NAN; BALANCED],
            muscles_at_capacity: None,
            solver: None,
            flags: Vec::new(),
        }
    }
}

/// A muscle of the results (84: the left leg's 42, then the right's).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MuscleInfo {
    /// Side.
    pub side: Side,
    /// Database name.
    pub name: String,
    /// Short label.
    pub short: String,
    /// Functional group.
    pub group: String,
    /// Scaled PCSA, cm².
    pub pcsa_cm2: f64,
    /// Maximal force, N.
    pub f_max_n: f64,
}

/// The model as run: database identity, parameters and the child's scaling.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelInfo {
    /// Database name.
    pub name: String,
    /// Database content version.
    pub version: String,
    /// Database credits.
    pub credits: Vec<String>,
    /// Parameters in force.
    pub parameters: Settings,
    /// The pelvis's scale factors and the map of the database's pelvis onto the subject's.
    pub pelvis: PelvisScale,
    /// Scale factors and fallbacks, left then right.
    pub scale: [LegScale; 2],
    /// Patellar cylinder radius per leg, m.
    pub wrap_radius_m: [f64; 2],
    /// Hip centres in the pelvis frame, m, left then right.
    pub hip_centre_in_pelvis_m: [[f64; 3]; 2],
    /// The landmark roles scaled with the database's own marker set, like for like
    /// (`LLE = L.Knee.Lat`); the others with its bony landmarks.
    pub landmarks_like_for_like: Vec<String>,
    /// The patellar mechanism in force (`settings.patella`), in words with its sources.
    pub patella: PatellaInfo,
    /// The knee's kinematics in force (`settings.knee`), in words with its source.
    pub knee: KneeInfo,
}

/// The knee's kinematics a run used ([`ModelInfo::knee`]): what the summary and the printed
/// report name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KneeInfo {
    /// `hinge` or `rolling` (`settings.knee`).
    pub kinematics: KneeKinematics,
    /// In a few words: `hinge (the study's)`, `rolling (gait2392's, about its instantaneous
    /// centre)`.
    pub label: String,
    /// One sentence naming the kinematics and, for `rolling`, the source of its table (the
    /// database's `knee_kinematics` block).
    pub description: String,
}

impl KneeInfo {
    /// The knee of a run with `settings` on `db`.
    pub fn of(settings: &Settings, db: &Database) -> KneeInfo {
        match (settings.knee, &db.knee_kinematics) {
            (KneeKinematics::Rolling, Some(k)) => KneeInfo {
                kinematics: KneeKinematics::Rolling,
                label: "rolling (gait2392's, about its instantaneous centre)".into(),
                description: format!(
                    "A rolling knee: the tibia's attachments follow its translation on the femur with \
                     flexion, and the knee's flexion moment is balanced about the knee's instantaneous \
                     centre of rotation, the net joint force's moment about it added ({}).",
                    gist(&k.source)
                ),
            },
            _ => KneeInfo {
                kinematics: KneeKinematics::Hinge,
                label: "hinge (the study's)".into(),
                description: "The study's: a hinge about the epicondylar axis through the knee joint centre \
                              (the epicondyles' midpoint); the knee's moments are balanced about that centre."
                    .into(),
            },
        }
    }
}

/// The patellar mechanism a run used ([`ModelInfo::patella`]): what the summary and the printed
/// report name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PatellaInfo {
    /// `cylinder` or `tendon` (`settings.patella`).
    pub mechanism: PatellaMechanism,
    /// With `tendon`: `published` or `pulley` (`settings.patellar_force_ratio`); `None` (null)
    /// with the cylinder, which has no ligament.
    pub force_ratio: Option<PatellarForceRatio>,
    /// The mechanism in a few words, as the page's report head shows it: `cylinder (the
    /// study's)`, `tendon (patellar ligament, van Eijden 1985 angle; published force ratio)`.
    pub label: String,
    /// One sentence naming the mechanism and, for `tendon`, the sources of its curves (the
    /// database's `patella` block).
    pub description: String,
    /// With `tendon`: the scaled patellar ligament length per leg, m, left then right; `None`
    /// (null) with the cylinder.
    pub ligament_length_m: Option<[f64; 2]>,
}

impl PatellaInfo {
    /// The mechanism of a run with `settings` on `db`, scaled to `model`.
    pub fn of(settings: &Settings, db: &Database, model: &ScaledModel) -> PatellaInfo {
        let tendon = settings.patella == PatellaMechanism::Tendon;
        let ratio = settings.patellar_force_ratio;
        let block = db.patella.as_ref().filter(|_| tendon);
        let angle_source = block.map(|b| author_year(&b.tendon_angle_source)).unwrap_or_default();
        let ratio_words = match (ratio, block) {
            (PatellarForceRatio::Published, Some(b)) => format!("the published force ratio r(θ) ({})", gist(&b.force_ratio_source)),
            _ => "r = 1 at every angle (a frictionless pulley)".to_string(),
        };
        let (label, description) = if tendon {
            (
                format!("tendon (patellar ligament, {angle_source} angle; {} force ratio)", ratio.name()),
                format!(
                    "A point patella on the patellar ligament: the ligament leaves the tibial tuberosity at the \
                     patellar tendon angle of {angle_source} for the knee's flexion and carries {ratio_words} \
                     times the quadriceps force to the tibia; the femur takes the rest as the patellofemoral force."
                ),
            )
        } else {
            (
                "cylinder (the study's)".to_string(),
                "The study's: the quadriceps wrap over a thigh-fixed cylinder concentric with the knee and pull the tibia at its \
                 tuberosity along the wrap's last tangent; the patellofemoral force is the force the wrapped tendons press on the cylinder."
                    .to_string(),
            )
        };
        let lengths = [&model.legs[0], &model.legs[1]].map(|l| l.patella.as_ref().map(|p| p.ligament_length_m));
        PatellaInfo {
            mechanism: settings.patella,
            force_ratio: tendon.then_some(ratio),
            label,
            description,
            ligament_length_m: match lengths {
                [Some(l), Some(r)] => Some([l, r]),
                _ => None,
            },
        }
    }

    /// As the terminal summary's `model:` line names it: `cylinder`, `tendon (ligament ratio
    /// published)`.
    pub fn short(&self) -> String {
        match self.force_ratio {
            Some(r) if self.mechanism == PatellaMechanism::Tendon => format!("tendon (ligament ratio {})", r.name()),
            _ => self.mechanism.name().to_string(),
        }
    }
}

/// A source's first author and year (`van Eijden T.M.G.J., de Boer W. (1985) ...` -> `van Eijden
/// 1985`): the words before the first comma without the initials, and the first year in
/// parentheses; the whole first clause when the source is not written so.
fn author_year(source: &str) -> String {
    let first = source.split(',').next().unwrap_or(source);
    let name: Vec<&str> =
        first.split_whitespace().take_while(|w| !(w.contains('.') && w.chars().next().is_some_and(char::is_uppercase))).collect();
    let year = source.match_indices('(').find_map(|(i, _)| {
        let y = source.get(i + 1..i + 5)?;
        (y.chars().all(|c| c.is_ascii_digit()) && source.get(i + 5..i + 6) == Some(")")).then_some(y)
    });
    match (name.is_empty(), year) {
        (false, Some(y)) => format!("{} {y}", name.join(" ")),
        _ => gist(source),
    }
}

/// A source's first clause: the text before its first colon, semicolon or parenthesis.
fn gist(source: &str) -> String {
    source.split([':', ';', '(']).next().unwrap_or(source).trim().to_string()
}

/// Everything a run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// Time of each frame, s.
    pub time: Vec<f64>,
    /// Body weight, N.
    pub body_weight_n: f64,
    /// Per frame: left, right.
    pub frames: Vec<[LegFrame; 2]>,
    /// The 84 muscles, left then right.
    pub muscles: Vec<MuscleInfo>,
    /// Muscle forces, N: `forces_n[frame * 84 + muscle]` (NaN where the leg was skipped).
    pub forces_n: Vec<f64>,
    /// The model as run.
    pub model: ModelInfo,
    /// Which kinetics were used: `joint kinetics file` or `inverse dynamics from force plates`.
    pub kinetics_source: String,
    /// Warnings to show the user.
    pub warnings: Vec<String>,
    /// Input problems that flag frames or the whole run (body mass against the plates, marker
    /// jumps, kinetics outliers, frozen joints).
    pub input_flags: Vec<InputFlag>,
    /// The lab axes, landmark preset and task in force, stated or detected.
    pub detection: crate::input::detect::Detection,
    /// The subject's age, years, when given: with the task, whether the study's squat values
    /// of children apply ([`crate::report::study_reference`]).
    pub age_years: Option<f64>,
    /// What the gait events are found from ([`crate::analysis::gait`]).
    pub gait_signals: GaitSignals,
}

/// Per frame and foot (`[left, right]`), the signals gait events are detected from: the
/// vertical ground reaction (foot strike and foot off on the force plates) and the heel and toe
/// positions ahead of the pelvis (Zeni et al. 2008, for steps off the plates).
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct GaitSignals {
    /// Vertical (lab Y) ground reaction on each foot, N: 0 where no plate loads it, NaN where
    /// the plates cannot tell. `None` when the kinetics come from a joint kinetics file.
    pub vertical_grf_n: Option<Vec<[f64; 2]>>,
    /// The heel (the static trial's CALC, carried by the foot) ahead of the pelvis's origin
    /// along the pelvis's anterior axis made horizontal, m; NaN where a pose or the landmark is
    /// missing.
    pub heel_ahead_m: Vec<[f64; 2]>,
    /// The toe (the middle of MT1 and MT5H) likewise, m.
    pub toe_ahead_m: Vec<[f64; 2]>,
    /// Foot strikes and foot offs the motion file marks (a C3D's events the lab set), by foot:
    /// `(side, kind, time s)`. Empty when it marks none.
    pub marked: Vec<(crate::anatomy::Side, crate::io::EventKind, f64)>,
}

/// The gait signals of a prepared trial (`ground` from the force plates when there are some).
fn gait_signals(
    trial: &Trial,
    model: &ScaledModel,
    poses: &SegmentPoses,
    ground: Option<&[[crate::dynamics::newton_euler::Ground; 2]]>,
) -> GaitSignals {
    use crate::dynamics::newton_euler::Ground;
    let vertical_grf_n = ground.map(|g| {
        g.iter()
            .map(|pair| {
                pair.map(|foot| match foot {
                    Ground::Free => 0.0,
                    Ground::Contact(r) => r.force.y,
                    Ground::Unknown => f64::NAN,
                })
            })
            .collect()
    });
    // Feet without the static landmarks get no kinematic signal (NaN), not an error: the
    // kinematic events are a fallback.
    let points = Side::BOTH.map(|side| heel_and_toe(trial, model, side).ok());
    let n = poses.frames.len();
    let (mut heel_ahead_m, mut toe_ahead_m) = (vec![[f64::NAN; 2]; n], vec![[f64::NAN; 2]; n]);
    for (f, segs) in poses.frames.iter().enumerate() {
        let Some(pelvis) = segs[Segment::PELVIS.index()] else { continue };
        let ahead = Vec3::new(pelvis.rot[(0, 0)], 0.0, pelvis.rot[(2, 0)]);
        if ahead.norm() < 1e-6 {
            continue;
        }
        let ahead = ahead.normalize();
        for side in Side::BOTH {
            let (Some(foot), Some((heel, toe))) = (segs[Segment::new(SegmentKind::Foot, side).index()], points[side.index()]) else {
                continue;
            };
            heel_ahead_m[f][side.index()] = (foot.point_to_parent(&heel) - pelvis.origin).dot(&ahead);
            toe_ahead_m[f][side.index()] = (foot.point_to_parent(&toe) - pelvis.origin).dot(&ahead);
        }
    }
    let marked = trial.motion.events.iter().filter_map(crate::io::FileEvent::foot_event).collect();
    GaitSignals { vertical_grf_n, heel_ahead_m, toe_ahead_m, marked }
}

impl Results {
    /// Per frame, whether an input flag that excludes frames ([`crate::input::InputFlagKind::excludes_frames`])
    /// covers it: such frames are marked in `frames.csv` and left out of the peaks.
    pub fn input_outliers(&self) -> Vec<bool> {
        let mut out = vec![false; self.frames.len()];
        for flag in self.input_flags.iter().filter(|f| f.kind.excludes_frames()) {
            for &f in &flag.frames {
                if let Some(o) = out.get_mut(f) {
                    *o = true;
                }
            }
        }
        out
    }

    /// Forces of one frame, 84 values.
    pub fn frame_forces(&self, f: usize) -> &[f64] {
        let n = self.muscles.len();
        &self.forces_n[f * n..(f + 1) * n]
    }
    /// The muscles of `side` at capacity in frame `f` ([`at_capacity`]; none where the leg was
    /// not solved): those [`LegFrame::muscles_at_capacity`] counts.
    pub fn muscles_at_capacity(&self, f: usize, side: Side) -> Vec<&MuscleInfo> {
        self.muscles
            .iter()
            .zip(self.frame_forces(f))
            .filter(|(m, force)| m.side == side && at_capacity(**force, m.f_max_n))
            .map(|(m, _)| m)
            .collect()
    }
}

/// Optional hooks for a run.
#[derive(Default)]
pub struct RunHooks<'a> {
    /// Called as frames are done with (done, total); return false to cancel the run.
    pub progress: Option<&'a mut dyn FnMut(usize, usize) -> bool>,
    /// When set, every leg QP solved is copied here (for benchmarks and solver comparisons).
    pub problems: Option<&'a mut Vec<(Side, QpProblem)>>,
}

/// The motion trial filtered as the settings say (method.md §10: 6 Hz by default), and a
/// warning for every stretch between gaps too short to filter (left unfiltered).
pub fn filtered_motion(motion: &Motion, settings: &Settings) -> Result<(Motion, Vec<String>)> {
    let f = &settings.marker_filter;
    let mut warnings = Vec::new();
    let mut out = motion.clone();
    // Short gaps first: the filter then runs over them as over any sample.
    for (name, traj) in out.markers.iter_mut() {
        let filled = crate::dynamics::filter::fill_gaps(traj, f.max_gap_frames);
        if !filled.is_empty() {
            let t = |frame: usize| motion.time.get(frame).copied().unwrap_or(f64::NAN);
            let runs: Vec<String> =
                filled
                    .iter()
                    .map(|(a, b)| {
                        if a == b { format!("frame {a} ({:.3} s)", t(*a)) } else { format!("frames {a}-{b} ({:.3}-{:.3} s)", t(*a), t(*b)) }
                    })
                    .collect();
            warnings.push(format!(
                "{}: marker {name}: {} gap(s) of at most {} frames filled by cubic interpolation: {}",
                motion.file,
                filled.len(),
                f.max_gap_frames,
                runs.join(", ")
            ));
        }
    }
    if f.cutoff_hz <= 0.0 {
        return Ok((out, warnings));
    }
    crate::settings::check_below_nyquist("settings.marker_filter.cutoff_hz", f.cutoff_hz, motion.rate_hz, &motion.file)?;
    let spec = crate::settings::ButterworthSettings::low_pass(f.order, f.cutoff_hz);
    let filter = crate::dynamics::filter::ZeroLagFilter::for_setting(
        spec,
        motion.rate_hz,
        "settings.marker_filter",
        &motion.file,
        "motion.rate_hz",
    )?;
    let t0 = motion.time.first().copied().unwrap_or(0.0);
    // One set of buffers for every channel: the filter allocates nothing per channel then.
    let (mut series, mut values, mut scratch, mut short) = (vec![0.0; motion.frames()], vec![0.0; motion.frames()], Vec::new(), Vec::new());
    for (name, traj) in out.markers.iter_mut() {
        for axis in 0..3 {
            for (s, p) in series.iter_mut().zip(traj.iter()) {
                *s = p[axis];
            }
            values.copy_from_slice(&series);
            short.clear();
            filter.filter_into(&series, &mut values, &mut scratch, &mut short);
            if axis == 0 {
                let what = format!("{}: marker {name}", motion.file);
                warnings.extend(crate::dynamics::filter::describe_unfiltered(&what, &short, t0, motion.rate_hz));
            }
            for (p, v) in traj.iter_mut().zip(&values) {
                p[axis] = *v;
            }
        }
    }
    Ok((out, warnings))
}

/// Scale the database to the child of `trial`, with the trial's settings.
pub fn scaled_model(trial: &Trial, db: &Database) -> Result<ScaledModel> {
    scale_with(trial, db, &trial.description.settings)
}

/// [`scaled_model`] with `settings` (prepare's, the marker geometry resolved).
fn scale_with(trial: &Trial, db: &Database, settings: &Settings) -> Result<ScaledModel> {
    let label = format!("static trial {}", trial.static_file);
    let markers = settings.markers.resolve(crate::input::presets::marker_geometry(&trial.detection.landmark_preset.name));
    let pairs = LandmarkPairs::new(&label, &trial.static_landmarks, &trial.landmark_labels, markers, db)?;
    scaling::scale_model(&pairs, trial.mass_kg, db, settings)
}

/// Per-leg state carried from frame to frame.
struct LegState {
    solver: LegSolver,
    problem: QpProblem,
    prev_q: Option<Vec<f64>>,
    lines: Vec<MuscleLines>,
    ws: PathWorkspace,
}

/// Everything a run computes before the per-frame optimisation: reused by the sensitivity
/// studies and what-ifs, which rerun the optimisation with changed muscles or kinetics.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The motion trial, filtered.
    pub motion: Motion,
    /// The database scaled to the child.
    pub model: ScaledModel,
    /// Segment poses per frame.
    pub poses: SegmentPoses,
    /// Joint kinetics per frame.
    pub kinetics: crate::kinetics::JointKinetics,
    /// Where the kinetics came from.
    pub kinetics_source: String,
    /// What the gait events are found from.
    pub gait_signals: GaitSignals,
    /// Warnings so far (inputs, filtering, scaling fallbacks, plates).
    pub warnings: Vec<String>,
    /// Input flags so far (the trial's, and those found while tracking).
    pub input_flags: Vec<InputFlag>,
    /// Body weight, N.
    pub body_weight_n: f64,
    /// The parameters in force.
    pub settings: Settings,
    /// The lab axes, landmark preset and task in force.
    pub detection: crate::input::detect::Detection,
    /// The subject's age, years, when given (`subject.age_years`).
    pub age_years: Option<f64>,
}

/// Filter, scale, track and get the joint kinetics of a trial, with the settings it carries
/// (`trial.description.settings`: a variant is a trial with other settings,
/// [`Trial::with_settings`]). They are checked first ([`Settings::validate`], and the strength
/// set against `db`): settings set on a trial without a description get the same messages.
pub fn prepare(trial: &Trial, db: &Database) -> Result<Prepared> {
    let settings = &trial.description.settings;
    settings.validate()?;
    db.check_strength_set(&settings.muscle_strength)?;
    // The marker geometry in force (the landmark preset's defaults filled in), as the summary
    // lists it.
    let settings = &Settings {
        markers: settings.markers.resolved(crate::input::presets::marker_geometry(&trial.detection.landmark_preset.name)),
        ..settings.clone()
    };
    let (motion, filter_warnings) = filtered_motion(&trial.motion, settings)?;
    let model = scale_with(trial, db, settings)?;
    subject::check_cluster_placement(trial, &model)?;
    let poses = subject::segment_poses(trial, &motion, &model)?;
    let mut input_flags = trial.input_flags.clone();
    input_flags.extend(subject::frozen_joints(&poses, &motion));
    let mut warnings = trial.warnings.clone();
    warnings.extend(filter_warnings);
    warnings.extend(model.pelvis.fallbacks.iter().map(|f| format!("scaling fallback: {f}")));
    for leg in &model.legs {
        warnings.extend(leg.scale.fallbacks.iter().map(|f| format!("scaling fallback: {f}")));
    }
    warnings.extend(model.warnings.iter().cloned());
    warnings.extend(mechanism_advisory(settings));
    let (kinetics, kinetics_source, ground) = match (&trial.kinetics, &trial.plates) {
        (Some(k), _) => (k.clone(), "joint kinetics file".to_string(), None),
        (None, Some(_)) => {
            let (k, ground, w) = from_plates(trial, &motion, &model, &poses, settings)?;
            warnings.extend(w);
            let names = |side: Side, joint: JointKind, q: &str| format!("the {side} {joint} {q}");
            input_flags.extend(crate::input::checks::kinetics_outliers(
                &k.frames,
                trial.mass_kg * settings.gravity,
                &settings.input_checks,
                "inverse dynamics from the force plates",
                &names,
            ));
            (k, "inverse dynamics from force plates".to_string(), Some(ground))
        }
        (None, None) => return Err(Error::Data("no joint kinetics and no force plates".into())),
    };
    let gait_signals = gait_signals(trial, &model, &poses, ground.as_deref());
    Ok(Prepared {
        body_weight_n: trial.mass_kg * settings.gravity,
        motion,
        model,
        poses,
        kinetics,
        kinetics_source,
        gait_signals,
        warnings,
        input_flags,
        settings: settings.clone(),
        detection: trial.detection.clone(),
        age_years: trial.description.subject.age_years,
    })
}

/// The one combination of knee and patellar mechanism that runs but is known to be out of its
/// sources' range (method.md §7b): the tendon about the hinge, where the effective quadriceps
/// moment arm of the neutral scaled model is below the in-vivo ranges from 30° of flexion (the
/// femur's rollback is what keeps it up in vivo), so the user is told where they read the loads.
fn mechanism_advisory(settings: &Settings) -> Option<String> {
    (settings.patella == PatellaMechanism::Tendon && settings.knee == KneeKinematics::Hinge).then(|| {
        "settings: patella \"tendon\" on knee \"hinge\": the effective quadriceps moment arm is below the \
         in-vivo ranges from 30° of knee flexion on (in the neutral scaled model) and the knee's shear at \
         depth is small; knee \"rolling\" puts the arm inside them (method.md §7b)"
            .to_string()
    })
}

/// Per-frame activation-bound steps (method.md §8): the largest rise and fall of an activation
/// in one frame, as fractions of the room left.
fn activation_steps(p: &Prepared) -> (f64, f64) {
    let dt = 1.0 / p.motion.rate_hz;
    let a = &p.settings.activation;
    (1.0 - (-dt / a.t_up_s).exp(), 1.0 - (-dt / a.t_down_s).exp())
}

impl LegState {
    fn new(leg: &ScaledLeg, settings: &Settings) -> Self {
        let n = leg.muscles.len();
        // The criterion's coefficients depend only on the (scaled, possibly modified) muscles:
        // set once per leg and run.
        let mut problem = QpProblem::new(BALANCED, n);
        let f_max: Vec<f64> = leg.muscles.iter().map(|m| m.f_max_n).collect();
        settings.cost_function.set_cost(&f_max, &mut problem);
        LegState { solver: LegSolver::new(BALANCED, n), problem, prev_q: None, lines: Vec::with_capacity(n), ws: PathWorkspace::default() }
    }
}

/// One leg over a range of frames.
#[derive(Clone, Debug, PartialEq)]
pub struct LegRun {
    /// The frames, in order.
    pub frames: Vec<LegFrame>,
    /// Muscle forces, N: `forces_n[k * n + i]` for the k-th frame of the range.
    pub forces_n: Vec<f64>,
    /// Knee flexion moment arms, m (positive = extensor): same layout; NaN where the leg was
    /// skipped or the muscle does not cross the knee. Empty unless asked for.
    pub knee_moment_arms_m: Vec<f64>,
}

/// What every leg-frame of a run reads besides its leg and that leg's state: the poses and
/// kinetics of every frame, the settings, and what follows from them once (body weight, N; the
/// activation-bound steps of method.md §8, fractions of the room left per frame).
struct FrameInputs<'a> {
    poses: &'a SegmentPoses,
    kinetics: &'a crate::kinetics::JointKinetics,
    settings: &'a Settings,
    body_weight_n: f64,
    up_step: f64,
    down_step: f64,
    db: &'a Database,
}

impl<'a> FrameInputs<'a> {
    fn of(p: &'a Prepared, db: &'a Database) -> Self {
        let (up_step, down_step) = activation_steps(p);
        FrameInputs {
            poses: &p.poses,
            kinetics: &p.kinetics,
            settings: &p.settings,
            body_weight_n: p.body_weight_n,
            up_step,
            down_step,
            db,
        }
    }
}

/// The one per-frame loop of a run: every leg of `legs` (each with its own state, so the
/// activation bounds follow that leg's previous frame) over `frames`, in frame order, the legs of
/// a frame in the order given. Muscle forces go to `forces_n` (N, `[(k * legs + j) * n + i]` for
/// the k-th frame of the range, leg j, muscle i). `each(f, j, &frame, &state)` sees every
/// leg-frame as it is solved; returning `false` stops the loop there (a cancelled run). Returns
/// the leg-frames in the same order as the forces.
fn solve_frames(
    inputs: &FrameInputs,
    legs: &mut [(&ScaledLeg, LegState)],
    frames: std::ops::Range<usize>,
    forces_n: &mut [f64],
    mut each: impl FnMut(usize, usize, &LegFrame, &LegState) -> bool,
) -> Vec<LegFrame> {
    let mut out = Vec::with_capacity(frames.len() * legs.len());
    let mut k = 0;
    for f in frames {
        for (j, (leg, st)) in legs.iter_mut().enumerate() {
            let n = leg.muscles.len();
            let lf = solve_leg_frame(inputs, leg, st, f, &mut forces_n[k * n..(k + 1) * n]);
            k += 1;
            let go_on = each(f, j, &lf, st);
            out.push(lf);
            if !go_on {
                return out;
            }
        }
    }
    out
}

/// Optimise one leg over `frames` with the given scaled leg (possibly modified) and the
/// prepared poses and kinetics. Activation bounds start from `[0, 1]` at the range's first
/// frame.
pub fn simulate_leg(p: &Prepared, leg: &ScaledLeg, frames: std::ops::Range<usize>, db: &Database, knee_arms: bool) -> LegRun {
    let n = leg.muscles.len();
    let inputs = FrameInputs::of(p, db);
    let (first, len) = (frames.start, frames.len());
    let mut forces_n = vec![f64::NAN; len * n];
    let mut knee_moment_arms_m = if knee_arms { vec![f64::NAN; len * n] } else { Vec::new() };
    let mut legs = [(leg, LegState::new(leg, &p.settings))];
    let frames = solve_frames(&inputs, &mut legs, frames, &mut forces_n, |f, _, lf, st| {
        if knee_arms && lf.status.solved() {
            let k = f - first;
            let poses = leg_poses(&p.poses, f, leg.side).expect("solved frames have poses");
            let axis = poses.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
            let c = paths::balance_centre(leg, &poses, lf.knee_flexion_deg, JointKind::Knee);
            for (i, l) in st.lines.iter().enumerate() {
                if let Some(line) = &l.joints[JointKind::Knee.index()] {
                    knee_moment_arms_m[k * n + i] = line.moment_arm(&c).dot(&axis);
                }
            }
        }
        true
    });
    LegRun { frames, forces_n, knee_moment_arms_m }
}

/// Run the model on a trial, with the settings it carries.
pub fn run(trial: &Trial, db: &Database, hooks: RunHooks) -> Result<Results> {
    run_prepared(&prepare(trial, db)?, db, hooks)
}

/// Run the per-frame optimisation of a prepared trial.
pub fn run_prepared(prep: &Prepared, db: &Database, mut hooks: RunHooks) -> Result<Results> {
    let (motion, model, settings) = (&prep.motion, &prep.model, &prep.settings);
    let mut warnings = prep.warnings.clone();
    let bw = prep.body_weight_n;
    let n = db.muscles.len();
    let frames_n = motion.frames();
    let inputs = FrameInputs::of(prep, db);
    // Both legs, left first (Side::BOTH), frame by frame.
    let mut legs = Side::BOTH.map(|side| (&model.legs[side.index()], LegState::new(&model.legs[side.index()], settings)));
    let mut forces = vec![f64::NAN; frames_n * 2 * n];
    let mut cancelled_at = None;
    let solved = solve_frames(&inputs, &mut legs, 0..frames_n, &mut forces, |f, j, lf, st| {
        if let (Some(p), true) = (hooks.problems.as_deref_mut(), lf.status.solved()) {
            p.push((Side::BOTH[j], st.problem.clone()));
        }
        let frame_done = j == 1;
        if frame_done
            && let Some(cb) = hooks.progress.as_deref_mut()
            && ((f + 1) % 100 == 0 || f + 1 == frames_n)
            && !cb(f + 1, frames_n)
        {
            cancelled_at = Some(f + 1);
            return false;
        }
        true
    });
    if let Some(done) = cancelled_at {
        return Err(Error::Cancelled(format!("cancelled after {done} of {frames_n} frames")));
    }
    let mut solved = solved.into_iter();
    let frames: Vec<[LegFrame; 2]> = (0..frames_n).map(|_| [0, 1].map(|_| solved.next().expect("both legs of every frame"))).collect();
    check_moment_sign(&frames, &mut warnings);
    warnings.extend(hinge_shear_advisory(&frames, settings));

    let mut muscles = Vec::with_capacity(2 * n);
    for leg in &model.legs {
        for m in &leg.muscles {
            let d = &db.muscles[m.index];
            muscles.push(MuscleInfo {
                side: leg.side,
                name: d.name.clone(),
                short: d.short.clone(),
                group: d.group.clone(),
                pcsa_cm2: m.pcsa_cm2,
                f_max_n: m.f_max_n,
            });
        }
    }
    let info = ModelInfo {
        name: db.name.clone(),
        version: db.version.clone(),
        credits: db
            .credits
            .iter()
            .cloned()
            .chain(db.strength_sets.iter().filter(|s| s.name == settings.muscle_strength).map(|s| s.credit.clone()))
            .collect(),
        parameters: settings.clone(),
        pelvis: model.pelvis.clone(),
        scale: [model.legs[0].scale.clone(), model.legs[1].scale.clone()],
        wrap_radius_m: [model.legs[0].cylinder_in_thigh.radius, model.legs[1].cylinder_in_thigh.radius],
        hip_centre_in_pelvis_m: [model.legs[0].hjc_in_pelvis.into(), model.legs[1].hjc_in_pelvis.into()],
        landmarks_like_for_like: model.like_for_like.clone(),
        patella: PatellaInfo::of(settings, db, model),
        knee: KneeInfo::of(settings, db),
    };
    Ok(Results {
        time: motion.time.clone(),
        body_weight_n: bw,
        frames,
        muscles,
        forces_n: forces,
        model: info,
        kinetics_source: prep.kinetics_source.clone(),
        warnings,
        input_flags: prep.input_flags.clone(),
        detection: prep.detection.clone(),
        age_years: prep.age_years,
        gait_signals: prep.gait_signals.clone(),
    })
}

/// The poses of one leg in one frame, or the name of the first missing segment.
pub fn leg_poses(poses: &SegmentPoses, f: usize, side: Side) -> std::result::Result<LegPoses, Segment> {
    let get = |k: SegmentKind| {
        let s = Segment::new(k, side);
        poses.frames[f][s.index()].ok_or(s)
    };
    Ok(LegPoses {
        pelvis: get(SegmentKind::Pelvis)?,
        thigh: get(SegmentKind::Thigh)?,
        shank: get(SegmentKind::Shank)?,
        foot: get(SegmentKind::Foot)?,
    })
}

/// The balanced axes (row order of [`BALANCED_NAMES`]) and the joint each row belongs to.
pub fn balanced_axes(leg: &ScaledLeg, p: &LegPoses) -> [(JointKind, Vec3); BALANCED] {
    [
        (JointKind::Ankle, p.shank.vector_to_parent(&leg.ankle_axis_in_shank)),
        (JointKind::Knee, p.thigh.vector_to_parent(&leg.knee_axis_in_thigh)),
        (JointKind::Hip, p.pelvis.z()),
        (JointKind::Hip, p.pelvis.x()),
        (JointKind::Hip, p.pelvis.y()),
    ]
}

/// Fill the QP's matrix (N·m per unit activation about each balanced axis) and right-hand side,
/// each row about its joint's [`paths::balance_centre`] at knee flexion `knee_deg`: the net joint
/// load, given about the joint centre (the distal segment's origin), is carried there with its
/// force's moment, `M_c = M + (origin − c) × F` (zero but with the rolling knee).
pub fn fill_problem(leg: &ScaledLeg, p: &LegPoses, knee_deg: f64, lines: &[MuscleLines], loads: &[JointLoad; 3], problem: &mut QpProblem) {
    let n = leg.muscles.len();
    let axes = balanced_axes(leg, p);
    // Joint by joint: a muscle's moment arm about the joint's centre is computed once for all of
    // the joint's rows (the hip has three).
    let mut k = 0;
    while k < BALANCED {
        let joint = axes[k].0;
        let rows = axes[k..].iter().take_while(|(j, _)| *j == joint).count();
        let c = paths::balance_centre(leg, p, knee_deg, joint);
        let block = &mut problem.a[k * n..(k + rows) * n];
        for (i, (m, l)) in leg.muscles.iter().zip(lines).enumerate() {
            match &l.joints[joint.index()] {
                Some(line) => {
                    let arm = line.moment_arm(&c);
                    for (r, (_, axis)) in axes[k..k + rows].iter().enumerate() {
                        block[r * n + i] = m.f_max_n * arm.dot(axis);
                    }
                }
                None => {
                    for r in 0..rows {
                        block[r * n + i] = 0.0;
                    }
                }
            }
        }
        let load = &loads[joint.index()];
        let moment = load.moment + (p.joint_centre(joint) - c).cross(&load.force);
        for (r, (_, axis)) in axes[k..k + rows].iter().enumerate() {
            problem.b[k + r] = moment.dot(axis);
        }
        k += rows;
    }
}

/// Frame `f` of one leg: its lines of action, the QP with the activation bounds its state
/// carries from the previous frame, the solve and the contact forces. Muscle forces (N) go to
/// `forces_out`; the state is updated for the next frame.
fn solve_leg_frame(inputs: &FrameInputs, leg: &ScaledLeg, st: &mut LegState, f: usize, forces_out: &mut [f64]) -> LegFrame {
    let FrameInputs { poses, kinetics, settings, body_weight_n: bw, up_step, down_step, db } = *inputs;
    let side = leg.side;
    let loads = kinetics.frames[f][side.index()];
    let p = match leg_poses(poses, f, side) {
        Ok(p) => p,
        Err(seg) => {
            st.prev_q = None;
            return LegFrame::skipped(format!("{seg} pose missing (fewer than 3 tracking markers in this frame)"), None);
        }
    };
    let angles = anatomical::joint_angles(&p.pelvis, &p.thigh, &p.shank, &p.foot);
    let loads = match loads {
        [Some(h), Some(k), Some(a)] => [h, k, a],
        _ => {
            st.prev_q = None;
            let missing: Vec<&str> = JointKind::ALL.iter().filter(|j| loads[j.index()].is_none()).map(|j| j.name()).collect();
            return LegFrame::skipped(format!("no {side} {} joint kinetics in this frame", missing.join(", ")), Some(angles));
        }
    };
    let mut flags = Vec::new();
    match paths::leg_lines(leg, &p, &angles, &mut st.ws, &mut st.lines) {
        Ok(None) => {}
        Ok(Some(w)) => flags.push(format!(
            "patellar cylinder radius reduced from {:.1} to {:.1} mm for this \
             frame: the {side} {} {} lay inside it ({:.1} mm from the axis)",
            w.radius_m * 1e3,
            w.reduced_to_m * 1e3,
            db.muscles[leg.muscles[w.muscle].index].name,
            w.end,
            w.reduced_to_m / paths::REDUCED_RADIUS_FRACTION * 1e3
        )),
        Err(PathError::Degenerate { muscle }) => {
            st.prev_q = None;
            return LegFrame::skipped(
                format!("{side} {}: two consecutive path points coincide", db.muscles[leg.muscles[muscle].index].name),
                Some(angles),
            );
        }
    }
    let problem = &mut st.problem;
    fill_problem(leg, &p, angles.knee_flexion, &st.lines, &loads, problem);
    // Activation bounds from the previous frame (method.md §8), in activation units.
    match (&st.prev_q, settings.activation.enabled) {
        (Some(q), true) => {
            for ((qi, lo), hi) in q.iter().zip(problem.lower.iter_mut()).zip(problem.upper.iter_mut()) {
                *hi = (qi + up_step * (1.0 - qi)).clamp(0.0, 1.0);
                *lo = (qi - down_step * qi).clamp(0.0, 1.0);
            }
        }
        _ => {
            problem.lower.fill(0.0);
            problem.upper.fill(1.0);
        }
    }
    let sol = st.solver.solve(problem, &settings.solver);
    let mut balanced_moments_nm = [f64::NAN; BALANCED];
    balanced_moments_nm.copy_from_slice(&problem.b);
    let status = match (&sol.failure, sol.relaxation) {
        (Some(why), _) => {
            let bad: Vec<&str> = BALANCED_NAMES.iter().zip(&problem.b).filter(|(_, b)| !b.is_finite()).map(|(n, _)| *n).collect();
            let data = match bad.len() {
                0 => String::new(),
                1 => format!("the {} moment to balance is not finite; ", bad[0]),
                _ => format!("the {} moments to balance are not finite; ", bad.join(", ")),
            };
            LegStatus::Unsolved(format!("no solver reached an optimum, even with reserve moments: {data}{why}"))
        }
        (None, Relaxation::None) => LegStatus::Exact,
        (None, Relaxation::ActivationBounds) => LegStatus::RelaxedBounds,
        (None, Relaxation::Reserve) => LegStatus::Reserve,
    };
    // An unsolved frame's fallback (q = 0, r = b) balances the moments but is no answer: its
    // forces, contact forces and reserves are not reported.
    let solved = status.solved();
    for ((out, q), m) in forces_out.iter_mut().zip(&sol.q).zip(&leg.muscles) {
        *out = if solved { q * m.f_max_n } else { f64::NAN };
    }
    let mut jcf = [ContactForce::NAN; 3];
    let mut patellofemoral_bw = f64::NAN;
    if solved {
        for j in JointKind::ALL {
            let c = contact_force_lab(&loads[j.index()].force, j.index(), forces_out, &st.lines);
            jcf[j.index()] = ContactForce::from_lab(&c, p.of(j.distal()), side, bw);
        }
        patellofemoral_bw = patellofemoral_force_lab(forces_out, &st.lines).norm() / bw;
    }
    let knee = &loads[JointKind::Knee.index()];
    let knee_axis = p.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
    let mut reserve = [f64::NAN; BALANCED];
    if solved {
        reserve.copy_from_slice(&sol.reserve);
    }
    // The next frame's activation bounds follow this one, unless reserves shaped it (their
    // heavy weight drives the helpful muscles to full activation) or it is unsolved: then they
    // restart from [0, 1], as after a skipped frame.
    st.prev_q = (sol.relaxation != Relaxation::Reserve && solved).then(|| sol.q.clone());
    LegFrame {
        status,
        hip_flexion_deg: angles.hip_flexion,
        knee_flexion_deg: angles.knee_flexion,
        ankle_dorsiflexion_deg: angles.ankle_dorsiflexion,
        jcf,
        patellofemoral_bw,
        knee_flexion_moment_bw_mm: knee.moment.dot(&knee_axis) / bw * 1000.0,
        // External = minus the internal moment; adduction and internal rotation of the tibia are
        // negative rotations about +X and +Y for the right leg, positive for the left.
        knee_adduction_moment_bw_mm: -side.sign() * knee.moment.dot(&p.shank.x()) / bw * 1000.0,
        knee_rotation_moment_bw_mm: -side.sign() * knee.moment.dot(&p.shank.y()) / bw * 1000.0,
        residual_nm: if solved { sol.residual_nm } else { f64::NAN },
        balanced_moments_nm,
        reserve_nm: reserve,
        muscles_at_capacity: solved.then(|| forces_out.iter().zip(&leg.muscles).filter(|(f, m)| at_capacity(**f, m.f_max_n)).count()),
        solver: Some(sol.solver),
        flags,
    }
}

/// The leg-frame of `side` with the most knee flexion among those `keep` accepts (the last of
/// equals), for the checks that read a trial at its deepest.
fn deepest_flexion(frames: &[[LegFrame; 2]], side: Side, keep: impl Fn(&LegFrame) -> bool) -> Option<&LegFrame> {
    frames.iter().map(|p| &p[side.index()]).filter(|l| keep(l)).max_by(|a, b| a.knee_flexion_deg.total_cmp(&b.knee_flexion_deg))
}

/// method.md §2: warn when the moments look external (a net knee FLEXOR moment at the bottom
/// of a squat or other deep knee flexion).
fn check_moment_sign(frames: &[[LegFrame; 2]], warnings: &mut Vec<String>) {
    for side in Side::BOTH {
        let deepest = deepest_flexion(frames, side, |l| l.knee_flexion_deg.is_finite() && l.knee_flexion_moment_bw_mm.is_finite());
        if let Some(l) = deepest
            && l.knee_flexion_deg > 45.0
            && l.knee_flexion_moment_bw_mm < -5.0
        {
            warnings.push(format!(
                "the {side} knee has a net FLEXOR moment ({:.0} xBW-mm) at its deepest flexion ({:.0} \
                 deg): the kinetics may be external moments; set \"moments\": \"external\" if so",
                -l.knee_flexion_moment_bw_mm, l.knee_flexion_deg
            ));
        }
    }
}

/// Knee flexion beyond which the hinge's shear is known to fall short, deg (method.md §7b: the
/// real patellar tendon tilts back past 60-80°, and the femur rolls back on the tibia).
const HINGE_SHEAR_FLEXION_DEG: f64 = 60.0;

/// A knee total force, ×BW, above which a frame's shear is read as a load (a gait cycle's swing
/// flexes the knee past 60° with a small load, and is not warned about).
const HINGE_SHEAR_LOAD_BW: f64 = 1.0;

/// method.md §7b: with the hinge knee, the AP shear of a loaded knee flexed past 60° is small
/// against the published squat values whichever the patellar mechanism; say so, with where.
fn hinge_shear_advisory(frames: &[[LegFrame; 2]], settings: &Settings) -> Option<String> {
    if settings.knee != KneeKinematics::Hinge {
        return None;
    }
    let loaded =
        |l: &LegFrame| l.status.solved() && l.knee_flexion_deg > HINGE_SHEAR_FLEXION_DEG && l.knee_jcf().total() >= HINGE_SHEAR_LOAD_BW;
    let sides: Vec<String> = Side::BOTH
        .into_iter()
        .filter_map(|side| {
            deepest_flexion(frames, side, loaded).map(|l| format!("{side} {:.0}° at {:.1} xBW", l.knee_flexion_deg, l.knee_jcf().total()))
        })
        .collect();
    (!sides.is_empty()).then(|| {
        format!(
            "knee shear: the knee is loaded beyond {HINGE_SHEAR_FLEXION_DEG:.0}° of flexion ({}); there the hinge knee \
             (settings.knee \"hinge\", no femoral rollback) gives less anterior-posterior shear than published squats \
             (AP / compression 0.54-0.66 at depth); knee \"rolling\" models the rollback (method.md §7b)",
            sides.join(", ")
        )
    })
}

/// The settings a run's caller overrides beside the description: the CLI's `run --solver`, the
/// page's model choices. [`Overrides::apply`] is the one place they meet the
/// description's settings, and checks the result.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `settings.solver.solver` (the CLI's `--solver`).
    pub solver: Option<SolverKind>,
    /// `settings.cost_function` (the page's criterion).
    pub cost_function: Option<CostFunction>,
    /// `settings.muscle_strength` (the CLI's `--muscle-strength`, the page's strength set).
    pub muscle_strength: Option<String>,
    /// `settings.patella` (the page's patellar mechanism).
    pub patella: Option<PatellaMechanism>,
    /// `settings.patellar_force_ratio` (the page's ligament force ratio).
    pub patellar_force_ratio: Option<PatellarForceRatio>,
    /// `settings.knee` (the page's knee kinematics).
    pub knee: Option<KneeKinematics>,
}

impl Overrides {
    /// `settings` with these overrides, checked for the run with database `db`
    /// ([`Settings::validate`], then [`Database::check_strength_set`]).
    pub fn apply(&self, settings: &Settings, db: &Database) -> Result<Settings> {
        let mut s = settings.clone();
        if let Some(k) = self.solver {
            s.solver.solver = k;
        }
        if let Some(c) = self.cost_function {
            s.cost_function = c;
        }
        if let Some(m) = &self.muscle_strength {
            s.muscle_strength = m.clone();
        }
        if let Some(p) = self.patella {
            s.patella = p;
        }
        if let Some(r) = self.patellar_force_ratio {
            s.patellar_force_ratio = r;
        }
        if let Some(k) = self.knee {
            s.knee = k;
        }
        s.validate()?;
        db.check_strength_set(&s.muscle_strength)?;
        Ok(s)
    }
}
