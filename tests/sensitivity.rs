#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Sensitivity studies and what-ifs: a zero deviation changes nothing, a moved attachment changes
//! its moment arm by the geometric amount, GRF scaling acts where physics says, and a what-if's
//! database round-trips.

mod common;

use common::{fixture, trial};
use kneeload::analysis::{self, sensitivity, whatif};
use kneeload::anatomy::{JointKind, SegmentKind, Side};
use kneeload::model::database::Database;
use kneeload::pipeline;

fn demo() -> (kneeload::input::Trial, Database, pipeline::Prepared, Vec<analysis::repetitions::Repetition>) {
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    let p = pipeline::prepare(&t, &db).unwrap();
    let r = pipeline::run_prepared(&p, &db, Default::default()).unwrap();
    let reps = analysis::analyse(&r, t.motion.rate_hz, &Default::default()).repetitions;
    (t, db, p, reps)
}

#[test]
fn zero_mas_deviation_changes_nothing_and_the_plan_has_420_simulations() {
    let (_, db, p, reps) = demo();
    assert_eq!(sensitivity::sites(&db).len(), 7);
    assert_eq!(sensitivity::mas_plan(&db, 5).len(), 420);
    let complete: Vec<_> = reps.iter().copied().filter(|r| r.complete).take(2).collect();
    let baseline = sensitivity::mas_baseline(&p, &db, &complete);
    let tasks: Vec<_> = sensitivity::mas_plan(&db, 2).into_iter().filter(|t| t.site == 0 || t.site == 6).collect();
    let outcomes: Vec<_> = tasks.iter().map(|t| sensitivity::mas_run(&p, &db, &complete, t, 0.0).unwrap()).collect();
    for row in sensitivity::mas_summary(&db, &tasks, &outcomes, &baseline, 0.0) {
        assert!(row.change == 0.0, "{row:?}");
    }
}

#[test]
fn a_moved_insertion_changes_the_knee_moment_arm_by_the_geometric_amount() {
    let (_, db, p, reps) = demo();
    let rep = reps.iter().find(|r| r.complete).unwrap();
    let side = Side::Right;
    let leg = &p.model.legs[side.index()];
    let bfsh = db.muscles.iter().position(|m| m.name == "biceps femoris short head").unwrap();
    let f = rep.peak;
    let poses = pipeline::leg_poses(&p.poses, f, side).unwrap();
    let angles = kneeload::model::anatomical::joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
    let mut ws = Default::default();
    let mut lines = Vec::new();
    kneeload::model::paths::leg_lines(leg, &poses, &angles, &mut ws, &mut lines).unwrap();
    let line = lines[bfsh].joints[JointKind::Knee.index()].unwrap();
    let axis = poses.thigh.vector_to_parent(&leg.knee_axis_in_thigh);
    let c = poses.joint_centre(JointKind::Knee);
    let mut largest = 0.0f64;
    for apm in [[0.01, 0.0, 0.0], [0.0, -0.01, 0.0], [0.0, 0.0, 0.01]] {
        let d_local = whatif::anatomical(side, apm);
        // Independent geometry: the insertion moved by d in the shank frame, the origin fixed.
        let ins = line.insertion + poses.shank.vector_to_parent(&d_local);
        let e = (line.origin - ins).normalize();
        let expected = (ins - c).cross(&e).dot(&axis);
        let mut moved = leg.clone();
        whatif::move_points(&mut moved, bfsh, SegmentKind::Shank, &d_local).unwrap();
        let run = pipeline::simulate_leg(&p, &moved, f..f + 1, &db, true);
        let got = run.knee_moment_arms_m[bfsh];
        assert!((got - expected).abs() < 1e-12, "{apm:?}: {got} vs {expected}");
        let base = (line.insertion - c).cross(&line.direction).dot(&axis);
        largest = largest.max((got - base).abs());
    }
    assert!(largest > 2e-3, "a 1 cm move changes the moment arm noticeably: {largest} m at most");
}

