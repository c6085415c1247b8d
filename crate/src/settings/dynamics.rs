//! Settings of the inverse dynamics: the segment inertia table and the force-plate processing
//! ([`crate::dynamics`] gives them their meaning).

use super::ButterworthSettings;
use serde::{Deserialize, Serialize};

/// Which published table of segment inertial parameters to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentTable {
    /// Paediatric, age-dependent MASS fractions after R.K. Jensen (boys 4–20 yr, the Laurentian
    /// longitudinal study), with centre-of-mass positions and radii of gyration from Dempster
    /// via Winter 2009 (Jensen's own COM and gyration regressions could not be found; see
    /// [`JENSEN_MASS_PERCENT`](crate::dynamics::inertia::JENSEN_MASS_PERCENT)). Default (method.md §10).
    ///
    /// Mass fractions are interpolated linearly in age between the tabulated ages 6, 12 and
    /// 18 yr and held at the end values outside that span (with a note). Without an age, the
    /// Winter 2009 (Dempster, adult) mass fractions are used, with a note.
    #[default]
    Jensen1989,
    /// Dempster (1955) via D.A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed.
    /// (Wiley, 2009), Table 4.1: mass fraction, COM from the proximal end, radius of gyration
    /// about the COM. Winter gives no longitudinal radius of gyration: `k_long` is taken from
    /// de Leva 1996 (male) and said so.
    Winter2009,
    /// P. de Leva, Adjustments to Zatsiorsky–Seluyanov's segment inertia parameters,
    /// J Biomech 29:1223–1230 (1996), Table 4, males (young adult athletes).
    DeLeva1996Male,
    /// de Leva 1996, Table 4, females.
    DeLeva1996Female,
}

/// What to do when one foot is assigned two plates at the same frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DoublePlate {
    /// Sum the loads and warn. Default.
    #[default]
    SumAndWarn,
    /// Fail with an error naming the foot, plates and time.
    Error,
}

/// Force-plate processing settings; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlateSettings {
    /// Low-pass filter of force and moment channels. Default 2nd order per pass, 10 Hz. Range:
    /// order 1 to 8, frequencies 1 to 500 Hz ([`PLATE_FILTER_HZ`]) and below the plates'
    /// Nyquist frequency.
    pub filter: ButterworthSettings,
    /// Vertical force below which a plate gives no force, N. Default 20 N. Range: 1 to 200 N
    /// ([`CONTACT_THRESHOLD_N`]: below 1 N plate noise counts as contact and the COP, force
    /// over force, is noise; 200 N is over half a small child's body weight).
    pub contact_threshold_n: f64,
    /// Largest mean horizontal COP-to-foot distance for an assignment, m. Default 0.20 m.
    /// Range: more than 0 and at most 1 m ([`MAX_ASSIGN_DISTANCE_M`]: farther than a leg's
    /// length the plate cannot be under that foot).
    pub max_assign_distance_m: f64,
    /// Two plates under one foot at once. Default [`DoublePlate::SumAndWarn`].
    pub double_plate: DoublePlate,
}

impl Default for PlateSettings {
    fn default() -> Self {
        PlateSettings {
            filter: ButterworthSettings::force_plates(),
            contact_threshold_n: 20.0,
            max_assign_distance_m: 0.20,
            double_plate: DoublePlate::SumAndWarn,
        }
    }
}

/// [`PlateSettings::filter`]'s frequency range: force content of human movement lies below
/// some tens of Hz (impacts reach a few hundred).
pub const PLATE_FILTER_HZ: crate::settings::Range = crate::settings::Range::closed(1.0, 500.0, "Hz");
/// [`PlateSettings::contact_threshold_n`]'s range.
pub const CONTACT_THRESHOLD_N: crate::settings::Range = crate::settings::Range::closed(1.0, 200.0, "N");
/// [`PlateSettings::max_assign_distance_m`]'s range.
pub const MAX_ASSIGN_DISTANCE_M: crate::settings::Range = crate::settings::Range::above(0.0, 1.0, "m");

impl PlateSettings {
    /// Range-check the fields (`path` is this struct's, `settings.inverse_dynamics.plates`); the
    /// filter against the plates' rate is checked when they are processed.
    pub fn check(&self, path: &str) -> std::result::Result<(), String> {
        self.filter.check(&format!("{path}.filter"), PLATE_FILTER_HZ)?;
        CONTACT_THRESHOLD_N.check(&format!("{path}.contact_threshold_n"), self.contact_threshold_n)?;
        MAX_ASSIGN_DISTANCE_M.check(&format!("{path}.max_assign_distance_m"), self.max_assign_distance_m)
    }
}
