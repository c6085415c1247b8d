//! Anisotropic scaling of the database to the child (Kepple et al. 1994; method.md §5, study
//! Table 2.1), and the scaled model it produces.
//!
//! Per segment and axis, factor s = (landmark distance in the child) / (the same distance in the
//! database):
//!
//! | segment | length axis | the two transverse axes |
//! |---|---|---|
//! | foot | X: CALC-MT5 | Y, Z: NT-MT5 |
//! | shank | Y: TT-MM | X, Z: LM-MM |
//! | thigh | Y: GT-LE | X, Z: ME-LE |
//! | pelvis | Y: mean of the X and Z factors | X: RPSIS-RASIS; Z: LASIS-RASIS |
//!
//! Fallbacks when the child lacks a landmark (each reported, and applied to child and database
//! alike): thigh length HJC-KJC, shank length KJC-AJC, foot length CALC-mid(MT1, MT5H), foot
//! width MT1-MT5H; pelvis X uses the mean of both sides' PSIS-ASIS distances when both sides
//! exist, one side when only one does, and SACRUM-RASIS when neither PSIS is present (a
//! KneeLoad choice: the study gives no pelvis fallback). A scaled point is
//! p_child = diag(sx, sy, sz) p_db in the segment's anatomical frame. PCSA (of the strength set
//! in force) scales by `settings.pcsa_scaling`: by (subject mass / database mass)^(2/3)
//! (default), by the product of the belly segment's two transverse factors (the study's rule),
//! or not at all.
//!
//! The pelvis is the exception (the method's "one hip centre"): its points are carried by the
//! [`PelvisMap`], an affine map fitted so that the database's hip centres land exactly on the
//! subject's, whatever method found those. The femur frame (origin at the subject's hip centre),
//! the femoral and pelvic attachments and the inverse dynamics then share one hip centre, and
//! the hip muscles keep their database relation to the joint.
//!
//! Every factor outside 0.5-2.0, and every pair of left and right factors more than 15 % apart,
//! is reported with the segment, axis, landmarks and both distances ([`ScaledModel::warnings`]).

use crate::anatomy::{Landmark, LandmarkKind, SegmentKind, Side};
use crate::error::{Error, Result};
use crate::geom::{Mat3, Pose, Vec3, mirror_z, v3};
use crate::model::anatomical::{self, LandmarkSet, Leg, Pelvis};
use crate::model::database::{AngleRange, Database};
use crate::model::knee::ScaledKnee;
use crate::model::landmarks::LandmarkPairs;
use crate::model::patella::ScaledPatella;
use crate::model::wrap::Cylinder;
use crate::settings::{KneeKinematics, PatellaMechanism, PcsaScaling, Settings};
use serde::Serialize;
use std::collections::BTreeMap;

/// Scale factors of one segment along its anatomical X, Y, Z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Factors {
    /// Along X (anterior).
    pub x: f64,
    /// Along Y (proximal).
    pub y: f64,
    /// Along Z (right).
    pub z: f64,
}

impl Factors {
    /// The factors as a vector (X, Y, Z).
    pub fn vec(&self) -> Vec3 {
        Vec3::new(self.x, self.y, self.z)
    }
    /// The product of the two transverse factors (those across the segment's length axis).
    pub fn transverse_product(&self, seg: SegmentKind) -> f64 {
        match seg {
            SegmentKind::Foot => self.y * self.z,
            _ => self.x * self.z,
        }
    }
}

/// Scale factors of the pelvis and one leg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegScale {
    /// Pelvis (shared by both legs).
    pub pelvis: Factors,
    /// Thigh.
    pub thigh: Factors,
    /// Shank.
    pub shank: Factors,
    /// Foot.
    pub foot: Factors,
    /// Fallbacks used, in words.
    pub fallbacks: Vec<String>,
    /// The distances behind the leg's factors (the pelvis's are in [`PelvisScale`]).
    pub measures: Vec<Measure>,
}

/// One scaling distance: a landmark pair measured in the subject and in the database.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measure {
    /// What it measures (`left thigh length`).
    pub name: String,
    /// The segment.
    pub segment: SegmentKind,
    /// The anatomical axes it scales (`Y`, `X and Z` ...).
    pub axes: &'static str,
    /// The landmark pair (`GT-LE`, or the fallback's `HJC-KJC`).
    pub pair: String,
    /// The distance in the subject, mm.
    pub subject_mm: f64,
    /// The same distance in the database, mm.
    pub database_mm: f64,
}

