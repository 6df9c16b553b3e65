//! `[material]`, `[bifurcation]` and `[decohesion]` tables.

use std::path::Path;

use serde::Deserialize;

use super::{require_range, CaseError};
use voidlab_kernels::elasticity::IsotropicElasticity;

/// The constitutive model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Gurson–Tvergaard–Needleman porous plasticity.
    Gtn,
    /// Isotropic linear elasticity.
    Elastic,
    /// A compiled UMAT (Abaqus/Standard interface) from a shared object.
    Umat,
}

impl ModelKind {
    /// The name used in `model = "..."`.
    pub fn name(&self) -> &'static str {
        match self {
            ModelKind::Gtn => "gtn",
            ModelKind::Elastic => "elastic",
            ModelKind::Umat => "umat",
        }
    }
}

/// Porosity growth integration (`porosity_update`, a voidlab extension).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum PorosityUpdateKind {
    /// `1 − f = (1 − f_n) exp(−Δε_v)`: exact for the growth ODE (theory A.4, the default).
    #[default]
    Exponential,
    /// `f − f_n = (1 − f) Δε_v`: implicit Euler, as in MFront's references.
    BackwardEuler,
}

/// `[material.coalescence]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoalescenceConfig {
    /// f_c.
    pub critical_porosity: f64,
    /// f_F.
    pub failure_porosity: f64,
}

/// `[material.nucleation]`: Chu–Needleman, strain-controlled (`mean_strain`) or
/// stress-controlled (`mean_stress`), exactly one of the two.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NucleationConfig {
    /// f_N.
    pub volume_fraction: f64,
    /// ε_N (strain control).
    pub mean_strain: Option<f64>,
    /// σ_N (Pa; stress control on Σ = σ_y + σ_m).
    pub mean_stress: Option<f64>,
    /// s_N (a strain, or Pa under stress control).
    pub deviation: f64,
}

/// `[material]`.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// `"gtn"`, `"elastic"` or `"umat"`.
    pub model: ModelKind,
    /// E (Pa); gtn and elastic (a UMAT's elastic reference comes from its DDSDDE).
    pub young: Option<f64>,
    /// ν; gtn and elastic.
    pub poisson: Option<f64>,
    /// ρ (kg/m³), needed by `mpm`.
    pub density: Option<f64>,
    /// σ0 (Pa).
    pub yield_stress: Option<f64>,
    /// H = dσ_y/dε_M (Pa).
    pub hardening_modulus: Option<f64>,
    /// q1 (default 1).
    pub q1: Option<f64>,
    /// q2 (default 1).
    pub q2: Option<f64>,
    /// q3 (default 1).
    pub q3: Option<f64>,
    /// f0 (default 0).
    pub porosity: Option<f64>,
    /// Growth integration (default exponential).
    pub porosity_update: Option<PorosityUpdateKind>,
    /// Tvergaard–Needleman coalescence (optional effect).
    pub coalescence: Option<CoalescenceConfig>,
    /// Chu–Needleman nucleation (optional effect).
    pub nucleation: Option<NucleationConfig>,
    /// UMAT: the shared object (relative to the case file) or a bundled `@name`.
    pub library: Option<String>,
    /// UMAT: the entry point's symbol (default `"umat_"`, gfortran's name of UMAT).
    pub symbol: Option<String>,
    /// UMAT: `PROPS`.
    pub properties: Option<Vec<f64>>,
    /// UMAT: the initial `STATEV` (its length is `NSTATV`).
    pub state: Option<Vec<f64>>,
    /// UMAT: `CMNAME` (default `"UMAT"`, at most 80 characters).
    pub material_name: Option<String>,
    /// UMAT: `NTENS`, 6 (default) or 4 (NDI = 3, NSHR = 1: plane strain).
    pub ntens: Option<usize>,
}

/// The UMAT keys of `[material]`.
pub const UMAT_KEYS: [&str; 6] = [
    "library",
    "symbol",
    "properties",
    "state",
    "material_name",
    "ntens",
];

