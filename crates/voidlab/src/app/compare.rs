//! `voidlab compare OLD NEW`: compares two result trees number by number.
//!
//! A refactor that must not change results is checked by running `voidlab verify` before
//! and after it and comparing the trees (`scripts/compare-commits` does both). Every CSV
//! cell and every JSON number of the same file are compared:
//!
//! ```text
//! a ≈ b  ⇔  |a − b| ≤ tolerance · max(|a|, |b|)      (both non-finite: equal if the same)
//! ```
//!
//! Timings (`wall_seconds`, `compute_seconds`) are skipped, and so are plots (their pixels
//! are not results). Files present in only one tree are listed.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde_json::Value;

/// JSON keys that hold timings, not results.
pub const TIMING_KEYS: [&str; 2] = ["wall_seconds", "compute_seconds"];

/// Whether a JSON key holds a timing: one of [`TIMING_KEYS`], or a study scalar derived from
/// one (`finest_change_wall_seconds`, `coarsest_over_finest_wall_seconds`, ...).
pub fn is_timing_key(key: &str) -> bool {
    TIMING_KEYS
        .iter()
        .any(|t| key == *t || key.ends_with(&format!("_{t}")))
}

/// The largest difference found in one file.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The file, relative to the trees.
    pub file: PathBuf,
    /// Where: `row r, column c` (CSV) or the JSON path.
    pub place: String,
    /// The old value.
    pub old: String,
    /// The new value.
    pub new: String,
    /// Relative difference (∞ for a changed text or structure).
    pub relative: f64,
    /// Numbers that differ beyond the tolerance in this file.
    pub count: usize,
}

/// The result of a comparison.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Comparison {
    /// Files compared.
    pub files: usize,
    /// Numbers compared.
    pub numbers: usize,
    /// Files only in the old tree.
    pub only_old: Vec<PathBuf>,
    /// Files only in the new tree.
    pub only_new: Vec<PathBuf>,
    /// Files that differ, with their largest difference.
    pub differences: Vec<Difference>,
}

impl Comparison {
    /// True if the trees hold the same files and every number agrees.
    pub fn identical(&self) -> bool {
        self.only_old.is_empty() && self.only_new.is_empty() && self.differences.is_empty()
    }
}

fn files(root: &Path) -> std::io::Result<BTreeSet<PathBuf>> {
    let mut out = BTreeSet::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("csv" | "json" | "xml")
            ) {
                out.insert(p.strip_prefix(root).unwrap_or(&p).to_path_buf());
            }
        }
    }
    Ok(out)
}

fn relative(a: f64, b: f64) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        0.0
    } else if !(a.is_finite() && b.is_finite()) {
        f64::INFINITY
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// Accumulates the differences of one file.
struct Tally<'a> {
    tolerance: f64,
    numbers: usize,
    worst: Option<(String, String, String, f64)>,
    count: usize,
    file: &'a Path,
}

impl Tally<'_> {
    fn number(&mut self, place: impl FnOnce() -> String, a: f64, b: f64) {
        self.numbers += 1;
        let r = relative(a, b);
        self.record(place, &a.to_string(), &b.to_string(), r);
    }

    fn record(&mut self, place: impl FnOnce() -> String, a: &str, b: &str, r: f64) {
        if r > self.tolerance {
            self.count += 1;
            if self.worst.as_ref().is_none_or(|w| r > w.3) {
                self.worst = Some((place(), a.to_string(), b.to_string(), r));
            }
        }
    }

    fn finish(self) -> (usize, Option<Difference>) {
        let file = self.file.to_path_buf();
        let count = self.count;
        (
            self.numbers,
            self.worst.map(|(place, old, new, relative)| Difference {
                file,
                place,
                old,
                new,
                relative,
                count,
            }),
        )
    }
}

fn compare_csv(a: &str, b: &str, t: &mut Tally<'_>) {
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    if la.len() != lb.len() {
        t.record(
            || "row count".into(),
            &la.len().to_string(),
            &lb.len().to_string(),
            f64::INFINITY,
        );
    }
    for (r, (x, y)) in la.iter().zip(&lb).enumerate() {
        let (cx, cy): (Vec<&str>, Vec<&str>) = (x.split(',').collect(), y.split(',').collect());
        if cx.len() != cy.len() {
            t.record(|| format!("row {r}"), x, y, f64::INFINITY);
            continue;
        }
        for (c, (u, v)) in cx.iter().zip(&cy).enumerate() {
            match (u.parse::<f64>(), v.parse::<f64>()) {
                (Ok(p), Ok(q)) => t.number(|| format!("row {r}, column {c}"), p, q),
                _ if u == v => {}
                _ => t.record(|| format!("row {r}, column {c}"), u, v, f64::INFINITY),
            }
        }
    }
}

