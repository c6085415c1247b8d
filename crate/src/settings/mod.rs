//! Every model parameter, named, documented and changeable (docs/method.md: every default is a
//! named, documented, user-changeable parameter). A description file can override any of them
//! under `"settings"`; the CLI overrides the solver. `summary.json` lists the values in force.
//!
//! Every numeric setting has an allowed range, given in its documentation and checked by
//! [`Settings::validate`] wherever settings enter: after a description is read, after the CLI's
//! or the page's overrides, and again by [`crate::pipeline::prepare`] for library callers. The
//! message names the field as a description writes it, the value and the range:
//! `settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²`.

//!
//! The settings are plain data and this module is a leaf of the pipeline: the types of every
//! stage's settings live here (one submodule per stage, re-exported here) and the stage that
//! uses them gives them their behaviour, so settings never import the stages that read them.

mod analysis;
mod dynamics;
mod filter;
mod markers;
mod solver;

pub use analysis::{EMG_FILTER_HZ, EmgSettings, GaitSettings, RepetitionSettings};
pub use dynamics::{CONTACT_THRESHOLD_N, DoublePlate, MAX_ASSIGN_DISTANCE_M, PLATE_FILTER_HZ, PlateSettings, SegmentTable};
pub use filter::{Band, ButterworthSettings, CutoffConvention, check_below_nyquist};
pub use markers::{MARKER_MM, MarkerSettings};
pub use solver::{CostFunction, MAX_ITERATIONS, RESERVE_WEIGHT, SolverKind, SolverSettings, TOLERANCE_NM};

use serde::{Deserialize, Serialize};

/// How the hip joint centre is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HipCentreMethod {
    /// Harrington et al. 2007 regression from pelvic width and depth (method.md §4). Default.
    Harrington2007,
    /// Use static-trial landmarks LHJC and RHJC (for example a functional centre computed by
    /// the lab, or a known centre in a test).
    Landmarks,
    /// The database's own hip centre carried into the subject by the pelvis's per-axis scale
    /// factors (OpenSim's practice when it scales gait2392).
    ScaledDatabase,
}

impl HipCentreMethod {
    /// The name used in description files.
    pub fn name(self) -> &'static str {
        match self {
            HipCentreMethod::Harrington2007 => "harrington2007",
            HipCentreMethod::Landmarks => "landmarks",
            HipCentreMethod::ScaledDatabase => "scaled_database",
        }
    }
}

/// How each muscle's PCSA is carried from the database (adult) to the subject.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PcsaScaling {
    /// Geometric similarity: every PCSA times (subject mass / database mass)^(2/3). Robust to
    /// where skin markers sit; default (see the README's validation table).
    BodyMass,
    /// The study's rule (method.md §5): the product of the muscle's belly segment's two
    /// transverse scale factors.
    Transverse,
    /// The database's PCSA unchanged (OpenSim's practice when it scales gait2392).
    None,
}

impl PcsaScaling {
    /// The name used in description files.
    pub fn name(self) -> &'static str {
        match self {
            PcsaScaling::BodyMass => "body_mass",
            PcsaScaling::Transverse => "transverse",
            PcsaScaling::None => "none",
        }
    }
}

/// What the quadriceps pull on at the knee (method.md §7, §7b).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PatellaMechanism {
    /// The study's: the quadriceps wrap over a thigh-fixed cylinder concentric with the knee
    /// and pull the tibia at its tuberosity along the wrap's last tangent (method.md §7).
    Cylinder,
    /// A point patella on the patellar ligament: the ligament leaves the tibial tuberosity at
    /// the published patellar tendon angle for the knee's flexion and carries r(θ) times the
    /// quadriceps force to the tibia; the femur takes the rest as the patellofemoral force
    /// (method.md §7b; the database's `patella` block gives the curves and their sources).
    Tendon,
}

impl PatellaMechanism {
    /// The name used in description files.
    pub fn name(self) -> &'static str {
        match self {
            PatellaMechanism::Cylinder => "cylinder",
            PatellaMechanism::Tendon => "tendon",
        }
    }
}