impl MaterialConfig {
    /// Validated elastic constants (`material.young`, `material.poisson`) of a gtn or
    /// elastic material.
    pub fn elasticity(&self, file: &Path) -> Result<IsotropicElasticity, CaseError> {
        let need = |k: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                CaseError::key(
                    file,
                    format!("material.{k}"),
                    format!("missing; required by model = \"{}\"", self.model.name()),
                )
            })
        };
        let (young, poisson) = (need("young", self.young)?, need("poisson", self.poisson)?);
        IsotropicElasticity::new(young, poisson).map_err(|e| {
            CaseError::key(
                file,
                format!("material.{}", e.name),
                format!(
                    "{} is outside the allowed range {}",
                    voidlab_kernels::error::show(e.value),
                    e.allowed
                ),
            )
        })
    }

    /// Validated density (`material.density`), required by `kind = "mpm"`.
    pub fn density(&self, file: &Path) -> Result<f64, CaseError> {
        let rho = self.density.ok_or_else(|| {
            CaseError::key(
                file,
                "material.density",
                "missing; required by kind = \"mpm\" (kg/m^3, allowed range (0, inf))",
            )
        })?;
        require_range(
            file,
            "material.density",
            rho,
            0.0,
            false,
            f64::INFINITY,
            false,
        )?;
        Ok(rho)
    }

    /// Whether each UMAT key is present, in the order of [`UMAT_KEYS`].
    fn umat_keys_present(&self) -> [bool; 6] {
        [
            self.library.is_some(),
            self.symbol.is_some(),
            self.properties.is_some(),
            self.state.is_some(),
            self.material_name.is_some(),
            self.ntens.is_some(),
        ]
    }

    /// Rejects keys of another model, where they would be silently ignored.
    pub fn check_model_keys(&self, file: &Path) -> Result<(), CaseError> {
        if self.model != ModelKind::Umat {
            if let Some(k) = UMAT_KEYS
                .iter()
                .zip(self.umat_keys_present())
                .find_map(|(k, p)| p.then_some(k))
            {
                return Err(CaseError::key(file, format!("material.{k}"), format!("is a UMAT key and not used by model = \"{}\"; remove it or set model = \"umat\"", self.model.name())));
            }
        }
        if self.model == ModelKind::Umat {
            let foreign = [
                ("young", self.young.is_some()),
                ("poisson", self.poisson.is_some()),
                ("yield_stress", self.yield_stress.is_some()),
                ("hardening_modulus", self.hardening_modulus.is_some()),
                ("q1", self.q1.is_some()),
                ("q2", self.q2.is_some()),
                ("q3", self.q3.is_some()),
                ("porosity", self.porosity.is_some()),
                ("porosity_update", self.porosity_update.is_some()),
                ("coalescence", self.coalescence.is_some()),
                ("nucleation", self.nucleation.is_some()),
            ];
            if let Some((k, _)) = foreign.iter().find(|(_, present)| *present) {
                return Err(CaseError::key(file, format!("material.{k}"), "is not used by model = \"umat\": the UMAT takes its parameters from `properties`, and voidlab's elastic reference is its DDSDDE at the initial state; remove it"));
            }
            if self.library.is_none() {
                return Err(CaseError::key(
                    file,
                    "material.library",
                    "missing; required by model = \"umat\" (a shared object, relative to the case file, or \"@j2_fixture\")",
                ));
            }
            return Ok(());
        }
        if self.model == ModelKind::Elastic {
            let gtn_keys = [
                ("yield_stress", self.yield_stress.is_some()),
                ("hardening_modulus", self.hardening_modulus.is_some()),
                ("q1", self.q1.is_some()),
                ("q2", self.q2.is_some()),
                ("q3", self.q3.is_some()),
                ("porosity", self.porosity.is_some()),
                ("porosity_update", self.porosity_update.is_some()),
                ("coalescence", self.coalescence.is_some()),
                ("nucleation", self.nucleation.is_some()),
            ];
            if let Some((k, _)) = gtn_keys.iter().find(|(_, present)| *present) {
                return Err(CaseError::key(file, format!("material.{k}"), "is a GTN key and not used by model = \"elastic\"; remove it or set model = \"gtn\""));
            }
        } else if self.yield_stress.is_none() {
            return Err(CaseError::key(
                file,
                "material.yield_stress",
                "missing; required by model = \"gtn\" (Pa, allowed range (0, inf))",
            ));
        }
        Ok(())
    }
}

