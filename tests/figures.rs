#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The study's figures (crate/src/figures.rs) and their helpers, natively: what is drawn is the
//! analyses' numbers (read back from the SVG's pixels), the SD band encloses the mean, the knee
//! angle loops split at the peak, the bars' heights are the summary's changes; and the CLI
//! writes the figures beside its CSVs.

mod common;

use common::svg::{attr, elements, points};
use common::{fixture, run, trial};
use kneeload::analysis::{self, Quantity, RepetitionAnalysis, sensitivity};
use kneeload::anatomy::Side;
use kneeload::figures;
use kneeload::model::database::Database;
use kneeload::pipeline;

fn demo() -> (kneeload::input::Trial, kneeload::pipeline::Results, RepetitionAnalysis) {
    let t = trial(&fixture("demo-child"));
    let r = run(&t, None);
    let a = analysis::analyse(&r, t.motion.rate_hz, &t.description.settings.analysis.repetitions);
    (t, r, a)
}

/// Least-squares line y = a + b x.
fn fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let b = x.iter().zip(y).map(|(a, c)| (a - mx) * (c - my)).sum::<f64>() / x.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
    (my - b * mx, b)
}

#[test]
fn mean_sd_figure_draws_the_curves_and_the_band_encloses_the_mean() {
    let (_, _, a) = demo();
    // One panel (the left and right knee DP) so that every element belongs to it.
    let svg = figures::mean_sd_svg(&a, &[Quantity::KneeDp], 1, 800, 500).unwrap();
    for text in
        ["squat cycle (%), peak knee flexion at 50 %", "DP (×BW), compression −", "left: mean ± SD (n = 5)", "right: mean ± SD (n = 5)"]
    {
        assert!(svg.contains(text), "figure lacks {text:?}");
    }
    let left = a.curves.iter().find(|c| c.quantity == Quantity::KneeDp && c.side == Side::Left).unwrap();
    // The band: a polygon in the left colour, upper edge forwards then lower edge backwards.
    let band = elements(&svg, "polygon").into_iter().find(|p| attr(p, "fill") == Some("#0072B2")).expect("left band");
    let band = points(band);
    assert_eq!(band.len(), 2 * left.mean.len());
    let (upper, lower): (Vec<_>, Vec<_>) =
        (band[..left.mean.len()].to_vec(), band[left.mean.len()..].iter().rev().copied().collect::<Vec<_>>());
    // The mean: the solid polyline in the left colour with a point per percent.
    let mean = elements(&svg, "polyline").into_iter().map(points).find(|p| p.len() == left.mean.len()).expect("left mean line");
    let mut widest = 0.0f64;
    for k in 0..left.mean.len() {
        assert_eq!(upper[k].0, mean[k].0);
        assert_eq!(lower[k].0, mean[k].0);
        // SVG y grows downwards: mean + SD above (smaller y), mean - SD below.
        assert!(upper[k].1 <= mean[k].1 && mean[k].1 <= lower[k].1, "at {k} %: {:?} {:?} {:?}", upper[k], mean[k], lower[k]);
        widest = widest.max(lower[k].1 - upper[k].1);
    }
    assert!(widest > 10.0, "the band is visible: {widest} px at its widest");
    // The pixels are the analysis's numbers: y is linear in the mean (to rounding), and the
    // band's half-height is the SD on the same scale.
    let ys: Vec<f64> = mean.iter().map(|p| p.1).collect();
    let (a0, b) = fit(&left.mean, &ys);
    assert!(b < 0.0, "larger values higher up");
    for k in 0..left.mean.len() {
        assert!((a0 + b * left.mean[k] - ys[k]).abs() <= 1.0, "mean at {k} %");
        let half = 0.5 * (lower[k].1 - upper[k].1);
        assert!((half - left.sd[k] * b.abs()).abs() <= 1.0, "SD at {k} %: {half} px vs {}", left.sd[k] * b.abs());
        assert!((0.5 * (lower[k].1 + upper[k].1) - ys[k]).abs() <= 1.0, "the band is centred on the mean at {k} %");
    }
    // The study's two figures, four panels each.
    for qs in [figures::FIGURE_3_1, figures::FIGURE_3_2] {
        let svg = figures::mean_sd_svg(&a, &qs, 2, 1000, 640).unwrap();
        assert_eq!(elements(&svg, "polygon").len(), 2 * qs.len(), "a band per side and panel");
        for q in qs {
            assert!(svg.contains(figures::axis_label(q)), "{q:?}");
        }
    }
}

