#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The patellar mechanism (method.md §7b) against published data, and the model's
//! physics with it: the tendon angle against the in-vivo curves, continuity, moment balance
//! with the ligament's line, the patella's own equilibrium, and the study's analyses running
//! with it.
//!
//! References: the patellar tendon angle of van Eijden et al. (1985, J Biomech 18:803-809) and
//! DeFrate et al. (2007, J Biomech 40:1716-1722: anterior below about 60 deg, posterior
//! beyond); the patellar tendon moment arm in vivo by MRI (42.6 ± 4.2, 39.9 ± 3.0, 37.7 ± 2.9
//! and 36.2 ± 2.9 mm at 0, 20, 40 and 60 deg; Arch Bone Jt Surg 2020, PMC7547162); the
//! effective quadriceps moment arm in vivo by dynamic MRI (31.5-47.1 mm between 50 and 10 deg,
//! J Biomech 2016, PMC4662057); OpenSim's gait2392 knee moment arms
//! (tests/data/opensim_gait2392_knee_moment_arms.csv, written by
//! tests/opensim/gait2392_knee_moment_arms.py).

mod common;

use common::{fixture, shared, trial};
use kneeload::analysis::curves::{KneeCurves, default_angles, knee_curves, neutral_model};
use kneeload::anatomy::{JointKind, Side};
use kneeload::model::anatomical::joint_angles;
use kneeload::model::database::Database;
use kneeload::model::paths::{PathWorkspace, leg_lines};
use kneeload::pipeline;
use kneeload::settings::{KneeKinematics, PatellaMechanism, PatellarForceRatio, Settings};

/// The database scaled onto itself (factors 1), right leg.
fn neutral(mechanism: PatellaMechanism) -> KneeCurves {
    neutral_with(mechanism, KneeKinematics::Hinge)
}

/// The same with the knee's kinematics `knee`.
fn neutral_with(mechanism: PatellaMechanism, knee: KneeKinematics) -> KneeCurves {
    let db = Database::default_database();
    let m = neutral_model(&db, &Settings { patella: mechanism, knee, ..Default::default() }).unwrap();
    knee_curves(&m, &db, Side::Right, &default_angles()).unwrap()
}

/// The value at knee flexion `deg` (the curves are drawn at whole degrees).
fn at(c: &KneeCurves, v: &[f64], deg: f64) -> f64 {
    let k = c.knee_flexion_deg.iter().position(|a| (a - deg).abs() < 1e-9).unwrap();
    v[k]
}

/// OpenSim gait2392's knee flexion moment arm of `muscle` (mm, flexors +) at each tabulated angle.
fn opensim(muscle: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(fixture("../tests/data/opensim_gait2392_knee_moment_arms.csv")).unwrap();
    let mut lines = text.lines();
    let col = lines.next().unwrap().split(',').position(|h| h == muscle).unwrap();
    lines.map(|l| l.split(',').collect::<Vec<_>>()).map(|c| (c[0].parse().unwrap(), c[col].parse().unwrap())).collect()
}

#[test]
fn the_patellar_tendon_angle_crosses_zero_between_55_and_85_deg_inside_the_in_vivo_bands() {
    let c = neutral(PatellaMechanism::Tendon);
    let a = &c.tendon_angle_deg;
    let k = (1..a.len()).find(|&k| a[k - 1] > 0.0 && a[k] <= 0.0).expect("the angle changes sign");
    let zero = c.knee_flexion_deg[k - 1] + a[k - 1] / (a[k - 1] - a[k]) * (c.knee_flexion_deg[k] - c.knee_flexion_deg[k - 1]);
    assert!((55.0..=85.0).contains(&zero), "zero crossing at {zero:.1} deg");
    assert!(a.windows(2).all(|w| w[1] <= w[0] + 1e-9), "the ligament tilts back steadily with flexion");
    // van Eijden et al. 1985's curve within 5 deg, and DeFrate et al. 2007's in-vivo sign: anterior
    // below about 60 deg, posterior beyond.
    for (deg, low, high) in [(0.0, 15.0, 26.0), (30.0, 8.0, 19.0), (60.0, -1.0, 10.0), (90.0, -12.0, -1.0)] {
        let v = at(&c, a, deg);
        assert!((low..=high).contains(&v), "tendon angle {v:.2} deg at {deg} deg, expected {low} to {high}");
    }
    println!("tendon angle zero crossing: {zero:.1} deg");
}

