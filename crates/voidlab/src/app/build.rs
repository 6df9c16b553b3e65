//! From validated case tables to one concrete, monomorphised behaviour.
//!
//! The run-time choices of a case (model, hardening, coalescence, nucleation, decohesion and
//! its trigger) are turned into one concrete type here, once, so that the hot loop of a run
//! contains exactly the effects the case asks for.

use std::path::Path;

use nalgebra::Vector3;

use crate::case::material::{JumpDirectionKind, ModelKind, PorosityUpdateKind, TriggerKind};
use crate::case::{CaseError, DecohesionConfig, MaterialConfig, TangentChoice};
use voidlab_kernels::decohesion::{
    BifurcationOnset, DecohesionParameters, JumpDirection, PrescribedOnset, WithDecohesion,
};
use voidlab_kernels::elastic::Elastic;
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::error::ParameterError;
use voidlab_kernels::gtn::{
    self, Coalescence, GtnParameters, Nucleation, PorosityUpdate, StressNucleation,
};
use voidlab_kernels::material::substep::Substepped;
use voidlab_kernels::material::{Behaviour, BehaviourVisitor};

use crate::umat::{self, abi::CMNAME_LEN, Umat};

/// The bulk model of a case.
#[derive(Debug, Clone)]
pub enum BulkModel {
    /// Linear elasticity.
    Elastic(IsotropicElasticity),
    /// Gurson–Tvergaard–Needleman.
    Gtn(GtnParameters),
    /// A compiled UMAT.
    Umat(Box<Umat>),
}

/// How a crack starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trigger {
    /// On a given normal when τ_e reaches 1.
    Prescribed(Vector3<f64>),
    /// At det A ≤ 0.
    Bifurcation {
        /// Analyse the consistent tangent.
        consistent: bool,
        /// Analyse only this normal (the 1-D MPM uses e1).
        fixed_normal: Option<Vector3<f64>>,
    },
}

/// Validated decohesion input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecohesionSpec {
    /// Strengths, energies, L_e and jump direction.
    pub parameters: DecohesionParameters,
    /// Onset rule.
    pub trigger: Trigger,
}

/// A validated material: bulk model plus optional decohesion.
#[derive(Debug, Clone)]
pub struct MaterialSpec {
    /// The bulk model.
    pub bulk: BulkModel,
    /// Decohesion, if the case asks for it.
    pub decohesion: Option<DecohesionSpec>,
    /// Substepping of every update with this porosity-growth bound (point runs with
    /// `[solver] max_porosity_growth`; the MPM substeps by itself).
    pub substepping: Option<f64>,
}

impl MaterialSpec {
    /// Elastic constants of the bulk.
    pub fn elasticity(&self) -> IsotropicElasticity {
        match &self.bulk {
            BulkModel::Elastic(e) => *e,
            BulkModel::Gtn(p) => p.elasticity,
            BulkModel::Umat(u) => *u.elasticity(),
        }
    }

    /// The UMAT, if the bulk is one.
    pub fn umat(&self) -> Option<&Umat> {
        match &self.bulk {
            BulkModel::Umat(u) => Some(u.as_ref()),
            _ => None,
        }
    }

    /// GTN parameters, if the bulk is GTN.
    pub fn gtn(&self) -> Option<&GtnParameters> {
        match &self.bulk {
            BulkModel::Gtn(p) => Some(p),
            BulkModel::Elastic(_) | BulkModel::Umat(_) => None,
        }
    }

    /// A copy with the decohesion effective length set (MPM: L_e = dx/np) and, for the
    /// bifurcation trigger, the analysed normal fixed (1-D: the bar axis).
    pub fn with_decohesion_geometry(
        &self,
        effective_length: f64,
        fixed_normal: Option<Vector3<f64>>,
    ) -> Self {
        let mut s = self.clone();
        if let Some(d) = &mut s.decohesion {
            d.parameters.effective_length = effective_length;
            if let Trigger::Bifurcation {
                fixed_normal: f, ..
            } = &mut d.trigger
            {
                *f = fixed_normal;
            }
        }
        s
    }
}