/// Which tangent the localization analysis uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum TangentChoice {
    /// The continuum (rate) tangent (theory A.7), the default.
    #[default]
    Continuum,
    /// The consistent (algorithmic) tangent (theory A.6).
    Consistent,
}

/// `[bifurcation]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, schemars::JsonSchema, Default)]
#[serde(deny_unknown_fields)]
pub struct BifurcationConfig {
    /// Tangent used for A(n).
    #[serde(default)]
    pub tangent: TangentChoice,
}

/// How decohesion starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TriggerKind {
    /// When det A(n) ≤ 0 (n, m from the analysis).
    Bifurcation,
    /// On a given normal, when τ_e reaches 1.
    Prescribed,
}

/// Jump direction after onset (a voidlab extension, `jump_direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, schemars::JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum JumpDirectionKind {
    /// The fixed mode m from the bifurcation analysis (or m = n when prescribed).
    #[default]
    FixedMode,
    /// Associated with the effective traction.
    Associated,
}

/// `[decohesion]`.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DecohesionConfig {
    /// τ_n0 (Pa).
    pub normal_strength: f64,
    /// τ_t0 (Pa).
    pub shear_strength: f64,
    /// G_I (J/m²).
    pub opening_energy: f64,
    /// G_II (J/m²).
    pub shear_energy: f64,
    /// L_e = V/A (m); point runs only (MPM derives it).
    pub effective_length: Option<f64>,
    /// Onset rule.
    pub trigger: TriggerKind,
    /// Normal for `trigger = "prescribed"`; with `trigger = "bifurcation"` it restricts the
    /// analysis to this normal (as the 1-D MPM does with e1).
    pub normal: Option<[f64; 3]>,
    /// Jump direction (default `fixed_mode`).
    pub jump_direction: Option<JumpDirectionKind>,
}

impl DecohesionConfig {
    /// Range checks of the strengths and energies (`decohesion.*`).
    pub fn check_ranges(&self, file: &Path) -> Result<(), CaseError> {
        for (k, v) in [
            ("decohesion.normal_strength", self.normal_strength),
            ("decohesion.shear_strength", self.shear_strength),
            ("decohesion.opening_energy", self.opening_energy),
            ("decohesion.shear_energy", self.shear_energy),
        ] {
            require_range(file, k, v, 0.0, false, f64::INFINITY, false)?;
        }
        if let Some(l) = self.effective_length {
            require_range(
                file,
                "decohesion.effective_length",
                l,
                0.0,
                false,
                f64::INFINITY,
                false,
            )?;
        }
        if self.trigger == TriggerKind::Prescribed && self.normal.is_none() {
            return Err(CaseError::key(
                file,
                "decohesion.normal",
                "missing; required by trigger = \"prescribed\" (a nonzero 3-vector)",
            ));
        }
        for (k, v) in [("decohesion.normal", self.normal)] {
            if let Some(n) = v {
                let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(CaseError::key(
                        file,
                        k,
                        "must be a finite, nonzero 3-vector",
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gtn() -> MaterialConfig {
        toml::from_str(
            "model = \"gtn\"\nyoung = 2e11\npoisson = 0.3\nyield_stress = 2e8\nporosity = 1e-3",
        )
        .unwrap()
    }

    #[test]
    fn material_works() {
        let m = gtn();
        assert_eq!(m.model, ModelKind::Gtn);
        assert!(m.check_model_keys(Path::new("a.toml")).is_ok());
        assert_eq!(m.elasticity(Path::new("a.toml")).unwrap().young(), 2e11);
    }

    #[test]
    fn material_handles_errors() {
        let f = Path::new("a.toml");
        let mut m = gtn();
        m.poisson = Some(0.5);
        let e = m.elasticity(f).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("material.poisson"));
        assert!(e.message.contains("(-1, 0.5)"));
        m.model = ModelKind::Elastic;
        assert_eq!(
            m.check_model_keys(f).unwrap_err().key.as_deref(),
            Some("material.yield_stress")
        );
        assert_eq!(
            m.density(f).unwrap_err().key.as_deref(),
            Some("material.density")
        );
    }
}
