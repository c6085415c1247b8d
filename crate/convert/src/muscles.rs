//! The 42 muscle components of the right leg (method.md §6): the study's names, short labels,
//! functional groups, Brand et al. (1982) PCSA, belly segments and distal attachment sites,
//! and how each path is obtained from gait2392.

use super::derived;
use super::landmarks::{KeyPoints, PATELLAR_K, distance_from_epicondylar_axis};
use super::osim::{OsimMuscle, OsimPathPoint};
use super::{Gait2392, mm, round_deg, round_point};
use kneeload::anatomy::{JointKind, SegmentKind};
use kneeload::model::database::{AngleRange, DbMuscle, DbPathPoint, WrapSurface};
use std::collections::BTreeMap;

/// Where a component's path comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathSource {
    /// A gait2392 muscle taken as it is: fixed points kept, conditional via points kept with
    /// their ranges converted to the clinical convention, toes points folded into the foot.
    Gait(&'static str),
    /// A gait2392 quadriceps muscle: its femoral condylar conditional via points are dropped and
    /// its patellar moving point is replaced by the tibial tuberosity; it wraps over the patellar
    /// cylinder (method.md §7).
    Quadriceps(&'static str),
    /// One of two KneeLoad parts of a three-part gait2392 muscle: `part`'s geometry, with the
    /// middle part `dropped` (its PCSA share folded into the two parts).
    GlutealPart {
        /// The gait2392 part whose geometry is used.
        part: &'static str,
        /// The gait2392 middle part that is dropped.
        dropped: &'static str,
        /// The other kept part.
        other: &'static str,
        /// The relation checked between `part` and `other` origins (`superior` or `anterior`).
        relation: &'static str,
    },
    /// Obturator internus, which gait2392 lacks (derived, see [`derived`]).
    ObturatorInternus,
    /// Obturator externus, which gait2392 lacks (derived, see [`derived`]).
    ObturatorExternus,
    /// Vastus medialis oblique, which gait2392 lacks (derived, see [`derived`]).
    VastusMedialisOblique,
}

/// One component of the database.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComponentSpec {
    /// The study's name (the mapping table's `component` column).
    pub name: &'static str,
    /// Short label.
    pub short: &'static str,
    /// Functional group, for the page.
    pub group: &'static str,
    /// PCSA, cm² (Brand et al. 1982, as listed in method.md §6).
    pub pcsa_cm2: f64,
    /// Segment whose transverse scale factors scale the PCSA.
    pub belly: SegmentKind,
    /// Why that segment: where the muscle belly lies.
    pub belly_reason: &'static str,
    /// The study's distal attachment site for the knee-crossing components.
    pub distal_site: Option<&'static str>,
    /// Where the path comes from.
    pub path: PathSource,
}

const HIP_FLEXORS: &str = "hip flexors";
const GLUTEALS: &str = "gluteals and hip abductors";
const ADDUCTORS: &str = "hip adductors";
const ROTATORS: &str = "hip external rotators";
const HAMSTRINGS: &str = "hamstrings";
const QUADRICEPS: &str = "quadriceps";
const TRICEPS: &str = "triceps surae";
const DORSIFLEXORS: &str = "ankle dorsiflexors";
const PERONEI: &str = "peronei";
const TOE_FLEXORS: &str = "long toe flexors";
const DEEP_PF: &str = "deep plantar flexors";

const ON_PELVIS_GLUTEAL: &str = "the belly lies over the ilium and buttock, on the pelvis";
const ON_PELVIS_ROTATOR: &str = "a short muscle whose belly lies behind the hip against the pelvis";
const ON_THIGH_ADDUCTOR: &str = "the belly lies along the medial thigh";
const ON_THIGH: &str = "the belly lies along the thigh";
const ON_SHANK: &str = "the belly lies on the shank";

use SegmentKind::{Pelvis, Shank, Thigh};