#[test]
fn grf_sensitivity_scales_compression_with_the_vertical_reaction_only() {
    let t = trial(&fixture("demo-child").join("kneeload-plates.json"));
    let db = Database::default_database();
    let s = t.description.settings.clone();
    let r = pipeline::run(&t.with_settings(s.clone()), &db, Default::default()).unwrap();
    let reps = analysis::analyse(&r, t.motion.rate_hz, &Default::default()).repetitions;
    let zero = sensitivity::grf(&t.with_settings(s.clone()), &db, &reps, 0.0).unwrap();
    assert!(zero.iter().all(|row| row.change == 0.0), "a zero deviation changes nothing");
    let rows = sensitivity::grf(&t.with_settings(s.clone()), &db, &reps, 0.05).unwrap();
    let find = |dev: &str, side: Side| {
        rows.iter().find(|r| r.deviation.starts_with(dev) && r.side == side && r.outcome == "knee_jcf_dp peak").unwrap()
    };
    for side in Side::BOTH {
        // More vertical load, more compression (DP more negative), by a few per cent.
        let up = find("vertical GRF (lab Z) +5%", side);
        let down = find("vertical GRF (lab Z) -5%", side);
        assert!(up.change < 0.0 && down.change > 0.0, "{up:?} {down:?}");
        assert!((3.0..8.0).contains(&up.change_pct.abs()), "{up:?}");
        // The horizontal components hardly matter in a symmetric squat.
        for dev in ["anterior-posterior GRF (lab Y) +5%", "medio-lateral GRF (lab X) +5%"] {
            assert!(find(dev, side).change_pct.abs() < 1.0, "{:?}", find(dev, side));
        }
    }
    // A kinetics-only description cannot run it.
    let tk = trial(&fixture("demo-child"));
    let e = sensitivity::grf(&tk.with_settings(s.clone()), &db, &reps, 0.05).unwrap_err().to_string();
    assert!(e.starts_with("GRF sensitivity needs force plates"), "{e}");
}

#[test]
fn whatif_file_and_database_round_trip() {
    let (t, db, p, _) = demo();
    for side in Side::BOTH {
        for w in whatif::procedures(side) {
            let text = serde_json::to_string_pretty(&w).unwrap();
            assert_eq!(whatif::WhatIf::from_json(&text, "w.json").unwrap(), w);
            let changed = whatif::apply(&p.model, &db, &w).unwrap();
            let saved = whatif::modified_database(&db, &p.model, &w, side).unwrap();
            let reloaded = Database::from_json(&saved.to_json(), "saved.json").unwrap();
            assert_eq!(reloaded, saved);
            // Scaling the saved database to this child reproduces the changed leg.
            let rescaled = pipeline::scaled_model(&t, &reloaded).unwrap();
            for (a, b) in changed.legs[side.index()].muscles.iter().zip(&rescaled.legs[side.index()].muscles) {
                assert_eq!(a.points.len(), b.points.len(), "{}", db.muscles[a.index].name);
                assert_eq!(a.wraps, b.wraps);
                for (x, y) in a.points.iter().zip(&b.points) {
                    assert!((x.local - y.local).norm() < 1e-12, "{}: {:?} vs {:?}", db.muscles[a.index].name, x.local, y.local);
                }
            }
        }
    }
    let bad = whatif::WhatIf::from_json(
        concat!(
            r#"{"name": "x", "description": "", "sides": ["right"], "#,
            r#""changes": [{"kind": "move", "muscles": ["vastus lateralis"], "segment": "tibia", "displacement_mm": [1, 0, 0]}]}"#
        ),
        "w.json",
    )
    .unwrap_err()
    .to_string();
    // (serde reports internally tagged enums at the list entry.)
    assert!(bad.contains("changes[0]: \"tibia\" is not one of pelvis, thigh, shank, foot"), "{bad}");
}

