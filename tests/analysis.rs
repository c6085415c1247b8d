#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The study's analyses: statistics against reference values (scipy.stats 1.17, computed once
//! and written here), repetition detection robust to a pause, a partial repetition and noise,
//! and the normalisation invariants.

mod common;

use kneeload::analysis::repetitions::{self};

use kneeload::analysis::stats;
use kneeload::settings::RepetitionSettings;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

#[test]
fn paired_t_matches_students_sleep_data() {
    // Cushny & Peebles (Student 1908): scipy.stats.ttest_rel(b, a) -> t 4.062127683382037,
    // p 0.002832890197384273, df 9.
    let a = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0];
    let b = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4];
    let t = stats::paired_t(&b, &a).unwrap();
    assert!(close(t.t, 4.062127683382037, 1e-12), "{t:?}");
    assert!(close(t.p, 0.002832890197384273, 1e-9), "{t:?}");
    assert_eq!(t.df, 9.0);
    assert!(close(t.mean_difference, 1.58, 1e-12));
    // Swapping the samples flips t, not p.
    let u = stats::paired_t(&a, &b).unwrap();
    assert!(close(u.t, -t.t, 1e-15) && close(u.p, t.p, 1e-15));
    assert!(stats::paired_t(&a[..1], &b[..1]).is_none());
}

#[test]
fn kruskal_wallis_corrects_for_ties() {
    // scipy.stats.kruskal([1,2,2,3,5],[2,3,3,4,6,6],[5,5,7,8]) -> H 6.6570383912248605,
    // p 0.03584614691729364 (tie-corrected).
    let k = stats::kruskal_wallis(&[&[1.0, 2.0, 2.0, 3.0, 5.0], &[2.0, 3.0, 3.0, 4.0, 6.0, 6.0], &[5.0, 5.0, 7.0, 8.0]]).unwrap();
    assert!(close(k.h, 6.6570383912248605, 1e-12), "{k:?}");
    assert!(close(k.p, 0.03584614691729364, 1e-9), "{k:?}");
    assert_eq!(k.df, 2.0);
    // scipy.stats.kruskal([10,10,11],[10,12,12],[13,11,14,14]) -> H 5.086234177215187,
    // p 0.07862094897906806.
    let k = stats::kruskal_wallis(&[&[10.0, 10.0, 11.0], &[10.0, 12.0, 12.0], &[13.0, 11.0, 14.0, 14.0]]).unwrap();
    assert!(close(k.h, 5.086234177215187, 1e-12) && close(k.p, 0.07862094897906806, 1e-9), "{k:?}");
    // Identical groups: no evidence of a difference.
    let k = stats::kruskal_wallis(&[&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]]).unwrap();
    assert!(k.h.abs() < 1e-12 && (k.p - 1.0).abs() < 1e-12);
    assert!(stats::kruskal_wallis(&[&[2.0, 2.0], &[2.0]]).is_none(), "all values tied: undefined");
}

#[test]
fn regression_gives_r_see_and_p() {
    // scipy.stats.linregress -> slope 0.9828571428571428, intercept 0.09333333333333371,
    // r 0.994479973030894, p 4.562194707284163e-05; SEE sqrt(SSE / (n - 2)) 0.2169046312267653.
    let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let y = [1.1, 1.9, 3.2, 3.9, 5.3, 5.8];
    let r = stats::regression(&x, &y).unwrap();
    assert!(close(r.slope, 0.9828571428571428, 1e-12));
    assert!(close(r.intercept, 0.09333333333333371, 1e-9));
    assert!(close(r.r, 0.994479973030894, 1e-12));
    assert!(close(r.see, 0.2169046312267653, 1e-12));
    assert!(close(r.p, 4.562194707284163e-05, 1e-7), "{r:?}");
    // A perfect line: SEE 0, R 1.
    let r = stats::regression(&x, &x.map(|v| 2.0 * v - 1.0)).unwrap();
    assert!(r.see.abs() < 1e-12 && (r.r - 1.0).abs() < 1e-12 && r.p == 0.0);
}

