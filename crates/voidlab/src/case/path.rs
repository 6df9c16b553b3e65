//! `[path]`: knots, steps, per-component control and `[[path.ratio]]` constraints.

use std::path::Path;

use serde::Deserialize;

use super::CaseError;
use voidlab_kernels::tensor::COMPONENT_NAMES;
use voidlab_sim::driver::{Control, LoadingPath};

/// `[[path.ratio]]`: `component = factor · of`.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RatioConfig {
    /// The constrained stress component, e.g. `"s22"`.
    pub component: String,
    /// The reference stress component, e.g. `"s11"`.
    pub of: String,
    /// The ratio.
    pub factor: f64,
}

/// `[path]` as written.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct PathConfig {
    /// Knot times.
    pub times: Vec<f64>,
    /// Steps per segment.
    pub steps: Vec<usize>,
    pub e11: Option<Vec<f64>>,
    pub e22: Option<Vec<f64>>,
    pub e33: Option<Vec<f64>>,
    pub e23: Option<Vec<f64>>,
    pub e13: Option<Vec<f64>>,
    pub e12: Option<Vec<f64>>,
    pub s11: Option<Vec<f64>>,
    pub s22: Option<Vec<f64>>,
    pub s33: Option<Vec<f64>>,
    pub s23: Option<Vec<f64>>,
    pub s13: Option<Vec<f64>>,
    pub s12: Option<Vec<f64>>,
    /// Stress-ratio constraints.
    #[serde(default)]
    pub ratio: Vec<RatioConfig>,
}

fn stress_slot(name: &str) -> Option<usize> {
    name.strip_prefix('s')
        .and_then(|c| COMPONENT_NAMES.iter().position(|n| *n == c))
}

impl PathConfig {
    fn strains(&self) -> [&Option<Vec<f64>>; 6] {
        [
            &self.e11, &self.e22, &self.e33, &self.e23, &self.e13, &self.e12,
        ]
    }
    fn stresses(&self) -> [&Option<Vec<f64>>; 6] {
        [
            &self.s11, &self.s22, &self.s33, &self.s23, &self.s13, &self.s12,
        ]
    }

    /// The strain or stress control of each component given as a list (`e11`, `s22`, ...).
    fn component_controls(&self, file: &Path, n: usize) -> Result<[Option<Control>; 6], CaseError> {
        let key = |k: &str| format!("path.{k}");
        let mut controls: [Option<Control>; 6] = Default::default();
        for (slot, name) in COMPONENT_NAMES.iter().enumerate() {
            for (prefix, values) in [("e", self.strains()[slot]), ("s", self.stresses()[slot])] {
                let Some(v) = values else { continue };
                let k = key(&format!("{prefix}{name}"));
                if v.len() != n {
                    return Err(CaseError::key(
                        file,
                        k,
                        format!(
                            "has {} values but `times` has {} knots; give one value per knot",
                            v.len(),
                            n
                        ),
                    ));
                }
                if let Some(bad) = v.iter().position(|x| !x.is_finite()) {
                    return Err(CaseError::key(
                        file,
                        k,
                        format!("value {bad} is not finite"),
                    ));
                }
                if controls[slot].is_some() {
                    return Err(CaseError::key(file, k, format!("component {name} is controlled twice (by e{name} and s{name}); control it once")));
                }
                controls[slot] = Some(if prefix == "e" {
                    Control::Strain(v.clone())
                } else {
                    Control::Stress(v.clone())
                });
            }
        }
        Ok(controls)
    }

    /// The `[[path.ratio]]` controls, each of a component no list controls.
    fn ratio_controls(
        &self,
        file: &Path,
        controls: &mut [Option<Control>; 6],
    ) -> Result<(), CaseError> {
        for (i, r) in self.ratio.iter().enumerate() {
            let k = |f: &str| format!("path.ratio[{i}].{f}");
            let slot = stress_slot(&r.component).ok_or_else(|| {
                CaseError::key(
                    file,
                    k("component"),
                    format!(
                        "\"{}\" is not a stress component; allowed: s11 s22 s33 s23 s13 s12",
                        r.component
                    ),
                )
            })?;
            let of = stress_slot(&r.of).ok_or_else(|| {
                CaseError::key(
                    file,
                    k("of"),
                    format!(
                        "\"{}\" is not a stress component; allowed: s11 s22 s33 s23 s13 s12",
                        r.of
                    ),
                )
            })?;
            if of == slot {
                return Err(CaseError::key(
                    file,
                    k("of"),
                    "must differ from `component`",
                ));
            }
            if !r.factor.is_finite() {
                return Err(CaseError::key(file, k("factor"), "must be finite"));
            }
            if controls[slot].is_some() {
                return Err(CaseError::key(
                    file,
                    k("component"),
                    format!("component {} is already controlled; a ratio replaces the control of an unnamed component", r.component),
                ));
            }
            controls[slot] = Some(Control::Ratio {
                of,
                factor: r.factor,
            });
        }
        Ok(())
    }

