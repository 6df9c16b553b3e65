//! The figures of a point run, drawn from its bounded decimation ([`PlotData`]).
//!
//! - `stress_strain`: the non-zero stresses (MPa) against the largest strain component;
//! - `porosity`: f against the same strain (not drawn when f ≡ 0);
//! - `energy`: external work, stored energy and the dissipations that are not ≡ 0 (MJ/m³),
//!   with the balance residual;
//! - `det_a_ratio` and `det_a_hemisphere` with `[bifurcation]`; the hemisphere marks the
//!   critical normal;
//! - `check_<quantity>` for a checked history column that no figure above shows.
//!
//! Every curve against time or strain marks the onset of localization. A check's reference is
//! drawn on its quantity's figure in black: a table (the reference CSV, converted to the
//! figure's unit, its abscissa mapped to the figure's), a closed form that holds along the
//! path at up to [`FORMULA_SAMPLES`] rows, or the single value where the check reads.

use std::path::Path;

use super::point::{PlotData, PreparedPoint};
use super::AppError;
use crate::case::check::{At, Reference};
use crate::checks::Row;
use crate::formulas;
use crate::report::plot::{
    identically_zero, write_heat_map, write_line_plot, Event, HeatMap, LinePlot, MapMark, Series,
};

/// Rows at which a path formula is evaluated for its reference curve (a formula may
/// integrate an ODE per call).
pub const FORMULA_SAMPLES: usize = 40;

/// Closed forms that hold at every row of their path, drawn as curves; the others are drawn
/// only where their check reads.
const PATH_FORMULAS: [&str; 5] = [
    "elastic_stress",
    "gtn_hydrostatic_path",
    "gtn_uniaxial_stress",
    "von_mises_uniaxial_stress",
    "decohesion_uniaxial_strain",
];

/// The stress columns, their physical names.
const STRESSES: [(&str, &str); 8] = [
    ("s11", "σ11"),
    ("s22", "σ22"),
    ("s33", "σ33"),
    ("s23", "σ23"),
    ("s13", "σ13"),
    ("s12", "σ12"),
    ("mean_stress", "mean stress σm"),
    ("von_mises", "von Mises stress σeq"),
];

/// The name of a history column in a legend or axis title, with its unit and the factor
/// from SI to that unit.
pub fn physical(column: &str) -> (String, &'static str, f64) {
    if let Some((_, n)) = STRESSES.iter().find(|(c, _)| *c == column) {
        return (n.to_string(), "MPa", 1e-6);
    }
    let strain = |c: &str| {
        c.len() == 3 && c.starts_with('e') && c[1..].chars().all(|d| ('1'..='3').contains(&d))
    };
    if strain(column) {
        return (format!("strain ε{}", &column[1..]), "", 1.0);
    }
    let (name, unit, scale) = match column {
        "time" => ("time t", "s", 1.0),
        "porosity" => ("porosity f", "", 1.0),
        "matrix_plastic_strain" => ("matrix plastic strain εM", "", 1.0),
        "w_ext" => ("external work", "MJ/m³", 1e-6),
        "w_stored" => ("stored energy", "MJ/m³", 1e-6),
        "d_plastic" => ("plastic dissipation", "MJ/m³", 1e-6),
        "d_decohesion" => ("decohesion dissipation", "MJ/m³", 1e-6),
        "d_creep" => ("creep dissipation", "MJ/m³", 1e-6),
        "det_a_ratio" => ("min over n of det A(n) / det Aᵉ", "", 1.0),
        "opening" => ("crack opening", "m", 1.0),
        "sliding" => ("crack sliding", "m", 1.0),
        "effective_traction" => ("effective traction", "MPa", 1e-6),
        other => return (other.to_string(), "", 1.0),
    };
    (name.to_string(), unit, scale)
}

/// `name (unit)`, or `name` without a unit.
fn titled(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// What the figures read: the decimated rows, by column.
struct Data<'a> {
    data: &'a PlotData,
    rows: Vec<&'a [f64]>,
}

