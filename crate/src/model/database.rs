//! The musculoskeletal database (method.md §6): a readable, diffable JSON file describing ONE right
//! leg and the pelvis in the database's own segment frames. The left leg is its mirror image
//! (z -> -z). The default database is derived from OpenSim gait2392 by the workspace's
//! converter (`kneeload-convert gait2392`, crate/convert) and embedded in the binary; `--model FILE` replaces it at run time.
//!
//! Units: metres for points, cm² for PCSA, degrees for joint-angle ranges.
//! Frames: each point is given in the frame of the segment it is fixed to (for the default
//! database the gait2392 body frames pelvis, femur_r, tibia_r, calcn_r). `reference_posture`
//! places every segment frame in the pelvis frame in one posture (gait2392 with all coordinates
//! at zero), so that landmarks of neighbouring segments (for example the epicondyles when
//! building the shank frame) can be expressed in any segment's frame.

use crate::anatomy::{JointKind, Landmark, LandmarkKind, SegmentKind, Side};
use crate::error::{Error, Result};
use crate::geom::{Mat3, Pose, Vec3, v3};
use crate::settings::Range;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The value of the `format` field of every database file.
pub const DATABASE_FORMAT: &str = "kneeload-database";
/// The database format version this build reads.
pub const DATABASE_FORMAT_VERSION: u32 = 1;

/// The default database (gait2392-derived, CC BY 3.0), embedded at build time.
pub const DEFAULT_DATABASE_JSON: &str = include_str!("../../data/gait2392-kneeload.json");
/// The file name reported in messages about the embedded default database.
pub const DEFAULT_DATABASE_NAME: &str = "gait2392-kneeload.json (built in)";

/// A whole database file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Database {
    /// Always [`DATABASE_FORMAT`].
    pub format: String,
    /// Always [`DATABASE_FORMAT_VERSION`].
    pub format_version: u32,
    /// Short name shown in the page header and summaries.
    pub name: String,
    /// Version of this database's content (not of the format).
    pub version: String,
    /// What the database is and how it was made.
    pub description: String,
    /// Credits that must travel with the data (licences).
    pub credits: Vec<String>,
    /// Always `"m"`.
    pub length_unit: String,
    /// Body mass of the person the database describes, kg (for `settings.pcsa_scaling =
    /// body_mass`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_mass_kg: Option<f64>,
    /// Pose of each segment frame in the pelvis frame, in one reference posture.
    pub reference_posture: ReferencePosture,
    /// Bony landmarks of the right leg and the pelvis, each in its segment's frame (the study's
    /// palpated landmarks, and the hip centre).
    pub landmarks: Vec<DbLandmark>,
    /// The skin-marker set whose positions on this model are known (gait2392's virtual
    /// markers), for scaling skin-marker data like for like (the method's "skin markers are not
    /// bone").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_set: Option<DbMarkerSet>,
    /// The muscle strength sets beside the study's (`study`: each muscle's `pcsa_cm2`), whose
    /// values every muscle carries in `strength`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub strength_sets: Vec<StrengthSet>,
    /// The patellar mechanism of `settings.patella = "tendon"` (method.md §7b): the
    /// patellar ligament's angle and force ratio against knee flexion, with their sources.
    /// Databases without it run only with the cylinder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patella: Option<DbPatella>,
    /// The rolling knee of `settings.knee = "rolling"`: the tibia's translation on the femur
    /// and the knee's instantaneous centre against knee flexion, with their source. Databases
    /// without it run only with the hinge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knee_kinematics: Option<DbKneeKinematics>,
    /// Muscle components of the right leg (42 in the default database).
    pub muscles: Vec<DbMuscle>,
}

