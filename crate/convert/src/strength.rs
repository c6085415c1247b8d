//! The database's muscle strength sets beside the study's Brand et al. (1982) PCSA
//! (`settings.muscle_strength`):
//!
//! - `gait2392`: gait2392's maximum isometric forces as equivalent PCSA at 1 MPa
//!   (PCSA = F_max / 100 N/cm²), so that with the default σ_max each muscle's maximal force is
//!   gait2392's, as in OpenSim's static optimisation of that model.
//! - `rajagopal2016`: the PCSA of Rajagopal et al. (2016), computed there from the muscle
//!   volumes that Handsfield et al. (2014) measured by MRI in 24 young adults and the optimal
//!   fibre lengths of Ward et al. (2009, 21 cadavers): PCSA = F_max / 60 N/cm², the specific
//!   tension Rajagopal et al. used.
//!
//! Where the study's component and the source muscle differ, the rule is stated in each value's
//! source note: a three-part gluteal muscle's middle part is folded into the two parts in
//! proportion to their own values (Rajagopal's middle parts are not in the shipped table, so
//! gait2392's proportions stand in); vastus medialis is shared between the study's vastus
//! medialis and vastus medialis oblique as the study's PCSA share it (half each); a component
//! the source lacks (the obturators, and in `rajagopal2016` the gemelli, pectineus and quadratus
//! femoris) takes the study's PCSA times the median ratio of the set's values to the study's
//! over the components both have.

use super::Gait2392;
use super::muscles::{COMPONENTS, ComponentSpec, PathSource};
use kneeload::model::database::{StrengthSet, StrengthValue};
use std::collections::BTreeMap;

/// Name of the gait2392 set.
pub const GAIT2392: &str = "gait2392";
/// Name of the Rajagopal et al. 2016 set.
pub const RAJAGOPAL2016: &str = "rajagopal2016";

/// Rajagopal et al. (2016) PCSA, cm² (F_max / 60 N/cm²), of the study's components that model
/// has, with its muscle names. Adductor magnus: Rajagopal's proximal, middle and ischiocondylar
/// parts stand for the study's three parts; its distal part has no counterpart and is left out.
const RAJAGOPAL: [(&str, &str, f64); 33] = [
    ("adductor brevis", "addbrev_r", 10.43),
    ("adductor longus", "addlong_r", 15.28),
    ("adductor magnus anterior-superior", "addmagProx_r", 9.955),
    ("adductor magnus middle", "addmagMid_r", 9.955),
    ("adductor magnus posterior-inferior", "addmagIsch_r", 9.955),
    ("biceps femoris long head", "bflh_r", 21.886),
    ("biceps femoris short head", "bfsh_r", 9.285),
    ("extensor digitorum longus", "edl_r", 10.058),
    ("extensor hallucis longus", "ehl_r", 4.764),
    ("flexor digitorum longus", "fdl_r", 7.053),
    ("flexor hallucis longus", "fhl_r", 15.131),
    ("gastrocnemius lateral", "gaslat_r", 26.251),
    ("gastrocnemius medial", "gasmed_r", 51.925),
    ("gluteus maximus inferior", "glmax3_r", 15.796),
    ("gluteus maximus superior", "glmax1_r", 16.396),
    ("gluteus medius anterior", "glmed1_r", 18.224),
    ("gluteus medius posterior", "glmed3_r", 14.52),
    ("gluteus minimus anterior", "glmin1_r", 6.234),
    ("gluteus minimus posterior", "glmin3_r", 7.446),
    ("gracilis", "grac_r", 4.689),
    ("iliacus", "iliacus_r", 17.019),
    ("peroneus brevis", "perbrev_r", 8.687),
    ("peroneus longus", "perlong_r", 18.59),
    ("piriformis", "piri_r", 17.163),
    ("psoas", "psoas_r", 23.78),
    ("rectus femoris", "recfem_r", 36.529),
    ("sartorius", "sart_r", 4.157),
    ("semimembranosus", "semimem_r", 36.683),
    ("semitendinosus", "semiten_r", 9.855),
    ("soleus", "soleus_r", 103.247),
    ("tensor fasciae latae", "tfl_r", 6.853),
    ("tibialis anterior", "tibant_r", 20.458),
    ("tibialis posterior", "tibpost_r", 28.836),
];
/// Rajagopal's vastus medialis, intermedius and lateralis (vastus medialis shared with the
/// study's oblique part).
const RAJAGOPAL_VASTI: [(&str, &str, f64); 3] =
    [("vastus intermedius", "vasint_r", 28.289), ("vastus lateralis", "vaslat_r", 85.813), ("vastus medialis", "vasmed_r", 45.797)];

