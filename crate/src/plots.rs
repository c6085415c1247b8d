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
//! skipped, unsolved) and frames an input flag leaves out of the peaks are shaded grey on every
//! time axis. The summary's peaks ([`crate::analysis::peaks::peak_frame`], the same function) are marked
//! where they are: a filled circle (left) or triangle (right) with the value as the table
//! prints it.
//!
//! Layout: every legend sits in a strip beside the plotting area, reserved before the charts
//! are laid out, so it hides no data; fonts scale with the drawing's width ([`Scale`]) so that a
//! 1000 px wide plot printed about 700 px (CSS) wide has tick labels of 8 pt.

use crate::analysis::peaks::{self, COMPONENT_RULES, PeakRule};
use crate::anatomy::{JointKind, Side};
use crate::error::{Error, Result};
use crate::pipeline::Results;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

/// Left side: Okabe-Ito blue.
pub const LEFT_COLOR: RGBColor = RGBColor(0x00, 0x72, 0xB2);
/// Right side: Okabe-Ito vermillion.
pub const RIGHT_COLOR: RGBColor = RGBColor(0xD5, 0x5E, 0x00);
/// Colours for several muscles: Okabe-Ito's, each with at least 3:1 contrast on white (WCAG
/// 2.2 non-text contrast): yellow left out, orange darkened to ochre (#AD7A00, 3.8:1), sky blue
/// (2.3:1) replaced by a purple (#7A5195, 6.1:1).
pub const MUSCLE_COLORS: [RGBColor; 7] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    OCHRE,
    RGBColor(0x7A, 0x51, 0x95),
    RGBColor(0x00, 0x00, 0x00),
];
/// Okabe-Ito orange (#E69F00, 2.3:1 on white) darkened to 3.8:1.
const OCHRE: RGBColor = RGBColor(0xAD, 0x7A, 0x00);
/// Shading of flagged frames.
const FLAG_COLOR: RGBColor = RGBColor(0xD0, 0xD0, 0xD0);
/// Frame status colours, indexed by [`crate::pipeline::LegStatus::severity`]: exact, relaxed
/// bounds, reserve, skipped, unsolved (Okabe-Ito, orange darkened to ochre; unsolved
/// vermillion, the alarm). Each has at least 3:1 contrast on white.
pub const STATUS_COLORS: [RGBColor; 5] =
    [RGBColor(0x00, 0x9E, 0x73), OCHRE, RGBColor(0xCC, 0x79, 0xA7), RGBColor(0x00, 0x00, 0x00), RGBColor(0xD5, 0x5E, 0x00)];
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
    /// Patellofemoral contact force magnitude per side, ×BW
    /// ([`crate::pipeline::LegFrame::patellofemoral_bw`]); NaN where not solved.
    pub patellofemoral_bw: [Vec<f64>; 2],
    /// Frame status per side: [`crate::pipeline::LegStatus::severity`] (0 exact, 1 relaxed
    /// bounds, 2 reserve, 3 skipped, 4 unsolved).
    pub status: [Vec<u8>; 2],
    /// The muscles, left then right.
    pub muscles: Vec<MuscleLabel>,
    /// Muscle forces, N, frame-major as in [`Results::forces_n`].
    pub forces_n: Vec<f64>,
    /// Per frame, 1 where an input flag leaves the frame out of the peaks
    /// ([`Results::input_outliers`]), else 0.
    pub input_outliers: Vec<u8>,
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
            s.patellofemoral_bw[i] = r.frames.iter().map(|p| p[i].patellofemoral_bw).collect();
            s.status[i] = r.frames.iter().map(|p| p[i].status.severity()).collect();
        }
        s.muscles = r
            .muscles
            .iter()
            .map(|m| MuscleLabel { side: m.side, name: m.name.clone(), short: m.short.clone(), group: m.group.clone() })
            .collect();
        s.forces_n = r.forces_n.clone();
        s.input_outliers = r.input_outliers().into_iter().map(u8::from).collect();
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
            && self.patellofemoral_bw.iter().all(|v| v.len() == n)
            && self.status.iter().all(|v| v.len() == n)
            && self.forces_n.len() == n * self.muscles.len()
            && self.input_outliers.len() == n;
        if ok { Ok(()) } else { Err(Error::Plot("plot series: array lengths do not match the number of frames".into())) }
    }

    /// The frame of the summary's peak of `values` (one per frame of `side`) under `rule`:
    /// [`peaks::peak_frame`] over the frames [`peaks::in_peaks`] counts, as the summary takes it.
    pub fn peak_frame(&self, side: Side, values: &[f64], rule: PeakRule) -> Option<usize> {
        let status = &self.status[side.index()];
        peaks::peak_frame(values, |f| peaks::in_peaks(status[f], self.input_outliers[f] != 0), rule)
    }

    /// Runs of consecutive flagged frames (any side not `exact`, or an input outlier), as time
    /// intervals (s), each widened by half a frame on both sides.
    pub fn flagged_intervals(&self) -> Vec<(f64, f64)> {
        let n = self.frames();
        let half = if n > 1 { 0.5 * (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64 } else { 0.005 };
        let flagged = |f: usize| self.status[0][f] > 0 || self.status[1][f] > 0 || self.input_outliers[f] != 0;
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

/// How big text and margins are for a drawing: sizes are given for a 1000 px wide drawing and
/// scale with its width (between 0.75 and 3 times), so that printed at any width the text keeps
/// its size relative to the plot. At 1000 px printed 700 CSS px wide (0.525 pt per px), tick
/// labels of [`TICK_PX`] print at 8.4 pt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale(pub f64);

/// Tick labels and axis descriptions, SVG px at scale 1.
pub const TICK_PX: f64 = 16.0;
/// Panel titles, SVG px at scale 1.
pub(crate) const TITLE_PX: f64 = 18.0;
/// Legend entries and peak labels, SVG px at scale 1.
const LEGEND_PX: f64 = 15.0;
/// Average width of a sans-serif character, in font sizes (for laying out the legend).
const CHAR_WIDTH: f64 = 0.6;

impl Scale {
    /// The scale of a drawing `width` px wide.
    pub fn of(width: u32) -> Scale {
        Scale((f64::from(width) / 1000.0).clamp(0.75, 3.0))
    }
    /// A length of `v` px at scale 1, in this drawing's px.
    pub fn px(self, v: f64) -> i32 {
        (v * self.0).round() as i32
    }
    /// A sans-serif font whose SVG size is `svg_px` px at scale 1 (plotters writes a font of
    /// size s as `font-size` s / 1.24).
    pub fn font(self, svg_px: f64) -> FontDesc<'static> {
        FontDesc::new(FontFamily::SansSerif, svg_px * self.0 * 1.24, FontStyle::Normal)
    }
    /// Estimated width of `text` in a font of `svg_px` px at scale 1.
    fn text_width(self, text: &str, svg_px: f64) -> i32 {
        (text.chars().count() as f64 * CHAR_WIDTH * svg_px * self.0).ceil() as i32
    }
}

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// What the key of a legend entry shows.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Key {
    /// A line, solid or dashed.
    Line { color: RGBColor, dashed: bool },
    /// A filled box of that opacity (flagged frames, a status, a ±SD band).
    Fill { color: RGBColor, opacity: f64 },
    /// A line over a filled box (a mean with its ±SD band).
    LineOverFill { color: RGBColor, dashed: bool, opacity: f64 },
    /// A side's peak marker ([`peak_marker`]).
    Marker(Side),
    /// No key: a line of explanation.
    Note,
}

