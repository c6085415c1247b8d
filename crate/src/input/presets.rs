//! Landmark naming presets: how common marker sets name the study's landmark roles.
//!
//! A preset maps a role (canonical name, [`Landmark::name`]) to the label a lab uses. Roles a
//! marker set does not have are absent; the model then uses the documented fallback (method.md
//! §5) and says so. The description's `landmarks.names` overrides any entry.

use crate::anatomy::{Landmark, LandmarkKind, Side};
use std::collections::BTreeMap;

/// The preset names, for messages and the page's picker.
pub const PRESETS: [&str; 4] = ["study", "opensim-gait2392", "plug-in-gait", "cast-ior"];

/// How a preset's landmarks are measured (the defaults of `settings.markers`): skin markers
/// for `opensim-gait2392` and `plug-in-gait` (14 mm markers, 5 mm of skin at the knee and
/// ankle, the method's defaults), on the bone for `study` (palpated) and `cast-ior`
/// (digitised with a pointer) and for any other name.
pub fn marker_geometry(preset: &str) -> crate::model::landmarks::MarkerGeometry {
    use crate::model::landmarks::MarkerGeometry;
    match preset {
        "opensim-gait2392" | "plug-in-gait" => MarkerGeometry::SKIN_MARKERS,
        _ => MarkerGeometry::ON_BONE,
    }
}

/// Role -> label for a preset, or `None` for an unknown preset name.
pub fn preset(name: &str) -> Option<BTreeMap<Landmark, String>> {
    let mut m = BTreeMap::new();
    match name {
        // The study's own names (Appendix B): side letter + role, e.g. LLE, RASIS, SACRUM.
        "study" => {
            for l in Landmark::study29() {
                m.insert(l, l.name());
            }
            for s in Side::BOTH {
                let l = Landmark::new(LandmarkKind::HJC, s);
                m.insert(l, l.name());
            }
        }
        // OpenSim's gait2392 marker set (also the subject01 example): skin markers only; no
        // PSIS, tibial tuberosity, fibular head, trochanter or navicular. Its lateral midfoot
        // marker is a tracking marker on no named bony landmark (gait2392 puts it 22 mm distal
        // of the 5th metatarsal's tuberosity; in OpenSim's subject01 it sits 30-45 mm further
        // distal still, and not alike on the two feet), so it is not taken for MT5: the foot
        // length falls back to CALC-mid(MT1, MT5H).
        "opensim-gait2392" => {
            m.insert(Landmark::SACRUM, "V.Sacral".into());
            for s in Side::BOTH {
                let p = s.letter();
                let mut put = |k: LandmarkKind, label: &str| {
                    m.insert(Landmark::new(k, s), format!("{p}.{label}"));
                };
                put(LandmarkKind::ASIS, "ASIS");
                put(LandmarkKind::LE, "Knee.Lat");
                put(LandmarkKind::ME, "Knee.Med");
                put(LandmarkKind::LM, "Ankle.Lat");
                put(LandmarkKind::MM, "Ankle.Med");
                put(LandmarkKind::CALC, "Heel");
                put(LandmarkKind::MT1, "Toe.Med");
                put(LandmarkKind::MT5H, "Toe.Lat");
            }
        }
        // Vicon Plug-in Gait lower body, with the common medial-marker extension (KNM, MED).
        // Its TOE marker sits on the 2nd metatarsal head and is not mapped.
        "plug-in-gait" => {
            m.insert(Landmark::SACRUM, "SACR".into());
            for s in Side::BOTH {
                let p = s.letter();
                let mut put = |k: LandmarkKind, label: &str| {
                    m.insert(Landmark::new(k, s), format!("{p}{label}"));
                };
                put(LandmarkKind::ASIS, "ASI");
                put(LandmarkKind::PSIS, "PSI");
                put(LandmarkKind::LE, "KNE");
                put(LandmarkKind::ME, "KNM");
                put(LandmarkKind::LM, "ANK");
                put(LandmarkKind::MM, "MED");
                put(LandmarkKind::CALC, "HEE");
            }
        }
        // CAST / IOR-gait anatomical landmark labels (Cappozzo et al. 1995; Leardini et al. 2007).
        "cast-ior" => {
            for s in Side::BOTH {
                let p = s.letter();
                let mut put = |k: LandmarkKind, label: &str| {
                    m.insert(Landmark::new(k, s), format!("{p}{label}"));
                };
                put(LandmarkKind::ASIS, "IAS");
                put(LandmarkKind::PSIS, "IPS");
                put(LandmarkKind::GT, "FTC");
                put(LandmarkKind::LE, "FLE");
                put(LandmarkKind::ME, "FME");
                put(LandmarkKind::FH, "FAX");
                put(LandmarkKind::TT, "TTC");
                put(LandmarkKind::LM, "FAL");
                put(LandmarkKind::MM, "TAM");
                put(LandmarkKind::CALC, "FCC");
                put(LandmarkKind::MT1, "FM1");
                put(LandmarkKind::MT5H, "FM5");
            }
        }
        _ => return None,
    }
    Some(m)
}

/// The force plates a force-plate export names, as description entries (foot assignment
/// automatic), in the file's order: for the page's form, which describes a trial without a
/// description file. Two naming conventions are recognised:
///
/// - Visual3D: a `FORCE` signal and a `COFP` (or `COP`) signal of the same name (`FP1`), with
///   the `FREEMOMENT` of that name when present: `FORCE:FP1`, `COFP:FP1`, `FREEMOMENT:FP1`.
/// - OpenSim (MOT/STO): column triples `<key>force_v{x,y,z}` and `<key>force_p{x,y,z}`, with
///   `<key>torque_{x,y,z}` when present: `ground_force_v`, `ground_force_p`, `ground_torque_`
///   (and `1_ground_force_v` ... for the next plate).
///
/// Plates with a force but no centre of pressure are left out (the model needs both).
pub fn plates_in(file: &crate::io::SignalFile) -> Vec<crate::input::description::PlateSignals> {
    use crate::input::description::{PlateFoot, PlateSignals};
    let mut out: Vec<PlateSignals> = Vec::new();
    let kind_is = |s: &crate::io::Signal, k: &[&str]| s.kind.as_deref().is_some_and(|x| k.iter().any(|k| x.eq_ignore_ascii_case(k)));
    for s in file.signals.iter().filter(|s| s.data.len() == 3 && kind_is(s, &["FORCE"])) {
        let same = |k: &[&str]| file.signals.iter().find(|o| o.name == s.name && o.data.len() == 3 && kind_is(o, k));
        let Some(cop) = same(&["COFP", "COP"]) else { continue };
        let reference = |o: &crate::io::Signal| format!("{}:{}", o.kind.as_deref().unwrap_or_default(), o.name);
        let p = PlateSignals {
            force: reference(s),
            cop: reference(cop),
            free_moment: same(&["FREEMOMENT"]).map(reference),
            foot: PlateFoot::Auto,
        };
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if !out.is_empty() {
        return out;
    }
    for s in &file.signals {
        let lower = s.name.to_ascii_lowercase();
        let Some(key_len) = lower.strip_suffix("force_vx").map(str::len) else { continue };
        let key = &s.name[..key_len];
        let force = format!("{key}force_v");
        let cop = format!("{key}force_p");
        let torque = format!("{key}torque_");
        if file.vector3(&force).is_ok() && file.vector3(&cop).is_ok() {
            out.push(PlateSignals { force, cop, free_moment: file.vector3(&torque).is_ok().then_some(torque), foot: PlateFoot::Auto });
        }
    }
    out
}
