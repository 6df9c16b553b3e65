//! `[[check]]` entries: a quantity of the run compared with a reference.
//!
//! ```text
//! error = |value − reference| / |reference|     (relative = true, the default)
//! error = |value − reference|                   (relative = false)
//! CSV:    error = max_i |value(x_i) − y_i| / max_i |y_i|   (or the absolute maximum)
//! pass  ⇔ error ≤ tolerance
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::CaseError;

/// Where in the run a quantity is read.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum AtConfig {
    /// A time (interpolated).
    Time(f64),
    /// `"end"`, `"max"`, `"min"` or `"onset"`.
    Named(String),
}

/// Validated `at`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// The last row.
    End,
    /// The maximum over the run.
    Max,
    /// The minimum over the run.
    Min,
    /// The located onset (bifurcation).
    Onset,
    /// Interpolated at this time.
    Time(f64),
}

/// `[[check]]` as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckConfig {
    /// Name shown in the verify table.
    pub name: String,
    /// A history column (`s11`, `porosity`, …) or a summary quantity (see docs/cases.md).
    pub quantity: String,
    /// Where to read it (default `"end"`).
    pub at: Option<AtConfig>,
    /// Reference: a number.
    pub value: Option<f64>,
    /// Reference: a named closed form (see docs/cases.md).
    pub formula: Option<String>,
    /// Reference: a whitespace- or comma-separated file, e.g. `reference/gtn1982-test1.ref`.
    pub csv: Option<String>,
    /// CSV column (1-based) holding the abscissa (default 1).
    pub x_column: Option<usize>,
    /// CSV column (1-based) holding the reference values.
    pub y_column: Option<usize>,
    /// History column used as abscissa for CSV references (default `"time"`).
    pub x: Option<String>,
    /// Only CSV rows with abscissa ≤ this are compared.
    pub x_max: Option<f64>,
    /// Scale factor applied to the CSV values (e.g. unit conversion; default 1).
    pub y_scale: Option<f64>,
    /// MPM: level index (0 = coarsest; negative counts from the finest, −1 = finest).
    pub level: Option<i64>,
    /// Pass when error ≤ tolerance.
    pub tolerance: f64,
    /// Relative (default) or absolute error.
    pub relative: Option<bool>,
    /// `"equal"` (default), `"at_most"` (pass when value ≤ reference + tolerance) or
    /// `"at_least"` (value ≥ reference − tolerance); one-sided checks measure only the excess.
    pub compare: Option<Compare>,
}

/// How a value is compared with its reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Compare {
    /// |value − reference| ≤ tolerance.
    #[default]
    Equal,
    /// value − reference ≤ tolerance.
    AtMost,
    /// reference − value ≤ tolerance.
    AtLeast,
}

/// A resolved reference.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A number.
    Value(f64),
    /// A named closed form.
    Formula(String),
    /// A table file.
    Table {
        /// Resolved file path.
        path: PathBuf,
        /// Rows of numbers.
        rows: Vec<Vec<f64>>,
        /// 0-based abscissa column.
        x_column: usize,
        /// 0-based value column.
        y_column: usize,
        /// History abscissa.
        x: String,
        /// Upper bound on the abscissa.
        x_max: Option<f64>,
        /// Scale factor on the values.
        y_scale: f64,
    },
}

/// A validated check.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Name.
    pub name: String,
    /// Quantity.
    pub quantity: String,
    /// Where.
    pub at: At,
    /// Against what.
    pub reference: Reference,
    /// Tolerance.
    pub tolerance: f64,
    /// Relative error?
    pub relative: bool,
    /// MPM level.
    pub level: Option<i64>,
    /// Two- or one-sided comparison.
    pub compare: Compare,
}

/// Finds `name` relative to the case file's folder or any of its ancestors, then the
/// working directory (so `reference/x.ref` works from `cases/point/y.toml`).
pub fn resolve_file(case_file: &Path, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    let start = case_file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let start = if start.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        start
    };
    let mut dir = Some(start.as_path());
    while let Some(d) = dir {
        let c = d.join(p);
        if c.exists() {
            return Some(c);
        }
        dir = d.parent();
    }
    let c = std::env::current_dir().ok()?.join(p);
    c.exists().then_some(c)
}