/// How the tibia moves on the femur with knee flexion (README, The model, "Knee kinematics").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KneeKinematics {
    /// The study's: a hinge about the epicondylar axis through KJC; the tibia's attachments
    /// stay fixed in the shank frame and the knee's moments are balanced about KJC. Default.
    Hinge,
    /// gait2392's planar rolling knee (Yamaguchi & Zajac 1989): the tibia's attachments move
    /// in the shank frame by the tibia's translation on the femur since full extension, and the
    /// knee's flexion moment is balanced about the knee's instantaneous centre of rotation,
    /// with the net joint force's moment about that centre added (the database's
    /// `knee_kinematics` block gives both against knee flexion, with their source).
    Rolling,
}

impl KneeKinematics {
    /// The name used in description files.
    pub fn name(self) -> &'static str {
        match self {
            KneeKinematics::Hinge => "hinge",
            KneeKinematics::Rolling => "rolling",
        }
    }
}

/// The patellar ligament's share of the quadriceps force with `patella = "tendon"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PatellarForceRatio {
    /// The database's published r(θ) (`patella.force_ratio`). Default.
    Published,
    /// r = 1 at every angle: a frictionless pulley.
    Pulley,
}

impl PatellarForceRatio {
    /// The name used in description files.
    pub fn name(self) -> &'static str {
        match self {
            PatellarForceRatio::Published => "published",
            PatellarForceRatio::Pulley => "pulley",
        }
    }
}

/// Activation-dynamics bounds between frames (Pierrynowski & Morrison 1985; Edwards et al.
/// 2008; method.md §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActivationBounds {
    /// Apply the bounds (otherwise every frame uses `[0, f_max]`). Default true.
    pub enabled: bool,
    /// Activation time constant, s. Default 0.003 (the study's value). Range: more than 0 and
    /// less than 1 s (measured muscle time constants are a few to some hundred ms; 0 would
    /// divide by zero).
    pub t_up_s: f64,
    /// Deactivation time constant, s. Default 0.034 (the study's value). Range as `t_up_s`.
    pub t_down_s: f64,
}

impl Default for ActivationBounds {
    fn default() -> Self {
        ActivationBounds { enabled: true, t_up_s: 0.003, t_down_s: 0.034 }
    }
}

/// Filtering of the motion data before segment poses are built (method.md §10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MarkerFilter {
    /// Low-pass cut-off for marker trajectories, Hz; 0 turns filtering off. Default 6 Hz (the
    /// study's value). Applied to the motion trial in both the joint-kinetics and the
    /// force-plate paths, so moment arms and kinetics see the same kinematics. Range: 0, or 1
    /// to 100 Hz (gait and squat kinematics lie below about 10 Hz; below 1 Hz the motion itself
    /// is filtered away) and below the motion's Nyquist frequency (half its sampling rate).
    pub cutoff_hz: f64,
    /// Order of the Butterworth filter run once forward and once backward (zero lag). Default 2
    /// (an effective 4th-order zero-lag filter, as in Winter 2009). Range: 1 to 8 (higher
    /// orders ring and lose precision in their second-order sections).
    pub order: usize,
    /// Gaps (runs of missing samples) of at most this many frames inside a marker's
    /// trajectory are filled, before filtering, by the cubic through the two samples on each
    /// side (the line through one on each side where the trajectory has no second), and
    /// reported; longer gaps stay gaps and the frames whose segments lose their pose are
    /// flagged. Default 10 (0.1 s at 100 Hz: a marker hidden for a few frames). Range: 0 (no
    /// filling) to 100 frames.
    pub max_gap_frames: usize,
}

impl Default for MarkerFilter {
    fn default() -> Self {
        MarkerFilter { cutoff_hz: 6.0, order: 2, max_gap_frames: 10 }
    }
}

/// Inverse dynamics from force plates (method.md §10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct InverseDynamicsSettings {
    /// Segment inertial parameter table. Default Jensen 1989 (paediatric mass fractions; see
    /// [`SegmentTable`] for what comes from where).
    pub segment_table: SegmentTable,
    /// Force-plate processing: 10 Hz zero-lag low-pass, 20 N contact threshold, foot
    /// assignment within 0.20 m (see [`PlateSettings`]).
    pub plates: PlateSettings,
}

/// Settings of the study's analyses (method.md §11).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Repetition detection and normalisation.
    pub repetitions: RepetitionSettings,
    /// sEMG envelope processing.
    pub emg: EmgSettings,
    /// Gait events and cycles.
    pub gait: GaitSettings,
}

