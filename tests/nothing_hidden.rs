#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Nothing hidden (issue 8 §4): a leg-frame the optimisation ladder could not solve has status
//! `unsolved` in frames.csv, summary.json, the terminal summary and the plots; muscles at
//! capacity are counted per leg-frame and flagged on the peaks they shape; frames.csv carries
//! the balanced moments and the reserves; times are written at full precision.

mod common;

use common::{fixture, run, trial};
use kneeload::anatomy::Side;
use kneeload::model::database::Database;
use kneeload::optimise::{LegSolver, QpProblem, Relaxation};
use kneeload::pipeline::{self, BALANCED_NAMES, LegStatus, Results};
use kneeload::plots::{self, RunSeries};
use kneeload::report;
use kneeload::settings::Settings;
use kneeload::settings::SolverSettings;

/// frames.csv as a header and rows of cells.
fn table(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(csv.as_bytes());
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|rec| rec.unwrap().iter().map(str::to_string).collect()).collect();
    (header, rows)
}

fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    &row[header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))]
}

/// What the solvers say on a problem whose moments are NaN (fast, reserve and Clarabel, in the
/// order the ladder tries them).
const NAN_FAILURE: &str = "fast solver: non-finite data or non-positive weight; reserve solver: non-finite data, infinite bounds, or a \
                           variable without quadratic or cubic cost; clarabel: non-finite data or a negative (non-convex) cost coefficient";

#[test]
fn the_ladder_says_why_it_found_no_optimum() {
    let mut p = QpProblem::new(1, 2);
    p.a.copy_from_slice(&[40.0, -25.0]);
    p.b[0] = f64::NAN;
    let s = LegSolver::new(1, 2).solve(&p, &SolverSettings::default());
    assert!(!s.optimal && s.relaxation == Relaxation::Reserve);
    assert_eq!(s.failure.as_deref(), Some(NAN_FAILURE));
    // An optimum has no failure.
    p.b[0] = 10.0;
    let s = LegSolver::new(1, 2).solve(&p, &SolverSettings::default());
    assert!(s.optimal && s.failure.is_none(), "{s:?}");
}

/// The demo child with the left knee's net moment made NaN in frame `frame`: the QP of that
/// leg-frame has a NaN right-hand side, which no solver takes.
fn demo_with_nan_moment(frame: usize) -> (Results, Results) {
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    let prep = pipeline::prepare(&t, &db).unwrap();
    let baseline = pipeline::run_prepared(&prep, &db, Default::default()).unwrap();
    let mut bad = prep.clone();
    let knee = bad.kinetics.frames[frame][Side::Left.index()][1].as_mut().unwrap();
    knee.moment = kneeload::geom::Vec3::repeat(f64::NAN);
    (baseline, pipeline::run_prepared(&bad, &db, Default::default()).unwrap())
}

