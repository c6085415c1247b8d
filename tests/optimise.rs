#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Per-leg QP solvers and the fallback ladder (method.md §8): closed-form hinge cases, agreement of
//! the fast solver with Clarabel on problems of the real shape, infeasibility with certificates,
//! the ladder's rungs, and warm starts.

// Index loops mirror the formulas (rows k, variables i).
#![allow(clippy::needless_range_loop)]

use kneeload::optimise::clarabel::ClarabelSolver;
use kneeload::optimise::fast::FastSolver;
use kneeload::optimise::{LegSolver, QpProblem, QpStatus, Relaxation};
use kneeload::settings::{SolverKind, SolverSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const M: usize = 5;
const N: usize = 42;

fn settings() -> SolverSettings {
    SolverSettings::default()
}

/// Solve with both solvers, asserting both are optimal; returns (fast q, fast λ, Clarabel q, Clarabel λ).
fn both(p: &QpProblem) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut f = FastSolver::new(p.m, p.n);
    let mut c = ClarabelSolver::new(p.m, p.n);
    assert_eq!(f.solve(p, &settings()), QpStatus::Optimal, "fast");
    assert_eq!(c.solve(p, &settings()), QpStatus::Optimal, "clarabel");
    (f.q().to_vec(), f.lambda().to_vec(), c.q().to_vec(), c.lambda().to_vec())
}

fn assert_close(x: &[f64], y: &[f64], tol: f64, what: &str) {
    assert_eq!(x.len(), y.len());
    for (i, (a, b)) in x.iter().zip(y).enumerate() {
        assert!((a - b).abs() <= tol, "{what}[{i}]: {a} vs {b}");
    }
}

fn hinge(a: &[f64], b: f64) -> QpProblem {
    let mut p = QpProblem::new(1, a.len());
    p.a.copy_from_slice(a);
    p.b[0] = b;
    p
}

/// KKT conditions of `q` with multipliers `λ`: in the box, moment balance, stationarity
/// `2 w_i q_i = (Aᵀλ)_i` for free variables, and the bound multiplier's sign at active bounds.
fn assert_kkt(p: &QpProblem, q: &[f64], lambda: &[f64], tol: f64, what: &str) {
    assert!(p.residual(q, &[]) <= 1e-9, "{what}: residual {}", p.residual(q, &[]));
    for i in 0..p.n {
        assert!(q[i] >= p.lower[i] && q[i] <= p.upper[i], "{what}: q[{i}] = {} outside [{}, {}]", q[i], p.lower[i], p.upper[i]);
        let atl: f64 = (0..p.m).map(|k| p.a[k * p.n + i] * lambda[k]).sum();
        // z = 2 w q - Aᵀλ: zero if free, >= 0 at a lower bound, <= 0 at an upper one.
        let z = 2.0 * p.w[i] * q[i] - atl;
        let scale = tol * (1.0 + atl.abs());
        let at_lower = q[i] - p.lower[i] <= 1e-9;
        let at_upper = p.upper[i] - q[i] <= 1e-9;
        let ok = (at_lower && z >= -scale) || (at_upper && z <= scale) || z.abs() <= scale;
        assert!(ok, "{what}: KKT fails at {i}: q = {}, box [{}, {}], 2wq - Aᵀλ = {z}", q[i], p.lower[i], p.upper[i]);
    }
}

// ---------------------------------------------------------------------------------------------
// Closed forms

#[test]
fn hinge_antagonists_only_the_agonist_works() {
    // Flexor r1 = 40 N·m, extensor r2 = 25 N·m per unit activation; flexion moment 12 N·m.
    let p = hinge(&[40.0, -25.0], 12.0);
    let (qf, _, qc, _) = both(&p);
    assert_close(&qf, &[12.0 / 40.0, 0.0], 1e-12, "fast");
    assert_close(&qc, &[12.0 / 40.0, 0.0], 1e-9, "clarabel");
    // An extension moment: the extensor alone.
    let p = hinge(&[40.0, -25.0], -10.0);
    let (qf, _, qc, _) = both(&p);
    assert_close(&qf, &[0.0, 10.0 / 25.0], 1e-12, "fast");
    assert_close(&qc, &[0.0, 10.0 / 25.0], 1e-9, "clarabel");
}

#[test]
fn hinge_agonist_compensates_a_forced_antagonist() {
    // The antagonist cannot deactivate below 0.2 (activation dynamics): the agonist adds its moment.
    let mut p = hinge(&[40.0, -25.0], 12.0);
    p.lower[1] = 0.2;
    let expected = [(12.0 + 25.0 * 0.2) / 40.0, 0.2];
    let (qf, lf, qc, lc) = both(&p);
    assert_close(&qf, &expected, 1e-12, "fast");
    assert_close(&qc, &expected, 1e-9, "clarabel");
    assert_kkt(&p, &qf, &lf, 1e-9, "fast");
    assert_kkt(&p, &qc, &lc, 1e-6, "clarabel");
}