/// One legend entry.
pub(crate) struct Entry {
    pub label: String,
    pub key: Key,
}

impl Entry {
    pub fn new(label: impl Into<String>, key: Key) -> Entry {
        Entry { label: label.into(), key }
    }
}

/// The border of every legend box.
pub const LEGEND_BORDER: RGBColor = RGBColor(0x99, 0x99, 0x99);

/// Split `area` into the plotting part (returned) and a legend strip on its right, sized for
/// `entries` (in as many columns as the height needs), and draw the legend there: no legend
/// ever covers data. Without entries the whole area is the plotting part. The one legend of
/// every plot and figure.
pub(crate) fn with_legend<'a>(area: &Area<'a>, entries: &[Entry], sc: Scale) -> Result<Area<'a>> {
    legend_strip(area, entries, sc, false)
}

/// [`with_legend`] with the strip below the area, the entries in rows (for figures whose
/// panels are in columns, where a strip on the right would narrow every one of them).
pub(crate) fn with_legend_below<'a>(area: &Area<'a>, entries: &[Entry], sc: Scale) -> Result<Area<'a>> {
    legend_strip(area, entries, sc, true)
}

fn legend_strip<'a>(area: &Area<'a>, entries: &[Entry], sc: Scale, below: bool) -> Result<Area<'a>> {
    if entries.is_empty() {
        return Ok(area.clone());
    }
    let (w, h) = area.dim_in_pixel();
    let (pad, row, key_w, gap) = (sc.px(8.0), sc.px(LEGEND_PX * 1.45), sc.px(24.0), sc.px(6.0));
    let (plot, legend, rows, columns, col_w, (x0, y0)) = if below {
        let (_, _, col_w) = legend_layout(entries, h, sc);
        let columns = (((w as i32 - 3 * pad) / col_w).max(1) as usize).min(entries.len());
        let rows = entries.len().div_ceil(columns);
        let strip = rows as i32 * row + 3 * pad;
        let (plot, legend) = area.split_vertically(h as i32 - strip);
        (plot, legend, rows, columns, col_w, (pad, pad))
    } else {
        let top = sc.px(TITLE_PX * 1.2); // level with the first panel's plotting area
        let (strip, rows, col_w) = legend_layout(entries, h, sc);
        let strip = strip.min(w as i32 / 2);
        let (plot, legend) = area.split_horizontally(w as i32 - strip);
        (plot, legend, rows, entries.len().div_ceil(rows), col_w, (pad, top))
    };
    let (x1, y1) = (x0 + columns as i32 * col_w + pad, y0 + rows as i32 * row + pad);
    legend.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.filled())).map_err(plot_error)?;
    legend.draw(&Rectangle::new([(x0, y0), (x1, y1)], LEGEND_BORDER.stroke_width(1))).map_err(plot_error)?;
    let style = TextStyle::from(sc.font(LEGEND_PX)).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, e) in entries.iter().enumerate() {
        // Down the columns on the right, along the rows below.
        let (c, r) = if below { ((k % columns) as i32, (k / columns) as i32) } else { ((k / rows) as i32, (k % rows) as i32) };
        let (x, y) = (x0 + pad + c * col_w, y0 + pad / 2 + r * row + row / 2);
        let key_h = sc.px(6.0);
        let line = |color: RGBColor, dashed: bool| {
            let dash = if dashed { sc.px(7.0) } else { key_w };
            plotters::element::DashedPathElement::new(
                vec![(x, y), (x + key_w, y)],
                dash.max(1) as u32,
                sc.px(4.0).max(1) as u32,
                line_style(color, sc),
            )
        };
        let fill = |color: RGBColor, opacity: f64| Rectangle::new([(x, y - key_h), (x + key_w, y + key_h)], color.mix(opacity).filled());
        match e.key {
            Key::Line { color, dashed } => legend.draw(&line(color, dashed)),
            Key::Fill { color, opacity } => legend.draw(&fill(color, opacity)),
            Key::LineOverFill { color, dashed, opacity } => {
                legend.draw(&fill(color, opacity)).and_then(|_| legend.draw(&line(color, dashed)))
            }
            Key::Marker(side) => {
                draw_marker(side, (x + key_w / 2, y), sc, |shapes| {
                    for shape in shapes {
                        match shape {
                            DynMarker::Circle(e) => legend.draw(&e),
                            DynMarker::Triangle(e) => legend.draw(&e),
                        }
                        .map_err(plot_error)?;
                    }
                    Ok(())
                })?;
                Ok(())
            }
            Key::Note => Ok(()),
        }
        .map_err(plot_error)?;
        let tx = if matches!(e.key, Key::Note) { x } else { x + key_w + gap };
        legend.draw(&Text::new(e.label.clone(), (tx, y), style.clone())).map_err(plot_error)?;
    }
    Ok(plot)
}