#[test]
fn an_unsolved_leg_frame_is_shown_as_such_everywhere() {
    // The frame of the left leg's peak knee contact force: the peak must move elsewhere.
    let t = trial(&fixture("demo-child"));
    let base = run(&t, None);
    let peak_time = report::summary(&base, 0.0).peaks.left.knee_total_time_s;
    let f = base.time.iter().position(|x| *x == peak_time).unwrap();
    let (baseline, r) = demo_with_nan_moment(f);
    assert_eq!(baseline, base);
    let why =
        format!("no solver reached an optimum, even with reserve moments: the knee_flexion moment to balance is not finite; {NAN_FAILURE}");
    let leg = &r.frames[f][0];
    assert_eq!(leg.status, LegStatus::Unsolved(why.clone()));
    assert_eq!((leg.status.label(), leg.status.severity(), leg.status.solved()), ("unsolved", 4, false));
    // No forces, no contact forces, no reserves, no count; the input moments stay.
    assert!(r.frame_forces(f)[..42].iter().all(|v| v.is_nan()));
    assert!(r.frame_forces(f)[42..].iter().all(|v| v.is_finite()), "the right leg is solved");
    assert!(leg.jcf.iter().all(|c| c.total().is_nan()) && leg.residual_nm.is_nan());
    assert!(leg.reserve_nm.iter().all(|v| v.is_nan()) && leg.muscles_at_capacity.is_none());
    assert!(leg.balanced_moments_nm[1].is_nan());
    assert_eq!(leg.balanced_moments_nm[0], baseline.frames[f][0].balanced_moments_nm[0]);
    // The other frames are as before (the bounds restart from [0, 1] after it).
    assert_eq!(r.frames[f + 1][0].status, LegStatus::Exact);
    assert_eq!(r.frames[f][1], baseline.frames[f][1]);
    assert_eq!(r.frames[f - 1], baseline.frames[f - 1]);

    // frames.csv: status `unsolved`, the reason as its note, empty forces.
    let (header, rows) = table(&report::frames_csv(&r));
    let row = &rows[f];
    assert_eq!(cell(&header, row, "left_status"), "unsolved");
    assert_eq!(cell(&header, row, "left_note"), why);
    for name in [
        "left_knee_total_bw",
        "left_knee_dp_bw",
        "left_hip_total_bw",
        "left_moment_knee_flexion_nm",
        "left_reserve_knee_flexion_nm",
        "left_muscles_at_capacity",
    ] {
        assert_eq!(cell(&header, row, name), "", "{name}");
    }
    assert_eq!(cell(&header, row, "left_moment_ankle_flexion_nm"), kneeload::io::fixed(leg.balanced_moments_nm[0], 6));
    assert_eq!(cell(&header, row, "right_status"), "exact");
    assert_eq!(rows.iter().filter(|row| cell(&header, row, "left_status") == "unsolved").count(), 1);

    // summary.json: counted per side and for the whole trial, listed with its note, not in the peaks.
    let s = report::summary(&r, 0.0);
    assert_eq!((s.per_side.left.unsolved, s.per_side.left.reserve_used, s.per_side.left.solved_exact), (1, 0, r.frames.len() - 1));
    assert_eq!((s.per_side.right.unsolved, s.unsolved, s.solved_exact, s.reserve_used, s.skipped), (0, 1, r.frames.len() - 1, 0, 0));
    assert_eq!(s.flagged.len(), 1);
    assert_eq!(
        (s.flagged[0].frame, s.flagged[0].side, s.flagged[0].status.as_str(), s.flagged[0].note.as_str()),
        (f, Side::Left, "unsolved", why.as_str())
    );
    assert_ne!(s.peaks.left.knee_total_time_s, peak_time, "the peak is not taken from the unsolved frame");
    assert!(s.peaks.left.knee_total_bw < report::summary(&baseline, 0.0).peaks.left.knee_total_bw);
    let json: serde_json::Value = serde_json::from_str(&report::summary_json(&s)).unwrap();
    assert_eq!(json["unsolved"], 1);
    assert_eq!(json["per_side"]["left"]["unsolved"], 1);
    assert_eq!(json["per_side"]["right"]["unsolved"], 0);
    assert_eq!(json["flagged"][0]["status"], "unsolved");
    assert_eq!(json["max_moment_residual_nm"].as_f64().unwrap(), s.max_moment_residual_nm);
    assert!(s.max_moment_residual_nm <= 1e-9, "the unsolved frame's residual is not counted");

    // The terminal summary.
    let text = report::summary_text(&s, Some("demo-child"));
    assert!(
        text.starts_with(&format!(
            "KneeLoad (demo-child): {} frames; exact {}, relaxed bounds 0, reserve 0, skipped 0, unsolved 1;",
            r.frames.len(),
            r.frames.len() - 1
        )),
        "{text}"
    );
    assert!(
        text.contains(
            "warning: 1 left leg-frame is unsolved: no solver reached an optimum, so there are \
             no muscle or contact forces (status `unsolved` in frames.csv, the note says why)\n"
        ),
        "{text}"
    );

    // The plots: severity 4 in the status strip, shaded as flagged, named in the legend.
    let series = RunSeries::from_results(&r);
    assert_eq!(series.status[0][f], 4);
    let half = 0.5 * (r.time[r.time.len() - 1] - r.time[0]) / (r.time.len() - 1) as f64;
    assert_eq!(series.flagged_intervals(), vec![(r.time[f] - half, r.time[f] + half)]);
    let svg = plots::status_svg(&series, 900, 200).unwrap();
    assert!(svg.contains("unsolved"));
    assert_eq!(plots::STATUS_NAMES[4], "unsolved");
    assert!(plots::jcf_svg(&series, kneeload::anatomy::JointKind::Knee, 900, 720, 1).unwrap().contains("flagged frames"));
}

