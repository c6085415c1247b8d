//! The converter that derives KneeLoad's default musculoskeletal database from OpenSim gait2392
//! (docs/method.md §5-§7), run by `kneeload-convert gait2392 <DIR> --out FILE`. A tool of the
//! repository, not part of the product: the product embeds the JSON this writes
//! (`crate/data/gait2392-kneeload.json`) and never reads the gait2392 files, nor links this
//! crate (nor its XML reader).
//!
//! Inputs, all in `DIR` (for example `../shared/data/gait2392`): the model
//! `gait2392_thelen2003muscle.osim` (the source of truth: joints, muscle paths), the marker set
//! `gait2392_Scale_MarkerSet.xml`, the bone meshes `Geometry/*.vtp` (for landmarks the marker
//! set lacks and for the three muscles gait2392 lacks) and `PROVENANCE.md` (the source commit,
//! carried into the credits). The output is deterministic: regenerating from the same files
//! gives the same bytes (coordinates rounded to 0.1 µm and angles to 0.001 degree, so the
//! last-bit differences of floating-point libraries cannot show).
//!
//! Frames: the database segments use gait2392's body frames: pelvis <- `pelvis`, thigh <-
//! `femur_r`, shank <- `tibia_r`, foot <- `calcn_r` (talus and toes folded into it at zero
//! subtalar and metatarsophalangeal angles).

pub mod derived;
pub mod knee;
pub mod landmarks;
pub mod markers;
pub mod muscles;
pub mod osim;
pub mod patella;
pub mod spline;
pub mod strength;
pub mod vtp;

use kneeload::anatomy::SegmentKind;
use kneeload::geom::{Mat3, Pose, Vec3};
use kneeload::model::database::{DATABASE_FORMAT, DATABASE_FORMAT_VERSION, Database, ReferencePosture, SegmentPose};
use markers::Marker;
use osim::OsimModel;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vtp::Mesh;

/// Why a conversion failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// A source file could not be read (the operating system's reason).
    #[error("cannot read {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The gait2392 files are not what the converter expects (a body, muscle, marker or mesh
    /// missing, a malformed element, a changed licence); the message names the file and the
    /// element.
    #[error("{0}")]
    Source(String),
    /// The converted database fails KneeLoad's own checks of a database.
    #[error("the converted database is not valid: {0}")]
    Invalid(kneeload::Error),
    /// `--out` cannot receive the file, or it could not be written.
    #[error("{0}")]
    Output(kneeload::Error),
}

/// The readers' and derivations' messages (each names its file and element) are source errors.
impl From<String> for ConvertError {
    fn from(message: String) -> Self {
        ConvertError::Source(message)
    }
}

/// The model file read from the gait2392 folder.
pub const OSIM_FILE: &str = "gait2392_thelen2003muscle.osim";
/// The marker set file read from the gait2392 folder.
pub const MARKER_FILE: &str = "gait2392_Scale_MarkerSet.xml";
/// The provenance note (source repository commit) read from the gait2392 folder.
pub const PROVENANCE_FILE: &str = "PROVENANCE.md";
/// The bone meshes used, in `Geometry/`.
pub const MESH_FILES: [&str; 6] = ["pelvis.vtp", "sacrum.vtp", "femur_r.vtp", "tibia_r.vtp", "fibula.vtp", "foot.vtp"];

/// gait2392 body -> database segment. Bodies folded into the foot are re-expressed in
/// `calcn_r`.
pub const SEGMENT_BODIES: [(SegmentKind, &str); 4] =
    [(SegmentKind::Pelvis, "pelvis"), (SegmentKind::Thigh, "femur_r"), (SegmentKind::Shank, "tibia_r"), (SegmentKind::Foot, "calcn_r")];
/// Bodies rigidly folded into the foot segment.
pub const FOOT_FOLDED_BODIES: [&str; 2] = ["talus_r", "toes_r"];

/// The gait2392 inputs, parsed, with every body's pose in the pelvis frame at zero coordinates.
pub struct Gait2392 {
    /// The model.
    pub model: OsimModel,
    /// The marker set.
    pub markers: Vec<Marker>,
    /// The opensim-models commit named in PROVENANCE.md.
    pub commit: String,
    /// Body name -> pose of its frame in the pelvis frame with all coordinates at 0.
    pub poses: BTreeMap<String, Pose>,
    /// Mesh file name -> mesh (in the frame of the body carrying it).
    pub meshes: BTreeMap<String, Mesh>,
}

fn read(dir: &Path, name: &str) -> Result<String, ConvertError> {
    let path = dir.join(name);
    std::fs::read_to_string(&path).map_err(|e| ConvertError::Read { path, message: e.to_string() })
}