impl<'a> Data<'a> {
    fn new(data: &'a PlotData) -> Self {
        Self {
            data,
            rows: data.rows.rows(),
        }
    }
    fn index(&self, c: &str) -> Option<usize> {
        self.data.columns.iter().position(|n| n == c)
    }
    fn col(&self, c: &str) -> Vec<f64> {
        match self.index(c) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => Vec::new(),
        }
    }
    fn row(&self, k: usize) -> Row {
        self.data
            .columns
            .iter()
            .cloned()
            .zip(self.rows[k].iter().copied())
            .collect()
    }
    /// `to` at `from = v`, by linear interpolation over the rows (in row order; `from`
    /// monotonic, as time is).
    fn map(&self, from: &str, to: &str, v: f64) -> Option<f64> {
        let (a, b) = (self.index(from)?, self.index(to)?);
        self.rows.windows(2).find_map(|w| {
            let (x0, x1) = (w[0][a], w[1][a]);
            if v < x0.min(x1) || v > x0.max(x1) {
                return None;
            }
            let u = if x1 == x0 { 1.0 } else { (v - x0) / (x1 - x0) };
            Some(w[0][b] + u * (w[1][b] - w[0][b]))
        })
    }
}

/// The figure's reference series for `quantity` against `x` (plot units: `scale` on y).
fn references(
    prep: &PreparedPoint,
    d: &Data<'_>,
    onset: Option<&Row>,
    quantity: &str,
    x: &str,
    scale: f64,
) -> Vec<Series> {
    let mut out = Vec::new();
    for c in prep.checks.iter().filter(|c| c.quantity == quantity) {
        let label = match &c.reference {
            Reference::Table { path, .. } => format!(
                "reference: {}",
                path.file_name()
                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
            ),
            Reference::Value(_) => "reference value".to_string(),
            Reference::Formula(f) => format!("closed form {f}"),
        };
        match &c.reference {
            Reference::Table {
                rows,
                x_column,
                y_column,
                x: abscissa,
                x_max,
                y_scale,
                ..
            } => {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter_map(|r| Some((*r.get(*x_column)?, *r.get(*y_column)? * y_scale)))
                    .filter(|(a, _)| x_max.is_none_or(|m| *a <= m))
                    .filter_map(|(a, y)| {
                        let px = if abscissa == x {
                            a
                        } else {
                            d.map(abscissa, x, a)?
                        };
                        Some((px, y * scale))
                    })
                    .collect();
                // a long table is thinned to about 200 markers
                let step = (pts.len() / 200).max(1);
                let pts: Vec<(f64, f64)> = pts.into_iter().step_by(step).collect();
                if !pts.is_empty() {
                    out.push(Series::points(label, pts).reference());
                }
            }
            Reference::Formula(f) if PATH_FORMULAS.contains(&f.as_str()) => {
                let n = d.rows.len();
                let step = (n / FORMULA_SAMPLES).max(1);
                let xi = d.index(x);
                let pts: Vec<(f64, f64)> = (0..n)
                    .step_by(step)
                    .chain(std::iter::once(n.saturating_sub(1)))
                    .filter_map(|k| {
                        let row = d.row(k);
                        let v = formulas::evaluate(&prep.spec, f, quantity, &row).ok()?;
                        let px = d.rows[k][xi?];
                        v.is_finite().then_some((px, v * scale))
                    })
                    .collect();
                if !pts.is_empty() {
                    out.push(Series::points(format!("closed form {f}"), pts).reference());
                }
            }
            reference => {
                // one value where the check reads
                let at_row: Option<Row> = match c.at {
                    At::End => d.rows.len().checked_sub(1).map(|k| d.row(k)),
                    At::Onset => onset.cloned(),
                    At::Time(t) => {
                        let mut r = Row::new();
                        for name in &d.data.columns {
                            r.insert(name.clone(), d.map("time", name, t).unwrap_or(f64::NAN));
                        }
                        Some(r)
                    }
                    At::Max | At::Min => None,
                };
                let Some(row) = at_row else { continue };
                let v = match reference {
                    Reference::Value(v) => Some(*v),
                    Reference::Formula(f) => formulas::evaluate(&prep.spec, f, quantity, &row).ok(),
                    Reference::Table { .. } => None,
                };
                if let (Some(v), Some(px)) = (v, row.get(x)) {
                    if v.is_finite() && px.is_finite() {
                        out.push(Series::points(label, vec![(*px, v * scale)]).reference());
                    }
                }
            }
        }
    }
    out
}

fn title_of(prep: &PreparedPoint) -> String {
    if prep.case.title.is_empty() {
        prep.file.display().to_string()
    } else {
        prep.case.title.clone()
    }
}