#[test]
fn the_cylinder_keeps_one_tendon_angle_and_the_tendon_mechanism_turns_it() {
    // The cylinder's defect that §7b answers: concentric with the hinge, its last tangent to the
    // tuberosity keeps its angle to the tibia in every wrapped posture.
    let cyl = neutral(PatellaMechanism::Cylinder);
    let (lo, hi) = cyl.tendon_angle_deg.iter().fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(hi - lo < 1.0, "cylinder: tendon angle {lo:.2} to {hi:.2} deg");
    let ten = neutral(PatellaMechanism::Tendon);
    let span = ten.tendon_angle_deg[0] - ten.tendon_angle_deg[120];
    assert!(span > 30.0, "tendon: the angle turns by {span:.1} deg over 0-120 deg");
    // r(θ): the table, and 1 with the cylinder.
    assert!(cyl.force_ratio.iter().all(|r| *r == 1.0));
    assert!((at(&ten, &ten.force_ratio, 0.0) - 1.05).abs() < 1e-12 && (at(&ten, &ten.force_ratio, 90.0) - 0.69).abs() < 1e-12);
}

#[test]
fn knee_moment_arms_are_continuous_in_knee_angle() {
    // No jump of more than 1 mm: on a 0.1 deg grid no knee-crossing muscle's arm changes by more
    // than 1 mm from one angle to the next. gait2392's conditional via points do make small
    // jumps (the medial gastrocnemius's, 0.56 mm at 45 deg, in OpenSim too); the largest is
    // printed.
    let db = Database::default_database();
    let fine: Vec<f64> = (0..=1200).map(|k| k as f64 * 0.1).collect();
    for mech in [PatellaMechanism::Cylinder, PatellaMechanism::Tendon] {
        let m = neutral_model(&db, &Settings { patella: mech, ..Default::default() }).unwrap();
        let c = knee_curves(&m, &db, Side::Right, &fine).unwrap();
        assert!(c.muscles.len() >= 13, "{} knee-crossing muscles", c.muscles.len());
        let mut steepest = (0.0f64, String::new());
        for m in &c.muscles {
            for (k, w) in m.moment_arm_mm.windows(2).enumerate() {
                let step = (w[1] - w[0]).abs();
                if step > steepest.0 {
                    steepest = (step, format!("{} at {:.1} deg", m.short, c.knee_flexion_deg[k]));
                }
                assert!(
                    step <= 1.0,
                    "{}: {}: {:.3} -> {:.3} mm between {:.1} and {:.1} deg",
                    mech.name(),
                    m.short,
                    w[0],
                    w[1],
                    c.knee_flexion_deg[k],
                    c.knee_flexion_deg[k + 1]
                );
            }
        }
        println!("{}: largest change of a knee moment arm over 0.1 deg: {:.2} mm ({})", mech.name(), steepest.0, steepest.1);
    }
}

#[test]
fn acceptance_the_effective_quadriceps_moment_arm_lies_in_the_in_vivo_range_at_0_30_60_90_deg() {
    // With the rolling knee: about its instantaneous centre, where the knee's moment is balanced
    // (about the hinge's KJC, 37.0 / 30.1 / 20.7 / 12.2 mm, the arm falls below the bands from
    // 30 deg on: the femur's rollback is what keeps the in-vivo arm up in flexion). The ligament
    // inserts at the child MRI model's point (the database's `ligament_insertion_offset_m`);
    // from gait2392's RTT the arm was 71.1 / 56.4 / 40.1 / 26.7 mm, above the bands to 60 deg.
    let hinge = neutral(PatellaMechanism::Tendon);
    let at_hinge: Vec<String> =
        [0.0, 30.0, 60.0, 90.0].iter().map(|d| format!("{:.1}", at(&hinge, &hinge.effective_quadriceps_mm, *d))).collect();
    println!("effective quadriceps moment arm about the hinge: {} mm", at_hinge.join(" / "));
    let c = neutral_with(PatellaMechanism::Tendon, KneeKinematics::Rolling);
    let gait2392: Vec<(f64, f64)> = opensim("vas_int_r");
    let g = |deg: f64| -gait2392.iter().find(|(a, _)| *a == deg).unwrap().1;
    for (deg, low, high) in [
        (0.0, (42.6 - 8.4) * 1.05, (42.6 + 8.4) * 1.05),
        (30.0, 31.5, 47.1),
        (60.0, (36.2 - 5.8) * 0.8, (36.2 + 5.8) * 0.8),
        (90.0, 0.7 * g(90.0), 1.3 * g(90.0)),
    ] {
        let v = at(&c, &c.effective_quadriceps_mm, deg);
        println!("{deg} deg: {v:.1} mm (in vivo {low:.1} to {high:.1})");
        assert!((low..=high).contains(&v), "{deg} deg: {v:.1} mm, expected {low:.1} to {high:.1}");
    }
}

