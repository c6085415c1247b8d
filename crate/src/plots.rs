//! Plots of a run as SVG text, drawn with plotters' SVG backend: joint contact force
//! components, knee flexion, muscle forces and frame status against time.
//!
//! The web page draws them on its main thread: on wasm, plotters measures text through the
//! page's `document`, which a Web Worker does not have (text drawn in a worker panics). The
//! worker therefore sends the per-frame series ([`RunSeries`]) and the page calls these
//! functions.
//!
//! Readability: left is blue and solid, right is vermillion and dashed (Okabe & Ito's palette,
//! which readers with any common colour-vision deficiency can tell apart; the dash keeps them
//! apart in grey print too). Flagged frames (any status but `exact`: relaxed bounds, reserve,
//! skipped, unsolved) are shaded grey on every time axis.

use crate::anatomy::{JointKind, Side};
use crate::error::{Error, Result};
use crate::pipeline::Results;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

/// Left side: Okabe-Ito blue.
pub const LEFT_COLOR: RGBColor = RGBColor(0x00, 0x72, 0xB2);
/// Right side: Okabe-Ito vermillion.
pub const RIGHT_COLOR: RGBColor = RGBColor(0xD5, 0x5E, 0x00);
/// Colours for several muscles (Okabe-Ito, yellow left out: too pale on white).
pub const MUSCLE_COLORS: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
];
/// Shading of flagged frames.
const FLAG_COLOR: RGBColor = RGBColor(0xD0, 0xD0, 0xD0);
/// Frame status colours, indexed by [`crate::pipeline::LegStatus::severity`]: exact, relaxed
/// bounds, reserve, skipped, unsolved (Okabe-Ito; unsolved vermillion, the alarm).
pub const STATUS_COLORS: [RGBColor; 5] =
    [RGBColor(0x00, 0x9E, 0x73), RGBColor(0xE6, 0x9F, 0x00), RGBColor(0xCC, 0x79, 0xA7), RGBColor(0x00, 0x00, 0x00), RGBColor(0xD5, 0x5E, 0x00)];
/// Frame status names, indexed by [`crate::pipeline::LegStatus::severity`].
pub const STATUS_NAMES: [&str; 5] = ["exact", "relaxed bounds", "reserve moments", "skipped", "unsolved"];

/// The contact force components of [`RunSeries::jcf`], in order.
pub const COMPONENTS: [&str; 4] = ["dp", "ap", "ml", "total"];

/// A muscle as the plots label it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MuscleLabel {
    /// Side.
    pub side: Side,
    /// Database name (`rectus femoris`).
    pub name: String,
    /// Short label (`RF`).
    pub short: String,
    /// Functional group (`knee extensors` ...).
    pub group: String,
}

/// The per-frame series of a run that the plots need (what the page's worker sends to its main
/// thread).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSeries {
    /// Time of each frame, s.
    pub time_s: Vec<f64>,
    /// Contact forces per side (left, right), ×BW, component-major:
    /// `jcf[side][(joint * 4 + component) * frames + frame]`, joints hip, knee, ankle
    /// ([`JointKind::index`]), components DP, AP, ML, total ([`COMPONENTS`]); NaN where skipped.
    pub jcf: [Vec<f64>; 2],
    /// Knee flexion per side, deg.
    pub knee_flexion_deg: [Vec<f64>; 2],
    /// Frame status per side: [`crate::pipeline::LegStatus::severity`] (0 exact, 1 relaxed
    /// bounds, 2 reserve, 3 skipped, 4 unsolved).
    pub status: [Vec<u8>; 2],
    /// The muscles, left then right.
    pub muscles: Vec<MuscleLabel>,
    /// Muscle forces, N, frame-major as in [`Results::forces_n`].
    pub forces_n: Vec<f64>,
}

impl RunSeries {
    /// The series of a run.
    pub fn from_results(r: &Results) -> RunSeries {
        let n = r.frames.len();
        let mut s = RunSeries { time_s: r.time.clone(), ..Default::default() };
        for side in Side::BOTH {
            let i = side.index();
            let mut jcf = vec![f64::NAN; 12 * n];
            for (f, pair) in r.frames.iter().enumerate() {
                let leg = &pair[i];
                for j in JointKind::ALL {
                    let c = &leg.jcf[j.index()];
                    for (k, v) in [c.dp, c.ap, c.ml, c.total()].into_iter().enumerate() {
                        jcf[(j.index() * 4 + k) * n + f] = v;
                    }
                }
            }
            s.jcf[i] = jcf;
            s.knee_flexion_deg[i] = r.frames.iter().map(|p| p[i].knee_flexion_deg).collect();
            s.status[i] = r.frames.iter().map(|p| p[i].status.severity()).collect();
        }
        s.muscles = r.muscles.iter().map(|m| MuscleLabel { side: m.side, name: m.name.clone(), short: m.short.clone(), group: m.group.clone() }).collect();
        s.forces_n = r.forces_n.clone();
        s
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.time_s.len()
    }