/// A data line's style: 2 px at scale 1.
pub(crate) fn line_style(c: RGBColor, sc: Scale) -> ShapeStyle {
    ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: sc.px(2.0).max(1) as u32 }
}

/// A side's peak marker: a filled circle (left) or triangle (right), outlined in black so that
/// the two shapes differ in grey print; radius 6 px at scale 1.
fn marker_size(side: Side, sc: Scale) -> i32 {
    sc.px(6.0) + i32::from(side == Side::Right)
}

/// The width (px) of the legend strip [`with_legend`] reserves for `entries` in an area `height`
/// px high.
pub(crate) fn legend_width(entries: &[Entry], height: u32, sc: Scale) -> i32 {
    legend_layout(entries, height, sc).0
}

/// A legend's strip width, rows and column width (px).
fn legend_layout(entries: &[Entry], height: u32, sc: Scale) -> (i32, usize, i32) {
    let (pad, row, key_w, gap) = (sc.px(8.0), sc.px(LEGEND_PX * 1.45), sc.px(24.0), sc.px(6.0));
    let rows_fit = (((height as i32 - sc.px(TITLE_PX * 1.2) - 3 * pad) / row).max(1)) as usize;
    let columns = entries.len().div_ceil(rows_fit).max(1);
    let rows = entries.len().div_ceil(columns);
    let label_w = entries.iter().map(|e| sc.text_width(&e.label, LEGEND_PX)).max().unwrap_or(0);
    let col_w = key_w + gap + label_w + pad;
    (columns as i32 * col_w + 3 * pad, rows, col_w)
}