#[test]
fn angle_loops_split_each_repetition_at_its_peak() {
    let (_, r, a) = demo();
    let loops = analysis::angle_loops(&r, &a.repetitions);
    let complete: Vec<_> = a.repetitions.iter().filter(|x| x.complete).collect();
    assert_eq!(loops.len(), 2 * complete.len());
    for l in &loops {
        let rep = complete[l.repetition];
        assert_eq!(l.descent.first().unwrap().frame, rep.start);
        assert_eq!(l.descent.last().unwrap().frame, rep.peak);
        assert_eq!(l.ascent.first().unwrap().frame, rep.peak);
        assert_eq!(l.ascent.last().unwrap().frame, rep.end);
        assert_eq!(l.descent.last(), l.ascent.first(), "the halves meet at the peak");
        assert_eq!(l.descent.len() + l.ascent.len(), rep.end - rep.start + 2);
        // The peak is this leg's deepest flexion of the repetition, to within a couple of
        // degrees (detection uses the smoothed mean of both knees), and well below standing.
        let peak = l.ascent[0].knee_flexion_deg;
        let deepest = l.descent.iter().chain(&l.ascent).map(|p| p.knee_flexion_deg).fold(f64::MIN, f64::max);
        assert!(deepest - peak < 2.0, "{:?} rep {}: peak {peak} vs deepest {deepest}", l.side, l.repetition);
        assert!(peak - l.descent[0].knee_flexion_deg > 30.0 && peak - l.ascent.last().unwrap().knee_flexion_deg > 30.0);
        // The values are the run's.
        for p in l.descent.iter().chain(&l.ascent) {
            let leg = &r.frames[p.frame][l.side.index()];
            assert_eq!(p.knee_flexion_deg, leg.knee_flexion_deg);
            assert_eq!(p.jcf, [Quantity::KneeDp.of(leg), Quantity::KneeAp.of(leg), Quantity::KneeMl.of(leg), Quantity::KneeTotal.of(leg)]);
        }
        // Compression grows with flexion: deeper at the peak than at the start.
        assert!(l.ascent[0].jcf[0] < l.descent[0].jcf[0] - 0.5);
    }
    let svg = figures::jcf_angle_svg(&loops, 1000, 1000).unwrap();
    for text in ["knee flexion (deg)", "descent (flexing)", "ascent (extending)", "left knee: DP", "right knee: |F|"] {
        assert!(svg.contains(text), "figure lacks {text:?}");
    }
    // Per panel, each repetition's descent solid (one polyline) and ascent dashed (many short
    // segments): both sides' colours appear.
    assert!(svg.contains("#0072B2") && svg.contains("#D55E00"));
    assert!(figures::jcf_angle_svg(&[], 1000, 1000).is_err());
}