/// All model parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Maximal muscle stress σ_max, MPa: `f_max = σ_max × PCSA`. Default 1.0 (Crowninshield &
    /// Brand 1981). Range: 0.1 to 5 MPa (published values are about 0.2 to 1.5 MPa).
    pub sigma_max_mpa: f64,
    /// The database's muscle strength set whose PCSA the muscles take: `study` (each muscle's
    /// `pcsa_cm2`, Brand et al. 1982 in the default database) or one of the database's
    /// `strength_sets` (`gait2392`, `rajagopal2016` in the default database). Default
    /// [`DEFAULT_MUSCLE_STRENGTH`]. Must name a set of the database in use (checked where the
    /// database is known).
    pub muscle_strength: String,
    /// How the PCSA is scaled to the subject. Default `body_mass`; the study's `transverse` and
    /// `none` are options.
    pub pcsa_scaling: PcsaScaling,
    /// Criterion minimised per leg and frame (Glitsch & Baumann 1997): `sum_forces`,
    /// `squared_forces`, `sum_stresses`, `squared_stresses` or `cubed_stresses` (see
    /// [`CostFunction`] for how each is formulated and solved). Default `squared_stresses`, the
    /// study's (method.md §8).
    pub cost_function: CostFunction,
    /// Activation bounds between frames.
    pub activation: ActivationBounds,
    /// Patellar wrap cylinder radius as a fraction of the child's epicondylar width (LE-ME).
    /// Default 0.5 (method.md §7: an assumption that gives a wrapped knee moment arm of about
    /// 4-5 cm in an adult, not a measured value). Range: more than 0 and at most 1 (a
    /// cylinder as wide as the knee's whole width already stands far out of the femur).
    pub wrap_radius_factor: f64,
    /// What the quadriceps pull on at the knee: `cylinder` (the study's, method.md §7) or
    /// `tendon` (a patella on the patellar ligament, §7b). Default [`DEFAULT_PATELLA`] (see the
    /// README's validation table for why). `tendon` needs a database with a `patella` block
    /// (checked where the database is known).
    pub patella: PatellaMechanism,
    /// With `patella = "tendon"`: the ligament's force over the quadriceps force, `published`
    /// (the database's r(θ), default) or `pulley` (1).
    pub patellar_force_ratio: PatellarForceRatio,
    /// How the tibia moves on the femur: `hinge` (the study's, default) or `rolling`
    /// (gait2392's translating knee, balanced about its instantaneous centre). `rolling` needs
    /// a database with a `knee_kinematics` block (checked where the database is known).
    pub knee: KneeKinematics,
    /// Hip joint centre method. Default Harrington 2007. Whatever the method, the database's
    /// pelvis is mapped so that its hip centres land on this one (see
    /// [`crate::model::scaling::PelvisMap`]): bones, muscles and inverse dynamics share it.
    pub hip_centre: HipCentreMethod,
    /// Weight that keeps the pelvis map close to the pelvis's per-axis scaling where the
    /// pelvic landmarks leave it free (dimensionless: a 1 % change of a map coefficient costs
    /// as much as a landmark misfit of 1 % of the database's inter-ASIS width times the square
    /// root of this weight). Default 1. Range: 0.001 (the map practically free) to 1000 (the
    /// map practically the per-axis scaling); 0 would leave the map undetermined.
    pub pelvis_map_regularisation: f64,
    /// How the static trial's landmarks were measured: marker diameter and skin offsets (mm),
    /// each defaulting to the landmark preset's (14 mm and 5 mm at the knee and ankle for
    /// skin-marker presets, 0 for palpated ones; see [`MarkerSettings`]). Range: each 0 to
    /// 50 mm.
    pub markers: MarkerSettings,
    /// Marker filtering.
    pub marker_filter: MarkerFilter,
    /// Inverse dynamics when force plates are given.
    pub inverse_dynamics: InverseDynamicsSettings,
    /// Per-frame QP solver and fallback settings.
    pub solver: SolverSettings,
    /// Gravitational acceleration, m/s² (body weight = mass × g). Default 9.81. Range: 9.7 to
    /// 9.9 m/s² (Earth's surface gravity is 9.76 to 9.83 m/s² everywhere; 0 would give
    /// infinite ×BW values, a sign or a unit slip a wrong body weight).
    pub gravity: f64,
    /// The analyses' settings (they do not change a run's results).
    pub analysis: AnalysisSettings,
    /// Limits of the consistency checks on the input ([`crate::input::checks`]).
    pub input_checks: InputChecks,
}

