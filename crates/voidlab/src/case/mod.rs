//! Case files (TOML): schema, parsing and validation.
//!
//! Every table is read with `deny_unknown_fields`, so a misspelt key is an error that names it
//! (with its line). Values are then validated; a [`CaseError`] always names the file, the key
//! and the allowed range or the problem. The keys fixed by `interface.md` are documented
//! there; every other key is documented in `docs/cases.md`.

pub mod check;
pub mod map;
pub mod material;
pub mod path;
pub mod scene;

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use check::{
    build_checks, At, Check, CheckConfig, CheckGroup, Compare, Quantities, QuantityKind, Reference,
};
pub use material::{BifurcationConfig, DecohesionConfig, MaterialConfig, TangentChoice};
pub use path::PathConfig;

/// A problem with a case file.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    /// The case file.
    pub file: PathBuf,
    /// The key concerned (dotted path), if one is.
    pub key: Option<String>,
    /// The 1-based line of the case file the error points at, when it is known.
    pub line: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl CaseError {
    /// An error about `key` in `file`.
    pub fn key(file: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            key: Some(key.into()),
            line: None,
            message: message.into(),
        }
    }

    /// The same error, pointing at `line` (1-based) when it is known.
    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line.or(self.line);
        self
    }
    /// The same error, pointing at the line of its key in `text` (the `key = ...` line in
    /// its table, else the table's header) when it has none yet.
    pub fn located(self, text: &str) -> Self {
        if self.line.is_some() {
            return self;
        }
        let line = self.key.as_deref().and_then(|k| key_line(text, k));
        self.at_line(line)
    }

    /// An error about the whole file.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            key: None,
            line: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        match &self.key {
            Some(k) => write!(f, ": key `{}`: {}", k, self.message),
            None => write!(f, ": {}", self.message),
        }
    }
}

impl std::error::Error for CaseError {}

/// Solver settings of a point or map case (`[solver]`, optional).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// Stress tolerance relative to the yield stress (default 1e-10).
    pub tolerance: Option<f64>,
    /// Newton iterations per attempt (default 30).
    pub max_iterations: Option<usize>,
    /// Maximum number of step halvings (default 12).
    pub max_cuts: Option<usize>,
    /// Substep every constitutive update so that the porosity grows by at most this factor
    /// per piece (as the MPM does with 1.1); absent: no substepping.
    pub max_porosity_growth: Option<f64>,
    /// Compare the consistent tangent at every step with central differences of the model
    /// (point runs; adds `tangent_error` and `max_tangent_error`).
    pub check_tangent: Option<bool>,
}

impl SolverConfig {
    /// Validated driver settings.
    pub fn settings(&self, file: &Path) -> Result<voidlab_sim::driver::SolverSettings, CaseError> {
        let mut s = voidlab_sim::driver::SolverSettings::default();
        if let Some(t) = self.tolerance {
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                return Err(CaseError::key(
                    file,
                    "solver.tolerance",
                    format!(
                        "{} is outside the allowed range (0, 1)",
                        voidlab_kernels::error::show(t)
                    ),
                ));
            }
            s.tolerance = t;
        }
        if let Some(n) = self.max_iterations {
            if !(1..=1000).contains(&n) {
                return Err(CaseError::key(
                    file,
                    "solver.max_iterations",
                    format!("{n} is outside the allowed range [1, 1000]"),
                ));
            }
            s.max_iterations = n;
        }
        if let Some(n) = self.max_cuts {
            if n > 30 {
                return Err(CaseError::key(
                    file,
                    "solver.max_cuts",
                    format!("{n} is outside the allowed range [0, 30]"),
                ));
            }
            s.max_cuts = n;
        }
        if let Some(g) = self.max_porosity_growth {
            require_range(
                file,
                "solver.max_porosity_growth",
                g,
                1.0,
                false,
                100.0,
                true,
            )?;
        }
        Ok(s)
    }
}

/// Output options (`[output]`, optional).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Write PNG/SVG plots (default true). Plotting is an effect: off, it costs nothing.
    #[serde(default = "default_true")]
    pub plots: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self { plots: true }
    }
}

fn default_true() -> bool {
    true
}

/// `[output]` of a point case (optional).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PointOutputConfig {
    /// Write PNG/SVG plots (default true). Plotting is an effect: off, it costs nothing.
    #[serde(default = "default_true")]
    pub plots: bool,
    /// Write every N-th step to history.csv, plus the first, the last and every event
    /// (first yield, the step of the onset, failure); checks and plots still see every step.
    pub history_every: Option<usize>,
}

impl Default for PointOutputConfig {
    fn default() -> Self {
        Self {
            plots: true,
            history_every: None,
        }
    }
}

/// A `kind = "point"` case: one material point along a loading path.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PointCase {
    /// Always `"point"`.
    pub kind: String,
    /// Free text.
    #[serde(default)]
    pub title: String,
    /// The material.
    pub material: MaterialConfig,
    /// The loading path.
    pub path: PathConfig,
    /// Localization analysis at every step (optional effect).
    pub bifurcation: Option<BifurcationConfig>,
    /// Decohesion (optional effect).
    pub decohesion: Option<DecohesionConfig>,
    /// Equilibrium solver settings.
    #[serde(default)]
    pub solver: SolverConfig,
    /// Output options.
    #[serde(default)]
    pub output: PointOutputConfig,
    /// Checks against references.
    #[serde(default)]
    pub check: Vec<CheckConfig>,
}

/// The kinds of case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A single material point.
    Point,
    /// A bifurcation-onset map.
    Map,
    /// A flyer-plate MPM run.
    Mpm,
}

impl Kind {
    /// The name used in `kind = "..."`.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Point => "point",
            Kind::Map => "map",
            Kind::Mpm => "mpm",
        }
    }
}

