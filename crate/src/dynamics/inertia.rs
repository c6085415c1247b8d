//! Segment inertial parameters of the thigh, shank (leg) and foot from published tables, scaled
//! to the subject's body mass and segment lengths (method.md §10).
//!
//! A table gives, per segment, as fractions:
//! * `mass`: segment mass / body mass;
//! * `com`: distance of the centre of mass (COM) from the table's PROXIMAL reference point, as a
//!   fraction of the distance between its proximal and distal reference points (the segment
//!   length `L`); the COM lies on the line joining them;
//! * radii of gyration about the COM, as fractions of `L`: `k_long` about the long axis (the
//!   proximal→distal line), `k_ml` about the medio-lateral axis (the segment frame's Z made
//!   perpendicular to the long axis: the flexion axis), `k_third` about the axis perpendicular to
//!   both (antero-posterior for the thigh and shank; roughly vertical for the foot).
//!
//! The inertia tensor about the COM is `I = m L² (k_long² u uᵀ + k_ml² z zᵀ + k_third² t tᵀ)`
//! with `u`, `z`, `t` those three unit axes in the segment frame.
//!
//! # Reference points the caller passes (segment frame, m)
//!
//! | | [`SegmentTable::Jensen1989`], [`SegmentTable::Winter2009`] | [`SegmentTable::DeLeva1996Male`], [`SegmentTable::DeLeva1996Female`] |
//! |---|---|---|
//! | thigh | HJC → KJC | HJC → KJC |
//! | shank | KJC → AJC | KJC → AJC (de Leva: lateral malleolus) |
//! | foot | AJC → toe reference (head of the 2nd metatarsal; mid(MT1, MT5H) stands for it) | heel (CALC) → tip of the longest toe |
//!
//! Dempster's (Winter's) thigh runs from the greater trochanter and his leg to the medial
//! malleolus; the joint centres stand for those points here, as is usual in gait analysis.
//! [`SegmentTable::reference_points`] returns these descriptions for messages.

use crate::anatomy::SegmentKind;
use crate::error::{Error, Result};
use crate::geom::{Mat3, Vec3, perpendicular_unit, unit};
use crate::settings::SegmentTable;

/// A segment's inertial fractions from a table; see the module docs for the meaning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentFractions {
    /// Segment mass / body mass.
    pub mass: f64,
    /// COM distance from the proximal reference point / segment length.
    pub com: f64,
    /// Radius of gyration about the COM around the long axis / segment length.
    pub k_long: f64,
    /// Radius of gyration about the COM around the medio-lateral (flexion) axis / length.
    pub k_ml: f64,
    /// Radius of gyration about the COM around the third axis / length.
    pub k_third: f64,
}

/// Inertial parameters of one segment of the subject, in that segment's anatomical frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentInertia {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the segment frame, m.
    pub com: Vec3,
    /// Inertia tensor about the COM, segment-frame axes, kg·m².
    pub inertia: Mat3,
}

/// Jensen's segment mass, % of body mass, at the tabulated ages: `(age yr, thigh, leg, foot)`.
///
/// * 6 yr and 18 yr: R.K. Jensen, Changes in segment inertia proportions between 4 and 20
///   years, J Biomech 22:529–536 (1989), values of its regressions at those ages as tabulated
///   in the public dataset github.com/wspr/body-segment-param (`data/regr-mass/jensen1989-6yr.csv`,
///   `data/regr-mass/jensen1989-18yr.csv`).
/// * 12 yr: R.K. Jensen, Body segment mass, radius and radius of gyration proportions of
///   children, J Biomech 19:359–368 (1986), same longitudinal sample, as tabulated in the same
///   dataset (`data/scaled-mass/jensen1986-12yr.csv`).
///
/// Jensen 1989's regression coefficients themselves (quadratic in age, per the AIST human
/// properties database summary) and its COM and radius-of-gyration regressions were not
/// found in a citable form, so they are not used.
pub const JENSEN_MASS_PERCENT: [(f64, [f64; 3]); 3] = [(6.0, [8.5, 4.6, 1.9]), (12.0, [11.0, 5.3, 2.1]), (18.0, [11.4, 4.8, 1.7])];