impl Measure {
    /// Subject over database.
    pub fn factor(&self) -> f64 {
        self.subject_mm / self.database_mm
    }
}

/// The pelvis's scaling: its per-axis factors and the map that carries its points.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PelvisScale {
    /// Per-axis factors (Table 2.1).
    pub factors: Factors,
    /// The map's linear part, rows (dimensionless; `diag(factors)` when the hip centres need no
    /// correction).
    pub map_linear: [[f64; 3]; 3],
    /// The map's offset, mm (pelvis anatomical frame).
    pub map_offset_mm: [f64; 3],
    /// RMS distance between the subject's pelvic landmarks and the database's carried by the
    /// map, mm.
    pub landmark_rms_mm: f64,
    /// How far the per-axis factors alone would have put the database's hip centres from the
    /// subject's, mm, left then right: the correction the map makes.
    pub hip_centre_correction_mm: [f64; 2],
    /// The distances behind the factors.
    pub measures: Vec<Measure>,
    /// Fallbacks used, in words.
    pub fallbacks: Vec<String>,
}

/// The affine map of the database's pelvis onto the subject's, in the two pelvis anatomical
/// frames: `p_subject = linear · p_database + offset` (m). Fitted so that the database's two hip
/// centres land exactly on the subject's (constraints) and the pelvic landmarks both have (ASIS,
/// PSIS, sacrum) in least squares, with a weight keeping `linear` near the per-axis scaling
/// `diag(sx, sy, sz)` where the landmarks leave it free. Attachments near the hip centre
/// move with it, those near the landmarks stay with them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PelvisMap {
    /// Linear part.
    pub linear: Mat3,
    /// Offset, m.
    pub offset: Vec3,
}

impl PelvisMap {
    /// A database point (pelvis anatomical frame) in the subject's pelvis anatomical frame, m.
    #[inline]
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        self.linear * p + self.offset
    }

    /// Fit the map: `landmarks` are (database, subject) pairs, `hip_centres` the two (database,
    /// subject) hip-centre pairs the map must honour exactly, `weight` (m²) the cost per unit
    /// squared deviation of a coefficient of `linear` from `diag(scale)`. `None` when the system
    /// is singular (the two database hip centres coincide).
    pub fn fit(scale: &Factors, landmarks: &[(Vec3, Vec3)], hip_centres: &[(Vec3, Vec3); 2], weight: f64) -> Option<PelvisMap> {
        use nalgebra::{SMatrix, SVector};
        // The rows of the map are independent problems: row c maps p to q_c.
        let mut linear = Mat3::zeros();
        let mut offset = Vec3::zeros();
        let s = scale.vec();
        for c in 0..3 {
            let mut k = SMatrix::<f64, 6, 6>::zeros();
            let mut rhs = SVector::<f64, 6>::zeros();
            for (p, q) in landmarks {
                let row = [p.x, p.y, p.z, 1.0];
                for i in 0..4 {
                    for j in 0..4 {
                        k[(i, j)] += row[i] * row[j];
                    }
                    rhs[i] += row[i] * q[c];
                }
            }
            for i in 0..3 {
                k[(i, i)] += weight;
            }
            rhs[c] += weight * s[c];
            for (r, (h, target)) in hip_centres.iter().enumerate() {
                let row = [h.x, h.y, h.z, 1.0];
                for (i, v) in row.iter().enumerate() {
                    k[(4 + r, i)] = *v;
                    k[(i, 4 + r)] = *v;
                }
                rhs[4 + r] = target[c];
            }
            let u = k.lu().solve(&rhs)?;
            if !u.iter().all(|v| v.is_finite()) {
                return None;
            }
            for j in 0..3 {
                linear[(c, j)] = u[j];
            }
            offset[c] = u[3];
        }
        Some(PelvisMap { linear, offset })
    }
}

impl LegScale {
    /// The factors of a segment.
    pub fn of(&self, seg: SegmentKind) -> &Factors {
        match seg {
            SegmentKind::Pelvis => &self.pelvis,
            SegmentKind::Thigh => &self.thigh,
            SegmentKind::Shank => &self.shank,
            SegmentKind::Foot => &self.foot,
        }
    }
}

