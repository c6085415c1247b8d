//! Every model parameter, named, documented and changeable (model.md: "every default is a
//! named, documented, user-changeable parameter"). A description file can override any of them
//! under `"settings"`; the CLI overrides the solver. `summary.json` lists the values in force.

use crate::dynamics::inertia::SegmentTable;
use crate::dynamics::plates::PlateSettings;
use crate::model::landmarks::MarkerSettings;
use crate::optimise::{CostFunction, SolverSettings};
use serde::{Deserialize, Serialize};

/// How the hip joint centre is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HipCentreMethod {
    /// Harrington et al. 2007 regression from pelvic width and depth (model.md §4). Default.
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
    /// The study's rule (model.md §5): the product of the muscle's belly segment's two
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

/// Activation-dynamics bounds between frames (Pierrynowski & Morrison 1985; Edwards et al.
/// 2008; model.md §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActivationBounds {
    /// Apply the bounds (otherwise every frame uses `[0, f_max]`). Default true.
    pub enabled: bool,
    /// Activation time constant, s. Default 0.003 (the study's value).
    pub t_up_s: f64,
    /// Deactivation time constant, s. Default 0.034 (the study's value).
    pub t_down_s: f64,
}

impl Default for ActivationBounds {
    fn default() -> Self {
        ActivationBounds { enabled: true, t_up_s: 0.003, t_down_s: 0.034 }
    }
}

/// Filtering of the motion data before segment poses are built (model.md §10).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MarkerFilter {
    /// Low-pass cut-off for marker trajectories, Hz; 0 turns filtering off. Default 6 Hz (the
    /// study's value). Applied to the motion trial in both the joint-kinetics and the
    /// force-plate paths, so moment arms and kinetics see the same kinematics.
    pub cutoff_hz: f64,
    /// Order of the Butterworth filter run once forward and once backward (zero lag). Default 2
    /// (an effective 4th-order zero-lag filter, as in Winter 2009).
    pub order: usize,
}

impl Default for MarkerFilter {
    fn default() -> Self {
        MarkerFilter { cutoff_hz: 6.0, order: 2 }
    }
}

/// Inverse dynamics from force plates (model.md §10).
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

/// Settings of the study's analyses (model.md §11).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Repetition detection and normalisation.
    pub repetitions: crate::analysis::repetitions::RepetitionSettings,
    /// sEMG envelope processing.
    pub emg: crate::analysis::emg::EmgSettings,
}

/// All model parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Maximal muscle stress σ_max, MPa: `f_max = σ_max × PCSA`. Default 1.0 (Crowninshield &
    /// Brand 1981).
    pub sigma_max_mpa: f64,
    /// The database's muscle strength set whose PCSA the muscles take: `study` (each muscle's
    /// `pcsa_cm2`, Brand et al. 1982 in the default database) or one of the database's
    /// `strength_sets` (`gait2392`, `rajagopal2016` in the default database). Default
    /// [`DEFAULT_MUSCLE_STRENGTH`].
    pub muscle_strength: String,
    /// How the PCSA is scaled to the subject. Default `body_mass`; the study's `transverse` and
    /// `none` are options.
    pub pcsa_scaling: PcsaScaling,
    /// Criterion minimised per leg and frame (Glitsch & Baumann 1997): `sum_forces`,
    /// `squared_forces`, `sum_stresses`, `squared_stresses` or `cubed_stresses` (see
    /// [`CostFunction`] for how each is formulated and solved). Default `squared_stresses`, the
    /// study's (model.md §8).
    pub cost_function: CostFunction,
    /// Activation bounds between frames.
    pub activation: ActivationBounds,
    /// Patellar wrap cylinder radius as a fraction of the child's epicondylar width (LE-ME).
    /// Default 0.5 (model.md §7: an assumption that gives a wrapped knee moment arm of about
    /// 4-5 cm in an adult, not a measured value).
    pub wrap_radius_factor: f64,
    /// Hip joint centre method. Default Harrington 2007. Whatever the method, the database's
    /// pelvis is mapped so that its hip centres land on this one (see
    /// [`crate::model::scaling::PelvisMap`]): bones, muscles and inverse dynamics share it.
    pub hip_centre: HipCentreMethod,
    /// Weight that keeps the pelvis map close to the pelvis's per-axis scaling where the
    /// pelvic landmarks leave it free (dimensionless: a 1 % change of a map coefficient costs
    /// as much as a landmark misfit of 1 % of the database's inter-ASIS width times the square
    /// root of this weight). Default 1.
    pub pelvis_map_regularisation: f64,
    /// How the static trial's landmarks were measured: marker diameter and skin offsets (mm),
    /// each defaulting to the landmark preset's (14 mm and 5 mm at the knee and ankle for
    /// skin-marker presets, 0 for palpated ones; see [`MarkerSettings`]).
    pub markers: MarkerSettings,
    /// Marker filtering.
    pub marker_filter: MarkerFilter,
    /// Inverse dynamics when force plates are given.
    pub inverse_dynamics: InverseDynamicsSettings,
    /// Per-frame QP solver and fallback settings.
    pub solver: SolverSettings,
    /// Gravitational acceleration, m/s² (body weight = mass × g). Default 9.81.
    pub gravity: f64,
    /// The analyses' settings (they do not change a run's results).
    pub analysis: AnalysisSettings,
}

/// The strength set used unless a description chooses another (see the README's validation
/// table for why).
pub const DEFAULT_MUSCLE_STRENGTH: &str = "gait2392";

impl Default for Settings {
    fn default() -> Self {
        Settings {
            sigma_max_mpa: 1.0,
            muscle_strength: DEFAULT_MUSCLE_STRENGTH.to_string(),
            pcsa_scaling: PcsaScaling::BodyMass,
            cost_function: CostFunction::SquaredStresses,
            activation: ActivationBounds::default(),
            wrap_radius_factor: 0.5,
            hip_centre: HipCentreMethod::Harrington2007,
            pelvis_map_regularisation: 1.0,
            markers: MarkerSettings::default(),
            marker_filter: MarkerFilter::default(),
            inverse_dynamics: InverseDynamicsSettings::default(),
            solver: SolverSettings::default(),
            gravity: 9.81,
            analysis: AnalysisSettings::default(),
        }
    }
}
