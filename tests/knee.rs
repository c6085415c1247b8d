#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The rolling knee (`settings.knee = "rolling"`, README, The model, "Knee kinematics")
//! against OpenSim and against statics: the database's table against OpenSim 4.6's own
//! evaluation of gait2392's knee_r (tests/data/opensim_gait2392_knee_kinematics.csv, written by
//! tests/opensim/gait2392_knee_kinematics.py); the knee moment arms against OpenSim's gait2392
//! (tests/data/opensim_gait2392_knee_moment_arms.csv); the moment transfer to the instantaneous
//! centre; a zero table giving the hinge back; the demo child's shear at depth; the errors.

mod common;

use common::{fixture, trial};
use kneeload::analysis::curves::{KneeCurves, knee_curves, neutral_model};
use kneeload::anatomy::{JointKind, Side};
use kneeload::model::anatomical::joint_angles;
use kneeload::model::database::Database;
use kneeload::model::paths::{PathWorkspace, balance_centre, leg_lines};
use kneeload::pipeline;
use kneeload::settings::{KneeKinematics, PatellaMechanism, PatellarForceRatio, Settings};

/// The rows of a reference CSV (after its `#` comment and header) as numbers.
fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(fixture(&format!("../tests/data/{name}"))).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect())
}

#[test]
fn the_database_s_knee_table_is_gait2392_s_knee_as_opensim_evaluates_it() {
    let db = Database::default_database();
    let k = db.knee_kinematics.as_ref().expect("the default database has a knee_kinematics block");
    let (_, rows) = reference("opensim_gait2392_knee_kinematics.csv");
    assert_eq!(k.rows.len(), rows.len());
    let mut worst = 0.0f64;
    for (ours, theirs) in k.rows.iter().zip(&rows) {
        assert_eq!(ours[0], theirs[0]);
        for c in 1..5 {
            let d = (ours[c] * 1e3 - theirs[c]).abs();
            worst = worst.max(d);
            assert!(d < 0.01, "at {} deg, column {c}: {:.4} mm vs OpenSim {:.4} mm", ours[0], ours[c] * 1e3, theirs[c]);
        }
    }
    println!("largest difference from OpenSim: {worst:.5} mm");
}

/// The neutral subject's right-leg curves with the cylinder and `knee`.
fn neutral(knee: KneeKinematics, angles: &[f64]) -> KneeCurves {
    let db = Database::default_database();
    let m = neutral_model(&db, &Settings { knee, patella: PatellaMechanism::Cylinder, ..Default::default() }).unwrap();
    knee_curves(&m, &db, Side::Right, angles).unwrap()
}

#[test]
fn with_the_rolling_knee_the_knee_moment_arms_are_opensim_s() {
    // gait2392's moment arms are OpenSim's generalised-force arms of knee_angle_r: about the
    // rolling knee's instantaneous centre. Every knee-crossing muscle but the quadriceps (which
    // KneeLoad routes over its own patellar mechanism) must follow them within 4 mm RMS over
    // 0-120 deg with the rolling knee; the hinge's are printed beside them (7-15 mm off).
    let (header, rows) = reference("opensim_gait2392_knee_moment_arms.csv");
    let angles: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let (rolling, hinge) = (neutral(KneeKinematics::Rolling, &angles), neutral(KneeKinematics::Hinge, &angles));
    assert_eq!(rolling.knee, KneeKinematics::Rolling);
    for (short, name) in [
        ("SM", "semimem_r"),
        ("ST", "semiten_r"),
        ("BFLH", "bifemlh_r"),
        ("BFSH", "bifemsh_r"),
        ("SAR", "sar_r"),
        ("TFL", "tfl_r"),
        ("GRA", "grac_r"),
        ("GASM", "med_gas_r"),
        ("GASL", "lat_gas_r"),
    ] {
        let col = header.iter().position(|h| h == name).unwrap();
        let theirs: Vec<f64> = rows.iter().map(|r| r[col]).collect();
        let rms = |c: &KneeCurves| {
            let m = c.muscles.iter().find(|m| m.short == short).unwrap();
            common::rms(m.moment_arm_mm.iter().zip(&theirs).map(|(a, b)| a - b))
        };
        let (r, h) = (rms(&rolling), rms(&hinge));
        println!("{short:<5} RMS difference from OpenSim: rolling {r:.1} mm, hinge {h:.1} mm");
        assert!(r <= 4.0, "{short}: {r:.1} mm RMS from OpenSim's gait2392 with the rolling knee");
        assert!(r < h, "{short}: the rolling knee ({r:.1} mm) is no closer to OpenSim than the hinge ({h:.1} mm)");
    }
}

