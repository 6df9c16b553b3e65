//! Evaluation of `[[check]]` entries against the results of a run.
//!
//! ```text
//! value     = quantity at `at` (end | max | min | onset | time, interpolated linearly)
//! reference = number | closed form evaluated on the same row | table interpolated in x
//! error     = |value − reference| / |reference|  (or absolute),   pass ⇔ error ≤ tolerance
//! ```
//!
//! A point run's history is not kept in memory: a [`CheckStream`] sees each history row once,
//! as the run makes it, and keeps only what its checks need (the last row, a running extreme,
//! the rows around a time, the reference rows still unmatched). Kinds whose results are a few
//! rows (maps, MPM levels) evaluate a check on one row with [`evaluate_row`].
//!
//! A check passes only if its value, its reference and its error are all finite and the error
//! is within the tolerance. Anything else (a NaN anywhere in a compared series, a quantity the
//! run did not produce, a relative error against a zero reference) is a FAIL that says why.

use std::collections::BTreeMap;

use serde_json::json;

use crate::case::{At, Check, CheckGroup, Compare, Reference};
use crate::report::json_number;

/// One row of named values (a history row, the onset, or summary scalars).
pub type Row = BTreeMap<String, f64>;

/// A closed-form reference: `formula(name, quantity, row)`.
pub type FormulaFn<'a> = dyn Fn(&str, &str, &Row) -> Result<f64, String> + 'a;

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
    /// Explanation when the check failed or could not be evaluated, or for table references.
    pub note: String,
    /// Reference check or solver residual (the verify table shows them apart).
    pub group: CheckGroup,
    /// The independent reference the check compares with (`source` in the case file).
    pub source: String,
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
            "group": self.group.name(),
            "source": self.source,
        })
    }

    /// A failing outcome of `check` that says why it could not be evaluated.
    pub fn failed(check: &Check, note: impl Into<String>) -> Self {
        Self {
            name: check.name.clone(),
            quantity: check.quantity.clone(),
            value: f64::NAN,
            reference: f64::NAN,
            error: f64::NAN,
            tolerance: check.tolerance,
            pass: false,
            note: note.into(),
            group: check.group,
            source: check.source.clone(),
        }
    }
}

/// The error of `value` against `reference` as `check` measures it (finite inputs give a
/// finite result, except a relative error against a zero reference, which is undefined: NaN).
fn measure(check: &Check, value: f64, reference: f64) -> f64 {
    let d = match check.compare {
        Compare::Equal => (value - reference).abs(),
        Compare::AtMost => (value - reference).max(0.0),
        Compare::AtLeast => (reference - value).max(0.0),
    };
    if !check.relative {
        d
    } else if reference == 0.0 {
        // undefined, even for a value of exactly 0: the check cannot say how close it is
        f64::NAN
    } else {
        d / reference.abs()
    }
}

/// The verdict on finished numbers: PASS only if all three are finite and the error is within
/// the tolerance; otherwise the note says which number is not finite.
fn verdict(check: &Check, value: f64, reference: f64, error: f64, note: String) -> CheckOutcome {
    let why = if !value.is_finite() {
        Some(format!("the value is not finite ({value})"))
    } else if !reference.is_finite() {
        Some(format!("the reference is not finite ({reference})"))
    } else if check.relative && reference == 0.0 {
        Some("a relative error against a zero reference is undefined; use relative = false".into())
    } else if !error.is_finite() {
        Some(format!("the error is not finite ({error})"))
    } else {
        None
    };
    let pass = why.is_none() && error <= check.tolerance;
    let note = match why {
        Some(w) if note.is_empty() => w,
        Some(w) => format!("{w}; {note}"),
        None => note,
    };
    CheckOutcome {
        name: check.name.clone(),
        quantity: check.quantity.clone(),
        value,
        reference,
        error,
        tolerance: check.tolerance,
        pass,
        note,
        group: check.group,
        source: check.source.clone(),
    }
}

