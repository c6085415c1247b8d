//! The study's figures (method.md §11) as SVG text, drawn with plotters' SVG backend from the
//! analyses' own results, for the CLI (`kneeload analyse`, `kneeload sensitivity mas`) and the
//! page (drawn on its main thread, as [`crate::plots`] explains):
//!
//! - [`mean_sd_svg`]: normalised mean curves with a shaded ±1 SD band per side (Fig. 3.1-3.2);
//! - [`jcf_angle_svg`]: knee contact force components against knee flexion, each complete
//!   repetition's descent and ascent drawn apart (Fig. 3.3);
//! - [`emg_svg`]: the sEMG linear envelope against the model's force, both normalised, per
//!   muscle with its R and %SEE (Fig. 3.5);
//! - [`mas_bars_svg`]: the mean (SD) change of one outcome per attachment site and direction,
//!   per leg (Fig. 4.1-4.4);
//! - [`knee_curves_svg`]: the model's knee moment-arm curves against knee flexion, per
//!   patellar mechanism (`kneeload curves`, the page's Model panel).
//!
//! Colours follow [`crate::plots`]: left Okabe-Ito blue and solid, right vermillion and dashed.

use crate::analysis::curves::{KneeCurves, MuscleCurve};
use crate::analysis::emg::Agreement;
use crate::analysis::sensitivity::{Change, MAS_DIRECTIONS, parse_mas_deviation};
use crate::analysis::{AngleLoop, Curve, Quantity, RepetitionAnalysis};
use crate::anatomy::Side;
use crate::error::{Error, Result};
use crate::plots::{
    Entry, GRID_COLOR, Key, MUSCLE_COLORS, Scale, TICK_PX, TITLE_PX, finite_runs, plot_error, side_color, svg, tick_label, with_legend,
    with_legend_below, y_range,
};
use crate::settings::PatellaMechanism;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The quantities of Fig. 3.1: knee flexion and the external knee moments.
pub const FIGURE_3_1: [Quantity; 4] =
    [Quantity::KneeFlexion, Quantity::KneeFlexionMoment, Quantity::KneeAdductionMoment, Quantity::KneeRotationMoment];
/// The quantities of Fig. 3.2: the knee contact force components.
pub const FIGURE_3_2: [Quantity; 4] = [Quantity::KneeDp, Quantity::KneeAp, Quantity::KneeMl, Quantity::KneeTotal];

/// The gait figures' quantities: 1 knee flexion and the external knee moments (as Fig. 3.1),
/// 2 the knee contact force components (as Fig. 3.2), 3 the hip and ankle contact forces.
pub fn gait_figure(figure: u32) -> Option<&'static [Quantity]> {
    const HIP_ANKLE: [Quantity; 2] = [Quantity::HipTotal, Quantity::AnkleTotal];
    match figure {
        1 => Some(&FIGURE_3_1),
        2 => Some(&FIGURE_3_2),
        3 => Some(&HIP_ANKLE),
        _ => None,
    }
}

/// Gait figure `figure` ([`gait_figure`]) of a gait analysis: mean ± SD over the gait cycle per
/// side, each side's mean foot off dotted, two panels a row, `width` × `height` pixels.
pub fn gait_mean_sd_svg(g: &crate::analysis::gait::GaitAnalysis, figure: u32, width: u32, height: u32) -> Result<String> {
    let q = gait_figure(figure).ok_or_else(|| Error::Plot(format!("figure: no gait figure {figure} (1, 2 or 3)")))?;
    cycle_mean_sd_svg(&g.percent, &g.curves, &Cycle::Gait { foot_off_pct: g.stance_pct }, q, 2, width, height)
}

/// The sEMG envelope's colour (Okabe-Ito black: neither side's colour).
const EMG_COLOR: RGBColor = RGBColor(0x00, 0x00, 0x00);
/// Bar colours per anatomical axis (Okabe-Ito sky blue darkened to 3.9:1 on white, bluish
/// green, reddish purple); the positive direction (anterior, proximal, medial) solid, the
/// negative one pale.
const AXIS_COLORS: [RGBColor; 3] = [RGBColor(0x3A, 0x87, 0xC0), RGBColor(0x00, 0x9E, 0x73), RGBColor(0xCC, 0x79, 0xA7)];
/// Opacity of a negative direction's bar.
const NEGATIVE_OPACITY: f64 = 0.4;
/// Opacity of a ±1 SD band.
const BAND_OPACITY: f64 = 0.2;
/// The x axis of a normalised cycle.
const CYCLE_LABEL: &str = "squat cycle (%), peak knee flexion at 50 %";
const GAIT_CYCLE_LABEL: &str = "gait cycle (%), foot strike to foot strike; dotted: mean foot off";