/// Limits of the input consistency checks: values beyond them are physically impossible for a
/// walking or squatting subject, so the frames are flagged as input outliers (left out of the
/// peaks) or the run is flagged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputChecks {
    /// Largest displacement of a marker between two frames at 100 Hz, mm; at other rates it is
    /// scaled by 100 / rate (a marker speed of 5 m/s). Default 50. Range: 5 to 500 mm.
    pub marker_jump_mm_at_100_hz: f64,
    /// Largest joint force believed, ×BW. Default 20. Range: 2 to 100.
    pub max_force_bw: f64,
    /// Largest joint moment believed, ×BW·m. Default 10. Range: 0.5 to 100.
    pub max_moment_bw_m: f64,
    /// Largest relative difference between the stated body mass and the plates' mean vertical
    /// force over g (quiet standing, or the whole trial on the plates). Default 0.10. Range:
    /// 0.01 to 0.5.
    pub body_mass_tolerance: f64,
}

impl Default for InputChecks {
    fn default() -> Self {
        InputChecks { marker_jump_mm_at_100_hz: 50.0, max_force_bw: 20.0, max_moment_bw_m: 10.0, body_mass_tolerance: 0.10 }
    }
}

/// [`InputChecks::marker_jump_mm_at_100_hz`]'s range.
pub const MARKER_JUMP_MM: Range = Range::closed(5.0, 500.0, "mm");
/// [`InputChecks::max_force_bw`]'s range.
pub const MAX_FORCE_BW: Range = Range::closed(2.0, 100.0, "xBW");
/// [`InputChecks::max_moment_bw_m`]'s range.
pub const MAX_MOMENT_BW_M: Range = Range::closed(0.5, 100.0, "xBW·m");
/// [`InputChecks::body_mass_tolerance`]'s range.
pub const BODY_MASS_TOLERANCE: Range = Range::closed(0.01, 0.5, "");

impl InputChecks {
    /// Range-check the fields (`path` is this struct's, `settings.input_checks`).
    pub fn check(&self, path: &str) -> Result<(), String> {
        MARKER_JUMP_MM.check(&format!("{path}.marker_jump_mm_at_100_hz"), self.marker_jump_mm_at_100_hz)?;
        MAX_FORCE_BW.check(&format!("{path}.max_force_bw"), self.max_force_bw)?;
        MAX_MOMENT_BW_M.check(&format!("{path}.max_moment_bw_m"), self.max_moment_bw_m)?;
        BODY_MASS_TOLERANCE.check(&format!("{path}.body_mass_tolerance"), self.body_mass_tolerance)
    }
}

/// The strength set used unless a description chooses another (see the README's validation
/// table for why).
pub const DEFAULT_MUSCLE_STRENGTH: &str = "gait2392";

/// The patellar mechanism used unless a description chooses another (see the README's
/// validation table for why).
pub const DEFAULT_PATELLA: PatellaMechanism = PatellaMechanism::Cylinder;

impl Default for Settings {
    fn default() -> Self {
        Settings {
            sigma_max_mpa: 1.0,
            muscle_strength: DEFAULT_MUSCLE_STRENGTH.to_string(),
            pcsa_scaling: PcsaScaling::BodyMass,
            cost_function: CostFunction::SquaredStresses,
            activation: ActivationBounds::default(),
            wrap_radius_factor: 0.5,
            patella: DEFAULT_PATELLA,
            patellar_force_ratio: PatellarForceRatio::Published,
            knee: KneeKinematics::Hinge,
            hip_centre: HipCentreMethod::Harrington2007,
            pelvis_map_regularisation: 1.0,
            markers: MarkerSettings::default(),
            marker_filter: MarkerFilter::default(),
            inverse_dynamics: InverseDynamicsSettings::default(),
            solver: SolverSettings::default(),
            gravity: 9.81,
            analysis: AnalysisSettings::default(),
            input_checks: InputChecks::default(),
        }
    }
}

/// The allowed values of a numeric setting: its bounds, each inclusive or not, and its unit, for
/// the checks and their messages ([`Range::check`]). NaN and infinities are never in a range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub min: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Upper bound.
    pub max: f64,
    /// Whether `max` itself is allowed.
    pub max_inclusive: bool,
    /// Unit as messages write it (`m/s²`; empty for a plain number).
    pub unit: &'static str,
}

