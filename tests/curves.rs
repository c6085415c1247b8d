#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The model's knee moment-arm curves (issue 11): `kneeload curves` writes
//! knee_moment_arms.csv and .svg for a neutral subject or a trial's static, per patellar
//! mechanism; the curves are smooth, the hamstrings flex and the quadriceps extend the knee.

mod common;

use common::fixture;
use kneeload::analysis::curves::{KneeCurves, model_curves};
use kneeload::anatomy::Side;
use kneeload::model::database::Database;
use kneeload::settings::{PatellaMechanism, Settings};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh folder path of this test's own under the system's temporary folder (absent).
fn scratch(tag: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("kneeload-curves-{}-{tag}", std::process::id()));
    std::fs::remove_dir_all(&p).ok();
    p
}

/// Run `kneeload curves` with `args` into a new folder; its CSV, SVG and standard output.
fn cli(tag: &str, args: &[&str]) -> (String, String, String) {
    let out = scratch(tag);
    let o = Command::new(env!("CARGO_BIN_EXE_kneeload")).arg("curves").args(args).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "kneeload curves {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let files = (read("knee_moment_arms.csv"), read("knee_moment_arms.svg"), String::from_utf8(o.stdout).unwrap());
    let mut names: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["knee_moment_arms.csv", "knee_moment_arms.svg"]);
    std::fs::remove_dir_all(&out).ok();
    files
}

const HEADER: &str =
    "mechanism,knee,side,knee_flexion_deg,patellar_tendon_angle_deg,patellar_force_ratio,effective_quadriceps_moment_arm_mm";

/// The CSV's rows as (mechanism, side, numbers); checks the header: the fixed columns, then one
/// `<short>_knee_flexion_moment_arm_mm` per knee-crossing muscle of the database, and that every
/// row's knee kinematics are `knee`.
fn rows_with(csv: &str, knee: &str) -> Vec<(String, String, Vec<f64>)> {
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(HEADER), "{header}");
    let muscles: Vec<&str> = header[HEADER.len()..].split(',').skip(1).collect();
    let knee_crossing = ["BFLH", "BFSH", "GASL", "GASM", "GRA", "RF", "SAR", "SM", "ST", "TFL", "VI", "VL", "VM", "VMO"];
    assert_eq!(muscles, knee_crossing.map(|m| format!("{m}_knee_flexion_moment_arm_mm")));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7 + muscles.len(), "{l}");
            assert_eq!(f[1], knee, "{l}");
            (f[0].to_string(), f[2].to_string(), f[3..].iter().map(|v| v.parse::<f64>().unwrap_or_else(|e| panic!("{v}: {e}"))).collect())
        })
        .collect()
}

/// [`rows_with`] the default knee, the hinge.
fn rows(csv: &str) -> Vec<(String, String, Vec<f64>)> {
    rows_with(csv, "hinge")
}

/// The rows of one mechanism and side, which must run 0 to 120 deg in 1 deg steps.
fn check_angles(rows: &[(String, String, Vec<f64>)], mechanism: &str, side: &str) {
    let mine: Vec<&Vec<f64>> = rows.iter().filter(|(m, s, _)| m == mechanism && s == side).map(|(_, _, v)| v).collect();
    assert_eq!(mine.len(), 121, "{mechanism} {side}");
    for (k, v) in mine.iter().enumerate() {
        assert!((v[0] - k as f64).abs() <= 1e-9, "{mechanism} {side}: row {k} knee flexion {}", v[0]);
    }
}

#[test]
fn the_command_writes_the_csv_and_the_figure_of_a_neutral_subject() {
    let (csv, svg, stdout) = cli("neutral", &[]);
    let r = rows(&csv);
    // The built-in database has a patella block: the cylinder, then the tendon, the right leg.
    assert_eq!(r.len(), 2 * 121);
    assert!(r[..121].iter().all(|(m, s, _)| m == "cylinder" && s == "right"));
    assert!(r[121..].iter().all(|(m, s, _)| m == "tendon" && s == "right"));
    check_angles(&r, "cylinder", "right");
    check_angles(&r, "tendon", "right");
    // The cylinder passes the quadriceps force on whole: r = 1.
    assert!(r[..121].iter().all(|(_, _, v)| v[2] == 1.0));
    check_svg(&svg);
    assert!(svg.contains("right leg") && !svg.contains("left leg"), "the subtitle names the one leg drawn");
    for m in ["cylinder", "tendon"] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("curves_{m}: knee=hinge tendon_angle_zero_deg=")))
            .unwrap_or_else(|| panic!("no curves_{m} line in\n{stdout}"));
        let eqma = line.split("eqma_mm@0/30/60/90=").nth(1).unwrap();
        let values: Vec<f64> = eqma.split('/').map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), 4, "{line}");
        assert!(values.iter().all(|v| *v > 0.0), "the quadriceps extend the knee: {line}");
    }
}

