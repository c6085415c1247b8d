#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The plots (crate/src/plots.rs) natively: series taken from a run, NaN gaps, flagged frames
//! shaded, axis labels with units, legends, the left/right colours; bad input refused; the
//! summary's peaks marked where they are (not the largest value of a left-out frame); legends
//! beside the plotting area, never over it; fonts readable in print; the 2 × 2 layout.

mod common;

use common::svg::{attr, elements, points};
use common::{fixture, run, trial};
use kneeload::anatomy::{JointKind, Side};
use kneeload::input::{InputFlag, InputFlagKind};
use kneeload::loads::ContactForce;
use kneeload::pipeline::{LegStatus, Results};
use kneeload::plots::{self, RunSeries};
use kneeload::report;

fn series() -> RunSeries {
    let t = trial(&fixture("demo-child"));
    RunSeries::from_results(&run(&t, None))
}

#[test]
fn series_hold_the_results() {
    let t = trial(&fixture("demo-child"));
    let r = run(&t, None);
    let s = RunSeries::from_results(&r);
    s.validate().unwrap();
    assert_eq!(s.frames(), r.frames.len());
    for f in [0, 700, r.frames.len() - 1] {
        for side in Side::BOTH {
            let leg = &r.frames[f][side.index()];
            assert_eq!(s.jcf_series(side, JointKind::Knee, 0)[f], leg.knee_jcf().dp);
            assert_eq!(s.jcf_series(side, JointKind::Hip, 1)[f], leg.hip_jcf().ap);
            assert_eq!(s.jcf_series(side, JointKind::Ankle, 2)[f], leg.ankle_jcf().ml);
            assert_eq!(s.jcf_series(side, JointKind::Knee, 3)[f], leg.knee_jcf().total());
            assert_eq!(s.knee_flexion_deg[side.index()][f], leg.knee_flexion_deg);
            assert_eq!(s.patellofemoral_bw[side.index()][f], leg.patellofemoral_bw);
        }
        assert_eq!(s.muscle_series(42)[f], r.frame_forces(f)[42]);
    }
    assert_eq!(s.muscles[0].side, Side::Left);
    assert_eq!(s.muscles[42].side, Side::Right);
}

#[test]
fn knee_plot_has_labels_units_legend_and_side_colours() {
    let s = series();
    let svg = plots::jcf_svg(&s, JointKind::Knee, 900, 720, 1).unwrap();
    assert!(svg.starts_with("<svg"));
    for text in [
        "time (s)",
        "DP (×BW), compression −",
        "AP (×BW), anterior +",
        "ML (×BW), medial +",
        "|F| (×BW)",
        ">\nleft\n<",
        ">\nright\n<",
        "in the tibia frame",
    ] {
        assert!(svg.contains(text), "knee plot lacks {text:?}");
    }
    assert!(svg.contains("#0072B2") && svg.contains("#D55E00"), "left/right colours");
    // Every demo frame is exact: nothing is shaded as flagged.
    assert!(s.flagged_intervals().is_empty());
    assert!(!svg.contains("flagged frames"));
}

#[test]
fn flagged_frames_are_shaded_and_gaps_break_the_lines() {
    let mut s = series();
    let n = s.frames();
    // Frames 100-109 of the right leg flagged, 200 skipped on the left (NaN forces).
    for f in 100..110 {
        s.status[1][f] = 2;
    }
    s.status[0][200] = 3;
    for k in 0..12 {
        s.jcf[0][k * n + 200] = f64::NAN;
    }
    let bands = s.flagged_intervals();
    assert_eq!(bands.len(), 2);
    let (a, b) = bands[0];
    assert!((a - (s.time_s[100] - 0.005)).abs() < 1e-12 && (b - (s.time_s[109] + 0.005)).abs() < 1e-12, "{bands:?}");
    let svg = plots::jcf_svg(&s, JointKind::Knee, 900, 720, 1).unwrap();
    assert!(svg.contains("flagged frames"));
    let status = plots::status_svg(&s, 900, 200).unwrap();
    for name in plots::STATUS_NAMES {
        assert!(status.contains(name), "status legend lacks {name}");
    }
    // The left knee DP line is split at the NaN: two polylines for it in the first panel.
    let clean = plots::jcf_svg(&series(), JointKind::Knee, 900, 720, 1).unwrap();
    assert!(svg.matches("<polyline").count() > clean.matches("<polyline").count());
}