/// The demo child with weaker muscles (σ_max 0.4 MPa instead of 1): every frame still balances
/// with muscles alone, but some left-leg muscles reach their capacity.
fn weak_demo() -> Results {
    let t = trial(&fixture("demo-child"));
    run(&t, Some(Settings { sigma_max_mpa: 0.4, ..t.description.settings.clone() }))
}

#[test]
fn muscles_at_capacity_are_counted_and_flag_the_peaks_they_shape() {
    let r = weak_demo();
    let (header, rows) = table(&report::frames_csv(&r));
    let mut frames_with = 0;
    for (f, pair) in r.frames.iter().enumerate() {
        for (side, leg) in Side::BOTH.iter().zip(pair) {
            // The count is the muscles whose activation is within 1e-6 of full.
            let n = r.muscles.len() / 2;
            let q = |i: usize| r.frame_forces(f)[side.index() * n + i] / r.muscles[side.index() * n + i].f_max_n;
            let full = (0..n).filter(|&i| q(i) >= 1.0 - 1e-6).count();
            assert_eq!(leg.muscles_at_capacity, Some(full), "frame {f} {side}");
            assert_eq!(r.muscles_at_capacity(f, *side).len(), full);
            assert_eq!(cell(&header, &rows[f], &format!("{}_muscles_at_capacity", side.name())), full.to_string());
            frames_with += usize::from(full > 0);
        }
    }
    assert!(frames_with > 100, "{frames_with} leg-frames with muscles at capacity");

    let s = report::summary(&r, 0.0);
    assert_eq!(s.solved_exact, r.frames.len());
    let names: Vec<&str> = s.peaks.left.at_capacity.iter().map(|p| p.peak.as_str()).collect();
    assert_eq!(
        names,
        [
            "knee_dp_bw",
            "knee_ap_bw",
            "knee_ml_bw",
            "knee_total_bw",
            "knee_flexion_moment_bw_mm",
            "patellofemoral_bw",
            "hip_total_bw",
            "ankle_total_bw",
            "knee_flexion_max_deg"
        ]
    );
    assert!(s.peaks.right.at_capacity.is_empty(), "{:?}", s.peaks.right.at_capacity);
    let text = report::summary_text(&s, None);
    for p in &s.peaks.left.at_capacity {
        assert_eq!(p.time_s, r.time[p.frame]);
        let names: Vec<String> = r.muscles_at_capacity(p.frame, Side::Left).iter().map(|m| m.name.clone()).collect();
        assert_eq!(p.muscles, names);
        assert!(!p.muscles.is_empty());
        assert!(text.contains(&format!("warning: {}\n", p.note)), "{text}");
    }
    // The peak's value and frame: the knee total's is the summary's peak and time.
    let k = &s.peaks.left.at_capacity[3];
    assert_eq!((k.value, k.time_s), (s.peaks.left.knee_total_bw, s.peaks.left.knee_total_time_s));
    assert_eq!(r.frames[k.frame][0].knee_jcf().total(), k.value);
    assert_eq!(
        k.note,
        format!(
            "left peak knee contact force total {:.3} xBW (at {:.3} s) comes from a frame with {} \
             muscles at capacity (force = f_max): {}; the solution there was limited by muscle strength",
            k.value,
            k.time_s,
            k.muscles.len(),
            k.muscles.join(", ")
        )
    );
    let m = &s.peaks.left.at_capacity[4];
    assert!(
        m.note.starts_with(&format!("left peak external knee flexion moment {:.1} xBW-mm (at ", s.peaks.left.knee_flexion_moment_bw_mm)),
        "{}",
        m.note
    );
    let json: serde_json::Value = serde_json::from_str(&report::summary_json(&s)).unwrap();
    assert_eq!(json["peaks"]["left"]["at_capacity"][3]["peak"], "knee_total_bw");
    assert_eq!(json["peaks"]["left"]["at_capacity"][3]["muscles"].as_array().unwrap().len(), k.muscles.len());
    assert_eq!(json["peaks"]["right"]["at_capacity"], serde_json::json!([]));

    // At the default strength no muscle of the demo reaches capacity: nothing is flagged.
    let t = trial(&fixture("demo-child"));
    let d = report::summary(&run(&t, None), 0.0);
    assert!(d.peaks.left.at_capacity.is_empty() && d.peaks.right.at_capacity.is_empty());
    assert!(!report::summary_text(&d, None).contains("at capacity"));
}