/// The patellar mechanism (method.md §7b): a point patella on the patellar ligament, which
/// runs from its tibial insertion (each quadriceps component's tibial point plus
/// `ligament_insertion_offset_m`) at the published patellar tendon angle, and carries
/// `force_ratio` times the quadriceps force.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbPatella {
    /// Distance from the tibial insertion to the patella point along the ligament, m, in the
    /// database (adult); scaled by the shank's length factor.
    pub ligament_length_m: f64,
    /// Where the length comes from.
    pub ligament_length_source: String,
    /// The ligament's tibial insertion relative to each quadriceps component's tibial (shank)
    /// point, in the database's shank body frame, m: the ligament inserts there, so a what-if
    /// that moves the quadriceps' tibial attachment moves it too. Absent (files written before
    /// it existed): zero, the ligament inserting at the quadriceps' own tibial point.
    #[serde(default)]
    pub ligament_insertion_offset_m: [f64; 3],
    /// Where the offset comes from.
    #[serde(default)]
    pub ligament_insertion_source: String,
    /// The patellar tendon angle against knee flexion: rows `[knee flexion deg, angle deg]`,
    /// flexion strictly increasing; the angle is between the ligament and the shank's long axis
    /// in the shank's sagittal plane, positive when the ligament leans anteriorly from the
    /// tuberosity up to the patella. Interpolated linearly, held at the end rows beyond them.
    pub tendon_angle_deg: Vec<[f64; 2]>,
    /// Where the angle comes from.
    pub tendon_angle_source: String,
    /// The patellar ligament force over the quadriceps tendon force, r(θ): rows `[knee flexion
    /// deg, ratio]`, interpolated as the angle.
    pub force_ratio: Vec<[f64; 2]>,
    /// Where the ratio comes from.
    pub force_ratio_source: String,
}

/// A planar rolling knee (gait2392's, after Yamaguchi & Zajac 1989): how the tibia moves on the
/// femur with knee flexion, tabulated so that a hinge-tracked shank can carry it.
///
/// Both quantities are vectors in the database's shank body frame (for the default database
/// gait2392's `tibia_r` axes: X anterior, Y proximal), m, measured from the knee joint centre
/// KJC (the midpoint of the database's femoral epicondyles), which is the hinge's centre:
/// - roll: how far a tibial point has moved relative to KJC since full extension (0 deg);
/// - centre: the tibia's instantaneous centre of rotation on the femur, relative to KJC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbKneeKinematics {
    /// Rows `[knee flexion deg, roll x, roll y, centre x, centre y]`, flexion strictly
    /// increasing; interpolated linearly, held at the end rows beyond them.
    pub rows: Vec<[f64; 5]>,
    /// Where the rows come from.
    pub source: String,
}

/// [`DbKneeKinematics::rows`]' range of every roll and centre coordinate, m (gait2392's tibia
/// moves about 2 cm on the femur over 0-120 deg; a table in mm fails here).
pub const KNEE_KINEMATICS_M: Range = Range::closed(-0.1, 0.1, "m");

/// The row of an `[x, y...]` table at `x`: linear between rows, the end rows beyond them (rows
/// checked strictly increasing in x by [`Database::validate`]); NaN for a NaN `x`.
pub fn table_row<const N: usize>(rows: &[[f64; N]], x: f64) -> [f64; N] {
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    if x.is_nan() {
        return [f64::NAN; N];
    }
    if x <= first[0] {
        return first;
    }
    if x >= last[0] {
        return last;
    }
    let k = rows.partition_point(|r| r[0] <= x);
    let (a, b) = (rows[k - 1], rows[k]);
    let t = (x - a[0]) / (b[0] - a[0]);
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// The value of a `[x, y]` table at `x` ([`table_row`]'s second column).
pub fn table_value(rows: &[[f64; 2]], x: f64) -> f64 {
    table_row(rows, x)[1]
}

/// The name of the strength set every database has: each muscle's own `pcsa_cm2` (in the
/// default database, Brand et al. 1982 as the study lists them).
pub const STUDY_STRENGTH: &str = "study";

/// A muscle strength set: PCSA values (cm²) for every muscle, each with its source.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrengthSet {
    /// Name, as `settings.muscle_strength` selects it (`gait2392`).
    pub name: String,
    /// What the values are and how they were obtained.
    pub description: String,
    /// Credit that must travel with the values.
    pub credit: String,
}

/// One muscle's PCSA in a strength set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrengthValue {
    /// PCSA (or force-equivalent PCSA) of the database (adult) muscle, cm².
    pub pcsa_cm2: f64,
    /// Where the value comes from.
    pub source: String,
}

/// Where each segment frame sits in the pelvis frame in the reference posture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferencePosture {
    /// How the posture was obtained.
    pub note: String,
    /// The pelvis frame in itself (identity in the default database).
    pub pelvis: SegmentPose,
    /// The thigh frame in the pelvis frame.
    pub thigh: SegmentPose,
    /// The shank frame in the pelvis frame.
    pub shank: SegmentPose,
    /// The foot frame in the pelvis frame.
    pub foot: SegmentPose,
}

