#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Validation against real gait data (the method's "what the loads are checked against"):
//! OpenSim's example adult walking trial subject01 (../shared/data/subject01-walk: markers and
//! force plates) through the force-plate path, compared with OpenSim 4.6's own static
//! optimisation and joint reaction analysis of the same trial (knee, hip and ankle reactions of
//! both legs; reference_SO_JR). `bash build.sh validate` prints the full table; the targets
//! (knee total r >= 0.95, RMSE <= 0.4 ×BW, peak within 15 %, hip peak within 20 %, >= 95 % of
//! frames balanced by muscles alone, each muscle group r >= 0.85) are reported there. This test
//! asserts looser floors, each of which the model before the pelvis map and the like-for-like
//! scaling failed (knee peaks 2.1 and 2.2 times OpenSim's, 40 % of the left leg's frames by
//! muscles alone, knee r 0.73).

mod common;

use common::{fixture, shared};
use kneeload::analysis::curves::interpolate;
use kneeload::analysis::validation::{self, Agreement};
use kneeload::pipeline::LegStatus;
use kneeload::settings::{HipCentreMethod, KneeKinematics, Settings};

fn sto(path: &std::path::Path) -> kneeload::io::SignalFile {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    kneeload::io::mot::parse(&std::fs::read_to_string(path).unwrap(), &name).unwrap()
}

/// The run compared with OpenSim's static optimisation and joint reaction of subject01
/// (`dir` the shared subject01-walk folder).
fn against_opensim(r: &kneeload::pipeline::Results, dir: &std::path::Path) -> validation::Validation {
    let refdir = dir.join("reference_SO_JR");
    validation::compare(
        r,
        &sto(&refdir.join("subject01_JointReaction_knee_hip_ankle.sto")),
        &sto(&refdir.join("subject01_StaticOptimization_force.sto")),
        "test",
    )
    .unwrap()
}

#[test]
fn subject01_loads_follow_opensim() {
    let Some(dir) = shared("subject01-walk") else { return };
    let t = common::trial(&fixture("subject01-walk"));
    let r = common::run(&t, None);
    let s = kneeload::report::summary(&r, 0.0);
    assert_eq!(s.frames, 151);
    assert_eq!(s.skipped, 0, "skipped frames: {:?}", s.flagged.iter().take(5).collect::<Vec<_>>());
    assert!(s.max_moment_residual_nm <= 1e-9, "residual {}", s.max_moment_residual_nm);
    for leg in r.frames.iter().flatten() {
        if leg.status == LegStatus::Reserve {
            assert!(leg.reserve_nm.iter().any(|v| v.abs() > 0.0), "a reserve frame says which moment was missing");
        }
    }
    // Harrington's centre and gait2392's pelvis disagree by 3.8 cm in this subject: said so.
    assert!(
        r.warnings.iter().any(|w| w.starts_with(
            "pelvis map: the hip centres (harrington2007) lie 37.6 / 37.6 mm \
             (left / right) from where the database's pelvis, scaled, puts them"
        )),
        "{:?}",
        r.warnings
    );
    // Walking loads the knee little past 60° (swing), so no shear advisory (method.md §7b).
    assert!(!r.warnings.iter().any(|w| w.starts_with("knee shear:")), "{:?}", r.warnings);
    let v = against_opensim(&r, &dir);
    println!("{}", v.table());
    for leg in &v.legs {
        let side = leg.side;
        assert_eq!(leg.status.frames, 151);
        assert!(
            leg.status.muscles_alone_pct() >= 90.0,
            "{side}: {:.1} % of frames balanced by muscles alone",
            leg.status.muscles_alone_pct()
        );
        let check = |what: &str, a: &Agreement, r_min: f64, rmse_max: f64, ratio: (f64, f64)| {
            assert!(a.frames >= 85, "{side} {what}: {} frames compared", a.frames);
            assert!(a.r >= r_min, "{side} {what}: r {:.3} < {r_min}", a.r);
            assert!(a.rmse <= rmse_max, "{side} {what}: RMSE {:.3} > {rmse_max}", a.rmse);
            assert!((ratio.0..=ratio.1).contains(&a.peak_ratio), "{side} {what}: peak ratio {:.3} outside {ratio:?}", a.peak_ratio);
        };
        check("knee total", &leg.knee_total.solved, 0.93, 0.5, (0.8, 1.2));
        check("knee compression", &leg.knee_compression.solved, 0.93, 0.5, (0.8, 1.2));
        check("knee total, muscles alone", &leg.knee_total.muscles_alone, 0.93, 0.5, (0.8, 1.2));
        check("hip total", &leg.hip_total.solved, 0.9, 1.0, (0.75, 1.25));
        for g in &leg.muscles {
            // The two groups whose time courses differ most from OpenSim's (the rectus femoris
            // over the patellar cylinder, the hamstrings about the epicondylar knee centre) have
            // their own floors; see the README's validation section.
            let floor = match g.group.as_str() {
                "rectus femoris" => 0.55,
                "hamstrings" => 0.7,
                _ => 0.8,
            };
            assert!(g.agreement.r >= floor, "{side} {}: r {:.3} < {floor}", g.group, g.agreement.r);
            assert!((0.4..=2.0).contains(&g.agreement.peak_ratio), "{side} {}: peak ratio {:.3}", g.group, g.agreement.peak_ratio);
        }
    }
    // The summary line the validation prints.
    assert!(v.table().trim_end().ends_with(&format!(
        "validate_knee_rmse_bw={:.3} validate_knee_r={:.3} validate_exact_pct={:.1}",
        v.knee_rmse_bw(),
        v.knee_r(),
        v.exact_pct()
    )));
}