/// Round a length (m) to 0.1 µm, far below any anatomical meaning, so that output bytes do not
/// depend on the last bits of floating-point arithmetic.
pub fn round_m(x: f64) -> f64 {
    let r = (x * 1e7).round() / 1e7;
    if r == 0.0 { 0.0 } else { r }
}

/// Round an angle to 0.001 degree: gait2392 gives its ranges in radians to 6 digits (about
/// 1e-4 degree), so whole-degree ranges come out whole (-10, not -10.000004).
pub fn round_deg(x: f64) -> f64 {
    let r = (x * 1e3).round() / 1e3;
    if r == 0.0 { 0.0 } else { r }
}

/// A point, rounded with [`round_m`], as the JSON array.
pub fn round_point(p: &Vec3) -> [f64; 3] {
    [round_m(p.x), round_m(p.y), round_m(p.z)]
}

/// A length in metres written in millimetres for notes (0.1 mm).
pub fn mm(x: f64) -> String {
    format!("{:.1}", x * 1000.0)
}

/// A point in metres written in millimetres for notes.
pub fn mm3(p: &Vec3) -> String {
    format!("({}, {}, {}) mm", mm(p.x), mm(p.y), mm(p.z))
}

impl Gait2392 {
    /// Read and parse the gait2392 folder.
    pub fn load(dir: &Path) -> Result<Gait2392, ConvertError> {
        let model = OsimModel::parse(&read(dir, OSIM_FILE)?, OSIM_FILE)?;
        let markers = markers::parse_marker_set(&read(dir, MARKER_FILE)?, MARKER_FILE)?;
        let prov = read(dir, PROVENANCE_FILE)?;
        let commit = prov
            .split(|c: char| !c.is_ascii_hexdigit())
            .find(|w| w.len() == 40)
            .ok_or_else(|| format!("{PROVENANCE_FILE}: no 40-digit source commit found"))?
            .to_string();
        // Every coordinate at 0: the reference posture (method.md §5, database.rs), where every
        // joint rotation must be zero (the segment rotations are then the offset frames').
        let zero = BTreeMap::new();
        let mut poses = BTreeMap::new();
        for body in SEGMENT_BODIES.iter().map(|(_, b)| *b).chain(FOOT_FOLDED_BODIES) {
            if !model.bodies.contains_key(body) {
                return Err(format!("{OSIM_FILE}: no body {body}").into());
            }
            if let Some(j) = model.joint_to(body)
                && let Some(ax) = j.axes.iter().find(|a| a.is_rotation() && a.function.eval(0.0).abs() > 1e-12)
            {
                return Err(format!(
                    "{OSIM_FILE}: joint {}: {} is {} rad with every coordinate at 0; the reference posture needs zero joint rotations",
                    j.name,
                    ax.name,
                    ax.function.eval(0.0)
                )
                .into());
            }
            poses.insert(body.to_string(), model.body_in(body, "pelvis", &zero).map_err(|e| format!("{OSIM_FILE}: {e}"))?);
        }
        let mut meshes = BTreeMap::new();
        for f in MESH_FILES {
            let m = Mesh::parse(&read(&dir.join("Geometry"), f)?, f)?;
            meshes.insert(f.to_string(), m);
        }
        Ok(Gait2392 { model, markers, commit, poses, meshes })
    }

    /// A body's pose in the pelvis frame at zero coordinates.
    pub fn pose(&self, body: &str) -> Result<Pose, String> {
        self.poses.get(body).copied().ok_or_else(|| format!("{OSIM_FILE}: no body {body} below the pelvis"))
    }

    /// A bone mesh by file name.
    pub fn mesh(&self, file: &str) -> Result<&Mesh, String> {
        self.meshes.get(file).ok_or_else(|| format!("mesh {file} not loaded"))
    }

    /// A marker of the marker set by name.
    pub fn marker(&self, name: &str) -> Result<&Marker, String> {
        self.markers.iter().find(|m| m.name == name).ok_or_else(|| format!("{MARKER_FILE}: no marker {name}"))
    }

    /// The database segment of a gait2392 body and a point of that body re-expressed in the
    /// segment's frame (identity except for bodies folded into the foot).
    pub fn to_segment(&self, body: &str, p: &Vec3) -> Result<(SegmentKind, Vec3), String> {
        if let Some((seg, _)) = SEGMENT_BODIES.iter().find(|(_, b)| *b == body) {
            return Ok((*seg, *p));
        }
        if FOOT_FOLDED_BODIES.contains(&body) {
            let calcn = self.pose("calcn_r")?;
            let q = calcn.point_to_local(&self.pose(body)?.point_to_parent(p));
            return Ok((SegmentKind::Foot, q));
        }
        Err(format!("body {body} is not part of the right leg's database segments"))
    }

