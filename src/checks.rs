//! Evaluation of `[[check]]` entries against the results of a run.
//!
//! ```text
//! value     = quantity at `at` (end | max | min | onset | time, interpolated linearly)
//! reference = number | closed form evaluated on the same row | table interpolated in x
//! error     = |value − reference| / |reference|  (or absolute),   pass ⇔ error ≤ tolerance
//! ```

use std::collections::BTreeMap;

use serde_json::json;

use crate::case::{At, Check, Compare, Reference};
use crate::report::{json_number, Table};

/// One row of named values (a history row, the onset, or summary scalars).
pub type Row = BTreeMap<String, f64>;

/// What checks read.
#[derive(Debug, Clone, Default)]
pub struct RunResults {
    /// The history table (one row per step).
    pub history: Table,
    /// The located onset, as a row with the history's columns (plus extras).
    pub onset: Option<Row>,
    /// End-of-run scalars (energies per area, summary values, …).
    pub scalars: Row,
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckOutcome {
    /// Check name.
    pub name: String,
    /// Quantity name.
    pub quantity: String,
    /// Value read from the run (NaN if unavailable).
    pub value: f64,
    /// Reference value (NaN if unavailable).
    pub reference: f64,
    /// Error measure.
    pub error: f64,
    /// Tolerance.
    pub tolerance: f64,
    /// Passed?
    pub pass: bool,
    /// Explanation when the check could not be evaluated or for table references.
    pub note: String,
}

impl CheckOutcome {
    /// The entry of `summary.json`'s `checks` array.
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "name": self.name,
            "quantity": self.quantity,
            "value": json_number(self.value),
            "reference": json_number(self.reference),
            "error": json_number(self.error),
            "tolerance": self.tolerance,
            "pass": self.pass,
            "note": self.note,
        })
    }

    fn failed(check: &Check, note: String) -> Self {
        Self {
            name: check.name.clone(),
            quantity: check.quantity.clone(),
            value: f64::NAN,
            reference: f64::NAN,
            error: f64::NAN,
            tolerance: check.tolerance,
            pass: false,
            note,
        }
    }
}

fn row_at(table: &Table, index: usize) -> Row {
    table
        .columns
        .iter()
        .cloned()
        .zip(table.rows[index].iter().map(|v| v.unwrap_or(f64::NAN)))
        .collect()
}

/// Linear interpolation of column `y` at abscissa value `x` of column `xc` (rows in order).
pub fn interpolate(table: &Table, xc: &str, yc: &str, x: f64) -> Option<f64> {
    Interpolator::new(table.column(xc)?, table.column(yc)?).at(x)
}

/// Linear interpolation in a tabulated y(x), x monotone or not (the first bracketing interval
/// wins). Successive queries in increasing order cost O(1) amortised: the scan resumes at the
/// last bracket.
#[derive(Debug, Clone)]
pub struct Interpolator {
    xs: Vec<f64>,
    ys: Vec<f64>,
    cursor: usize,
}

impl Interpolator {
    /// Builds the interpolator of `ys` over `xs` (same length).
    pub fn new(xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self { xs, ys, cursor: 0 }
    }

    /// y at `x`, or `None` outside the table.
    pub fn at(&mut self, x: f64) -> Option<f64> {
        let (xs, ys) = (&self.xs, &self.ys);
        let n = xs.len();
        if n == 0 {
            return None;
        }
        let increasing = xs[n - 1] >= xs[0];
        // Reference abscissae written with a round-off excess (0.080000000000001 for 0.08)
        // snap to the end of the run.
        let slack = 1e-9 * (xs[n - 1] - xs[0]).abs();
        let (lo, hi) = if increasing {
            (xs[0], xs[n - 1])
        } else {
            (xs[n - 1], xs[0])
        };
        let x = if x > hi && x - hi <= slack {
            hi
        } else if x < lo && lo - x <= slack {
            lo
        } else {
            x
        };
        if n == 1 {
            return (xs[0] == x).then_some(ys[0]);
        }
        let inside = |i: usize| {
            let (a, b) = (xs[i], xs[i + 1]);
            if increasing {
                a <= x && x <= b
            } else {
                b <= x && x <= a
            }
        };
        let start = if self.cursor < n - 1
            && (if increasing {
                xs[self.cursor] <= x
            } else {
                xs[self.cursor] >= x
            }) {
            self.cursor
        } else {
            0
        };
        let i = (start..n - 1)
            .find(|&i| inside(i))
            .or_else(|| (0..start).find(|&i| inside(i)))?;
        self.cursor = i;
        let (a, b) = (xs[i], xs[i + 1]);
        if a == b {
            return Some(ys[i + 1]);
        }
        let u = (x - a) / (b - a);
        Some(ys[i] + u * (ys[i + 1] - ys[i]))
    }
}