#[test]
fn validation_statistics_are_the_textbook_ones() {
    // Pearson r of a perfect line, of its mirror, and of a known pair (r = 0.8).
    let x = [1.0, 2.0, 3.0, 4.0, 5.0];
    assert!((validation::pearson(&x, &x.map(|v| 3.0 * v - 1.0)) - 1.0).abs() < 1e-15);
    assert!((validation::pearson(&x, &x.map(|v| -v)) + 1.0).abs() < 1e-15);
    assert!((validation::pearson(&x, &[1.0, 3.0, 2.0, 5.0, 4.0]) - 0.8).abs() < 1e-12);
    assert!(validation::pearson(&x, &[2.0; 5]).is_nan());
}

/// r and RMSE (N·m) of the balanced moment `row` (OpenSim coordinate `coordinate`, sign fixed by
/// its convention) against OpenSim's inverse dynamics, per leg, left then right.
fn moments_against_id(
    r: &kneeload::pipeline::Results,
    id: &kneeload::io::SignalFile,
    row: usize,
    coordinate: &str,
) -> [(f64, f64, usize); 2] {
    let t_id = id.time.clone().unwrap();
    [(kneeload::anatomy::Side::Left, "l"), (kneeload::anatomy::Side::Right, "r")].map(|(side, s)| {
        let sign = if coordinate == "hip_adduction" && s == "l" { -1.0 } else { 1.0 };
        let theirs = &id.find(&format!("{coordinate}_{s}_moment")).unwrap().data[0];
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (f, t) in r.time.iter().enumerate() {
            let (ours, o) = (sign * r.frames[f][side.index()].balanced_moments_nm[row], interpolate(&t_id, theirs, *t));
            if ours.is_finite() && o.is_finite() {
                a.push(ours);
                b.push(o);
            }
        }
        let rmse = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt();
        (validation::pearson(&a, &b), rmse, a.len())
    })
}