#[test]
fn tibial_tubercle_anteriorisation_moves_the_knee_shear_anteriorly() {
    let (t, db, _, _) = demo();
    let w = whatif::procedures(Side::Right).into_iter().next().unwrap();
    let c = whatif::compare(&t, &db, &w).unwrap();
    let get = |side: Side, name: &str| c.peaks.iter().find(|p| p.side == side && p.outcome == name).unwrap();
    // The untouched leg is unchanged, bit for bit.
    for name in ["knee_dp_bw", "knee_ap_bw", "knee_total_bw"] {
        let p = get(Side::Left, name);
        assert_eq!(p.baseline, p.modified, "{name}");
    }
    // Moving the tuberosity forward, in front of the cylinder, tilts the tendon posteriorly:
    // the tendon pulls the tibia back, so the femur's push on it moves anteriorly, by a lot.
    let ap = get(Side::Right, "knee_ap_bw");
    assert!(ap.modified - ap.baseline > 0.2, "{ap:?}");
}

#[test]
fn procedures_by_name_and_attachment_moves_build_the_same_whatifs() {
    let db = Database::default_database();
    let tt = whatif::procedure("anteromedial tibial tubercle transfer", Side::Left).unwrap();
    assert_eq!(tt, whatif::procedures(Side::Left)[0]);
    let e = whatif::procedure("knee replacement", Side::Right).unwrap_err().to_string();
    assert!(
        e.contains(
            "no what-if procedure \"knee replacement\" (expected one of: \
             \"anteromedial tibial tubercle transfer\", \"rectus femoris transfer"
        ),
        "{e}"
    );
    // A site and a muscle move their distal attachment's segment.
    assert_eq!(whatif::distal_segment(&db, "quadriceps tendon").unwrap(), SegmentKind::Shank);
    assert_eq!(whatif::distal_segment(&db, "gluteus maximus inferior").unwrap(), SegmentKind::Thigh);
    let by_hand = whatif::move_attachment(&db, "quadriceps tendon", &[Side::Left], [12.0, 0.0, 10.0]).unwrap();
    assert_eq!((&by_hand.sides, &by_hand.changes), (&tt.sides, &tt.changes));
    assert!(whatif::move_attachment(&db, "quadriceps tendon", &[], [1.0, 0.0, 0.0]).unwrap_err().to_string().contains("at least one leg"));
    assert!(whatif::move_attachment(&db, "quadriceps tendon", &[Side::Right], [f64::NAN, 0.0, 0.0]).is_err());
    assert!(
        whatif::move_attachment(&db, "patella", &[Side::Right], [1.0, 0.0, 0.0])
            .unwrap_err()
            .to_string()
            .contains("\"patella\" is neither a muscle nor a distal attachment site")
    );
}

#[test]
fn the_saved_database_is_made_on_the_first_leg_and_the_peak_records_are_the_peaks() {
    let (t, db, _, _) = demo();
    let w = whatif::move_attachment(&db, "quadriceps tendon", &[Side::Left, Side::Right], [5.0, 0.0, 0.0]).unwrap();
    let c = whatif::compare(&t, &db, &w).unwrap();
    assert_eq!(c.saved_database(&db).unwrap(), c.database(&db, Side::Left).unwrap());
    let records = whatif::peak_records(&c);
    assert_eq!(records[0], ["side", "outcome", "baseline", "whatif", "change"]);
    assert_eq!(records.len(), 1 + c.peaks.len());
    for (r, p) in records[1..].iter().zip(&c.peaks) {
        assert_eq!(r[..2], [p.side.name().to_string(), p.outcome.clone()]);
        // Three decimals, and no round-off sign on a change that rounds to zero.
        assert_eq!(r[2], format!("{:.3}", p.baseline));
        let change = format!("{:.3}", p.modified - p.baseline);
        assert_eq!(r[4], if change == "-0.000" { "0.000".to_string() } else { change });
    }
}
