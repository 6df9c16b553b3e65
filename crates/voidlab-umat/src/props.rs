//! The PROPS card: the 13 material constants mapped onto the kernel's [`GtnParameters`].
//!
//! ```text
//! PROPS = (E, ν, σ0, H, q1, q2, q3, f0, f_c, f_F, f_N, ε_N, s_N)
//! f_c = f_F = 0: no coalescence (f* = f);   f_N = 0: no nucleation (ε_N, s_N unused)
//! ```
//! The porosity growth is integrated exactly (the kernel's default exponential update,
//! theory A.4). The ranges are the kernel's own ([`GtnParameters::validate`]); an error names
//! the PROPS slot, the symbol and the range.

use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::error::ParameterError;
use voidlab_kernels::gtn::{Coalescence, GtnParameters, Nucleation, PorosityUpdate};

use crate::input::InputError;

/// The number of material constants (NPROPS).
pub const NPROPS: usize = 13;

/// Each PROPS slot: the symbol, its meaning, and the kernel's parameter name.
pub const PROPS: [(&str, &str, &str); NPROPS] = [
    ("E", "Young's modulus (Pa)", "young"),
    ("nu", "Poisson's ratio", "poisson"),
    ("sigma0", "initial matrix flow stress (Pa)", "yield_stress"),
    (
        "H",
        "linear matrix hardening modulus (Pa)",
        "hardening_modulus",
    ),
    ("q1", "Tvergaard's q1", "q1"),
    ("q2", "Tvergaard's q2", "q2"),
    ("q3", "Tvergaard's q3", "q3"),
    ("f0", "initial porosity", "porosity"),
    (
        "f_c",
        "critical porosity of coalescence",
        "critical_porosity",
    ),
    ("f_F", "porosity at failure", "failure_porosity"),
    (
        "f_N",
        "volume fraction of nucleating particles",
        "volume_fraction",
    ),
    ("eps_N", "mean matrix strain of nucleation", "mean_strain"),
    (
        "s_N",
        "standard deviation of nucleation strain",
        "deviation",
    ),
];

/// The kernel parameters of a PROPS card, validated.
///
/// # Errors
/// An [`InputError`] naming the slot (`PROPS(3) sigma0 ...`) and its allowed range, or the
/// count when NPROPS is not 13.
pub fn parameters(props: &[f64]) -> Result<GtnParameters, InputError> {
    if props.len() != NPROPS {
        return Err(InputError(format!(
            "NPROPS = {} but the GTN UMAT takes exactly {NPROPS} constants ({})",
            props.len(),
            PROPS.map(|p| p.0).join(", ")
        )));
    }
    let p = |i: usize| props[i];
    let elasticity = IsotropicElasticity::new(p(0), p(1)).map_err(named)?;
    let coalescence = (p(8) != 0.0 || p(9) != 0.0).then_some(Coalescence {
        critical_porosity: p(8),
        failure_porosity: p(9),
    });
    let nucleation = (p(10) != 0.0).then_some(Nucleation {
        volume_fraction: p(10),
        mean_strain: p(11),
        deviation: p(12),
    });
    let params = GtnParameters {
        elasticity,
        yield_stress: p(2),
        hardening_modulus: p(3),
        q1: p(4),
        q2: p(5),
        q3: p(6),
        porosity: p(7),
        coalescence,
        nucleation,
        stress_nucleation: None,
        porosity_update: PorosityUpdate::Exponential,
    };
    params.validate().map_err(named)?;
    Ok(params)
}

/// A kernel parameter error restated with its PROPS slot.
fn named(e: ParameterError) -> InputError {
    match PROPS.iter().position(|p| p.2 == e.name) {
        Some(i) => InputError(format!(
            "PROPS({}) {} ({}) = {} is outside the allowed range {}",
            i + 1,
            PROPS[i].0,
            PROPS[i].1,
            voidlab_kernels::error::show(e.value),
            e.allowed
        )),
        None => InputError(format!("PROPS: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEEL: [f64; NPROPS] = [
        210e9, 0.3, 300e6, 1e9, 1.5, 1.0, 2.25, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];

    #[test]
    fn parameters_works() {
        let p = parameters(&STEEL).unwrap();
        assert_eq!(p.elasticity.young(), 210e9);
        assert_eq!((p.yield_stress, p.hardening_modulus), (300e6, 1e9));
        assert_eq!((p.q1, p.q2, p.q3, p.porosity), (1.5, 1.0, 2.25, 0.01));
        assert!(p.coalescence.is_none() && p.nucleation.is_none());
        assert_eq!(p.porosity_update, PorosityUpdate::Exponential);
        let mut props = STEEL;
        props[8..].copy_from_slice(&[0.15, 0.25, 0.04, 0.3, 0.1]);
        let p = parameters(&props).unwrap();
        assert_eq!(p.coalescence.unwrap().failure_porosity, 0.25);
        assert_eq!(p.nucleation.unwrap().deviation, 0.1);
    }

    #[test]
    fn parameters_handles_errors() {
        let mut props = STEEL;
        props[2] = -1.0;
        let e = parameters(&props).unwrap_err().0;
        assert!(e.starts_with("PROPS(3) sigma0"), "{e}");
        assert!(e.contains("(0, inf)"), "{e}");
        let mut props = STEEL;
        props[1] = 0.5;
        assert!(parameters(&props).unwrap_err().0.starts_with("PROPS(2) nu"));
        let mut props = STEEL;
        props[8..10].copy_from_slice(&[0.2, 0.1]);
        assert!(parameters(&props)
            .unwrap_err()
            .0
            .starts_with("PROPS(10) f_F"));
        let mut props = STEEL;
        props[10..].copy_from_slice(&[0.04, 0.3, 0.0]);
        assert!(parameters(&props)
            .unwrap_err()
            .0
            .starts_with("PROPS(13) s_N"));
        let e = parameters(&STEEL[..12]).unwrap_err().0;
        assert!(e.contains("NPROPS = 12"), "{e}");
    }
}