#[test]
fn synergists_share_in_proportion_to_arm_over_weight() {
    // q_i = a_i λ / (2 w_i), a q = b  =>  λ = 2 b / Σ a_i² / w_i.
    let mut p = hinge(&[30.0, 10.0], 8.0);
    p.w = vec![1.0, 2.5];
    let lambda = 2.0 * 8.0 / (30.0 * 30.0 / 1.0 + 10.0 * 10.0 / 2.5);
    let expected = [30.0 * lambda / 2.0, 10.0 * lambda / 5.0];
    let (qf, lf, qc, _) = both(&p);
    assert_close(&qf, &expected, 1e-12, "fast");
    assert_close(&qc, &expected, 1e-9, "clarabel");
    assert!((lf[0] - lambda).abs() <= 1e-12 * lambda, "fast λ {} vs {lambda}", lf[0]);
    assert!((qf[0] / qf[1] - (30.0 / 1.0) / (10.0 / 2.5)).abs() < 1e-9);
}

#[test]
fn synergist_at_its_upper_bound_leaves_the_rest_to_the_other() {
    // Unbounded, the stronger synergist would take 30 * 12 / 1000 = 0.36; its bound is 0.25.
    let mut p = hinge(&[30.0, 10.0], 12.0);
    p.upper[0] = 0.25;
    let expected = [0.25, (12.0 - 30.0 * 0.25) / 10.0];
    let (qf, lf, qc, lc) = both(&p);
    assert_close(&qf, &expected, 1e-12, "fast");
    assert_close(&qc, &expected, 1e-9, "clarabel");
    assert_kkt(&p, &qf, &lf, 1e-9, "fast");
    assert_kkt(&p, &qc, &lc, 1e-6, "clarabel");
}

#[test]
fn synergist_at_its_lower_bound_when_the_other_suffices() {
    // Lower bound 0.3 on the weaker one (more than its share of 0.1): it stays there, the
    // stronger one does the rest.
    let mut p = hinge(&[30.0, 10.0], 10.0);
    p.lower[1] = 0.3;
    let expected = [(10.0 - 3.0) / 30.0, 0.3];
    let (qf, _, qc, _) = both(&p);
    assert_close(&qf, &expected, 1e-12, "fast");
    assert_close(&qc, &expected, 1e-9, "clarabel");
}

// ---------------------------------------------------------------------------------------------
// Problems of the real shape

/// Rows each muscle crosses (0 ankle flexion, 1 knee flexion, 2-4 hip flexion, ab/adduction,
/// rotation): hip-only, hip-knee biarticular, knee-only, gastrocnemii, ankle-only muscles.
fn crosses(i: usize) -> &'static [usize] {
    match i {
        0..19 => &[2, 3, 4],
        19..26 => &[1, 2, 3, 4],
        26..30 => &[1],
        30..32 => &[0, 1],
        _ => &[0],
    }
}

/// Moment arms (m) times maximum isometric force (N), clipped to ±100 N·m; `scale` 1 for a
/// child, 2.5 for an adult.
fn moment_matrix(rng: &mut ChaCha8Rng, scale: f64) -> Vec<f64> {
    let mut a = vec![0.0; M * N];
    for i in 0..N {
        let f_max = scale * rng.random_range(200.0..2000.0);
        for &k in crosses(i) {
            let arm: f64 = match k {
                0 => rng.random_range(0.02..0.05),
                1 => rng.random_range(0.01..0.045),
                4 => rng.random_range(0.003..0.03),
                _ => rng.random_range(0.005..0.06),
            };
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            a[k * N + i] = (sign * arm * f_max).clamp(-100.0, 100.0);
        }
    }
    a
}

/// Activation bounds from a previous activation `q0` (method.md §8): t_up 3 ms, t_down 34 ms.
fn activation_bounds(q0: f64, dt: f64) -> (f64, f64) {
    let lower = q0 - (1.0 - (-dt / 0.034).exp()) * q0;
    let upper = q0 + (1.0 - (-dt / 0.003).exp()) * (1.0 - q0);
    (lower.clamp(0.0, 1.0), upper.clamp(0.0, 1.0))
}

