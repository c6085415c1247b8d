//! `kneeload`: the command line, a thin shell over the library.
//!
//! - `kneeload run <INPUT> --out <DIR> [--force] [--solver fast|clarabel] [--model FILE] [--muscle-strength SET]`
//! - `kneeload analyse | sensitivity grf|mas | whatif <INPUT> --out <DIR> [--force] ...`
//! - `kneeload batch <SESSION|FOLDER> --out <DIR> [--force] [--model FILE] [--threads N]`: every
//!   trial of a session on all cores
//! - `kneeload validate <INPUT> --reference <DIR> [--out <DIR> [--force]]`
//! - `kneeload bench <INPUT> [--model FILE]`
//! - `kneeload curves [--model FILE] [--trial INPUT] [--knee hinge|rolling] --out <DIR> [--force]`: the model's knee
//!   moment-arm curves (a neutral subject's, or a trial's static) per patellar mechanism
//! - `kneeload demo --out <DIR> [--force]`: regenerate the synthetic demo child
//! - `kneeload to-c3d <INPUT> --out <DIR> [--force]`: a trial's files as C3D (static.c3d,
//!   motion.c3d with its plates and EMG, kneeload.json)
//!
//! Every `--out` is checked before the run and written only when complete, through
//! [`kneeload::output`]: an existing one is replaced only with `--force`, and never when it
//! holds files the command does not write.

use clap::{Parser, Subcommand, ValueEnum};
use kneeload::output::{OutputDir, Results};
use kneeload::settings::SolverKind;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "kneeload", version, about = "Muscle forces and knee joint contact forces of a child from gait-lab exports")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum Solver {
    /// Exact dual Newton solver (default).
    Fast,
    /// Clarabel interior point (the reference).
    Clarabel,
}

#[derive(Clone, Copy, ValueEnum)]
enum Knee {
    /// A hinge about the epicondylar axis (the study's).
    Hinge,
    /// gait2392's rolling knee, moment arms about its instantaneous centre.
    Rolling,
}

#[derive(Clone, Copy, ValueEnum)]
enum Study {
    /// Ground reaction components ±5 %.
    Grf,
    /// Muscle attachment sites ±1 cm.
    Mas,
}