#[test]
fn muscle_and_flexion_plots() {
    let s = series();
    let svg = plots::muscles_svg(&s, &[0, 42, 5], 900, 340).unwrap();
    assert!(svg.contains("force (N)"));
    assert!(svg.contains(&format!("left {}", s.muscles[0].name)));
    assert!(svg.contains(&format!("right {}", s.muscles[42].name)));
    assert!(plots::muscles_svg(&s, &[84], 900, 340).is_err());
    assert!(plots::knee_flexion_svg(&s, 900, 260).unwrap().contains("knee flexion (deg)"));
    let mut bad = s.clone();
    bad.knee_flexion_deg[0].pop();
    assert!(plots::knee_flexion_svg(&bad, 900, 260).is_err());
}

fn num(element: &str, name: &str) -> f64 {
    attr(element, name).unwrap_or_else(|| panic!("{name} in {element}")).parse().unwrap()
}

/// The texts of an SVG: (the opening tag, the content), in drawing order.
fn texts(svg: &str) -> Vec<(&str, &str)> {
    svg.match_indices("<text ")
        .map(|(i, _)| {
            let rest = &svg[i..];
            let open = rest.find('>').unwrap();
            let close = rest.find("</text>").unwrap();
            (&rest[..open], rest[open + 1..close].trim())
        })
        .collect()
}

/// The peak labels drawn in a colour, in panel order.
fn peak_labels(svg: &str, color: &str) -> Vec<String> {
    texts(svg)
        .into_iter()
        .filter(|(tag, text)| text.starts_with("peak ") && attr(tag, "fill") == Some(color))
        .map(|(_, t)| t.to_string())
        .collect()
}

/// The printed value of a peak, as the page's table prints it (3 decimals for ×BW).
fn printed(v: f64, decimals: usize) -> String {
    format!("peak {v:.decimals$}")
}

const LEFT: &str = "#0072B2";
const RIGHT: &str = "#D55E00";

fn demo_run() -> Results {
    run(&trial(&fixture("demo-child")), None)
}

#[test]
fn peak_markers_sit_at_the_summarys_peaks() {
    let r = demo_run();
    let summary = report::summary(&r, 0.0);
    let s = RunSeries::from_results(&r);
    let n = s.frames();
    let svg = plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 1).unwrap();
    for (color, p) in [(LEFT, &summary.peaks.left), (RIGHT, &summary.peaks.right)] {
        let want: Vec<String> = [p.knee_dp_bw, p.knee_ap_bw, p.knee_ml_bw, p.knee_total_bw].iter().map(|v| printed(*v, 3)).collect();
        assert_eq!(peak_labels(&svg, color), want, "knee peaks of {color}");
    }
    assert!(svg.contains("table peak, left") && svg.contains("table peak, right"));
    // DP's peak is the most compressive frame: the smallest DP of the left line.
    let dp = s.jcf_series(Side::Left, JointKind::Knee, 0);
    assert_eq!(summary.peaks.left.knee_dp_bw, dp.iter().copied().fold(f64::INFINITY, f64::min));
    // The magnitude's marker sits on the left line at the frame of the summary's peak time: the
    // left lines have a point per frame, the left markers are circles (the first one is the
    // legend's), a black one under a coloured one.
    let f = r.time.iter().position(|t| *t == summary.peaks.left.knee_total_time_s).expect("peak time is a frame's");
    let lines: Vec<Vec<(f64, f64)>> =
        elements(&svg, "polyline").into_iter().filter(|e| attr(e, "stroke") == Some(LEFT)).map(points).filter(|p| p.len() == n).collect();
    assert_eq!(lines.len(), 4, "a left line per panel");
    let circles: Vec<(f64, f64)> =
        elements(&svg, "circle").into_iter().filter(|e| attr(e, "fill") == Some(LEFT)).map(|e| (num(e, "cx"), num(e, "cy"))).collect();
    assert_eq!(circles.len(), 5, "the legend's marker and one per panel");
    assert_eq!(circles[4], lines[3][f], "the magnitude's marker is on the line at frame {f}");
    // Every panel's marker is on its line, at a frame where the line has its peak value.
    for k in 0..4 {
        assert!(lines[k].contains(&circles[k + 1]), "panel {k}: marker {:?} not on the line", circles[k + 1]);
    }
    // Knee flexion (one decimal) and the hip's and ankle's magnitudes (the 4th panel).
    let flex = plots::knee_flexion_svg(&s, 1000, 260).unwrap();
    assert_eq!(peak_labels(&flex, LEFT), vec![printed(summary.peaks.left.knee_flexion_max_deg, 1)]);
    assert_eq!(peak_labels(&flex, RIGHT), vec![printed(summary.peaks.right.knee_flexion_max_deg, 1)]);
    for (joint, l, rt) in [
        (JointKind::Hip, summary.peaks.left.hip_total_bw, summary.peaks.right.hip_total_bw),
        (JointKind::Ankle, summary.peaks.left.ankle_total_bw, summary.peaks.right.ankle_total_bw),
    ] {
        let svg = plots::jcf_svg(&s, joint, 1000, 720, 1).unwrap();
        assert_eq!(peak_labels(&svg, LEFT)[3], printed(l, 3), "{joint:?}");
        assert_eq!(peak_labels(&svg, RIGHT)[3], printed(rt, 3), "{joint:?}");
    }
}