/// A random feasible problem of the real shape: bounds from a random previous activation at a
/// random sampling rate, `b = A q*` for a random `q*` in the box, random weights half the time.
fn random_feasible(rng: &mut ChaCha8Rng) -> QpProblem {
    let mut p = QpProblem::new(M, N);
    let scale = if rng.random_bool(0.5) { 1.0 } else { 2.5 };
    p.a = moment_matrix(rng, scale);
    let dt = [0.01, 0.005, 0.002, 0.001][rng.random_range(0..4)];
    let varied = rng.random_bool(0.5);
    let mut inside = vec![0.0; N];
    for i in 0..N {
        let q0: f64 = rng.random_range(0.0..1.0_f64).powi(3);
        (p.lower[i], p.upper[i]) = activation_bounds(q0, dt);
        inside[i] = p.lower[i] + rng.random_range(0.0..1.0_f64).powi(2) * (p.upper[i] - p.lower[i]);
        if varied {
            p.w[i] = rng.random_range(0.2..5.0);
        }
    }
    for k in 0..M {
        p.b[k] = p.row(k).iter().zip(&inside).map(|(a, q)| a * q).sum();
    }
    p
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn fast_equals_clarabel_on_random_problems_of_the_real_shape() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut fast = FastSolver::new(M, N);
    let mut clarabel = ClarabelSolver::new(M, N);
    let mut active = 0;
    for case in 0..300 {
        let p = random_feasible(&mut rng);
        assert_eq!(fast.solve(&p, &settings()), QpStatus::Optimal, "case {case}: fast");
        assert_eq!(clarabel.solve(&p, &settings()), QpStatus::Optimal, "case {case}: clarabel");
        let (qf, qc) = (fast.q(), clarabel.q());
        let diff = norm(&qf.iter().zip(qc).map(|(a, b)| a - b).collect::<Vec<_>>());
        assert!(diff <= 1e-6 * norm(qc).max(1.0), "case {case}: |q_fast - q_clarabel| = {diff}");
        assert!(fast.residual_nm() <= 1e-9 && p.residual(qf, &[]) <= 1e-9, "case {case}: fast residual");
        assert!(clarabel.residual_nm() <= 1e-9 && p.residual(qc, &[]) <= 1e-9, "case {case}: clarabel residual");
        assert_kkt(&p, qf, fast.lambda(), 1e-9, &format!("case {case} fast"));
        assert_kkt(&p, qc, clarabel.lambda(), 1e-6, &format!("case {case} clarabel"));
        active += (0..N).filter(|&i| qf[i] == p.lower[i] || qf[i] == p.upper[i]).count();
    }
    // The set is meant to exercise active bounds, not just interior solutions.
    assert!(active > 300 * 5, "only {active} active bounds in 300 problems");
}

#[test]
fn warm_start_gives_the_cold_start_answer_along_a_trial() {
    // A smooth 200-frame trial at 100 Hz, bounds from the previous frame's answer.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let a0 = moment_matrix(&mut rng, 1.0);
    let da = moment_matrix(&mut rng, 0.1);
    let phase: Vec<f64> = (0..N).map(|_| rng.random_range(0.0..6.3)).collect();
    let amp: Vec<f64> = (0..N).map(|_| rng.random_range(0.0..0.5_f64).powi(2)).collect();
    let mut warm = FastSolver::new(M, N);
    let mut previous: Option<Vec<f64>> = None;
    let mut warm_iterations = 0;
    let mut cold_iterations = 0;
    for frame in 0..200 {
        let t = frame as f64 * 0.01;
        let mut p = QpProblem::new(M, N);
        for j in 0..M * N {
            p.a[j] = a0[j] + da[j] * (2.0 * t).sin();
        }
        let target: Vec<f64> = (0..N).map(|i| amp[i] * (0.5 + 0.5 * (6.0 * t + phase[i]).sin())).collect();
        for k in 0..M {
            p.b[k] = p.row(k).iter().zip(&target).map(|(a, q)| a * q).sum();
        }
        if let Some(q) = &previous {
            for i in 0..N {
                (p.lower[i], p.upper[i]) = activation_bounds(q[i], 0.01);
            }
        }
        let mut cold = FastSolver::new(M, N);
        assert_eq!(warm.solve(&p, &settings()), QpStatus::Optimal, "frame {frame} warm");
        assert_eq!(cold.solve(&p, &settings()), QpStatus::Optimal, "frame {frame} cold");
        assert_close(warm.q(), cold.q(), 1e-10, &format!("frame {frame}"));
        warm_iterations += warm.iterations();
        cold_iterations += cold.iterations();
        previous = Some(warm.q().to_vec());
    }
    assert!(warm_iterations < cold_iterations, "warm {warm_iterations} vs cold {cold_iterations} iterations");
}

// ---------------------------------------------------------------------------------------------
// Infeasibility

/// `bᵀd - Σ_i max_{q ∈ [l_i, u_i]} q (Aᵀd)_i`: positive iff `d` proves no box point reaches `b`.
fn farkas_value(p: &QpProblem, d: &[f64]) -> f64 {
    let bd: f64 = p.b.iter().zip(d).map(|(b, d)| b * d).sum();
    let support: f64 = (0..p.n)
        .map(|i| {
            let c: f64 = (0..p.m).map(|k| p.a[k * p.n + i] * d[k]).sum();
            (c * p.lower[i]).max(c * p.upper[i])
        })
        .sum();
    bd - support
}

