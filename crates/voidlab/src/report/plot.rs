//! Headless plots with plotters, written as PNG and SVG.
//!
//! The DejaVu Sans font is embedded (`assets/DejaVuSans.ttf`, licence beside it) and
//! registered once, so plots render the same on any machine without system fonts.
//!
//! What a figure does for its reader:
//! - ticks from [`super::ticks`]: plain numbers at nice steps, decades with minor ticks on log
//!   axes (drawn by plotting `log10` of the data), a "× 10^e" factor in the axis title when
//!   the magnitudes leave 1e-2 … 1e4; angle axes (titles ending in "(°)") step by 15°, 30°,
//!   45° or 90°;
//! - every series decimated to the pixel width, keeping each pixel column's extremes
//!   ([`super::decimate::min_max_per_column`]);
//! - series that coincide to within a pixel share one legend entry ("σ22 = σ33"); series
//!   that overlap over most of their length are dashed;
//! - the legend in the corner of the plot that covers the fewest data points, or beside the
//!   plot when every corner is crowded; label areas sized to their text;
//! - an optional onset marked on every curve, and reference series drawn in black.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use super::ticks::{self, Ticks};
use super::{atomic_render, ReportError};

static FONT: Once = Once::new();
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid by construction; a failure here would only drop text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
    });
}

/// Figure size in pixels (PNG and SVG).
pub const SIZE: (u32, u32) = (900, 600);

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A polyline.
    Line,
    /// Circles at the points.
    Points,
    /// A polyline with circles.
    LinePoints,
}

/// The stroke of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dash {
    /// Solid.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Dotted,
}

/// One labelled data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (physical name and unit).
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub marker: Marker,
    /// The line's stroke.
    pub dash: Dash,
    /// A reference (closed form, published curve): drawn in black, on top, never merged.
    pub reference: bool,
}

impl Series {
    fn new(label: impl Into<String>, points: Vec<(f64, f64)>, marker: Marker) -> Self {
        Self {
            label: label.into(),
            points,
            marker,
            dash: Dash::Solid,
            reference: false,
        }
    }
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(label, points, Marker::Line)
    }
    /// A line series with point markers.
    pub fn line_points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(label, points, Marker::LinePoints)
    }
    /// A scatter series.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self::new(label, points, Marker::Points)
    }
    /// This series as a reference: black, dashed if a line.
    pub fn reference(mut self) -> Self {
        self.reference = true;
        if self.marker != Marker::Points {
            self.dash = Dash::Dashed;
        }
        self
    }
    /// This series with the stroke `dash`.
    pub fn with_dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }
}

/// A vertical event line (the onset of localization) marked on every curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Where, in the plot's x unit.
    pub x: f64,
    /// Legend label.
    pub label: String,
}

/// An x–y chart.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    /// Chart caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Data.
    pub series: Vec<Series>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// An event marked on every line (the onset), if any.
    pub event: Option<Event>,
    /// A line of text under the legend (what a special marker means).
    pub note: Option<String>,
}

/// The PNG and SVG paths of a plot stem (`DIR/name` → `DIR/name.png`, `DIR/name.svg`).
pub fn plot_paths(stem: &Path) -> (PathBuf, PathBuf) {
    (stem.with_extension("png"), stem.with_extension("svg"))
}

/// Largest magnitude drawn: beyond it a value is treated like a non-finite one (plotters'
/// tick placement loops on axis ranges near the top of the f64 range, and no physical
/// quantity in SI reaches it).
const DRAWABLE: f64 = 1e100;

fn drawable(v: f64) -> bool {
    v.is_finite() && v.abs() <= DRAWABLE
}

fn transform(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && drawable(v)).then(|| v.log10())
    } else {
        drawable(v).then_some(v)
    }
}