#[test]
fn the_patellofemoral_plot_marks_the_summarys_peaks() {
    let mut r = demo_run();
    // The left leg's largest patellofemoral force made larger still in a frame that needed
    // reserves: the summary leaves it out, and so does the marker.
    let n = r.frames.len();
    let g = (0..n).max_by(|a, b| r.frames[*a][0].patellofemoral_bw.total_cmp(&r.frames[*b][0].patellofemoral_bw)).unwrap();
    r.frames[g][0].patellofemoral_bw *= 1.5;
    r.frames[g][0].status = LegStatus::Reserve;
    let summary = report::summary(&r, 0.0);
    let s = RunSeries::from_results(&r);
    let svg = plots::patellofemoral_svg(&s, "cylinder", 1000, 300).unwrap();
    for text in
        ["patellofemoral contact force |F| (×BW), patella: cylinder", "|F| (×BW)", "time (s)", "table peak, left", "table peak, right"]
    {
        assert!(svg.contains(text), "patellofemoral plot lacks {text:?}");
    }
    assert!(summary.peaks.left.patellofemoral_bw < r.frames[g][0].patellofemoral_bw);
    assert_eq!(peak_labels(&svg, LEFT), vec![printed(summary.peaks.left.patellofemoral_bw, 3)]);
    assert_eq!(peak_labels(&svg, RIGHT), vec![printed(summary.peaks.right.patellofemoral_bw, 3)]);
    // The marker sits on the line.
    let line = elements(&svg, "polyline")
        .into_iter()
        .filter(|e| attr(e, "stroke") == Some(LEFT))
        .map(points)
        .find(|p| p.len() == n)
        .expect("the left line");
    let circles: Vec<(f64, f64)> =
        elements(&svg, "circle").into_iter().filter(|e| attr(e, "fill") == Some(LEFT)).map(|e| (num(e, "cx"), num(e, "cy"))).collect();
    assert!(line.contains(&circles[1]), "the left marker {:?} is on the left line", circles[1]);
    let mut short = s.clone();
    short.patellofemoral_bw[1].pop();
    assert!(plots::patellofemoral_svg(&short, "cylinder", 1000, 300).is_err());
}

#[test]
fn a_larger_value_in_a_left_out_frame_is_not_marked() {
    let mut r = demo_run();
    let n = r.frames.len();
    // The left knee's largest force, made larger still, in frames an input flag leaves out.
    let g = (0..n).max_by(|a, b| r.frames[*a][0].knee_jcf().total().total_cmp(&r.frames[*b][0].knee_jcf().total())).unwrap();
    let c = r.frames[g][0].knee_jcf();
    r.frames[g][0].jcf[JointKind::Knee.index()] = ContactForce { ap: 1.3 * c.ap, dp: 1.3 * c.dp, ml: 1.3 * c.ml };
    let global = r.frames[g][0].knee_jcf().total();
    r.input_flags.push(InputFlag {
        kind: InputFlagKind::KineticsOutlier,
        signal: "test".into(),
        frames: (g - 3..=g + 3).collect(),
        message: "test".into(),
    });
    // The right knee's most compressive frame needed reserve moments.
    let h = (0..n).min_by(|a, b| r.frames[*a][1].knee_jcf().dp.total_cmp(&r.frames[*b][1].knee_jcf().dp)).unwrap();
    r.frames[h][1].status = LegStatus::Reserve;
    let summary = report::summary(&r, 0.0);
    let s = RunSeries::from_results(&r);
    assert_eq!(s.input_outliers.iter().filter(|o| **o == 1).count(), 7);
    let (left, right) = (&summary.peaks.left, &summary.peaks.right);
    assert!(left.knee_total_bw < global - 0.5, "the summary leaves the outlier out: {} vs {global}", left.knee_total_bw);
    assert!(right.knee_dp_bw > r.frames[h][1].knee_jcf().dp, "the summary leaves the reserve frame out");
    let svg = plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 1).unwrap();
    let l = peak_labels(&svg, LEFT);
    assert_eq!(l[3], printed(left.knee_total_bw, 3));
    assert_ne!(l[3], printed(global, 3));
    assert_eq!(peak_labels(&svg, RIGHT)[0], printed(right.knee_dp_bw, 3));
    // Both left-out stretches are shaded.
    assert!(svg.contains("flagged frames"));
    let bands = s.flagged_intervals();
    assert!(
        bands.iter().any(|(a, b)| *a < r.time[g] && r.time[g] < *b) && bands.iter().any(|(a, b)| *a < r.time[h] && r.time[h] < *b),
        "{bands:?}"
    );
}