#[test]
fn the_model_s_knee_moment_arms_beside_opensim_s_gait2392() {
    // Not a target (the model's knee is a hinge at the epicondylar axis, gait2392's translates),
    // but the comparison a researcher makes: printed, and the signs must agree.
    let ten = neutral(PatellaMechanism::Tendon);
    let cyl = neutral(PatellaMechanism::Cylinder);
    for (short, osim) in [("VI", "vas_int_r"), ("RF", "rect_fem_r"), ("SM", "semimem_r"), ("BFSH", "bifemsh_r"), ("GASM", "med_gas_r")] {
        let m = |c: &KneeCurves| c.muscles.iter().find(|m| m.short == short).unwrap().moment_arm_mm.clone();
        let (t, cy) = (m(&ten), m(&cyl));
        let mut row = format!("{short:<5}");
        for (deg, o) in opensim(osim).into_iter().filter(|(d, _)| *d as i64 % 30 == 0) {
            let (a, b) = (at(&ten, &t, deg), at(&cyl, &cy, deg));
            row += &format!("  {deg:>3}: tendon {a:>6.1} cylinder {b:>6.1} OpenSim {o:>6.1}");
            if deg <= 90.0 {
                assert_eq!(a.signum(), o.signum(), "{short} at {deg} deg: {a} vs OpenSim {o}");
            }
        }
        println!("{row}");
    }
}

/// The demo child run with `patella`, and its prepared trial.
fn demo(patella: PatellaMechanism, ratio: PatellarForceRatio) -> (Database, pipeline::Prepared, pipeline::Results) {
    common::demo_run_with(Database::default_database(), |s| {
        s.patella = patella;
        s.patellar_force_ratio = ratio;
    })
}

#[test]
fn with_the_tendon_the_demo_solves_every_frame_and_the_ligament_balances_the_knee() {
    for ratio in [PatellarForceRatio::Published, PatellarForceRatio::Pulley] {
        let (db, p, r) = demo(PatellaMechanism::Tendon, ratio);
        // The hinge (the demo's knee) is the combination the run warns about (method.md §7b).
        assert!(p.warnings.iter().any(|w| w.contains("patella \"tendon\" on knee \"hinge\"")), "{:?}", p.warnings);
        let s = kneeload::report::summary(&r, 0.0);
        assert_eq!(s.solved_exact, s.frames, "{ratio:?}: every frame exact");
        assert!(s.max_moment_residual_nm <= 1e-9, "{ratio:?}: residual {}", s.max_moment_residual_nm);
        let n = db.muscles.len();
        // Independently of the QP: at some frames, the knee's moment about its axis from the
        // ligament (r f (S - c) × unit(P - S)) and the other muscles equals the net moment; and the
        // patella is in equilibrium: F_pf + Σ f (u_q + r u_l) = 0, |F_pf| as reported.
        for f in (0..r.frames.len()).step_by(230) {
            for side in Side::BOTH {
                let leg = &p.model.legs[side.index()];
                let pat = leg.patella.as_ref().unwrap();
                let poses = pipeline::leg_poses(&p.poses, f, side).unwrap();
                let ang = joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
                let mut lines = Vec::new();
                leg_lines(leg, &poses, &ang, &mut PathWorkspace::default(), &mut lines).unwrap();
                let c = poses.joint_centre(JointKind::Knee);
                let axis = poses.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
                let forces = &r.forces_n[(f * 2 + side.index()) * n..(f * 2 + side.index() + 1) * n];
                let r_theta = pat.force_ratio(ang.knee_flexion);
                let (mut moment, mut patella_load) = (0.0, kneeload::geom::Vec3::zeros());
                for (i, m) in leg.muscles.iter().enumerate() {
                    let Some(line) = &lines[i].joints[JointKind::Knee.index()] else { continue };
                    if m.wraps {
                        let s_pt = line.insertion;
                        let p_pt = pat.patella_point(&s_pt, &poses.shank, ang.knee_flexion);
                        let last_thigh = m.points.iter().rev().find(|q| q.segment <= kneeload::anatomy::SegmentKind::Thigh).unwrap();
                        // Its last point above the knee: on the thigh, or the pelvis for the rectus femoris.
                        let q_pt = poses.of(last_thigh.segment).point_to_parent(&last_thigh.local);
                        let u_l = (s_pt - p_pt).normalize();
                        let u_q = (q_pt - p_pt).normalize();
                        moment += r_theta * forces[i] * (s_pt - c).cross(&(-u_l)).dot(&axis);
                        patella_load += (u_q + u_l * r_theta) * forces[i];
                    } else {
                        moment += forces[i] * (line.insertion - c).cross(&line.direction).dot(&axis);
                    }
                }
                let net = p.kinetics.frames[f][side.index()][1].unwrap().moment.dot(&axis);
                assert!((moment - net).abs() <= 1e-8 * net.abs().max(1.0), "{ratio:?} frame {f} {side}: {moment} vs {net} N·m");
                let pf = r.frames[f][side.index()].patellofemoral_bw;
                assert!(
                    (patella_load.norm() / r.body_weight_n - pf).abs() < 1e-12,
                    "{ratio:?} frame {f} {side}: {pf} vs {}",
                    patella_load.norm() / r.body_weight_n
                );
            }
        }
    }
}