/// `b` beyond what the muscles can produce in direction `e` by `excess` N·m (inside if
/// negative); activation bounds `[0, 1]` if `unit_box`.
fn beyond_capacity(rng: &mut ChaCha8Rng, excess: f64, unit_box: bool) -> QpProblem {
    let mut p = random_feasible(rng);
    if unit_box {
        p.lower.fill(0.0);
        p.upper.fill(1.0);
    }
    let e: Vec<f64> = (0..M).map(|_| rng.random_range(-1.0..1.0)).collect();
    let unit = norm(&e);
    let extreme: Vec<f64> = (0..N)
        .map(|i| {
            let c: f64 = (0..M).map(|k| p.a[k * N + i] * e[k]).sum();
            if c > 0.0 { p.upper[i] } else { p.lower[i] }
        })
        .collect();
    for k in 0..M {
        p.b[k] = p.row(k).iter().zip(&extreme).map(|(a, q)| a * q).sum::<f64>() + excess * e[k] / unit;
    }
    p
}

#[test]
fn moments_beyond_capacity_are_proven_infeasible() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..100 {
        let excess = [1e-3, 0.1, 5.0, 100.0][case % 4];
        let p = beyond_capacity(&mut rng, excess, case % 8 >= 4);
        let mut fast = FastSolver::new(M, N);
        assert_eq!(fast.solve(&p, &settings()), QpStatus::Infeasible, "case {case} (excess {excess} N·m)");
        let d = fast.certificate().expect("certificate");
        assert!(farkas_value(&p, d) > 0.0, "case {case}: certificate does not separate");
        // Clarabel agrees when it can decide (it may not, at 1e-3 N·m) and never claims a solution.
        let status = ClarabelSolver::new(M, N).solve(&p, &settings());
        assert_ne!(status, QpStatus::Optimal, "case {case}: clarabel");
        if excess >= 5.0 {
            assert_eq!(status, QpStatus::Infeasible, "case {case}: clarabel");
        }
    }
}

#[test]
fn forced_lower_bounds_make_an_unbalanced_moment_infeasible() {
    // Knee: two flexors forced on by their lower bounds, the only extensor cannot exceed 0.1:
    // net flexion at least 40 * 0.5 + 30 * 0.5 - 50 * 0.1 = 30 N·m, but the demand is zero.
    let mut p = hinge(&[40.0, 30.0, -50.0], 0.0);
    p.lower = vec![0.5, 0.5, 0.0];
    p.upper = vec![1.0, 1.0, 0.1];
    let mut fast = FastSolver::new(1, 3);
    assert_eq!(fast.solve(&p, &settings()), QpStatus::Infeasible);
    let d = fast.certificate().unwrap();
    assert!(d[0] < 0.0 && farkas_value(&p, d) > 0.0, "certificate {d:?}");
    assert_eq!(ClarabelSolver::new(1, 3).solve(&p, &settings()), QpStatus::Infeasible);
}

#[test]
fn near_capacity_is_solved_not_declared_infeasible() {
    // Just inside capacity: a solution exists and both solvers find it.
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for case in 0..40 {
        let p = beyond_capacity(&mut rng, -0.05, case % 2 == 0);
        let mut fast = FastSolver::new(M, N);
        assert_eq!(fast.solve(&p, &settings()), QpStatus::Optimal, "case {case}");
        assert!(fast.residual_nm() <= 1e-9);
        assert_kkt(&p, fast.q(), fast.lambda(), 1e-9, &format!("case {case}"));
    }
}

#[test]
fn bad_data_is_never_optimal() {
    let mut p = hinge(&[40.0, -25.0], f64::NAN);
    assert!(matches!(FastSolver::new(1, 2).solve(&p, &settings()), QpStatus::Failed(_)));
    assert!(matches!(ClarabelSolver::new(1, 2).solve(&p, &settings()), QpStatus::Failed(_)));
    p.b[0] = 10.0;
    p.w[1] = 0.0;
    assert!(matches!(FastSolver::new(1, 2).solve(&p, &settings()), QpStatus::Failed(_)));
    p.w[1] = 1.0;
    p.lower[0] = 0.8;
    p.upper[0] = 0.7;
    assert_eq!(FastSolver::new(1, 2).solve(&p, &settings()), QpStatus::Infeasible);
    // The ladder does not pretend either: a NaN moment gives a flagged, non-optimal frame.
    let p = hinge(&[40.0, -25.0], f64::NAN);
    let s = LegSolver::new(1, 2).solve(&p, &settings());
    assert!(!s.optimal && s.relaxation == Relaxation::Reserve);
}

// ---------------------------------------------------------------------------------------------
// The ladder