#[test]
fn the_command_s_knee_option_draws_the_rolling_knee() {
    let eqma = |stdout: &str, knee: &str| -> Vec<f64> {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("curves_cylinder: knee={knee} ")))
            .unwrap_or_else(|| panic!("no cylinder line with knee={knee} in\n{stdout}"));
        line.split("eqma_mm@0/30/60/90=").nth(1).unwrap().split('/').map(|v| v.parse().unwrap()).collect()
    };
    let (hinge_csv, _, hinge) = cli("hinge", &["--knee", "hinge"]);
    let (rolling_csv, svg, rolling) = cli("rolling", &["--knee", "rolling"]);
    assert_eq!(rows(&hinge_csv).len(), rows_with(&rolling_csv, "rolling").len());
    check_svg(&svg);
    // About the rolling knee's instantaneous centre, which moves with flexion, the quadriceps'
    // moment arm is no longer the hinge's near constant (tests/knee.rs checks the values against
    // OpenSim's).
    let (h, r) = (eqma(&hinge, "hinge"), eqma(&rolling, "rolling"));
    let spread = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread(&r) > 5.0 && spread(&r) > 3.0 * spread(&h), "hinge {h:?} and rolling {r:?} at 0/30/60/90 deg");
}

#[test]
fn the_command_draws_a_trials_static_with_both_legs() {
    let demo = fixture("demo-child");
    let (csv, svg, stdout) = cli("demo", &["--trial", demo.to_str().unwrap()]);
    let r = rows(&csv);
    assert_eq!(r.len(), 4 * 121);
    for m in ["cylinder", "tendon"] {
        for s in ["left", "right"] {
            check_angles(&r, m, s);
            assert!(stdout.contains(&format!("curves_{m}: ")) && stdout.contains(&format!(" side={s}")), "{stdout}");
        }
    }
    check_svg(&svg);
    assert!(svg.contains("right leg; the left leg&apos;s are in the CSV"), "the subtitle says which leg is drawn");
}

/// The figure is well-formed XML, an `<svg>` with the four panel titles.
fn check_svg(svg: &str) {
    assert!(svg.trim_start().starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("the SVG does not parse: {e}"));
    for t in [
        "(a) knee flexion moment arms",
        "(b) patellar tendon angle",
        "(c) patellar ligament force ratio r(θ)",
        "(d) effective quadriceps moment arm",
    ] {
        assert!(svg.contains(t), "no panel titled {t}");
    }
}

/// Every curve the tests look at: the neutral subject's and the demo child's.
fn all_curves() -> Vec<(String, KneeCurves)> {
    let db = Database::default_database();
    let mut out: Vec<(String, KneeCurves)> =
        model_curves(&db, None, &Settings::default()).unwrap().into_iter().map(|c| ("neutral subject".to_string(), c)).collect();
    let trial = common::trial(&fixture("demo-child"));
    out.extend(model_curves(&db, Some(&trial), &trial.description.settings).unwrap().into_iter().map(|c| ("demo child".to_string(), c)));
    out
}

#[test]
fn the_curves_come_per_mechanism_cylinder_first() {
    let db = Database::default_database();
    let neutral = model_curves(&db, None, &Settings::default()).unwrap();
    assert_eq!(
        neutral.iter().map(|c| (c.mechanism, c.side)).collect::<Vec<_>>(),
        [(PatellaMechanism::Cylinder, Side::Right), (PatellaMechanism::Tendon, Side::Right)]
    );
    // Whatever the settings' own mechanism.
    let tendon = Settings { patella: PatellaMechanism::Tendon, ..Settings::default() };
    assert_eq!(model_curves(&db, None, &tendon).unwrap(), neutral);
    // A database without the patella block: the cylinder only.
    let mut plain = db.clone();
    plain.patella = None;
    let c = model_curves(&plain, None, &Settings::default()).unwrap();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0], neutral[0], "the cylinder's curves do not depend on the patella block");
    // Its figure: the cylinder's muscles in panel (a), no tendon in the legend.
    let svg = kneeload::figures::knee_curves_svg(&c, 1000, 900).unwrap();
    check_svg(&svg);
    assert!(svg.contains("(a) knee flexion moment arms (cylinder)") && !svg.contains("tendon mechanism"));
    assert!(kneeload::figures::knee_curves_svg(&[], 1000, 900).is_err(), "no curves, no figure");
    for c in &neutral {
        for (k, a) in c.knee_flexion_deg.iter().enumerate() {
            assert!((a - k as f64).abs() <= 1e-9, "{:?}: {a} at {k}", c.mechanism);
        }
    }
}