#[test]
fn emg_figure_shows_each_channels_r_and_see() {
    let (t, r, a) = demo();
    let emg = t.emg.as_ref().expect("the demo child has sEMG");
    let s = &t.description.settings.analysis;
    let ag = analysis::emg::agreement(&r, emg, &a.repetitions, &s.emg, s.repetitions.points).unwrap();
    assert_eq!(ag.len(), 6);
    let svg = figures::emg_svg(&ag, 1000, 600).unwrap();
    for g in &ag {
        let title = match g.note {
            None => format!("{} {}: R = {:.2}, %SEE = {:.1}", g.side, g.muscle, g.mean_r, g.mean_see_pct),
            Some(_) => format!("{} {}: no predicted force", g.side, g.muscle),
        };
        assert!(svg.contains(&title), "figure lacks {title:?}");
        assert!(svg.contains(&format!("sEMG envelope ({})", g.channel)));
        // Means of curves each normalised to a maximum of 1 (no force curve for a silent muscle).
        for c in [&g.envelope_curve, &g.force_curve].into_iter().filter(|c| !c.is_empty()) {
            let m = c.iter().cloned().fold(f64::MIN, f64::max);
            assert!(m <= 1.0 + 1e-12 && m > 0.5, "{}: max {m}", g.muscle);
        }
    }
    assert!(svg.contains("normalised (max = 1)"));
    assert!(figures::emg_svg(&[], 1000, 600).is_err());
}

#[test]
fn mas_deviation_labels_round_trip() {
    for site in ["quadriceps tendon", "biceps femoris", "pes anserinus"] {
        for dir in sensitivity::MAS_DIRECTIONS {
            let label = sensitivity::mas_deviation_label(site, dir, 0.01);
            assert_eq!(sensitivity::parse_mas_deviation(&label), Some((site, dir)), "{label}");
        }
    }
    assert_eq!(sensitivity::mas_deviation_label("gastrocnemii", "distal", 0.01), "gastrocnemii distal 10 mm");
    assert_eq!(sensitivity::parse_mas_deviation("vertical GRF (lab Z) +5%"), None);
    assert_eq!(sensitivity::parse_mas_deviation("quadriceps tendon upwards 10 mm"), None);
}

#[test]
fn mas_bar_heights_are_the_summarys_changes() {
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    let p = pipeline::prepare(&t, &db).unwrap();
    let r = pipeline::run_prepared(&p, &db, Default::default()).unwrap();
    let reps = analysis::analyse(&r, t.motion.rate_hz, &Default::default()).repetitions;
    // Two repetitions keep the test quick; the chart does not depend on their number.
    let (_, rows) = sensitivity::mas(&p, &db, &reps, 2, 0.01, &mut |_, _| true).unwrap();
    let outcome = "knee_jcf_ap peak";
    let bars = figures::mas_bars(&rows, outcome);
    let sites = sensitivity::sites(&db);
    assert_eq!(bars.len(), 2 * sites.len() * 6);
    for b in &bars {
        let row = rows
            .iter()
            .find(|r| {
                r.side == b.side && r.outcome == outcome && r.deviation == sensitivity::mas_deviation_label(&b.site, &b.direction, 0.01)
            })
            .unwrap();
        assert_eq!((b.change, b.change_sd, b.p), (row.change, row.change_sd, row.p));
    }
    // The drawing: in the left panel (the upper half), the filled bars in x order are the left
    // bars in (site, direction) order, each as tall as its change on one scale, above the zero
    // line when positive.
    let (w, h) = (1000u32, 760u32);
    let svg = figures::mas_bars_svg(&rows, outcome, w, h).unwrap();
    for dir in sensitivity::MAS_DIRECTIONS {
        assert!(svg.contains(&format!(">\n{dir}\n<")), "legend lacks {dir}");
    }
    // The zero line: black and across the panel, above the x axis (the lowest such line).
    let zero = elements(&svg, "polyline")
        .into_iter()
        .filter(|e| attr(e, "stroke") == Some("#000000"))
        .map(points)
        .filter(|p| p.len() == 2 && p[0].1 == p[1].1 && p[1].0 - p[0].0 > 500.0 && p[0].1 < h as f64 / 2.0)
        .map(|p| p[0].1)
        .fold(f64::INFINITY, f64::min);
    let mut drawn: Vec<(f64, f64, f64)> = elements(&svg, "rect")
        .into_iter()
        .filter(|e| attr(e, "stroke") == Some("none") && attr(e, "fill") != Some("#FFFFFF"))
        .map(|e| {
            let v = |k| attr(e, k).unwrap().parse::<f64>().unwrap();
            (v("x"), v("y"), v("height"))
        })
        .filter(|(x, y, _)| *y < h as f64 / 2.0 && *x < w as f64 - 150.0)
        .collect();
    drawn.sort_by(|a, b| a.0.total_cmp(&b.0));
    let left: Vec<_> = bars.iter().filter(|b| b.side == Side::Left).collect();
    assert_eq!(drawn.len(), left.len());
    let tallest = left.iter().zip(&drawn).max_by(|a, b| a.0.change.abs().total_cmp(&b.0.change.abs())).unwrap();
    let scale = tallest.1.2 / tallest.0.change.abs();
    for (b, (_, y, height)) in left.iter().zip(&drawn) {
        assert!((height - b.change.abs() * scale).abs() <= 1.0, "{} {}: {height} px vs {}", b.site, b.direction, b.change.abs() * scale);
        if height > &1.0 {
            if b.change > 0.0 {
                assert!((y + height - zero).abs() <= 1.0, "{} {} ends at the zero line", b.site, b.direction);
            } else {
                assert!((y - zero).abs() <= 1.0, "{} {} starts at the zero line", b.site, b.direction);
            }
        }
    }
    assert!(figures::mas_bars_svg(&rows, "no such outcome", w, h).is_err());
}