impl ReferencePosture {
    /// The pose of a segment's frame in the pelvis frame.
    pub fn pose(&self, seg: SegmentKind) -> Pose {
        let p = match seg {
            SegmentKind::Pelvis => &self.pelvis,
            SegmentKind::Thigh => &self.thigh,
            SegmentKind::Shank => &self.shank,
            SegmentKind::Foot => &self.foot,
        };
        p.frame()
    }
}

/// A rigid pose: origin (m) and rotation matrix rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentPose {
    /// Name of the source model's body frame (for example `femur_r`).
    pub source_frame: String,
    /// Origin in the pelvis frame, m.
    pub origin: [f64; 3],
    /// Rotation matrix, rows; its columns are the segment's axes in the pelvis frame.
    pub rotation: [[f64; 3]; 3],
}

impl SegmentPose {
    /// As a [`Pose`].
    pub fn frame(&self) -> Pose {
        let r = &self.rotation;
        Pose { rot: Mat3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2]), origin: v3(self.origin) }
    }
}

/// A landmark of the database.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbLandmark {
    /// Canonical name: `RLE`, `RASIS`, `LASIS`, `SACRUM`, `RHJC` ... Limb landmarks are right-side.
    pub name: String,
    /// The segment whose frame `point` is given in.
    pub segment: SegmentKind,
    /// Position, m.
    pub point: [f64; 3],
    /// Where the position comes from (marker name, or the mesh rule that located it).
    pub source: String,
}

/// A skin-marker set placed on the database's bones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbMarkerSet {
    /// Name (`gait2392`).
    pub name: String,
    /// Where the positions come from.
    pub source: String,
    /// The markers of the right leg and the pelvis. A left-limb marker is the mirror image of
    /// the right-limb marker whose name differs only in its first letter, `L` for `R`
    /// (`L.Heel` for `R.Heel`, `LHEE` for `RHEE`).
    pub markers: Vec<DbMarker>,
}

/// A virtual marker of the database's marker set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbMarker {
    /// The marker's label as a lab using this marker set names it (`R.Knee.Lat`).
    pub name: String,
    /// The segment whose frame `point` is given in.
    pub segment: SegmentKind,
    /// Position (the marker's centre), m.
    pub point: [f64; 3],
}

/// Optional muscle wrapping surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WrapSurface {
    /// The muscle runs over the patella: over the thigh-fixed cylinder through the epicondyles
    /// with `settings.patella = "cylinder"` (method.md §7), to the patella point of
    /// [`DbPatella`] with `"tendon"` (§7b).
    PatellarCylinder,
}

/// A muscle component (one line of action per leg).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbMuscle {
    /// Full name, as the study lists it (`rectus femoris`).
    pub name: String,
    /// Short label for tables and plots (`RF`).
    pub short: String,
    /// Functional group, for grouping in the page (`quadriceps`, `hamstrings` ...).
    pub group: String,
    /// Physiological cross-sectional area of the database (adult) muscle, cm².
    pub pcsa_cm2: f64,
    /// The segment whose transverse scale factors scale the PCSA.
    pub belly_segment: SegmentKind,
    /// Wrapping surface, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrap: Option<WrapSurface>,
    /// Name of the distal attachment site this component shares with others (for attachment
    /// sensitivity and what-ifs), for example `quadriceps tendon`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distal_site: Option<String>,
    /// Ordered path, origin first, insertion last.
    pub path: Vec<DbPathPoint>,
    /// Where the component's geometry comes from.
    pub source: String,
    /// The muscle's PCSA in each of the database's other strength sets (by set name).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub strength: BTreeMap<String, StrengthValue>,
}

impl DbMuscle {
    /// PCSA in strength set `set`, cm² (`study`: `pcsa_cm2`); `None` when the muscle has no value
    /// in that set.
    pub fn pcsa_in(&self, set: &str) -> Option<f64> {
        if set == STUDY_STRENGTH { Some(self.pcsa_cm2) } else { self.strength.get(set).map(|v| v.pcsa_cm2) }
    }
}

/// A point of a muscle path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbPathPoint {
    /// The segment the point is fixed to.
    pub segment: SegmentKind,
    /// Position in that segment's frame, m.
    pub point: [f64; 3],
    /// When present, the point is part of the path only while the joint angle is in range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active: Option<AngleRange>,
}