#[test]
fn ladder_feasible_frame_is_not_relaxed() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let p = random_feasible(&mut rng);
    let s = LegSolver::new(M, N).solve(&p, &settings());
    assert_eq!(s.relaxation, Relaxation::None);
    assert_eq!(s.solver, SolverKind::Fast);
    assert!(s.optimal && s.residual_nm <= 1e-9);
    assert!(s.reserve.iter().all(|r| *r == 0.0));
    let (_, _, qc, _) = both(&p);
    assert!(norm(&s.q.iter().zip(&qc).map(|(a, b)| a - b).collect::<Vec<_>>()) <= 1e-6 * norm(&qc).max(1.0));
}

#[test]
fn ladder_drops_activation_bounds_when_they_make_the_frame_infeasible() {
    let mut p = hinge(&[40.0, 30.0, -50.0], 0.0);
    p.lower = vec![0.5, 0.5, 0.0];
    p.upper = vec![1.0, 1.0, 0.1];
    for kind in [SolverKind::Fast, SolverKind::Clarabel] {
        let s = LegSolver::new(1, 3).solve(&p, &SolverSettings { solver: kind, ..settings() });
        assert_eq!(s.relaxation, Relaxation::ActivationBounds, "{kind:?}");
        assert_eq!(s.solver, kind);
        assert!(s.residual_nm <= 1e-9 && s.reserve == vec![0.0]);
        // With bounds [0, 1] and zero demand nobody works.
        assert_close(&s.q, &[0.0, 0.0, 0.0], 1e-9, "q");
    }
}

#[test]
fn ladder_adds_reserves_only_where_the_muscles_fall_short() {
    // Two decoupled joints: joint 0 has flexors of 40 and 30 N·m (capacity 70) and is asked for
    // 90 N·m; joint 1 has one flexor of 40 N·m and is asked for 10 N·m.
    let mut p = QpProblem::new(2, 4);
    p.a = vec![40.0, 30.0, -20.0, 0.0, 0.0, 0.0, 0.0, 40.0];
    p.b = vec![90.0, 10.0];
    let rho = settings().reserve_weight;
    for kind in [SolverKind::Fast, SolverKind::Clarabel] {
        let s = LegSolver::new(2, 4).solve(&p, &SolverSettings { solver: kind, ..settings() });
        assert_eq!(s.relaxation, Relaxation::Reserve, "{kind:?}");
        assert!(s.optimal);
        // A q + r = b.
        assert!(s.residual_nm <= 1e-9, "{kind:?}: residual {}", s.residual_nm);
        // Joint 0: flexors saturate, the extensor rests, the reserve makes up the 20 N·m.
        assert_close(&s.q[..3], &[1.0, 1.0, 0.0], 1e-9, "joint 0 muscles");
        assert!((s.reserve[0] - 20.0).abs() <= 1e-9, "{kind:?}: r0 = {}", s.reserve[0]);
        // Joint 1: the quadratic reserve cost leaves a reserve of b / (ρ a² / w + 1), ~6e-7 N·m.
        let r1 = 10.0 / (rho * 40.0 * 40.0 + 1.0);
        assert!((s.reserve[1] - r1).abs() <= 1e-12 && r1 < 1e-6, "{kind:?}: r1 = {} vs {r1}", s.reserve[1]);
        assert!((s.q[3] - (10.0 - r1) / 40.0).abs() <= 1e-9);
    }
}

#[test]
fn ladder_goes_to_reserves_for_moments_beyond_capacity() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut frames = 0;
    let mut compared = 0;
    for case in 0..400 {
        // Beyond what the [0, 1] box reaches by 0.1 to 300 N·m; half of them from the extreme of a
        // narrower box, so the reserve optimum has muscles strictly inside [0, 1] too.
        let mut p = beyond_capacity(&mut rng, [300.0, 30.0, 3.0, 1.0, 0.1][case % 5], case % 2 == 0);
        p.lower.fill(0.0);
        p.upper.fill(1.0);
        if FastSolver::new(M, N).solve(&p, &settings()) != QpStatus::Infeasible {
            continue;
        }
        frames += 1;
        let distance = beyond_capacity_reference(&p);
        let s = LegSolver::new(M, N).solve(&p, &settings());
        assert_eq!(s.relaxation, Relaxation::Reserve, "case {case}");
        // The reserve problem's multipliers are large (2 ρ r per N·m); the fast solvers still
        // balance it without Clarabel's help.
        assert_eq!(s.solver, SolverKind::Fast, "case {case}");
        assert!(s.optimal && s.residual_nm <= 1e-9, "case {case}: residual {}", s.residual_nm);
        assert!(s.q.iter().all(|q| (0.0..=1.0).contains(q)));
        // The reserve is at least the distance of b from what the muscles can reach.
        assert!(norm(&s.reserve) >= distance - 1e-6, "case {case}: |r| = {} < {distance}", norm(&s.reserve));
        // Clarabel, where it finishes (it stalls on ~0.5 % of such frames), agrees.
        let c = LegSolver::new(M, N).solve(&p, &SolverSettings { solver: SolverKind::Clarabel, ..settings() });
        if c.optimal {
            compared += 1;
            assert_eq!((c.relaxation, c.solver), (Relaxation::Reserve, SolverKind::Clarabel));
            let dq = norm(&s.q.iter().zip(&c.q).map(|(a, b)| a - b).collect::<Vec<_>>());
            let dr = norm(&s.reserve.iter().zip(&c.reserve).map(|(a, b)| a - b).collect::<Vec<_>>());
            assert!(dq <= 1e-6 * norm(&c.q).max(1.0) && dr <= 1e-6 * norm(&c.reserve).max(1.0), "case {case}: {dq} {dr}");
        }
    }
    assert!(frames > 150 && compared as f64 >= 0.95 * frames as f64, "{frames} reserve frames, {compared} compared");
}