/// A quantity's axis label, with its unit and sign convention.
pub fn axis_label(q: Quantity) -> &'static str {
    match q {
        Quantity::KneeFlexion => "knee flexion (deg)",
        Quantity::KneeFlexionMoment => "ext. flexion moment (×BW·mm)",
        Quantity::KneeAdductionMoment => "ext. adduction moment (×BW·mm)",
        Quantity::KneeRotationMoment => "ext. int.-rotation moment (×BW·mm)",
        Quantity::KneeDp => "DP (×BW), compression −",
        Quantity::KneeAp => "AP (×BW), anterior +",
        Quantity::KneeMl => "ML (×BW), medial +",
        Quantity::KneeTotal | Quantity::HipTotal | Quantity::AnkleTotal => "|F| (×BW)",
    }
}

/// A quantity's panel title.
pub fn title(q: Quantity) -> &'static str {
    match q {
        Quantity::KneeFlexion => "knee flexion",
        Quantity::KneeFlexionMoment => "external knee flexion moment",
        Quantity::KneeAdductionMoment => "external knee adduction moment",
        Quantity::KneeRotationMoment => "external knee internal-rotation moment",
        Quantity::KneeDp => "knee contact force: distal-proximal (DP), tibia frame",
        Quantity::KneeAp => "knee contact force: anterior-posterior (AP)",
        Quantity::KneeMl => "knee contact force: medial-lateral (ML)",
        Quantity::KneeTotal => "knee contact force: magnitude",
        Quantity::HipTotal => "hip contact force: magnitude",
        Quantity::AnkleTotal => "ankle contact force: magnitude",
    }
}

fn line_style(c: RGBColor) -> ShapeStyle {
    ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: 2 }
}