/// Evaluates a check whose reference is a number or a formula on the row it reads.
pub fn evaluate_row(check: &Check, row: &Row, formula: &FormulaFn<'_>) -> CheckOutcome {
    let Some(&value) = row.get(&check.quantity) else {
        return CheckOutcome::failed(
            check,
            format!("quantity `{}` is not produced by this run", check.quantity),
        );
    };
    let reference = match &check.reference {
        Reference::Value(v) => *v,
        Reference::Formula(f) => match formula(f, &check.quantity, row) {
            Ok(v) => v,
            Err(e) => return CheckOutcome::failed(check, format!("formula {f}: {e}")),
        },
        Reference::Table { .. } => {
            return CheckOutcome::failed(check, "a table reference needs the run's history")
        }
    };
    verdict(
        check,
        value,
        reference,
        measure(check, value, reference),
        String::new(),
    )
}

/// `f64` ordered by `total_cmp`, as a map key.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Key(f64);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Relative slack by which a requested abscissa may lie outside the run (a reference written
/// 0.080000000000001 for the run's last 0.08 snaps to the end).
const SNAP: f64 = 1e-9;

/// The first non-finite cell of a compared column.
#[derive(Debug, Clone, Copy)]
struct NonFinite {
    row: usize,
    time: f64,
    column: usize,
    value: f64,
}

/// A table reference matched against the history as it streams: each reference abscissa is
/// interpolated in the first history segment that brackets it.
#[derive(Debug, Clone)]
struct TableMatch {
    x: usize,
    y: usize,
    /// The reference points (abscissa, scaled value), selected by `x_max`.
    points: Vec<(f64, f64)>,
    /// Interpolated history value of each reference point, once matched.
    matched: Vec<Option<f64>>,
    /// Unmatched points by abscissa.
    pending: BTreeMap<Key, Vec<usize>>,
    /// (x, y) of the previous row.
    prev: Option<(f64, f64)>,
    first: Option<(f64, f64)>,
    x_range: (f64, f64),
}

