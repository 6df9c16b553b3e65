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
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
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
    /// `"reference"` (default: a comparison with an independent reference) or `"solver"` (a
    /// residual of voidlab's own numerics, shown apart in the verify table).
    pub group: Option<CheckGroup>,
    /// The independent reference, in words (a closed form and its section of docs/theory.md,
    /// a published data set, a self-convergence study, …); listed in reference/README.md.
    pub source: Option<String>,
}

/// What a check's reference is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum CheckGroup {
    /// A comparison with a reference independent of voidlab's code.
    #[default]
    Reference,
    /// A residual of voidlab's own numerics (a balance the solver enforces, an energy
    /// residual): evidence that the solve converged, not that the model is right.
    Solver,
}

impl CheckGroup {
    /// The name used in case files and outputs.
    pub fn name(&self) -> &'static str {
        match self {
            CheckGroup::Reference => "reference",
            CheckGroup::Solver => "solver",
        }
    }
}

/// How a value is compared with its reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema, Default)]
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
    /// Reference check or solver residual.
    pub group: CheckGroup,
    /// The independent reference, in words.
    pub source: String,
    /// Where the quantity comes from, resolved against what the case produces before it runs
    /// ([`validate_checks`]).
    pub kind: QuantityKind,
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
    /// Validates the entry (the `i`-th `[[check]]` of `text`) and loads a CSV reference.
    pub fn build(
        &self,
        file: &Path,
        text: &str,
        i: usize,
        known_formula: &dyn Fn(&str) -> bool,
    ) -> Result<Check, CaseError> {
        self.build_with(file, text, i, known_formula, &mut TableCache::new())
    }

    /// An error about key `k` of this check (the `i`-th of `text`), naming the check and
    /// pointing at the key's line (or the check's, if the key is absent).
    pub fn error(
        &self,
        file: &Path,
        text: &str,
        i: usize,
        k: &str,
        message: impl Into<String>,
    ) -> CaseError {
        CaseError::key(
            file,
            format!("check.{k}"),
            format!("check \"{}\": {}", self.name, message.into()),
        )
        .at_line(check_line(text, i, Some(k)))
    }

    /// Where the check reads its quantity (`at`).
    fn at_point(&self, err: &dyn Fn(&str, String) -> CaseError) -> Result<At, CaseError> {
        Ok(match &self.at {
            None => At::End,
            Some(AtConfig::Time(t)) if t.is_finite() => At::Time(*t),
            Some(AtConfig::Time(t)) => return Err(err("at", format!("{t} is not a finite time"))),
            Some(AtConfig::Named(s)) => match s.as_str() {
                "end" => At::End,
                "max" => At::Max,
                "min" => At::Min,
                "onset" => At::Onset,
                other => {
                    return Err(err("at", format!("\"{other}\" is not allowed; use a time, \"end\", \"max\", \"min\" or \"onset\"")))
                }
            },
        })
    }

    /// A `csv` reference: the file found beside the case (read once per cache), its columns
    /// and scale validated.
    fn table_reference(
        &self,
        file: &Path,
        cache: &mut TableCache,
        err: &dyn Fn(&str, String) -> CaseError,
    ) -> Result<Reference, CaseError> {
        let name = self.csv.as_deref().unwrap_or_default();
        let path = resolve_file(file, name).ok_or_else(|| {
            err("csv", format!("reference file \"{name}\" not found (looked beside the case file, in its parent folders and the working directory)"))
        })?;
        let rows = match cache.get(&path) {
            Some(rows) => rows.clone(),
            None => {
                let rows = read_table(&path)
                    .map_err(|e| err("csv", format!("cannot read {}: {e}", path.display())))?;
                cache.insert(path.clone(), rows.clone());
                rows
            }
        };
        let width = rows.iter().map(Vec::len).min().unwrap_or(0);
        let x_column = self.x_column.unwrap_or(1);
        let y_column = self.y_column.ok_or_else(|| {
            err(
                "y_column",
                "missing; required with `csv` (1-based column index)".into(),
            )
        })?;
        for (k, c) in [("x_column", x_column), ("y_column", y_column)] {
            if c == 0 || c > width {
                return Err(err(
                    k,
                    format!(
                        "{c} is outside the allowed range [1, {width}] (columns of {})",
                        path.display()
                    ),
                ));
            }
        }
        let y_scale = self.y_scale.unwrap_or(1.0);
        if !y_scale.is_finite() || y_scale == 0.0 {
            return Err(err("y_scale", "must be finite and nonzero".into()));
        }
        if let Some(m) = self.x_max {
            if !m.is_finite() {
                return Err(err("x_max", format!("{m} is not finite")));
            }
        }
        let y = y_column - 1;
        if self.relative.unwrap_or(true) && rows.iter().all(|r| r[y] == 0.0) {
            return Err(err(
                "y_column",
                format!("every value of column {y_column} of {} is 0, so a relative error is undefined; set `relative = false`", path.display()),
            ));
        }
        Ok(Reference::Table {
            path,
            rows,
            x_column: x_column - 1,
            y_column: y_column - 1,
            x: self.x.clone().unwrap_or_else(|| "time".into()),
            x_max: self.x_max,
            y_scale,
        })
    }

    /// [`CheckConfig::build`] with a cache, so that checks sharing a reference file read it once.
    pub fn build_with(
        &self,
        file: &Path,
        text: &str,
        i: usize,
        known_formula: &dyn Fn(&str) -> bool,
        cache: &mut TableCache,
    ) -> Result<Check, CaseError> {
        let err = |k: &str, m: String| self.error(file, text, i, k, m);
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(err(
                "tolerance",
                format!("{} is outside the allowed range [0, inf)", self.tolerance),
            ));
        }
        let at = self.at_point(&err)?;
        let given = [
            self.value.is_some(),
            self.formula.is_some(),
            self.csv.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count();
        if given != 1 {
            return Err(err(
                "value",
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
                return Err(err(k, "is only used with a `csv` reference".into()));
            }
        }
        let reference = if let Some(v) = self.value {
            if !v.is_finite() {
                return Err(err("value", "must be finite".into()));
            }
            if v == 0.0 && self.relative.unwrap_or(true) {
                return Err(err(
                    "value",
                    "is 0, and a relative error against a zero reference is undefined; set `relative = false` (an absolute tolerance)".into(),
                ));
            }
            Reference::Value(v)
        } else if let Some(f) = &self.formula {
            if !known_formula(f) {
                return Err(err("formula", format!("unknown formula \"{f}\"; the available closed forms are listed in docs/cases.md")));
            }
            Reference::Formula(f.clone())
        } else {
            self.table_reference(file, cache, &err)?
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
            group: self.group.unwrap_or_default(),
            source: self.source.clone().unwrap_or_default(),
            kind: QuantityKind::Column,
        })
    }
}