/// A point of a scaled muscle path, in the child's anatomical frame of its segment.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledPoint {
    /// Its segment.
    pub segment: SegmentKind,
    /// Position in that segment's anatomical frame, m.
    pub local: Vec3,
    /// Joint-angle range in which the point is part of the path.
    pub active: Option<AngleRange>,
}

/// One scaled muscle component of one leg.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledMuscle {
    /// Index in the database.
    pub index: usize,
    /// Scaled PCSA, cm².
    pub pcsa_cm2: f64,
    /// Maximal force σ_max × PCSA, N.
    pub f_max_n: f64,
    /// Whether the path wraps over the patellar cylinder.
    pub wraps: bool,
    /// The path, origin first.
    pub points: Vec<ScaledPoint>,
}

/// One scaled leg: everything fixed in segment frames that the per-frame computation needs.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledLeg {
    /// Which leg.
    pub side: Side,
    /// The leg's anatomical frames in the static trial (lab).
    pub static_frames: Leg,
    /// Muscles in database order.
    pub muscles: Vec<ScaledMuscle>,
    /// Hip centre in the pelvis anatomical frame, m.
    pub hjc_in_pelvis: Vec3,
    /// Knee flexion axis in the thigh frame (unit).
    pub knee_axis_in_thigh: Vec3,
    /// Ankle flexion axis in the shank frame (unit).
    pub ankle_axis_in_shank: Vec3,
    /// The patellar cylinder in the thigh frame (what the quadriceps wrap over with
    /// `settings.patella = "cylinder"`).
    pub cylinder_in_thigh: Cylinder,
    /// The patellar mechanism with `settings.patella = "tendon"`; `None` with the cylinder.
    pub patella: Option<ScaledPatella>,
    /// The rolling knee with `settings.knee = "rolling"`; `None` with the hinge.
    pub knee: Option<ScaledKnee>,
    /// Scale factors used.
    pub scale: LegScale,
}

/// A hip-centre correction by the pelvis map beyond this, mm, is reported: the hip centre method
/// and the database's pelvis then disagree by more than a regression's typical error
/// (Harrington et al. 2007 report errors up to 26-31 mm).
pub const PELVIS_CORRECTION_WARNING_MM: f64 = 20.0;

/// The database scaled to the child.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledModel {
    /// The pelvis anatomical frame in the static trial (lab).
    pub static_pelvis: Pelvis,
    /// The pelvis's factors and map, for the summary.
    pub pelvis: PelvisScale,
    /// The map carrying the database's pelvic points into the subject's pelvis frame.
    pub pelvis_map: PelvisMap,
    /// The database's anatomical frames the scaling used (pelvis, thigh, shank, foot; in its
    /// pelvis frame): built from its bony landmarks, or from its virtual markers for the roles
    /// compared like for like.
    pub database_frames: [Pose; 4],
    /// Left, right.
    pub legs: [ScaledLeg; 2],
    /// Scaling warnings: factors outside 0.5-2.0 and left-right differences over 15 %, each
    /// naming the segment, axis, landmarks and both distances.
    pub warnings: Vec<String>,
    /// The landmark roles compared with the database's own marker set, like for like
    /// (`LLE = L.Knee.Lat`); the others were compared with its bony landmarks.
    pub like_for_like: Vec<String>,
}

/// The database's landmarks in its pelvis frame (reference posture). Limb landmarks are the
/// right leg's; the left leg's are their mirror images.
pub fn database_landmarks(db: &Database) -> BTreeMap<Landmark, Vec3> {
    let mut m = BTreeMap::new();
    for l in &db.landmarks {
        if let Some(role) = Landmark::from_name(&l.name) {
            let p = db.reference_posture.pose(l.segment).point_to_parent(&v3(l.point));
            m.insert(role, p);
            if (role.kind.segment() != SegmentKind::Pelvis || role.kind == LandmarkKind::HJC)
                && let Some(Side::Right) = role.side
            {
                m.entry(Landmark::new(role.kind, Side::Left)).or_insert(mirror_z(&p));
            }
        }
    }
    // A one-sided pelvis landmark gets its mirror (the database pelvis frame is sagittally symmetric).
    for k in [LandmarkKind::ASIS, LandmarkKind::PSIS] {
        for (a, b) in [(Side::Right, Side::Left), (Side::Left, Side::Right)] {
            if let Some(p) = m.get(&Landmark::new(k, a)).copied() {
                m.entry(Landmark::new(k, b)).or_insert(mirror_z(&p));
            }
        }
    }
    m
}