/// The data range padded by 5 % (a degenerate range is widened around its value).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    // An axis narrower than rounding can resolve (a constant series, or one that varies in
    // its 16th digit) is widened: tick placement cannot step through it otherwise.
    let floor = (1e-9 * lo.abs().max(hi.abs())).max(1e-30);
    let span = hi - lo;
    let pad = if span > floor {
        0.05 * span
    } else if lo.abs().max(hi.abs()) > 1e-30 {
        0.5 * lo.abs().max(hi.abs())
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

/// matplotlib's "tab10" colours, the palette readers know.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

const GRID: RGBColor = RGBColor(225, 225, 225);
const TEXT: RGBColor = RGBColor(30, 30, 30);

/// Ticks of an axis over `[lo, hi]` (axis coordinates), by its kind.
fn axis_ticks(lo: f64, hi: f64, log: bool, title: &str, target: usize) -> Ticks {
    if log {
        ticks::log(lo, hi)
    } else if title.ends_with("(°)") {
        ticks::degrees(lo, hi, target)
    } else {
        ticks::linear(lo, hi, target)
    }
}

/// A linear axis over `[lo, hi]` whose ticks are the given majors (plotters draws their
/// grid lines and labels; the minor ticks are drawn separately).
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let u = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (u * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

fn axis(lo: f64, hi: f64, t: &Ticks) -> Axis {
    Axis {
        lo,
        hi,
        major: t.major.clone(),
    }
}

fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &str, size: u32) -> u32 {
    area.estimate_text_size(s, &TextStyle::from(("sans-serif", size).into_font()))
        .map(|d| d.0)
        .unwrap_or(8 * s.chars().count() as u32)
}

/// One legend entry.
#[derive(Debug, Clone)]
struct Entry {
    label: String,
    color: RGBColor,
    dash: Dash,
    line: bool,
    dot: bool,
    /// Drawn as a filled square (a heat-map category).
    swatch: bool,
    /// Drawn as the event marker.
    event: bool,
    /// A hollow marker (a reference).
    hollow: bool,
}

const LEGEND_FONT: u32 = 14;
const LEGEND_ROW: i32 = 20;

fn legend_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry]) -> (i32, i32) {
    let w = entries
        .iter()
        .map(|e| text_width(area, &e.label, LEGEND_FONT))
        .max()
        .unwrap_or(0) as i32;
    (w + 50, LEGEND_ROW * entries.len() as i32 + 10)
}

fn dashed_segment<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    len: i32,
    dash: Dash,
    style: ShapeStyle,
) -> Result<(), String> {
    let (on, off) = match dash {
        Dash::Solid => (len, 0),
        Dash::Dashed => (7, 4),
        Dash::Dotted => (2, 3),
    };
    let mut a = 0;
    while a < len {
        let b = (a + on).min(len);
        area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], style))
            .map_err(|e| e.to_string())?;
        a = b + off.max(if on == len { len } else { 1 });
    }
    Ok(())
}

/// Draws the legend with its top-left corner at `origin` (pixels of `area`).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    origin: (i32, i32),
    entries: &[Entry],
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, h) = legend_size(area, entries);
    let (x0, y0) = origin;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(|e| e.to_string())?;
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        RGBColor(200, 200, 200).stroke_width(1),
    ))
    .map_err(|e| e.to_string())?;
    for (i, e) in entries.iter().enumerate() {
        let y = y0 + 5 + LEGEND_ROW / 2 + LEGEND_ROW * i as i32;
        let x = x0 + 8;
        let style = ShapeStyle::from(&e.color).stroke_width(2);
        if e.swatch {
            area.draw(&Rectangle::new(
                [(x + 4, y - 6), (x + 22, y + 6)],
                e.color.filled(),
            ))
            .map_err(|er| er.to_string())?;
        }
        if e.line {
            dashed_segment(area, (x, y), 26, e.dash, style)?;
        }
        if e.dot && e.hollow {
            area.draw(&Circle::new((x + 13, y), 4, e.color.stroke_width(1)))
                .map_err(|er| er.to_string())?;
        } else if e.dot {
            area.draw(&Circle::new((x + 13, y), 3, e.color.filled()))
                .map_err(|er| er.to_string())?;
        }
        if e.event {
            event_mark(area, (x + 13, y))?;
        }
        area.draw(&Text::new(
            e.label.clone(),
            (x + 34, y),
            ("sans-serif", LEGEND_FONT)
                .into_font()
                .color(&TEXT)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(|er| er.to_string())?;
    }
    Ok(())
}

/// Draws the event marker, a black-edged white diamond 12 px across, at `(x, y)` (pixels of
/// `area`).
fn event_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let r = 6;
    let pts = vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y)];
    area.draw(&Polygon::new(pts.clone(), WHITE.filled()))
        .map_err(|e| e.to_string())?;
    let mut closed = pts;
    closed.push((x, y - r));
    area.draw(&PathElement::new(closed, BLACK.stroke_width(2)))
        .map_err(|e| e.to_string())
}

