//! From validated case tables to one concrete, monomorphised behaviour.

use std::path::Path;

use crate::case::material::ModelKind;
use crate::case::{CaseError, DecohesionConfig, MaterialConfig};
use crate::elastic::Elastic;
use crate::elasticity::IsotropicElasticity;
use crate::material::BehaviourVisitor;

/// The bulk model of a case.
#[derive(Debug, Clone)]
pub enum BulkModel {
    /// Linear elasticity.
    Elastic(IsotropicElasticity),
}

/// A validated material: bulk model plus optional decohesion.
#[derive(Debug, Clone)]
pub struct MaterialSpec {
    /// The bulk model.
    pub bulk: BulkModel,
    /// The decohesion table, if the case asks for it.
    pub decohesion: Option<DecohesionConfig>,
}

impl MaterialSpec {
    /// Elastic constants of the bulk.
    pub fn elasticity(&self) -> IsotropicElasticity {
        match &self.bulk {
            BulkModel::Elastic(e) => *e,
        }
    }

    /// The stress scale used for tolerances and formulas (yield stress, or E/1000).
    pub fn yield_stress(&self) -> Option<f64> {
        match &self.bulk {
            BulkModel::Elastic(_) => None,
        }
    }
}

/// Validates `[material]` (and `[decohesion]`) into a [`MaterialSpec`].
pub fn material_spec(
    file: &Path,
    material: &MaterialConfig,
    decohesion: Option<&DecohesionConfig>,
) -> Result<MaterialSpec, CaseError> {
    material.check_model_keys(file)?;
    let elasticity = material.elasticity(file)?;
    let bulk = match material.model {
        ModelKind::Elastic => BulkModel::Elastic(elasticity),
        ModelKind::Gtn => {
            return Err(CaseError::key(
                file,
                "material.model",
                "\"gtn\" is not available in this build yet",
            ))
        }
    };
    if let Some(d) = decohesion {
        d.check_ranges(file)?;
        return Err(CaseError::key(
            file,
            "decohesion",
            "the decohesion effect is not available in this build yet",
        ));
    }
    Ok(MaterialSpec {
        bulk,
        decohesion: decohesion.cloned(),
    })
}

/// Calls `visitor` with the concrete behaviour of `spec`.
pub fn dispatch<V: BehaviourVisitor>(spec: &MaterialSpec, visitor: V) -> V::Output {
    match &spec.bulk {
        BulkModel::Elastic(e) => visitor.visit(Elastic::new(*e)),
    }
}
