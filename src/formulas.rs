//! Named closed-form references for `[[check]] formula = "..."`.
//!
//! Each formula computes the reference value of the check's quantity from the material and
//! the row (time, strains, …) the check reads. The list, with equations and sources, is in
//! `docs/cases.md`.

use crate::app::build::MaterialSpec;
use crate::checks::Row;
use crate::tensor;

/// Names of every formula, with a one-line description (shown in docs and errors).
pub const FORMULAS: &[(&str, &str)] = &[(
    "elastic_stress",
    "σ = C : ε of the row's strain (quantity s11…s12, mean_stress or von_mises)",
)];

/// True if `name` is a known formula.
pub fn known(name: &str) -> bool {
    FORMULAS.iter().any(|(n, _)| *n == name)
}

fn strain_of(row: &Row) -> Result<tensor::Mandel, String> {
    let mut c = [0.0; 6];
    for (i, n) in tensor::COMPONENT_NAMES.iter().enumerate() {
        c[i] = *row
            .get(&format!("e{n}"))
            .ok_or_else(|| format!("the row has no e{n}"))?;
    }
    Ok(tensor::from_components(c))
}

/// Reads the quantity named `quantity` from a stress tensor (s11…s12, mean_stress, von_mises).
pub fn stress_quantity(stress: &tensor::Mandel, quantity: &str) -> Result<f64, String> {
    match quantity {
        "mean_stress" => Ok(tensor::mean(stress)),
        "von_mises" => Ok(tensor::von_mises(stress)),
        q => {
            let c = q
                .strip_prefix('s')
                .and_then(|c| tensor::COMPONENT_NAMES.iter().position(|n| *n == c));
            c.map(|i| tensor::to_components(stress)[i])
                .ok_or_else(|| format!("quantity `{q}` is not a stress quantity"))
        }
    }
}

/// Evaluates formula `name` for `quantity` on `row`.
pub fn evaluate(spec: &MaterialSpec, name: &str, quantity: &str, row: &Row) -> Result<f64, String> {
    match name {
        "elastic_stress" => stress_quantity(&spec.elasticity().stress(&strain_of(row)?), quantity),
        other => Err(format!("unknown formula {other}")),
    }
}