/// Whether two transformed series coincide to within `tol` in y at every point.
fn coincide(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> bool {
    a.len() == b.len()
        && !a.is_empty()
        && a.iter()
            .zip(b)
            .all(|(p, q)| p.0 == q.0 && (p.1 - q.1).abs() <= tol)
}

/// Fraction of the points of `a` within `tol` of the point of `b` with the same index.
fn overlap(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> f64 {
    if a.len() != b.len() || a.is_empty() {
        return 0.0;
    }
    a.iter()
        .zip(b)
        .filter(|(p, q)| p.0 == q.0 && (p.1 - q.1).abs() <= tol)
        .count() as f64
        / a.len() as f64
}

/// y of the polyline `pts` at `x` (linear interpolation), if `x` lies within it.
fn y_at(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (a, b) = (x0.min(x1), x0.max(x1));
        if x < a || x > b {
            return None;
        }
        Some(if x1 == x0 {
            y1
        } else {
            y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        })
    })
}

/// Cells of the occupancy grid over the plot area (for the legend's placement).
const GRID_W: usize = 48;
const GRID_H: usize = 32;

/// Which cells of a `GRID_W × GRID_H` grid over `(x0, x1, y0, y1)` the lines and points
/// pass through (row-major from the bottom-left).
fn occupancy(drawn: &[Drawn], (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Vec<bool> {
    let mut g = vec![false; GRID_W * GRID_H];
    let cell = |p: (f64, f64)| {
        let u = (p.0 - x0) / (x1 - x0);
        let v = (p.1 - y0) / (y1 - y0);
        ((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v))
            .then(|| (v * GRID_H as f64) as usize * GRID_W + (u * GRID_W as f64) as usize)
    };
    for d in drawn {
        for p in &d.points {
            if let Some(k) = cell(*p) {
                g[k] = true;
            }
        }
        if d.marker == Marker::Points {
            continue;
        }
        for w in d.points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let du = ((b.0 - a.0) / (x1 - x0)).abs() * GRID_W as f64;
            let dv = ((b.1 - a.1) / (y1 - y0)).abs() * GRID_H as f64;
            let n = (2.0 * du.max(dv)).ceil().min(4096.0) as usize;
            for i in 1..n {
                let t = i as f64 / n as f64;
                if let Some(k) = cell((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))) {
                    g[k] = true;
                }
            }
        }
    }
    g
}

/// The caption's font size: 22 px, smaller until `title` fits `width` pixels.
fn fitted_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    width: u32,
) -> u32 {
    let mut size = 22;
    while size > 10 && text_width(area, title, size) + 24 > width {
        size -= 1;
    }
    size
}

/// A series prepared for drawing: transformed, merged, styled.
struct Drawn {
    label: String,
    points: Vec<(f64, f64)>,
    marker: Marker,
    dash: Dash,
    color: RGBColor,
    reference: bool,
}

/// Transforms, merges coinciding series and assigns colours and strokes.
fn prepare(plot: &LinePlot, y_span: f64) -> Vec<Drawn> {
    let mut out: Vec<Drawn> = Vec::new();
    let tol = 2e-3 * y_span;
    let mut colour = 0;
    for s in &plot.series {
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|&(x, y)| Some((transform(x, plot.log_x)?, transform(y, plot.log_y)?)))
            .collect();
        if !s.reference {
            if let Some(d) = out
                .iter_mut()
                .find(|d| !d.reference && d.marker == s.marker && coincide(&d.points, &points, tol))
            {
                d.label = format!("{} = {}", d.label, s.label);
                continue;
            }
        }
        let mut dash = s.dash;
        if !s.reference && dash == Dash::Solid {
            let hidden = out
                .iter()
                .filter(|d| !d.reference && overlap(&points, &d.points, tol) > 0.3)
                .count();
            dash = [Dash::Solid, Dash::Dashed, Dash::Dotted][hidden.min(2)];
        }
        let color = if s.reference {
            BLACK
        } else {
            colour += 1;
            PALETTE[(colour - 1) % PALETTE.len()]
        };
        out.push(Drawn {
            label: s.label.clone(),
            points,
            marker: s.marker,
            dash,
            color,
            reference: s.reference,
        });
    }
    // references on top
    out.sort_by_key(|d| d.reference);
    out
}