#[test]
fn the_tendon_tilts_the_shear_back_as_the_knee_flexes() {
    // What the mechanism is for: at the bottom of the squat the ligament pulls the tibia back
    // (the femur's push on it forward), so the ligament's own share of the shear is anterior
    // there, and posterior (tibia pulled forward) near extension.
    let (db, p, r) = demo(PatellaMechanism::Tendon, PatellarForceRatio::Published);
    let n = db.muscles.len();
    for side in Side::BOTH {
        let legs: Vec<_> = r.frames.iter().map(|q| &q[side.index()]).collect();
        let deep = (0..legs.len()).max_by(|a, b| legs[*a].knee_flexion_deg.total_cmp(&legs[*b].knee_flexion_deg)).unwrap();
        let leg = &p.model.legs[side.index()];
        let share = |f: usize| {
            let poses = pipeline::leg_poses(&p.poses, f, side).unwrap();
            let ang = joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
            let mut lines = Vec::new();
            leg_lines(leg, &poses, &ang, &mut PathWorkspace::default(), &mut lines).unwrap();
            let forces = &r.forces_n[(f * 2 + side.index()) * n..(f * 2 + side.index() + 1) * n];
            leg.muscles
                .iter()
                .enumerate()
                .filter(|(_, m)| m.wraps)
                .map(|(i, _)| {
                    let l = lines[i].joints[JointKind::Knee.index()].unwrap();
                    -poses.shank.vector_to_local(&(l.direction * l.gain * forces[i])).x
                })
                .sum::<f64>()
                / r.body_weight_n
        };
        assert!(
            share(deep) > 0.1,
            "{side}: the ligament's share of the AP contact force at {:.0} deg: {:.3} xBW",
            legs[deep].knee_flexion_deg,
            share(deep)
        );
        let shallow = (0..legs.len())
            .filter(|f| legs[*f].knee_flexion_deg > 20.0 && legs[*f].knee_flexion_deg < 30.0)
            .max_by(|a, b| share(*b).total_cmp(&share(*a)).reverse())
            .unwrap();
        assert!(share(shallow) < 0.0, "{side}: near extension the ligament pulls the tibia forward: {:.3} xBW", share(shallow));
    }
}

#[test]
fn every_cost_function_and_both_solvers_run_with_the_tendon() {
    use kneeload::settings::{CostFunction, SolverKind};
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    for cost in [
        CostFunction::SumForces,
        CostFunction::SquaredForces,
        CostFunction::SumStresses,
        CostFunction::SquaredStresses,
        CostFunction::CubedStresses,
    ] {
        let mut s = Settings { patella: PatellaMechanism::Tendon, cost_function: cost, ..t.description.settings.clone() };
        if !matches!(cost, CostFunction::SquaredForces | CostFunction::SquaredStresses) {
            s.solver.solver = SolverKind::Clarabel;
        }
        let mut short = t.clone();
        short.motion.time.truncate(400);
        for v in short.motion.markers.values_mut() {
            v.truncate(400);
        }
        if let Some(k) = &mut short.kinetics {
            k.frames.truncate(400);
        }
        let r = pipeline::run(&short.with_settings(s.clone()), &db, Default::default()).unwrap();
        let sum = kneeload::report::summary(&r, 0.0);
        assert_eq!(sum.solved_exact + sum.relaxed_bounds, sum.frames, "{cost:?}: {} reserve, {} unsolved", sum.reserve_used, sum.unsolved);
        assert!(sum.max_moment_residual_nm <= 1e-6, "{cost:?}: residual {}", sum.max_moment_residual_nm);
        assert!(sum.peaks.left.knee_total_bw.is_finite() && r.frames.iter().any(|f| f[0].patellofemoral_bw > 0.1), "{cost:?}");
    }
}