fn compare_json(a: &Value, b: &Value, path: &str, t: &mut Tally<'_>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            for k in keys {
                if is_timing_key(k) {
                    continue;
                }
                let p = format!("{path}.{k}");
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => compare_json(u, v, &p, t),
                    (u, v) => t.record(
                        || p.clone(),
                        &format!("{u:?}"),
                        &format!("{v:?}"),
                        f64::INFINITY,
                    ),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                compare_json(u, v, &format!("{path}[{i}]"), t);
            }
        }
        (Value::Number(x), Value::Number(y)) => t.number(
            || path.to_string(),
            x.as_f64().unwrap_or(f64::NAN),
            y.as_f64().unwrap_or(f64::NAN),
        ),
        (x, y) if x == y => {}
        (x, y) => t.record(
            || path.to_string(),
            &x.to_string(),
            &y.to_string(),
            f64::INFINITY,
        ),
    }
}

/// Compares the result trees `old` and `new` within a relative `tolerance`.
pub fn compare(old: &Path, new: &Path, tolerance: f64) -> std::io::Result<Comparison> {
    let (fa, fb) = (files(old)?, files(new)?);
    let mut c = Comparison {
        only_old: fa.difference(&fb).cloned().collect(),
        only_new: fb.difference(&fa).cloned().collect(),
        ..Default::default()
    };
    for f in fa.intersection(&fb) {
        let (a, b) = (
            std::fs::read_to_string(old.join(f))?,
            std::fs::read_to_string(new.join(f))?,
        );
        let mut t = Tally {
            tolerance,
            numbers: 0,
            worst: None,
            count: 0,
            file: f,
        };
        match f.extension().and_then(|e| e.to_str()) {
            Some("json") => match (
                serde_json::from_str::<Value>(&a),
                serde_json::from_str::<Value>(&b),
            ) {
                (Ok(x), Ok(y)) => compare_json(&x, &y, "", &mut t),
                _ => t.record(|| "file".into(), "unreadable", "unreadable", f64::INFINITY),
            },
            // JUnit reports carry timings throughout; they are compared by their verdicts
            Some("xml") => {
                let verdicts =
                    |s: &str| s.matches("<failure").count() + s.matches("<error").count();
                if verdicts(&a) != verdicts(&b) {
                    t.record(
                        || "failures and errors".into(),
                        &verdicts(&a).to_string(),
                        &verdicts(&b).to_string(),
                        f64::INFINITY,
                    );
                }
            }
            _ => compare_csv(&a, &b, &mut t),
        }
        let (n, d) = t.finish();
        c.files += 1;
        c.numbers += n;
        c.differences.extend(d);
    }
    Ok(c)
}

/// The comparison as text: one line per differing file, then the totals.
pub fn format(c: &Comparison, tolerance: f64) -> String {
    let mut s = String::new();
    for f in &c.only_old {
        s.push_str(&format!("only in the old tree: {}\n", f.display()));
    }
    for f in &c.only_new {
        s.push_str(&format!("only in the new tree: {}\n", f.display()));
    }
    for d in &c.differences {
        s.push_str(&format!(
            "{}: {} numbers differ; largest at {}: {} -> {} (relative {:.3e})\n",
            d.file.display(),
            d.count,
            d.place,
            d.old,
            d.new,
            d.relative
        ));
    }
    s.push_str(&format!(
        "{} files, {} numbers compared: {} (relative tolerance {tolerance:e})\n",
        c.files,
        c.numbers,
        if c.identical() {
            "identical".to_string()
        } else {
            format!(
                "{} files differ",
                c.differences.len() + c.only_old.len() + c.only_new.len()
            )
        }
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_works() {
        let d = std::env::temp_dir().join(format!("voidlab-compare-{}", std::process::id()));
        let (a, b) = (d.join("a"), d.join("b"));
        for (dir, x, t) in [(&a, "1.0", 0.5), (&b, "1.0000000000001", 0.7)] {
            std::fs::create_dir_all(dir.join("case")).unwrap();
            std::fs::write(dir.join("case/h.csv"), format!("time,s11\n0.0,{x}\n")).unwrap();
            std::fs::write(
                dir.join("case/summary.json"),
                format!("{{\"wall_seconds\": {t}, \"study\": {{\"finest_change_wall_seconds\": {t}}}, \"v\": [1, 2.5]}}"),
            )
            .unwrap();
        }
        let c = compare(&a, &b, 1e-12).unwrap();
        assert!(c.identical(), "{}", format(&c, 1e-12));
        assert_eq!((c.files, c.numbers), (2, 4));
        let c = compare(&a, &b, 1e-15).unwrap();
        assert_eq!(c.differences.len(), 1);
        assert!(format(&c, 1e-15).contains("row 1, column 1"));
        std::fs::write(b.join("case/extra.csv"), "x\n1\n").unwrap();
        std::fs::write(
            b.join("case/summary.json"),
            "{\"study\": {\"finest_change_wall_seconds\": 9}, \"v\": [1, 3]}",
        )
        .unwrap();
        let c = compare(&a, &b, 1e-12).unwrap();
        assert_eq!(c.only_new, vec![PathBuf::from("case/extra.csv")]);
        assert_eq!(c.differences[0].place, ".v[1]");
        let _ = std::fs::remove_dir_all(&d);
        assert!(is_timing_key("coarsest_over_finest_wall_seconds"));
        assert!(!is_timing_key("wall_seconds_total") && !is_timing_key("seconds"));
    }
}