/// The case key of a parameter named by a kernel's [`ParameterError`].
pub fn parameter_key(name: &str) -> String {
    match name {
        "critical_porosity" | "failure_porosity" => format!("material.coalescence.{name}"),
        "volume_fraction" | "mean_strain" | "mean_stress" | "deviation" => {
            format!("material.nucleation.{name}")
        }
        "normal_strength" | "shear_strength" | "opening_energy" | "shear_energy"
        | "effective_length" => format!("decohesion.{name}"),
        _ => format!("material.{name}"),
    }
}

/// A kernel's parameter error as a case error naming the key.
pub fn parameter_error(file: &Path, e: &ParameterError) -> CaseError {
    CaseError::key(
        file,
        parameter_key(e.name),
        format!(
            "{} is outside the allowed range {}",
            voidlab_kernels::error::show(e.value),
            e.allowed
        ),
    )
}

/// A failure found only when the run meets it that is still bad input, not a numerical
/// failure: a parameter out of range, or a local snap-back (L_e above the D.4 limit, which no
/// step cut can cure). `None` for every other failure.
pub fn input_error_of(
    file: &Path,
    failure: &voidlab_sim::driver::StepFailure,
) -> Option<CaseError> {
    match failure {
        voidlab_sim::driver::StepFailure::Material(e) => material_input_error(file, e),
        _ => None,
    }
}

/// [`input_error_of`] for a kernel error.
pub fn material_input_error(
    file: &Path,
    e: &voidlab_kernels::error::MaterialError,
) -> Option<CaseError> {
    match e {
        voidlab_kernels::error::MaterialError::Parameter(p) => Some(parameter_error(file, p)),
        voidlab_kernels::error::MaterialError::SnapBack { .. } => Some(CaseError::key(
            file,
            "decohesion.effective_length",
            e.to_string(),
        )),
        _ => None,
    }
}

/// Validates `[material]` and `[decohesion]` into a [`MaterialSpec`].
///
/// `tangent` is the `[bifurcation]` tangent choice (continuum when absent), used by the
/// bifurcation trigger; `needs_length` requires `decohesion.effective_length` (point runs).
pub fn material_spec(
    file: &Path,
    material: &MaterialConfig,
    decohesion: Option<&DecohesionConfig>,
    tangent: TangentChoice,
    needs_length: bool,
) -> Result<MaterialSpec, CaseError> {
    material.check_model_keys(file)?;
    if let Some(n) = &material.nucleation {
        match (n.mean_strain, n.mean_stress) {
            (Some(_), Some(_)) => {
                return Err(CaseError::key(
                    file,
                    "material.nucleation.mean_stress",
                    "is exclusive with mean_strain: give mean_strain (strain control) or mean_stress (stress control on sigma_y + sigma_m, Pa)",
                ))
            }
            (None, None) => {
                return Err(CaseError::key(
                    file,
                    "material.nucleation.mean_strain",
                    "missing: give mean_strain (strain control) or mean_stress (stress control on sigma_y + sigma_m, Pa)",
                ))
            }
            _ => {}
        }
    }
    let bulk = match material.model {
        ModelKind::Umat => BulkModel::Umat(Box::new(umat_behaviour(file, material)?)),
        ModelKind::Elastic => BulkModel::Elastic(material.elasticity(file)?),
        ModelKind::Gtn => {
            let elasticity = material.elasticity(file)?;
            let p = GtnParameters {
                elasticity,
                yield_stress: material.yield_stress.unwrap_or(f64::NAN),
                hardening_modulus: material.hardening_modulus.unwrap_or(0.0),
                q1: material.q1.unwrap_or(1.0),
                q2: material.q2.unwrap_or(1.0),
                q3: material.q3.unwrap_or(1.0),
                porosity: material.porosity.unwrap_or(0.0),
                coalescence: material.coalescence.map(|c| Coalescence {
                    critical_porosity: c.critical_porosity,
                    failure_porosity: c.failure_porosity,
                }),
                nucleation: material.nucleation.and_then(|n| {
                    n.mean_strain.map(|mean_strain| Nucleation {
                        volume_fraction: n.volume_fraction,
                        mean_strain,
                        deviation: n.deviation,
                    })
                }),
                stress_nucleation: material.nucleation.and_then(|n| {
                    n.mean_stress.map(|mean_stress| StressNucleation {
                        volume_fraction: n.volume_fraction,
                        mean_stress,
                        deviation: n.deviation,
                    })
                }),
                porosity_update: match material.porosity_update.unwrap_or_default() {
                    PorosityUpdateKind::Exponential => PorosityUpdate::Exponential,
                    PorosityUpdateKind::BackwardEuler => PorosityUpdate::BackwardEuler,
                },
            };
            p.validate().map_err(|e| parameter_error(file, &e))?;
            BulkModel::Gtn(p)
        }
    };
    let decohesion = match decohesion {
        None => None,
        Some(d) => {
            d.check_ranges(file)?;
            let effective_length = match (d.effective_length, needs_length) {
                (Some(l), _) => l,
                (None, true) => {
                    return Err(CaseError::key(
                        file,
                        "decohesion.effective_length",
                        "missing; point runs need L_e = V/A (m, allowed range (0, inf))",
                    ))
                }
                // MPM derives L_e from the particle size; a placeholder until then.
                (None, false) => 1.0,
            };
            let parameters = DecohesionParameters {
                normal_strength: d.normal_strength,
                shear_strength: d.shear_strength,
                opening_energy: d.opening_energy,
                shear_energy: d.shear_energy,
                effective_length,
                jump_direction: match d.jump_direction.unwrap_or_default() {
                    JumpDirectionKind::FixedMode => JumpDirection::FixedMode,
                    JumpDirectionKind::Associated => JumpDirection::Associated,
                },
            };
            parameters
                .validate()
                .map_err(|e| parameter_error(file, &e))?;
            let trigger = match d.trigger {
                TriggerKind::Prescribed => {
                    let n = d.normal.expect("checked by check_ranges");
                    Trigger::Prescribed(Vector3::new(n[0], n[1], n[2]).normalize())
                }
                TriggerKind::Bifurcation => {
                    if material.model != ModelKind::Gtn {
                        return Err(CaseError::key(file, "decohesion.trigger", "\"bifurcation\" needs a softening bulk (model = \"gtn\"); an elastic bulk never localizes. Use \"prescribed\""));
                    }
                    Trigger::Bifurcation {
                        consistent: tangent == TangentChoice::Consistent,
                        fixed_normal: d.normal.map(|n| Vector3::new(n[0], n[1], n[2]).normalize()),
                    }
                }
            };
            Some(DecohesionSpec {
                parameters,
                trigger,
            })
        }
    };
    Ok(MaterialSpec {
        bulk,
        decohesion,
        substepping: None,
    })
}