/// Reads a numeric table: whitespace or commas between values, `#` comments, a non-numeric
/// first line (a header) skipped.
pub fn read_table(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let parsed: Result<Vec<f64>, _> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(str::parse::<f64>)
            .collect();
        match parsed {
            Ok(r) => rows.push(r),
            Err(_) if rows.is_empty() => continue,
            Err(e) => return Err(format!("line {}: {e}", i + 1)),
        }
    }
    if rows.is_empty() {
        return Err("no numeric rows".into());
    }
    Ok(rows)
}

impl CheckConfig {
    /// Validates the entry (index `i` in the file) and loads a CSV reference.
    pub fn build(
        &self,
        file: &Path,
        i: usize,
        known_formula: &dyn Fn(&str) -> bool,
    ) -> Result<Check, CaseError> {
        self.build_with(file, i, known_formula, &mut TableCache::new())
    }

    /// [`CheckConfig::build`] with a cache, so that checks sharing a reference file read it once.
    pub fn build_with(
        &self,
        file: &Path,
        i: usize,
        known_formula: &dyn Fn(&str) -> bool,
        cache: &mut TableCache,
    ) -> Result<Check, CaseError> {
        let key = |k: &str| format!("check[{i}].{k}");
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(CaseError::key(
                file,
                key("tolerance"),
                format!("{} is outside the allowed range [0, inf)", self.tolerance),
            ));
        }
        let at = match &self.at {
            None => At::End,
            Some(AtConfig::Time(t)) if t.is_finite() => At::Time(*t),
            Some(AtConfig::Time(t)) => return Err(CaseError::key(file, key("at"), format!("{t} is not a finite time"))),
            Some(AtConfig::Named(s)) => match s.as_str() {
                "end" => At::End,
                "max" => At::Max,
                "min" => At::Min,
                "onset" => At::Onset,
                other => {
                    return Err(CaseError::key(file, key("at"), format!("\"{other}\" is not allowed; use a time, \"end\", \"max\", \"min\" or \"onset\"")))
                }
            },
        };
        let given = [
            self.value.is_some(),
            self.formula.is_some(),
            self.csv.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count();
        if given != 1 {
            return Err(CaseError::key(
                file,
                format!("check[{i}]"),
                format!("needs exactly one reference of `value`, `formula`, `csv`; found {given}"),
            ));
        }
        let csv_only = [
            ("x_column", self.x_column.is_some()),
            ("y_column", self.y_column.is_some()),
            ("x", self.x.is_some()),
            ("x_max", self.x_max.is_some()),
            ("y_scale", self.y_scale.is_some()),
        ];
        if self.csv.is_none() {
            if let Some((k, _)) = csv_only.iter().find(|(_, p)| *p) {
                return Err(CaseError::key(
                    file,
                    key(k),
                    "is only used with a `csv` reference",
                ));
            }
        }
        let reference = if let Some(v) = self.value {
            if !v.is_finite() {
                return Err(CaseError::key(file, key("value"), "must be finite"));
            }
            Reference::Value(v)
        } else if let Some(f) = &self.formula {
            if !known_formula(f) {
                return Err(CaseError::key(file, key("formula"), format!("unknown formula \"{f}\"; the available closed forms are listed in docs/cases.md")));
            }
            Reference::Formula(f.clone())
        } else {
            let name = self.csv.as_deref().unwrap_or_default();
            let path = resolve_file(file, name).ok_or_else(|| {
                CaseError::key(file, key("csv"), format!("reference file \"{name}\" not found (looked beside the case file, in its parent folders and the working directory)"))
            })?;
            let rows = match cache.get(&path) {
                Some(rows) => rows.clone(),
                None => {
                    let rows = read_table(&path).map_err(|e| {
                        CaseError::key(
                            file,
                            key("csv"),
                            format!("cannot read {}: {e}", path.display()),
                        )
                    })?;
                    cache.insert(path.clone(), rows.clone());
                    rows
                }
            };
            let width = rows.iter().map(Vec::len).min().unwrap_or(0);
            let x_column = self.x_column.unwrap_or(1);
            let y_column = self.y_column.ok_or_else(|| {
                CaseError::key(
                    file,
                    key("y_column"),
                    "missing; required with `csv` (1-based column index)",
                )
            })?;
            for (k, c) in [("x_column", x_column), ("y_column", y_column)] {
                if c == 0 || c > width {
                    return Err(CaseError::key(
                        file,
                        key(k),
                        format!(
                            "{c} is outside the allowed range [1, {width}] (columns of {})",
                            path.display()
                        ),
                    ));
                }
            }
            let y_scale = self.y_scale.unwrap_or(1.0);
            if !y_scale.is_finite() || y_scale == 0.0 {
                return Err(CaseError::key(
                    file,
                    key("y_scale"),
                    "must be finite and nonzero",
                ));
            }
            Reference::Table {
                path,
                rows,
                x_column: x_column - 1,
                y_column: y_column - 1,
                x: self.x.clone().unwrap_or_else(|| "time".into()),
                x_max: self.x_max,
                y_scale,
            }
        };
        Ok(Check {
            name: self.name.clone(),
            quantity: self.quantity.clone(),
            at,
            reference,
            tolerance: self.tolerance,
            relative: self.relative.unwrap_or(true),
            level: self.level,
            compare: self.compare.unwrap_or_default(),
        })
    }
}