/// Winter 2009 Table 4.1 (Dempster): `[mass, com from proximal, ρ about the COM]` for thigh,
/// leg, foot.
const WINTER: [[f64; 3]; 3] = [[0.100, 0.433, 0.323], [0.0465, 0.433, 0.302], [0.0145, 0.50, 0.475]];

/// de Leva 1996 Table 4: `[mass %, com % from proximal, r_sag %, r_trans %, r_long %]` for
/// thigh, shank, foot; males then females. `r_trans` (about the transverse = medio-lateral
/// axis) is used as `k_ml` and `r_sag` (about the sagittal = antero-posterior axis) as
/// `k_third`; the table's own axis naming is terse, and for the thigh and shank the two differ
/// by at most 0.6 % of length, for the foot by 2 %.
const DE_LEVA: [[[f64; 5]; 3]; 2] = [
    [[14.16, 40.95, 32.9, 32.9, 14.9], [4.33, 44.59, 25.5, 24.9, 10.3], [1.37, 44.15, 25.7, 24.5, 12.4]],
    [[14.78, 36.12, 36.9, 36.4, 16.2], [4.81, 44.16, 27.1, 26.7, 9.3], [1.29, 40.14, 29.9, 27.9, 13.9]],
];

fn limb_index(kind: SegmentKind) -> Result<usize> {
    match kind {
        SegmentKind::Thigh => Ok(0),
        SegmentKind::Shank => Ok(1),
        SegmentKind::Foot => Ok(2),
        SegmentKind::Pelvis => Err(Error::Data("segment inertia: the tables here cover the thigh, shank and foot, not the pelvis".into())),
    }
}

/// Jensen's mass percentage of segment `i` (0 thigh, 1 leg, 2 foot) at `age` years:
/// piecewise-linear between the tabulated ages, clamped outside them.
fn jensen_mass_percent(i: usize, age: f64) -> f64 {
    let t = &JENSEN_MASS_PERCENT;
    if age <= t[0].0 {
        return t[0].1[i];
    }
    for w in t.windows(2) {
        let ((a0, v0), (a1, v1)) = (w[0], w[1]);
        if age <= a1 {
            return v0[i] + (v1[i] - v0[i]) * (age - a0) / (a1 - a0);
        }
    }
    t[t.len() - 1].1[i]
}

fn winter(i: usize) -> SegmentFractions {
    let [m, c, k] = WINTER[i];
    SegmentFractions { mass: m, com: c, k_long: DE_LEVA[0][i][4] / 100.0, k_ml: k, k_third: k }
}

impl SegmentTable {
    /// One line naming the table and its sources, for reports.
    pub fn description(self) -> &'static str {
        match self {
            SegmentTable::Jensen1989 => {
                "Jensen 1989/1986 paediatric mass fractions (age-interpolated, 6-18 yr); COM and radii of gyration \
                 from Dempster via Winter 2009 (Jensen's not available); longitudinal radius from de Leva 1996"
            }
            SegmentTable::Winter2009 => {
                "Dempster via Winter 2009 Table 4.1 (adult); longitudinal radius of gyration from de Leva 1996 (male)"
            }
            SegmentTable::DeLeva1996Male => "de Leva 1996 Table 4, males (adult)",
            SegmentTable::DeLeva1996Female => "de Leva 1996 Table 4, females (adult)",
        }
    }

    /// The proximal and distal reference points this table's fractions refer to, for `kind`.
    pub fn reference_points(self, kind: SegmentKind) -> (&'static str, &'static str) {
        let de_leva = matches!(self, SegmentTable::DeLeva1996Male | SegmentTable::DeLeva1996Female);
        match kind {
            SegmentKind::Pelvis => ("-", "-"),
            SegmentKind::Thigh => ("hip joint centre", "knee joint centre"),
            SegmentKind::Shank => ("knee joint centre", "ankle joint centre"),
            SegmentKind::Foot if de_leva => ("heel (calcaneus posterior)", "tip of the longest toe"),
            SegmentKind::Foot => ("ankle joint centre", "head of the 2nd metatarsal (mid MT1-MT5H)"),
        }
    }

    /// The table's fractions for a segment; `age_years` matters for [`SegmentTable::Jensen1989`]
    /// only. The note, when present, says which fallback was taken (age missing or outside the
    /// tabulated span) and is meant for the user.
    pub fn fractions(self, kind: SegmentKind, age_years: Option<f64>) -> Result<(SegmentFractions, Option<String>)> {
        let i = limb_index(kind)?;
        Ok(match self {
            SegmentTable::Winter2009 => (winter(i), None),
            SegmentTable::DeLeva1996Male | SegmentTable::DeLeva1996Female => {
                let [m, c, r_sag, r_trans, r_long] = DE_LEVA[(self == SegmentTable::DeLeva1996Female) as usize][i];
                let f = SegmentFractions {
                    mass: m / 100.0,
                    com: c / 100.0,
                    k_long: r_long / 100.0,
                    k_ml: r_trans / 100.0,
                    k_third: r_sag / 100.0,
                };
                (f, None)
            }
            SegmentTable::Jensen1989 => {
                let mut f = winter(i);
                match age_years {
                    None => (
                        f,
                        Some(format!(
                            "{kind}: no age given, so the Jensen paediatric mass fraction cannot \
                             be used; the adult Dempster/Winter 2009 fraction {} was used",
                            f.mass
                        )),
                    ),
                    Some(a) if !(a.is_finite() && a > 0.0) => {
                        return Err(Error::Data(format!("segment inertia: age {a} years is not a positive number")));
                    }
                    Some(a) => {
                        f.mass = jensen_mass_percent(i, a) / 100.0;
                        let (lo, hi) = (JENSEN_MASS_PERCENT[0].0, JENSEN_MASS_PERCENT[JENSEN_MASS_PERCENT.len() - 1].0);
                        let note = (a < lo || a > hi).then(|| {
                            format!(
                                "{kind}: age {a} yr is outside the {lo}-{hi} yr span of the \
                                 tabulated Jensen mass fractions; the {} yr value {} was used",
                                if a < lo { lo } else { hi },
                                f.mass
                            )
                        });
                        (f, note)
                    }
                }
            }
        })
    }
}

