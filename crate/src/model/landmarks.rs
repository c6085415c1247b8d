//! Which subject and database positions are compared when the database is scaled (the
//! method's "skin markers are not bone", method.md §5a): bone with bone, marker with marker.
//!
//! A marker's centre sits one marker radius plus skin and soft tissue off the bone, so a width
//! measured between two markers (knee, ankle, pelvis) is wider than the bone's. Two cases:
//!
//! - **Like for like.** When the subject's label of a landmark is a marker of the database's own
//!   marker set (gait2392's virtual markers: `R.Knee.Lat`, `L.Heel` ...), the subject's marker is
//!   compared with that virtual marker: both carry the same offset from the bone, and the
//!   database's frames are built from its virtual markers too.
//! - **Bone.** Otherwise the database's bony landmark is used, and the subject's width pairs
//!   measured on markers (epicondyles LE-ME, malleoli LM-MM, ASIS) are first brought in by one
//!   marker radius plus the skin offset at each end: the bony estimate.
//!
//! Whatever the case, the patellar cylinder's radius comes from the subject's bony epicondylar
//! width and Harrington's hip centre from the bony inter-ASIS width.

use crate::anatomy::{Landmark, LandmarkKind, Side};
use crate::error::{Error, Result};
use crate::geom::Vec3;
use crate::model::database::Database;
use crate::model::scaling::database_landmarks;
use crate::settings::MarkerSettings;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How the subject's landmarks were measured, mm. In a description: `settings.markers`; a field
/// left out takes the landmark preset's default ([`MarkerSettings::resolve`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerGeometry {
    /// Marker diameter, mm (0 for palpated or digitised landmarks).
    pub diameter_mm: f64,
    /// Skin and soft tissue between bone and marker at the epicondyles and malleoli, mm.
    pub skin_offset_mm: f64,
    /// Skin and soft tissue between bone and marker at the ASIS, mm.
    pub asis_skin_offset_mm: f64,
}

impl MarkerGeometry {
    /// Palpated or digitised landmarks: on the bone.
    pub const ON_BONE: MarkerGeometry = MarkerGeometry { diameter_mm: 0.0, skin_offset_mm: 0.0, asis_skin_offset_mm: 0.0 };
    /// Skin markers as the method's defaults describe them: 14 mm markers, 5 mm of skin and
    /// soft tissue at the knee and ankle, none counted at the ASIS.
    pub const SKIN_MARKERS: MarkerGeometry = MarkerGeometry { diameter_mm: 14.0, skin_offset_mm: 5.0, asis_skin_offset_mm: 0.0 };

    /// How far a marker on `kind` sits off the bone along its width pair, m.
    pub fn offset_m(&self, kind: LandmarkKind) -> f64 {
        let r = self.diameter_mm / 2.0;
        match kind {
            LandmarkKind::LE | LandmarkKind::ME | LandmarkKind::LM | LandmarkKind::MM => (r + self.skin_offset_mm) / 1000.0,
            LandmarkKind::ASIS => (r + self.asis_skin_offset_mm) / 1000.0,
            _ => 0.0,
        }
    }
}

impl MarkerSettings {
    /// These settings with every field left out filled in from `defaults` (the landmark
    /// preset's, [`crate::input::presets::marker_geometry`]): the values in force, as the
    /// summary lists them.
    pub fn resolved(&self, defaults: MarkerGeometry) -> MarkerSettings {
        let g = self.resolve(defaults);
        MarkerSettings {
            diameter_mm: Some(g.diameter_mm),
            skin_offset_mm: Some(g.skin_offset_mm),
            asis_skin_offset_mm: Some(g.asis_skin_offset_mm),
        }
    }

    /// The geometry in force: these settings, each field left out taken from `defaults` (the
    /// landmark preset's, [`crate::input::presets::marker_geometry`]).
    pub fn resolve(&self, defaults: MarkerGeometry) -> MarkerGeometry {
        let d = defaults;
        MarkerGeometry {
            diameter_mm: self.diameter_mm.unwrap_or(d.diameter_mm),
            skin_offset_mm: self.skin_offset_mm.unwrap_or(d.skin_offset_mm),
            asis_skin_offset_mm: self.asis_skin_offset_mm.unwrap_or(d.asis_skin_offset_mm),
        }
    }
}

/// The three width pairs measured across a bone.
const WIDTH_PAIRS: [(LandmarkKind, LandmarkKind); 2] = [(LandmarkKind::LE, LandmarkKind::ME), (LandmarkKind::LM, LandmarkKind::MM)];