/// The demo child run with `knee` and `patella`, and its prepared trial.
fn demo(knee: KneeKinematics, patella: PatellaMechanism) -> (Database, pipeline::Prepared, pipeline::Results) {
    demo_with(Database::default_database(), knee, patella)
}

fn demo_with(db: Database, knee: KneeKinematics, patella: PatellaMechanism) -> (Database, pipeline::Prepared, pipeline::Results) {
    common::demo_run_with(db, |s| {
        s.knee = knee;
        s.patella = patella;
    })
}

#[test]
fn the_contact_force_through_the_instantaneous_centre_closes_the_knee_s_balance_about_kjc() {
    // Statics of the shank and foot, independently of the QP: the net joint load (F, M about
    // KJC) is the muscles' pull plus the contact force C = F - Σ f e acting at the instantaneous
    // centre c. So about KJC and the flexion axis, M = Σ f (p - KJC) × e + (c - KJC) × C, and
    // the balance about KJC alone would be off by (c - KJC) × C. A wrong sign in the moment
    // transfer fails here.
    for patella in [PatellaMechanism::Cylinder, PatellaMechanism::Tendon] {
        let (db, p, r) = demo(KneeKinematics::Rolling, patella);
        let s = kneeload::report::summary(&r, 0.0);
        assert_eq!(s.solved_exact, s.frames, "{patella:?}: every frame exact");
        assert!(s.max_moment_residual_nm <= 1e-9, "{patella:?}: residual {}", s.max_moment_residual_nm);
        assert_eq!(r.model.knee.kinematics, KneeKinematics::Rolling);
        let n = db.muscles.len();
        let mut largest_shift = 0.0f64;
        for f in (0..r.frames.len()).step_by(115) {
            for side in Side::BOTH {
                let leg = &p.model.legs[side.index()];
                let poses = pipeline::leg_poses(&p.poses, f, side).unwrap();
                let ang = joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
                let mut lines = Vec::new();
                leg_lines(leg, &poses, &ang, &mut PathWorkspace::default(), &mut lines).unwrap();
                let kjc = poses.shank.origin;
                let c = balance_centre(leg, &poses, ang.knee_flexion, JointKind::Knee);
                assert!((c - kjc).norm() > 1e-3, "frame {f} {side}: the centre is KJC itself");
                let axis = poses.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
                let forces = &r.forces_n[(f * 2 + side.index()) * n..(f * 2 + side.index() + 1) * n];
                let load = p.kinetics.frames[f][side.index()][1].unwrap();
                let contact = kneeload::loads::contact_force_lab(&load.force, 1, forces, &lines);
                let muscles: f64 =
                    lines.iter().zip(forces).filter_map(|(l, fi)| l.joints[1].map(|line| fi * line.moment_arm(&kjc).dot(&axis))).sum();
                let shift = (c - kjc).cross(&contact).dot(&axis);
                let net = load.moment.dot(&axis);
                assert!(
                    (muscles + shift - net).abs() <= 1e-8 * net.abs().max(1.0),
                    "{patella:?} frame {f} {side}: {muscles} + {shift} vs {net} N·m"
                );
                largest_shift = largest_shift.max(shift.abs());
                // The reported contact force is that same C, in the shank frame.
                let reported = r.frames[f][side.index()].knee_jcf();
                let local = poses.shank.vector_to_local(&contact) / r.body_weight_n;
                assert!((reported.ap - local.x).abs() < 1e-12 && (reported.dp - local.y).abs() < 1e-12, "frame {f} {side}");
            }
        }
        println!("{patella:?}: the contact force's moment about KJC reaches {largest_shift:.1} N·m");
        assert!(largest_shift > 1.0, "{patella:?}: the check must see the centre's moment ({largest_shift:.2} N·m)");
    }
}