/// Stretches of consecutive points where every value is finite.
fn finite_stretches<T: Copy>(points: &[T], ok: impl Fn(&T) -> bool) -> Vec<Vec<T>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for p in points {
        if ok(p) {
            cur.push(*p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A line through `points` in `c`, solid or dashed (the legend is [`with_legend`]'s).
fn draw_line<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, points: Vec<(f64, f64)>, c: RGBColor, dashed: bool) -> Result<()> {
    let style = line_style(c);
    if dashed { chart.draw_series(DashedLineSeries::new(points, 7, 4, style)) } else { chart.draw_series(LineSeries::new(points, style)) }
        .map_err(plot_error)?;
    Ok(())
}

/// The chart of one panel: caption, axes with labels and a light grid.
macro_rules! panel_chart {
    ($area:expr, $title:expr, $x:expr, $y:expr, $x_label:expr, $y_label:expr) => {{
        let (x0, x1): (f64, f64) = $x;
        let (y0, y1): (f64, f64) = $y;
        let mut chart = ChartBuilder::on($area)
            .caption($title, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(58)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc($x_label)
            .y_desc($y_label)
            .x_labels(11)
            .y_labels(6)
            .x_label_formatter(&|v| tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .bold_line_style(GRID_COLOR)
            .light_line_style(TRANSPARENT)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_error)?;
        chart
    }};
}

/// One mean ± SD panel: both sides' bands, then their means on top.
fn mean_sd_panel(area: &Area<'_>, percent: &[f64], q: Quantity, curves: &[&Curve], cycle: &Cycle) -> Result<()> {
    let upper: Vec<Vec<f64>> = curves.iter().map(|c| c.mean.iter().zip(&c.sd).map(|(m, s)| m + s).collect()).collect();
    let lower: Vec<Vec<f64>> = curves.iter().map(|c| c.mean.iter().zip(&c.sd).map(|(m, s)| m - s).collect()).collect();
    let y = y_range(upper.iter().chain(&lower).chain(curves.iter().map(|c| &c.mean)).map(Vec::as_slice));
    let x_label = match cycle {
        Cycle::Squat => CYCLE_LABEL,
        Cycle::Gait { .. } => GAIT_CYCLE_LABEL,
    };
    let mut chart = panel_chart!(area, title(q), (0.0, 100.0), y, x_label, axis_label(q));
    if let Cycle::Gait { foot_off_pct } = cycle {
        for side in Side::BOTH {
            let x = foot_off_pct[side.index()];
            if x.is_finite() && curves.iter().any(|c| c.side == side) {
                chart
                    .draw_series(DashedLineSeries::new(vec![(x, y.0), (x, y.1)], 2, 4, line_style(side_color(side))))
                    .map_err(plot_error)?;
            }
        }
    }
    for c in curves {
        let color = side_color(c.side);
        let pts: Vec<(f64, f64, f64)> = percent.iter().zip(c.mean.iter().zip(&c.sd)).map(|(p, (m, s))| (*p, *m, *s)).collect();
        for run in finite_stretches(&pts, |(_, m, s)| m.is_finite() && s.is_finite()) {
            // Upper edge forwards, lower edge backwards: one closed band.
            let mut poly: Vec<(f64, f64)> = run.iter().map(|(p, m, s)| (*p, m + s)).collect();
            poly.extend(run.iter().rev().map(|(p, m, s)| (*p, m - s)));
            chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(BAND_OPACITY).filled()))).map_err(plot_error)?;
        }
    }
    for c in curves {
        let pts: Vec<(f64, f64)> = percent.iter().zip(&c.mean).map(|(p, m)| (*p, *m)).collect();
        for run in finite_stretches(&pts, |(_, m)| m.is_finite()) {
            draw_line(&mut chart, run, side_color(c.side), c.side == Side::Right)?;
        }
    }
    Ok(())
}

/// Normalised mean curves with a shaded ±1 SD band per side (the study's Fig. 3.1 and 3.2): one
/// panel per quantity, `columns` panels a row, `width` × `height` pixels in all.
pub fn mean_sd_svg(a: &RepetitionAnalysis, quantities: &[Quantity], columns: usize, width: u32, height: u32) -> Result<String> {
    cycle_mean_sd_svg(&a.percent, &a.curves, &Cycle::Squat, quantities, columns, width, height)
}

/// What the normalised cycle of a mean ± SD figure is.
pub enum Cycle {
    /// A squat repetition, peak knee flexion at 50 %.
    Squat,
    /// A gait cycle, foot strike to foot strike, with each side's mean foot off, % (drawn as
    /// a dotted line where finite).
    Gait {
        /// `[left, right]`, %.
        foot_off_pct: [f64; 2],
    },
}

/// Normalised mean curves with a ±1 SD band per side over any cycle: the squat's Fig. 3.1-3.2
/// ([`mean_sd_svg`]) and their gait-cycle counterparts.
pub fn cycle_mean_sd_svg(
    percent: &[f64],
    all: &[Curve],
    cycle: &Cycle,
    quantities: &[Quantity],
    columns: usize,
    width: u32,
    height: u32,
) -> Result<String> {
    let columns = columns.clamp(1, quantities.len().max(1));
    let rows = quantities.len().div_ceil(columns);
    let mut panels = Vec::new();
    for q in quantities {
        let curves: Vec<&Curve> = Side::BOTH.iter().filter_map(|s| all.iter().find(|c| c.quantity == *q && c.side == *s)).collect();
        if curves.is_empty() {
            return Err(Error::Plot(format!("figure: the analysis has no {} curve", q.name())));
        }
        panels.push((*q, curves));
    }
    // One legend for the figure, below the panels: the sides of the first panel.
    let legend: Vec<Entry> = panels[0]
        .1
        .iter()
        .map(|c| {
            Entry::new(
                format!("{}: mean ± SD (n = {})", c.side, c.n),
                Key::LineOverFill { color: side_color(c.side), dashed: c.side == Side::Right, opacity: BAND_OPACITY },
            )
        })
        .collect();
    svg(width, height, |root| {
        let root = with_legend_below(root, &legend, Scale::of(width))?;
        for (area, (q, curves)) in root.split_evenly((rows, columns)).iter().zip(&panels) {
            mean_sd_panel(area, percent, *q, curves, cycle)?;
        }
        Ok(())
    })
}

/// Knee contact force components against knee flexion (the study's Fig. 3.3): a row per
/// component (DP, AP, ML, magnitude), a column per leg; every complete repetition's descent
/// (flexing) solid and ascent (extending) dashed, in the leg's colour.
pub fn jcf_angle_svg(loops: &[AngleLoop], width: u32, height: u32) -> Result<String> {
    if loops.is_empty() {
        return Err(Error::Plot("figure: no complete repetition to draw against the knee angle".into()));
    }
    let points = |l: &AngleLoop| l.descent.iter().chain(&l.ascent).copied().collect::<Vec<_>>();
    let angles: Vec<f64> = loops.iter().flat_map(points).map(|p| p.knee_flexion_deg).collect();
    let x = y_range(std::iter::once(angles.as_slice()));
    let components = [Quantity::KneeDp, Quantity::KneeAp, Quantity::KneeMl, Quantity::KneeTotal];
    let mut legend = Vec::new();
    for side in Side::BOTH.into_iter().filter(|s| loops.iter().any(|l| l.side == *s)) {
        legend.push(Entry::new(format!("{side}: descent (flexing)"), Key::Line { color: side_color(side), dashed: false }));
        legend.push(Entry::new(format!("{side}: ascent (extending)"), Key::Line { color: side_color(side), dashed: true }));
    }
    svg(width, height, |root| {
        let root = with_legend_below(root, &legend, Scale::of(width))?;
        let areas = root.split_evenly((4, 2));
        for (c, q) in components.iter().enumerate() {
            // One y range per component, shared by both legs, so that they compare at a glance.
            let values: Vec<f64> = loops.iter().flat_map(points).map(|p| p.jcf[c]).collect();
            let y = y_range(std::iter::once(values.as_slice()));
            for side in Side::BOTH {
                let area = &areas[2 * c + side.index()];
                let caption = format!("{side} knee: {}", axis_label(*q).split(" (").next().unwrap_or(""));
                let mut chart = panel_chart!(area, caption, x, y, "knee flexion (deg)", axis_label(*q));
                let color = side_color(side);
                for l in loops.iter().filter(|l| l.side == side) {
                    for (phase, dashed) in [(&l.descent, false), (&l.ascent, true)] {
                        let pts: Vec<(f64, f64)> = phase.iter().map(|p| (p.knee_flexion_deg, p.jcf[c])).collect();
                        for run in finite_stretches(&pts, |(a, v)| a.is_finite() && v.is_finite()) {
                            draw_line(&mut chart, run, color, dashed)?;
                        }
                    }
                }
            }
        }
        Ok(())
    })
}

/// The height (px) of [`emg_svg`] for `channels` panels: 300 px per row of 3.
pub fn emg_height(channels: usize) -> u32 {
    300 * channels.max(1).div_ceil(3) as u32
}

/// The sEMG agreement (the study's Fig. 3.5): a panel per channel, the mean normalised linear
/// envelope (black) and the mean normalised model force of the mapped muscle (the leg's colour)
/// over the cycle, titled with the mean R and %SEE over repetitions; 3 panels a row.
pub fn emg_svg(agreements: &[Agreement], width: u32, height: u32) -> Result<String> {
    if agreements.is_empty() {
        return Err(Error::Plot("figure: no sEMG channel to draw".into()));
    }
    let columns = agreements.len().min(3);
    let rows = agreements.len().div_ceil(columns);
    let mut legend = vec![Entry::new("sEMG envelope", Key::Line { color: EMG_COLOR, dashed: false })];
    for side in Side::BOTH.into_iter().filter(|s| agreements.iter().any(|a| a.side == *s)) {
        legend.push(Entry::new(format!("model force, {side}"), Key::Line { color: side_color(side), dashed: side == Side::Right }));
    }
    svg(width, height, |root| {
        let root = with_legend_below(root, &legend, Scale::of(width))?;
        for (area, ag) in root.split_evenly((rows, columns)).iter().zip(agreements) {
            let n = ag.envelope_curve.len().max(2);
            let pct = |k: usize| 100.0 * k as f64 / (n - 1) as f64;
            let caption = match &ag.note {
                None => format!("{} {}: R = {:.2}, %SEE = {:.1}", ag.side, ag.muscle, ag.mean_r, ag.mean_see_pct),
                Some(_) if ag.force_curve.is_empty() => format!("{} {}: no predicted force", ag.side, ag.muscle),
                Some(_) => format!("{} {}: no agreement", ag.side, ag.muscle),
            };
            // The channel under the axis (the legend is the figure's, below the panels).
            let x_label = format!("squat cycle (%); sEMG envelope ({})", ag.channel);
            let mut chart = panel_chart!(area, caption, (0.0, 100.0), (0.0, 1.1), x_label.as_str(), "normalised (max = 1)");
            let env: Vec<(f64, f64)> = ag.envelope_curve.iter().enumerate().map(|(k, v)| (pct(k), *v)).collect();
            let force: Vec<(f64, f64)> = ag.force_curve.iter().enumerate().map(|(k, v)| (pct(k), *v)).collect();
            for run in finite_stretches(&env, |(_, v)| v.is_finite()) {
                draw_line(&mut chart, run, EMG_COLOR, false)?;
            }
            for run in finite_stretches(&force, |(_, v)| v.is_finite()) {
                draw_line(&mut chart, run, side_color(ag.side), ag.side == Side::Right)?;
            }
        }
        Ok(())
    })
}

/// One bar of a MAS chart: a deviation's mean change of an outcome on one leg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bar {
    /// Leg.
    pub side: Side,
    /// Attachment site (`quadriceps tendon`).
    pub site: String,
    /// Direction, one of [`MAS_DIRECTIONS`].
    pub direction: String,
    /// Mean change from the baseline, in `unit`.
    pub change: f64,
    /// SD of the per-repetition changes.
    pub change_sd: f64,
    /// Kruskal–Wallis p value against the baseline.
    pub p: f64,
    /// Unit of the outcome.
    pub unit: String,
}