    /// One contact force component of one side and joint, per frame; `component` indexes
    /// [`COMPONENTS`].
    pub fn jcf_series(&self, side: Side, joint: JointKind, component: usize) -> &[f64] {
        let n = self.frames();
        let k = joint.index() * 4 + component;
        &self.jcf[side.index()][k * n..(k + 1) * n]
    }

    /// The force of muscle `m` (index into [`RunSeries::muscles`]) per frame, N.
    pub fn muscle_series(&self, m: usize) -> Vec<f64> {
        let k = self.muscles.len();
        (0..self.frames()).map(|f| self.forces_n[f * k + m]).collect()
    }

    /// Check the lengths agree (the page builds a series from arrays it was sent).
    pub fn validate(&self) -> Result<()> {
        let n = self.frames();
        let ok = self.jcf.iter().all(|v| v.len() == 12 * n)
            && self.knee_flexion_deg.iter().all(|v| v.len() == n)
            && self.status.iter().all(|v| v.len() == n)
            && self.forces_n.len() == n * self.muscles.len();
        if ok { Ok(()) } else { Err(Error::Model("plot series: array lengths do not match the number of frames".into())) }
    }

    /// Runs of consecutive flagged frames (any side not `exact`), as time intervals (s), each
    /// widened by half a frame on both sides.
    pub fn flagged_intervals(&self) -> Vec<(f64, f64)> {
        let n = self.frames();
        let half = if n > 1 { 0.5 * (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64 } else { 0.005 };
        let flagged = |f: usize| self.status[0][f] > 0 || self.status[1][f] > 0;
        let mut out = Vec::new();
        let mut f = 0;
        while f < n {
            if flagged(f) {
                let start = f;
                while f + 1 < n && flagged(f + 1) {
                    f += 1;
                }
                out.push((self.time_s[start] - half, self.time_s[f] + half));
            }
            f += 1;
        }
        out
    }
}

/// One line of a chart.
struct Line {
    label: String,
    color: RGBColor,
    dashed: bool,
    y: Vec<f64>,
}

fn side_line(label: String, side: Side, y: Vec<f64>) -> Line {
    Line { label, color: side_color(side), dashed: side == Side::Right, y }
}

/// The colour of a side.
pub fn side_color(side: Side) -> RGBColor {
    match side {
        Side::Left => LEFT_COLOR,
        Side::Right => RIGHT_COLOR,
    }
}

pub(crate) fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Model(format!("plot: {e:?}"))
}

/// Finite range of some series, padded by 5 % (a flat or empty series gets a unit range).
pub(crate) fn y_range<'a>(series: impl Iterator<Item = &'a [f64]>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for v in s.iter().filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * hi.abs().max(1.0) };
    (lo - pad, hi + pad)
}

// Font sizes are plotters' (the SVG gets size / 1.24 px): 15 -> 12 px labels, 19 -> 15 px titles.

