//! The database landmarks (the study's palpated landmarks, method.md §3): bony points located on
//! the gait2392 bone meshes by the geometric rules below, and the hip joint centre from the hip
//! joint. Each rule is also written into the landmark's `source` field.
//!
//! Bony, not the marker set's: the gait2392 marker set's knee, ankle and ASIS markers are skin
//! markers, 12-13 mm off the epicondyles and malleoli on each side (100 mm between the knee
//! markers against 75 mm between the epicondyles of femur_r.vtp) and 20-30 mm anterior and
//! superior of the ASIS. A palpated child is compared with the bones; skin-marker data are
//! compared with the marker set itself, like for like ([`marker_set`], the method's "skin
//! markers are not bone").
//!
//! Frames: gait2392 body frames (X anterior, Y superior, Z to the right, so +Z is lateral on
//! the right leg). Landmarks are bone-surface points (mesh vertices, or the mean of tied
//! vertices).

use super::vtp::{Mesh, extreme};
use super::{Gait2392, mm, round_point};
use kneeload::geom::{Vec3, mirror_z};
use kneeload::model::database::{DbLandmark, DbMarker, DbMarkerSet};

/// Landmark positions the muscle rules reuse, each in its own segment's frame (m).
#[derive(Clone, Debug)]
pub struct KeyPoints {
    /// Hip joint centre, pelvis frame.
    pub hjc: Vec3,
    /// Lateral epicondyle (bone), thigh frame.
    pub le: Vec3,
    /// Medial epicondyle (bone), thigh frame.
    pub me: Vec3,
    /// Greater trochanter, thigh frame.
    pub gt: Vec3,
    /// Tibial tuberosity, shank frame.
    pub tt: Vec3,
    /// Lateral malleolus (bone), shank frame.
    pub lm: Vec3,
    /// Medial malleolus (bone), shank frame.
    pub mm: Vec3,
}

impl KeyPoints {
    /// The knee joint centre, the midpoint of the epicondyles, thigh frame.
    pub fn kjc(&self) -> Vec3 {
        (self.le + self.me) / 2.0
    }

    /// The ankle joint centre, the midpoint of the malleoli, shank frame.
    pub fn ajc(&self) -> Vec3 {
        (self.lm + self.mm) / 2.0
    }
}

/// Radius around a muscle insertion within which its bony prominence is searched, m.
const INSERTION_SEARCH_RADIUS: f64 = 0.015;
/// Half-width of the band around the metatarsophalangeal axis holding the metatarsal heads, m.
const MTP_BAND: f64 = 0.025;
/// Height of the fibular head below the fibula's apex, m (an adult fibular head is ~2.5 cm tall).
const FIBULAR_HEAD_HEIGHT: f64 = 0.02;
/// Height of the distal band of the femur holding the epicondyles, above its lowest vertex, m.
const EPICONDYLE_BAND: f64 = 0.05;
/// Height of the distal bands of the tibia and fibula holding the malleoli, m.
const MALLEOLUS_BAND: f64 = 0.03;
/// Half-height of the band of the sacrum around the PSIS level holding the palpated sacral
/// point, m.
const SACRAL_BAND: f64 = 0.02;

/// The gait2392 marker set's markers on the pelvis and the right leg, in the database segment
/// frames (torso and left-leg markers left out: the left leg is the right's mirror image).
pub fn marker_set(g: &Gait2392) -> Result<DbMarkerSet, String> {
    let mut markers = Vec::new();
    for m in &g.markers {
        if let Ok((segment, p)) = g.to_segment(&m.body, &m.location) {
            markers.push(DbMarker { name: m.name.clone(), segment, point: round_point(&p) });
        }
    }
    Ok(DbMarkerSet {
        name: "gait2392".into(),
        source: format!(
            "{} (OpenSim gait2392's scale marker set): the virtual skin markers on pelvis, femur_r, \
             tibia_r and calcn_r (toes folded into the foot), as placed on the generic model",
            super::MARKER_FILE
        ),
        markers,
    })
}

/// Vertices of `mesh` whose Y lies within `band` of its lowest vertex.
fn distal(mesh: &Mesh, band: f64) -> Vec<Vec3> {
    let low = mesh.points.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    mesh.vertices_where(|p| p.y <= low + band)
}

fn on_mesh(g: &Gait2392, name: &str, body: &str, p: Vec3, rule: String) -> Result<(DbLandmark, Vec3), String> {
    let (segment, q) = g.to_segment(body, &p)?;
    Ok((DbLandmark { name: name.into(), segment, point: round_point(&q), source: rule }, q))
}

fn mesh_extreme(mesh: &Mesh, pts: &[Vec3], dir: Vec3, what: &str) -> Result<Vec3, String> {
    extreme(pts, &dir).ok_or_else(|| format!("{}: no vertex selected for {what}", mesh.file))
}