/// The bars of one outcome (`knee_jcf_ap peak`, `vastus lateralis peak force` ...): every MAS
/// row of that outcome, in the rows' order (leg, site, direction).
pub fn mas_bars(rows: &[Change], outcome: &str) -> Vec<Bar> {
    rows.iter()
        .filter(|r| r.outcome == outcome)
        .filter_map(|r| {
            let (site, direction) = parse_mas_deviation(&r.deviation)?;
            Some(Bar {
                side: r.side,
                site: site.to_string(),
                direction: direction.to_string(),
                change: r.change,
                change_sd: r.change_sd,
                p: r.p,
                unit: r.unit.clone(),
            })
        })
        .collect()
}

/// A readable name of a MAS outcome with its unit (`peak knee contact force AP (×BW)`).
pub fn outcome_label(outcome: &str, unit: &str) -> String {
    let unit = match unit {
        "xBW" => "×BW",
        u => u,
    };
    let what = match outcome {
        "knee_jcf_dp peak" => "peak knee contact force DP".to_string(),
        "knee_jcf_ap peak" => "peak knee contact force AP".to_string(),
        "knee_jcf_ml peak" => "peak knee contact force ML".to_string(),
        "knee_jcf_total peak" => "peak knee contact force magnitude".to_string(),
        o => o.to_string(),
    };
    format!("{what} ({unit})")
}