#[test]
fn reserve_solvers_agree_with_each_other() {
    // The primal projected Newton solver and the dual solver on the QP in n + m variables
    // (reserves as free variables) give the same answer.
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let rho = settings().reserve_weight;
    let (mut both, mut tried) = (0, 0);
    for case in 0..200 {
        let mut p = beyond_capacity(&mut rng, [100.0, 10.0, 1.0, 0.1][case % 4], case % 2 == 0);
        p.lower.fill(0.0);
        p.upper.fill(1.0);
        tried += 1;
        let mut primal = kneeload::optimise::fast::ReserveSolver::new(M, N);
        let mut dual = FastSolver::new(M, N + M);
        let mut extended = QpProblem::new(M, N + M);
        for k in 0..M {
            extended.a[k * (N + M)..k * (N + M) + N].copy_from_slice(p.row(k));
            extended.a[k * (N + M) + N + k] = 1.0;
            extended.w[N + k] = rho;
            extended.lower[N + k] = f64::NEG_INFINITY;
            extended.upper[N + k] = f64::INFINITY;
        }
        extended.b.copy_from_slice(&p.b);
        extended.w[..N].copy_from_slice(&p.w);
        let (sp, sd) = (primal.solve(&p, rho, &settings()), dual.solve(&extended, &settings()));
        if sp != QpStatus::Optimal || sd != QpStatus::Optimal {
            continue;
        }
        both += 1;
        assert_close(primal.q(), &dual.q()[..N], 1e-7, &format!("case {case} q"));
        assert_close(primal.reserve(), &dual.q()[N..], 1e-7 * norm(primal.reserve()).max(1.0), &format!("case {case} r"));
        assert_close(primal.lambda(), dual.lambda(), 1e-6 * norm(primal.lambda()).max(1.0), &format!("case {case} λ"));
        // A q + r = b by construction in the primal solver.
        assert!(p.residual(primal.q(), primal.reserve()) <= 1e-9);
    }
    assert!(both as f64 >= 0.97 * tried as f64, "both optimal on {both} of {tried}");
}

#[test]
fn reserve_solver_closed_form() {
    // The decoupled two-joint case of `ladder_adds_reserves_only_where_the_muscles_fall_short`,
    // straight through the primal reserve solver.
    let mut p = QpProblem::new(2, 4);
    p.a = vec![40.0, 30.0, -20.0, 0.0, 0.0, 0.0, 0.0, 40.0];
    p.b = vec![90.0, 10.0];
    let rho = 1e4;
    let mut s = kneeload::optimise::fast::ReserveSolver::new(2, 4);
    assert_eq!(s.solve(&p, rho, &settings()), QpStatus::Optimal);
    let r1 = 10.0 / (rho * 40.0 * 40.0 + 1.0);
    assert_close(s.q(), &[1.0, 1.0, 0.0, (10.0 - r1) / 40.0], 1e-12, "q");
    assert_close(s.reserve(), &[20.0, r1], 1e-12, "r");
    assert_close(s.lambda(), &[2.0 * rho * 20.0, 2.0 * rho * r1], 1e-6, "λ");
}

/// Distance certified by the fast solver's Farkas certificate: `(bᵀd - support) / |d|` is a lower
/// bound on the distance from `b` to the reachable set.
fn beyond_capacity_reference(p: &QpProblem) -> f64 {
    let mut f = FastSolver::new(p.m, p.n);
    assert_eq!(f.solve(p, &settings()), QpStatus::Infeasible);
    let d = f.certificate().unwrap().to_vec();
    farkas_value(p, &d) / norm(&d)
}

#[test]
fn ladder_hands_a_fast_failure_to_clarabel_and_says_so() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let p = random_feasible(&mut rng);
    // No Newton step allowed: the fast solver cannot finish from its cold start.
    let tight = SolverSettings { max_iterations: 0, ..settings() };
    assert!(matches!(FastSolver::new(M, N).solve(&p, &tight), QpStatus::Failed(_)));
    let s = LegSolver::new(M, N).solve(&p, &tight);
    assert_eq!(s.solver, SolverKind::Clarabel);
    assert_eq!(s.relaxation, Relaxation::None);
    assert!(s.residual_nm <= 1e-9);
    let (qf, _, _, _) = both(&p);
    assert!(norm(&s.q.iter().zip(&qf).map(|(a, b)| a - b).collect::<Vec<_>>()) <= 1e-6 * norm(&qf).max(1.0));
}

