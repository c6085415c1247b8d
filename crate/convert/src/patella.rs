//! The database's patellar mechanism block (method.md §7b): the ligament's tibial insertion
//! from the MRI-based child model of Falisse et al. (2020), its length from gait2392's own
//! patella-tracking points, the patellar tendon angle and force ratio from the literature.

use super::landmarks::KeyPoints;
use super::osim::OsimPathPoint;
use super::{Gait2392, round_m};
use kneeload::geom::v3;
use kneeload::model::database::DbPatella;
use std::collections::BTreeMap;

/// The child MRI model's patellar ligament (`pat_lig_r` of subject1_MRI.osim, Falisse et al.
/// 2020, Front Hum Neurosci; github.com/antoinefalisse/predictcpgait, MIT licence, shipped as
/// crate/data/LICENSE-child-mri-model; ../shared/data/child-mri-model): its tibial point relative
/// to the child's KJC (the midpoint of RLE and RME) at knee flexion 0, in the child's tibia_r
/// axes (X anterior, Y proximal, Z lateral; the knee flexes about Z, as gait2392's), m. Printed
/// by tests/opensim/child_patellar_ligament.py.
const CHILD_LIGAMENT_FROM_KJC_M: [f64; 3] = [0.0199998, -0.0377090, 0.0051204];
/// The child's shank length, KJC to AJC (the midpoint of RLM and RMM), m (the same script).
const CHILD_SHANK_LENGTH_M: f64 = 0.3702760;

/// The quadriceps whose moving (patellar) points give the ligament length.
const QUADRICEPS: [&str; 4] = ["rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r"];

/// Patellar tendon angle against knee flexion, deg: van Eijden et al. 1985, Fig. 3, at 10 deg
/// steps (as digitised for the nms-dyn model).
const TENDON_ANGLE_DEG: [[f64; 2]; 13] = [
    [0.0, 20.62],
    [10.0, 19.19],
    [20.0, 15.88],
    [30.0, 13.74],
    [40.0, 11.61],
    [50.0, 8.29],
    [60.0, 4.98],
    [70.0, 1.90],
    [80.0, -1.90],
    [90.0, -6.64],
    [100.0, -9.72],
    [110.0, -13.74],
    [120.0, -17.30],
];

/// Patellar ligament force over quadriceps tendon force against knee flexion (a smooth curve
/// through the published values: see the source note).
const FORCE_RATIO: [[f64; 2]; 13] = [
    [0.0, 1.05],
    [10.0, 1.06],
    [20.0, 1.02],
    [30.0, 0.96],
    [40.0, 0.90],
    [50.0, 0.85],
    [60.0, 0.80],
    [70.0, 0.76],
    [80.0, 0.72],
    [90.0, 0.69],
    [100.0, 0.66],
    [110.0, 0.64],
    [120.0, 0.62],
];