/// The onset of localization as an event at its abscissa `x`.
fn onset_event(onset: Option<&Row>, x: &str, scale: f64) -> Option<Event> {
    let v = onset?.get(x).copied()?;
    Some(Event {
        x: v * scale,
        label: "onset of localization (det A = 0)".into(),
    })
}

/// Writes every figure of a point run into `out`.
pub fn write(
    prep: &PreparedPoint,
    data: &PlotData,
    onset: Option<&Row>,
    out: &Path,
) -> Result<(), AppError> {
    let d = Data::new(data);
    let title = title_of(prep);
    // Stress against the largest strain component, so any path gives a readable curve.
    let strain_cols = ["e11", "e22", "e33", "e23", "e13", "e12"];
    let peak = |c: &str| d.col(c).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let main = strain_cols
        .iter()
        .max_by(|a, b| peak(a).total_cmp(&peak(b)))
        .copied()
        .unwrap_or("e11");
    let x = d.col(main);
    let pairs = |y: &[f64], s: f64| {
        x.iter()
            .zip(y)
            .map(|(a, b)| (*a, b * s))
            .collect::<Vec<_>>()
    };
    let (x_name, _, _) = physical(main);
    let mut drawn: Vec<&str> = Vec::new();
    let mut series = Vec::new();
    let mut refs = Vec::new();
    for (c, _) in STRESSES {
        let y = d.col(c);
        if identically_zero(&y) {
            continue;
        }
        let (name, _, s) = physical(c);
        series.push(Series::line(name, pairs(&y, s)));
        refs.extend(references(prep, &d, onset, c, main, 1e-6));
        drawn.push(c);
    }
    series.extend(refs);
    write_line_plot(
        &out.join("stress_strain"),
        &LinePlot {
            title: title.clone(),
            x_label: x_name.clone(),
            y_label: "stress (MPa)".into(),
            series,
            event: onset_event(onset, main, 1.0),
            ..Default::default()
        },
    )?;
    let f = d.col("porosity");
    if !identically_zero(&f) {
        let mut series = vec![Series::line("porosity f", pairs(&f, 1.0))];
        series.extend(references(prep, &d, onset, "porosity", main, 1.0));
        write_line_plot(
            &out.join("porosity"),
            &LinePlot {
                title: title.clone(),
                x_label: x_name.clone(),
                y_label: "porosity f".into(),
                series,
                event: onset_event(onset, main, 1.0),
                ..Default::default()
            },
        )?;
        drawn.push("porosity");
    }
    let t = d.col("time");
    let tpairs = |y: &[f64], s: f64| {
        t.iter()
            .zip(y)
            .map(|(a, b)| (*a, b * s))
            .collect::<Vec<_>>()
    };
    let names = ["w_ext", "w_stored", "d_plastic", "d_decohesion", "d_creep"];
    let energy: Vec<(&str, Vec<f64>)> = names
        .iter()
        .map(|c| (*c, d.col(c)))
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if energy.iter().any(|(_, v)| !identically_zero(v)) {
        let mut series: Vec<Series> = energy
            .iter()
            .filter(|(_, v)| !identically_zero(v))
            .map(|(c, v)| Series::line(physical(c).0, tpairs(v, 1e-6)))
            .collect();
        let residual: Vec<f64> = (0..t.len())
            .map(|i| energy[0].1[i] - energy[1..].iter().map(|(_, v)| v[i]).sum::<f64>())
            .collect();
        series.push(Series::line("balance residual", tpairs(&residual, 1e-6)));
        write_line_plot(
            &out.join("energy"),
            &LinePlot {
                title: title.clone(),
                x_label: "time t (s)".into(),
                y_label: "energy per unit volume (MJ/m³)".into(),
                series,
                event: onset_event(onset, "time", 1.0),
                ..Default::default()
            },
        )?;
    }
    drawn.extend(names);
    if d.index("det_a_ratio").is_some() {
        let g = d.col("det_a_ratio");
        let mut series = vec![Series::line(physical("det_a_ratio").0, tpairs(&g, 1.0))];
        series.extend(references(prep, &d, onset, "det_a_ratio", "time", 1.0));
        write_line_plot(
            &out.join("det_a_ratio"),
            &LinePlot {
                title: format!("{title}: loss of ellipticity"),
                x_label: "time t (s)".into(),
                y_label: "min over n of det A(n) / det Aᵉ".into(),
                series,
                event: onset_event(onset, "time", 1.0),
                ..Default::default()
            },
        )?;
        drawn.push("det_a_ratio");
        hemisphere(data, onset, out)?;
    }
    // checked columns no figure shows
    let mut extra: Vec<&str> = prep
        .checks
        .iter()
        .map(|c| c.quantity.as_str())
        .filter(|q| d.index(q).is_some() && !drawn.contains(q) && *q != main && *q != "time")
        .collect();
    extra.sort_unstable();
    extra.dedup();
    for q in extra {
        let (name, unit, s) = physical(q);
        let mut series = vec![Series::line(name.clone(), pairs(&d.col(q), s))];
        series.extend(references(prep, &d, onset, q, main, s));
        write_line_plot(
            &out.join(format!("check_{q}")),
            &LinePlot {
                title: title.clone(),
                x_label: x_name.clone(),
                y_label: titled(&name, unit),
                series,
                event: onset_event(onset, main, 1.0),
                ..Default::default()
            },
        )?;
    }
    Ok(())
}