#[derive(Clone, Copy, ValueEnum)]
enum Leg {
    /// Left leg.
    Left,
    /// Right leg.
    Right,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the model: write frames.csv, muscles.csv and summary.json, print the summary.
    Run {
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// QP solver (overrides the description's settings).
        #[arg(long, value_enum)]
        solver: Option<Solver>,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// The muscle strength set (overrides the description's `settings.muscle_strength`):
        /// `study`, `gait2392` or `rajagopal2016` with the built-in database.
        #[arg(long)]
        muscle_strength: Option<String>,
    },
    /// Every trial of a session (a kneeload-session.json, or a folder of descriptions) on all
    /// cores: per-trial results and the session's summary.
    Batch {
        /// A kneeload-session.json, a folder holding one, or a folder of descriptions (*.json
        /// files, or subfolders holding kneeload.json).
        input: PathBuf,
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The study's repetition analysis: Table 3.2 and the normalised mean and SD curves.
    Analyse {
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Sensitivity studies: `grf` (ground reactions ±5 %) or `mas` (attachment sites ±1 cm).
    Sensitivity {
        /// `grf` or `mas`.
        #[arg(value_enum)]
        study: Study,
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Repetitions simulated per deviation (MAS), 2 to 100.
        #[arg(long, default_value_t = 5)]
        trials: usize,
        /// GRF deviation as a fraction (GRF), 0 to 0.5.
        #[arg(long, default_value_t = 0.05)]
        fraction: f64,
        /// Attachment displacement, mm (MAS), 0 to 50.
        #[arg(long, default_value_t = 10.0)]
        delta_mm: f64,
    },
    /// A surgical what-if: rerun with a moved or transferred attachment and compare.
    Whatif {
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// A named procedure (`anteromedial tibial tubercle transfer`, `rectus femoris transfer to the sartorius
        /// insertion`); `--preset` is its former name.
        #[arg(long, alias = "preset", conflicts_with = "file")]
        procedure: Option<String>,
        /// The leg the procedure applies to.
        #[arg(long, value_enum, default_value_t = Leg::Right)]
        side: Leg,
        /// A what-if JSON file (name, description, sides, changes).
        #[arg(long)]
        file: Option<PathBuf>,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Compare a run with OpenSim's static optimisation and joint reactions of the same trial
    /// (OpenSim's subject01 walking example): knee and hip contact forces, frame status, muscle
    /// groups. Last line: `validate_knee_rmse_bw=.. validate_knee_r=.. validate_exact_pct=..`.
    Validate {
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// The folder of OpenSim's reference results (`subject01_JointReaction_knee_hip_ankle.sto`,
        /// `subject01_StaticOptimization_force.sto`).
        #[arg(long)]
        reference: PathBuf,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Also write frames.csv, muscles.csv, summary.json and validation.json here (of the
        /// description's settings): new or empty, or earlier validate results with --force.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long, requires = "out")]
        force: bool,
        /// First validate with each of the database's other muscle strength sets, one table
        /// each; the description's own settings come last.
        #[arg(long)]
        every_strength_set: bool,
    },
    /// Time the whole pipeline and each solver on the same frames (build with --release).
    Bench {
        /// A folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Timed repetitions of the pipeline (after one warm-up), 1 to 1000.
        #[arg(long, default_value_t = 7)]
        repeats: usize,
        /// Instead, time `kneeload batch` on a session of this many copies of the trial (one
        /// thread against one per core).
        #[arg(long)]
        batch: Option<usize>,
    },
    /// The model's knee moment-arm curves against knee flexion 0-120 deg, per patellar
    /// mechanism (the cylinder, and the tendon when the database has its patella block):
    /// every knee-crossing muscle's knee flexion moment arm, the patellar tendon angle, r(θ) and
    /// the effective quadriceps moment arm. Writes knee_moment_arms.csv and .svg; prints per
    /// mechanism (and leg) `curves_<mechanism>: tendon_angle_zero_deg=.. eqma_mm@0/30/60/90=..`.
    Curves {
        /// Output folder: new or empty, or this command's earlier results with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the results already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// A database file replacing the built-in one.
        #[arg(long)]
        model: Option<PathBuf>,
        /// A trial (a folder holding kneeload.json, or a description file): its static trial's
        /// child, both legs, with its settings. Without it: a neutral subject (the database
        /// scaled onto its own landmarks), right leg, default settings.
        #[arg(long)]
        trial: Option<PathBuf>,
        /// The knee's kinematics, replacing the trial's `settings.knee` (default: the trial's,
        /// else hinge).
        #[arg(long, value_enum)]
        knee: Option<Knee>,
    },
    /// Write the synthetic demo child (fixtures/demo-child) into a folder.
    Demo {
        /// Output folder: new or empty, or the demo child's files with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace the demo child's files already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
    },
    /// Write a trial (any of the text formats) as C3D: static.c3d, motion.c3d (markers, type 2
    /// force plates, EMG channels) and a kneeload.json naming them, canonical lab frame.
    #[command(name = "to-c3d")]
    ToC3d {
        /// The trial: a folder holding kneeload.json, or a description file.
        input: PathBuf,
        /// Output folder: new or empty, or this command's three files with --force.
        #[arg(long)]
        out: PathBuf,
        /// Replace this command's files already in --out (never a folder holding other files).
        #[arg(long)]
        force: bool,
        /// How motion.c3d stores the plates (FORCE_PLATFORM:TYPE): 2, Fx Fy Fz Mx My Mz; 3, a
        /// Kistler plate's eight sensor channels (sensors 120 mm and 200 mm from the centre);
        /// 4, six raw channels in V and a calibration matrix with cross-talk (a made-up one, to
        /// check a reader's type 4).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=4))]
        plate_type: u8,
    },
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run { input, out, force, solver, model, muscle_strength } => {
            run(&input, &out, force, solver, model.as_deref(), muscle_strength)
        }
        Cmd::Analyse { input, out, force, model } => analyse(&input, &out, force, model.as_deref()),
        Cmd::Batch { input, out, force, model, threads } => batch(&input, &out, force, model.as_deref(), threads),
        Cmd::Sensitivity { study, input, out, force, model, trials, fraction, delta_mm } => {
            sensitivity(study, &input, &out, force, model.as_deref(), trials, fraction, delta_mm)
        }
        Cmd::Whatif { input, out, force, procedure, side, file, model } => {
            whatif(&input, &out, force, procedure.as_deref(), side, file.as_deref(), model.as_deref())
        }
        Cmd::Validate { input, reference, model, out, force, every_strength_set } => {
            validate(&input, &reference, model.as_deref(), out.as_deref(), force, every_strength_set)
        }
        Cmd::Bench { input, model, repeats, batch } => match batch {
            Some(n) => kneeload::bench::batch(&input, model.as_deref(), n, repeats),
            None => kneeload::bench::bench(&input, model.as_deref(), repeats),
        }
        .map(|lines| {
            for l in lines {
                println!("{l}");
            }
        }),
        Cmd::Curves { out, force, model, trial, knee } => curves(&out, force, model.as_deref(), trial.as_deref(), knee),
        Cmd::Demo { out, force } => demo(&out, force),
        Cmd::ToC3d { input, out, force, plate_type } => to_c3d(&input, &out, force, plate_type),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Width of the figures the CLI writes, px.
const FIGURE_WIDTH: u32 = 1000;

/// A command's output files, name and text, committed at once.
type Files = Vec<(String, String)>;

fn to_c3d(input: &Path, out: &Path, force: bool, plate_type: u8) -> kneeload::Result<()> {
    use kneeload::io::c3d::PlateOutput;
    let output = match plate_type {
        3 => PlateOutput::Kistler { a_m: 0.120, b_m: 0.200 },
        4 => PlateOutput::Calibrated { cal: Box::new(kneeload::io::c3d::EXAMPLE_CALIBRATION) },
        _ => PlateOutput::SixComponent,
    };
    let dir = OutputDir::check(out, force, Results::ToC3d)?;
    let trial = kneeload::files::load_trial_path(input)?;
    for w in &trial.warnings {
        eprintln!("warning: {w}");
    }
    // The C3D writer writes files: into the hidden folder, which the commit moves into place.
    let written = kneeload::files::write_trial_c3d(&trial, dir.partial(), &output)?;
    dir.commit::<&str, &[u8]>(&[])?;
    for path in written {
        println!("wrote {}", out.join(path.file_name().unwrap_or_default()).display());
    }
    Ok(())
}

fn demo(out: &Path, force: bool) -> kneeload::Result<()> {
    let dir = OutputDir::check(out, force, Results::Demo)?;
    let files: Files = kneeload::demo::generate()?.into_iter().collect();
    dir.commit(&files)?;
    for (name, _) in &files {
        println!("wrote {}", out.join(name).display());
    }
    Ok(())
}

fn curves(out: &Path, force: bool, model: Option<&Path>, trial: Option<&Path>, knee: Option<Knee>) -> kneeload::Result<()> {
    use kneeload::analysis::curves;
    let dir = OutputDir::check(out, force, Results::Curves)?;
    let trial = trial.map(kneeload::files::load_trial_path).transpose()?;
    let db = kneeload::files::load_database(model)?;
    let mut settings = trial.as_ref().map_or_else(kneeload::settings::Settings::default, |t| t.description.settings.clone());
    if let Some(k) = knee {
        settings.knee = match k {
            Knee::Hinge => kneeload::settings::KneeKinematics::Hinge,
            Knee::Rolling => kneeload::settings::KneeKinematics::Rolling,
        };
    }
    let all = curves::model_curves(&db, trial.as_ref(), &settings)?;
    dir.commit(&[
        ("knee_moment_arms.csv", curves::curves_csv(&all)),
        ("knee_moment_arms.svg", kneeload::figures::knee_curves_svg(&all, FIGURE_WIDTH, 900)?),
    ])?;
    println!("wrote {}/knee_moment_arms.csv, knee_moment_arms.svg", out.display());
    for c in &all {
        let zero = c.tendon_angle_zero_deg().map_or("none in 0-120".to_string(), |z| format!("{z:.1}"));
        let eqma: Vec<String> = [0.0, 30.0, 60.0, 90.0].iter().map(|&a| format!("{:.1}", c.effective_quadriceps_at(a))).collect();
        let side = if trial.is_some() { format!(" side={}", c.side.name()) } else { String::new() };
        println!(
            "curves_{}: knee={} tendon_angle_zero_deg={zero} eqma_mm@0/30/60/90={}{side}",
            c.mechanism.name(),
            c.knee.name(),
            eqma.join("/")
        );
    }
    Ok(())
}

fn analyse(input: &Path, out: &Path, force: bool, model: Option<&Path>) -> kneeload::Result<()> {
    let dir = OutputDir::check(out, force, Results::Analyse)?;
    let trial = kneeload::files::load_trial_path(input)?;
    let db = kneeload::files::load_database(model)?;
    let results = kneeload::pipeline::run(&trial, &db, Default::default())?;
    // A walk gets the gait analyses; anything else the study's squat analyses (which refuse
    // what is not a squat-like trial with their own reason).
    if results.detection.task.task == kneeload::input::detect::Task::Gait {
        return analyse_gait(&results, &trial, dir, out);
    }
    let study = kneeload::analysis::study(&results, &trial)?;
    let a = &study.repetitions;
    let mut files: Files =
        vec![("table_3_2.csv".into(), kneeload::analysis::table_csv(a)), ("repetitions.csv".into(), kneeload::analysis::curves_csv(a))];
    if let Some(ag) = &study.emg {
        files.push(("emg_agreement.csv".into(), kneeload::analysis::emg::agreement_csv(ag)));
    }
    // The study's figures (Fig. 3.1-3.3 and, with sEMG, 3.5).
    use kneeload::figures;
    let mut svgs = vec![
        ("curves_angle_moments.svg", figures::mean_sd_svg(a, &figures::FIGURE_3_1, 2, FIGURE_WIDTH, 640)?),
        ("curves_knee_jcf.svg", figures::mean_sd_svg(a, &figures::FIGURE_3_2, 2, FIGURE_WIDTH, 640)?),
    ];
    if !study.loops.is_empty() {
        svgs.push(("jcf_vs_angle.svg", figures::jcf_angle_svg(&study.loops, FIGURE_WIDTH, 1000)?));
    }
    if let Some(ag) = study.emg.as_ref().filter(|ag| !ag.is_empty()) {
        svgs.push(("emg_agreement.svg", figures::emg_svg(ag, FIGURE_WIDTH, figures::emg_height(ag.len()))?));
    }
    let svg_names = svgs.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
    files.extend(svgs.into_iter().map(|(n, text)| (n.to_string(), text)));
    dir.commit(&files)?;
    if let Some(ag) = &study.emg {
        for g in ag {
            match &g.note {
                None => println!(
                    "  EMG {} {:<24} R = {:.2}, %SEE = {:.1} ({} repetitions)",
                    g.side.name(),
                    g.muscle,
                    g.mean_r,
                    g.mean_see_pct,
                    g.repetitions.len()
                ),
                Some(note) => println!("  EMG {} {:<24} {note}", g.side.name(), g.muscle),
            }
        }
    }
    let complete = a.repetitions.iter().filter(|r| r.complete).count();
    println!("{} repetitions found ({complete} complete)", a.repetitions.len());
    for row in &a.table {
        println!(
            "  {:<24} {:<5} mean peak {:>8.3} SD {:>7.3} CV {:>5.1} % ({})",
            row.quantity.name(),
            row.side.name(),
            row.mean_peak,
            row.sd_peak,
            row.cv_peak_pct,
            row.quantity.unit()
        );
    }
    for l in &a.limbs {
        if let Some(t) = l.test {
            println!("  {:<24} left vs right: t = {:.2}, p = {:.3}", l.quantity.name(), t.t, t.p);
        }
    }
    println!("wrote {}/{svg_names}", out.display());
    println!("wrote {}/table_3_2.csv, repetitions.csv", out.display());
    Ok(())
}

/// Gait figure `k` ([`kneeload::figures::gait_figure`]) of `g` at the CLI's width, `height` px.
fn gait_figure_svg(g: &kneeload::analysis::gait::GaitAnalysis, k: u32, height: u32) -> kneeload::Result<String> {
    kneeload::figures::gait_mean_sd_svg(g, k, FIGURE_WIDTH, height)
}

/// The files `analyse` (`prefix` `gait_`) and `batch` (`session_gait_`) write of a gait
/// analysis: its events, cycles, table and curves, and the angle-and-moments and knee-force
/// figures.
fn gait_files(g: &kneeload::analysis::gait::GaitAnalysis, prefix: &str) -> kneeload::Result<Files> {
    use kneeload::analysis::{self, gait};
    Ok(vec![
        (format!("{prefix}events.csv"), gait::events_csv(g)),
        (format!("{prefix}cycles.csv"), gait::cycles_csv(g)),
        (format!("{prefix}table.csv"), analysis::records_csv(&analysis::rows_records(&g.table, &[]))),
        (format!("{prefix}curves.csv"), analysis::normalised_csv(&g.percent, &g.curves)),
        (format!("{prefix}angle_moments.svg"), gait_figure_svg(g, 1, 640)?),
        (format!("{prefix}knee_jcf.svg"), gait_figure_svg(g, 2, 640)?),
    ])
}

/// `kneeload analyse` on a walking trial: events, cycles, the gait table, curves and figures.
fn analyse_gait(results: &kneeload::pipeline::Results, trial: &kneeload::input::Trial, dir: OutputDir, out: &Path) -> kneeload::Result<()> {
    use kneeload::analysis::gait;
    let g = gait::study(results, trial)?;
    let mut files = gait_files(&g, "gait_")?;
    files.push(("gait_muscles.csv".into(), gait::muscles_csv(&g)));
    files.push(("gait_hip_ankle_jcf.svg".into(), gait_figure_svg(&g, 3, 360)?));
    dir.commit(&files)?;
    println!("task: {}", results.detection.task.described());
    for line in gait::summary_lines(&g) {
        println!("  {line}");
    }
    for row in g.table.iter().filter(|r| r.n > 0) {
        let sd = if row.n > 1 { format!(" SD {:>7.3}", row.sd_peak) } else { String::new() };
        println!(
            "  {:<24} {:<5} mean peak {:>8.3}{sd} ({}, n = {})",
            row.quantity.name(),
            row.side.name(),
            row.mean_peak,
            row.quantity.unit(),
            row.n
        );
    }
    println!("wrote {}/gait_events.csv, gait_cycles.csv, gait_table.csv, gait_curves.csv, gait_muscles.csv", out.display());
    println!("wrote {}/gait_angle_moments.svg, gait_knee_jcf.svg, gait_hip_ankle_jcf.svg", out.display());
    Ok(())
}

/// `kneeload batch`: every trial on a thread pool, a progress bar on stderr, per-trial files,
/// the session summary and the walks' pooled gait analysis; the last line the throughput.
fn batch(input: &Path, out: &Path, force: bool, model: Option<&Path>, threads: Option<usize>) -> kneeload::Result<()> {
    use kneeload::batch;
    use std::io::{IsTerminal, Write};
    if threads == Some(0) {
        return Err(kneeload::Error::Usage("--threads must be at least 1".into()));
    }
    let dir = OutputDir::check(out, force, Results::Batch)?;
    let trials = batch::discover(input)?;
    let db = kneeload::files::load_database(model)?;
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let tty = std::io::stderr().is_terminal();
    let progress = |done: usize, total: usize, o: &batch::TrialOutcome| {
        let what = match &o.run {
            Ok(r) => format!("{} ok ({} frames)", o.name, r.summary.frames),
            Err(e) => format!("{} FAILED: {e}", o.name),
        };
        let mut err = std::io::stderr().lock();
        if tty {
            let width = 30;
            let filled = width * done / total.max(1);
            let _ = write!(err, "\r\x1b[2K[{}{}] {done}/{total} trials  {what}", "#".repeat(filled), "-".repeat(width - filled));
            if done == total {
                let _ = writeln!(err);
            }
        } else {
            let _ = writeln!(err, "batch: {done}/{total} {what}");
        }
    };
    let t0 = std::time::Instant::now();
    let outcomes = batch::run(&trials, &db, threads, &progress);
    let seconds = t0.elapsed().as_secs_f64();
    let entries = batch::entries(&outcomes);
    let gait = kneeload::report::session::gait(&entries)?;
    let mut files: Files = Vec::new();
    for o in &outcomes {
        if let Ok(r) = &o.run {
            files.push((format!("{}.frames.csv", o.name), kneeload::report::frames_csv(&r.results)));
            files.push((format!("{}.muscles.csv", o.name), kneeload::report::muscles_csv(&r.results)));
            files.push((format!("{}.summary.json", o.name), kneeload::report::summary_json(&r.summary)));
        }
    }
    files.push(("session_summary.csv".into(), kneeload::report::session::summary_csv(&entries, gait.as_ref())));
    if let Some(g) = &gait {
        files.extend(gait_files(g, "session_gait_")?);
    }
    dir.commit(&files)?;
    let ran: Vec<&batch::TrialRun> = outcomes.iter().filter_map(|o| o.run.as_ref().ok()).collect();
    let failed: Vec<&batch::TrialOutcome> = outcomes.iter().filter(|o| o.run.is_err()).collect();
    let frames: usize = ran.iter().map(|r| r.summary.frames).sum();
    println!("{} trials on {threads} threads: {} ran, {} failed", outcomes.len(), ran.len(), failed.len());
    for o in &failed {
        if let Err(e) = &o.run {
            println!("  {} failed: {e}", o.name);
        }
    }
    let status = |f: &dyn Fn(&kneeload::report::Summary) -> usize| ran.iter().map(|r| f(&r.summary)).sum::<usize>();
    println!(
        "frames: {frames} ({} exact, {} relaxed bounds, {} reserve, {} skipped, {} unsolved)",
        status(&|s| s.solved_exact),
        status(&|s| s.relaxed_bounds),
        status(&|s| s.reserve_used),
        status(&|s| s.skipped),
        status(&|s| s.unsolved)
    );
    for side in kneeload::anatomy::Side::BOTH {
        let peaks: Vec<f64> = ran
            .iter()
            .map(|r| {
                if side == kneeload::anatomy::Side::Left { r.summary.peaks.left.knee_total_bw } else { r.summary.peaks.right.knee_total_bw }
            })
            .filter(|v| v.is_finite())
            .collect();
        let (m, sd) = kneeload::analysis::stats::mean_sd(&peaks);
        if !peaks.is_empty() {
            println!("{side} knee contact force peak over the trials: {m:.2} (SD {sd:.2}) xBW, n = {}", peaks.len());
        }
    }
    if let Some(g) = &gait {
        for line in kneeload::analysis::gait::summary_lines(g) {
            println!("  {line}");
        }
    }
    println!("wrote {}/session_summary.csv and each trial's <trial>.frames.csv, .muscles.csv, .summary.json", out.display());
    println!(
        "batch_trials={} batch_frames={frames} batch_seconds={seconds:.3} batch_frames_per_s={:.0}",
        outcomes.len(),
        frames as f64 / seconds.max(1e-9)
    );
    if failed.is_empty() {
        Ok(())
    } else {
        Err(kneeload::Error::Data(format!(
            "{} of {} trials failed (listed above and in session_summary.csv); the others' results are written",
            failed.len(),
            outcomes.len()
        )))
    }
}

#[allow(clippy::too_many_arguments)]
fn sensitivity(
    study: Study,
    input: &Path,
    out: &Path,
    force: bool,
    model: Option<&Path>,
    trials: usize,
    fraction: f64,
    delta_mm: f64,
) -> kneeload::Result<()> {
    use kneeload::analysis::{self, sensitivity};
    // The flags first, before any file is read.
    match study {
        Study::Grf => sensitivity::check_grf_fraction("--fraction", fraction)?,
        Study::Mas => {
            sensitivity::check_mas_trials("--trials", trials)?;
            sensitivity::check_mas_delta_mm("--delta-mm", delta_mm)?;
        }
    }
    let dir = OutputDir::check(out, force, if matches!(study, Study::Grf) { Results::GrfSensitivity } else { Results::MasSensitivity })?;
    let t0 = std::time::Instant::now();
    let trial = kneeload::files::load_trial_path(input)?;
    let db = kneeload::files::load_database(model)?;
    let settings = &trial.description.settings;
    let prep = kneeload::pipeline::prepare(&trial, &db)?;
    let base = kneeload::pipeline::run_prepared(&prep, &db, Default::default())?;
    let reps = analysis::analyse(&base, trial.motion.rate_hz, &settings.analysis.repetitions).repetitions;
    match study {
        Study::Grf => {
            let rows = sensitivity::grf(&trial, &db, &reps, fraction)?;
            dir.commit(&[("grf_sensitivity.csv", sensitivity::changes_csv(&rows))])?;
            for r in rows.iter().filter(|r| r.outcome == "knee_jcf_dp peak") {
                println!(
                    "  {:<40} {:<5} peak compression change {:+.3} xBW ({:+.2} %), p = {:.3}",
                    r.deviation,
                    r.side.name(),
                    r.change,
                    r.change_pct,
                    r.p
                );
            }
            println!("wrote {}/grf_sensitivity.csv ({} rows) in {:.2} s", out.display(), rows.len(), t0.elapsed().as_secs_f64());
        }
        Study::Mas => {
            let t1 = std::time::Instant::now();
            let (tasks, rows) = sensitivity::mas(&prep, &db, &reps, trials, delta_mm / 1000.0, &mut |_, _| true)?;
            let secs = t1.elapsed().as_secs_f64();
            let mut files: Files = vec![("mas_sensitivity.csv".into(), sensitivity::changes_csv(&rows))];
            // Fig. 4.1-4.4: the mean (SD) change of each peak knee contact-force component.
            let mut names = Vec::new();
            for c in sensitivity::JCF_COMPONENTS {
                let name = format!("mas_{c}.svg");
                files.push((name.clone(), kneeload::figures::mas_bars_svg(&rows, &format!("{c} peak"), FIGURE_WIDTH, 760)?));
                names.push(name);
            }
            dir.commit(&files)?;
            println!("wrote {}/{}", out.display(), names.join(", "));
            let significant = rows.iter().filter(|r| r.p < 0.05).count();
            println!("{} deviations x outcomes, {significant} with p < 0.05; wrote {}/mas_sensitivity.csv", rows.len(), out.display());
            println!("mas_simulations={} mas_seconds={secs:.3}", tasks.len());
        }
    }
    Ok(())
}

fn whatif(
    input: &Path,
    out: &Path,
    force: bool,
    procedure: Option<&str>,
    side: Leg,
    file: Option<&Path>,
    model: Option<&Path>,
) -> kneeload::Result<()> {
    use kneeload::analysis::whatif;
    use kneeload::anatomy::Side;
    let side = match side {
        Leg::Left => Side::Left,
        Leg::Right => Side::Right,
    };
    let dir = OutputDir::check(out, force, Results::WhatIf)?;
    let trial = kneeload::files::load_trial_path(input)?;
    let db = kneeload::files::load_database(model)?;
    let w: whatif::WhatIf = match (procedure, file) {
        (Some(name), _) => whatif::procedure(name, side)?,
        (None, Some(f)) => {
            let text =
                std::fs::read_to_string(f).map_err(|e| kneeload::Error::Io { path: f.display().to_string(), message: e.to_string() })?;
            whatif::WhatIf::from_json_for(&text, &f.display().to_string(), &db)?
        }
        (None, None) => return Err(kneeload::Error::Usage("give --procedure NAME or --file WHATIF.json".into())),
    };
    let cmp = whatif::compare(&trial, &db, &w)?;
    let (sb, sm) = (kneeload::plots::RunSeries::from_results(&cmp.baseline), kneeload::plots::RunSeries::from_results(&cmp.modified));
    dir.commit(&[
        ("baseline_frames.csv", kneeload::report::frames_csv(&cmp.baseline)),
        ("whatif_frames.csv", kneeload::report::frames_csv(&cmp.modified)),
        ("whatif_comparison.csv", whatif::comparison_csv(&cmp)),
        ("whatif_database.json", cmp.saved_database(&db)?.to_json()),
        ("whatif_knee.svg", kneeload::plots::whatif_svg(&sb, &sm, &w.sides, FIGURE_WIDTH, 900)?),
    ])?;
    println!("what-if \"{}\" on the {} leg(s):", w.name, w.sides.iter().map(|s| s.name()).collect::<Vec<_>>().join(" and "));
    for row in &cmp.peaks {
        println!(
            "  {:<5} {:<28} baseline {:>8.3}  what-if {:>8.3}  change {:>+8.3}",
            row.side.name(),
            row.outcome,
            row.baseline,
            row.modified,
            row.modified - row.baseline
        );
    }
    println!("wrote {}/whatif_knee.svg", out.display());
    println!("wrote {}/baseline_frames.csv, whatif_frames.csv, whatif_comparison.csv, whatif_database.json", out.display());
    Ok(())
}

fn read_sto(dir: &Path, name: &str) -> kneeload::Result<kneeload::io::SignalFile> {
    let p = dir.join(name);
    let text = std::fs::read_to_string(&p).map_err(|e| kneeload::Error::Io { path: p.display().to_string(), message: e.to_string() })?;
    Ok(kneeload::io::mot::parse(&text, &p.display().to_string())?)
}

fn validate(
    input: &Path,
    reference: &Path,
    model: Option<&Path>,
    out: Option<&Path>,
    force: bool,
    every_strength_set: bool,
) -> kneeload::Result<()> {
    use kneeload::analysis::validation;
    let dir = out.map(|o| OutputDir::check(o, force, Results::Validate)).transpose()?;
    let trial = kneeload::files::load_trial_path(input)?;
    let db = kneeload::files::load_database(model)?;
    let jr = read_sto(reference, "subject01_JointReaction_knee_hip_ankle.sto")?;
    let so = read_sto(reference, "subject01_StaticOptimization_force.sto")?;
    let settings = &trial.description.settings;
    let id = trial.description.subject.id.as_deref().unwrap_or("trial");
    let label = |s: &kneeload::settings::Settings| {
        format!("{id}, database {}, muscle_strength {}, pcsa_scaling {}", db.name, s.muscle_strength, s.pcsa_scaling.name())
    };
    if every_strength_set {
        for set in db.strength_set_names().into_iter().filter(|n| *n != settings.muscle_strength) {
            let s = kneeload::settings::Settings { muscle_strength: set.to_string(), ..settings.clone() };
            let results = kneeload::pipeline::run(&trial.with_settings(s.clone()), &db, Default::default())?;
            println!("{}", validation::compare(&results, &jr, &so, &label(&s))?.table());
        }
    }
    let results = kneeload::pipeline::run(&trial, &db, Default::default())?;
    let v = validation::compare(&results, &jr, &so, &label(settings))?;
    if let Some(dir) = dir {
        let summary = kneeload::report::summary(&results, 0.0);
        dir.commit(&[
            ("frames.csv", kneeload::report::frames_csv(&results)),
            ("muscles.csv", kneeload::report::muscles_csv(&results)),
            ("summary.json", kneeload::report::summary_json(&summary)),
            ("validation.json", serde_json::to_string_pretty(&v).expect("validation serialises") + "\n"),
        ])?;
    }
    print!("{}", v.table());
    Ok(())
}

fn run(
    input: &Path,
    out: &Path,
    force: bool,
    solver: Option<Solver>,
    model: Option<&Path>,
    muscle_strength: Option<String>,
) -> kneeload::Result<()> {
    let t0 = std::time::Instant::now();
    let dir = OutputDir::check(out, force, Results::Run)?;
    let trial = kneeload::files::load_trial_path(input)?;
    let db = kneeload::files::load_database(model)?;
    let overrides = kneeload::pipeline::Overrides {
        solver: solver.map(|s| match s {
            Solver::Fast => SolverKind::Fast,
            Solver::Clarabel => SolverKind::Clarabel,
        }),
        muscle_strength,
        ..Default::default()
    };
    let trial = trial.with_settings(overrides.apply(&trial.description.settings, &db)?);
    let results = kneeload::pipeline::run(&trial, &db, Default::default())?;
    let summary = kneeload::report::summary(&results, t0.elapsed().as_secs_f64());
    dir.commit(&[
        ("frames.csv", kneeload::report::frames_csv(&results)),
        ("muscles.csv", kneeload::report::muscles_csv(&results)),
        ("summary.json", kneeload::report::summary_json(&summary)),
    ])?;
    print!("{}", kneeload::report::summary_text(&summary, trial.description.subject.id.as_deref()));
    println!("wrote {}/frames.csv, muscles.csv, summary.json", out.display());
    Ok(())
}