impl TableMatch {
    fn new(x: usize, y: usize, points: Vec<(f64, f64)>) -> Self {
        let mut pending: BTreeMap<Key, Vec<usize>> = BTreeMap::new();
        for (i, p) in points.iter().enumerate() {
            pending.entry(Key(p.0)).or_default().push(i);
        }
        Self {
            x,
            y,
            matched: vec![None; points.len()],
            points,
            pending,
            prev: None,
            first: None,
            x_range: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    fn observe(&mut self, xb: f64, yb: f64) {
        self.x_range = (self.x_range.0.min(xb), self.x_range.1.max(xb));
        let (xa, ya) = match self.prev {
            Some(p) => p,
            None => {
                self.first = Some((xb, yb));
                (xb, yb)
            }
        };
        self.prev = Some((xb, yb));
        if self.pending.is_empty() {
            return;
        }
        let (lo, hi) = if xa <= xb { (xa, xb) } else { (xb, xa) };
        let keys: Vec<Key> = self
            .pending
            .range(Key(lo)..=Key(hi))
            .map(|(k, _)| *k)
            .collect();
        for k in keys {
            let x = k.0;
            let v = if xa == xb {
                yb
            } else {
                ya + (x - xa) / (xb - xa) * (yb - ya)
            };
            for i in self.pending.remove(&k).unwrap_or_default() {
                self.matched[i] = Some(v);
            }
        }
    }

    /// Reference points just outside the run's abscissa range snap to its ends.
    fn snap_ends(&mut self) {
        let (lo, hi) = self.x_range;
        let slack = SNAP * (hi - lo).abs();
        let ends = [self.first, self.prev];
        for (i, p) in self.points.iter().enumerate() {
            if self.matched[i].is_some() {
                continue;
            }
            for (xe, ye) in ends.into_iter().flatten() {
                if (p.0 - xe).abs() <= slack {
                    self.matched[i] = Some(ye);
                    break;
                }
            }
        }
    }
}

/// What one check keeps while the history streams.
#[derive(Debug, Clone)]
enum Accumulator {
    /// Reads the last row or the onset: nothing to keep.
    Final,
    /// The running extreme of a column.
    Extreme {
        column: usize,
        max: bool,
        best: Option<(f64, Vec<f64>)>,
    },
    /// The row interpolated at a time.
    Time {
        t: f64,
        prev: Option<Vec<f64>>,
        found: Option<Vec<f64>>,
        first: Option<Vec<f64>>,
    },
    /// A table reference.
    Table(Box<TableMatch>),
    /// A column the history does not have (validation prevents it; kept as a failure).
    Missing(String),
}

/// Streaming evaluation of a point run's checks: [`Self::observe`] each history row in order,
/// then [`Self::finish`].
#[derive(Debug, Clone)]
pub struct CheckStream<'a> {
    checks: &'a [Check],
    columns: Vec<String>,
    time_column: Option<usize>,
    accumulators: Vec<Accumulator>,
    /// The compared columns' first non-finite cell, per check.
    non_finite: Vec<Option<NonFinite>>,
    /// Columns whose finiteness each check depends on.
    watched: Vec<Vec<usize>>,
    last: Option<Vec<f64>>,
    rows: usize,
    time_slack: f64,
}

impl<'a> CheckStream<'a> {
    /// A stream for `checks` over history rows with these `columns`; `time_span` is the path's
    /// duration (times within 1e-9 of it outside the run snap to its ends).
    pub fn new<S: AsRef<str>>(checks: &'a [Check], columns: &[S], time_span: f64) -> Self {
        let columns: Vec<String> = columns.iter().map(|c| c.as_ref().to_string()).collect();
        let index = |name: &str| columns.iter().position(|c| c == name);
        let time_column = index("time");
        let mut watched = Vec::with_capacity(checks.len());
        let accumulators = checks
            .iter()
            .map(|c| {
                let mut w = Vec::new();
                let acc = match (&c.reference, c.at) {
                    (
                        Reference::Table {
                            rows,
                            x_column,
                            y_column,
                            x,
                            x_max,
                            y_scale,
                            ..
                        },
                        _,
                    ) => match (index(x), index(&c.quantity)) {
                        (Some(xi), Some(yi)) => {
                            w.extend([xi, yi]);
                            let points = rows
                                .iter()
                                .map(|r| (r[*x_column], r[*y_column] * y_scale))
                                .filter(|(xr, _)| x_max.is_none_or(|m| *xr <= m))
                                .collect();
                            Accumulator::Table(Box::new(TableMatch::new(xi, yi, points)))
                        }
                        _ => Accumulator::Missing(format!(
                            "`{x}` or `{}` is not a history column",
                            c.quantity
                        )),
                    },
                    (_, At::Max | At::Min) => match index(&c.quantity) {
                        Some(column) => {
                            w.push(column);
                            Accumulator::Extreme {
                                column,
                                max: c.at == At::Max,
                                best: None,
                            }
                        }
                        None => Accumulator::Missing(format!(
                            "`at = max/min` needs a history column; `{}` is not one",
                            c.quantity
                        )),
                    },
                    (_, At::Time(t)) => Accumulator::Time {
                        t,
                        prev: None,
                        found: None,
                        first: None,
                    },
                    (_, At::End | At::Onset) => Accumulator::Final,
                };
                watched.push(w);
                acc
            })
            .collect();
        Self {
            checks,
            non_finite: vec![None; checks.len()],
            watched,
            columns,
            time_column,
            accumulators,
            last: None,
            rows: 0,
            time_slack: SNAP * time_span.abs(),
        }
    }