/// Validates every check of a case.
pub fn build_checks(
    file: &Path,
    checks: &[CheckConfig],
    known_formula: &dyn Fn(&str) -> bool,
) -> Result<Vec<Check>, CaseError> {
    let mut cache = TableCache::new();
    checks
        .iter()
        .enumerate()
        .map(|(i, c)| c.build_with(file, i, known_formula, &mut cache))
        .collect()
}

/// Reference tables already read, by resolved path.
pub type TableCache = std::collections::HashMap<PathBuf, Vec<Vec<f64>>>;

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> CheckConfig {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn build_works() {
        let c = parse("name = \"a\"\nquantity = \"s11\"\nvalue = 2\ntolerance = 1e-6\nat = 0.5\n")
            .build(Path::new("c.toml"), 0, &|_| false)
            .unwrap();
        assert_eq!(c.at, At::Time(0.5));
        assert_eq!(c.reference, Reference::Value(2.0));
        assert!(c.relative);
    }

    #[test]
    fn build_handles_errors() {
        let f = Path::new("c.toml");
        let e = parse("name = \"a\"\nquantity = \"s11\"\ntolerance = 1\n")
            .build(f, 3, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check[3]"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\nformula = \"nope\"\ntolerance = 1\n")
            .build(f, 0, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check[0].formula"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\ncsv = \"reference/missing.ref\"\ny_column = 2\ntolerance = 1\n").build(f, 0, &|_| false).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check[0].csv"));
        assert!(e.message.contains("not found"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\nvalue = 1\ntolerance = -1\n")
            .build(f, 0, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check[0].tolerance"));
        let e =
            parse("name = \"a\"\nquantity = \"s11\"\nvalue = 1\nat = \"later\"\ntolerance = 1\n")
                .build(f, 0, &|_| false)
                .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check[0].at"));
    }

    #[test]
    fn read_table_works() {
        let d = std::env::temp_dir().join(format!("voidlab-table-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("t.ref");
        std::fs::write(&p, "# header\nx,y\n0 1\n1, 2.5\n").unwrap();
        assert_eq!(
            read_table(&p).unwrap(),
            vec![vec![0.0, 1.0], vec![1.0, 2.5]]
        );
        std::fs::write(&p, "0 1\n1 zz\n").unwrap();
        assert!(read_table(&p).unwrap_err().contains("line 2"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