/// The database's own hip centre when it has one (gait2392's hip joint), else Harrington's.
fn database_hip_centre(set: &LandmarkSet) -> Result<Vec3> {
    match set.get(Landmark::new(LandmarkKind::HJC, Side::Right)) {
        Some(p) => Ok(p),
        None => {
            let pelvis = anatomical::pelvis(set)?;
            Ok(pelvis.frame.point_to_parent(&anatomical::harrington_hjc_local(&pelvis, Side::Right)))
        }
    }
}

/// The database's anatomical frames (pelvis, thigh, shank, foot, in chain order) in its pelvis
/// frame, built by the same rules as the child's.
pub fn database_frames(db: &Database) -> Result<[Pose; 4]> {
    let lm = database_landmarks(db);
    let get = |l: Landmark| lm.get(&l).copied();
    let label = format!("database {}", db.name);
    let set = LandmarkSet { label: &label, get: &get };
    let pelvis = anatomical::pelvis(&set)?;
    let leg = anatomical::leg(&set, Side::Right, database_hip_centre(&set)?)?;
    Ok([pelvis.frame, leg.thigh, leg.shank, leg.foot])
}

/// A distance between two landmark-derived points, or None.
fn dist(a: Option<Vec3>, b: Option<Vec3>) -> Option<f64> {
    Some((a? - b?).norm())
}

/// The measures of Table 2.1 for one leg (or the pelvis), choosing each pair by what the
/// subject has and computing the same pair on the database.
#[derive(Default)]
struct Measured {
    factors: Vec<f64>,
    measures: Vec<Measure>,
    fallbacks: Vec<String>,
}

/// One side's landmark lookup (subject or database) with its hip centre and leg frames.
struct Side3<'a> {
    lm: &'a LandmarkSet<'a>,
    side: Side,
    hjc: Vec3,
    leg: Option<&'a Leg>,
}

impl Side3<'_> {
    fn l(&self, k: LandmarkKind) -> Option<Vec3> {
        self.lm.get(Landmark::new(k, self.side))
    }
    fn l_side(&self, k: LandmarkKind, s: Side) -> Option<Vec3> {
        self.lm.get(Landmark::new(k, s))
    }
}

type Getter<'b> = &'b dyn Fn(&Side3) -> Option<f64>;

impl Measured {
    /// The primary pair if both the subject and the database have it, else the fallback.
    #[allow(clippy::too_many_arguments)]
    fn pick(
        &mut self,
        child: &Side3,
        db: &Side3,
        name: &str,
        segment: SegmentKind,
        axes: &'static str,
        primary: (Getter, &str),
        fallback: (Getter, &str),
    ) -> Result<()> {
        let (cv, dv, pair) = match (primary.0(child), primary.0(db)) {
            (Some(cv), Some(dv)) => (cv, dv, primary.1),
            _ => {
                self.fallbacks.push(format!("{name}: {} instead of {}", fallback.1, primary.1));
                match (fallback.0(child), fallback.0(db)) {
                    (Some(cv), Some(dv)) => (cv, dv, fallback.1),
                    _ => return Err(Error::Data(format!("{name}: neither {} nor {} can be measured", primary.1, fallback.1))),
                }
            }
        };
        if !(cv > 1e-4 && dv > 1e-4 && cv.is_finite() && dv.is_finite()) {
            return Err(Error::Data(format!(
                "{name} ({pair}): measured {:.1} mm in the subject and {:.1} mm in the database; expected positive lengths",
                cv * 1e3,
                dv * 1e3
            )));
        }
        self.factors.push(cv / dv);
        self.measures.push(Measure {
            name: name.to_string(),
            segment,
            axes,
            pair: pair.to_string(),
            subject_mm: cv * 1e3,
            database_mm: dv * 1e3,
        });
        Ok(())
    }
}