/// Validates the UMAT keys of `[material]`, loads the library and calls the UMAT once for
/// its elastic reference.
fn umat_behaviour(file: &Path, m: &MaterialConfig) -> Result<Umat, CaseError> {
    let key = |k: &str| format!("material.{k}");
    let library = m.library.as_deref().expect("checked by check_model_keys");
    let symbol = m.symbol.as_deref().unwrap_or("umat_");
    if symbol.is_empty() {
        return Err(CaseError::key(file, key("symbol"), "must not be empty"));
    }
    let ntens = m.ntens.unwrap_or(6);
    if ntens != 6 && ntens != 4 {
        return Err(CaseError::key(
            file,
            key("ntens"),
            format!("{ntens} is not allowed; allowed values are 6 (3-D) and 4 (NDI = 3, NSHR = 1: plane strain)"),
        ));
    }
    let name = m.material_name.as_deref().unwrap_or("UMAT");
    if name.is_empty()
        || name.len() > CMNAME_LEN
        || !name.bytes().all(|b| b.is_ascii_graphic() || b == b' ')
    {
        return Err(CaseError::key(
            file,
            key("material_name"),
            format!("\"{name}\" must be 1 to {CMNAME_LEN} printable ASCII characters (CMNAME is CHARACTER*80)"),
        ));
    }
    let props = m.properties.clone().unwrap_or_default();
    let statev = m.state.clone().unwrap_or_default();
    for (k, values) in [("properties", &props), ("state", &statev)] {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(CaseError::key(
                file,
                key(k),
                format!("entry {} is not a finite number", i + 1),
            ));
        }
    }
    if let Some(b) = umat::bundled(library) {
        if let Some(n) = b.state_length.map(|f| f(ntens)) {
            if statev.len() != n {
                return Err(CaseError::key(
                    file,
                    key("state"),
                    format!(
                        "has {} entries; \"@{}\" needs NSTATV = {n} with NTENS = {ntens}",
                        statev.len(),
                        b.name
                    ),
                ));
            }
        }
        if let Some((lo, hi)) = b.properties {
            if !(lo..=hi).contains(&props.len()) {
                return Err(CaseError::key(
                    file,
                    key("properties"),
                    format!(
                        "has {} entries; \"@{}\" takes {lo} to {hi}: {}",
                        props.len(),
                        b.name,
                        b.properties_doc
                    ),
                ));
            }
        }
    }
    let base = file.parent().unwrap_or(Path::new("."));
    let loaded = umat::load(library, symbol, base)
        .map_err(|e| CaseError::key(file, key(e.key), e.message))?;
    Umat::new(loaded, props, statev, name, ntens).map_err(|e| {
        CaseError::key(
            file,
            key("library"),
            format!("{}; check `properties` (NPROPS) and `state` (NSTATV) against what the UMAT expects", e.0),
        )
    })
}