/// Small p values are computed from the upper tail, not as 1 - CDF (which is 0 below 1e-16): a
/// complete separation of 100 against 100 values gives H = 149.25 with 1 degree of freedom,
/// p = erfc(sqrt(H / 2)) = 2.5e-34.
#[test]
fn tiny_p_values_do_not_underflow_to_zero() {
    let a: Vec<f64> = (0..100).map(f64::from).collect();
    let b: Vec<f64> = (100..200).map(f64::from).collect();
    let k = stats::kruskal_wallis(&[&a, &b]).unwrap();
    assert!(close(k.h, 149.25373134328356, 1e-9), "{k:?}");
    assert!(close(k.p / 2.5239394239903273e-34, 1.0, 1e-6), "{k:?}");
    // A regression with a t of about 100 and a paired t test with a t of about 50: p far below
    // 1e-16, yet positive.
    let x: Vec<f64> = (0..50).map(f64::from).collect();
    let y: Vec<f64> = x.iter().enumerate().map(|(i, v)| 2.0 * v + if i % 2 == 0 { 0.3 } else { -0.3 }).collect();
    let r = stats::regression(&x, &y).unwrap();
    assert!(r.p > 0.0 && r.p < 1e-40, "{r:?}");
    let d: Vec<f64> = (0..30).map(|i| 1.0 + 0.1 * f64::from(i % 3)).collect();
    let zero = vec![0.0; 30];
    let t = stats::paired_t(&d, &zero).unwrap();
    assert!(t.p > 0.0 && t.p < 1e-20, "{t:?}");
}

/// A squat-like knee angle: `reps` repetitions of (down, hold, up, rest), with a pause in the
/// middle of the descent of repetition `pause_at` and a shallow repetition `partial_at`.
fn synthetic_angle(rate: f64, reps: usize, pause_at: usize, partial_at: usize, noise: f64) -> Vec<f64> {
    let mut v = vec![5.0; (rate * 1.0) as usize];
    let smooth = |x: f64| 0.5 - 0.5 * (std::f64::consts::PI * x).cos();
    for k in 0..reps {
        let depth = if k == partial_at { 30.0 } else { 85.0 };
        let n = (rate * 1.2) as usize;
        for i in 0..n {
            let x = i as f64 / n as f64;
            v.push(5.0 + depth * smooth(x));
            if k == pause_at && i == n / 2 {
                v.extend(std::iter::repeat_n(5.0 + depth * smooth(x), (rate * 0.6) as usize));
            }
        }
        v.extend(std::iter::repeat_n(5.0 + depth, (rate * 1.0) as usize));
        for i in 0..n {
            v.push(5.0 + depth * (1.0 - smooth(i as f64 / n as f64)));
        }
        v.extend(std::iter::repeat_n(5.0, (rate * 0.8) as usize));
    }
    // Deterministic "noise".
    v.iter().enumerate().map(|(i, a)| a + noise * ((i as f64 * 12.9898).sin() * 43758.5453).fract()).collect()
}

#[test]
fn detection_survives_a_pause_a_partial_repetition_and_noise() {
    let rate = 100.0;
    let angle = synthetic_angle(rate, 6, 2, 4, 1.5);
    let reps = repetitions::detect(&angle, rate, &RepetitionSettings::default());
    assert_eq!(reps.len(), 6, "{reps:?}");
    assert_eq!(reps.iter().filter(|r| r.complete).count(), 5);
    assert!(!reps[4].complete, "the shallow repetition is partial");
    for r in &reps {
        assert!(r.start < r.peak && r.peak < r.end);
        assert!(angle[r.start] < 20.0 && angle[r.end] < 20.0, "starts and ends standing: {r:?}");
    }
    // The paused repetition is one repetition, not two.
    // The paused repetition is one repetition, not two: as long as a normal one plus the pause.
    let len = |r: &repetitions::Repetition| (r.end - r.start) as f64;
    let extra = len(&reps[2]) - len(&reps[1]);
    assert!((extra - 0.6 * rate).abs() < 0.1 * rate, "{:?} vs {:?}", reps[2], reps[1]);
}