impl Range {
    /// `min` to `max`, both allowed.
    pub const fn closed(min: f64, max: f64, unit: &'static str) -> Range {
        Range { min, min_inclusive: true, max, max_inclusive: true, unit }
    }
    /// More than `min` and at most `max`.
    pub const fn above(min: f64, max: f64, unit: &'static str) -> Range {
        Range { min, min_inclusive: false, max, max_inclusive: true, unit }
    }
    /// More than `min` and less than `max`.
    pub const fn open(min: f64, max: f64, unit: &'static str) -> Range {
        Range { min, min_inclusive: false, max, max_inclusive: false, unit }
    }

    /// Whether `v` is allowed (never for NaN or an infinity).
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.min_inclusive { v >= self.min } else { v > self.min })
            && (if self.max_inclusive { v <= self.max } else { v < self.max })
    }

    /// The range in words: `9.7 to 9.9 m/s²`, `more than 0 and at most 1`.
    pub fn describe(&self) -> String {
        let (a, b) = (number(self.min), number(self.max));
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        match (self.min_inclusive, self.max_inclusive) {
            (true, true) => format!("{a} to {b}{unit}"),
            (false, true) => format!("more than {a} and at most {b}{unit}"),
            (false, false) => format!("more than {a} and less than {b}{unit}"),
            (true, false) => format!("at least {a} and less than {b}{unit}"),
        }
    }

    /// What is wrong with `v`: `0 is out of range; expected 9.7 to 9.9 m/s²`.
    pub fn message(&self, v: f64) -> String {
        format!("{} is out of range; expected {}", number(v), self.describe())
    }

    /// `Ok` if `v` is allowed, else the message with the field's path before it:
    /// `settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²`.
    pub fn check(&self, path: &str, v: f64) -> Result<(), String> {
        if self.contains(v) { Ok(()) } else { Err(format!("{path}: {}", self.message(v))) }
    }
}

/// A number as the range messages write it: plainly (`0.05`, `10000`), in exponent notation
/// when very small or large (`1e-12`, `1e8`).
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

/// `Ok` if the whole number `v` is within `min..=max`, else `path: v is out of range; expected
/// min to max`.
pub fn check_count(path: &str, v: usize, min: usize, max: usize) -> Result<(), String> {
    if (min..=max).contains(&v) { Ok(()) } else { Err(format!("{path}: {v} is out of range; expected {min} to {max}")) }
}

/// [`Settings::sigma_max_mpa`]'s range.
pub const SIGMA_MAX_MPA: Range = Range::closed(0.1, 5.0, "MPa");
/// [`ActivationBounds::t_up_s`]' and [`ActivationBounds::t_down_s`]' range.
pub const TIME_CONSTANT_S: Range = Range::open(0.0, 1.0, "s");
/// [`Settings::wrap_radius_factor`]'s range.
pub const WRAP_RADIUS_FACTOR: Range = Range::above(0.0, 1.0, "");
/// [`Settings::pelvis_map_regularisation`]'s range.
pub const PELVIS_MAP_REGULARISATION: Range = Range::closed(1e-3, 1e3, "");
/// [`MarkerFilter::cutoff_hz`]'s range when filtering (0 turns filtering off).
pub const MARKER_CUTOFF_HZ: Range = Range::closed(1.0, 100.0, "Hz");
/// The order of one pass of every Butterworth filter of the settings ([`MarkerFilter::order`],
/// [`crate::settings::ButterworthSettings::order`]).
pub const FILTER_ORDER: (usize, usize) = (1, 8);
/// [`Settings::gravity`]'s range.
pub const GRAVITY: Range = Range::closed(9.7, 9.9, "m/s²");

impl ActivationBounds {
    /// Range-check the fields (`path` is this struct's, `settings.activation`).
    pub fn check(&self, path: &str) -> Result<(), String> {
        TIME_CONSTANT_S.check(&format!("{path}.t_up_s"), self.t_up_s)?;
        TIME_CONSTANT_S.check(&format!("{path}.t_down_s"), self.t_down_s)
    }
}