/// The two sets' descriptions, for the database's `strength_sets`.
pub fn sets(commit: &str) -> Vec<StrengthSet> {
    vec![
        StrengthSet {
            name: GAIT2392.into(),
            description: "OpenSim gait2392's maximum isometric forces as equivalent PCSA at 1 MPa (PCSA = F_max / 100 N/cm²): \
                          with the default sigma_max each muscle's maximal force is gait2392's. Gluteal middle parts folded \
                          in, vastus medialis shared with the oblique part, the obturators estimated: see each value's source."
                .into(),
            credit: format!(
                "Maximum isometric forces of OpenSim gait2392 (gait2392_thelen2003muscle.osim, \
                 github.com/opensim-org/opensim-models commit {commit}; Delp et al. 1990, Anderson & Pandy 1999), CC BY 3.0."
            ),
        },
        StrengthSet {
            name: RAJAGOPAL2016.into(),
            description: "PCSA of Rajagopal et al. (2016) (F_max / 60 N/cm²), from muscle volumes measured by MRI \
                          in young adults (Handsfield et al. 2014) and cadaver fibre lengths (Ward et al. 2009). \
                          Gluteal middle parts folded in with gait2392's proportions, vastus medialis shared with \
                          the oblique part, the components the model lacks estimated: see each value's source."
                .into(),
            credit: "Rajagopal A., Dembia C.L., DeMers M.S., Delp D.D., Hicks J.L., Delp S.L. (2016) Full-body musculoskeletal \
                     model for muscle-driven simulation of human gait. IEEE Trans Biomed Eng 63:2068-2079; Handsfield G.G., Meyer \
                     C.H., Hart J.M., Abel M.F., Blemker S.S. (2014) Relationships of 35 lower limb muscles to height and body \
                     mass quantified using MRI. J Biomech 47:631-638; Ward S.R., Eng C.M., Smallwood L.H., Lieber R.L. (2009) Are \
                     current measurements of lower extremity muscle architecture accurate? Clin Orthop Relat Res 467:1074-1082."
                .into(),
        },
    ]
}

/// A value, or `None` where the source lacks the component.
type Raw = Option<(f64, String)>;

fn gait2392_value(g: &Gait2392, spec: &ComponentSpec) -> Result<Raw, String> {
    let f = |name: &str| g.muscle(name).map(|m| m.max_isometric_force_n);
    Ok(match spec.path {
        PathSource::Gait(n) => Some((f(n)? / 100.0, format!("gait2392 {n} max_isometric_force {} N / 100 N/cm²", f(n)?))),
        PathSource::Quadriceps("vas_med_r") => {
            let v = f("vas_med_r")?;
            Some((
                v / 200.0,
                format!(
                    "half of gait2392 vas_med_r max_isometric_force {v} N / 100 N/cm² \
                     (shared with vastus medialis oblique, as the study's PCSA share it)"
                ),
            ))
        }
        PathSource::Quadriceps(n) => Some((f(n)? / 100.0, format!("gait2392 {n} max_isometric_force {} N / 100 N/cm²", f(n)?))),
        PathSource::VastusMedialisOblique => {
            let v = f("vas_med_r")?;
            Some((
                v / 200.0,
                format!(
                    "half of gait2392 vas_med_r max_isometric_force {v} N / 100 N/cm² \
                     (shared with vastus medialis, as the study's PCSA share it)"
                ),
            ))
        }
        PathSource::GlutealPart { part, dropped, other, .. } => {
            let (p, d, o) = (f(part)?, f(dropped)?, f(other)?);
            let v = p + d * p / (p + o);
            Some((
                v / 100.0,
                format!(
                    "gait2392 {part} {p} N plus its share of the middle part {dropped} {d} \
                     N in proportion to {part} and {other} ({o} N): {:.1} N / 100 N/cm²",
                    v
                ),
            ))
        }
        PathSource::ObturatorInternus | PathSource::ObturatorExternus => None,
    })
}