/// All landmarks, in the study's order (pelvis, then the right limb distal to proximal), then
/// the hip joint centre; and the positions the muscle rules reuse.
pub fn landmarks(g: &Gait2392) -> Result<(Vec<DbLandmark>, KeyPoints), String> {
    // Hip joint centre: the femur_r origin in the pelvis frame at zero coordinates (the hip_r
    // joint's location; its child offset is zero, so this is also the femoral head centre).
    let hjc = g.pose("femur_r")?.origin;

    // --- pelvis ---
    let pelvis = g.mesh("pelvis.vtp")?;
    // ASIS: the most anterior vertex (max X) of the right hemipelvis among vertices above the
    // hip joint centre (which excludes the pubis); the left ASIS is its mirror image.
    let ilium_up = pelvis.vertices_where(|p| p.y > hjc.y);
    let rasis_p = mesh_extreme(pelvis, &ilium_up, Vec3::x(), "ASIS")?;
    let asis_rule = "pelvis.vtp (right hemipelvis): the most anterior vertex (max X) among \
                     vertices superior to the hip joint centre: the anterior superior iliac spine";
    let (rasis, _) = on_mesh(g, "RASIS", "pelvis", rasis_p, asis_rule.into())?;
    let (lasis, _) = on_mesh(g, "LASIS", "pelvis", mirror_z(&rasis_p), format!("mirror image (z -> -z) of RASIS: {asis_rule}"))?;
    // PSIS: the posterior end of the iliac crest = the most posterior vertex (min X) of the
    // right hemipelvis among vertices above the hip joint centre (which excludes the ischial
    // tuberosity, nearly as posterior). pelvis.vtp is the right hemipelvis only; the left PSIS
    // is its mirror image through the sagittal plane (z -> -z).
    let ilium = pelvis.vertices_where(|p| p.y > hjc.y);
    let rpsis_p = mesh_extreme(pelvis, &ilium, -Vec3::x(), "PSIS")?;
    let psis_rule = "pelvis.vtp (right hemipelvis): the most posterior vertex (min X) among vertices superior to the hip joint \
                     centre, i.e. the posterior end of the iliac crest (the superiority condition excludes the ischial tuberosity)";
    let (rpsis, _) = on_mesh(g, "RPSIS", "pelvis", rpsis_p, psis_rule.into())?;
    let (lpsis, _) = on_mesh(
        g,
        "LPSIS",
        "pelvis",
        mirror_z(&rpsis_p),
        format!("mirror image (z -> -z) of RPSIS: {psis_rule}; gait2392 ships no left hemipelvis mesh"),
    )?;
    // SACRUM: the most posterior vertex (min X) of the sacrum within SACRAL_BAND of the PSIS
    // height: the median sacral crest between the PSIS, where it is palpated.
    let sacrum_mesh = g.mesh("sacrum.vtp")?;
    let sacrum_body = g.model.body_of_mesh("sacrum.vtp")?;
    let psis_y = g.pose(&sacrum_body)?.point_to_local(&g.pose("pelvis")?.point_to_parent(&rpsis_p)).y;
    let sacral = sacrum_mesh.vertices_where(|p| (p.y - psis_y).abs() <= SACRAL_BAND);
    // On the midline (z = 0): the mesh's own asymmetry (under 0.5 mm) would make a mirrored
    // subject scale differently.
    let mut sacrum_p = mesh_extreme(sacrum_mesh, &sacral, -Vec3::x(), "SACRUM")?;
    sacrum_p.z = 0.0;
    let (sacrum, _) = on_mesh(
        g,
        "SACRUM",
        &sacrum_body,
        sacrum_p,
        format!(
            "sacrum.vtp ({sacrum_body} frame): the most posterior vertex (min X) within {} mm of \
             the PSIS height, on the midline (z = 0): the median sacral crest between the PSIS",
            mm(SACRAL_BAND)
        ),
    )?;

    // --- foot (calcn_r frame; foot.vtp holds calcaneus, tarsals and metatarsals) ---
    let foot = g.mesh("foot.vtp")?;
    let foot_body = g.model.body_of_mesh("foot.vtp")?;
    // CALC: the most posterior vertex (min X) of the calcaneal tuberosity.
    let calc_p = mesh_extreme(foot, &foot.points, -Vec3::x(), "CALC")?;
    // Metatarsal heads: they lie along the metatarsophalangeal joint axis (gait2392's mtp_r
    // axis, oblique: medial heads more distal). Of the vertices within MTP_BAND of that axis,
    // MT1 head is the most medial (min Z) and MT5 head the most lateral (max Z).
    let (mtp_c, mtp_axis) = g.mtp_axis_in_foot()?;
    let band = foot.vertices_where(|p| {
        let d = p - mtp_c;
        (d - mtp_axis * mtp_axis.dot(&d)).norm() <= MTP_BAND
    });
    let mt1_p = mesh_extreme(foot, &band, -Vec3::z(), "MT1")?;
    let mt5h_p = mesh_extreme(foot, &band, Vec3::z(), "MT5H")?;
    // Navicular tuberosity and 5th metatarsal base (tuberosity): the bony prominences where
    // tibialis posterior and peroneus brevis insert. Of the vertices within
    // INSERTION_SEARCH_RADIUS of gait2392's insertion of that muscle, the most medial (NT) or
    // most lateral (MT5).
    let tp_ins = g.last_point_in(&foot_body, "tib_post_r")?;
    let pb_ins = g.last_point_in(&foot_body, "per_brev_r")?;
    let near = |c: Vec3| foot.vertices_where(move |p| (p - c).norm() <= INSERTION_SEARCH_RADIUS);
    let nt_p = mesh_extreme(foot, &near(tp_ins), -Vec3::z(), "NT")?;
    let mt5_p = mesh_extreme(foot, &near(pb_ins), Vec3::z(), "MT5")?;
    let r = mm(INSERTION_SEARCH_RADIUS);
    let (rmt1, _) = on_mesh(
        g,
        "RMT1",
        &foot_body,
        mt1_p,
        format!(
            "foot.vtp ({foot_body} frame): of the vertices within {} mm of the metatarsophalangeal joint axis (gait2392 mtp_r \
             axis through the mtp_r joint location), the most medial (min Z): the medial prominence of the 1st metatarsal head",
            mm(MTP_BAND)
        ),
    )?;
    let (rnt, _) = on_mesh(
        g,
        "RNT",
        &foot_body,
        nt_p,
        format!(
            "foot.vtp ({foot_body} frame): of the vertices within {r} mm of gait2392's tibialis posterior insertion \
             (tib_post_r, last point), the most medial (min Z): the navicular tuberosity, where tibialis posterior inserts"
        ),
    )?;
    let (rmt5h, _) = on_mesh(
        g,
        "RMT5H",
        &foot_body,
        mt5h_p,
        format!(
            "foot.vtp ({foot_body} frame): of the vertices within {} mm of the metatarsophalangeal joint axis (gait2392 mtp_r \
             axis through the mtp_r joint location), the most lateral (max Z): the lateral prominence of the 5th metatarsal head",
            mm(MTP_BAND)
        ),
    )?;
    let (rmt5, _) = on_mesh(
        g,
        "RMT5",
        &foot_body,
        mt5_p,
        format!(
            "foot.vtp ({foot_body} frame): of the vertices within {r} mm of gait2392's peroneus brevis insertion (per_brev_r, \
             last point), the most lateral (max Z): the tuberosity of the 5th metatarsal base, where peroneus brevis inserts"
        ),
    )?;
    let (rcalc, _) = on_mesh(
        g,
        "RCALC",
        &foot_body,
        calc_p,
        format!("foot.vtp ({foot_body} frame): the most posterior vertex (min X): the posterior surface of the calcaneal tuberosity"),
    )?;

    // --- shank (tibia_r frame) ---
    let tibia = g.mesh("tibia_r.vtp")?;
    let tibia_body = g.model.body_of_mesh("tibia_r.vtp")?;
    let fibula = g.mesh("fibula.vtp")?;
    let fibula_body = g.model.body_of_mesh("fibula.vtp")?;
    // Malleoli: the most lateral vertex (max Z) of the distal fibula and the most medial (min Z)
    // of the distal tibia, each within MALLEOLUS_BAND of the bone's lowest vertex.
    let lm_p = mesh_extreme(fibula, &distal(fibula, MALLEOLUS_BAND), Vec3::z(), "LM")?;
    let mm_p = mesh_extreme(tibia, &distal(tibia, MALLEOLUS_BAND), -Vec3::z(), "MM")?;
    let band = mm(MALLEOLUS_BAND);
    let (rlm, lm_point) = on_mesh(
        g,
        "RLM",
        &fibula_body,
        lm_p,
        format!(
            "fibula.vtp ({fibula_body} frame): the most lateral vertex (max Z) \
             within {band} mm of the fibula's lowest vertex: the lateral malleolus"
        ),
    )?;
    let (rmm, mm_point) = on_mesh(
        g,
        "RMM",
        &tibia_body,
        mm_p,
        format!(
            "tibia_r.vtp ({tibia_body} frame): the most medial vertex (min Z) \
             within {band} mm of the tibia's lowest vertex: the medial malleolus"
        ),
    )?;
    // TT: the most anterior (max X) point of the anterior tibial border in the proximal third of
    // the tibia (top vertex to ankle joint centre); ties averaged.
    let ajc = g.pose("talus_r")?.origin;
    let ajc_t = g.pose(&tibia_body)?.point_to_local(&ajc);
    let top = tibia.points.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    let third = top - (top - ajc_t.y) / 3.0;
    let prox = tibia.vertices_where(|p| p.y >= third);
    let tt_p = mesh_extreme(tibia, &prox, Vec3::x(), "TT")?;
    let (rtt, tt) = on_mesh(
        g,
        "RTT",
        &tibia_body,
        tt_p,
        format!(
            "tibia_r.vtp ({tibia_body} frame): the most anterior vertex (max X; tied vertices averaged) in the \
             proximal third of the tibia (from its highest vertex to the ankle joint centre): the tibial tuberosity"
        ),
    )?;
    let apex = fibula.points.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    let head = fibula.vertices_where(|p| p.y >= apex - FIBULAR_HEAD_HEIGHT);
    let fh_p = mesh_extreme(fibula, &head, Vec3::z(), "FH")?;
    let (rfh, _) = on_mesh(
        g,
        "RFH",
        &fibula_body,
        fh_p,
        format!(
            "fibula.vtp ({fibula_body} frame): the most lateral vertex (max Z) within \
             {} mm below the fibula's apex: the lateral prominence of the fibular head",
            mm(FIBULAR_HEAD_HEIGHT)
        ),
    )?;

    // --- thigh (femur_r frame) ---
    let femur = g.mesh("femur_r.vtp")?;
    let femur_body = g.model.body_of_mesh("femur_r.vtp")?;
    // Epicondyles: the most lateral (max Z) and most medial (min Z) vertices of the distal femur
    // (within EPICONDYLE_BAND of its lowest vertex).
    let condyles = distal(femur, EPICONDYLE_BAND);
    let le_p = mesh_extreme(femur, &condyles, Vec3::z(), "LE")?;
    let me_p = mesh_extreme(femur, &condyles, -Vec3::z(), "ME")?;
    let eb = mm(EPICONDYLE_BAND);
    let (rle, le) = on_mesh(
        g,
        "RLE",
        &femur_body,
        le_p,
        format!(
            "femur_r.vtp ({femur_body} frame): the most lateral vertex (max Z) \
             within {eb} mm of the femur's lowest vertex: the lateral epicondyle"
        ),
    )?;
    let (rme, me) = on_mesh(
        g,
        "RME",
        &femur_body,
        me_p,
        format!(
            "femur_r.vtp ({femur_body} frame): the most medial vertex (min Z) \
             within {eb} mm of the femur's lowest vertex: the medial epicondyle"
        ),
    )?;
    // GT: the most lateral vertex (max Z) of the proximal quarter of the femur (measured along
    // the hip-to-knee-centre line), i.e. the lateral prominence of the greater trochanter.
    let hjc_f = g.pose(&femur_body)?.point_to_local(&hjc);
    let kjc = (le + me) / 2.0;
    let axis = (kjc - hjc_f).normalize();
    let len = (kjc - hjc_f).norm();
    let proximal = femur.vertices_where(|p| (p - hjc_f).dot(&axis) <= 0.25 * len);
    let gt_p = mesh_extreme(femur, &proximal, Vec3::z(), "GT")?;
    let (rgt, gt) = on_mesh(
        g,
        "RGT",
        &femur_body,
        gt_p,
        format!(
            "femur_r.vtp ({femur_body} frame): the most lateral vertex (max Z) of the proximal quarter of the femur (along \
             the line from the hip joint centre to the epicondyle midpoint): the lateral prominence of the greater trochanter"
        ),
    )?;

    let (rhjc, _) = on_mesh(
        g,
        "RHJC",
        "pelvis",
        hjc,
        "gait2392 hip_r joint centre: the femur_r origin in the pelvis frame \
         with all coordinates at 0 (the hip_r parent offset translation)"
            .into(),
    )?;

    let list = vec![lasis, rasis, lpsis, rpsis, sacrum, rmt1, rnt, rmt5h, rmt5, rcalc, rlm, rmm, rtt, rfh, rle, rme, rgt, rhjc];
    Ok((list, KeyPoints { hjc, le, me, gt, tt, lm: lm_point, mm: mm_point }))
}

/// The patellar cylinder of method.md §7 at its default size, in the thigh frame: the axis
/// through the epicondyle markers, radius `PATELLAR_K` x epicondylar width.
pub const PATELLAR_K: f64 = 0.5;

/// Distance of `p` from the epicondylar axis (the line through `le` and `me`), m.
pub fn distance_from_epicondylar_axis(p: &Vec3, le: &Vec3, me: &Vec3) -> f64 {
    let a = (le - me).normalize();
    let d = p - me;
    (d - a * a.dot(&d)).norm()
}