fn row_for(results: &RunResults, check: &Check) -> Result<Row, String> {
    let h = &results.history;
    let last = h.rows.len().checked_sub(1).ok_or("the run has no rows")?;
    let mut row = match check.at {
        At::End => row_at(h, last),
        At::Onset => results
            .onset
            .clone()
            .ok_or("no onset occurred in this run")?,
        At::Max | At::Min => {
            let col = h.column(&check.quantity).ok_or_else(|| {
                format!(
                    "`at = max/min` needs a history column; `{}` is not one",
                    check.quantity
                )
            })?;
            let pick = col.iter().enumerate().filter(|(_, v)| v.is_finite());
            let best = if check.at == At::Max {
                pick.max_by(|a, b| a.1.total_cmp(b.1))
            } else {
                pick.min_by(|a, b| a.1.total_cmp(b.1))
            };
            row_at(h, best.ok_or("the column has no finite value")?.0)
        }
        At::Time(t) => {
            let mut r = Row::new();
            for c in &h.columns {
                if let Some(v) = interpolate(h, "time", c, t) {
                    r.insert(c.clone(), v);
                }
            }
            if r.is_empty() {
                return Err(format!("time {t} is outside the run"));
            }
            r
        }
    };
    for (k, v) in &results.scalars {
        row.entry(k.clone()).or_insert(*v);
    }
    Ok(row)
}