fn draw_line_plot<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    plot: &LinePlot,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let raw_y = || {
        plot.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter_map(|&(_, y)| transform(y, plot.log_y))
    };
    let (ry0, ry1) = padded_range(raw_y());
    let mut drawn = prepare(plot, ry1 - ry0);
    let (x0, x1) = padded_range(drawn.iter().flat_map(|d| d.points.iter()).map(|p| p.0));
    let (y0, y1) = padded_range(drawn.iter().flat_map(|d| d.points.iter()).map(|p| p.1));
    // No more points than the pixels can show: each pixel column keeps its extremes, so a
    // million-point series draws as fast as a thousand-point one and spikes stay visible.
    let width = root.dim_in_pixel().0 as usize;
    for d in &mut drawn {
        if d.points.len() > 4 * width {
            d.points = super::decimate::min_max_per_column(&d.points, width, (x0, x1));
        }
    }
    let xt = axis_ticks(x0, x1, plot.log_x, &plot.x_label, 8);
    let yt = axis_ticks(y0, y1, plot.log_y, &plot.y_label, 6);
    let event_x = plot
        .event
        .as_ref()
        .and_then(|e| transform(e.x, plot.log_x))
        .filter(|x| *x >= x0 && *x <= x1);
    // legend entries
    let mut entries: Vec<Entry> = drawn
        .iter()
        .filter(|d| !d.label.is_empty())
        .map(|d| Entry {
            label: d.label.clone(),
            color: d.color,
            dash: d.dash,
            line: d.marker != Marker::Points,
            dot: d.marker != Marker::Line,
            swatch: false,
            event: false,
            hollow: d.reference,
        })
        .collect();
    if let (Some(e), Some(_)) = (&plot.event, event_x) {
        entries.push(Entry {
            label: e.label.clone(),
            color: RGBColor(120, 120, 120),
            dash: Dash::Dotted,
            line: true,
            dot: false,
            swatch: false,
            event: true,
            hollow: false,
        });
    }
    let (lw, lh) = legend_size(&root, &entries);
    let label_w = yt
        .labels
        .iter()
        .map(|l| text_width(&root, l, 14))
        .max()
        .unwrap_or(20);
    let y_area = label_w + 45;
    // plot-area size before the legend is placed (margins 12, caption ~40, x labels 50)
    let (fw, fh) = root.dim_in_pixel();
    let (pw, ph) = (
        fw as f64 - y_area as f64 - 24.0,
        fh as f64 - 50.0 - 24.0 - 40.0,
    );
    // the corner covering the fewest data points (in pixels of the plot area)
    let (cw, ch) = ((lw as f64 + 10.0) / pw, (lh as f64 + 10.0) / ph);
    let corners = [(1.0, 1.0), (0.0, 1.0), (1.0, 0.0), (0.0, 0.0)];
    let grid = occupancy(&drawn, (x0, x1, y0, y1));
    let count = |(cx, cy): (f64, f64)| {
        (0..GRID_W * GRID_H)
            .filter(|&k| grid[k])
            .filter(|&k| {
                let u = ((k % GRID_W) as f64 + 0.5) / GRID_W as f64;
                let v = ((k / GRID_W) as f64 + 0.5) / GRID_H as f64;
                let inx = if cx > 0.5 { u >= 1.0 - cw } else { u <= cw };
                let iny = if cy > 0.5 { v >= 1.0 - ch } else { v <= ch };
                inx && iny
            })
            .count()
    };
    let (best, crowd) = corners
        .iter()
        .map(|&c| (c, count(c)))
        .min_by_key(|p| p.1)
        .unwrap_or(((1.0, 1.0), 0));
    let outside = !entries.is_empty() && (crowd > 2 || lw as f64 > 0.6 * pw);
    let (main, side) = if outside {
        root.split_horizontally(fw as i32 - lw - 16)
    } else {
        root.split_horizontally(fw as i32)
    };
    let caption = fitted_caption(&root, &plot.title, main.dim_in_pixel().0);
    let mut chart = ChartBuilder::on(&main)
        .caption(
            &plot.title,
            ("sans-serif", caption).into_font().color(&TEXT),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(y_area)
        .build_cartesian_2d(axis(x0, x1, &xt), axis(y0, y1, &yt))
        .map_err(|e| e.to_string())?;
    let (fx, fy) = (|v: &f64| xt.label_of(*v), |v: &f64| yt.label_of(*v));
    chart
        .configure_mesh()
        .x_desc(xt.axis_title(&plot.x_label))
        .y_desc(yt.axis_title(&plot.y_label))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .bold_line_style(GRID)
        .light_line_style(WHITE)
        .axis_style(TEXT)
        .label_style(("sans-serif", 14).into_font().color(&TEXT))
        .axis_desc_style(("sans-serif", 16).into_font().color(&TEXT))
        .draw()
        .map_err(|e| e.to_string())?;
    // minor ticks, inward, on both axes
    let tick = ShapeStyle::from(&TEXT).stroke_width(1);
    chart
        .draw_series(
            xt.minor.iter().filter(|x| **x > x0 && **x < x1).map(|&x| {
                EmptyElement::at((x, y0)) + PathElement::new(vec![(0, 0), (0, -4)], tick)
            }),
        )
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(
            yt.minor
                .iter()
                .filter(|y| **y > y0 && **y < y1)
                .map(|&y| EmptyElement::at((x0, y)) + PathElement::new(vec![(0, 0), (4, 0)], tick)),
        )
        .map_err(|e| e.to_string())?;
    for d in &drawn {
        let style = ShapeStyle::from(&d.color).stroke_width(2);
        if d.marker != Marker::Points {
            match d.dash {
                Dash::Solid => chart
                    .draw_series(LineSeries::new(d.points.iter().copied(), style))
                    .map(|_| ()),
                Dash::Dashed => chart
                    .draw_series(DashedLineSeries::new(d.points.iter().copied(), 8, 5, style))
                    .map(|_| ()),
                Dash::Dotted => chart
                    .draw_series(DashedLineSeries::new(d.points.iter().copied(), 2, 4, style))
                    .map(|_| ()),
            }
            .map_err(|e| e.to_string())?;
        }
        if d.marker != Marker::Line {
            let filled = !d.reference;
            chart
                .draw_series(d.points.iter().map(|&p| {
                    if filled {
                        Circle::new(p, 3, d.color.filled())
                    } else {
                        Circle::new(p, 4, d.color.stroke_width(1))
                    }
                }))
                .map_err(|e| e.to_string())?;
        }
    }
    if let Some(ex) = event_x {
        let grey = ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new([(ex, y0), (ex, y1)], 2, 4, grey))
            .map_err(|e| e.to_string())?;
        let marks: Vec<(f64, f64)> = drawn
            .iter()
            .filter(|d| d.marker != Marker::Points)
            .filter_map(|d| y_at(&d.points, ex).map(|y| (ex, y)))
            .filter(|p| p.1 >= y0 && p.1 <= y1)
            .collect();
        let area = chart.plotting_area();
        for p in marks {
            let px = area.map_coordinate(&p);
            event_mark(&root, px)?;
        }
    }
    // the legend: in the emptiest corner of the plot area, or beside it
    if outside {
        let top = 60;
        draw_legend(&side, (4, top), &entries)?;
        if let Some(n) = &plot.note {
            note(&side, (4, top + lh + 8), n)?;
        }
    } else if !entries.is_empty() {
        let area = chart.plotting_area();
        let ((ax0, ay0), (ax1, ay1)) = {
            let r = area.get_pixel_range();
            ((r.0.start, r.1.start), (r.0.end, r.1.end))
        };
        let x = if best.0 > 0.5 { ax1 - lw - 8 } else { ax0 + 8 };
        let y = if best.1 > 0.5 { ay0 + 8 } else { ay1 - lh - 8 };
        draw_legend(&root, (x, y), &entries)?;
        if let Some(n) = &plot.note {
            let ny = if best.1 > 0.5 { y + lh + 4 } else { y - 22 };
            note(&root, (x, ny), n)?;
        }
    } else if let Some(n) = &plot.note {
        let r = chart.plotting_area().get_pixel_range();
        note(&root, (r.0.start + 8, r.1.start + 8), n)?;
    }
    root.present().map_err(|e| e.to_string())
}