/// The attachment-site sensitivity of one outcome (the study's Fig. 4.1-4.4): a panel per leg,
/// a group of six bars per site (anterior, posterior, proximal, distal, medial, lateral), each
/// the mean change from the baseline with its SD as an error bar; `*` marks p < 0.05
/// (Kruskal–Wallis).
pub fn mas_bars_svg(rows: &[Change], outcome: &str, width: u32, height: u32) -> Result<String> {
    let bars = mas_bars(rows, outcome);
    if bars.is_empty() {
        return Err(Error::Plot(format!("figure: no attachment-site results for \"{outcome}\"")));
    }
    let mut sites: Vec<&str> = Vec::new();
    for b in &bars {
        if !sites.contains(&b.site.as_str()) {
            sites.push(&b.site);
        }
    }
    let sides: Vec<Side> = Side::BOTH.into_iter().filter(|s| bars.iter().any(|b| b.side == *s)).collect();
    // One y range for both legs, always including zero.
    let ends: Vec<f64> =
        bars.iter().flat_map(|b| [b.change + b.change_sd.max(0.0), b.change - b.change_sd.max(0.0), b.change, 0.0]).collect();
    let (y0, y1) = y_range(std::iter::once(ends.as_slice()));
    let y_label = format!(
        "change, mean (SD) ({})",
        outcome_label(outcome, &bars[0].unit).rsplit_once(" (").map_or("", |(_, u)| u.trim_end_matches(')'))
    );
    let n_sites = sites.len();
    svg(width, height, |root| {
        for (area, side) in root.split_evenly((sides.len(), 1)).iter().zip(&sides) {
            let caption =
                format!("{side} leg: {}, change from baseline per attachment-site deviation", outcome_label(outcome, &bars[0].unit));
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 17))
                .margin(8)
                .margin_right(150)
                .x_label_area_size(40)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..n_sites as f64, y0..y1)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .x_desc("attachment site")
                .y_desc(y_label.as_str())
                .y_labels(6)
                .y_label_formatter(&|v| tick_label(*v, y1 - y0))
                .bold_line_style(GRID_COLOR)
                .light_line_style(TRANSPARENT)
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(plot_error)?;
            // The zero line.
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(0.0, 0.0), (n_sites as f64, 0.0)], BLACK.stroke_width(1))))
                .map_err(plot_error)?;
            let width_per = 0.8 / MAS_DIRECTIONS.len() as f64;
            for (k, dir) in MAS_DIRECTIONS.iter().enumerate() {
                let base = AXIS_COLORS[k / 2];
                let fill = if k % 2 == 0 { base.filled() } else { base.mix(NEGATIVE_OPACITY).filled() };
                let mine: Vec<(f64, &Bar)> = bars
                    .iter()
                    .filter(|b| b.side == *side && b.direction == *dir && b.change.is_finite())
                    .map(|b| (sites.iter().position(|s| *s == b.site).expect("listed") as f64 + 0.1 + width_per * k as f64, b))
                    .collect();
                chart
                    .draw_series(mine.iter().map(|(x, b)| Rectangle::new([(*x, 0.0), (*x + width_per, b.change)], fill)))
                    .map_err(plot_error)?;
                chart
                    .draw_series(mine.iter().map(|(x, b)| Rectangle::new([(*x, 0.0), (*x + width_per, b.change)], base.stroke_width(1))))
                    .map_err(plot_error)?;
                // Error bars (± SD) and significance marks.
                let mid = |x: f64| x + 0.5 * width_per;
                for (x, b) in &mine {
                    if b.change_sd.is_finite() && b.change_sd > 0.0 {
                        let (lo, hi) = (b.change - b.change_sd, b.change + b.change_sd);
                        let cap = 0.25 * width_per;
                        let style = RGBColor(0x33, 0x33, 0x33).stroke_width(1);
                        chart
                            .draw_series([
                                PathElement::new(vec![(mid(*x), lo), (mid(*x), hi)], style),
                                PathElement::new(vec![(mid(*x) - cap, lo), (mid(*x) + cap, lo)], style),
                                PathElement::new(vec![(mid(*x) - cap, hi), (mid(*x) + cap, hi)], style),
                            ])
                            .map_err(plot_error)?;
                    }
                    if b.p < 0.05 {
                        let up = b.change >= 0.0;
                        let end = b.change + if up { 1.0 } else { -1.0 } * b.change_sd.max(0.0);
                        let anchor = Pos::new(HPos::Center, if up { VPos::Bottom } else { VPos::Top });
                        chart
                            .draw_series(std::iter::once(Text::new(
                                "*",
                                (mid(*x), end),
                                TextStyle::from(("sans-serif", 16).into_font()).pos(anchor),
                            )))
                            .map_err(plot_error)?;
                    }
                }
            }
            // Site names under their groups (plotters' own x labels sit at ticks, not groups).
            let base_px = area.get_base_pixel();
            for (g, name) in sites.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(g as f64 + 0.5, y0));
                let style = TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
                area.draw(&Text::new(name.to_string(), (px - base_px.0, py - base_px.1 + 4), style)).map_err(plot_error)?;
            }
            // The directions' legend in the right margin (drawn by hand: plotters clips its
            // legend's swatches to the plotting area).
            let (w_px, _) = area.dim_in_pixel();
            let x0 = w_px as i32 - 140;
            for (k, dir) in MAS_DIRECTIONS.iter().enumerate() {
                let y = 44 + 20 * k as i32;
                let base = AXIS_COLORS[k / 2];
                let fill = if k % 2 == 0 { base.filled() } else { base.mix(NEGATIVE_OPACITY).filled() };
                area.draw(&Rectangle::new([(x0, y - 6), (x0 + 16, y + 6)], fill)).map_err(plot_error)?;
                area.draw(&Rectangle::new([(x0, y - 6), (x0 + 16, y + 6)], base.stroke_width(1))).map_err(plot_error)?;
                let style = TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
                area.draw(&Text::new(dir.to_string(), (x0 + 22, y), style)).map_err(plot_error)?;
            }
            let style = TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new("* p < 0.05 (Kruskal-Wallis)", (x0 - 4, 44 + 20 * 6 + 6), style)).map_err(plot_error)?;
        }
        Ok(())
    })
}

