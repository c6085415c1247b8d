//! `kneeload bench`: times the whole pipeline and each QP solver on the same frames, side by
//! side in one run, after a warm-up. Build with `--release`; figures from debug builds are
//! meaningless. Medians over repetitions; the machine is noisy, so compare ratios measured in
//! the same run.
//!
//! The last line is exactly
//! `pipeline_us_per_frame=<median> fast_qp_us=<median> clarabel_qp_us=<median>`.

use crate::anatomy::Side;
use crate::error::Result;
use crate::optimise::{LegSolver, QpProblem};
use crate::pipeline::{self, RunHooks};
use crate::settings::SolverKind;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Solve every problem in order, one warm-started solver per leg as in a run; µs per solve.
fn time_solver(problems: &[(Side, QpProblem)], kind: SolverKind, settings: &crate::settings::Settings) -> f64 {
    let mut s = settings.solver.clone();
    s.solver = kind;
    let n = problems.first().map(|(_, p)| p.n).unwrap_or(0);
    let mut solvers = [LegSolver::new(pipeline::BALANCED, n), LegSolver::new(pipeline::BALANCED, n)];
    let t = Instant::now();
    let mut sink = 0.0;
    for (side, p) in problems {
        let sol = solvers[side.index()].solve(p, &s);
        sink += sol.q[0];
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / problems.len().max(1) as f64;
    std::hint::black_box(sink);
    us
}

/// The range of `--repeats`: 1 to 1000 timed runs.
pub const REPEATS: (usize, usize) = (1, 1000);

/// Run the benchmark (`repeats` timed runs, `--repeats`, within [`REPEATS`]); returns the
/// lines to print.
pub fn bench(input: &Path, model: Option<&Path>, repeats: usize) -> Result<Vec<String>> {
    crate::settings::check_count("--repeats", repeats, REPEATS.0, REPEATS.1).map_err(crate::Error::Usage)?;
    let mut lines = Vec::new();
    let mut parse = Vec::new();
    let mut trial = None;
    for _ in 0..3 {
        let t = Instant::now();
        trial = Some(crate::files::load_trial_path(input)?);
        parse.push(t.elapsed().as_secs_f64());
    }
    let trial = trial.expect("loaded");
    let db = crate::files::load_database(model)?;
    let frames = trial.motion.frames();
    // Warm-up, and the frames' problems for the solver comparison.
    let mut problems = Vec::new();
    pipeline::run(&trial, &db, RunHooks { progress: None, problems: Some(&mut problems) })?;
    let mut runs = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let t = Instant::now();
        let r = pipeline::run(&trial, &db, RunHooks::default())?;
        runs.push(t.elapsed().as_secs_f64());
        std::hint::black_box(r.forces_n.len());
    }
    let pipeline_us = median(runs.clone()) * 1e6 / frames as f64;
    let fast: Vec<f64> = (0..repeats).map(|_| time_solver(&problems, SolverKind::Fast, &trial.description.settings)).collect();
    // Clarabel takes ~0.3-0.5 ms a solve: time it on up to 1000 of the same problems.
    let sub = &problems[..problems.len().min(1000)];
    let clarabel: Vec<f64> = (0..repeats.min(3)).map(|_| time_solver(sub, SolverKind::Clarabel, &trial.description.settings)).collect();
    let (fast_us, clarabel_us) = (median(fast), median(clarabel));
    lines.push(format!(
        "input: {} ({} frames at {} Hz, {} leg QPs; kinetics: {})",
        crate::files::description_path(input).display(),
        frames,
        trial.motion.rate_hz,
        problems.len(),
        if trial.kinetics.is_some() { "joint kinetics file" } else { "inverse dynamics from force plates" }
    ));
    lines.push(format!(
        "parse (read + parse all files): median {:.1} ms = {:.2} us/frame",
        median(parse.clone()) * 1e3,
        median(parse) * 1e6 / frames as f64
    ));
    lines.push(format!(
        "pipeline (filter, scale, track, kinetics, paths, 2 QPs, JCF): median {:.1} ms over {repeats} runs, min {:.1} ms",
        median(runs.clone()) * 1e3,
        runs.iter().cloned().fold(f64::INFINITY, f64::min) * 1e3
    ));
    lines.push(format!(
        "QP per leg: fast {fast_us:.2} us, clarabel {clarabel_us:.1} us ({} problems): clarabel / fast = {:.0}x",
        sub.len(),
        clarabel_us / fast_us
    ));
    lines.push(format!("pipeline_us_per_frame={pipeline_us:.2} fast_qp_us={fast_us:.3} clarabel_qp_us={clarabel_us:.1}"));
    Ok(lines)
}

/// `kneeload bench --batch N`: the trial `input` as a session of `n` trials run by
/// [`crate::batch::run`], on one thread and on one per core, alternately `repeats` times;
/// medians and their ratio. The last line is exactly
/// `batch_trials=<n> batch_frames=<n> batch_seconds=<median> batch_frames_per_s=<x>` (all cores).
pub fn batch(input: &Path, model: Option<&Path>, n: usize, repeats: usize) -> Result<Vec<String>> {
    use crate::batch::{BatchTrial, run};
    if !(1..=1000).contains(&n) {
        return Err(crate::error::Error::Usage(format!("--batch must be 1 to 1000 trials, not {n}")));
    }
    let path = crate::files::description_path(input);
    let text =
        std::fs::read_to_string(&path).map_err(|e| crate::error::Error::Io { path: path.display().to_string(), message: e.to_string() })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    // As in a real session the trials share the static trial (parsed once) but each has its own
    // motion, kinetics, plates and EMG files: each trial names them by its own path (`./` i
    // times), so nothing but the static is shared, though the files are the same.
    let base: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| crate::error::Error::Input(crate::error::InputError::file(&path.display().to_string(), e.to_string())))?;
    let trials: Vec<BatchTrial> = (0..n)
        .map(|i| {
            let mut d = base.clone();
            for key in ["motion", "kinetics", "force_plates", "emg"] {
                if let Some(f) = d.get_mut(key).and_then(|v| v.get_mut("file")).and_then(|f| f.as_str().map(String::from)) {
                    d[key]["file"] = format!("{}{f}", "./".repeat(i)).into();
                }
            }
            BatchTrial { name: format!("trial{i:03}"), label: path.display().to_string(), description: d.to_string(), dir: dir.clone() }
        })
        .collect();
    let db = crate::files::load_database(model)?;
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let time = |threads: usize| -> Result<(f64, usize)> {
        let t = Instant::now();
        let out = run(&trials, &db, threads, &|_, _, _| {});
        let secs = t.elapsed().as_secs_f64();
        let mut frames = 0;
        for o in out {
            frames += o.run?.summary.frames;
        }
        Ok((secs, frames))
    };
    time(cores)?; // warm-up
    let (mut one, mut all, mut frames) = (Vec::new(), Vec::new(), 0);
    for _ in 0..repeats.clamp(1, 1000) {
        one.push(time(1)?.0);
        let (s, f) = time(cores)?;
        all.push(s);
        frames = f;
    }
    let (one, all) = (median(one), median(all));
    Ok(vec![
        format!("input: {} as a session of {n} trials ({frames} frames), {cores} cores", path.display()),
        format!("batch: 1 thread median {one:.3} s, {cores} threads median {all:.3} s: speed-up {:.2}x", one / all),
        format!("batch_trials={n} batch_frames={frames} batch_seconds={all:.3} batch_frames_per_s={:.0}", frames as f64 / all),
    ])
}