/// A joint-angle range (inclusive), degrees, in the model's clinical convention: hip and knee
/// flexion positive, ankle dorsiflexion positive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleRange {
    /// The joint whose flexion angle controls the point.
    pub joint: JointKind,
    /// Lower bound, deg.
    pub min_deg: f64,
    /// Upper bound, deg.
    pub max_deg: f64,
}

impl AngleRange {
    /// Whether `angle_deg` lies in the range.
    pub fn contains(&self, angle_deg: f64) -> bool {
        angle_deg >= self.min_deg && angle_deg <= self.max_deg
    }
}

/// `body_mass_kg`'s range, kg (as a description's `subject.mass_kg`).
pub const BODY_MASS_KG: Range = Range::closed(5.0, 250.0, "kg");
/// The range of every PCSA (`pcsa_cm2`, a strength set's values), cm²: the largest human
/// muscles (soleus, vasti) measure some tens to about 200 cm²; a value in mm² fails here.
pub const PCSA_CM2: Range = Range::above(0.0, 500.0, "cm²");
/// The range of every coordinate of a point in its segment's frame (landmarks, markers, path
/// points), m: a segment is well under 1 m long, so a point farther out (a file in mm, say) is
/// refused.
pub const POINT_COORDINATE_M: Range = Range::closed(-1.0, 1.0, "m");
/// The range of every coordinate of a segment frame's origin in the pelvis frame (reference
/// posture), m: the whole leg is under 2 m long.
pub const POSTURE_COORDINATE_M: Range = Range::closed(-2.0, 2.0, "m");
/// The range of a via point's joint-angle bounds (`active.min_deg`, `active.max_deg`), deg.
pub const JOINT_ANGLE_DEG: Range = Range::closed(-180.0, 180.0, "deg");
/// [`DbPatella::ligament_length_m`]'s range (an adult patella and ligament are about 0.1 m).
pub const LIGAMENT_LENGTH_M: Range = Range::closed(0.02, 0.3, "m");
/// The range of each coordinate of [`DbPatella::ligament_insertion_offset_m`]: the insertion
/// lies on the tuberosity, within a few centimetres of the quadriceps' tibial point.
pub const LIGAMENT_INSERTION_OFFSET_M: Range = Range::closed(-0.1, 0.1, "m");
/// [`DbPatella::tendon_angle_deg`]'s angle range.
pub const TENDON_ANGLE_DEG: Range = Range::closed(-60.0, 60.0, "deg");
/// [`DbPatella::force_ratio`]'s range (published ratios lie between about 0.4 and 1.3).
pub const FORCE_RATIO: Range = Range::closed(0.1, 3.0, "");

/// A point of a segment (m): three finite coordinates within [`POINT_COORDINATE_M`].
fn check_point(p: &[f64; 3]) -> std::result::Result<(), String> {
    if !p.iter().all(|x| x.is_finite()) {
        return Err("expected three finite numbers (m)".into());
    }
    match p.iter().find(|c| !POINT_COORDINATE_M.contains(**c)) {
        Some(c) => Err(format!(
            "a coordinate of {} is out of range; expected {} from the segment frame's origin",
            crate::settings::number(*c),
            POINT_COORDINATE_M.describe()
        )),
        None => Ok(()),
    }
}

impl Database {
    /// The embedded default database.
    pub fn default_database() -> Database {
        // The embedded file is checked by the test suite; failing here is a build defect.
        Database::from_json(DEFAULT_DATABASE_JSON, DEFAULT_DATABASE_NAME).expect("embedded default database is valid")
    }

    /// Parse and check a database file. The first bad field is reported by its JSON path and
    /// what was expected.
    pub fn from_json(text: &str, file: &str) -> Result<Database> {
        let db: Database = crate::error::parse_json(text).map_err(|p| Error::Database {
            file: file.to_string(),
            message: p.message_with_position(),
            path: p.path.unwrap_or_default(),
        })?;
        db.validate(file)?;
        Ok(db)
    }

    /// The names of the database's strength sets, `study` first.
    pub fn strength_set_names(&self) -> Vec<&str> {
        std::iter::once(STUDY_STRENGTH).chain(self.strength_sets.iter().map(|s| s.name.as_str())).collect()
    }