#[test]
fn solve_with_runs_the_chosen_solver_on_the_same_problem() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let p = random_feasible(&mut rng);
    let mut leg = LegSolver::new(M, N);
    let f = leg.solve_with(SolverKind::Fast, &p, &settings());
    let c = leg.solve_with(SolverKind::Clarabel, &p, &settings());
    assert_eq!((f.status.clone(), f.solver), (QpStatus::Optimal, SolverKind::Fast));
    assert_eq!((c.status.clone(), c.solver), (QpStatus::Optimal, SolverKind::Clarabel));
    assert!(norm(&f.q.iter().zip(&c.q).map(|(a, b)| a - b).collect::<Vec<_>>()) <= 1e-6 * norm(&c.q).max(1.0));
    assert_kkt(&p, &f.q, &f.lambda, 1e-9, "fast");
    assert_kkt(&p, &c.q, &c.lambda, 1e-6, "clarabel");
}

#[test]
fn an_axis_no_muscle_crosses_balances_only_a_zero_moment() {
    // Row 1 has no muscle (all moment arms zero): a zero moment there is feasible and the other
    // row is solved as if alone; a nonzero one is infeasible, proven by the certificate e_1.
    let mut p = QpProblem::new(2, 3);
    p.a = vec![30.0, 10.0, -20.0, 0.0, 0.0, 0.0];
    p.b = vec![8.0, 0.0];
    let lambda = 2.0 * 8.0 / (30.0 * 30.0 + 10.0 * 10.0);
    let expected = [15.0 * lambda, 5.0 * lambda, 0.0];
    let (qf, _, qc, _) = both(&p);
    assert_close(&qf, &expected, 1e-12, "fast");
    assert_close(&qc, &expected, 1e-9, "clarabel");
    p.b[1] = 0.5;
    let mut fast = FastSolver::new(2, 3);
    assert_eq!(fast.solve(&p, &settings()), QpStatus::Infeasible);
    let d = fast.certificate().unwrap();
    assert!(farkas_value(&p, d) > 0.0 && d[1] > 0.0, "certificate {d:?}");
    assert_eq!(ClarabelSolver::new(2, 3).solve(&p, &settings()), QpStatus::Infeasible);
    // The ladder needs the reserve on that axis only (to rounding).
    let s = LegSolver::new(2, 3).solve(&p, &settings());
    assert_eq!(s.relaxation, Relaxation::Reserve);
    assert!((s.reserve[1] - 0.5).abs() <= 1e-12 && s.residual_nm <= 1e-9, "{s:?}");
    assert!(s.reserve[0].abs() < 1e-6, "{s:?}");
}

// ---------------------------------------------------------------------------------------------
// Separable costs beyond the diagonal quadratic (the criteria of `CostFunction`)

/// Lagrangian minimiser of `c q + w q² + d q³` on `[l, u]` for the price `s = a λ`: the root of
/// `c + 2 w q + 3 d q² = s` on `q >= 0`, clipped.
fn separable_minimiser(c: f64, w: f64, d: f64, s: f64, l: f64, u: f64) -> f64 {
    let q = if s <= c {
        0.0
    } else if d > 0.0 {
        (-2.0 * w + (4.0 * w * w + 12.0 * d * (s - c)).sqrt()) / (6.0 * d)
    } else {
        (s - c) / (2.0 * w)
    };
    q.clamp(l, u)
}