/// Scale `fractions` to a segment between `proximal` and `distal` (segment frame, m) of a
/// subject of `body_mass_kg`: see the module docs for the axes. Errors on a non-positive body
/// mass or a segment shorter than 1 mm.
pub fn scale_fractions(fractions: &SegmentFractions, body_mass_kg: f64, proximal: &Vec3, distal: &Vec3) -> Result<SegmentInertia> {
    if !(body_mass_kg.is_finite() && body_mass_kg > 0.0) {
        return Err(Error::Data(format!("segment inertia: body mass {body_mass_kg} kg is not positive")));
    }
    let d = distal - proximal;
    let len = d.norm();
    let u = match unit(&d) {
        Some(u) if len >= 1e-3 => u,
        _ => return Err(Error::Data(format!("segment inertia: segment length {len} m is too short"))),
    };
    // The flexion axis: segment Z made perpendicular to the long axis; for a segment whose long
    // axis were along Z (never so in the pipeline's frames) fall back on X.
    let z = perpendicular_unit(&Vec3::z(), &u)
        .or_else(|| perpendicular_unit(&Vec3::x(), &u))
        .ok_or_else(|| Error::Data("segment inertia: cannot build axes perpendicular to the segment".into()))?;
    let t = u.cross(&z);
    let m = fractions.mass * body_mass_kg;
    let l2 = len * len;
    let inertia = (u * u.transpose() * fractions.k_long.powi(2)
        + z * z.transpose() * fractions.k_ml.powi(2)
        + t * t.transpose() * fractions.k_third.powi(2))
        * (m * l2);
    Ok(SegmentInertia { mass_kg: m, com: proximal + d * fractions.com, inertia })
}

/// A segment's inertial parameters from `table` for a subject of `body_mass_kg` (kg) and age
/// `age_years` (years; used by [`SegmentTable::Jensen1989`]), the segment running from
/// `proximal` to `distal` (the table's reference points, see the module docs, in the segment
/// frame, m). Returns the parameters and the fallback note of [`SegmentTable::fractions`].
pub fn segment_inertia(
    table: SegmentTable,
    kind: SegmentKind,
    body_mass_kg: f64,
    age_years: Option<f64>,
    proximal: &Vec3,
    distal: &Vec3,
) -> Result<(SegmentInertia, Option<String>)> {
    let (f, note) = table.fractions(kind, age_years)?;
    Ok((scale_fractions(&f, body_mass_kg, proximal, distal)?, note))
}
