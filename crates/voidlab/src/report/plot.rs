//! Headless plots with plotters, written as PNG and SVG.
//!
//! The DejaVu Sans font is embedded (`assets/DejaVuSans.ttf`, licence beside it) and
//! registered once, so plots render the same on any machine without system fonts.
//! Logarithmic axes are drawn by plotting `log10` of the data with `1eK` tick labels.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{atomic_render, ReportError};

static FONT: Once = Once::new();
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid by construction; a failure here would only drop text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
    });
}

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

/// One labelled data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub marker: Marker,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            marker: Marker::Line,
        }
    }
    /// A line series with point markers.
    pub fn line_points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            marker: Marker::LinePoints,
        }
    }
    /// A scatter series.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            marker: Marker::Points,
        }
    }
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

fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
    } else {
        0.5 * lo.abs().max(hi.abs()).max(1e-30)
    };
    (lo - pad, hi + pad)
}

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

/// Caption font size that keeps a long title inside the 900-pixel width.
fn caption_size(title: &str) -> u32 {
    let n = title.chars().count().max(1) as u32;
    if n <= 64 {
        22
    } else {
        (22 * 64 / n).max(11)
    }
}

fn draw_line_plot<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    plot: &LinePlot,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let data: Vec<Vec<(f64, f64)>> = plot
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .filter_map(|&(x, y)| Some((transform(x, plot.log_x)?, transform(y, plot.log_y)?)))
                .collect()
        })
        .collect();
    let (x0, x1) = padded_range(data.iter().flatten().map(|p| p.0));
    let (y0, y1) = padded_range(data.iter().flatten().map(|p| p.1));
    // No more points than the pixels can show: each pixel column keeps its extremes, so a
    // million-point series draws as fast as a thousand-point one and spikes stay visible.
    let width = root.dim_in_pixel().0 as usize;
    let data: Vec<Vec<(f64, f64)>> = data
        .into_iter()
        .map(|pts| {
            if pts.len() > 4 * width {
                super::decimate::min_max_per_column(&pts, width, (x0, x1))
            } else {
                pts
            }
        })
        .collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(&plot.title, ("sans-serif", caption_size(&plot.title)))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let fmt_axis = |log: bool| {
        move |v: &f64| {
            if log {
                format!("{:.1e}", 10f64.powf(*v))
            } else {
                format!("{:.3e}", v)
            }
        }
    };
    let (fx, fy) = (fmt_axis(plot.log_x), fmt_axis(plot.log_y));
    chart
        .configure_mesh()
        .x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (s, pts)) in plot.series.iter().zip(&data).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let style = ShapeStyle::from(&color).stroke_width(2);
        if matches!(s.marker, Marker::Line | Marker::LinePoints) {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), style))
                .map_err(|e| e.to_string())?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        if matches!(s.marker, Marker::Points | Marker::LinePoints) {
            let series = chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?;
            if s.marker == Marker::Points {
                series
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
            }
        }
    }
    if plot.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes `stem.png` and `stem.svg` (900×600), each atomically.
pub fn write_line_plot(stem: &Path, plot: &LinePlot) -> Result<(), ReportError> {
    register_font();
    let (png, svg) = plot_paths(stem);
    atomic_render(&png, |tmp| {
        draw_line_plot(
            BitMapBackend::new(tmp, (900, 600)).into_drawing_area(),
            plot,
        )
    })?;
    atomic_render(&svg, |tmp| {
        draw_line_plot(SVGBackend::new(tmp, (900, 600)).into_drawing_area(), plot)
    })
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
}

/// A perceptual blue–yellow colour ramp on `t ∈ [0, 1]`.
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

fn draw_heat_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    map: &HeatMap,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (main, bar) = root.split_horizontally(780);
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
        (zlo, if zhi > zlo { zhi } else { zlo + 1.0 })
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(ex[0]..ex[ex.len() - 1], ey[0]..ey[ey.len() - 1])
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&map.x_label)
        .y_desc(&map.y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    for (iy, row) in map.z.iter().enumerate() {
        for (ix, v) in row.iter().enumerate() {
            let color = match v {
                Some(v) if drawable(*v) => ramp((v - zlo) / (zhi - zlo)).filled(),
                _ => RGBColor(200, 200, 200).filled(),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])],
                    color,
                )))
                .map_err(|e| e.to_string())?;
        }
    }
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(57)
        .margin_right(8)
        .y_label_area_size(70)
        .caption(&map.z_label, ("sans-serif", 13))
        .build_cartesian_2d(0.0..1.0, zlo..zhi)
        .map_err(|e| e.to_string())?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| format!("{v:.3e}"))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let (a, b) = (
            zlo + (zhi - zlo) * i as f64 / n as f64,
            zlo + (zhi - zlo) * (i + 1) as f64 / n as f64,
        );
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            ramp((i as f64 + 0.5) / n as f64).filled(),
        )
    }))
    .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Writes `stem.png` and `stem.svg` (900×600) of a heat map, each atomically.
pub fn write_heat_map(stem: &Path, map: &HeatMap) -> Result<(), ReportError> {
    register_font();
    let (png, svg) = plot_paths(stem);
    atomic_render(&png, |tmp| {
        draw_heat_map(BitMapBackend::new(tmp, (900, 600)).into_drawing_area(), map)
    })?;
    atomic_render(&svg, |tmp| {
        draw_heat_map(SVGBackend::new(tmp, (900, 600)).into_drawing_area(), map)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_line_plot_works() {
        let d = std::env::temp_dir().join(format!("voidlab-plot-{}", std::process::id()));
        let keep = std::env::var("VOIDLAB_KEEP_PLOTS").is_ok();
        let stem = d.join("curve");
        let plot = LinePlot {
            title: "test".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series::line("a", (1..20).map(|i| (i as f64, (i * i) as f64)).collect()),
                Series::points("b", vec![(2.0, 3.0), (5.0, 7.0)]),
            ],
            log_x: true,
            log_y: true,
        };
        write_line_plot(&stem, &plot).unwrap();
        let (png, svg) = plot_paths(&stem);
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.contains("test"));
        let map = HeatMap {
            title: "m".into(),
            x: vec![0.0, 1.0],
            y: vec![0.0, 1.0, 2.0],
            z: vec![
                vec![Some(1.0), None],
                vec![Some(2.0), Some(3.0)],
                vec![Some(0.5), Some(1.5)],
            ],
            ..Default::default()
        };
        write_heat_map(&d.join("map"), &map).unwrap();
        assert!(d.join("map.png").exists() && d.join("map.svg").exists());
        if !keep {
            let _ = std::fs::remove_dir_all(&d);
        }
    }

    #[test]
    fn ramp_and_edges_work() {
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
        assert_eq!(edges(&[0.0, 1.0, 2.0]), vec![-0.5, 0.5, 1.5, 2.5]);
        assert_eq!(edges(&[3.0]), vec![2.5, 3.5]);
    }
}