    /// Check that `set` is one of the database's strength sets.
    pub fn check_strength_set(&self, set: &str) -> Result<()> {
        if self.strength_set_names().contains(&set) {
            Ok(())
        } else {
            Err(Error::Setting(format!(
                "settings.muscle_strength: \"{set}\" is not a strength set of database {} (expected one of: {})",
                self.name,
                self.strength_set_names().join(", ")
            )))
        }
    }

    /// Pretty JSON, as written by the converter and the what-if "save database".
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("database serialises");
        s.push('\n');
        s
    }

    /// The database position of the skin marker a lab labels `label`, in the pelvis frame of the
    /// reference posture (m), for the subject's `side`: the marker of that name, or for a
    /// left-limb label, the mirror image of the right-limb marker named with `R` for the
    /// leading `L`. `None` when the database has no such marker.
    pub fn marker_in_pelvis(&self, label: &str) -> Option<Vec3> {
        let ms = self.marker_set.as_ref()?;
        let find = |n: &str| ms.markers.iter().find(|m| m.name == n);
        if let Some(m) = find(label) {
            return Some(self.reference_posture.pose(m.segment).point_to_parent(&v3(m.point)));
        }
        let right = label.strip_prefix('L').map(|rest| format!("R{rest}"))?;
        let m = find(&right).filter(|m| m.segment != SegmentKind::Pelvis)?;
        let p = self.reference_posture.pose(m.segment).point_to_parent(&v3(m.point));
        Some(Vec3::new(p.x, p.y, -p.z))
    }

    /// A landmark's position in its own segment's frame, m.
    pub fn landmark(&self, l: Landmark) -> Option<(SegmentKind, Vec3)> {
        let name = l.name();
        self.landmarks.iter().find(|d| d.name == name).map(|d| (d.segment, v3(d.point)))
    }

    /// Semantic checks beyond the JSON shape.
    pub fn validate(&self, file: &str) -> Result<()> {
        let err = |path: String, message: String| Error::Database { file: file.to_string(), path, message };
        if self.format != DATABASE_FORMAT {
            return Err(err("format".into(), format!("expected \"{DATABASE_FORMAT}\", found \"{}\"", self.format)));
        }
        if self.format_version != DATABASE_FORMAT_VERSION {
            return Err(err(
                "format_version".into(),
                format!(
                    "expected {DATABASE_FORMAT_VERSION}, found {} (this build reads version {DATABASE_FORMAT_VERSION})",
                    self.format_version
                ),
            ));
        }
        if let Some(m) = self.body_mass_kg
            && !BODY_MASS_KG.contains(m)
        {
            return Err(err("body_mass_kg".into(), BODY_MASS_KG.message(m)));
        }
        if self.length_unit != "m" {
            return Err(err("length_unit".into(), format!("expected \"m\", found \"{}\"", self.length_unit)));
        }
        for seg in SegmentKind::ALL {
            let f = self.reference_posture.pose(seg);
            let path = format!("reference_posture.{}", seg.name());
            if !f.origin.iter().chain(f.rot.iter()).all(|x| x.is_finite()) {
                return Err(err(path, "expected finite numbers".into()));
            }
            if let Some(c) = f.origin.iter().find(|c| !POSTURE_COORDINATE_M.contains(**c)) {
                return Err(err(format!("{path}.origin"), POSTURE_COORDINATE_M.message(*c)));
            }
            let ortho = (f.rot.transpose() * f.rot - Mat3::identity()).norm();
            if ortho > 1e-6 || (f.rot.determinant() - 1.0).abs() > 1e-6 {
                return Err(err(format!("{path}.rotation"), "expected a proper rotation matrix (orthonormal, determinant +1)".into()));
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, l) in self.landmarks.iter().enumerate() {
            let path = format!("landmarks[{i}]");
            let Some(role) = Landmark::from_name(&l.name) else {
                return Err(err(
                    format!("{path}.name"),
                    format!(
                        "\"{}\" is not a landmark name; expected one of the study's names such as RLE, RASIS, LASIS, SACRUM, RHJC",
                        l.name
                    ),
                ));
            };
            if role.side == Some(Side::Left) && role.kind.segment() != SegmentKind::Pelvis {
                return Err(err(
                    format!("{path}.name"),
                    format!("\"{}\" is a left-limb landmark; the database describes the right leg (the left is its mirror)", l.name),
                ));
            }
            let home = role.kind.segment();
            let ok_segment = l.segment == home || (role.kind == LandmarkKind::HJC && l.segment == SegmentKind::Thigh);
            if !ok_segment {
                return Err(err(format!("{path}.segment"), format!("{} is fixed to the {home}, found \"{}\"", l.name, l.segment)));
            }
            check_point(&l.point).map_err(|m| err(format!("{path}.point"), m))?;
            if !seen.insert(l.name.clone()) {
                return Err(err(format!("{path}.name"), format!("landmark {} is listed twice", l.name)));
            }
        }
        for required in ["RASIS", "LASIS", "RLE", "RME", "RLM", "RMM", "RCALC", "RMT1", "RMT5H"] {
            if !seen.contains(required) {
                return Err(err("landmarks".into(), format!("landmark {required} is required to build the segment frames and is missing")));
            }
        }
        if !(seen.contains("SACRUM") || (seen.contains("LPSIS") && seen.contains("RPSIS"))) {
            return Err(err("landmarks".into(), "the pelvis frame needs SACRUM or both LPSIS and RPSIS".into()));
        }
        if let Some(ms) = &self.marker_set {
            let mut names = std::collections::BTreeSet::new();
            for (i, m) in ms.markers.iter().enumerate() {
                let path = format!("marker_set.markers[{i}]");
                if m.name.trim().is_empty() {
                    return Err(err(format!("{path}.name"), "expected a non-empty marker name".into()));
                }
                if !names.insert(m.name.clone()) {
                    return Err(err(format!("{path}.name"), format!("marker {} is listed twice", m.name)));
                }
                check_point(&m.point).map_err(|m| err(format!("{path}.point"), m))?;
            }
        }
        if let Some(p) = &self.patella {
            if !LIGAMENT_LENGTH_M.contains(p.ligament_length_m) {
                return Err(err("patella.ligament_length_m".into(), LIGAMENT_LENGTH_M.message(p.ligament_length_m)));
            }
            for (k, v) in p.ligament_insertion_offset_m.iter().enumerate() {
                if !LIGAMENT_INSERTION_OFFSET_M.contains(*v) {
                    return Err(err(format!("patella.ligament_insertion_offset_m[{k}]"), LIGAMENT_INSERTION_OFFSET_M.message(*v)));
                }
            }
            for (name, rows, range) in
                [("tendon_angle_deg", &p.tendon_angle_deg, TENDON_ANGLE_DEG), ("force_ratio", &p.force_ratio, FORCE_RATIO)]
            {
                if rows.len() < 2 {
                    return Err(err(format!("patella.{name}"), "expected at least two rows [knee flexion deg, value]".into()));
                }
                for (i, r) in rows.iter().enumerate() {
                    let path = format!("patella.{name}[{i}]");
                    if !JOINT_ANGLE_DEG.contains(r[0]) {
                        return Err(err(format!("{path}[0]"), JOINT_ANGLE_DEG.message(r[0])));
                    }
                    if !range.contains(r[1]) {
                        return Err(err(format!("{path}[1]"), range.message(r[1])));
                    }
                    if i > 0 && r[0] <= rows[i - 1][0] {
                        return Err(err(
                            format!("{path}[0]"),
                            format!("expected knee flexion increasing row by row, found {} after {}", r[0], rows[i - 1][0]),
                        ));
                    }
                }
            }
        }
        if let Some(k) = &self.knee_kinematics {
            if k.rows.len() < 2 {
                return Err(err(
                    "knee_kinematics.rows".into(),
                    "expected at least two rows [knee flexion deg, roll x, roll y, centre x, centre y]".into(),
                ));
            }
            for (i, r) in k.rows.iter().enumerate() {
                let path = format!("knee_kinematics.rows[{i}]");
                if !JOINT_ANGLE_DEG.contains(r[0]) {
                    return Err(err(format!("{path}[0]"), JOINT_ANGLE_DEG.message(r[0])));
                }
                if let Some(c) = (1..5).find(|&c| !KNEE_KINEMATICS_M.contains(r[c])) {
                    return Err(err(format!("{path}[{c}]"), KNEE_KINEMATICS_M.message(r[c])));
                }
                if i > 0 && r[0] <= k.rows[i - 1][0] {
                    return Err(err(
                        format!("{path}[0]"),
                        format!("expected knee flexion increasing row by row, found {} after {}", r[0], k.rows[i - 1][0]),
                    ));
                }
            }
        }
        if self.muscles.is_empty() {
            return Err(err("muscles".into(), "expected at least one muscle".into()));
        }
        let mut sets = std::collections::BTreeSet::new();
        for (i, set) in self.strength_sets.iter().enumerate() {
            if set.name == STUDY_STRENGTH || set.name.trim().is_empty() || !sets.insert(set.name.clone()) {
                return Err(err(
                    format!("strength_sets[{i}].name"),
                    format!("\"{}\" is empty, listed twice or the reserved name \"{STUDY_STRENGTH}\"", set.name),
                ));
            }
        }
        for (i, m) in self.muscles.iter().enumerate() {
            for set in &sets {
                match m.strength.get(set) {
                    Some(v) if PCSA_CM2.contains(v.pcsa_cm2) => {}
                    Some(v) => return Err(err(format!("muscles[{i}].strength.{set}.pcsa_cm2"), PCSA_CM2.message(v.pcsa_cm2))),
                    None => {
                        return Err(err(
                            format!("muscles[{i}].strength"),
                            format!("muscle \"{}\" has no value for strength set \"{set}\"", m.name),
                        ));
                    }
                }
            }
            if let Some(extra) = m.strength.keys().find(|k| !sets.contains(*k)) {
                return Err(err(format!("muscles[{i}].strength.{extra}"), format!("\"{extra}\" is not listed in strength_sets")));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, m) in self.muscles.iter().enumerate() {
            let path = format!("muscles[{i}]");
            if m.name.trim().is_empty() {
                return Err(err(format!("{path}.name"), "expected a non-empty name".into()));
            }
            if !names.insert(m.name.clone()) {
                return Err(err(format!("{path}.name"), format!("muscle \"{}\" is listed twice", m.name)));
            }
            if !PCSA_CM2.contains(m.pcsa_cm2) {
                return Err(err(format!("{path}.pcsa_cm2"), PCSA_CM2.message(m.pcsa_cm2)));
            }
            if m.path.len() < 2 {
                return Err(err(format!("{path}.path"), format!("muscle \"{}\" needs at least an origin and an insertion", m.name)));
            }
            let mut last = SegmentKind::Pelvis;
            for (j, p) in m.path.iter().enumerate() {
                let pp = format!("{path}.path[{j}]");
                check_point(&p.point).map_err(|m| err(format!("{pp}.point"), m))?;
                if p.segment < last {
                    return Err(err(
                        format!("{pp}.segment"),
                        format!(
                            "muscle \"{}\": the path must run proximal to distal, but a {} point follows a {} point",
                            m.name, p.segment, last
                        ),
                    ));
                }
                last = p.segment;
                if let Some(r) = p.active {
                    if !JOINT_ANGLE_DEG.contains(r.min_deg) {
                        return Err(err(format!("{pp}.active.min_deg"), JOINT_ANGLE_DEG.message(r.min_deg)));
                    }
                    if !JOINT_ANGLE_DEG.contains(r.max_deg) {
                        return Err(err(format!("{pp}.active.max_deg"), JOINT_ANGLE_DEG.message(r.max_deg)));
                    }
                    if r.min_deg >= r.max_deg {
                        return Err(err(
                            format!("{pp}.active"),
                            format!("expected min_deg < max_deg, found {} and {}", r.min_deg, r.max_deg),
                        ));
                    }
                    if j == 0 || j + 1 == m.path.len() {
                        return Err(err(
                            format!("{pp}.active"),
                            "the origin and insertion cannot be conditional; only via points can".into(),
                        ));
                    }
                }
            }
            let first = m.path[0].segment;
            let end = m.path[m.path.len() - 1].segment;
            if first == end {
                return Err(err(
                    format!("{path}.path"),
                    format!("muscle \"{}\" starts and ends on the {first}: it crosses no joint", m.name),
                ));
            }
            if m.wrap == Some(WrapSurface::PatellarCylinder) && !(first <= SegmentKind::Thigh && end == SegmentKind::Shank) {
                return Err(err(
                    format!("{path}.wrap"),
                    format!("muscle \"{}\": the patellar cylinder needs a path from the pelvis or thigh to the shank", m.name),
                ));
            }
        }
        Ok(())
    }
}