/// The 42 components, in the order of the study's mapping table (alphabetical).
// 6.28 cm² is tibialis anterior's PCSA, not an approximation of tau.
#[allow(clippy::approx_constant)]
pub const COMPONENTS: [ComponentSpec; 42] = [
    ComponentSpec {
        name: "adductor brevis",
        short: "ADB",
        group: ADDUCTORS,
        pcsa_cm2: 8.88,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: None,
        path: PathSource::Gait("add_brev_r"),
    },
    ComponentSpec {
        name: "adductor longus",
        short: "ADL",
        group: ADDUCTORS,
        pcsa_cm2: 7.91,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: None,
        path: PathSource::Gait("add_long_r"),
    },
    ComponentSpec {
        name: "adductor magnus anterior-superior",
        short: "AMAS",
        group: ADDUCTORS,
        pcsa_cm2: 8.66,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: None,
        path: PathSource::Gait("add_mag1_r"),
    },
    ComponentSpec {
        name: "adductor magnus middle",
        short: "AMM",
        group: ADDUCTORS,
        pcsa_cm2: 8.66,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: None,
        path: PathSource::Gait("add_mag2_r"),
    },
    ComponentSpec {
        name: "adductor magnus posterior-inferior",
        short: "AMPI",
        group: ADDUCTORS,
        pcsa_cm2: 8.66,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: None,
        path: PathSource::Gait("add_mag3_r"),
    },
    ComponentSpec {
        name: "biceps femoris long head",
        short: "BFLH",
        group: HAMSTRINGS,
        pcsa_cm2: 9.89,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("biceps femoris"),
        path: PathSource::Gait("bifemlh_r"),
    },
    ComponentSpec {
        name: "biceps femoris short head",
        short: "BFSH",
        group: HAMSTRINGS,
        pcsa_cm2: 7.24,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("biceps femoris"),
        path: PathSource::Gait("bifemsh_r"),
    },
    ComponentSpec {
        name: "extensor digitorum longus",
        short: "EDL",
        group: DORSIFLEXORS,
        pcsa_cm2: 2.85,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("ext_dig_r"),
    },
    ComponentSpec {
        name: "extensor hallucis longus",
        short: "EHL",
        group: DORSIFLEXORS,
        pcsa_cm2: 2.88,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("ext_hal_r"),
    },
    ComponentSpec {
        name: "flexor digitorum longus",
        short: "FDL",
        group: TOE_FLEXORS,
        pcsa_cm2: 1.96,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("flex_dig_r"),
    },
    ComponentSpec {
        name: "flexor hallucis longus",
        short: "FHL",
        group: TOE_FLEXORS,
        pcsa_cm2: 2.90,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("flex_hal_r"),
    },
    ComponentSpec {
        name: "gastrocnemius lateral",
        short: "GASL",
        group: TRICEPS,
        pcsa_cm2: 7.73,
        belly: Shank,
        belly_reason: "the belly lies on the back of the shank",
        distal_site: Some("gastrocnemii"),
        path: PathSource::Gait("lat_gas_r"),
    },
    ComponentSpec {
        name: "gastrocnemius medial",
        short: "GASM",
        group: TRICEPS,
        pcsa_cm2: 9.88,
        belly: Shank,
        belly_reason: "the belly lies on the back of the shank",
        distal_site: Some("gastrocnemii"),
        path: PathSource::Gait("med_gas_r"),
    },
    ComponentSpec {
        name: "gemelli",
        short: "GEM",
        group: ROTATORS,
        pcsa_cm2: 6.44,
        belly: Pelvis,
        belly_reason: ON_PELVIS_ROTATOR,
        distal_site: None,
        path: PathSource::Gait("gem_r"),
    },
    ComponentSpec {
        name: "gluteus maximus inferior",
        short: "GMAXI",
        group: GLUTEALS,
        pcsa_cm2: 25.065,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_max3_r", dropped: "glut_max2_r", other: "glut_max1_r", relation: "inferior" },
    },
    ComponentSpec {
        name: "gluteus maximus superior",
        short: "GMAXS",
        group: GLUTEALS,
        pcsa_cm2: 25.065,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_max1_r", dropped: "glut_max2_r", other: "glut_max3_r", relation: "superior" },
    },
    ComponentSpec {
        name: "gluteus medius anterior",
        short: "GMEDA",
        group: GLUTEALS,
        pcsa_cm2: 14.54,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_med1_r", dropped: "glut_med2_r", other: "glut_med3_r", relation: "anterior" },
    },
    ComponentSpec {
        name: "gluteus medius posterior",
        short: "GMEDP",
        group: GLUTEALS,
        pcsa_cm2: 14.54,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_med3_r", dropped: "glut_med2_r", other: "glut_med1_r", relation: "posterior" },
    },
    ComponentSpec {
        name: "gluteus minimus anterior",
        short: "GMINA",
        group: GLUTEALS,
        pcsa_cm2: 8.43,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_min1_r", dropped: "glut_min2_r", other: "glut_min3_r", relation: "anterior" },
    },
    ComponentSpec {
        name: "gluteus minimus posterior",
        short: "GMINP",
        group: GLUTEALS,
        pcsa_cm2: 8.43,
        belly: Pelvis,
        belly_reason: ON_PELVIS_GLUTEAL,
        distal_site: None,
        path: PathSource::GlutealPart { part: "glut_min3_r", dropped: "glut_min2_r", other: "glut_min1_r", relation: "posterior" },
    },
    ComponentSpec {
        name: "gracilis",
        short: "GRA",
        group: ADDUCTORS,
        pcsa_cm2: 5.02,
        belly: Thigh,
        belly_reason: ON_THIGH_ADDUCTOR,
        distal_site: Some("pes anserinus"),
        path: PathSource::Gait("grac_r"),
    },
    ComponentSpec {
        name: "iliacus",
        short: "IL",
        group: HIP_FLEXORS,
        pcsa_cm2: 12.54,
        belly: Pelvis,
        belly_reason: "the belly fills the iliac fossa, on the pelvis",
        distal_site: None,
        path: PathSource::Gait("iliacus_r"),
    },
    ComponentSpec {
        name: "obturator externus",
        short: "OE",
        group: ROTATORS,
        pcsa_cm2: 3.22,
        belly: Pelvis,
        belly_reason: "the belly covers the external surface of the obturator membrane, on the pelvis",
        distal_site: None,
        path: PathSource::ObturatorExternus,
    },
    ComponentSpec {
        name: "obturator internus",
        short: "OI",
        group: ROTATORS,
        pcsa_cm2: 9.99,
        belly: Pelvis,
        belly_reason: "the belly lines the inner wall of the lesser pelvis",
        distal_site: None,
        path: PathSource::ObturatorInternus,
    },
    ComponentSpec {
        name: "pectineus",
        short: "PEC",
        group: ADDUCTORS,
        pcsa_cm2: 7.50,
        belly: Thigh,
        belly_reason: "the belly lies in the floor of the femoral triangle, on the upper thigh",
        distal_site: None,
        path: PathSource::Gait("pect_r"),
    },
    ComponentSpec {
        name: "peroneus brevis",
        short: "PB",
        group: PERONEI,
        pcsa_cm2: 2.97,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("per_brev_r"),
    },
    ComponentSpec {
        name: "peroneus longus",
        short: "PL",
        group: PERONEI,
        pcsa_cm2: 4.61,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("per_long_r"),
    },
    ComponentSpec {
        name: "piriformis",
        short: "PIR",
        group: ROTATORS,
        pcsa_cm2: 8.66,
        belly: Pelvis,
        belly_reason: ON_PELVIS_ROTATOR,
        distal_site: None,
        path: PathSource::Gait("peri_r"),
    },
    ComponentSpec {
        name: "psoas",
        short: "PSO",
        group: HIP_FLEXORS,
        pcsa_cm2: 10.98,
        belly: Pelvis,
        belly_reason: "the belly lies beside the lumbar spine and over the pelvic brim (the model has no trunk segment)",
        distal_site: None,
        path: PathSource::Gait("psoas_r"),
    },
    ComponentSpec {
        name: "quadratus femoris",
        short: "QF",
        group: ROTATORS,
        pcsa_cm2: 7.67,
        belly: Pelvis,
        belly_reason: ON_PELVIS_ROTATOR,
        distal_site: None,
        path: PathSource::Gait("quad_fem_r"),
    },
    ComponentSpec {
        name: "rectus femoris",
        short: "RF",
        group: QUADRICEPS,
        pcsa_cm2: 9.03,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("quadriceps tendon"),
        path: PathSource::Quadriceps("rect_fem_r"),
    },
    ComponentSpec {
        name: "sartorius",
        short: "SAR",
        group: HIP_FLEXORS,
        pcsa_cm2: 4.17,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("pes anserinus"),
        path: PathSource::Gait("sar_r"),
    },
    ComponentSpec {
        name: "semimembranosus",
        short: "SM",
        group: HAMSTRINGS,
        pcsa_cm2: 9.96,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("semimembranosus"),
        path: PathSource::Gait("semimem_r"),
    },
    ComponentSpec {
        name: "semitendinosus",
        short: "ST",
        group: HAMSTRINGS,
        pcsa_cm2: 7.99,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("semitendinosus"),
        path: PathSource::Gait("semiten_r"),
    },
    ComponentSpec {
        name: "soleus",
        short: "SOL",
        group: TRICEPS,
        pcsa_cm2: 15.08,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("soleus_r"),
    },
    ComponentSpec {
        name: "tensor fasciae latae",
        short: "TFL",
        group: GLUTEALS,
        pcsa_cm2: 8.23,
        belly: Thigh,
        belly_reason: "the belly lies on the anterolateral upper thigh",
        distal_site: Some("iliotibial tract"),
        path: PathSource::Gait("tfl_r"),
    },
    ComponentSpec {
        name: "tibialis anterior",
        short: "TA",
        group: DORSIFLEXORS,
        pcsa_cm2: 6.28,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("tib_ant_r"),
    },
    ComponentSpec {
        name: "tibialis posterior",
        short: "TP",
        group: DEEP_PF,
        pcsa_cm2: 3.41,
        belly: Shank,
        belly_reason: ON_SHANK,
        distal_site: None,
        path: PathSource::Gait("tib_post_r"),
    },
    ComponentSpec {
        name: "vastus intermedius",
        short: "VI",
        group: QUADRICEPS,
        pcsa_cm2: 9.03,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("quadriceps tendon"),
        path: PathSource::Quadriceps("vas_int_r"),
    },
    ComponentSpec {
        name: "vastus lateralis",
        short: "VL",
        group: QUADRICEPS,
        pcsa_cm2: 17.76,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("quadriceps tendon"),
        path: PathSource::Quadriceps("vas_lat_r"),
    },
    ComponentSpec {
        name: "vastus medialis",
        short: "VM",
        group: QUADRICEPS,
        pcsa_cm2: 7.02,
        belly: Thigh,
        belly_reason: ON_THIGH,
        distal_site: Some("quadriceps tendon"),
        path: PathSource::Quadriceps("vas_med_r"),
    },
    ComponentSpec {
        name: "vastus medialis oblique",
        short: "VMO",
        group: QUADRICEPS,
        pcsa_cm2: 7.02,
        belly: Thigh,
        belly_reason: "the belly lies over the distal medial thigh",
        distal_site: Some("quadriceps tendon"),
        path: PathSource::VastusMedialisOblique,
    },
];