/// Validates every check of a case (`text` is the case file, for the lines of errors).
pub fn build_checks(
    file: &Path,
    text: &str,
    checks: &[CheckConfig],
    known_formula: &dyn Fn(&str) -> bool,
) -> Result<Vec<Check>, CaseError> {
    let mut cache = TableCache::new();
    checks
        .iter()
        .enumerate()
        .map(|(i, c)| c.build_with(file, text, i, known_formula, &mut cache))
        .collect()
}

/// The 1-based line of the `i`-th `[[check]]` header of `text` or, when `key` is given and set
/// inside that check, of the key's line.
pub fn check_line(text: &str, i: usize, key: Option<&str>) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let is_header = |l: &str| l.trim_start().starts_with('[');
    let start = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim();
            t.starts_with("[[check]]") || t.starts_with("[[ check ]]")
        })
        .nth(i)?
        .0;
    let found = key.and_then(|k| {
        lines[start + 1..]
            .iter()
            .take_while(|l| !is_header(l))
            .position(|l| {
                l.trim_start()
                    .strip_prefix(k)
                    .is_some_and(|rest| rest.trim_start().starts_with('='))
            })
            .map(|p| start + 1 + p)
    });
    Some(found.unwrap_or(start) + 1)
}

/// Where a quantity comes from, which decides where a check may read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QuantityKind {
    /// A history column: readable at every `at`, and the only kind for `max`/`min` and for
    /// CSV references.
    #[default]
    Column,
    /// A measure of the located onset only (`at = "onset"`).
    OnsetOnly,
    /// A scalar of the whole run: the same at every `at` except `max`/`min`.
    Scalar,
    /// An MPM level field (per level; `level` selects one, else the worst level is reported).
    LevelField,
    /// An MPM study scalar across levels (no `level`).
    StudyScalar,
}

