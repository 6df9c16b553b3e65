//! `kind = "map"`: the `[map]` table of a bifurcation-onset map.

use std::path::Path;

use serde::Deserialize;

use super::{
    BifurcationConfig, CaseError, CheckConfig, MaterialConfig, OutputConfig, SolverConfig,
};

/// `[map]` as written.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapConfig {
    /// `[start, end, count]` of the triaxiality T = σ_m/q.
    pub triaxiality: [f64; 3],
    /// `[start, end, count]` of the Lode parameter L = (2 s22 − s11 − s33)/(s11 − s33).
    pub lode: [f64; 3],
    /// Largest e11 of each path.
    pub max_strain: f64,
    /// Steps of each path.
    pub steps: usize,
}

/// A `kind = "map"` case.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapCase {
    /// Always `"map"`.
    pub kind: String,
    /// Free text.
    #[serde(default)]
    pub title: String,
    /// The material.
    pub material: MaterialConfig,
    /// The grid.
    pub map: MapConfig,
    /// Tangent choice for the analysis (default continuum).
    pub bifurcation: Option<BifurcationConfig>,
    /// Equilibrium solver settings.
    #[serde(default)]
    pub solver: SolverConfig,
    /// Output options.
    #[serde(default)]
    pub output: OutputConfig,
    /// Checks (applied to every map point that has a value; the worst is reported).
    #[serde(default)]
    pub check: Vec<CheckConfig>,
}

/// A validated axis `[start, end, count]`.
pub fn axis(file: &Path, key: &str, a: [f64; 3], lo: f64, hi: f64) -> Result<Vec<f64>, CaseError> {
    let [start, end, count] = a;
    for (i, v) in [start, end].iter().enumerate() {
        if !(v.is_finite() && *v >= lo && *v <= hi) {
            return Err(CaseError::key(
                file,
                key,
                format!(
                    "entry {i} = {} is outside the allowed range [{lo}, {hi}]",
                    voidlab_kernels::error::show(*v)
                ),
            ));
        }
    }
    if !(count.fract() == 0.0 && (1.0..=1000.0).contains(&count)) {
        return Err(CaseError::key(
            file,
            key,
            format!("count = {count} must be an integer in [1, 1000]"),
        ));
    }
    let n = count as usize;
    if n == 1 && start != end {
        return Err(CaseError::key(file, key, "count = 1 needs start = end"));
    }
    Ok((0..n)
        .map(|i| {
            if n == 1 {
                start
            } else {
                start + (end - start) * i as f64 / (n - 1) as f64
            }
        })
        .collect())
}

impl MapConfig {
    /// The triaxiality and Lode axes.
    pub fn axes(&self, file: &Path) -> Result<(Vec<f64>, Vec<f64>), CaseError> {
        let t = axis(file, "map.triaxiality", self.triaxiality, 1e-3, 100.0)?;
        let l = axis(file, "map.lode", self.lode, -1.0, 1.0)?;
        super::require_range(
            file,
            "map.max_strain",
            self.max_strain,
            0.0,
            false,
            10.0,
            true,
        )?;
        if !(1..=10_000_000).contains(&self.steps) {
            return Err(CaseError::key(
                file,
                "map.steps",
                format!("{} is outside the allowed range [1, 1e7]", self.steps),
            ));
        }
        Ok((t, l))
    }
}

/// Principal stress ratios `(s22/s11, s33/s11)` of the proportional path with triaxiality `T`
/// and Lode parameter `L`, ordered s11 ≥ s22 ≥ s33 with s11 > 0.
///
/// ```text
/// d = (s11 − s33)/s11 = 1 / (T sqrt(3 + L²)/2 + (3 − L)/6)
/// s22/s11 = 1 − d (1 − L)/2,   s33/s11 = 1 − d
/// (q = d s11 sqrt(3 + L²)/2,  σ_m = s11 (1 − d (3 − L)/6))
/// ```
pub fn stress_ratios(triaxiality: f64, lode: f64) -> (f64, f64) {
    let d = 1.0 / (triaxiality * (3.0 + lode * lode).sqrt() / 2.0 + (3.0 - lode) / 6.0);
    (1.0 - d * (1.0 - lode) / 2.0, 1.0 - d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use voidlab_kernels::tensor;

    #[test]
    fn stress_ratios_work() {
        for (t, l) in [(1.0 / 3.0, -1.0), (1.0, 0.0), (3.0, 0.5), (0.5, 1.0)] {
            let (a, b) = stress_ratios(t, l);
            let s = tensor::from_components([1.0, a, b, 0.0, 0.0, 0.0]);
            assert!((tensor::mean(&s) / tensor::von_mises(&s) - t).abs() < 1e-12);
            assert!(((2.0 * a - 1.0 - b) / (1.0 - b) - l).abs() < 1e-12);
            assert!(1.0 >= a && a >= b);
        }
        let (a, b) = stress_ratios(1.0 / 3.0, -1.0);
        assert!(a.abs() < 1e-12 && b.abs() < 1e-12, "uniaxial tension");
    }

    #[test]
    fn axis_handles_errors() {
        let f = Path::new("m.toml");
        assert_eq!(
            axis(f, "map.lode", [-1.0, 1.0, 3.0], -1.0, 1.0).unwrap(),
            vec![-1.0, 0.0, 1.0]
        );
        assert!(axis(f, "map.lode", [-2.0, 1.0, 3.0], -1.0, 1.0).is_err());
        assert!(axis(f, "map.lode", [-1.0, 1.0, 2.5], -1.0, 1.0).is_err());
        assert_eq!(
            axis(f, "map.lode", [0.0, 1.0, 1.0], -1.0, 1.0)
                .unwrap_err()
                .key
                .as_deref(),
            Some("map.lode")
        );
    }
}