#[test]
fn whatif_figure_puts_the_baseline_beside_the_change() {
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    let w = analysis::whatif::procedures(Side::Right).into_iter().next().unwrap();
    let c = analysis::whatif::compare(&t, &db, &w).unwrap();
    let (b, m) = (kneeload::plots::RunSeries::from_results(&c.baseline), kneeload::plots::RunSeries::from_results(&c.modified));
    let svg = kneeload::plots::whatif_svg(&b, &m, &w.sides, 1000, 900).unwrap();
    for text in ["right baseline", "right what-if", "AP (×BW), anterior +", "time (s)"] {
        assert!(svg.contains(text), "figure lacks {text:?}");
    }
    assert!(!svg.contains("left baseline"), "only the changed leg");
    let mut short = m.clone();
    short.time_s[0] += 1.0;
    assert!(kneeload::plots::whatif_svg(&b, &short, &w.sides, 1000, 900).is_err());
}

#[test]
fn the_cli_writes_the_figures_and_keeps_its_last_lines() {
    let out = std::env::temp_dir().join(format!("kneeload-figures-{}", std::process::id()));
    let cli = env!("CARGO_BIN_EXE_kneeload");
    let demo = fixture("demo-child");
    let o = std::process::Command::new(cli).args(["analyse", demo.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().last().unwrap(), format!("wrote {}/table_3_2.csv, repetitions.csv", out.display()));
    for f in [
        "curves_angle_moments.svg",
        "curves_knee_jcf.svg",
        "jcf_vs_angle.svg",
        "emg_agreement.svg",
        "table_3_2.csv",
        "repetitions.csv",
        "emg_agreement.csv",
    ] {
        let p = out.join(f);
        assert!(p.exists(), "{f} not written");
        if f.ends_with(".svg") {
            assert!(std::fs::read_to_string(&p).unwrap().starts_with("<svg"), "{f}");
        }
    }
    // Another command's results go to a folder of their own (--out refuses a folder of analyse's).
    std::fs::remove_dir_all(&out).ok();
    let o = std::process::Command::new(cli)
        .args(["sensitivity", "mas", demo.to_str().unwrap(), "--out", out.to_str().unwrap(), "--trials", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let last = text.lines().last().unwrap();
    assert!(last.starts_with("mas_simulations=168 mas_seconds="), "{last}");
    for c in sensitivity::JCF_COMPONENTS {
        assert!(out.join(format!("mas_{c}.svg")).exists(), "mas_{c}.svg not written");
    }
    std::fs::remove_dir_all(&out).ok();
}