/// The gait2392 right-leg muscles deliberately left out, with why.
pub const OMITTED: [(&str, &str); 1] = [("per_tert_r", "peroneus tertius is not one of the study's 42 components")];

/// A conditional via point's range, converted from the gait2392 coordinate (rad) to the model's
/// clinical convention (deg: hip and knee flexion, ankle dorsiflexion positive), and a phrase
/// for the source note.
pub fn clinical_range(g: &Gait2392, coordinate: &str, range: [f64; 2]) -> Result<(AngleRange, String), String> {
    let j = g.model.joint_of_coordinate(coordinate).ok_or_else(|| format!("no joint owns coordinate {coordinate}"))?;
    let joint = match j.name.as_str() {
        "hip_r" => JointKind::Hip,
        "knee_r" => JointKind::Knee,
        "ankle_r" => JointKind::Ankle,
        other => {
            return Err(format!(
                "a conditional via point depends on {coordinate} of joint {other}; only hip, knee and ankle flexion are supported"
            ));
        }
    };
    let (ax, slope) = j.rotation_of(coordinate).ok_or_else(|| format!("{coordinate} drives no linear rotation"))?;
    // The axis in the proximal body's frame (X anterior, Y superior, Z right).
    let axis = j.parent_offset.vector_to_parent(&ax.axis);
    if axis.z.abs() < 0.9 {
        return Err(format!("{coordinate} rotates about {axis:?}, not about the body Z axis: not a flexion angle"));
    }
    // A positive rotation about +Z turns the distal segment's long axis (-Y) anteriorly: hip
    // flexion but knee extension; and turns the foot's long axis (+X) superiorly: ankle
    // dorsiflexion. So the clinical angle is sense x coordinate.
    let anatomical = if joint == JointKind::Knee { -1.0 } else { 1.0 };
    let sense = slope.signum() * axis.z.signum() * anatomical;
    let (a, b) = (range[0].to_degrees(), range[1].to_degrees());
    let (min_deg, max_deg) = if sense > 0.0 { (round_deg(a), round_deg(b)) } else { (round_deg(-b), round_deg(-a)) };
    let angle = match joint {
        JointKind::Hip => "hip flexion",
        JointKind::Knee => "knee flexion",
        JointKind::Ankle => "ankle dorsiflexion",
    };
    let how = if sense > 0.0 { "same sign".to_string() } else { "sign reversed".to_string() };
    let phrase = format!("active for {angle} {min_deg} to {max_deg} deg (gait2392 {coordinate} {} to {} rad, {how})", range[0], range[1]);
    Ok((AngleRange { joint, min_deg, max_deg }, phrase))
}