fn note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    text: &str,
) -> Result<(), String> {
    area.draw(&Text::new(
        text.to_string(),
        at,
        ("sans-serif", 12).into_font().color(&TEXT),
    ))
    .map_err(|e| e.to_string())
}

/// Writes `stem.png` and `stem.svg` (900×600), each atomically, side by side on two threads.
pub fn write_line_plot(stem: &Path, plot: &LinePlot) -> Result<(), ReportError> {
    register_font();
    let (png, svg) = plot_paths(stem);
    let (a, b) = rayon::join(
        || {
            atomic_render(&png, |tmp| {
                draw_line_plot(BitMapBackend::new(tmp, SIZE).into_drawing_area(), plot)
            })
        },
        || {
            atomic_render(&svg, |tmp| {
                draw_line_plot(SVGBackend::new(tmp, SIZE).into_drawing_area(), plot)
            })
        },
    );
    a.and(b)
}

/// A point marked on a heat map (the critical normal).
#[derive(Debug, Clone, PartialEq)]
pub struct MapMark {
    /// x, in the map's unit.
    pub x: f64,
    /// y, in the map's unit.
    pub y: f64,
    /// Legend label.
    pub label: String,
}

/// A cell-centred heat map on a regular grid.
#[derive(Debug, Clone, Default)]
pub struct HeatMap {
    /// Chart caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Colour-bar label.
    pub z_label: String,
    /// Cell centres along x (increasing).
    pub x: Vec<f64>,
    /// Cell centres along y (increasing).
    pub y: Vec<f64>,
    /// Values, `z[iy][ix]`; `None` draws a grey "no value" cell.
    pub z: Vec<Vec<Option<f64>>>,
    /// What a grey cell means (legend), when there are any.
    pub missing: Option<String>,
    /// Points marked on the map.
    pub marks: Vec<MapMark>,
}