/// Draw a side's peak marker at `at` (the coordinates of `draw`'s target) with `draw`.
fn draw_marker<C: Copy>(side: Side, at: C, sc: Scale, mut draw: impl FnMut(Vec<DynMarker<C>>) -> Result<()>) -> Result<()> {
    let (c, r) = (side_color(side), marker_size(side, sc));
    let shapes = match side {
        Side::Left => {
            vec![DynMarker::Circle(Circle::new(at, r + 1, BLACK.filled())), DynMarker::Circle(Circle::new(at, r - 1, c.filled()))]
        }
        Side::Right => vec![
            DynMarker::Triangle(TriangleMarker::new(at, r + 2, BLACK.filled())),
            DynMarker::Triangle(TriangleMarker::new(at, r, c.filled())),
        ],
    };
    draw(shapes)
}

/// A peak marker's shapes (plotters draws one element type per call).
enum DynMarker<C> {
    Circle(Circle<C, i32>),
    Triangle(TriangleMarker<C, i32>),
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

/// A peak to mark: a side's value at a frame, labelled with `decimals` decimals.
struct Mark {
    side: Side,
    frame: usize,
    value: f64,
    decimals: usize,
}

/// The summary's peaks of one series per side (`series(side)`), under `rule`.
fn marks(s: &RunSeries, series: impl Fn(Side) -> Vec<f64>, rule: PeakRule, decimals: usize) -> Vec<Mark> {
    Side::BOTH
        .iter()
        .filter_map(|&side| {
            let y = series(side);
            s.peak_frame(side, &y, rule).map(|frame| Mark { side, frame, value: y[frame], decimals })
        })
        .collect()
}

/// The label of a peak marker, with the decimals the summary table prints.
pub fn peak_label(value: f64, decimals: usize) -> String {
    format!("peak {}", crate::io::fixed(value, decimals))
}

/// The colour of a side.
pub fn side_color(side: Side) -> RGBColor {
    match side {
        Side::Left => LEFT_COLOR,
        Side::Right => RIGHT_COLOR,
    }
}

pub(crate) fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Plot(format!("plot: {e:?}"))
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

/// The time axis of a series: first to last frame (a unit span when there is one frame or none).
fn time_span(t: &[f64]) -> (f64, f64) {
    match (t.first(), t.last()) {
        (Some(a), Some(b)) if b > a => (*a, *b),
        (Some(a), _) => (*a, *a + 1.0),
        _ => (0.0, 1.0),
    }
}

/// The legend of a time chart: its lines, the shading when frames are flagged, the peak
/// markers when there are any.
fn time_legend(s: &RunSeries, lines: &[Line], peaks: bool) -> Vec<Entry> {
    let mut out: Vec<Entry> = lines.iter().map(|l| Entry::new(l.label.clone(), Key::Line { color: l.color, dashed: l.dashed })).collect();
    if !s.flagged_intervals().is_empty() {
        out.push(Entry::new("flagged frames", Key::Fill { color: FLAG_COLOR, opacity: 0.6 }));
    }
    if peaks {
        for side in Side::BOTH {
            out.push(Entry::new(format!("table peak, {side}"), Key::Marker(side)));
        }
        out.push(Entry::new("(frames the muscles", Key::Note));
        out.push(Entry::new(" balanced alone)", Key::Note));
    }
    out
}

/// Draw one time chart into `area`: flagged frames shaded, the lines (broken at NaN), axis
/// labels, the peak markers. The legend is the caller's ([`with_legend`]).
fn time_chart(area: &Area<'_>, s: &RunSeries, title: &str, y_label: &str, lines: &[Line], marks: &[Mark], sc: Scale) -> Result<()> {
    let t = &s.time_s;
    let (t0, t1) = time_span(t);
    let (y0, y1) = y_range(lines.iter().map(|l| l.y.as_slice()));
    let (w, h) = area.dim_in_pixel();
    let (margin, x_area, y_area) = (sc.px(8.0), sc.px(TICK_PX * 3.0), sc.px(TICK_PX * 4.6));
    // About one tick label per 2 label heights and per 6 label widths, so that none overlap.
    let plot_h = h as i32 - 2 * margin - sc.px(TITLE_PX * 1.5) - x_area;
    let plot_w = w as i32 - 2 * margin - y_area;
    let y_ticks = (f64::from(plot_h) / (2.0 * TICK_PX * sc.0)).clamp(3.0, 6.0) as usize;
    let x_ticks = (f64::from(plot_w) / (6.0 * TICK_PX * sc.0)).clamp(3.0, 12.0) as usize;
    let mut chart = ChartBuilder::on(area)
        .caption(title, sc.font(TITLE_PX))
        .margin(margin)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .x_labels(x_ticks)
        .y_labels(y_ticks)
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .bold_line_style(GRID_COLOR)
        .light_line_style(TRANSPARENT)
        .label_style(sc.font(TICK_PX))
        .axis_desc_style(sc.font(TICK_PX))
        .draw()
        .map_err(plot_error)?;
    let bands = s.flagged_intervals();
    chart
        .draw_series(bands.iter().map(|(a, b)| Rectangle::new([(a.max(t0), y0), (b.min(t1), y1)], FLAG_COLOR.mix(0.6).filled())))
        .map_err(plot_error)?;
    for l in lines {
        let style = line_style(l.color, sc);
        for run in finite_runs(t, &l.y) {
            if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(run, sc.px(7.0).max(1) as u32, sc.px(4.0).max(1) as u32, style))
                    .map_err(plot_error)?;
            } else {
                chart.draw_series(LineSeries::new(run, style)).map_err(plot_error)?;
            }
        }
    }
    let label_style = |m: &Mark| {
        // Towards the inside of the chart: below a peak in the upper half, above one in the
        // lower half; the left side's label to the left, the right's to the right, unless that
        // leaves the chart.
        let (tf, vf) = ((t[m.frame] - t0) / (t1 - t0), (m.value - y0) / (y1 - y0));
        let left_of = match m.side {
            Side::Left => tf > 0.2,
            Side::Right => tf > 0.8,
        };
        let below = vf > 0.5;
        let d = sc.px(8.0);
        let offset = (if left_of { -d } else { d }, if below { d } else { -d });
        let pos = Pos::new(if left_of { HPos::Right } else { HPos::Left }, if below { VPos::Top } else { VPos::Bottom });
        (offset, TextStyle { font: sc.font(LEGEND_PX), color: side_color(m.side).to_backend_color(), pos })
    };
    for m in marks {
        let (offset, style) = label_style(m);
        let at = (t[m.frame], m.value);
        draw_marker(m.side, at, sc, |shapes| {
            for shape in shapes {
                match shape {
                    DynMarker::Circle(e) => chart.draw_series(std::iter::once(e)),
                    DynMarker::Triangle(e) => chart.draw_series(std::iter::once(e)),
                }
                .map_err(plot_error)?;
            }
            Ok(())
        })?;
        let label = EmptyElement::at(at) + Text::new(peak_label(m.value, m.decimals), offset, style);
        chart.draw_series(std::iter::once(label)).map_err(plot_error)?;
    }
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