/// A gait2392 path point as a database point (conditional ranges converted); `None` with a
/// reason for a moving point, which only the quadriceps rule handles.
fn convert_point(g: &Gait2392, p: &OsimPathPoint, notes: &mut Vec<String>) -> Result<DbPathPoint, String> {
    let zero = BTreeMap::new();
    let (segment, q) = g.to_segment(p.body(), &p.location(&zero))?;
    if super::FOOT_FOLDED_BODIES.contains(&p.body()) {
        notes.push(format!("{} ({}) re-expressed in calcn_r at zero joint angles", p.name(), p.body()));
    }
    let active = match p {
        OsimPathPoint::Fixed { .. } => None,
        OsimPathPoint::Conditional { coordinate, range, .. } => {
            let (r, phrase) = clinical_range(g, coordinate, *range)?;
            notes.push(format!("conditional via {} kept, {phrase}", p.name()));
            Some(r)
        }
        OsimPathPoint::Moving { .. } => return Err(format!("{}: moving path points are only handled for the quadriceps", p.name())),
    };
    Ok(DbPathPoint { segment, point: round_point(&q), active })
}

fn gait_path(g: &Gait2392, m: &OsimMuscle, notes: &mut Vec<String>) -> Result<Vec<DbPathPoint>, String> {
    if m.n_wraps > 0 {
        return Err(format!("muscle {} uses wrap objects, which the converter does not handle", m.name));
    }
    m.points.iter().map(|p| convert_point(g, p, notes)).collect()
}

