//! Joint kinetics from force plates: the orchestration of the inverse-dynamics stage
//! ([`crate::dynamics`]: plates, segment inertia, Newton–Euler) on a prepared trial.

use crate::dynamics::{inertia, newton_euler, plates};
use crate::geom::Vec3;
use crate::kinetics::JointKinetics;

/// Joint kinetics of a trial from its force plates: plate processing and foot assignment, the
/// segment inertial parameters of the child from the chosen table, then bottom-up Newton–Euler
/// on the (filtered) segment poses. Returns the kinetics, the ground's load on each foot per
/// motion frame and the warnings to show.
pub fn from_plates(
    trial: &crate::input::Trial,
    motion: &crate::input::Motion,
    model: &crate::model::scaling::ScaledModel,
    poses: &crate::subject::SegmentPoses,
    settings: &crate::settings::Settings,
) -> crate::error::Result<(JointKinetics, Vec<[newton_euler::Ground; 2]>, Vec<String>)> {
    use crate::anatomy::{Segment, SegmentKind, Side};
    use crate::error::Error;
    use crate::input::description::PlateFoot;
    let raw = trial.plates.as_ref().ok_or_else(|| Error::Data("no force plates in the description".into()))?;
    let mut warnings = Vec::new();
    let idset = &settings.inverse_dynamics;
    // A foot's reference point for plate assignment: the middle of CALC and mid(MT1, MT5H).
    let mut foot_mid = [Vec3::zeros(); 2];
    let mut inertia = Vec::with_capacity(2);
    for side in Side::BOTH {
        let leg = &model.legs[side.index()].static_frames;
        let (calc, toe) = heel_and_toe(trial, model, side)?;
        foot_mid[side.index()] = (calc + toe) / 2.0;
        let kjc_in_thigh = leg.thigh.point_to_local(&leg.shank.origin);
        let ajc_in_shank = leg.shank.point_to_local(&leg.foot.origin);
        let (fp, fd) = match idset.segment_table.reference_points(SegmentKind::Foot).0 {
            "ankle joint centre" => (Vec3::zeros(), toe),
            _ => {
                warnings.push(format!(
                    "{side} foot: the segment table measures the foot from heel to toe tip; mid(MT1, MT5H) stands in for the toe tip"
                ));
                (calc, toe)
            }
        };
        let age = trial.description.subject.age_years;
        let mass = trial.mass_kg;
        let mut seg = |kind: SegmentKind, p: Vec3, d: Vec3| -> crate::error::Result<inertia::SegmentInertia> {
            let (si, note) = inertia::segment_inertia(idset.segment_table, kind, mass, age, &p, &d)?;
            if let Some(n) = note
                && !warnings.contains(&n)
            {
                warnings.push(n);
            }
            Ok(si)
        };
        inertia.push(newton_euler::LegInertia {
            thigh: seg(SegmentKind::Thigh, Vec3::zeros(), kjc_in_thigh)?,
            shank: seg(SegmentKind::Shank, Vec3::zeros(), ajc_in_shank)?,
            foot: seg(SegmentKind::Foot, fp, fd)?,
        });
    }
    let inertia = [inertia[0], inertia[1]];
    let n = motion.frames();
    let foot_points: Vec<[Option<Vec3>; 2]> = (0..n)
        .map(|f| {
            Side::BOTH
                .map(|s| poses.frames[f][Segment::new(SegmentKind::Foot, s).index()].map(|fr| fr.point_to_parent(&foot_mid[s.index()])))
        })
        .collect();
    let records: Vec<plates::PlateRecord> = raw
        .iter()
        .map(|p| plates::PlateRecord {
            name: p.name.clone(),
            sample_rate_hz: p.rate_hz,
            start_time_s: p.time.first().copied().unwrap_or(0.0),
            force: p.force.clone(),
            cop: p.cop.clone(),
            free_moment: p.free_moment.clone(),
            foot: match p.foot {
                PlateFoot::Auto => None,
                PlateFoot::Left => Some(Side::Left),
                PlateFoot::Right => Some(Side::Right),
            },
        })
        .collect();
    if let (Some(p), Some(file)) = (raw.first(), trial.description.force_plates.as_ref().map(|f| f.file.as_str())) {
        idset.plates.filter.check_rate("settings.inverse_dynamics.plates.filter", p.rate_hz, file)?;
    }
    let out = plates::process_plates(&records, &motion.time, &foot_points, &idset.plates)?;
    warnings.extend(out.warnings.iter().cloned());
    let leg_poses: Vec<[newton_euler::LegPose; 2]> = (0..n)
        .map(|f| {
            Side::BOTH.map(|s| {
                let g = |k: SegmentKind| poses.frames[f][Segment::new(k, s).index()];
                newton_euler::LegPose { thigh: g(SegmentKind::Thigh), shank: g(SegmentKind::Shank), foot: g(SegmentKind::Foot) }
            })
        })
        .collect();
    let ne = newton_euler::NewtonEulerSettings { gravity: [0.0, -settings.gravity, 0.0] };
    let ground = out.ground();
    let k = newton_euler::inverse_dynamics(motion.rate_hz, &leg_poses, &ground, &inertia, &ne)?;
    Ok((k, ground, warnings))
}

/// The heel (CALC) and the toe (the middle of MT1 and MT5H) of `side`'s foot in its anatomical
/// frame (m), from the static trial: the foot's plate-assignment point lies between them and the
/// gait events' kinematic method follows them.
pub fn heel_and_toe(
    trial: &crate::input::Trial,
    model: &crate::model::scaling::ScaledModel,
    side: crate::anatomy::Side,
) -> crate::error::Result<(Vec3, Vec3)> {
    use crate::anatomy::{Landmark, LandmarkKind};
    let foot = &model.legs[side.index()].static_frames.foot;
    let lm = |k: LandmarkKind| {
        trial
            .static_landmarks
            .get(&Landmark::new(k, side))
            .copied()
            .ok_or_else(|| crate::error::Error::Data(format!("static trial: landmark {} missing", Landmark::new(k, side))))
    };
    Ok((foot.point_to_local(&lm(LandmarkKind::CALC)?), foot.point_to_local(&((lm(LandmarkKind::MT1)? + lm(LandmarkKind::MT5H)?) / 2.0))))
}