/// The critical normal as (azimuth, polar) in degrees on the upper hemisphere.
pub fn normal_angles(n: [f64; 3]) -> Option<(f64, f64)> {
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    // n and −n are the same plane: take the upper one
    let s = if n[2] < 0.0 { -1.0 } else { 1.0 } / norm;
    let (x, y, z) = (s * n[0], s * n[1], s * n[2]);
    let polar = z.clamp(-1.0, 1.0).acos().to_degrees();
    let mut azimuth = y.atan2(x).to_degrees();
    if azimuth < 0.0 {
        azimuth += 360.0;
    }
    Some((azimuth, polar))
}

fn hemisphere(data: &PlotData, onset: Option<&Row>, out: &Path) -> Result<(), AppError> {
    let Some((label, field)) = &data.hemisphere else {
        return Ok(());
    };
    let mut polar: Vec<f64> = field.iter().map(|p| p.0.to_degrees()).collect();
    polar.dedup();
    let n_az = field.len() / polar.len().max(1);
    let azimuth: Vec<f64> = field[..n_az].iter().map(|p| p.1.to_degrees()).collect();
    let z = (0..polar.len())
        .map(|i| (0..n_az).map(|j| Some(field[i * n_az + j].2)).collect())
        .collect();
    let mut marks = Vec::new();
    let normal = onset.and_then(|r| Some([*r.get("n1")?, *r.get("n2")?, *r.get("n3")?]));
    if let Some(n) = normal {
        if let Some((az, po)) = normal_angles(n) {
            marks.push(MapMark {
                x: az,
                y: po,
                label: format!(
                    "critical normal n = ({:.3}, {:.3}, {:.3}), from the onset",
                    n[0], n[1], n[2]
                ),
            });
        }
    } else if let Some(p) = field.iter().min_by(|a, b| a.2.total_cmp(&b.2)) {
        marks.push(MapMark {
            x: p.1.to_degrees(),
            y: p.0.to_degrees(),
            label: "lowest det A(n) / det Aᵉ of the grid".into(),
        });
    }
    write_heat_map(
        &out.join("det_a_hemisphere"),
        &HeatMap {
            title: format!("det A(n) / det Aᵉ over the hemisphere ({label})"),
            x_label: "azimuth φ of n from e1 towards e2 (°)".into(),
            y_label: "polar angle θ of n from e3 (°)".into(),
            z_label: "det A(n) / det Aᵉ".into(),
            x: azimuth,
            y: polar,
            z,
            missing: None,
            marks,
        },
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_angles_work() {
        let (az, po) = normal_angles([1.0, 0.0, 0.0]).unwrap();
        assert!((az - 0.0).abs() < 1e-12 && (po - 90.0).abs() < 1e-12);
        // −n is the same plane
        let (az, po) = normal_angles([0.0, -1.0, -1.0]).unwrap();
        assert!(
            (az - 90.0).abs() < 1e-9 && (po - 45.0).abs() < 1e-9,
            "{az} {po}"
        );
        assert!(normal_angles([0.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn physical_names_have_units() {
        assert_eq!(physical("s11"), ("σ11".to_string(), "MPa", 1e-6));
        assert_eq!(physical("e12").0, "strain ε12");
        assert_eq!(physical("d_plastic").1, "MJ/m³");
        assert_eq!(physical("statev3").0, "statev3");
    }
}