fn segments_phrase(path: &[DbPathPoint]) -> String {
    path.iter()
        .map(|p| if p.active.is_some() { format!("{} (conditional)", p.segment) } else { p.segment.to_string() })
        .collect::<Vec<_>>()
        .join(" -> ")
}

fn quadriceps_path(g: &Gait2392, keys: &KeyPoints, m: &OsimMuscle, notes: &mut Vec<String>) -> Result<Vec<DbPathPoint>, String> {
    let radius = PATELLAR_K * (keys.le - keys.me).norm();
    let zero = BTreeMap::new();
    let mut path = Vec::new();
    let mut replaced = false;
    for p in &m.points {
        match p {
            OsimPathPoint::Conditional { body, location, .. } if body == "femur_r" => {
                let (seg, q) = g.to_segment(body, location)?;
                let d = distance_from_epicondylar_axis(&q, &keys.le, &keys.me);
                if seg != SegmentKind::Thigh || d >= radius {
                    return Err(format!(
                        "{}: condylar via {} lies {} mm from the epicondylar axis, outside \
                         the patellar cylinder ({} mm): dropping it would change the path",
                        m.name,
                        p.name(),
                        mm(d),
                        mm(radius)
                    ));
                }
                let OsimPathPoint::Conditional { coordinate, range, .. } = p else { unreachable!() };
                let (_, phrase) = clinical_range(g, coordinate, *range)?;
                notes.push(format!(
                    "condylar conditional via {} ({phrase}) dropped: it lies {} mm from the epicondylar axis, inside the patellar cylinder",
                    p.name(),
                    mm(d)
                ));
            }
            OsimPathPoint::Moving { body, .. } => {
                let pat = g.point_in(body, &p.location(&zero), "femur_r")?;
                notes.push(format!(
                    "patellar moving point {} (knee-angle splines in {body}; at knee angle 0 it lies {} mm from the epicondylar \
                     axis, just outside the cylinder that now stands in for the patella) replaced by the tibial tuberosity (RTT)",
                    p.name(),
                    mm(distance_from_epicondylar_axis(&pat, &keys.le, &keys.me))
                ));
                path.push(DbPathPoint { segment: SegmentKind::Shank, point: round_point(&keys.tt), active: None });
                replaced = true;
            }
            _ => path.push(convert_point(g, p, notes)?),
        }
    }
    if !replaced {
        return Err(format!("{}: no patellar moving point found", m.name));
    }
    Ok(path)
}