/// Draw one time chart into `area`: flagged frames shaded, the lines (broken at NaN), axis
/// labels, a legend.
fn time_chart(area: &DrawingArea<SVGBackend<'_>, Shift>, s: &RunSeries, title: &str, y_label: &str, lines: &[Line]) -> Result<()> {
    let t = &s.time_s;
    let (t0, t1) = match (t.first(), t.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (*a, *a + 1.0),
        _ => (0.0, 1.0),
    };
    let (y0, y1) = y_range(lines.iter().map(|l| l.y.as_slice()));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 19))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(58)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .x_labels(12)
        .y_labels(6)
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .bold_line_style(GRID_COLOR)
        .light_line_style(TRANSPARENT)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(plot_error)?;
    let bands = s.flagged_intervals();
    if !bands.is_empty() {
        chart
            .draw_series(bands.iter().map(|(a, b)| Rectangle::new([(a.max(t0), y0), (b.min(t1), y1)], FLAG_COLOR.mix(0.6).filled())))
            .map_err(plot_error)?
            .label("flagged frames")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], FLAG_COLOR.filled()));
    }
    for l in lines {
        let style = ShapeStyle { color: l.color.to_rgba(), filled: false, stroke_width: 2 };
        let mut first = true;
        for run in finite_runs(t, &l.y) {
            let anno = if l.dashed {
                chart.draw_series(DashedLineSeries::new(run, 7, 4, style)).map_err(plot_error)?
            } else {
                chart.draw_series(LineSeries::new(run, style)).map_err(plot_error)?
            };
            if first {
                let (c, dashed) = (l.color, l.dashed);
                anno.label(l.label.clone()).legend(move |(x, y)| {
                    let style = ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: 2 };
                    let line = vec![(x, y), (x + 20, y)];
                    let dash = if dashed { 7 } else { 20 };
                    plotters::element::DashedPathElement::new(line, dash, 4, style)
                });
                first = false;
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(0x99, 0x99, 0x99))
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// A y tick label with as many decimals as about six ticks over `span` need, and no "-0".
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 6.0).abs().max(1e-12);
    let decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') { s.trim_start_matches('-').to_string() } else { s }
}