/// The landmark positions a scaling compares, role by role.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkPairs {
    /// Where the subject's landmarks come from, for messages (`static trial static.txt`).
    pub label: String,
    /// The subject's positions to build frames and scale with (lab frame, m): markers where
    /// compared like for like, bony estimates otherwise.
    pub subject: BTreeMap<Landmark, Vec3>,
    /// The subject's bony estimates of every landmark (lab frame, m).
    pub subject_bone: BTreeMap<Landmark, Vec3>,
    /// The database's positions for the same roles (its pelvis frame, reference posture, m).
    pub database: BTreeMap<Landmark, Vec3>,
    /// The roles compared marker with marker, with the subject's label.
    pub like_for_like: BTreeMap<Landmark, String>,
    /// The marker geometry the bony estimates used.
    pub markers: MarkerGeometry,
}

impl LandmarkPairs {
    /// Pair the subject's static landmarks (`subject`, lab frame, m; `labels`, each role's label
    /// in the files) with the database's. The marker geometry is taken as given: the settings'
    /// values are range-checked where they enter ([`MarkerSettings::check`]).
    pub fn new(
        label: &str,
        subject: &BTreeMap<Landmark, Vec3>,
        labels: &BTreeMap<Landmark, String>,
        markers: MarkerGeometry,
        db: &Database,
    ) -> Result<LandmarkPairs> {
        let bone = bony_estimates(label, subject, &markers)?;
        let mut database = database_landmarks(db);
        let mut like = BTreeMap::new();
        let mut used = bone.clone();
        for (role, label) in labels {
            if let (Some(p), Some(raw)) = (db.marker_in_pelvis(label), subject.get(role)) {
                database.insert(*role, p);
                used.insert(*role, *raw);
                like.insert(*role, label.clone());
            }
        }
        Ok(LandmarkPairs { label: label.to_string(), subject: used, subject_bone: bone, database, like_for_like: like, markers })
    }

    /// Both sets from bony landmarks with no marker offset (palpated landmarks, or a test).
    pub fn on_bone(label: &str, subject: &BTreeMap<Landmark, Vec3>, db: &Database) -> LandmarkPairs {
        LandmarkPairs {
            label: label.to_string(),
            subject: subject.clone(),
            subject_bone: subject.clone(),
            database: database_landmarks(db),
            like_for_like: BTreeMap::new(),
            markers: MarkerGeometry::ON_BONE,
        }
    }

    /// The subject's bony epicondylar width of one side, m.
    pub fn bony_epicondylar_width_m(&self, side: Side) -> Option<f64> {
        let g = |k| self.subject_bone.get(&Landmark::new(k, side));
        Some((g(LandmarkKind::LE)? - g(LandmarkKind::ME)?).norm())
    }
}

/// The subject's landmarks with each width pair brought in by its marker offset at both ends.
/// A pair that would be left narrower than 10 mm is refused (a wrong marker size, or landmarks
/// swapped or mislabelled).
fn bony_estimates(label: &str, subject: &BTreeMap<Landmark, Vec3>, markers: &MarkerGeometry) -> Result<BTreeMap<Landmark, Vec3>> {
    let mut out = subject.clone();
    let mut pairs: Vec<(Landmark, Landmark)> =
        Side::BOTH.iter().flat_map(|&s| WIDTH_PAIRS.map(|(a, b)| (Landmark::new(a, s), Landmark::new(b, s)))).collect();
    pairs.push((Landmark::new(LandmarkKind::ASIS, Side::Left), Landmark::new(LandmarkKind::ASIS, Side::Right)));
    for (a, b) in pairs {
        let (Some(pa), Some(pb)) = (subject.get(&a), subject.get(&b)) else { continue };
        let (oa, ob) = (markers.offset_m(a.kind), markers.offset_m(b.kind));
        if oa + ob == 0.0 {
            continue;
        }
        let d = pb - pa;
        let n = d.norm();
        if n - oa - ob < 0.010 {
            return Err(Error::Data(format!(
                "{label}: {a} and {b} are {:.1} mm apart, which leaves less than 10 mm of bone once each end is brought in by its \
                 marker radius and skin offset ({:.1} + {:.1} mm, settings.markers): check the marker settings and the landmark labels",
                n * 1e3,
                oa * 1e3,
                ob * 1e3
            )));
        }
        out.insert(a, pa + d * (oa / n));
        out.insert(b, pb - d * (ob / n));
    }
    Ok(out)
}