impl MarkerFilter {
    /// Range-check the fields (`path` is this struct's, `settings.marker_filter`). The cutoff
    /// must also lie below the motion's Nyquist frequency, checked where the rate is known
    /// ([`crate::pipeline::filtered_motion`]).
    pub fn check(&self, path: &str) -> Result<(), String> {
        let c = self.cutoff_hz;
        if c != 0.0 && !MARKER_CUTOFF_HZ.contains(c) {
            return Err(format!(
                "{path}.cutoff_hz: {} is out of range; expected 0 (no filtering) or {}",
                number(c),
                MARKER_CUTOFF_HZ.describe()
            ));
        }
        check_count(&format!("{path}.order"), self.order, FILTER_ORDER.0, FILTER_ORDER.1)?;
        check_count(&format!("{path}.max_gap_frames"), self.max_gap_frames, 0, 100)
    }
}

impl Settings {
    /// The first setting out of its range, as `settings.gravity: 0 is out of range; expected
    /// 9.7 to 9.9 m/s²` (the field's path as a description writes it, the value, the range).
    /// Checks that need the data (a filter cutoff against a sampling rate) or the database (the
    /// strength set, [`crate::model::database::Database::check_strength_set`]) are made where
    /// those are known.
    pub fn check(&self) -> Result<(), String> {
        SIGMA_MAX_MPA.check("settings.sigma_max_mpa", self.sigma_max_mpa)?;
        if self.muscle_strength.trim().is_empty() {
            return Err("settings.muscle_strength: expected the name of one of the database's \
                        strength sets (such as \"study\" or \"gait2392\"), found an empty name"
                .into());
        }
        self.activation.check("settings.activation")?;
        WRAP_RADIUS_FACTOR.check("settings.wrap_radius_factor", self.wrap_radius_factor)?;
        PELVIS_MAP_REGULARISATION.check("settings.pelvis_map_regularisation", self.pelvis_map_regularisation)?;
        self.markers.check("settings.markers")?;
        self.marker_filter.check("settings.marker_filter")?;
        self.inverse_dynamics.plates.check("settings.inverse_dynamics.plates")?;
        self.solver.check("settings.solver")?;
        GRAVITY.check("settings.gravity", self.gravity)?;
        self.analysis.repetitions.check("settings.analysis.repetitions")?;
        self.analysis.emg.check("settings.analysis.emg")?;
        self.analysis.gait.check("settings.analysis.gait")?;
        self.input_checks.check("settings.input_checks")
    }

    /// [`Settings::check`] as the library's error ([`Error::Setting`](crate::Error::Setting), the
    /// same message).
    pub fn validate(&self) -> crate::Result<()> {
        self.check().map_err(crate::Error::Setting)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_in_range() {
        assert_eq!(Settings::default().check(), Ok(()));
    }

    #[test]
    fn ranges_describe_their_bounds() {
        assert_eq!(GRAVITY.message(0.0), "0 is out of range; expected 9.7 to 9.9 m/s²");
        assert_eq!(WRAP_RADIUS_FACTOR.describe(), "more than 0 and at most 1");
        assert_eq!(TIME_CONSTANT_S.describe(), "more than 0 and less than 1 s");
        assert_eq!(Range { min_inclusive: true, ..TIME_CONSTANT_S }.describe(), "at least 0 and less than 1 s");
        assert_eq!(number(1e-12), "1e-12");
        assert_eq!(number(1e8), "1e8");
        assert_eq!(number(0.05), "0.05");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
        assert!(!GRAVITY.contains(f64::NAN) && !GRAVITY.contains(f64::INFINITY) && GRAVITY.contains(9.7) && GRAVITY.contains(9.9));
        assert!(!WRAP_RADIUS_FACTOR.contains(0.0) && WRAP_RADIUS_FACTOR.contains(1.0));
    }

    #[test]
    fn the_first_bad_field_is_named() {
        let mut s = Settings { gravity: 0.0, ..Settings::default() };
        assert_eq!(s.check().unwrap_err(), "settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²");
        assert_eq!(s.validate().unwrap_err().to_string(), "settings.gravity: 0 is out of range; expected 9.7 to 9.9 m/s²");
        s.gravity = f64::NAN;
        assert_eq!(s.check().unwrap_err(), "settings.gravity: NaN is out of range; expected 9.7 to 9.9 m/s²");
        s.sigma_max_mpa = f64::INFINITY;
        assert_eq!(s.check().unwrap_err(), "settings.sigma_max_mpa: inf is out of range; expected 0.1 to 5 MPa");
    }
}