    /// Sees the next history row (values in the order of the columns).
    pub fn observe(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.columns.len());
        let t = self.time_column.map(|i| row[i]);
        for (k, acc) in self.accumulators.iter_mut().enumerate() {
            if self.non_finite[k].is_none() {
                if let Some(&column) = self.watched[k].iter().find(|&&c| !row[c].is_finite()) {
                    self.non_finite[k] = Some(NonFinite {
                        row: self.rows,
                        time: t.unwrap_or(f64::NAN),
                        column,
                        value: row[column],
                    });
                }
            }
            match acc {
                Accumulator::Final | Accumulator::Missing(_) => {}
                Accumulator::Extreme { column, max, best } => {
                    let v = row[*column];
                    let better = match best {
                        None => true,
                        Some((b, _)) => {
                            if *max {
                                v > *b
                            } else {
                                v < *b
                            }
                        }
                    };
                    if better && v.is_finite() {
                        *best = Some((v, row.to_vec()));
                    }
                }
                Accumulator::Time {
                    t: target,
                    prev,
                    found,
                    first,
                } => {
                    let (Some(tb), None) = (t, found.as_ref()) else {
                        continue;
                    };
                    if first.is_none() {
                        *first = Some(row.to_vec());
                    }
                    let ti = self.time_column.expect("a time value implies the column");
                    match prev.as_ref() {
                        None if tb == *target => *found = Some(row.to_vec()),
                        Some(p) if p[ti] <= *target && *target <= tb => {
                            let ta = p[ti];
                            let u = if tb == ta {
                                1.0
                            } else {
                                (*target - ta) / (tb - ta)
                            };
                            *found =
                                Some(p.iter().zip(row).map(|(a, b)| a + u * (b - a)).collect());
                        }
                        _ => {}
                    }
                    match prev {
                        Some(p) => p.copy_from_slice(row),
                        None => *prev = Some(row.to_vec()),
                    }
                }
                Accumulator::Table(m) => m.observe(row[m.x], row[m.y]),
            }
        }
        match &mut self.last {
            Some(l) => l.copy_from_slice(row),
            None => self.last = Some(row.to_vec()),
        }
        self.rows += 1;
    }

    fn named(&self, values: &[f64], scalars: &Row) -> Row {
        let mut row: Row = self
            .columns
            .iter()
            .cloned()
            .zip(values.iter().copied())
            .collect();
        for (k, v) in scalars {
            row.entry(k.clone()).or_insert(*v);
        }
        row
    }

    /// The outcomes, given the located onset (a row with the history's columns and its
    /// extras) and the run's scalars.
    pub fn finish(
        self,
        onset: Option<&Row>,
        scalars: &Row,
        formula: &FormulaFn<'_>,
    ) -> Vec<CheckOutcome> {
        let mut out = Vec::with_capacity(self.checks.len());
        for (k, (check, acc)) in self.checks.iter().zip(&self.accumulators).enumerate() {
            if let Some(bad) = self.non_finite[k] {
                out.push(CheckOutcome::failed(
                    check,
                    format!(
                        "`{}` is not finite ({}) in history row {} (time {}): a compared series must be finite throughout",
                        self.columns[bad.column],
                        bad.value,
                        bad.row,
                        bad.time
                    ),
                ));
                continue;
            }
            let Some(last) = &self.last else {
                out.push(CheckOutcome::failed(check, "the run has no rows"));
                continue;
            };
            let row = match acc {
                Accumulator::Missing(why) => {
                    out.push(CheckOutcome::failed(check, why.clone()));
                    continue;
                }
                Accumulator::Table(m) => {
                    out.push(self.finish_table(check, m));
                    continue;
                }
                Accumulator::Final => match check.at {
                    At::Onset => match onset {
                        Some(o) => {
                            let mut r = o.clone();
                            for (k, v) in scalars {
                                r.entry(k.clone()).or_insert(*v);
                            }
                            r
                        }
                        None => {
                            out.push(CheckOutcome::failed(check, "no onset occurred in this run"));
                            continue;
                        }
                    },
                    _ => self.named(last, scalars),
                },
                Accumulator::Extreme { best, .. } => match best {
                    Some((_, r)) => self.named(r, scalars),
                    None => {
                        out.push(CheckOutcome::failed(
                            check,
                            "the column has no finite value",
                        ));
                        continue;
                    }
                },
                Accumulator::Time {
                    t, found, first, ..
                } => {
                    let ti = self.time_column;
                    let snapped = ti.and_then(|ti| {
                        [first.as_ref(), Some(last)]
                            .into_iter()
                            .flatten()
                            .find(|r| (r[ti] - t).abs() <= self.time_slack)
                    });
                    match found.as_ref().or(snapped) {
                        Some(r) => self.named(r, scalars),
                        None => {
                            let end = ti.map_or(f64::NAN, |ti| last[ti]);
                            out.push(CheckOutcome::failed(
                                check,
                                format!("time {t} is outside the run, which ended at time {end}"),
                            ));
                            continue;
                        }
                    }
                }
            };
            out.push(evaluate_row(check, &row, formula));
        }
        out
    }