/// The mechanisms' lines in panels (b)-(d) of [`knee_curves_svg`], and the cylinder's
/// quadriceps in panel (a): the cylinder grey and dashed, the tendon black and solid.
fn mechanism_style(m: PatellaMechanism) -> (RGBColor, bool) {
    match m {
        PatellaMechanism::Cylinder => (crate::plots::BASELINE_COLOR, true),
        PatellaMechanism::Tendon => (BLACK, false),
    }
}

/// A colour and dash for each muscle of panel (a), no pair used twice while pairs last: the
/// quadriceps solid, the other muscles dashed, then solid in the colours the quadriceps left.
fn muscle_styles(muscles: &[MuscleCurve]) -> Vec<(RGBColor, bool)> {
    let n = MUSCLE_COLORS.len();
    let quads = muscles.iter().filter(|m| m.over_patella).count();
    let others: Vec<(RGBColor, bool)> =
        MUSCLE_COLORS.iter().map(|c| (*c, true)).chain(MUSCLE_COLORS.iter().skip(quads.min(n)).map(|c| (*c, false))).collect();
    let (mut q, mut o) = (0, 0);
    muscles
        .iter()
        .map(|m| {
            if m.over_patella {
                q += 1;
                (MUSCLE_COLORS[(q - 1) % n], false)
            } else {
                o += 1;
                others[(o - 1) % others.len()]
            }
        })
        .collect()
}