/// The plotting rectangles of an SVG (one per panel): from the y axis (a vertical black line)
/// to the x axis (a horizontal one), longer than a legend key, as (x0, y0, x1, y1) px.
fn plot_rects(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    let axes: Vec<Vec<(f64, f64)>> = elements(svg, "polyline")
        .into_iter()
        .filter(|e| attr(e, "stroke") == Some("#000000"))
        .map(points)
        .filter(|p| p.len() == 2)
        .collect();
    let y_axes: Vec<&Vec<(f64, f64)>> = axes.iter().filter(|p| p[0].0 == p[1].0 && (p[0].1 - p[1].1).abs() > 60.0).collect();
    let x_axes: Vec<&Vec<(f64, f64)>> = axes.iter().filter(|p| p[0].1 == p[1].1 && (p[0].0 - p[1].0).abs() > 60.0).collect();
    assert_eq!(y_axes.len(), x_axes.len());
    y_axes.iter().zip(&x_axes).map(|(y, x)| (x[0].0.min(x[1].0), y[0].1.min(y[1].1), x[0].0.max(x[1].0), y[0].1.max(y[1].1))).collect()
}

/// The legend box: the one rectangle with the legend's border colour, as (x0, y0, x1, y1) px.
fn legend_box(svg: &str) -> (f64, f64, f64, f64) {
    let boxes: Vec<&str> = elements(svg, "rect").into_iter().filter(|e| attr(e, "stroke") == Some("#999999")).collect();
    assert_eq!(boxes.len(), 1, "one legend");
    let (x, y, w, h) = (num(boxes[0], "x"), num(boxes[0], "y"), num(boxes[0], "width"), num(boxes[0], "height"));
    (x, y, x + w, y + h)
}

fn overlap(a: (f64, f64, f64, f64), b: (f64, f64, f64, f64)) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

#[test]
fn legends_sit_beside_the_plotting_area() {
    let mut s = series();
    for f in 100..110 {
        s.status[1][f] = 2;
    }
    let many: Vec<usize> = (0..12).chain(42..48).collect();
    let plots = [
        ("knee, stacked", plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 1).unwrap(), 4),
        ("knee, 2 × 2", plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 2).unwrap(), 4),
        ("knee flexion", plots::knee_flexion_svg(&s, 1000, 260).unwrap(), 1),
        ("18 muscles", plots::muscles_svg(&s, &many, 1000, 340).unwrap(), 1),
        ("3 muscles, narrow", plots::muscles_svg(&s, &[0, 42, 5], 600, 340).unwrap(), 1),
        ("status", plots::status_svg(&s, 1000, 230).unwrap(), 1),
        ("what-if", plots::whatif_svg(&s, &s, &Side::BOTH, 1000, 900).unwrap(), 4),
    ];
    for (name, svg, panels) in &plots {
        let rects = plot_rects(svg);
        assert_eq!(rects.len(), *panels, "{name}: panels");
        let legend = legend_box(svg);
        for r in &rects {
            assert!(!overlap(*r, legend), "{name}: legend {legend:?} over the plotting area {r:?}");
        }
        // Every data line lies in a plotting rectangle (so the rectangles are the data's).
        for line in elements(svg, "polyline").into_iter().filter(|e| attr(e, "stroke") != Some("#000000")).map(points) {
            let inside = |(x, y): (f64, f64)| rects.iter().any(|r| r.0 - 1.0 <= x && x <= r.2 + 1.0 && r.1 - 1.0 <= y && y <= r.3 + 1.0);
            let in_legend = |(x, y): (f64, f64)| legend.0 <= x && x <= legend.2 && legend.1 <= y && y <= legend.3;
            assert!(
                line.iter().all(|p| inside(*p)) || line.iter().all(|p| in_legend(*p)),
                "{name}: a line outside the plots and the legend"
            );
        }
    }
    // The muscles' legend names all 18 (short names when the full ones take too much room).
    let svg = &plots[3].1;
    for m in &many {
        let ml = &s.muscles[*m];
        assert!(
            svg.contains(&format!("{} {}\n", ml.side, ml.name)) || svg.contains(&format!("{} {}\n", ml.side, ml.short)),
            "legend lacks {}",
            ml.name
        );
    }
}