fn rajagopal_value(g: &Gait2392, spec: &ComponentSpec) -> Result<Raw, String> {
    if let Some((_, n, v)) = RAJAGOPAL.iter().chain(&RAJAGOPAL_VASTI).find(|(c, _, _)| *c == spec.name) {
        return Ok(Some(match spec.path {
            PathSource::GlutealPart { part, dropped, other, .. } => {
                let f = |name: &str| g.muscle(name).map(|m| m.max_isometric_force_n);
                let (p, d, o) = (f(part)?, f(dropped)?, f(other)?);
                let k = (p + d + o) / (p + o);
                (
                    v * k,
                    format!(
                        "Rajagopal et al. 2016 {n} {v} cm², times {k:.4} for the middle part \
                         folded in (gait2392's proportions: ({p} + {d} + {o}) / ({p} + {o}) N)"
                    ),
                )
            }
            _ if spec.name == "vastus medialis" => {
                (v / 2.0, format!("half of Rajagopal et al. 2016 {n} {v} cm² (shared with vastus medialis oblique)"))
            }
            _ => (*v, format!("Rajagopal et al. 2016 {n} {v} cm²")),
        }));
    }
    if spec.name == "vastus medialis oblique" {
        let (_, n, v) = RAJAGOPAL_VASTI[2];
        return Ok(Some((v / 2.0, format!("half of Rajagopal et al. 2016 {n} {v} cm² (shared with vastus medialis)"))));
    }
    Ok(None)
}

/// Every component's values in the two sets, in [`COMPONENTS`] order.
pub fn values(g: &Gait2392) -> Result<Vec<BTreeMap<String, StrengthValue>>, String> {
    let mut out: Vec<BTreeMap<String, StrengthValue>> = vec![BTreeMap::new(); COMPONENTS.len()];
    for (set, value) in
        [(GAIT2392, gait2392_value as fn(&Gait2392, &ComponentSpec) -> Result<Raw, String>), (RAJAGOPAL2016, rajagopal_value)]
    {
        let raw: Vec<Raw> = COMPONENTS.iter().map(|c| value(g, c)).collect::<Result<_, _>>()?;
        let mut ratios: Vec<f64> = raw.iter().zip(&COMPONENTS).filter_map(|(r, c)| r.as_ref().map(|(v, _)| v / c.pcsa_cm2)).collect();
        ratios.sort_by(f64::total_cmp);
        let median = match ratios.len() {
            0 => return Err(format!("strength set {set}: no value")),
            n if n % 2 == 1 => ratios[n / 2],
            n => (ratios[n / 2 - 1] + ratios[n / 2]) / 2.0,
        };
        for ((r, c), o) in raw.into_iter().zip(&COMPONENTS).zip(out.iter_mut()) {
            let (v, source) = r.unwrap_or_else(|| {
                (
                    c.pcsa_cm2 * median,
                    format!(
                        "not in the source: the study's PCSA {} cm² times {median:.4}, the median \
                         ratio of the set's values to the study's over the {} components both have",
                        c.pcsa_cm2,
                        ratios.len()
                    ),
                )
            });
            // 0.001 cm²: the values' own precision.
            o.insert(set.to_string(), StrengthValue { pcsa_cm2: (v * 1000.0).round() / 1000.0, source });
        }
    }
    Ok(out)
}