/// Draw `y` against `x` in `chart`, broken at NaN, `width_px` wide, solid or dashed.
fn draw_curve<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    x: &[f64],
    y: &[f64],
    (color, dashed): (RGBColor, bool),
    width_px: f64,
    sc: Scale,
) -> Result<()> {
    let style = ShapeStyle { color: color.to_rgba(), filled: false, stroke_width: sc.px(width_px).max(1) as u32 };
    for run in finite_runs(x, y) {
        if dashed {
            chart.draw_series(DashedLineSeries::new(run, sc.px(7.0).max(1) as u32, sc.px(4.0).max(1) as u32, style)).map_err(plot_error)?;
        } else {
            chart.draw_series(LineSeries::new(run, style)).map_err(plot_error)?;
        }
    }
    Ok(())
}

/// The zero line of [`knee_curves_svg`]'s panels (the legend boxes' grey).
const ZERO_LINE_COLOR: RGBColor = crate::plots::LEGEND_BORDER;

/// One panel of [`knee_curves_svg`]: knee flexion 0-120 deg across, `y` up, a light grid, a
/// thin grey line at `zero_line` when given; fonts scaled with the drawing ([`Scale`]).
fn knee_angle_chart<'a, 'b>(
    area: &'a Area<'b>,
    title: &str,
    y: (f64, f64),
    y_label: &str,
    zero_line: Option<f64>,
    sc: Scale,
) -> Result<Chart<'a, 'b>> {
    let (y0, y1) = y;
    let mut chart = ChartBuilder::on(area)
        .caption(title, sc.font(TITLE_PX))
        .margin(sc.px(8.0))
        .margin_right(sc.px(20.0)) // room for the last x tick label, "120"
        .x_label_area_size(sc.px(TICK_PX * 3.0))
        .y_label_area_size(sc.px(TICK_PX * 4.0))
        .build_cartesian_2d(0.0..120.0, y0..y1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("knee flexion (deg)")
        .y_desc(y_label)
        .x_labels(7)
        .y_labels(6)
        .x_label_formatter(&|v| tick_label(*v, 120.0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .bold_line_style(GRID_COLOR)
        .light_line_style(TRANSPARENT)
        .label_style(sc.font(TICK_PX))
        .axis_desc_style(sc.font(TICK_PX))
        .draw()
        .map_err(plot_error)?;
    if let Some(v) = zero_line {
        // Grey and thin: no data line is (black is the tendon's and a muscle's colour).
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, v), (120.0, v)],
                ZERO_LINE_COLOR.stroke_width(sc.px(1.0).max(1) as u32),
            )))
            .map_err(plot_error)?;
    }
    Ok(chart)
}

/// The panel titles of [`knee_curves_svg`], (a) to (d).
pub const KNEE_CURVES_TITLES: [&str; 4] = [
    "(a) knee flexion moment arms",
    "(b) patellar tendon angle",
    "(c) patellar ligament force ratio r(θ)",
    "(d) effective quadriceps moment arm",
];