/// Evaluates one check. `formula(name, row)` evaluates a named closed form on a row.
pub fn evaluate(
    check: &Check,
    results: &RunResults,
    formula: &dyn Fn(&str, &str, &Row) -> Result<f64, String>,
) -> CheckOutcome {
    let measure = |v: f64, r: f64| {
        let d = match check.compare {
            Compare::Equal => (v - r).abs(),
            Compare::AtMost => (v - r).max(0.0),
            Compare::AtLeast => (r - v).max(0.0),
        };
        if check.relative {
            d / r.abs()
        } else {
            d
        }
    };
    match &check.reference {
        Reference::Value(_) | Reference::Formula(_) => {
            let row = match row_for(results, check) {
                Ok(r) => r,
                Err(e) => return CheckOutcome::failed(check, e),
            };
            let Some(&value) = row.get(&check.quantity) else {
                return CheckOutcome::failed(
                    check,
                    format!("quantity `{}` is not produced by this run", check.quantity),
                );
            };
            let reference = match &check.reference {
                Reference::Value(v) => *v,
                Reference::Formula(f) => match formula(f, &check.quantity, &row) {
                    Ok(v) => v,
                    Err(e) => return CheckOutcome::failed(check, format!("formula {f}: {e}")),
                },
                Reference::Table { .. } => unreachable!(),
            };
            let error = measure(value, reference);
            let pass = error.is_finite() && error <= check.tolerance || (value == reference);
            CheckOutcome {
                name: check.name.clone(),
                quantity: check.quantity.clone(),
                value,
                reference,
                error,
                tolerance: check.tolerance,
                pass,
                note: String::new(),
            }
        }
        Reference::Table {
            path,
            rows,
            x_column,
            y_column,
            x,
            x_max,
            y_scale,
        } => {
            let h = &results.history;
            let (mut worst, mut worst_v, mut worst_r, mut scale, mut count) =
                (0.0f64, f64::NAN, f64::NAN, 0.0f64, 0usize);
            let (Some(xs), Some(ys)) = (h.column(x), h.column(&check.quantity)) else {
                return CheckOutcome::failed(
                    check,
                    format!("`{x}` or `{}` is not a history column", check.quantity),
                );
            };
            let mut interpolator = Interpolator::new(xs, ys);
            for r in rows {
                let (xr, yr) = (r[*x_column], r[*y_column] * y_scale);
                if x_max.is_some_and(|m| xr > m) {
                    continue;
                }
                let Some(v) = interpolator.at(xr) else {
                    return CheckOutcome::failed(
                        check,
                        format!(
                            "{x} = {xr} of {} is outside the run, or `{}` is not a history column",
                            path.display(),
                            check.quantity
                        ),
                    );
                };
                scale = scale.max(yr.abs());
                let e = (v - yr).abs();
                if e >= worst || count == 0 {
                    worst = e;
                    worst_v = v;
                    worst_r = yr;
                }
                count += 1;
            }
            if count == 0 {
                return CheckOutcome::failed(check, "no reference row selected".into());
            }
            let error = if check.relative {
                if scale > 0.0 {
                    worst / scale
                } else {
                    worst
                }
            } else {
                worst
            };
            CheckOutcome {
                name: check.name.clone(),
                quantity: check.quantity.clone(),
                value: worst_v,
                reference: worst_r,
                error,
                tolerance: check.tolerance,
                pass: error <= check.tolerance,
                note: format!(
                    "max over {count} rows of {}{}",
                    path.display(),
                    if check.relative {
                        ", relative to the largest |reference|"
                    } else {
                        ""
                    }
                ),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn results() -> RunResults {
        let mut t = Table::new(&["time", "s11"]);
        t.push(vec![0.0, 0.0]);
        t.push(vec![1.0, 10.0]);
        t.push(vec![2.0, 5.0]);
        RunResults {
            history: t,
            onset: None,
            scalars: [("energy".to_string(), 3.0)].into_iter().collect(),
        }
    }

    fn check(at: At, reference: Reference) -> Check {
        Check {
            name: "c".into(),
            quantity: "s11".into(),
            at,
            reference,
            tolerance: 1e-12,
            relative: true,
            level: None,
            compare: Compare::Equal,
        }
    }

    #[test]
    fn evaluate_works() {
        let r = results();
        let none = |_: &str, _: &str, _: &Row| Err("none".to_string());
        assert!(evaluate(&check(At::End, Reference::Value(5.0)), &r, &none).pass);
        assert!(evaluate(&check(At::Max, Reference::Value(10.0)), &r, &none).pass);
        assert!(evaluate(&check(At::Time(0.5), Reference::Value(5.0)), &r, &none).pass);
        let twice = |_: &str, _: &str, row: &Row| Ok(2.0 * row["time"] + 1.0);
        assert!(evaluate(&check(At::End, Reference::Formula("f".into())), &r, &twice).pass);
        let mut c = check(At::End, Reference::Value(3.0));
        c.quantity = "energy".into();
        assert!(evaluate(&c, &r, &none).pass);
        let table = Reference::Table {
            path: "x".into(),
            rows: vec![vec![0.5, 5.0], vec![1.5, 7.5]],
            x_column: 0,
            y_column: 1,
            x: "time".into(),
            x_max: None,
            y_scale: 1.0,
        };
        let o = evaluate(&check(At::End, table), &r, &none);
        assert!(o.pass, "{o:?}");
    }

    #[test]
    fn evaluate_handles_errors() {
        let r = results();
        let none = |_: &str, _: &str, _: &Row| Err("none".to_string());
        let o = evaluate(&check(At::End, Reference::Value(5.1)), &r, &none);
        assert!(!o.pass);
        assert!((o.error - 0.1 / 5.1).abs() < 1e-12);
        assert!(!evaluate(&check(At::Onset, Reference::Value(1.0)), &r, &none).pass);
        let mut c = check(At::End, Reference::Value(1.0));
        c.quantity = "nope".into();
        let o = evaluate(&c, &r, &none);
        assert!(!o.pass && o.note.contains("not produced"));
        assert!(!evaluate(&check(At::End, Reference::Formula("f".into())), &r, &none).pass);
    }
}