    /// Validates the table and builds the driver's path.
    pub fn build(&self, file: &Path) -> Result<LoadingPath, CaseError> {
        let key = |k: &str| format!("path.{k}");
        let n = self.times.len();
        if n < 2 {
            return Err(CaseError::key(
                file,
                key("times"),
                format!("needs at least 2 knots, found {n}"),
            ));
        }
        for (i, w) in self.times.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(CaseError::key(
                    file,
                    key("times"),
                    format!("must be finite and strictly increasing; entry {} ({}) does not exceed entry {} ({})", i + 1, w[1], i, w[0]),
                ));
            }
        }
        if self.steps.len() != n - 1 {
            return Err(CaseError::key(
                file,
                key("steps"),
                format!(
                    "has {} entries but `times` has {} knots, so it needs {} (one per segment)",
                    self.steps.len(),
                    n,
                    n - 1
                ),
            ));
        }
        if let Some(i) = self.steps.iter().position(|&s| s == 0 || s > 100_000_000) {
            return Err(CaseError::key(
                file,
                key("steps"),
                format!("entry {i} is {}; allowed range [1, 1e8]", self.steps[i]),
            ));
        }
        let mut controls = self.component_controls(file, n)?;
        self.ratio_controls(file, &mut controls)?;
        for (i, c) in controls.iter().enumerate() {
            if let Some(Control::Ratio { of, .. }) = c {
                if matches!(controls[*of], Some(Control::Ratio { .. })) {
                    return Err(CaseError::key(
                        file,
                        format!("path.ratio (s{})", COMPONENT_NAMES[i]),
                        format!("refers to s{}, which is itself ratio-controlled; chain ratios to a directly controlled component", COMPONENT_NAMES[*of]),
                    ));
                }
            }
        }
        let controls = controls.map(|c| c.unwrap_or_else(|| Control::Stress(vec![0.0; n])));
        Ok(LoadingPath {
            times: self.times.clone(),
            steps: self.steps.clone(),
            controls,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> PathConfig {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn build_works() {
        let p = parse("times = [0, 1]\nsteps = [10]\ne11 = [0, 0.1]\n[[ratio]]\ncomponent = \"s22\"\nof = \"s11\"\nfactor = 0.4\n")
            .build(Path::new("c.toml"))
            .unwrap();
        assert_eq!(p.total_steps(), 10);
        assert_eq!(p.controls[1], Control::Ratio { of: 0, factor: 0.4 });
        assert_eq!(p.controls[2], Control::Stress(vec![0.0, 0.0]));
    }

    #[test]
    fn build_handles_errors() {
        let f = Path::new("c.toml");
        let cases = [
            ("times = [0]\nsteps = []\n", "path.times"),
            ("times = [0, 1, 1]\nsteps = [1, 1]\n", "path.times"),
            ("times = [0, 1]\nsteps = [1, 2]\n", "path.steps"),
            ("times = [0, 1]\nsteps = [0]\n", "path.steps"),
            ("times = [0, 1]\nsteps = [1]\ne11 = [0, 1, 2]\n", "path.e11"),
            ("times = [0, 1]\nsteps = [1]\ne11 = [0, 1]\ns11 = [0, 1]\n", "path.s11"),
            ("times = [0, 1]\nsteps = [1]\n[[ratio]]\ncomponent = \"s44\"\nof = \"s11\"\nfactor = 1\n", "path.ratio[0].component"),
            ("times = [0, 1]\nsteps = [1]\n[[ratio]]\ncomponent = \"s22\"\nof = \"e11\"\nfactor = 1\n", "path.ratio[0].of"),
            ("times = [0, 1]\nsteps = [1]\ne22 = [0, 1]\n[[ratio]]\ncomponent = \"s22\"\nof = \"s11\"\nfactor = 1\n", "path.ratio[0].component"),
        ];
        for (text, key) in cases {
            let e = parse(text).build(f).unwrap_err();
            assert_eq!(e.key.as_deref(), Some(key), "{text}: {e}");
        }
    }
}