/// A perceptual blue–yellow colour ramp on `t ∈ [0, 1]` (viridis' stops).
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let s = t * (stops.len() - 1) as f64;
    let i = (s.floor() as usize).min(stops.len() - 2);
    let u = s - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let mix = |p: f64, q: f64| (p + u * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn edges(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => vec![0.0, 1.0],
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - 0.5 * (c[1] - c[0]));
            for w in c.windows(2) {
                e.push(0.5 * (w[0] + w[1]));
            }
            e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
            e
        }
    }
}

const NO_VALUE: RGBColor = RGBColor(200, 200, 200);

fn draw_heat_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    map: &HeatMap,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (ex, ey) = (edges(&map.x), edges(&map.y));
    let values: Vec<f64> = map
        .z
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| drawable(*v))
        .collect();
    let (zlo, zhi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (zlo, zhi) = if zlo.is_finite() {
        if zhi > zlo {
            (zlo, zhi)
        } else {
            padded_range([zlo].into_iter())
        }
    } else {
        (0.0, 1.0)
    };
    let zt = ticks::linear(zlo, zhi, 6);
    let missing = map.z.iter().flatten().any(|v| !v.is_some_and(drawable));
    let mut entries: Vec<Entry> = Vec::new();
    if let (true, Some(label)) = (missing, &map.missing) {
        entries.push(Entry {
            label: label.clone(),
            color: NO_VALUE,
            dash: Dash::Solid,
            line: false,
            dot: false,
            swatch: true,
            event: false,
            hollow: false,
        });
    }
    for m in &map.marks {
        entries.push(Entry {
            label: m.label.clone(),
            color: BLACK,
            dash: Dash::Solid,
            line: false,
            dot: false,
            swatch: false,
            event: true,
            hollow: false,
        });
    }
    // colour bar on the right (bar, tick labels, rotated title); legend strip at the bottom
    let bar_labels = zt
        .labels
        .iter()
        .map(|l| text_width(&root, l, 13))
        .max()
        .unwrap_or(20) as i32;
    let bar_w = 18 + 8 + bar_labels + 30;
    let (fw, fh) = root.dim_in_pixel();
    let legend_h = if entries.is_empty() {
        0
    } else {
        LEGEND_ROW * entries.len() as i32 + 14
    };
    let (upper, bottom) = root.split_vertically(fh as i32 - legend_h);
    let (main, bar) = upper.split_horizontally(fw as i32 - bar_w - 10);
    let xt = axis_ticks(ex[0], ex[ex.len() - 1], false, &map.x_label, 8);
    let yt = axis_ticks(ey[0], ey[ey.len() - 1], false, &map.y_label, 6);
    let label_w = yt
        .labels
        .iter()
        .map(|l| text_width(&root, l, 14))
        .max()
        .unwrap_or(20);
    let caption = fitted_caption(&root, &map.title, main.dim_in_pixel().0).min(20);
    let mut chart = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", caption).into_font().color(&TEXT))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(label_w + 45)
        .build_cartesian_2d(
            axis(ex[0], ex[ex.len() - 1], &xt),
            axis(ey[0], ey[ey.len() - 1], &yt),
        )
        .map_err(|e| e.to_string())?;
    let (fx, fy) = (|v: &f64| xt.label_of(*v), |v: &f64| yt.label_of(*v));
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xt.axis_title(&map.x_label))
        .y_desc(yt.axis_title(&map.y_label))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .axis_style(TEXT)
        .label_style(("sans-serif", 14).into_font().color(&TEXT))
        .axis_desc_style(("sans-serif", 16).into_font().color(&TEXT))
        .draw()
        .map_err(|e| e.to_string())?;
    let cells = map.z.iter().enumerate().flat_map(|(iy, row)| {
        let (ex, ey) = (&ex, &ey);
        row.iter().enumerate().map(move |(ix, v)| {
            let color = match v {
                Some(v) if drawable(*v) => ramp((v - zlo) / (zhi - zlo)).filled(),
                _ => NO_VALUE.filled(),
            };
            Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], color)
        })
    });
    chart.draw_series(cells).map_err(|e| e.to_string())?;
    {
        let area = chart.plotting_area();
        for m in &map.marks {
            let px = area.map_coordinate(&(m.x, m.y));
            event_mark(&root, px)?;
        }
    }
    // the colour bar: aligned with the plot area
    let r = chart.plotting_area().get_pixel_range();
    let (top, bottom_px) = (r.1.start, r.1.end);
    let bx = 4;
    let n = 128;
    let h = (bottom_px - top) as f64;
    for i in 0..n {
        let ya = bottom_px as f64 - h * i as f64 / n as f64;
        let yb = bottom_px as f64 - h * (i + 1) as f64 / n as f64;
        bar.draw(&Rectangle::new(
            [(bx, yb.floor() as i32), (bx + 18, ya.ceil() as i32)],
            ramp((i as f64 + 0.5) / n as f64).filled(),
        ))
        .map_err(|e| e.to_string())?;
    }
    bar.draw(&Rectangle::new(
        [(bx, top), (bx + 18, bottom_px)],
        TEXT.stroke_width(1),
    ))
    .map_err(|e| e.to_string())?;
    for (v, l) in zt.major.iter().zip(&zt.labels) {
        let y = bottom_px as f64 - h * (v - zlo) / (zhi - zlo);
        let y = y.round() as i32;
        bar.draw(&PathElement::new(vec![(bx + 18, y), (bx + 23, y)], TEXT))
            .map_err(|e| e.to_string())?;
        bar.draw(&Text::new(
            l.clone(),
            (bx + 26, y),
            ("sans-serif", 13)
                .into_font()
                .color(&TEXT)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(|e| e.to_string())?;
    }
    let title = zt.axis_title(&map.z_label);
    bar.draw(&Text::new(
        title,
        (bx + 26 + bar_labels + 8, (top + bottom_px) / 2),
        ("sans-serif", 15)
            .into_font()
            .color(&TEXT)
            .transform(FontTransform::Rotate90)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(|e| e.to_string())?;
    if !entries.is_empty() {
        draw_legend(&bottom, (r.0.start, 2), &entries)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes `stem.png` and `stem.svg` (900×600) of a heat map, each atomically, on two threads.
pub fn write_heat_map(stem: &Path, map: &HeatMap) -> Result<(), ReportError> {
    register_font();
    let (png, svg) = plot_paths(stem);
    let (a, b) = rayon::join(
        || {
            atomic_render(&png, |tmp| {
                draw_heat_map(BitMapBackend::new(tmp, SIZE).into_drawing_area(), map)
            })
        },
        || {
            atomic_render(&svg, |tmp| {
                draw_heat_map(SVGBackend::new(tmp, SIZE).into_drawing_area(), map)
            })
        },
    );
    a.and(b)
}

/// Whether every finite value of `v` is zero (a quantity not worth a plot).
pub fn identically_zero(v: &[f64]) -> bool {
    v.iter().filter(|x| x.is_finite()).all(|x| *x == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("voidlab-plot-{name}-{}", std::process::id()))
    }

    #[test]
    fn write_line_plot_works() {
        let d = tmp("curve");
        let keep = std::env::var("VOIDLAB_KEEP_PLOTS").is_ok();
        let stem = d.join("curve");
        let plot = LinePlot {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::line("a", (1..20).map(|i| (i as f64, (i * i) as f64)).collect()),
                Series::points("b", vec![(2.0, 3.0), (5.0, 7.0)]).reference(),
            ],
            log_x: true,
            log_y: true,
            event: Some(Event {
                x: 4.0,
                label: "onset".into(),
            }),
            note: Some("a note".into()),
        };
        write_line_plot(&stem, &plot).unwrap();
        let (png, svg) = plot_paths(&stem);
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        // plotters writes a text element's content on lines of its own
        let text: String = std::fs::read_to_string(&svg)
            .unwrap()
            .lines()
            .map(str::trim)
            .collect();
        assert!(text.contains("<svg") && text.contains("test"));
        // log ticks at decades, in plain numbers
        assert!(
            text.contains(">10<") && text.contains(">100<"),
            "decade labels"
        );
        assert!(!text.contains("e1<") && !text.contains("e2<"));
        let map = HeatMap {
            title: "m".into(),
            x: vec![0.0, 1.0],
            y: vec![0.0, 1.0, 2.0],
            z: vec![
                vec![Some(1.0), None],
                vec![Some(2.0), Some(3.0)],
                vec![Some(0.5), Some(1.5)],
            ],
            missing: Some("no onset".into()),
            marks: vec![MapMark {
                x: 0.5,
                y: 1.0,
                label: "critical normal".into(),
            }],
            ..Default::default()
        };
        write_heat_map(&d.join("map"), &map).unwrap();
        assert!(d.join("map.png").exists() && d.join("map.svg").exists());
        let svg = std::fs::read_to_string(d.join("map.svg")).unwrap();
        assert!(svg.contains("no onset") && svg.contains("critical normal"));
        if !keep {
            let _ = std::fs::remove_dir_all(&d);
        }
    }

    #[test]
    fn coinciding_series_share_a_legend_entry() {
        let pts: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i as f64).sqrt())).collect();
        let plot = LinePlot {
            series: vec![
                Series::line("σ22", pts.clone()),
                Series::line("σ33", pts.clone()),
                Series::line("σ11", pts.iter().map(|p| (p.0, 2.0 * p.1)).collect()),
            ],
            ..Default::default()
        };
        let d = prepare(&plot, 15.0);
        assert_eq!(d.len(), 2);
        assert_eq!(d[0].label, "σ22 = σ33");
        // partly overlapping curves get different strokes
        let half: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.0, if p.0 < 25.0 { p.1 } else { 0.0 }))
            .collect();
        let plot = LinePlot {
            series: vec![Series::line("a", pts), Series::line("b", half)],
            ..Default::default()
        };
        let d = prepare(&plot, 10.0);
        assert_eq!((d[0].dash, d[1].dash), (Dash::Solid, Dash::Dashed));
    }

    #[test]
    fn large_series_make_small_files() {
        // a million points: the SVG stays small because every series is decimated
        let d = tmp("large");
        let pts: Vec<(f64, f64)> = (0..1_000_000)
            .map(|i| (i as f64 * 1e-6, (i as f64 * 1e-4).sin()))
            .collect();
        let plot = LinePlot {
            series: vec![Series::line("sine", pts)],
            ..Default::default()
        };
        write_line_plot(&d.join("big"), &plot).unwrap();
        for f in ["big.png", "big.svg"] {
            let n = std::fs::metadata(d.join(f)).unwrap().len();
            assert!(n < 2_000_000, "{f}: {n} bytes");
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn helpers_work() {
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
        assert_eq!(edges(&[0.0, 1.0, 2.0]), vec![-0.5, 0.5, 1.5, 2.5]);
        assert_eq!(edges(&[3.0]), vec![2.5, 3.5]);
        assert_eq!(y_at(&[(0.0, 0.0), (2.0, 4.0)], 1.0), Some(2.0));
        assert_eq!(y_at(&[(0.0, 0.0), (2.0, 4.0)], 3.0), None);
        assert!(identically_zero(&[0.0, -0.0, f64::NAN]));
        assert!(!identically_zero(&[0.0, 1e-300]));
        assert_eq!(padded_range([0.0, 0.0].into_iter()), (-1.0, 1.0));
    }
}