    /// A point of `body` expressed in the frame of `target` body (reference posture).
    pub fn point_in(&self, body: &str, p: &Vec3, target: &str) -> Result<Vec3, String> {
        Ok(self.pose(target)?.point_to_local(&self.pose(body)?.point_to_parent(p)))
    }

    /// A muscle of the model.
    pub fn muscle(&self, name: &str) -> Result<&osim::OsimMuscle, String> {
        self.model.muscles.get(name).ok_or_else(|| format!("{OSIM_FILE}: no muscle {name}"))
    }

    /// The last path point of `muscle` (its insertion) in the frame of body `target`.
    pub fn last_point_in(&self, target: &str, muscle: &str) -> Result<Vec3, String> {
        let m = self.muscle(muscle)?;
        let p = m.points.last().ok_or_else(|| format!("muscle {muscle} has no points"))?;
        self.point_in(p.body(), &p.location(&BTreeMap::new()), target)
    }

    /// A fixed path point of `muscle` by index, in the frame of body `target`.
    pub fn point_of_in(&self, muscle: &str, index: usize, target: &str) -> Result<Vec3, String> {
        let m = self.muscle(muscle)?;
        let p = m.points.get(index).ok_or_else(|| format!("muscle {muscle} has no point {index}"))?;
        self.point_in(p.body(), &p.location(&BTreeMap::new()), target)
    }

    /// The metatarsophalangeal joint centre and unit axis in the foot (calcn_r) frame.
    pub fn mtp_axis_in_foot(&self) -> Result<(Vec3, Vec3), String> {
        let j = self.model.joint_of_coordinate("mtp_angle_r").ok_or_else(|| format!("{OSIM_FILE}: no mtp_angle_r coordinate"))?;
        let (ax, _) = j.rotation_of("mtp_angle_r").ok_or_else(|| format!("{OSIM_FILE}: mtp_angle_r drives no rotation"))?;
        let parent = self.pose(&j.parent_body)?;
        let calcn = self.pose("calcn_r")?;
        let to_foot = calcn.inverse().compose(&parent);
        let c = to_foot.point_to_parent(&j.parent_offset.origin);
        let a = to_foot.vector_to_parent(&j.parent_offset.vector_to_parent(&ax.axis));
        Ok((c, a))
    }
}

fn segment_pose(g: &Gait2392, seg: SegmentKind) -> Result<SegmentPose, String> {
    let body = SEGMENT_BODIES.iter().find(|(s, _)| *s == seg).map(|(_, b)| *b).unwrap_or("pelvis");
    let f = g.pose(body)?;
    let r = f.rot;
    let q = |x: f64| {
        let v = (x * 1e12).round() / 1e12;
        if v == 0.0 { 0.0 } else { v }
    };
    Ok(SegmentPose {
        source_frame: body.to_string(),
        origin: round_point(&f.origin),
        rotation: [
            [q(r[(0, 0)]), q(r[(0, 1)]), q(r[(0, 2)])],
            [q(r[(1, 0)]), q(r[(1, 1)]), q(r[(1, 2)])],
            [q(r[(2, 0)]), q(r[(2, 1)]), q(r[(2, 2)])],
        ],
    })
}

/// The author list of the model's `<credits>` (the text before "Notes:").
fn model_authors(credits: &str) -> String {
    credits.split("Notes:").next().unwrap_or(credits).trim().to_string()
}