pub(crate) fn svg(width: u32, height: u32, draw: impl FnOnce(&Area<'_>) -> Result<()>) -> Result<String> {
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

/// The titles and y axis labels of a joint's four contact force panels (DP, AP, ML, magnitude);
/// the sign conventions are in the titles (a y label longer than a short panel is cut off).
/// `wide`: the panel spans the drawing's width (room for the distal frame's words).
fn jcf_panels(joint: JointKind, wide: bool) -> [(String, &'static str); 4] {
    let j = joint.name();
    let dp = if wide {
        format!("{j} contact force DP (×BW), compression −, in the {} frame", distal_name(joint))
    } else {
        format!("{j} DP (×BW), compression −, {} frame", distal_name(joint))
    };
    [
        (dp, "DP (×BW)"),
        (format!("{j} AP (×BW), anterior +"), "AP (×BW)"),
        (format!("{j} ML (×BW), medial +"), "ML (×BW)"),
        (format!("{j} contact force |F| (×BW)"), "|F| (×BW)"),
    ]
}

/// The panels' grid for `columns` a row of four panels (1: stacked, 2: 2 × 2, 4: a row).
fn grid(columns: u32) -> Result<(usize, usize)> {
    match columns {
        1 | 2 | 4 => Ok((4 / columns as usize, columns as usize)),
        _ => Err(Error::Plot(format!("plot: {columns} columns: the four panels go in 1, 2 or 4 columns"))),
    }
}

/// A joint's contact force against time, both legs: one panel per component (DP, AP, ML and
/// the magnitude) in `columns` columns (1: stacked, 2: a 2 × 2 grid for the printed report, 4:
/// a row), `width` × `height` pixels in all, one legend on the right. Each panel marks each
/// side's summary peak of that component ([`COMPONENT_RULES`]: DP the most negative, AP and ML
/// the largest magnitude, the magnitude its largest) with the table's three decimals.
pub fn jcf_svg(s: &RunSeries, joint: JointKind, width: u32, height: u32, columns: u32) -> Result<String> {
    s.validate()?;
    let (rows, cols) = grid(columns)?;
    let sc = Scale::of(width);
    let panels = jcf_panels(joint, cols == 1);
    let side_lines = |k: usize| -> Vec<Line> {
        Side::BOTH.iter().map(|&side| side_line(format!("{side}"), side, s.jcf_series(side, joint, k).to_vec())).collect()
    };
    svg(width, height, |root| {
        let area = with_legend(root, &time_legend(s, &side_lines(0), true), sc)?;
        for (k, (area, (title, y))) in area.split_evenly((rows, cols)).iter().zip(&panels).enumerate() {
            let m = marks(s, |side| s.jcf_series(side, joint, k).to_vec(), COMPONENT_RULES[k], 3);
            time_chart(area, s, title, y, &side_lines(k), &m, sc)?;
        }
        Ok(())
    })
}

/// Knee flexion against time, both legs, each side's peak flexion marked (as the summary's
/// `knee_flexion_max_deg`, one decimal).
pub fn knee_flexion_svg(s: &RunSeries, width: u32, height: u32) -> Result<String> {
    per_side_svg(s, &s.knee_flexion_deg, 1, "knee flexion", "knee flexion (deg)", width, height)
}

/// One quantity per leg against time (`series`, left then right), both legs in one chart, each
/// side's largest value marked with `decimals` ([`PeakRule::Largest`], as the summary finds it).
fn per_side_svg(
    s: &RunSeries,
    series: &[Vec<f64>; 2],
    decimals: usize,
    title: &str,
    y_label: &str,
    width: u32,
    height: u32,
) -> Result<String> {
    s.validate()?;
    let sc = Scale::of(width);
    svg(width, height, |root| {
        let lines: Vec<Line> = Side::BOTH.iter().map(|&side| side_line(format!("{side}"), side, series[side.index()].clone())).collect();
        let m = marks(s, |side| series[side.index()].clone(), PeakRule::Largest, decimals);
        let area = with_legend(root, &time_legend(s, &lines, true), sc)?;
        time_chart(&area, s, title, y_label, &lines, &m, sc)
    })
}

/// The patellofemoral contact force's magnitude against time, both legs, each side's summary
/// peak (`patellofemoral_bw`, [`PeakRule::Largest`]) marked with the table's three decimals.
/// `mechanism` (`cylinder`, `tendon`: [`crate::settings::PatellaMechanism::name`]) goes in the
/// title: the two mechanisms' forces are not the same quantity's estimates.
pub fn patellofemoral_svg(s: &RunSeries, mechanism: &str, width: u32, height: u32) -> Result<String> {
    let title = format!("patellofemoral contact force |F| (×BW), patella: {mechanism}");
    per_side_svg(s, &s.patellofemoral_bw, 3, &title, "|F| (×BW)", width, height)
}

/// Forces of the chosen muscles (indices into [`RunSeries::muscles`]) against time: a colour
/// per muscle, left solid, right dashed.
pub fn muscles_svg(s: &RunSeries, muscles: &[usize], width: u32, height: u32) -> Result<String> {
    s.validate()?;
    if let Some(m) = muscles.iter().find(|m| **m >= s.muscles.len()) {
        return Err(Error::Plot(format!("plot: muscle {m} does not exist (there are {})", s.muscles.len())));
    }
    let sc = Scale::of(width);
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
            Line {
                label: format!("{} {}", ml.side, ml.name),
                color: MUSCLE_COLORS[k % MUSCLE_COLORS.len()],
                dashed: ml.side == Side::Right,
                y: s.muscle_series(m),
            }
        })
        .collect();
    // Short names (`left RF`) when the full ones would take more than a third of the width.
    let mut lines = lines;
    if legend_width(&time_legend(s, &lines, false), height, sc) > width as i32 / 3 {
        for (l, &m) in lines.iter_mut().zip(muscles) {
            l.label = format!("{} {}", s.muscles[m].side, s.muscles[m].short);
        }
    }
    svg(width, height, |root| {
        let area = with_legend(root, &time_legend(s, &lines, false), sc)?;
        time_chart(&area, s, "muscle forces", "force (N)", &lines, &[], sc)
    })
}

/// Frame status against time: one row per leg, each frame coloured by its status; the
/// statuses' legend on the right.
pub fn status_svg(s: &RunSeries, width: u32, height: u32) -> Result<String> {
    s.validate()?;
    let sc = Scale::of(width);
    let t = &s.time_s;
    let n = t.len();
    let (t0, t1) = time_span(t);
    let half = if n > 1 { 0.5 * (t1 - t0) / (n - 1) as f64 } else { 0.005 };
    svg(width, height, |root| {
        let entries: Vec<Entry> =
            STATUS_NAMES.iter().zip(STATUS_COLORS).map(|(name, c)| Entry::new(*name, Key::Fill { color: c, opacity: 1.0 })).collect();
        let area = with_legend(root, &entries, sc)?;
        let (w, _) = area.dim_in_pixel();
        let y_area = sc.px(TICK_PX * 4.6);
        let x_ticks = (f64::from(w as i32 - y_area) / (6.0 * TICK_PX * sc.0)).clamp(3.0, 12.0) as usize;
        let mut chart = ChartBuilder::on(&area)
            .caption("frame status", sc.font(TITLE_PX))
            .margin(sc.px(8.0))
            .x_label_area_size(sc.px(TICK_PX * 3.0))
            .y_label_area_size(y_area)
            .build_cartesian_2d(t0 - half..t1 + half, 0.0..2.0)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .x_labels(x_ticks)
            .y_labels(2)
            .y_label_formatter(&|_| String::new())
            .disable_y_mesh()
            .label_style(sc.font(TICK_PX))
            .axis_desc_style(sc.font(TICK_PX))
            .draw()
            .map_err(plot_error)?;
        for side in Side::BOTH {
            let row = 1.0 - side.index() as f64; // left on top
            let st = &s.status[side.index()];
            chart.draw_series(std::iter::once(Text::new(format!("{side}"), (t0, row + 0.95), sc.font(TICK_PX)))).map_err(plot_error)?;
            // One rectangle per run of equal status.
            let mut f = 0;
            while f < n {
                let start = f;
                while f + 1 < n && st[f + 1] == st[start] {
                    f += 1;
                }
                let c = STATUS_COLORS[usize::from(st[start]).min(STATUS_COLORS.len() - 1)];
                chart
                    .draw_series(std::iter::once(Rectangle::new([(t[start] - half, row + 0.1), (t[f] + half, row + 0.6)], c.filled())))
                    .map_err(plot_error)?;
                f += 1;
            }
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
        return Err(Error::Plot("plot: the baseline and the what-if runs have different frames".into()));
    }
    let sc = Scale::of(width);
    let panels = jcf_panels(JointKind::Knee, true);
    let lines = |k: usize| {
        let mut lines = Vec::new();
        for &side in sides {
            let dashed = side == Side::Right;
            lines.push(Line {
                label: format!("{side} baseline"),
                color: BASELINE_COLOR,
                dashed,
                y: baseline.jcf_series(side, JointKind::Knee, k).to_vec(),
            });
            lines.push(Line {
                label: format!("{side} what-if"),
                color: side_color(side),
                dashed,
                y: modified.jcf_series(side, JointKind::Knee, k).to_vec(),
            });
        }
        lines
    };
    svg(width, height, |root| {
        let area = with_legend(root, &time_legend(modified, &lines(0), false), sc)?;
        for (k, (area, (title, y))) in area.split_evenly((4, 1)).iter().zip(&panels).enumerate() {
            time_chart(area, modified, title, y, &lines(k), &[], sc)?;
        }
        Ok(())
    })
}
