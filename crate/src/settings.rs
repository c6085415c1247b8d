//! Every model parameter, named, documented and changeable (model.md: "every default is a
//! named, documented, user-changeable parameter"). A description file can override any of them
//! under `"settings"`; the CLI overrides the solver. `summary.json` lists the values in force.

use crate::dynamics::inertia::SegmentTable;
use crate::dynamics::plates::PlateSettings;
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
    /// Hip joint centre method. Default Harrington 2007.
    pub hip_centre: HipCentreMethod,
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

impl Default for Settings {
    fn default() -> Self {
        Settings {
            sigma_max_mpa: 1.0,
            cost_function: CostFunction::SquaredStresses,
            activation: ActivationBounds::default(),
            wrap_radius_factor: 0.5,
            hip_centre: HipCentreMethod::Harrington2007,
            marker_filter: MarkerFilter::default(),
            inverse_dynamics: InverseDynamicsSettings::default(),
            solver: SolverSettings::default(),
            gravity: 9.81,
            analysis: AnalysisSettings::default(),
        }
    }
}