/// Derive the default database from the gait2392 folder `dir` (see the module docs).
pub fn convert_gait2392(dir: &Path) -> Result<Database, ConvertError> {
    let g = Gait2392::load(dir)?;
    let (landmarks, keys) = landmarks::landmarks(&g)?;
    let marker_set = landmarks::marker_set(&g)?;
    let muscles = muscles::muscles(&g, &keys)?;

    let knee_t = g.pose("tibia_r")?.origin - g.pose("femur_r")?.origin;
    // Joint rotations at zero coordinates are checked to be zero when the poses are built; the
    // offset frames' orientations (X-Y-Z body-fixed) are applied whatever they are, and the
    // note says which case holds.
    let chain = ["femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"];
    let rotated: Vec<&str> = chain
        .iter()
        .filter_map(|b| g.model.joint_to(b))
        .filter(|j| (j.parent_offset.rot - Mat3::identity()).norm() > 1e-12 || (j.child_offset.rot - Mat3::identity()).norm() > 1e-12)
        .map(|j| j.name.as_str())
        .collect();
    let rotations = if rotated.is_empty() {
        "All joint rotations are zero there and every joint offset frame of the leg has zero orientation, so all segment rotations are the \
         identity."
            .to_string()
    } else {
        format!(
            "All joint rotations are zero there; the offset frame orientations of {} (X-Y-Z body-fixed) are applied.",
            rotated.join(", ")
        )
    };
    let reference_posture = ReferencePosture {
        note: format!(
            "gait2392 with every coordinate at 0 (upright, knee_angle_r = 0). Thigh at the hip_r joint location; \
             shank at the knee_r location, whose translations are SimmSpline functions of knee_angle_r evaluated \
             at 0 (femur_r to tibia_r: {}); foot (calcn_r) at the ankle_r then subtalar_r offsets. {rotations}",
            mm3(&knee_t)
        ),
        pelvis: segment_pose(&g, SegmentKind::Pelvis)?,
        thigh: segment_pose(&g, SegmentKind::Thigh)?,
        shank: segment_pose(&g, SegmentKind::Shank)?,
        foot: segment_pose(&g, SegmentKind::Foot)?,
    };
    let licence = if g.model.credits.contains("CCBY 3.0") || g.model.credits.contains("CC BY 3.0") {
        "Creative Commons Attribution 3.0 (CC BY 3.0, http://creativecommons.org/licenses/by/3.0/)"
    } else {
        return Err(ConvertError::Source(format!(
            "{OSIM_FILE}: the <credits> no longer state the CC BY 3.0 licence; check the licence before converting"
        )));
    };
    let credits = vec![
        format!(
            "Muscle paths, joint geometry, markers and bone meshes derived from the OpenSim gait2392 model ({}, {}, \
             Geometry/*.vtp; github.com/opensim-org/opensim-models commit {}) by {}: lower-extremity joint definitions and \
             muscle geometry from Delp et al. (1990) An interactive graphics-based model of the lower extremity to study \
             orthopaedic surgical procedures, IEEE Trans Biomed Eng 37:757-767; anthropometry from Anderson & Pandy (1999, \
             2001); planar knee model of Yamaguchi & Zajac (1989). Licence: {licence}. Changed by KneeLoad: re-expressed per \
             segment, quadriceps re-routed over a patellar cylinder to the tibial tuberosity, gluteal parts merged, peroneus \
             tertius omitted, three muscles and the mesh landmarks added: see each muscle's and landmark's source note.",
            OSIM_FILE,
            MARKER_FILE,
            g.commit,
            model_authors(&g.model.credits)
        ),
        "PCSA: Brand R.A., Crowninshield R.D., Wittstock C.E., Pedersen D.R., Clark C.R., van Krieken F.M. (1982) A model of lower \
         extremity muscular anatomy. J Biomech Eng 104:304-310; values as listed by the study (KneeLoad's docs/method.md §6)."
            .to_string(),
        "Patellar ligament insertion (patella.ligament_insertion_offset_m): derived from the MRI-based child model of Falisse et al. 2020 \
         (Front Hum Neurosci; subject1_MRI.osim, github.com/antoinefalisse/predictcpgait), MIT licence, Copyright (c) 2020 Antoine Falisse \
         (the licence text is crate/data/LICENSE-child-mri-model)."
            .to_string(),
    ];
    let db = Database {
        format: DATABASE_FORMAT.to_string(),
        format_version: DATABASE_FORMAT_VERSION,
        name: "gait2392 (KneeLoad default)".into(),
        version: "2.0.0".into(),
        description: format!(
            "Adult generic right leg and pelvis for KneeLoad, derived from OpenSim gait2392 (model {}) by kneeload-convert gait2392: \
             42 muscle components named as the study lists them, with Brand et al. (1982) PCSA; bony landmarks located on the \
             gait2392 bone meshes by the rules in their source notes, and the gait2392 marker set's virtual skin markers for scaling \
             skin-marker data like for like. Points in metres in the gait2392 body frames (pelvis, femur_r, tibia_r, calcn_r), \
             rounded to 0.1 µm; angle ranges in degrees (0.001 deg), hip and knee flexion and ankle dorsiflexion positive.",
            g.model.name
        ),
        credits,
        length_unit: "m".into(),
        body_mass_kg: Some((g.model.mass_kg * 1e4).round() / 1e4),
        reference_posture,
        landmarks,
        marker_set: Some(marker_set),
        strength_sets: strength::sets(&g.commit),
        patella: Some(patella::patella(&g, &keys)?),
        knee_kinematics: Some(knee::knee_kinematics(&g, &keys)?),
        muscles,
    };
    db.validate("converted gait2392").map_err(ConvertError::Invalid)?;
    Ok(db)
}

/// Convert `dir` (see [`convert_gait2392`]) and write the pretty JSON to `out_path`, which is
/// checked first and replaced only when complete ([`kneeload::output::OutputFile`]); an existing
/// file only with `force`.
pub fn write_default(dir: &Path, out_path: &Path, force: bool) -> Result<(), ConvertError> {
    let file = kneeload::output::OutputFile::check(out_path, force).map_err(ConvertError::Output)?;
    let db = convert_gait2392(dir)?;
    file.commit(db.to_json()).map_err(ConvertError::Output)
}