impl QuantityKind {
    fn describe(&self) -> &'static str {
        match self {
            QuantityKind::Column => "history columns",
            QuantityKind::OnsetOnly => "onset measures (at = \"onset\")",
            QuantityKind::Scalar => "run scalars",
            QuantityKind::LevelField => "level fields",
            QuantityKind::StudyScalar => "study scalars",
        }
    }
}

/// The quantities a case produces, known before it runs, against which its checks are
/// validated (so a misspelt quantity is bad input, not a run that ends in "value NaN").
#[derive(Debug, Clone, Default)]
pub struct Quantities {
    /// Every quantity, with where it comes from.
    pub entries: Vec<(String, QuantityKind)>,
    /// Whether the case locates an onset (`at = "onset"` is allowed).
    pub onset: bool,
    /// The time span of the path, for `at = <time>` (None: the kind has no time axis).
    pub time: Option<(f64, f64)>,
    /// The `at` values the kind allows, as written in case files (None: all).
    pub allowed_at: Option<&'static [&'static str]>,
}

impl Quantities {
    /// Adds names of one kind.
    pub fn add<S: AsRef<str>>(&mut self, kind: QuantityKind, names: &[S]) {
        self.entries
            .extend(names.iter().map(|n| (n.as_ref().to_string(), kind)));
    }

    /// The kind of `name`, if the case produces it.
    pub fn kind_of(&self, name: &str) -> Option<QuantityKind> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, k)| *k)
    }

    /// The valid names, grouped by kind, for an error message.
    pub fn listing(&self) -> String {
        let mut parts = Vec::new();
        for kind in [
            QuantityKind::Column,
            QuantityKind::OnsetOnly,
            QuantityKind::Scalar,
            QuantityKind::LevelField,
            QuantityKind::StudyScalar,
        ] {
            let names: Vec<&str> = self
                .entries
                .iter()
                .filter(|(_, k)| *k == kind)
                .map(|(n, _)| n.as_str())
                .collect();
            if names.is_empty() {
                continue;
            }
            if kind == QuantityKind::StudyScalar {
                parts.push(format!(
                    "{}: spread_<field>, finest_change_<field> and coarsest_over_finest_<field> of every level field",
                    kind.describe()
                ));
            } else {
                parts.push(format!("{}: {}", kind.describe(), names.join(", ")));
            }
        }
        parts.join("; ")
    }
}

fn at_name(at: At) -> String {
    match at {
        At::End => "end".into(),
        At::Max => "max".into(),
        At::Min => "min".into(),
        At::Onset => "onset".into(),
        At::Time(t) => format!("{t}"),
    }
}

/// Validates the built checks against what the case produces, before anything runs:
/// the quantity exists for this kind and these effects, `at` fits the quantity and lies inside
/// the path, `level` fits the quantity, and a formula can give this quantity
/// (`formula_supports(formula, quantity)`).
pub fn validate_checks(
    file: &Path,
    text: &str,
    configs: &[CheckConfig],
    checks: &mut [Check],
    quantities: &Quantities,
    formula_supports: &dyn Fn(&str, &str) -> Result<(), String>,
) -> Result<(), CaseError> {
    for (i, (cfg, c)) in configs.iter().zip(checks.iter_mut()).enumerate() {
        let err = |k: &str, m: String| cfg.error(file, text, i, k, m);
        let Some(kind) = quantities.kind_of(&c.quantity) else {
            return Err(err(
                "quantity",
                format!(
                    "\"{}\" is not a quantity of this case; valid names are {}",
                    c.quantity,
                    quantities.listing()
                ),
            ));
        };
        c.kind = kind;
        validate_at(c, cfg.at.is_some(), kind, quantities, &err)?;
        if c.level.is_some() && kind != QuantityKind::LevelField {
            return Err(err(
                "level",
                format!(
                    "selects a level, but \"{}\" is one of the {}, not a level field",
                    c.quantity,
                    kind.describe()
                ),
            ));
        }
        validate_reference(c, kind, quantities, formula_supports, &err)?;
    }
    Ok(())
}