/// The pelvis's two measured factors (X depth, Z width).
fn pelvis_measures(child: &Side3, db: &Side3) -> Result<Measured> {
    use LandmarkKind::*;
    let mut m = Measured::default();
    let none: Getter = &|_| None;
    // Pelvis depth: PSIS-ASIS on the sides the child has, else SACRUM-RASIS.
    let have: Vec<Side> =
        Side::BOTH.into_iter().filter(|&sd| child.l_side(PSIS, sd).is_some() && child.l_side(ASIS, sd).is_some()).collect();
    let psis_asis = |s: &Side3| -> Option<f64> {
        let v: Vec<f64> = have.iter().filter_map(|&sd| dist(s.l_side(PSIS, sd), s.l_side(ASIS, sd))).collect();
        (!have.is_empty() && v.len() == have.len()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let desc = match have.as_slice() {
        [_, _] => "mean of LPSIS-LASIS and RPSIS-RASIS".to_string(),
        [one] => format!("{}PSIS-{}ASIS", one.letter(), one.letter()),
        _ => "PSIS-ASIS".to_string(),
    };
    let sacrum = |s: &Side3| dist(s.lm.get(Landmark::SACRUM), s.l_side(ASIS, Side::Right));
    m.pick(child, db, "pelvis depth", SegmentKind::Pelvis, "X", (&psis_asis, &desc), (&sacrum, "SACRUM-RASIS"))?;
    let width = |s: &Side3| dist(s.l_side(ASIS, Side::Left), s.l_side(ASIS, Side::Right));
    m.pick(child, db, "pelvis width", SegmentKind::Pelvis, "Z", (&width, "LASIS-RASIS"), (none, "(none)"))?;
    Ok(m)
}

/// One leg's six measured factors: foot length and width, shank length and width, thigh
/// length and width.
fn leg_measures(child: &Side3, db: &Side3) -> Result<Measured> {
    use LandmarkKind::*;
    let side = child.side;
    let mut m = Measured::default();
    let kjc = |s: &Side3| s.leg.map(|l| l.shank.origin);
    let ajc = |s: &Side3| s.leg.map(|l| l.foot.origin);
    let n = |what: &str| format!("{side} {what}");
    m.pick(
        child,
        db,
        &n("foot length"),
        SegmentKind::Foot,
        "X",
        (&|s| dist(s.l(CALC), s.l(MT5)), "CALC-MT5"),
        (&|s| dist(s.l(CALC), Some((s.l(MT1)? + s.l(MT5H)?) / 2.0)), "CALC-mid(MT1, MT5H)"),
    )?;
    m.pick(
        child,
        db,
        &n("foot width"),
        SegmentKind::Foot,
        "Y and Z",
        (&|s| dist(s.l(NT), s.l(MT5)), "NT-MT5"),
        (&|s| dist(s.l(MT1), s.l(MT5H)), "MT1-MT5H"),
    )?;
    m.pick(
        child,
        db,
        &n("shank length"),
        SegmentKind::Shank,
        "Y",
        (&|s| dist(s.l(TT), s.l(MM)), "TT-MM"),
        (&|s| dist(kjc(s), ajc(s)), "KJC-AJC"),
    )?;
    let malleolar = |s: &Side3| dist(s.l(LM), s.l(MM));
    m.pick(child, db, &n("shank width"), SegmentKind::Shank, "X and Z", (&malleolar, "LM-MM"), (&malleolar, "LM-MM"))?;
    m.pick(
        child,
        db,
        &n("thigh length"),
        SegmentKind::Thigh,
        "Y",
        (&|s| dist(s.l(GT), s.l(LE)), "GT-LE"),
        (&|s| dist(Some(s.hjc), kjc(s)), "HJC-KJC"),
    )?;
    let epicondylar = |s: &Side3| dist(s.l(ME), s.l(LE));
    m.pick(child, db, &n("thigh width"), SegmentKind::Thigh, "X and Z", (&epicondylar, "ME-LE"), (&epicondylar, "ME-LE"))?;
    Ok(m)
}

/// Plausibility of the factors (the method's §5a): outside 0.5-2.0, or left and right more
/// than 15 % apart.
fn factor_warnings(pelvis: &[Measure], legs: [&[Measure]; 2]) -> Vec<String> {
    let mut w = Vec::new();
    let describe =
        |m: &Measure| format!("{} measures {:.1} mm in the subject and {:.1} mm in the database", m.pair, m.subject_mm, m.database_mm);
    for m in pelvis.iter().chain(legs[0]).chain(legs[1]) {
        let f = m.factor();
        if !(0.5..=2.0).contains(&f) {
            w.push(format!("scaling: {} ({}, axis {}) factor {f:.2} is outside 0.5-2.0: {}", m.name, m.segment, m.axes, describe(m)));
        }
    }
    for (l, r) in legs[0].iter().zip(legs[1]) {
        let (fl, fr) = (l.factor(), r.factor());
        if (fl - fr).abs() > 0.15 * fl.min(fr) {
            let what = l.name.trim_start_matches("left ");
            w.push(format!(
                "scaling: {what} ({}, axis {}) differs left to right by more than 15 %: left {fl:.2} ({}), right {fr:.2} ({})",
                l.segment,
                l.axes,
                describe(l),
                describe(r)
            ));
        }
    }
    w
}

/// Build the scaled model of a child of `mass_kg` from its static-trial landmarks paired with
/// the database's ([`LandmarkPairs`]: lab frame and database pelvis frame).
pub fn scale_model(pairs: &LandmarkPairs, mass_kg: f64, db: &Database, settings: &Settings) -> Result<ScaledModel> {
    use LandmarkKind::*;
    db.check_strength_set(&settings.muscle_strength)?;
    let mass_factor = match settings.pcsa_scaling {
        PcsaScaling::BodyMass => {
            let m_db = db.body_mass_kg.ok_or_else(|| {
                Error::Setting(format!(
                    "settings.pcsa_scaling = body_mass needs the database's body mass, and database \
                     {} has no body_mass_kg: add it, or set pcsa_scaling to transverse or none",
                    db.name
                ))
            })?;
            (mass_kg / m_db).powf(2.0 / 3.0)
        }
        _ => 1.0,
    };
    let child_get = |l: Landmark| pairs.subject.get(&l).copied();
    let child = &LandmarkSet { label: &pairs.label, get: &child_get };
    let bone_get = |l: Landmark| pairs.subject_bone.get(&l).copied();
    let bone = LandmarkSet { label: &pairs.label, get: &bone_get };
    let db_get = |l: Landmark| pairs.database.get(&l).copied();
    let db_label = if pairs.like_for_like.is_empty() {
        format!("database {}", db.name)
    } else {
        format!("database {} (with its marker set)", db.name)
    };
    let db_set = LandmarkSet { label: &db_label, get: &db_get };
    let db_pelvis_frame = anatomical::pelvis(&db_set)?.frame;
    let db_hjc = database_hip_centre(&db_set)?;
    let db_leg = anatomical::leg(&db_set, Side::Right, db_hjc)?;
    let db_frames = [db_pelvis_frame, db_leg.thigh, db_leg.shank, db_leg.foot];
    let db_frame = |seg: SegmentKind| db_frames[seg.chain_index()];

    let pelvis = anatomical::pelvis(child)?;
    // Harrington's regression takes the bony pelvic width and depth (its landmarks were located
    // on MRI), in the frame the scaling uses.
    let bone_pelvis = anatomical::pelvis(&bone)?;
    let regression_pelvis = Pelvis { frame: pelvis.frame, ..bone_pelvis };
    let pm = pelvis_measures(
        &Side3 { lm: child, side: Side::Right, hjc: Vec3::zeros(), leg: None },
        &Side3 { lm: &db_set, side: Side::Right, hjc: db_hjc, leg: None },
    )?;
    let (pelvis_x, pelvis_z) = (pm.factors[0], pm.factors[1]);
    let pelvis_factors = Factors { x: pelvis_x, y: (pelvis_x + pelvis_z) / 2.0, z: pelvis_z };

    // The hip centres, database (its pelvis anatomical frame) and subject (lab), left then right.
    let db_pelvis = db_frame(SegmentKind::Pelvis);
    let h_db_right = db_pelvis.point_to_local(&db_hjc);
    let h_db = [mirror_z(&h_db_right), h_db_right];
    let mut hjc_lab = [Vec3::zeros(); 2];
    for side in Side::BOTH {
        let scaled_db = h_db[side.index()].component_mul(&pelvis_factors.vec());
        hjc_lab[side.index()] = anatomical::hip_centre(child, &regression_pelvis, side, settings.hip_centre, &scaled_db)?;
    }
    let h_sub = hjc_lab.map(|h| pelvis.frame.point_to_local(&h));
    let pelvic: Vec<(Vec3, Vec3)> = [
        Landmark::new(ASIS, Side::Left),
        Landmark::new(ASIS, Side::Right),
        Landmark::new(PSIS, Side::Left),
        Landmark::new(PSIS, Side::Right),
        Landmark::SACRUM,
    ]
    .into_iter()
    .filter_map(|l| Some((db_pelvis.point_to_local(&db_set.get(l)?), pelvis.frame.point_to_local(&child.get(l)?))))
    .collect();
    let db_width = (db_set.need(Landmark::new(ASIS, Side::Right), "the pelvis map")?
        - db_set.need(Landmark::new(ASIS, Side::Left), "the pelvis map")?)
    .norm();
    let weight = settings.pelvis_map_regularisation * db_width * db_width;
    let map = PelvisMap::fit(&pelvis_factors, &pelvic, &[(h_db[0], h_sub[0]), (h_db[1], h_sub[1])], weight).ok_or_else(|| {
        Error::Data(format!("database {}: its two hip centres coincide, so its pelvis cannot be mapped onto the subject's", db.name))
    })?;
    let landmark_rms = (pelvic.iter().map(|(p, q)| (map.apply(p) - q).norm_squared()).sum::<f64>() / pelvic.len().max(1) as f64).sqrt();
    let pelvis_scale = PelvisScale {
        factors: pelvis_factors,
        map_linear: [0, 1, 2].map(|r| [map.linear[(r, 0)], map.linear[(r, 1)], map.linear[(r, 2)]]),
        map_offset_mm: (map.offset * 1e3).into(),
        landmark_rms_mm: landmark_rms * 1e3,
        hip_centre_correction_mm: [0, 1].map(|i| (h_sub[i] - h_db[i].component_mul(&pelvis_factors.vec())).norm() * 1e3),
        measures: pm.measures,
        fallbacks: pm.fallbacks,
    };

    let sigma_pa = settings.sigma_max_mpa * 1e6;
    let db_patella = match settings.patella {
        PatellaMechanism::Cylinder => None,
        PatellaMechanism::Tendon => Some(db.patella.as_ref().ok_or_else(|| {
            Error::Setting(format!(
                "settings.patella: \"tendon\" needs the database's \"patella\" block (the patellar tendon angle and force \
                 ratio against knee flexion); database {} has none: set settings.patella to \"cylinder\" or add the block",
                db.name
            ))
        })?),
    };
    let db_knee = match settings.knee {
        KneeKinematics::Hinge => None,
        KneeKinematics::Rolling => Some(db.knee_kinematics.as_ref().ok_or_else(|| {
            Error::Setting(format!(
                "settings.knee: \"rolling\" needs the database's \"knee_kinematics\" block (the tibia's roll and the knee's \
                 instantaneous centre against knee flexion); database {} has none: set settings.knee to \"hinge\" or add the block",
                db.name
            ))
        })?),
    };
    // The database's shank body axes in its shank anatomical axes (the knee block's vectors
    // are in the body's).
    let shank_body_to_anatomical = Pose {
        rot: db_frame(SegmentKind::Shank).rot.transpose() * db.reference_posture.pose(SegmentKind::Shank).rot,
        origin: Vec3::zeros(),
    };
    let mut legs = Vec::with_capacity(2);
    for side in Side::BOTH {
        let hjc = hjc_lab[side.index()];
        let leg = anatomical::leg(child, side, hjc)?;
        let m = leg_measures(
            &Side3 { lm: child, side, hjc, leg: Some(&leg) },
            &Side3 { lm: &db_set, side: Side::Right, hjc: db_hjc, leg: Some(&db_leg) },
        )?;
        let f = |i: usize| m.factors[i];
        let scale = LegScale {
            pelvis: pelvis_factors,
            foot: Factors { x: f(0), y: f(1), z: f(1) },
            shank: Factors { x: f(3), y: f(2), z: f(3) },
            thigh: Factors { x: f(5), y: f(4), z: f(5) },
            fallbacks: m.fallbacks,
            measures: m.measures,
        };
        let patella =
            db_patella.map(|p| ScaledPatella::new(p, &shank_body_to_anatomical, &scale.shank.vec(), side, settings.patellar_force_ratio));
        let knee = db_knee.map(|k| ScaledKnee::new(k, &shank_body_to_anatomical, scale.thigh.x));
        let mut muscles = Vec::with_capacity(db.muscles.len());
        for (index, dm) in db.muscles.iter().enumerate() {
            let points = dm
                .path
                .iter()
                .map(|p| {
                    let in_pelvis = db.reference_posture.pose(p.segment).point_to_parent(&v3(p.point));
                    let anat = db_frame(p.segment).point_to_local(&in_pelvis);
                    let local = match (p.segment, side) {
                        // The pelvis map covers both halves: mirror the database's (right) point first.
                        (SegmentKind::Pelvis, Side::Left) => map.apply(&mirror_z(&anat)),
                        (SegmentKind::Pelvis, Side::Right) => map.apply(&anat),
                        (_, Side::Left) => mirror_z(&anat.component_mul(&scale.of(p.segment).vec())),
                        (_, Side::Right) => anat.component_mul(&scale.of(p.segment).vec()),
                    };
                    ScaledPoint { segment: p.segment, local, active: p.active }
                })
                .collect();
            let base = dm.pcsa_in(&settings.muscle_strength).ok_or_else(|| {
                Error::Data(format!(
                    "database {}: muscle \"{}\" has no PCSA in strength set \"{}\"",
                    db.name, dm.name, settings.muscle_strength
                ))
            })?;
            let pcsa = base
                * match settings.pcsa_scaling {
                    PcsaScaling::BodyMass => mass_factor,
                    PcsaScaling::Transverse => scale.of(dm.belly_segment).transverse_product(dm.belly_segment),
                    PcsaScaling::None => 1.0,
                };
            muscles.push(ScaledMuscle { index, pcsa_cm2: pcsa, f_max_n: sigma_pa * pcsa * 1e-4, wraps: dm.wrap.is_some(), points });
        }
        let knee_axis = leg.thigh.vector_to_local(&leg.knee_axis);
        let kjc_in_thigh = leg.thigh.point_to_local(&leg.shank.origin);
        let anterior = crate::geom::perpendicular_unit(&Vec3::x(), &knee_axis)
            .ok_or_else(|| Error::Data(format!("{side} thigh: the epicondylar axis is parallel to the thigh's anterior axis")))?;
        // The radius follows the bone, never the skin markers (method.md §7, §5a).
        let bony_width = pairs.bony_epicondylar_width_m(side).unwrap_or(leg.epicondylar_width_m);
        let cylinder = Cylinder { centre: kjc_in_thigh, axis: knee_axis, anterior, radius: settings.wrap_radius_factor * bony_width };
        legs.push(ScaledLeg {
            side,
            static_frames: leg,
            muscles,
            hjc_in_pelvis: pelvis.frame.point_to_local(&hjc),
            knee_axis_in_thigh: knee_axis,
            ankle_axis_in_shank: leg.shank.vector_to_local(&leg.ankle_axis),
            cylinder_in_thigh: cylinder,
            patella,
            knee,
            scale,
        });
    }
    let right = legs.pop().expect("two legs");
    let left = legs.pop().expect("two legs");
    let mut warnings = factor_warnings(&pelvis_scale.measures, [&left.scale.measures, &right.scale.measures]);
    let worst = pelvis_scale.hip_centre_correction_mm.iter().copied().fold(0.0, f64::max);
    if worst > PELVIS_CORRECTION_WARNING_MM {
        warnings.push(format!(
            "pelvis map: the hip centres ({}) lie {:.1} / {:.1} mm (left / right) from where the database's \
             pelvis, scaled, puts them; the map carries its pelvic attachments there, and its pelvic landmarks \
             then lie {:.1} mm (RMS) from the subject's. The hip centre method and the database's pelvis disagree \
             for this subject: check the pelvic landmarks, or compare settings.hip_centre = scaled_database",
            settings.hip_centre.name(),
            pelvis_scale.hip_centre_correction_mm[0],
            pelvis_scale.hip_centre_correction_mm[1],
            pelvis_scale.landmark_rms_mm
        ));
    }
    let like_for_like = pairs.like_for_like.iter().map(|(role, label)| format!("{role} = {label}")).collect();
    Ok(ScaledModel {
        static_pelvis: pelvis,
        pelvis: pelvis_scale,
        pelvis_map: map,
        database_frames: db_frames,
        legs: [left, right],
        warnings,
        like_for_like,
    })
}

impl ScaledLeg {
    /// The static-trial frame of a segment (lab).
    pub fn static_frame(&self, seg: SegmentKind, pelvis: &Pose) -> Pose {
        match seg {
            SegmentKind::Pelvis => *pelvis,
            SegmentKind::Thigh => self.static_frames.thigh,
            SegmentKind::Shank => self.static_frames.shank,
            SegmentKind::Foot => self.static_frames.foot,
        }
    }
}