/// Stretches of consecutive finite samples, as (t, y) points.
pub(crate) fn finite_runs(t: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (a, b) in t.iter().zip(y) {
        if b.is_finite() {
            cur.push((*a, *b));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(crate) fn svg(width: u32, height: u32, draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    Ok(out)
}

/// The distal segment a joint's contact force is expressed in, for titles.
fn distal_name(joint: JointKind) -> &'static str {
    match joint {
        JointKind::Hip => "femur",
        JointKind::Knee => "tibia",
        JointKind::Ankle => "foot",
    }
}

/// A joint's contact force against time, both legs: one panel per component (DP, AP, ML and
/// the magnitude), `width` × `height` pixels in all.
pub fn jcf_svg(s: &RunSeries, joint: JointKind, width: u32, height: u32) -> Result<String> {
    s.validate()?;
    let j = joint.name();
    let panels = [
        (format!("{j} contact force: distal-proximal (DP), in the {} frame", distal_name(joint)), "DP (×BW), compression −"),
        (format!("{j}: anterior-posterior (AP)"), "AP (×BW), anterior +"),
        (format!("{j}: medial-lateral (ML)"), "ML (×BW), medial +"),
        (format!("{j}: magnitude"), "|F| (×BW)"),
    ];
    svg(width, height, |root| {
        for (k, (area, (title, y))) in root.split_evenly((4, 1)).iter().zip(&panels).enumerate() {
            let lines: Vec<Line> = Side::BOTH.iter().map(|&side| side_line(format!("{side}"), side, s.jcf_series(side, joint, k).to_vec())).collect();
            time_chart(area, s, title, y, &lines)?;
        }
        Ok(())
    })
}

/// Knee flexion against time, both legs.
pub fn knee_flexion_svg(s: &RunSeries, width: u32, height: u32) -> Result<String> {
    s.validate()?;
    svg(width, height, |root| {
        let lines: Vec<Line> = Side::BOTH.iter().map(|&side| side_line(format!("{side}"), side, s.knee_flexion_deg[side.index()].clone())).collect();
        time_chart(root, s, "knee flexion", "knee flexion (deg)", &lines)
    })
}

/// Forces of the chosen muscles (indices into [`RunSeries::muscles`]) against time: a colour
/// per muscle, left solid, right dashed.
pub fn muscles_svg(s: &RunSeries, muscles: &[usize], width: u32, height: u32) -> Result<String> {
    s.validate()?;
    if let Some(m) = muscles.iter().find(|m| **m >= s.muscles.len()) {
        return Err(Error::Model(format!("plot: muscle {m} does not exist (there are {})", s.muscles.len())));
    }
    // One colour per muscle name, the same on both sides.
    let mut names: Vec<&str> = Vec::new();
    let lines: Vec<Line> = muscles
        .iter()
        .map(|&m| {
            let ml = &s.muscles[m];
            let k = names.iter().position(|n| *n == ml.name).unwrap_or_else(|| {
                names.push(&ml.name);
                names.len() - 1
            });
            Line { label: format!("{} {}", ml.side, ml.name), color: MUSCLE_COLORS[k % MUSCLE_COLORS.len()], dashed: ml.side == Side::Right, y: s.muscle_series(m) }
        })
        .collect();
    svg(width, height, |root| time_chart(root, s, "muscle forces", "force (N)", &lines))
}

/// Frame status against time: one row per leg, each frame coloured by its status.
pub fn status_svg(s: &RunSeries, width: u32, height: u32) -> Result<String> {
    s.validate()?;
    let t = &s.time_s;
    let n = t.len();
    let (t0, t1) = match (t.first(), t.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (*a, *a + 1.0),
        _ => (0.0, 1.0),
    };
    let half = if n > 1 { 0.5 * (t1 - t0) / (n - 1) as f64 } else { 0.005 };
    svg(width, height, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("frame status", ("sans-serif", 19))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(58)
            .build_cartesian_2d(t0 - half..t1 + half, 0.0..2.8)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_labels(2)
            .y_label_formatter(&|_| String::new())
            .disable_y_mesh()
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(plot_error)?;
        let span = t1 - t0 + 2.0 * half;
        let text = |label: String, x: f64, y: f64| Text::new(label, (x, y), ("sans-serif", 15).into_font());
        for side in Side::BOTH {
            let row = 1.0 - side.index() as f64; // left on top
            let st = &s.status[side.index()];
            chart.draw_series(std::iter::once(text(format!("{side}"), t0, row + 0.98))).map_err(plot_error)?;
            // One rectangle per run of equal status.
            let mut f = 0;
            while f < n {
                let start = f;
                while f + 1 < n && st[f + 1] == st[start] {
                    f += 1;
                }
                let c = STATUS_COLORS[usize::from(st[start]).min(STATUS_COLORS.len() - 1)];
                chart
                    .draw_series(std::iter::once(Rectangle::new([(t[start] - half, row + 0.15), (t[f] + half, row + 0.65)], c.filled())))
                    .map_err(plot_error)?;
                f += 1;
            }
        }
        // The legend in a strip above the rows (a boxed legend would hide frames).
        for (k, name) in STATUS_NAMES.iter().enumerate() {
            let x = t0 - half + span * (0.01 + 0.19 * k as f64);
            let c = STATUS_COLORS[k];
            chart.draw_series(std::iter::once(Rectangle::new([(x, 2.25), (x + span * 0.025, 2.6)], c.filled()))).map_err(plot_error)?;
            chart.draw_series(std::iter::once(text(name.to_string(), x + span * 0.035, 2.62))).map_err(plot_error)?;
        }
        Ok(())
    })
}

/// The grid lines of every chart (light grey).
pub(crate) const GRID_COLOR: RGBColor = RGBColor(0xE4, 0xE4, 0xE4);

/// The baseline's colour in what-if plots (grey: the what-if takes the leg's colour).
pub const BASELINE_COLOR: RGBColor = RGBColor(0x80, 0x80, 0x80);

/// A what-if beside its baseline: the knee contact force components (DP, AP, ML, magnitude)
/// against time for the legs in `sides`, the baseline grey and the what-if in the leg's colour
/// (right dashed, as everywhere); flagged frames are those of the what-if run.
pub fn whatif_svg(baseline: &RunSeries, modified: &RunSeries, sides: &[Side], width: u32, height: u32) -> Result<String> {
    baseline.validate()?;
    modified.validate()?;
    if baseline.time_s != modified.time_s {
        return Err(Error::Model("plot: the baseline and the what-if runs have different frames".into()));
    }
    let panels = [
        ("knee contact force: distal-proximal (DP), in the tibia frame", "DP (×BW), compression −"),
        ("knee: anterior-posterior (AP)", "AP (×BW), anterior +"),
        ("knee: medial-lateral (ML)", "ML (×BW), medial +"),
        ("knee: magnitude", "|F| (×BW)"),
    ];
    svg(width, height, |root| {
        for (k, (area, (title, y))) in root.split_evenly((4, 1)).iter().zip(&panels).enumerate() {
            let mut lines = Vec::new();
            for &side in sides {
                let dashed = side == Side::Right;
                lines.push(Line { label: format!("{side} baseline"), color: BASELINE_COLOR, dashed, y: baseline.jcf_series(side, JointKind::Knee, k).to_vec() });
                lines.push(Line { label: format!("{side} what-if"), color: side_color(side), dashed, y: modified.jcf_series(side, JointKind::Knee, k).to_vec() });
            }
            time_chart(area, modified, title, y, &lines)?;
        }
        Ok(())
    })
}