#[test]
fn a_tubercle_transfer_and_the_sensitivity_studies_run_with_the_tendon() {
    use kneeload::analysis::{self, sensitivity, whatif};
    let t = trial(&fixture("demo-child").join("kneeload-plates.json"));
    let db = Database::default_database();
    let s = Settings { patella: PatellaMechanism::Tendon, ..t.description.settings.clone() };
    // Anteromedialisation moves the tuberosity forward: with the ligament's line that lengthens
    // the extensor arm, so the quadriceps need less force and the knee less compression.
    let c = whatif::compare(
        &t.with_settings(s.clone()),
        &db,
        &whatif::procedure("anteromedial tibial tubercle transfer", Side::Right).unwrap(),
    )
    .unwrap();
    let peak = |side: Side, what: &str| c.peaks.iter().find(|p| p.side == side && p.outcome == what).unwrap().clone();
    let dp = peak(Side::Right, "knee_dp_bw");
    assert!(dp.modified > dp.baseline + 0.05, "right compression {:.3} -> {:.3} xBW", dp.baseline, dp.modified);
    let left = peak(Side::Left, "knee_dp_bw");
    assert_eq!(left.baseline, left.modified, "the left leg is not operated");
    // GRF and MAS studies.
    let r = pipeline::run(&t.with_settings(s.clone()), &db, Default::default()).unwrap();
    let reps = analysis::analyse(&r, t.motion.rate_hz, &Default::default()).repetitions;
    let rows = sensitivity::grf(&t.with_settings(s.clone()), &db, &reps, 0.05).unwrap();
    assert!(rows.iter().all(|row| row.change.is_finite()), "GRF rows finite");
    let p = pipeline::prepare(&t.with_settings(s.clone()), &db).unwrap();
    let complete: Vec<_> = reps.iter().copied().filter(|r| r.complete).take(2).collect();
    let baseline = sensitivity::mas_baseline(&p, &db, &complete);
    let tasks: Vec<_> = sensitivity::mas_plan(&db, 2).into_iter().filter(|t| t.site == 0).collect();
    let outcomes: Vec<_> = tasks.iter().map(|t| sensitivity::mas_run(&p, &db, &complete, t, 0.01).unwrap()).collect();
    let summary = sensitivity::mas_summary(&db, &tasks, &outcomes, &baseline, 0.01);
    assert!(summary.iter().any(|row| row.change != 0.0) && summary.iter().all(|row| row.change.is_finite()));
}

#[test]
fn subject01_with_the_tendon() {
    // The validation figures with the tendon mechanism, printed for the README's table (the
    // default stays the mechanism the validation supports).
    let Some(reference) = shared("subject01-walk/reference_SO_JR") else { return };
    let t = trial(&fixture("subject01-walk"));
    let db = Database::default_database();
    for patella in [PatellaMechanism::Cylinder, PatellaMechanism::Tendon] {
        let s = Settings { patella, ..t.description.settings.clone() };
        let r = pipeline::run(&t.with_settings(s.clone()), &db, Default::default()).unwrap();
        let sto = |name: &str| kneeload::io::mot::parse(&std::fs::read_to_string(reference.join(name)).unwrap(), name).unwrap();
        let v = kneeload::analysis::validation::compare(
            &r,
            &sto("subject01_JointReaction_knee_hip_ankle.sto"),
            &sto("subject01_StaticOptimization_force.sto"),
            patella.name(),
        )
        .unwrap();
        println!("{}: knee RMSE {:.3} xBW, r {:.3}, exact {:.1} %", patella.name(), v.knee_rmse_bw(), v.knee_r(), v.exact_pct());
    }
}