#[test]
fn identical_repetitions_have_zero_sd_and_normalisation_maps_the_peak_to_50_percent() {
    let rate = 100.0;
    let angle = synthetic_angle(rate, 5, usize::MAX, usize::MAX, 0.0);
    let reps = repetitions::detect(&angle, rate, &RepetitionSettings::default());
    assert_eq!(reps.len(), 5);
    let curves: Vec<Vec<f64>> = reps.iter().map(|r| repetitions::normalise(&angle, r, 101).unwrap()).collect();
    let (mean, sd) = repetitions::mean_sd_curves(&curves);
    assert!(sd.iter().all(|s| s.abs() < 1e-9), "max SD {}", sd.iter().cloned().fold(0.0, f64::max));
    // Start, peak and end land on 0 %, 50 % and 100 %.
    let r = &reps[0];
    assert_eq!(curves[0][0], angle[r.start]);
    assert_eq!(curves[0][50], angle[r.peak]);
    assert_eq!(curves[0][100], angle[r.end]);
    assert!((mean[50] - 90.0).abs() < 1e-9);
}

#[test]
fn demo_child_analysis_finds_five_squats_and_the_asymmetry() {
    let t = common::trial(&common::fixture("demo-child"));
    let r = common::run(&t, None);
    let a = kneeload::analysis::analyse(&r, t.motion.rate_hz, &RepetitionSettings::default());
    assert_eq!(a.repetitions.iter().filter(|r| r.complete).count(), 5, "{:?}", a.repetitions);
    let row = |q, side| a.table.iter().find(|r| r.quantity == q && r.side == side).unwrap();
    use kneeload::analysis::Quantity::*;
    use kneeload::anatomy::Side::*;
    assert!(row(KneeDp, Left).mean_peak < row(KneeDp, Right).mean_peak, "left compressed more");
    let dp = a.limbs.iter().find(|l| l.quantity == KneeDp).unwrap().test.unwrap();
    assert!(dp.p < 0.05, "between-limb difference in compression: {dp:?}");
    for row in &a.table {
        assert_eq!(row.n, 5);
        assert!(row.min_sd <= row.max_sd && row.sd_peak >= 0.0);
    }
    // The CSVs carry every row and curve.
    assert_eq!(kneeload::analysis::table_csv(&a).lines().count(), 1 + a.table.len());
    assert_eq!(kneeload::analysis::curves_csv(&a).lines().count(), 1 + 101);
}

#[test]
fn a_walking_trial_gets_no_squat_analyses() {
    // OpenSim's subject01 walks: its steps are not repetitions and a squat table of them would be
    // a plausible wrong result (it used to print "4 repetitions found (3 complete)").
    if common::shared("subject01-walk").is_none() {
        return;
    }
    let t = common::trial(&common::fixture("subject01-walk"));
    let r = common::run(&t, None);
    assert_eq!(r.detection.task.task, kneeload::input::detect::Task::Gait);
    let e = kneeload::analysis::study(&r, &t).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "the study's squat analyses (repetitions, Table 3.2, Fig. 3.1-3.3) need a squat \
             trial, and this trial's task is gait (detected: motion: the pelvis travels"
        ),
        "{e}"
    );
    assert!(e.contains("; a walk gets the gait analyses instead (events, cycles, the gait table: analysis::gait)."), "{e}");
    assert!(e.ends_with("state \"task\": \"squat\" in its description"), "{e}");
    // (`kneeload analyse` gives a walk the gait analyses: tests/gait.rs.)
}