/// The block for the default database.
pub fn patella(g: &Gait2392, keys: &KeyPoints) -> Result<DbPatella, String> {
    // The ligament's insertion: the child's, from gait2392's KJC in the same tibial axes, scaled
    // by the ratio of the shank lengths (KJC to AJC) in all three directions.
    let (kjc, ajc) = (g.point_in("femur_r", &keys.kjc(), "tibia_r")?, keys.ajc());
    let factor = (kjc - ajc).norm() / CHILD_SHANK_LENGTH_M;
    let insertion = kjc + v3(CHILD_LIGAMENT_FROM_KJC_M) * factor;
    let offset = (insertion - keys.tt).map(round_m);
    let insertion = keys.tt + offset;
    let zero = BTreeMap::new();
    let mut lengths = Vec::new();
    for name in QUADRICEPS {
        let m = g.muscle(name)?;
        let moving = m
            .points
            .iter()
            .find(|p| matches!(p, OsimPathPoint::Moving { .. }))
            .ok_or_else(|| format!("{name} has no patellar moving point"))?;
        let p = g.point_in(moving.body(), &moving.location(&zero), "tibia_r")?;
        lengths.push((p - insertion).norm());
    }
    let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
    let length = (mean * 1e4).round() / 1e4;
    Ok(DbPatella {
        ligament_length_m: length,
        ligament_length_source: format!(
            "the mean distance, at knee angle 0, from the ligament's tibial insertion (ligament_insertion_offset_m) to gait2392's \
             patellar moving points of rect_fem_r, vas_med_r, vas_int_r and vas_lat_r (where gait2392's quadriceps meet the patella, \
             {} mm), rounded to 0.1 mm: at full extension the patella point lies where gait2392's quadriceps meet its patella",
            lengths.iter().map(|l| format!("{:.1}", l * 1e3)).collect::<Vec<_>>().join(", ")
        ),
        ligament_insertion_offset_m: [offset.x, offset.y, offset.z],
        ligament_insertion_source: format!(
            "the patellar ligament's tibial insertion (pat_lig_r) of the MRI-based model of a child (Falisse et al. 2020, Front Hum \
             Neurosci, predictive gait simulations of a child with cerebral palsy: subject1_MRI.osim of \
             github.com/antoinefalisse/predictcpgait commit 93588fe, MIT licence, Copyright (c) 2020 Antoine Falisse), {:.1}, {:.1}, \
             {:.1} mm from the child's KJC at full extension in its tibia axes (tests/opensim/child_patellar_ligament.py), scaled by \
             gait2392's shank length over the child's (KJC to the malleoli's midpoint, {:.1} / {:.1} mm) and placed from gait2392's \
             KJC: {:.1}, {:.1}, {:.1} mm from RTT, where gait2392's quadriceps insert (RTT, the tibia mesh's most anterior vertex in \
             its proximal third, marks the tuberosity's prominence; the ligament attaches above it, a ligament's length below the \
             patella). Used by settings.patella = \"tendon\" only; the cylinder keeps RTT",
            CHILD_LIGAMENT_FROM_KJC_M[0] * 1e3,
            CHILD_LIGAMENT_FROM_KJC_M[1] * 1e3,
            CHILD_LIGAMENT_FROM_KJC_M[2] * 1e3,
            (kjc - ajc).norm() * 1e3,
            CHILD_SHANK_LENGTH_M * 1e3,
            offset.x * 1e3,
            offset.y * 1e3,
            offset.z * 1e3
        ),
        tendon_angle_deg: TENDON_ANGLE_DEG.to_vec(),
        tendon_angle_source: "van Eijden T.M.G.J., de Boer W., Weijs W.A. (1985) The orientation of the distal part of the quadriceps \
                              femoris muscle as a function of the knee flexion-extension angle. J Biomech 18:803-809, Fig. 3 (the \
                              patellar ligament against the tibial long axis), read at 10 deg steps (as digitised for the nms-dyn model, \
                              github.com/gurchiek/nms-dyn); it crosses zero at about 75 deg. In vivo, weight-bearing (DeFrate L.E. et \
                              al. 2007, J Biomech 40:1716-1722) the tendon leans anteriorly below about 60 deg and posteriorly beyond."
            .into(),
        force_ratio: FORCE_RATIO.to_vec(),
        force_ratio_source: "a smooth curve drawn by KneeLoad through published values, not one study's table: above 1 only near \
                             extension (in vivo, dynamic MRI: the patellar tendon force exceeds the quadriceps force for knee \
                             angles of 20 deg or less; 'The effective quadriceps and patellar tendon moment arms relative to the \
                             tibiofemoral finite helical axis', J Biomech 2016, Sheehan and colleagues), falling to about \
                             0.6-0.7 in deep flexion as in the in-vitro measurements of Huberti H.H. et al. (1984, J Orthop Res \
                             2:49-54) and the patellofemoral model of van Eijden T.M.G.J. et al. (1986, J Biomech 19:219-229). A \
                             study's own table can replace it here; settings.patellar_force_ratio = \"pulley\" sets r = 1."
            .into(),
    })
}