/// Font sizes (SVG px) of every text.
fn font_sizes(svg: &str) -> Vec<f64> {
    texts(svg).into_iter().map(|(tag, _)| num(tag, "font-size")).collect()
}

#[test]
fn text_prints_at_7_pt_or_more() {
    // The page draws 1000 px wide plots; printed about 700 CSS px wide, a px is 0.7 × 0.75 pt.
    let pt_per_px = 0.7 * 0.75;
    let s = series();
    let page = [
        plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 1).unwrap(),
        plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 2).unwrap(),
        plots::knee_flexion_svg(&s, 1000, 260).unwrap(),
        plots::status_svg(&s, 1000, 230).unwrap(),
        plots::muscles_svg(&s, &[0, 42, 5], 1000, 340).unwrap(),
    ];
    for svg in &page {
        let sizes = font_sizes(svg);
        assert!(sizes.len() > 10);
        let smallest = sizes.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(smallest * pt_per_px >= 7.0, "a text prints at {:.1} pt", smallest * pt_per_px);
    }
    // Fonts scale with the drawing: twice as wide, twice as large.
    let small = font_sizes(&page[2]);
    let large = font_sizes(&plots::knee_flexion_svg(&s, 2000, 520).unwrap());
    assert_eq!(small.len(), large.len());
    for (a, b) in small.iter().zip(&large) {
        assert!((b / a - 2.0).abs() < 1e-9, "{a} -> {b}");
    }
}

#[test]
fn two_columns_make_a_2_by_2_grid() {
    let s = series();
    let svg = plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 2).unwrap();
    let rects = plot_rects(&svg);
    assert_eq!(rects.len(), 4);
    let mut xs: Vec<i64> = rects.iter().map(|r| r.0 as i64).collect();
    let mut ys: Vec<i64> = rects.iter().map(|r| r.1 as i64).collect();
    xs.sort();
    xs.dedup();
    ys.sort();
    ys.dedup();
    assert_eq!((xs.len(), ys.len()), (2, 2), "two columns and two rows: {rects:?}");
    for text in ["DP (×BW), compression −", "AP (×BW), anterior +", "ML (×BW), medial +", "|F| (×BW)"] {
        assert!(svg.contains(text), "2 × 2 plot lacks {text:?}");
    }
    // Stacked: one column of four.
    let stacked = plot_rects(&plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 1).unwrap());
    assert!(stacked.iter().all(|r| r.0 == stacked[0].0) && stacked.len() == 4);
    assert!(plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 3).is_err());
    assert!(plots::jcf_svg(&s, JointKind::Knee, 1000, 720, 0).is_err());
}

/// WCAG 2.2 relative-luminance contrast of an sRGB colour against white.
fn contrast_on_white(c: plotters::style::RGBColor) -> f64 {
    let lin = |v: u8| {
        let x = f64::from(v) / 255.0;
        if x <= 0.03928 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) }
    };
    let l = 0.2126 * lin(c.0) + 0.7152 * lin(c.1) + 0.0722 * lin(c.2);
    1.05 / (l + 0.05)
}

#[test]
fn every_line_and_status_colour_has_3_to_1_contrast_on_white() {
    // WCAG 2.2 1.4.11 (non-text contrast): lines and status bars a reader must tell from the page.
    for c in plots::MUSCLE_COLORS.iter().chain(&plots::STATUS_COLORS).chain(&[plots::LEFT_COLOR, plots::RIGHT_COLOR]) {
        let k = contrast_on_white(*c);
        assert!(k >= 3.0, "#{:02X}{:02X}{:02X}: {k:.2}:1", c.0, c.1, c.2);
    }
}
