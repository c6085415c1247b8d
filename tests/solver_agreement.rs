#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The fast solver equals Clarabel to 1e-6 relative on every leg QP of every fixture, both
//! balance the moments to 1e-9 N·m, and both answers of every QP solved within its activation
//! bounds satisfy the KKT conditions as checked here, by code neither solver shares (the
//! multipliers fitted by nalgebra's SVD from the free variables' stationarity).

mod common;

use common::{fixture, shared, trial};
use kneeload::model::database::Database;
use kneeload::optimise::{LegSolver, QpProblem, Relaxation};
use kneeload::pipeline::{self, BALANCED, RunHooks};
use kneeload::settings::SolverKind;
use kneeload::settings::{PatellaMechanism, Settings};

/// The KKT conditions of `q` for `p`, with multipliers of its own: in the box; `λ` the least
/// squares fit of the free variables' stationarity `φ_i'(q_i) = (Aᵀλ)_i` (a variable is free
/// when more than 1e-9 inside its bounds); then for every variable `g_i = φ_i'(q_i) - (Aᵀλ)_i`
/// zero when free, `>= 0` at its lower bound, `<= 0` at its upper one, each relative to the
/// gradient's magnitude. Returns the worst relative violation.
fn kkt_violation(p: &QpProblem, q: &[f64]) -> f64 {
    use nalgebra::{DMatrix, DVector};
    let (m, n) = (p.m, p.n);
    let inside = |i: usize| q[i] >= p.lower[i] - 1e-12 && q[i] <= p.upper[i] + 1e-12;
    assert!((0..n).all(inside), "a variable outside its bounds");
    // φ_i' for the cost c q + w q² + d |q|³.
    let dphi: Vec<f64> = (0..n).map(|i| p.linear[i] + 2.0 * p.w[i] * q[i] + 3.0 * p.cubic[i] * q[i].abs() * q[i]).collect();
    let free: Vec<usize> = (0..n).filter(|&i| q[i] > p.lower[i] + 1e-9 && q[i] < p.upper[i] - 1e-9).collect();
    let at = |k: usize, i: usize| p.a[k * n + i];
    let lambda = if free.is_empty() {
        DVector::zeros(m)
    } else {
        let a_f = DMatrix::from_fn(free.len(), m, |r, k| at(k, free[r]));
        let g_f = DVector::from_iterator(free.len(), free.iter().map(|&i| dphi[i]));
        a_f.svd(true, true).solve(&g_f, 1e-12).expect("SVD solve")
    };
    let mut worst = 0.0f64;
    for i in 0..n {
        let atl: f64 = (0..m).map(|k| at(k, i) * lambda[k]).sum();
        let mag = dphi[i].abs() + (0..m).map(|k| (at(k, i) * lambda[k]).abs()).sum::<f64>() + 1e-300;
        let g = (dphi[i] - atl) / mag;
        let v = if free.contains(&i) {
            g.abs()
        } else if q[i] <= p.lower[i] + 1e-9 && q[i] >= p.upper[i] - 1e-9 {
            0.0 // a fixed variable (lower = upper): any sign
        } else if q[i] <= p.lower[i] + 1e-9 {
            (-g).max(0.0)
        } else {
            g.max(0.0)
        };
        worst = worst.max(v);
    }
    worst
}

fn agree(path: &std::path::Path) {
    agree_with(path, PatellaMechanism::Cylinder);
}

fn agree_with(path: &std::path::Path, patella: PatellaMechanism) {
    let t = trial(path);
    let settings = Settings { patella, ..t.description.settings.clone() };
    let mut problems = Vec::new();
    pipeline::run(
        &t.with_settings(settings.clone()),
        &Database::default_database(),
        RunHooks { progress: None, problems: Some(&mut problems) },
    )
    .unwrap();
    assert!(!problems.is_empty());
    let n = problems[0].1.n;
    let mut fast = [LegSolver::new(BALANCED, n), LegSolver::new(BALANCED, n)];
    let mut clar = [LegSolver::new(BALANCED, n), LegSolver::new(BALANCED, n)];
    let (mut fs, mut cs) = (settings.solver.clone(), settings.solver.clone());
    fs.solver = SolverKind::Fast;
    cs.solver = SolverKind::Clarabel;
    let mut worst = 0.0f64;
    let (mut checked, mut worst_kkt) = (0, 0.0f64);
    for (k, (side, p)) in problems.iter().enumerate() {
        let a = fast[side.index()].solve(p, &fs);
        let b = clar[side.index()].solve(p, &cs);
        assert_eq!(a.relaxation, b.relaxation, "{}: problem {k}", path.display());
        assert!(a.residual_nm <= 1e-9, "{}: problem {k}: fast residual {}", path.display(), a.residual_nm);
        assert!(b.residual_nm <= 1e-9, "{}: problem {k}: clarabel residual {}", path.display(), b.residual_nm);
        let diff = a.q.iter().zip(&b.q).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        let scale = b.q.iter().map(|x| x * x).sum::<f64>().sqrt().max(1.0);
        worst = worst.max(diff / scale);
        // The QPs solved as posed (within the activation bounds): KKT by this file's own check.
        if a.relaxation == Relaxation::None {
            for (who, q) in [("fast", &a.q), ("clarabel", &b.q)] {
                let v = kkt_violation(p, q);
                assert!(v <= 1e-6, "{}: problem {k}: the {who} answer violates the KKT conditions by {v:e} (relative)", path.display());
                worst_kkt = worst_kkt.max(v);
            }
            checked += 1;
        }
    }
    assert!(checked * 2 > problems.len(), "{}: only {checked} of {} QPs solved as posed", path.display(), problems.len());
    assert!(worst <= 1e-6, "{}: fast vs clarabel relative difference up to {worst:e}", path.display());
    println!(
        "{} ({}): {} problems, worst relative difference {worst:.2e}; KKT checked on {checked}, worst violation {worst_kkt:.2e}",
        path.display(),
        patella.name(),
        problems.len()
    );
}

#[test]
fn fast_equals_clarabel_on_the_demo_with_joint_kinetics() {
    agree(&fixture("demo-child"));
}

#[test]
fn fast_equals_clarabel_on_the_demo_with_force_plates() {
    agree(&fixture("demo-child").join("kneeload-plates.json"));
}

#[test]
fn fast_equals_clarabel_on_the_demo_with_the_patellar_tendon() {
    agree_with(&fixture("demo-child"), PatellaMechanism::Tendon);
}

#[test]
fn fast_equals_clarabel_on_subject01() {
    if shared("subject01-walk").is_some() {
        agree(&fixture("subject01-walk"));
    }
}