#[test]
fn every_moment_arm_changes_smoothly_with_the_knee_angle() {
    // At most 1 mm per degree between neighbouring angles for the demo child (a child: what
    // the model is for). Moment arms scale with the segments' lengths, so for the neutral
    // subject (the adult database itself) the bound is 1 mm per degree over the child's length
    // factor (thigh and shank mean): the same curve, child-sized.
    let db = Database::default_database();
    let trial = common::trial(&fixture("demo-child"));
    let child = kneeload::pipeline::scaled_model(&trial, &db).unwrap();
    let factor = child.legs.iter().map(|l| 0.5 * (l.scale.thigh.y + l.scale.shank.y)).fold(f64::INFINITY, f64::min);
    assert!((0.5..0.95).contains(&factor), "the demo child is smaller than the database's adult: {factor}");
    for (who, c) in all_curves() {
        let bound = if who == "demo child" { 1.0 } else { 1.0 / factor };
        for m in &c.muscles {
            for (k, w) in m.moment_arm_mm.windows(2).enumerate() {
                let per_deg = (w[1] - w[0]).abs() / (c.knee_flexion_deg[k + 1] - c.knee_flexion_deg[k]);
                assert!(
                    per_deg <= bound,
                    "{who}, {} {}, {}: {per_deg:.3} mm/deg between {k} and {} deg (at most {bound:.3})",
                    c.mechanism.name(),
                    c.side,
                    m.name,
                    k + 1
                );
            }
        }
    }
}

#[test]
fn the_hamstrings_flex_and_the_quadriceps_extend_the_knee() {
    for (who, c) in all_curves() {
        let find = |name: &str| c.muscles.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("{who}: no {name}"));
        for name in ["semimembranosus", "biceps femoris long head"] {
            let m = find(name);
            for (a, v) in c.knee_flexion_deg.iter().zip(&m.moment_arm_mm) {
                if (30.0..=90.0).contains(a) {
                    assert!(*v > 0.0, "{who}, {} {}: {name} {v:.1} mm at {a} deg", c.mechanism.name(), c.side);
                }
            }
        }
        let quads: Vec<_> = c.muscles.iter().filter(|m| m.over_patella).collect();
        assert_eq!(quads.iter().map(|m| m.short.as_str()).collect::<Vec<_>>(), ["RF", "VI", "VL", "VM", "VMO"]);
        for m in quads {
            for (a, v) in c.knee_flexion_deg.iter().zip(&m.moment_arm_mm) {
                assert!(*v < 0.0, "{who}, {} {}: {} {v:.1} mm at {a} deg", c.mechanism.name(), c.side, m.name);
            }
        }
        for (a, v) in c.knee_flexion_deg.iter().zip(&c.effective_quadriceps_mm) {
            assert!(*v > 0.0, "{who}, {} {}: effective quadriceps moment arm {v:.1} mm at {a} deg", c.mechanism.name(), c.side);
        }
    }
}

#[test]
fn a_bad_trial_is_named() {
    let out = scratch("bad");
    let missing = Path::new("no-such-trial-folder");
    let o = Command::new(env!("CARGO_BIN_EXE_kneeload"))
        .args(["curves", "--trial", missing.to_str().unwrap(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no-such-trial-folder"), "{err}");
    assert!(!out.exists(), "nothing written");
}

#[test]
fn the_out_folder_is_checked_before_and_replaced_only_with_force() {
    let out = scratch("force");
    let run = |force: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_kneeload"));
        c.arg("curves").arg("--out").arg(&out);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    assert!(run(false).status.success());
    let again = run(false);
    assert!(!again.status.success());
    assert_eq!(
        String::from_utf8_lossy(&again.stderr).trim(),
        format!(
            "error: --out {}: already holds results (knee_moment_arms.csv, \
             knee_moment_arms.svg); add --force to replace them, or choose another --out",
            out.display()
        )
    );
    assert!(run(true).status.success());
    // Another command's results are never replaced.
    std::fs::write(out.join("frames.csv"), "a run's frames\n").unwrap();
    let other = run(true);
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr).contains("frames.csv of kneeload run"), "{}", String::from_utf8_lossy(&other.stderr));
    std::fs::remove_dir_all(&out).ok();
}