#[test]
fn frames_csv_has_the_balanced_moments_and_the_reserves() {
    // σ_max 0.2 MPa: the weak muscles need reserves in some frames.
    let t = trial(&fixture("demo-child"));
    let r = run(&t, Some(Settings { sigma_max_mpa: 0.2, ..t.description.settings.clone() }));
    let (header, rows) = table(&report::frames_csv(&r));
    for side in ["left", "right"] {
        for (k, name) in BALANCED_NAMES.iter().enumerate() {
            let m = header.iter().position(|h| *h == format!("{side}_moment_{name}_nm")).unwrap();
            assert_eq!(header[m + BALANCED_NAMES.len()], format!("{side}_reserve_{name}_nm"));
            assert_eq!(header[m - k - 1], format!("{side}_knee_rotation_moment_bw_mm"));
        }
        assert_eq!(
            header.iter().position(|h| *h == format!("{side}_muscles_at_capacity")).unwrap() + 1,
            header.iter().position(|h| *h == format!("{side}_status")).unwrap()
        );
    }
    // Time, per side 32 columns (the patellofemoral force after the contact forces), and the
    // frame's input outliers last.
    assert_eq!(header.len(), 1 + 2 * (12 + 1 + 6 + 10 + 1 + 2) + 1);
    assert_eq!(header.last().map(String::as_str), Some("input_outliers"));
    let bw = r.body_weight_n;
    let mut reserve_frames = 0;
    for (f, pair) in r.frames.iter().enumerate() {
        for (side, leg) in Side::BOTH.iter().zip(pair) {
            let s = side.name();
            for (k, name) in BALANCED_NAMES.iter().enumerate() {
                assert_eq!(cell(&header, &rows[f], &format!("{s}_moment_{name}_nm")), kneeload::io::fixed(leg.balanced_moments_nm[k], 6));
                assert_eq!(cell(&header, &rows[f], &format!("{s}_reserve_{name}_nm")), kneeload::io::fixed(leg.reserve_nm[k], 6));
            }
            // The knee row is the internal knee flexion moment, the external one of the knee columns.
            let ext = leg.knee_flexion_moment_bw_mm * bw / 1000.0;
            assert!(
                (leg.balanced_moments_nm[1] - ext).abs() <= 1e-9 * ext.abs().max(1.0),
                "frame {f} {s}: {} vs {ext}",
                leg.balanced_moments_nm[1]
            );
            match leg.status {
                LegStatus::Reserve => {
                    reserve_frames += 1;
                    assert!(leg.reserve_nm.iter().any(|v| v.abs() > 1e-9));
                    // The note names the same reserves, to 3 decimals.
                    for (name, v) in BALANCED_NAMES.iter().zip(&leg.reserve_nm).filter(|(_, v)| v.abs() > 1e-9) {
                        assert!(report::note(leg).contains(&format!("{name} {v:.3} N·m")));
                    }
                }
                _ => assert_eq!(leg.reserve_nm, [0.0; 5], "frame {f} {s}: {:?}", leg.status),
            }
        }
    }
    assert!(reserve_frames > 100, "{reserve_frames} reserve leg-frames");
    assert_eq!(cell(&header, &rows[0], "left_reserve_knee_flexion_nm"), "0.000000");
}

#[test]
fn times_are_written_at_full_precision() {
    assert_eq!(kneeload::io::exact(1.0 / 120.0), "0.008333333333333333");
    assert_eq!(kneeload::io::exact(1.0 / 60.0), "0.016666666666666666");
    assert_eq!(kneeload::io::exact(0.0), "0");
    assert_eq!(kneeload::io::exact(-0.0), "0");
    assert_eq!(kneeload::io::exact(2.5), "2.5");
    assert_eq!(kneeload::io::exact(f64::NAN), "");
    let t = trial(&fixture("demo-child"));
    let r = run(&t, None);
    for csv in [report::frames_csv(&r), report::muscles_csv(&r)] {
        let (header, rows) = table(&csv);
        assert_eq!(header[0], "time_s");
        assert_eq!(rows.len(), r.time.len());
        for (row, t) in rows.iter().zip(&r.time) {
            assert_eq!(row[0].parse::<f64>().unwrap(), *t, "{}", row[0]);
            assert_eq!(row[0], format!("{t}"));
        }
    }
}