/// The 1-based line of the dotted `key` (`material.library`) in `text`: the `library = ...`
/// line inside `[material]`, else that table's header line.
pub fn key_line(text: &str, key: &str) -> Option<usize> {
    let (table, name) = key.rsplit_once('.')?;
    let lines: Vec<&str> = text.lines().collect();
    let header = |l: &str| {
        let t = l.trim();
        t.starts_with('[')
            && !t.starts_with("[[")
            && t.trim_matches(|c| c == '[' || c == ']').trim() == table
    };
    let start = lines.iter().position(|l| header(l))?;
    let found = lines[start + 1..]
        .iter()
        .take_while(|l| !l.trim_start().starts_with('['))
        .position(|l| {
            l.trim_start()
                .strip_prefix(name)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|p| start + 1 + p);
    Some(found.unwrap_or(start) + 1)
}

/// Reads a case file's text.
pub fn read_text(file: &Path) -> Result<String, CaseError> {
    std::fs::read_to_string(file)
        .map_err(|e| CaseError::file(file, format!("cannot read the case file: {e}")))
}

/// Parses TOML text into `T`, turning syntax and schema errors into a [`CaseError`] with the
/// line, the key and the problem (toml's message shows the offending line).
pub fn parse_toml<T: serde::de::DeserializeOwned>(file: &Path, text: &str) -> Result<T, CaseError> {
    toml::from_str(text).map_err(|e| {
        let prefix = e
            .span()
            .map(|s| &text[..s.start.min(text.len())])
            .unwrap_or("");
        let line = prefix.matches('\n').count() + 1;
        // The table the error sits in: the last `[header]` before it.
        let table = prefix
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        let msg = e.message().to_string();
        let field = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.starts_with("unknown field") || msg.starts_with("missing field"))
            .map(str::to_string);
        let detail = format!("{msg}\n{e}");
        let error = match (field, table) {
            (Some(k), Some(t)) if msg.starts_with("unknown field") => {
                CaseError::key(file, format!("{t}.{k}"), detail)
            }
            (Some(k), _) => CaseError::key(file, k, detail),
            (None, _) => CaseError::file(file, format!("invalid TOML: {detail}")),
        };
        error.at_line(e.span().map(|_| line))
    })
}

/// The `kind` of a case file.
pub fn kind_of(file: &Path, text: &str) -> Result<Kind, CaseError> {
    #[derive(Deserialize)]
    struct KindOnly {
        kind: Option<toml::Value>,
    }
    let table: toml::Table = parse_toml(file, text)?;
    let k: KindOnly = KindOnly {
        kind: table.get("kind").cloned(),
    };
    match k.kind {
        None => Err(CaseError::key(
            file,
            "kind",
            "missing; allowed values are \"point\", \"map\", \"mpm\"",
        )),
        Some(toml::Value::String(s)) => match s.as_str() {
            "point" => Ok(Kind::Point),
            "map" => Ok(Kind::Map),
            "mpm" => Ok(Kind::Mpm),
            other => Err(CaseError::key(
                file,
                "kind",
                format!(
                    "\"{other}\" is not allowed; allowed values are \"point\", \"map\", \"mpm\""
                ),
            )),
        },
        Some(v) => Err(CaseError::key(
            file,
            "kind",
            format!("expected a string, found {}", v.type_str()),
        )),
    }
}

/// Checks that a real number is finite and inside a range, naming the key on failure.
pub fn require_range(
    file: &Path,
    key: &str,
    value: f64,
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
) -> Result<(), CaseError> {
    voidlab_kernels::error::check_range("value", value, lo, lo_closed, hi, hi_closed).map_err(|e| {
        CaseError::key(
            file,
            key,
            format!(
                "{} is outside the allowed range {}",
                voidlab_kernels::error::show(value),
                e.allowed
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kind_of_works() {
        let f = Path::new("x.toml");
        assert_eq!(kind_of(f, "kind = \"point\"").unwrap(), Kind::Point);
        assert_eq!(kind_of(f, "kind = \"mpm\"\n[scene]\n").unwrap(), Kind::Mpm);
    }

    #[test]
    fn key_line_works() {
        let t = "kind = \"point\"\n[material]\nmodel = \"umat\"\nlibrary = \"x.so\"\n[path]\nlibrary = 1\n";
        assert_eq!(key_line(t, "material.library"), Some(4));
        assert_eq!(key_line(t, "material.state"), Some(2));
        assert_eq!(key_line(t, "solver.tolerance"), None);
        let e = CaseError::key(Path::new("c.toml"), "material.library", "x").located(t);
        assert_eq!(e.line, Some(4));
    }

    #[test]
    fn kind_of_handles_errors() {
        let f = Path::new("x.toml");
        let e = kind_of(f, "kind = \"pont\"").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("kind"));
        assert!(e.to_string().contains("\"pont\""));
        let e = kind_of(f, "kind = [1\n").unwrap_err();
        assert!(e.to_string().contains("line"), "{e}");
        assert!(kind_of(f, "title = \"a\"")
            .unwrap_err()
            .to_string()
            .contains("missing"));
    }

    #[test]
    fn parse_toml_names_unknown_keys() {
        #[derive(Deserialize, schemars::JsonSchema, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct S {
            a: f64,
        }
        let e = parse_toml::<S>(Path::new("c.toml"), "a = 1\nbogus = 2\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("bogus"));
        assert!(e.to_string().contains("line 2"), "{e}");
        let e = parse_toml::<toml::Table>(Path::new("c.toml"), "a = 1\n[t]\nb = [1\n").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        // integers are accepted where reals are expected
        assert_eq!(
            parse_toml::<S>(Path::new("c.toml"), "a = 2").unwrap().a,
            2.0
        );
    }
}