#[test]
fn clarabel_solves_mixed_linear_quadratic_cubic_costs_as_a_bisection_does() {
    // Four synergists on a hinge: a quadratic cost with a linear term, a cubic one with a
    // quadratic term, a pure cubic one with a linear term, and a plain quadratic one (bounded).
    let mut p = hinge(&[40.0, 25.0, 30.0, 10.0], 18.0);
    p.linear = vec![0.2, 0.0, 0.1, 0.0];
    p.w = vec![1.5, 0.5, 0.0, 1.0];
    p.cubic = vec![0.0, 2.0, 1.0, 0.0];
    p.lower = vec![0.0, 0.05, 0.0, 0.02];
    p.upper = vec![1.0, 1.0, 1.0, 0.05];
    assert!(!p.is_diagonal_qp());
    let q_of = |lambda: f64| -> Vec<f64> {
        (0..4).map(|i| separable_minimiser(p.linear[i], p.w[i], p.cubic[i], p.a[i] * lambda, p.lower[i], p.upper[i])).collect()
    };
    let moment = |lambda: f64| -> f64 { q_of(lambda).iter().zip(&p.a).map(|(q, a)| q * a).sum() };
    let (mut lo, mut hi) = (0.0, 1.0);
    while moment(hi) < p.b[0] {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if moment(mid) < p.b[0] { lo = mid } else { hi = mid }
    }
    let expected = q_of(0.5 * (lo + hi));
    // Every term is active in the reference: q_3 at its upper bound, the others inside.
    assert!(expected[3] == 0.05 && (0..3).all(|i| expected[i] > p.lower[i] && expected[i] < p.upper[i]), "{expected:?}");
    let mut c = ClarabelSolver::new(1, 4);
    assert_eq!(c.solve(&p, &settings()), QpStatus::Optimal);
    assert_close(c.q(), &expected, 1e-10, "clarabel");
    assert!((c.lambda()[0] - 0.5 * (lo + hi)).abs() <= 1e-9, "λ {} vs {}", c.lambda()[0], 0.5 * (lo + hi));
    // The fast solver refuses it; the ladder hands it to Clarabel whatever the setting.
    assert!(matches!(FastSolver::new(1, 4).solve(&p, &settings()), QpStatus::Failed(_)));
    let s = LegSolver::new(1, 4).solve(&p, &settings());
    assert_eq!((s.solver, s.relaxation), (SolverKind::Clarabel, Relaxation::None));
    assert_close(&s.q, &expected, 1e-10, "ladder");
}

#[test]
fn problem_cost_and_derivative_match_their_formula() {
    let mut p = QpProblem::new(1, 3);
    p.linear = vec![0.5, 0.0, -0.25];
    p.w = vec![2.0, 0.0, 1.0];
    p.cubic = vec![0.0, 3.0, 1.0];
    let q = [0.3, 0.4, -0.5];
    let expected = 0.5 * 0.3 + 2.0 * 0.09 + 3.0 * 0.064 + (-0.25 * -0.5 + 0.25 + 0.125);
    assert!((p.cost(&q) - expected).abs() < 1e-15, "{} vs {expected}", p.cost(&q));
    // Central differences (the cubic term is |q|³: convex through 0).
    for i in 0..3 {
        let h = 1e-6;
        let (mut up, mut down) = (q, q);
        up[i] += h;
        down[i] -= h;
        let numeric = (p.cost(&up) - p.cost(&down)) / (2.0 * h);
        assert!((p.cost_derivative(i, q[i]) - numeric).abs() < 1e-8, "{i}: {} vs {numeric}", p.cost_derivative(i, q[i]));
    }
}

#[test]
fn reserve_solver_with_a_cubic_cost_agrees_with_clarabel() {
    // The primal projected Newton solver (the ladder's fallback for rung 3 of the cubed stresses)
    // against Clarabel's power-cone formulation of the same reserve problem, reserves scaled as
    // in the ladder.
    let mut rng = ChaCha8Rng::seed_from_u64(29);
    let rho = settings().reserve_weight;
    let (mut compared, mut tried) = (0, 0);
    for case in 0..100 {
        let mut p = beyond_capacity(&mut rng, [30.0, 3.0, 0.3, 0.03][case % 4], case % 2 == 0);
        p.lower.fill(0.0);
        p.upper.fill(1.0);
        p.w.fill(0.0);
        p.cubic.fill(1.0);
        let mut primal = kneeload::optimise::fast::ReserveSolver::new(M, N);
        let status = primal.solve(&p, rho, &settings());
        if FastSolver::new(M, N).solve(&QpProblem { w: vec![1.0; N], cubic: vec![0.0; N], ..p.clone() }, &settings())
            != QpStatus::Infeasible
        {
            continue;
        }
        tried += 1;
        assert_eq!(status, QpStatus::Optimal, "case {case}");
        assert!(p.residual(primal.q(), primal.reserve()) <= 1e-9);
        let mut extended = QpProblem::new(M, N + M);
        for k in 0..M {
            extended.a[k * (N + M)..k * (N + M) + N].copy_from_slice(p.row(k));
            extended.a[k * (N + M) + N + k] = 1.0 / rho.sqrt();
            extended.lower[N + k] = f64::NEG_INFINITY;
            extended.upper[N + k] = f64::INFINITY;
        }
        extended.b.copy_from_slice(&p.b);
        extended.w[..N].fill(0.0);
        extended.cubic[..N].fill(1.0);
        let mut c = ClarabelSolver::new(M, N + M);
        if c.solve(&extended, &settings()) != QpStatus::Optimal {
            continue;
        }
        compared += 1;
        assert_close(primal.q(), &c.q()[..N], 1e-7, &format!("case {case} q"));
        let r: Vec<f64> = c.q()[N..].iter().map(|s| s / rho.sqrt()).collect();
        assert_close(primal.reserve(), &r, 1e-7 * norm(&r).max(1.0), &format!("case {case} r"));
    }
    assert!(tried > 40 && compared as f64 >= 0.9 * tried as f64, "{compared} of {tried} compared");
}