/// The knee moment-arm curves of [`crate::analysis::curves::model_curves`] against knee flexion
/// 0-120 deg, of one leg (the right one when `curves` has it; the subtitle names it), in 2 × 2
/// panels: (a) every knee-crossing muscle's knee flexion moment arm (mm, flexors +) with the
/// tendon mechanism when `curves` has it, else the cylinder: the quadriceps solid and thicker,
/// the others thinner, a colour and dash each (legend of short labels beside the panel), the
/// cylinder's quadriceps grey and dashed beside the tendon's; (b) the patellar tendon angle (deg,
/// anterior lean +), (c) r(θ) and (d) the effective quadriceps moment arm (mm, extensor +), per
/// mechanism (the cylinder grey and dashed, the tendon black). One legend of the mechanisms
/// below the panels.
pub fn knee_curves_svg(curves: &[KneeCurves], width: u32, height: u32) -> Result<String> {
    let first = curves.first().ok_or_else(|| Error::Plot("figure: no knee moment-arm curves to draw".into()))?;
    let side = if curves.iter().any(|c| c.side == Side::Right) { Side::Right } else { first.side };
    let leg: Vec<&KneeCurves> = curves.iter().filter(|c| c.side == side).collect();
    let find = |m: PatellaMechanism| leg.iter().copied().find(|c| c.mechanism == m);
    let (cylinder, tendon) = (find(PatellaMechanism::Cylinder), find(PatellaMechanism::Tendon));
    let main = tendon.or(cylinder).unwrap_or(leg[0]);
    let mechanisms: Vec<&KneeCurves> = [cylinder, tendon].into_iter().flatten().collect();
    let cylinder_quads: Vec<&MuscleCurve> = match (tendon, cylinder) {
        (Some(_), Some(c)) => c.muscles.iter().filter(|m| m.over_patella).collect(),
        _ => Vec::new(),
    };
    let styles = muscle_styles(&main.muscles);
    let sc = Scale::of(width);
    let others = match curves.iter().find(|c| c.side != side) {
        Some(c) => format!("; the {} leg's are in the CSV", c.side),
        None => String::new(),
    };
    let subtitle = format!("Knee moment-arm curves, {side} leg{others}");
    let mut legend: Vec<Entry> = mechanisms
        .iter()
        .map(|c| (c.mechanism, mechanism_style(c.mechanism)))
        .map(|(m, (color, dashed))| Entry::new(format!("{} mechanism", m.name()), Key::Line { color, dashed }))
        .collect();
    if !cylinder_quads.is_empty() {
        legend.push(Entry::new("(a): each muscle with the tendon; the quadriceps with the cylinder grey", Key::Note));
    }
    let muscle_legend: Vec<Entry> = main
        .muscles
        .iter()
        .zip(&styles)
        .map(|(m, (color, dashed))| Entry::new(m.short.clone(), Key::Line { color: *color, dashed: *dashed }))
        .collect();
    let x = &main.knee_flexion_deg;
    svg(width, height, |root| {
        let root = root.titled(&subtitle, sc.font(TITLE_PX)).map_err(plot_error)?;
        let root = with_legend_below(&root, &legend, sc)?;
        let areas = root.split_evenly((2, 2));
        // (a) Every knee-crossing muscle.
        let area = with_legend(&areas[0], &muscle_legend, sc)?;
        let arms: Vec<&[f64]> = main
            .muscles
            .iter()
            .chain(cylinder_quads.iter().copied())
            .map(|m| m.moment_arm_mm.as_slice())
            .chain(std::iter::once([0.0].as_slice()))
            .collect();
        let knee = match main.knee {
            crate::settings::KneeKinematics::Hinge => String::new(),
            k => format!(", {} knee", k.name()),
        };
        let title = format!("{} ({}{knee})", KNEE_CURVES_TITLES[0], main.mechanism.name());
        let mut chart = knee_angle_chart(&area, &title, y_range(arms.into_iter()), "moment arm (mm), flexor +", Some(0.0), sc)?;
        for m in &cylinder_quads {
            draw_curve(
                &mut chart,
                &cylinder.expect("drawn with the cylinder").knee_flexion_deg,
                &m.moment_arm_mm,
                mechanism_style(PatellaMechanism::Cylinder),
                1.0,
                sc,
            )?;
        }
        for (m, style) in main.muscles.iter().zip(&styles) {
            draw_curve(&mut chart, x, &m.moment_arm_mm, *style, if m.over_patella { 2.0 } else { 1.2 }, sc)?;
        }
        // (b)-(d) One line per mechanism.
        type Of = fn(&KneeCurves) -> &[f64];
        let panels: [(&str, &str, Option<f64>, Of); 3] = [
            (KNEE_CURVES_TITLES[1], "angle (deg), anterior lean +", Some(0.0), |c| &c.tendon_angle_deg),
            (KNEE_CURVES_TITLES[2], "ligament / quadriceps force", None, |c| &c.force_ratio),
            (KNEE_CURVES_TITLES[3], "moment arm (mm), extensor +", None, |c| &c.effective_quadriceps_mm),
        ];
        for (area, (title, y_label, zero, of)) in areas[1..].iter().zip(panels) {
            let mut values: Vec<&[f64]> = mechanisms.iter().map(|c| of(c)).collect();
            if zero.is_some() {
                values.push(&[0.0]);
            }
            let mut chart = knee_angle_chart(area, title, y_range(values.into_iter()), y_label, zero, sc)?;
            for c in &mechanisms {
                draw_curve(&mut chart, &c.knee_flexion_deg, of(c), mechanism_style(c.mechanism), 2.0, sc)?;
            }
        }
        Ok(())
    })
}
