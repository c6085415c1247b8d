//! Settings of the skin markers: their diameter and the soft tissue under them
//! ([`crate::model::landmarks`] resolves them against a landmark preset's defaults).

use serde::{Deserialize, Serialize};

/// The marker settings of a description: each `None` takes the landmark preset's default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct MarkerSettings {
    /// Marker diameter, mm. Default 14 for the skin-marker presets (`opensim-gait2392`,
    /// `plug-in-gait`), 0 for palpated or digitised landmarks (`study`, `cast-ior`).
    pub diameter_mm: Option<f64>,
    /// Skin and soft tissue under the knee and ankle markers, mm. Default 5 for the skin-marker
    /// presets, 0 otherwise.
    pub skin_offset_mm: Option<f64>,
    /// Skin and soft tissue under the ASIS markers, mm. Default 0.
    pub asis_skin_offset_mm: Option<f64>,
}

/// The range of every [`MarkerSettings`] field: 0 to 50 mm (a 50 mm marker or 5 cm of soft
/// tissue over an epicondyle is already far beyond any lab's; the width pairs are then refused
/// as too narrow anyway).
pub const MARKER_MM: crate::settings::Range = crate::settings::Range::closed(0.0, 50.0, "mm");

impl MarkerSettings {
    /// Range-check the fields given ([`MARKER_MM`]; `path` is this struct's, `settings.markers`).
    pub fn check(&self, path: &str) -> std::result::Result<(), String> {
        for (what, v) in
            [("diameter_mm", self.diameter_mm), ("skin_offset_mm", self.skin_offset_mm), ("asis_skin_offset_mm", self.asis_skin_offset_mm)]
        {
            if let Some(v) = v {
                MARKER_MM.check(&format!("{path}.{what}"), v)?;
            }
        }
        Ok(())
    }
}