/// Build all 42 components.
pub fn muscles(g: &Gait2392, keys: &KeyPoints) -> Result<Vec<DbMuscle>, String> {
    let radius = PATELLAR_K * (keys.le - keys.me).norm();
    let mut out = Vec::new();
    for spec in COMPONENTS {
        let mut notes = Vec::new();
        let (path, wrap, lead) = match spec.path {
            PathSource::Gait(name) => {
                let m = g.muscle(name)?;
                let path = gait_path(g, m, &mut notes)?;
                let lead = format!("gait2392 {name} ({}), path points as in gait2392", m.kind);
                (path, None, lead)
            }
            PathSource::Quadriceps(name) => {
                let m = g.muscle(name)?;
                let path = quadriceps_path(g, keys, m, &mut notes)?;
                let lead = format!(
                    "gait2392 {name}, re-routed for KneeLoad's patellar cylinder (model.md §7: thigh-fixed, axis \
                     through the epicondyles, radius {PATELLAR_K} x epicondylar width = {} mm here), which replaces \
                     gait2392's patella-free moving insertion and its femoral condylar vias; the path now ends at the \
                     tibial tuberosity, where the patellar ligament carries the quadriceps pull; proximal points kept",
                    mm(radius)
                );
                (path, Some(WrapSurface::PatellarCylinder), lead)
            }
            PathSource::GlutealPart { part, dropped, other, relation } => {
                let m = g.muscle(part)?;
                let path = gait_path(g, m, &mut notes)?;
                // Check that the part really is the superior/anterior/... one, by its origin.
                let o = g.point_of_in(part, 0, "pelvis")?;
                let oo = g.point_of_in(other, 0, "pelvis")?;
                let ok = match relation {
                    "superior" => o.y > oo.y,
                    "inferior" => o.y < oo.y,
                    "anterior" => o.x > oo.x,
                    "posterior" => o.x < oo.x,
                    _ => false,
                };
                if !ok {
                    return Err(format!("{part}'s origin is not {relation} to {other}'s: the gluteal mapping does not hold"));
                }
                g.muscle(dropped)?;
                let lead = format!(
                    "gait2392 {part} geometry (its origin lies {relation} to {other}'s, which gives the other KneeLoad part). \
                     gait2392 splits the muscle in three; the study has two, so the middle part {dropped} is dropped and its PCSA \
                     share folded into the two: each KneeLoad part carries half the whole muscle's PCSA (model.md: 2 x {} = {} cm²)",
                    spec.pcsa_cm2,
                    2.0 * spec.pcsa_cm2
                );
                (path, None, lead)
            }
            PathSource::ObturatorInternus => {
                let (path, lead) = derived::obturator_internus(g)?;
                (path, None, lead)
            }
            PathSource::ObturatorExternus => {
                let (path, lead) = derived::obturator_externus(g, keys)?;
                (path, None, lead)
            }
            PathSource::VastusMedialisOblique => {
                let (path, lead) = derived::vastus_medialis_oblique(g, keys)?;
                (path, Some(WrapSurface::PatellarCylinder), lead)
            }
        };
        let mut source = format!("{lead}. Path: {}.", segments_phrase(&path));
        if !notes.is_empty() {
            source.push_str(&format!(" {}.", notes.join("; ")));
        }
        source.push_str(&format!(" PCSA {} cm² (Brand et al. 1982). Belly segment {}: {}.", spec.pcsa_cm2, spec.belly, spec.belly_reason));
        out.push(DbMuscle {
            name: spec.name.into(),
            short: spec.short.into(),
            group: spec.group.into(),
            pcsa_cm2: spec.pcsa_cm2,
            belly_segment: spec.belly,
            wrap,
            distal_site: spec.distal_site.map(String::from),
            path,
            source,
            strength: BTreeMap::new(),
        });
    }
    for (m, values) in out.iter_mut().zip(super::strength::values(g)?) {
        m.strength = values;
    }
    // Every gait2392 right-leg muscle is either used or deliberately omitted.
    let used: Vec<&str> = COMPONENTS
        .iter()
        .flat_map(|c| match c.path {
            PathSource::Gait(n) | PathSource::Quadriceps(n) => vec![n],
            PathSource::GlutealPart { part, dropped, .. } => vec![part, dropped],
            _ => vec![],
        })
        .collect();
    for name in g.model.muscles.keys().filter(|n| n.ends_with("_r")) {
        let leg = g.model.muscles[name].points.iter().all(|p| p.body() != "torso");
        if leg && !used.contains(&name.as_str()) && !OMITTED.iter().any(|(n, _)| n == name) {
            return Err(format!("gait2392 right-leg muscle {name} is neither mapped nor listed as omitted"));
        }
    }
    Ok(out)
}