/// Passes a bulk behaviour through unchanged (no decohesion), with the same output type as
/// [`WithDecohesion`].
struct Plain<V>(V);

impl<V: BehaviourVisitor> BehaviourVisitor for Plain<V> {
    type Output = Result<V::Output, ParameterError>;
    fn visit<B: Behaviour + Clone + 'static>(self, bulk: B) -> Self::Output {
        Ok(self.0.visit(bulk))
    }
}

/// The substepping step of [`dispatch`]: wraps the behaviour in [`Substepped`] when the
/// spec asks for it.
struct WithSubstepping<V> {
    max_porosity_growth: Option<f64>,
    inner: V,
}

impl<V: BehaviourVisitor> BehaviourVisitor for WithSubstepping<V> {
    type Output = V::Output;
    fn visit<B: Behaviour + Clone + 'static>(self, b: B) -> Self::Output {
        match self.max_porosity_growth {
            Some(g) => self.inner.visit(Substepped::new(b, g)),
            None => self.inner.visit(b),
        }
    }
}

/// Calls `w` with the concrete bulk behaviour (the first step of [`dispatch`]).
fn dispatch_bulk<T, W>(bulk: &BulkModel, w: W) -> Result<T, ParameterError>
where
    W: BehaviourVisitor<Output = Result<T, ParameterError>>,
{
    match bulk {
        BulkModel::Elastic(e) => w.visit(Elastic::new(*e)),
        BulkModel::Gtn(p) => gtn::dispatch(*p, w)?,
        BulkModel::Umat(u) => w.visit(u.as_ref().clone()),
    }
}

/// Calls `visitor` with the concrete behaviour of `spec`, chosen in a chain with one step
/// per effect:
///
/// ```text
/// bulk (elastic | GTN, itself a chain over hardening, coalescence, nucleation | UMAT)
///   → decohesion (none | prescribed onset | bifurcation onset)
///     → substepping (none | porosity-growth bound)  → visitor
/// ```
/// An effect adds one step with one arm per option, not a doubling of the cases written out.
pub fn dispatch<V: BehaviourVisitor>(
    spec: &MaterialSpec,
    visitor: V,
) -> Result<V::Output, ParameterError> {
    let visitor = WithSubstepping {
        max_porosity_growth: spec.substepping,
        inner: visitor,
    };
    let Some(d) = spec.decohesion else {
        return dispatch_bulk(&spec.bulk, Plain(visitor));
    };
    match d.trigger {
        Trigger::Prescribed(normal) => dispatch_bulk(
            &spec.bulk,
            WithDecohesion {
                parameters: d.parameters,
                onset: PrescribedOnset { normal },
                inner: visitor,
            },
        ),
        Trigger::Bifurcation {
            consistent,
            fixed_normal,
        } => dispatch_bulk(
            &spec.bulk,
            WithDecohesion {
                parameters: d.parameters,
                onset: BifurcationOnset {
                    use_consistent_tangent: consistent,
                    fixed_normal,
                },
                inner: visitor,
            },
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_key_works() {
        assert_eq!(parameter_key("young"), "material.young");
        assert_eq!(
            parameter_key("failure_porosity"),
            "material.coalescence.failure_porosity"
        );
        assert_eq!(parameter_key("deviation"), "material.nucleation.deviation");
        assert_eq!(parameter_key("opening_energy"), "decohesion.opening_energy");
    }
}