#[test]
fn subject01_joint_moments_follow_opensim_inverse_dynamics() {
    // The moments the optimisation balances, from KneeLoad's own inverse dynamics of the force
    // plates (method.md §10), against OpenSim's inverse dynamics of the same trial
    // (InverseDynamicsOutput.sto: the generalised forces of gait2392's coordinates, N·m). Signs:
    // OpenSim's ankle_angle, knee_angle (extension positive) and hip_flexion moments take
    // KneeLoad's signs for both legs; hip_adduction is about the pelvis's +X for the right leg
    // and -X for the left, KneeLoad's hip row about +X for both. hip_rotation is not compared:
    // OpenSim's axis is the femur's long axis after flexion and adduction, KneeLoad's the
    // pelvis's Y.
    //
    // Not a match by construction, and the two differences are explained by the two models'
    // geometry, each checked here by switching to OpenSim's choice:
    // - the knee: OpenSim's knee_angle moment is about gait2392's rolling knee's instantaneous
    //   centre, about 11 mm behind the epicondylar axis near extension: with `knee: rolling`
    //   (the joint force's moment about that centre added) r rises from 0.96 / 0.95 to
    //   0.985 / 0.964;
    // - the hip flexion moment (r 0.76 / 0.68, RMSE 19 / 21 N·m with Harrington's hip centre):
    //   the 38 mm between Harrington's hip centre and gait2392's in this subject (the pelvis-map
    //   warning of the test above). With `hip_centre: scaled_database` r rises to 0.93 / 0.85.
    // The floors are today's figures less a margin.
    let Some(dir) = shared("subject01-walk") else { return };
    let id = sto(&dir.join("InverseDynamicsOutput.sto"));
    let t = common::trial(&fixture("subject01-walk"));
    let defaults = common::run(&t, None);
    let rows: [(usize, &str, [f64; 2], [f64; 2]); 4] = [
        (0, "ankle_angle", [0.99, 0.99], [7.0, 7.0]),
        (1, "knee_angle", [0.94, 0.94], [12.0, 12.0]),
        (2, "hip_flexion", [0.6, 0.6], [25.0, 25.0]),
        (3, "hip_adduction", [0.9, 0.9], [10.0, 10.0]),
    ];
    let check = |label: &str, r: &kneeload::pipeline::Results, row: usize, coordinate: &str, r_min: [f64; 2], rmse_max: [f64; 2]| {
        for (leg, (corr, rmse, n)) in moments_against_id(r, &id, row, coordinate).into_iter().enumerate() {
            let side = if leg == 0 { "left" } else { "right" };
            println!("{label}: {side} {coordinate}: {n} frames, r {corr:.3}, RMSE {rmse:.2} N·m");
            assert!(n >= 70, "{label}: {side} {coordinate}: {n} frames compared");
            assert!(corr >= r_min[leg], "{label}: {side} {coordinate}: r {corr:.3} < {}", r_min[leg]);
            assert!(rmse <= rmse_max[leg], "{label}: {side} {coordinate}: RMSE {rmse:.2} N·m > {}", rmse_max[leg]);
        }
    };
    for (row, coordinate, r_min, rmse_max) in rows {
        check("defaults", &defaults, row, coordinate, r_min, rmse_max);
    }
    let rolling = common::run(&t, Some(Settings { knee: KneeKinematics::Rolling, ..t.description.settings.clone() }));
    check("knee: rolling", &rolling, 1, "knee_angle", [0.98, 0.96], [7.0, 8.5]);
    let hip = common::run(&t, Some(Settings { hip_centre: HipCentreMethod::ScaledDatabase, ..t.description.settings.clone() }));
    check("hip_centre: scaled_database", &hip, 2, "hip_flexion", [0.9, 0.8], [11.0, 17.0]);
}

#[test]
fn subject01_like_for_like_meets_the_validation_targets() {
    // method.md §13's targets with OpenSim's own two geometric choices, the rolling knee and the
    // scaled database's hip centre, beside KneeLoad's defaults (the hinge and Harrington's hip
    // centre, the test above): knee total r >= 0.95, RMSE <= 0.4 xBW, peak within 15 %, >= 95 %
    // of frames by muscles alone. Today: peaks 0.91 / 1.14, RMSE 0.32 / 0.31, r 0.979 / 0.975.
    let Some(dir) = shared("subject01-walk") else { return };
    let t = common::trial(&fixture("subject01-walk"));
    let s = Settings { knee: KneeKinematics::Rolling, hip_centre: HipCentreMethod::ScaledDatabase, ..t.description.settings.clone() };
    let r = common::run(&t, Some(s));
    assert_eq!(r.model.knee.kinematics, KneeKinematics::Rolling);
    let v = against_opensim(&r, &dir);
    println!("{}", v.table());
    for leg in &v.legs {
        let (side, a) = (leg.side, &leg.knee_total.solved);
        assert!(leg.status.muscles_alone_pct() >= 95.0, "{side}: {:.1} % by muscles alone", leg.status.muscles_alone_pct());
        assert!(
            a.r >= 0.95 && a.rmse <= 0.4 && (0.85..=1.15).contains(&a.peak_ratio),
            "{side}: knee total r {:.3}, RMSE {:.3}, peak ratio {:.3}",
            a.r,
            a.rmse,
            a.peak_ratio
        );
    }
}