#[test]
fn a_knee_table_of_zeros_is_the_hinge() {
    // Invariance: no roll and the centre at KJC give the hinge's results to rounding.
    let mut db = Database::default_database();
    for row in &mut db.knee_kinematics.as_mut().unwrap().rows {
        row[1..].fill(0.0);
    }
    let (_, _, rolling) = demo_with(db, KneeKinematics::Rolling, PatellaMechanism::Cylinder);
    let (_, _, hinge) = demo(KneeKinematics::Hinge, PatellaMechanism::Cylinder);
    assert_eq!(rolling.forces_n.len(), hinge.forces_n.len());
    for (a, b) in rolling.forces_n.iter().zip(&hinge.forces_n) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b} N");
    }
    assert_eq!(hinge.model.knee.kinematics, KneeKinematics::Hinge);
}

/// AP / compression at the demo's deepest frame, left and right, with `knee`, `patella` and
/// `ratio` (the ligament's force over the quadriceps', used by the tendon); every frame exact and
/// balanced.
fn shear_ratios_at_depth(knee: KneeKinematics, patella: PatellaMechanism, ratio: PatellarForceRatio) -> [f64; 2] {
    let (_, p, r) = common::demo_run_with(Database::default_database(), |s| {
        s.knee = knee;
        s.patella = patella;
        s.patellar_force_ratio = ratio;
    });
    let what = format!("{patella:?} {knee:?} {ratio:?}");
    // The run warns about the tendon on the hinge only (method.md §7b).
    let warned = p.warnings.iter().any(|w| w.contains("on knee \"hinge\""));
    assert_eq!(warned, patella == PatellaMechanism::Tendon && knee == KneeKinematics::Hinge, "{what}: {:?}", p.warnings);
    // And the squat's loaded depth with the hinge, whichever the mechanism.
    let shear = r.warnings.iter().find(|w| w.starts_with("knee shear:"));
    assert_eq!(shear.is_some(), knee == KneeKinematics::Hinge, "{what}: {:?}", r.warnings);
    if let Some(w) = shear {
        assert!(w.contains("left 87°") && w.contains("right 87°") && w.contains("knee \"rolling\""), "{w}");
    }
    let s = kneeload::report::summary(&r, 0.0);
    assert_eq!(s.solved_exact, s.frames, "{what}: every frame exact");
    assert!(s.max_moment_residual_nm <= 1e-9, "{what}: residual {}", s.max_moment_residual_nm);
    Side::BOTH.map(|side| {
        let legs: Vec<_> = r.frames.iter().map(|p| &p[side.index()]).collect();
        let f = (0..legs.len()).max_by(|a, b| legs[*a].knee_flexion_deg.total_cmp(&legs[*b].knee_flexion_deg)).unwrap();
        let (ap, dp) = (legs[f].knee_jcf().ap, legs[f].knee_jcf().dp);
        let ratio = ap.abs() / dp.abs();
        println!("{what} {side}: at {:.1} deg AP {ap:.2} DP {dp:.2} xBW, ratio {ratio:.3}", legs[f].knee_flexion_deg);
        assert!(ap > 0.0, "{what} {side}: the femur pushes the tibia forwards at depth");
        ratio
    })
}