/// The `at` of a check against what its quantity and the case allow.
fn validate_at(
    c: &Check,
    at_given: bool,
    kind: QuantityKind,
    quantities: &Quantities,
    err: &dyn Fn(&str, String) -> CaseError,
) -> Result<(), CaseError> {
    if let Some(allowed) = quantities.allowed_at {
        if at_given && !allowed.contains(&at_name(c.at).as_str()) {
            return Err(err(
                "at",
                format!(
                    "\"{}\" is not allowed for this kind of case; allowed: {}{}",
                    at_name(c.at),
                    allowed.join(", "),
                    if allowed.is_empty() {
                        "none (leave `at` out)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    }
    match c.at {
        At::Max | At::Min if kind != QuantityKind::Column => {
            return Err(err(
                "at",
                format!(
                    "`at = \"{}\"` needs a history column; \"{}\" is one of the {}",
                    at_name(c.at),
                    c.quantity,
                    kind.describe()
                ),
            ))
        }
        At::Onset if !quantities.onset => return Err(err(
            "at",
            "\"onset\" needs a located onset, which this case does not compute (add [bifurcation])"
                .into(),
        )),
        At::Time(t) => match quantities.time {
            None => {
                return Err(err(
                    "at",
                    "a time is not allowed: this kind of case has no time axis".into(),
                ))
            }
            Some((t0, t1)) => {
                let slack = 1e-9 * (t1 - t0).abs();
                if t < t0 - slack || t > t1 + slack {
                    return Err(err(
                        "at",
                        format!("{t} is outside the path; allowed range [{t0}, {t1}]"),
                    ));
                }
            }
        },
        _ => {}
    }
    if kind == QuantityKind::OnsetOnly && c.at != At::Onset {
        return Err(err(
            "at",
            format!(
                "\"{}\" exists only at the onset; set `at = \"onset\"`",
                c.quantity
            ),
        ));
    }
    Ok(())
}

/// The reference of a check against its quantity: a CSV compares a history column over a
/// history column, a formula must give the quantity.
fn validate_reference(
    c: &Check,
    kind: QuantityKind,
    quantities: &Quantities,
    formula_supports: &dyn Fn(&str, &str) -> Result<(), String>,
    err: &dyn Fn(&str, String) -> CaseError,
) -> Result<(), CaseError> {
    match &c.reference {
        Reference::Table { x, .. } => {
            if kind != QuantityKind::Column {
                return Err(err(
                    "csv",
                    format!(
                        "a CSV reference compares a history column; \"{}\" is one of the {}",
                        c.quantity,
                        kind.describe()
                    ),
                ));
            }
            if quantities.kind_of(x) != Some(QuantityKind::Column) {
                return Err(err(
                    "x",
                    format!(
                        "\"{x}\" is not a history column; valid names are {}",
                        quantities.listing()
                    ),
                ));
            }
        }
        Reference::Formula(f) => {
            formula_supports(f, &c.quantity).map_err(|m| err("formula", m))?;
        }
        Reference::Value(_) => {}
    }
    Ok(())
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
            .build(Path::new("c.toml"), "", 0, &|_| false)
            .unwrap();
        assert_eq!(c.at, At::Time(0.5));
        assert_eq!(c.reference, Reference::Value(2.0));
        assert!(c.relative);
    }

    #[test]
    fn build_handles_errors() {
        let f = Path::new("c.toml");
        let e = parse("name = \"a\"\nquantity = \"s11\"\ntolerance = 1\n")
            .build(f, "", 3, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check.value"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\nformula = \"nope\"\ntolerance = 1\n")
            .build(f, "", 0, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check.formula"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\ncsv = \"reference/missing.ref\"\ny_column = 2\ntolerance = 1\n").build(f, "", 0, &|_| false).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check.csv"));
        assert!(e.message.contains("not found"));
        let e = parse("name = \"a\"\nquantity = \"s11\"\nvalue = 1\ntolerance = -1\n")
            .build(f, "", 0, &|_| false)
            .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check.tolerance"));
        let e =
            parse("name = \"a\"\nquantity = \"s11\"\nvalue = 1\nat = \"later\"\ntolerance = 1\n")
                .build(f, "", 0, &|_| false)
                .unwrap_err();
        assert_eq!(e.key.as_deref(), Some("check.at"));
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