    fn finish_table(&self, check: &Check, m: &TableMatch) -> CheckOutcome {
        let Reference::Table { path, .. } = &check.reference else {
            unreachable!("a table accumulator belongs to a table reference")
        };
        let mut m = m.clone();
        m.snap_ends();
        if m.points.is_empty() {
            return CheckOutcome::failed(check, "no reference row selected");
        }
        if let Some(i) = m.matched.iter().position(Option::is_none) {
            return CheckOutcome::failed(
                check,
                format!(
                    "{} = {} of {} is outside the run",
                    self.columns[m.x],
                    m.points[i].0,
                    path.display()
                ),
            );
        }
        let (mut worst, mut worst_v, mut worst_r, mut scale) = (0.0f64, f64::NAN, f64::NAN, 0.0f64);
        for (i, (p, v)) in m.points.iter().zip(&m.matched).enumerate() {
            let v = v.expect("every point matched");
            scale = scale.max(p.1.abs());
            let e = (v - p.1).abs();
            if i == 0 || e > worst || !e.is_finite() {
                worst = e;
                worst_v = v;
                worst_r = p.1;
            }
        }
        let error = if check.relative { worst / scale } else { worst };
        let note = format!(
            "max over {} rows of {}{}",
            m.points.len(),
            path.display(),
            if check.relative {
                ", relative to the largest |reference|"
            } else {
                ""
            }
        );
        let mut o = verdict(check, worst_v, worst_r, error, note);
        if check.relative && scale == 0.0 {
            o.pass = false;
            o.note = "every reference value is zero, so a relative error is undefined; use relative = false".into();
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLUMNS: [&str; 2] = ["time", "s11"];
    const ROWS: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 10.0], [2.0, 5.0]];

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
            group: CheckGroup::Reference,
            source: String::new(),
            kind: Default::default(),
        }
    }

    fn run(checks: &[Check], rows: &[[f64; 2]]) -> Vec<CheckOutcome> {
        let none = |_: &str, _: &str, _: &Row| Err("none".to_string());
        let twice = |name: &str, _: &str, row: &Row| {
            if name == "f" {
                Ok(2.0 * row["time"] + 1.0)
            } else {
                none(name, "", row)
            }
        };
        let mut s = CheckStream::new(checks, &COLUMNS, 2.0);
        for r in rows {
            s.observe(r);
        }
        let scalars: Row = [("energy".to_string(), 3.0)].into_iter().collect();
        s.finish(None, &scalars, &twice)
    }

    fn table(rows: Vec<Vec<f64>>) -> Reference {
        Reference::Table {
            path: "x".into(),
            rows,
            x_column: 0,
            y_column: 1,
            x: "time".into(),
            x_max: None,
            y_scale: 1.0,
        }
    }

    #[test]
    fn check_stream_works() {
        let mut energy = check(At::End, Reference::Value(3.0));
        energy.quantity = "energy".into();
        let checks = [
            check(At::End, Reference::Value(5.0)),
            check(At::Max, Reference::Value(10.0)),
            check(At::Min, Reference::Value(0.0)),
            check(At::Time(0.5), Reference::Value(5.0)),
            check(At::End, Reference::Formula("f".into())),
            energy,
            check(At::End, table(vec![vec![0.5, 5.0], vec![1.5, 7.5]])),
            // just past the end, by round-off: snaps to the last row
            check(At::Time(2.0 + 1e-12), Reference::Value(5.0)),
        ];
        let mut min = checks[2].clone();
        min.relative = false;
        let mut checks = checks.to_vec();
        checks[2] = min;
        for o in run(&checks, &ROWS) {
            assert!(o.pass, "{o:?}");
        }
    }

    #[test]
    fn check_stream_handles_errors() {
        let o = run(&[check(At::End, Reference::Value(5.1))], &ROWS);
        assert!(!o[0].pass);
        assert!((o[0].error - 0.1 / 5.1).abs() < 1e-12);
        let o = run(&[check(At::Onset, Reference::Value(1.0))], &ROWS);
        assert!(!o[0].pass && o[0].note.contains("no onset"));
        let mut c = check(At::End, Reference::Value(1.0));
        c.quantity = "nope".into();
        let o = run(&[c], &ROWS);
        assert!(!o[0].pass && o[0].note.contains("not produced"));
        let o = run(&[check(At::End, Reference::Formula("g".into()))], &ROWS);
        assert!(!o[0].pass && o[0].note.contains("formula g"));
        let o = run(&[check(At::Time(3.0), Reference::Value(1.0))], &ROWS);
        assert!(!o[0].pass && o[0].note.contains("outside the run"), "{o:?}");
        // a relative check against a zero reference is never a pass
        let o = run(&[check(At::Min, Reference::Value(0.0))], &[[0.0, 1e-30]]);
        assert!(!o[0].pass && o[0].note.contains("zero reference"), "{o:?}");
    }

    #[test]
    fn non_finite_values_fail() {
        // A NaN mid-run in a compared series fails the table check even where the
        // reference rows would not look (the old running maximum skipped it).
        let nan_rows = [[0.0, 0.0], [1.0, f64::NAN], [2.0, 5.0]];
        let t = check(At::End, table(vec![vec![0.0, 0.0], vec![2.0, 5.0]]));
        let o = run(&[t], &nan_rows);
        assert!(!o[0].pass && o[0].note.contains("not finite"), "{o:?}");
        let o = run(&[check(At::Max, Reference::Value(5.0))], &nan_rows);
        assert!(!o[0].pass && o[0].note.contains("not finite"), "{o:?}");
        // a NaN value read at the end is a FAIL, never a PASS
        let o = run(&[check(At::End, Reference::Value(5.0))], &[[0.0, f64::NAN]]);
        assert!(
            !o[0].pass && o[0].note.contains("value is not finite"),
            "{o:?}"
        );
        // an infinite value equal to an infinite reference is not a pass either
        let mut inf = check(At::End, Reference::Value(f64::INFINITY));
        inf.relative = false;
        let o = run(&[inf], &[[0.0, f64::INFINITY]]);
        assert!(!o[0].pass, "{o:?}");
    }

    #[test]
    fn evaluate_row_works() {
        let row: Row = [("a".to_string(), 2.0)].into_iter().collect();
        let none = |_: &str, _: &str, _: &Row| Err("none".to_string());
        let mut c = check(At::End, Reference::Value(2.0));
        c.quantity = "a".into();
        assert!(evaluate_row(&c, &row, &none).pass);
        c.reference = Reference::Value(2.5);
        let o = evaluate_row(&c, &row, &none);
        assert!(!o.pass && (o.error - 0.2).abs() < 1e-15);
    }
}