#[test]
fn the_rolling_knee_brings_the_demo_s_shear_at_depth_into_the_published_range() {
    // Issue 11's acceptance: AP / compression at the deepest frame 0.3-0.9 on both legs (the
    // study's 0.54-0.63; 0.60-0.66 in adult squats), every frame exact. With the cylinder the
    // rolling knee meets it (0.45 / 0.42); the hinge does not (0.25 / 0.22, README, Known limits).
    let published = PatellarForceRatio::Published;
    for (knee, ratios) in
        [KneeKinematics::Rolling, KneeKinematics::Hinge].map(|k| (k, shear_ratios_at_depth(k, PatellaMechanism::Cylinder, published)))
    {
        for (side, ratio) in Side::BOTH.into_iter().zip(ratios) {
            match knee {
                KneeKinematics::Rolling => assert!((0.3..=0.9).contains(&ratio), "cylinder {side}: AP/compression {ratio:.3}"),
                KneeKinematics::Hinge => assert!(ratio < 0.3, "cylinder {side}: the hinge's ratio {ratio:.3} (README, Known limits)"),
            }
        }
    }
    // With the tendon the rolling knee doubles the hinge's ratio (0.29 / 0.26 against 0.13 /
    // 0.13).
    let (rolling, hinge) = (
        shear_ratios_at_depth(KneeKinematics::Rolling, PatellaMechanism::Tendon, published),
        shear_ratios_at_depth(KneeKinematics::Hinge, PatellaMechanism::Tendon, published),
    );
    for k in 0..2 {
        assert!(hinge[k] < 0.3 && rolling[k] > 1.8 * hinge[k], "tendon, leg {k}: rolling {:.3}, hinge {:.3}", rolling[k], hinge[k]);
    }
}

#[test]
fn with_the_tendon_on_the_rolling_knee_the_frictionless_pulley_brings_the_shear_into_the_published_range() {
    // Issue 11's acceptance with the tendon: the patellar ligament on the rolling knee, its force
    // F_pt = r F_q with the pulley's r = 1, gives 0.37 / 0.34 (every frame exact). The published
    // r(θ), 0.70 at the deepest frame, scales down the ligament's pull, which is what tilts the
    // shear forwards: 0.29 / 0.26, under 0.3 on both legs (README, Known limits). Physics checked
    // on the way: a weaker ligament (r < 1 at depth) cannot give more shear than the pulley.
    let tendon = |ratio| shear_ratios_at_depth(KneeKinematics::Rolling, PatellaMechanism::Tendon, ratio);
    let (pulley, published) = (tendon(PatellarForceRatio::Pulley), tendon(PatellarForceRatio::Published));
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        assert!((0.3..=0.9).contains(&pulley[k]), "tendon, pulley, {side}: AP/compression {:.3}", pulley[k]);
        assert!(published[k] < pulley[k], "{side}: published r(θ) {:.3} against the pulley's {:.3}", published[k], pulley[k]);
    }
}

#[test]
fn the_rolling_knee_needs_its_table_and_the_table_is_checked() {
    let t = trial(&fixture("demo-child"));
    let mut db = Database::default_database();
    db.knee_kinematics = None;
    let s = Settings { knee: KneeKinematics::Rolling, ..t.description.settings.clone() };
    let e = pipeline::prepare(&t.with_settings(s.clone()), &db).expect_err("no table: refused").to_string();
    assert!(e.contains("settings.knee") && e.contains("knee_kinematics") && e.contains("hinge"), "{e}");
    // The hinge runs without it.
    pipeline::prepare(&t.with_settings(Settings { knee: KneeKinematics::Hinge, ..s.clone() }), &db).unwrap();
    // A table in mm, or with flexion out of order, is refused with its place.
    let mut mm = Database::default_database();
    mm.knee_kinematics.as_mut().unwrap().rows[20][1] = 16.4;
    let e = mm.validate("db.json").unwrap_err().to_string();
    assert!(e.contains("knee_kinematics.rows[20][1]") && e.contains("16.4"), "{e}");
    let mut order = Database::default_database();
    order.knee_kinematics.as_mut().unwrap().rows[3][0] = 0.0;
    let e = order.validate("db.json").unwrap_err().to_string();
    assert!(e.contains("knee_kinematics.rows[3][0]") && e.contains("increasing"), "{e}");
    // In a description.
    let text = r#"{"knee": "roll"}"#;
    let e = serde_json::from_str::<Settings>(text).unwrap_err().to_string();
    assert!(e.contains("hinge") && e.contains("rolling"), "{e}");
}
