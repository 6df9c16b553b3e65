//! Named closed-form references for `[[check]] formula = "..."`.
//!
//! Each formula computes the reference value of the check's quantity from the material and
//! the row (time, strains, …) the check reads; none of them calls the return map. Sources:
//! theory B (GTN), D.3–D.5 (decohesion), E.1–E.3 (elastic impact). The list is also in
//! `docs/cases.md`. The MPM formulas read the scene from the row: `target_thickness`,
//! `flyer_thickness`, `end_time` and `density` (see [`crate::app::mpm::formula_row`]).

use crate::app::build::MaterialSpec;
use crate::checks::Row;
use voidlab_kernels::gtn::{closed_form, effective_porosity, GtnParameters};
use voidlab_kernels::tensor;

/// Every formula with a one-line description.
pub const FORMULAS: &[(&str, &str)] = &[
    ("elastic_stress", "σ = C : ε of the row's strain (quantity s11…s12, mean_stress or von_mises)"),
    ("gtn_hydrostatic_limit", "B.1: σ_m,lim = (2σ0/(3q2)) arccosh((1+q3 f0²)/(2 q1 f0)) (quantity mean_stress)"),
    ("gtn_hydrostatic_path", "B.2: exact hydrostatic strain path at the row's e_v = tr ε (quantity mean_stress, porosity or matrix_plastic_strain)"),
    ("gtn_pure_shear_plateau", "B.3: σ12 = σ0 sqrt(1 − 2 q1 f* + q3 f*²)/√3 at the row's porosity (quantity s12)"),
    ("gtn_uniaxial_stress_yield", "B.4: first yield s of (s/σ0)² + 2 q1 f0 cosh(q2 s/(2σ0)) = 1 + q3 f0² (quantity s11)"),
    ("gtn_uniaxial_stress", "B.4: RK4 (20,000 steps) of the uniaxial-stress ODE at the row's e11 (quantity s11 or porosity); with coalescence only while f ≤ f_c"),
    ("von_mises_uniaxial_stress", "J2 with linear hardening: σ = E e (elastic), (σ0 + H e)/(1 + H/E) beyond yield (quantity s11)"),
    ("decohesion_opening_energy", "D.3: G_I (quantity decohesion_energy_per_area)"),
    ("decohesion_shear_energy", "D.3: G_II (quantity decohesion_energy_per_area)"),
    ("decohesion_uniaxial_strain", "D.5: σ11(e) of an elastic bulk with a mode-I crack normal to e1 (quantity s11)"),
    ("elastic_arrival_time", "E.1, E.3: t = h_t/c_L, c_L = sqrt(M/ρ), the elastic wave's arrival at the free surface (MPM quantity arrival_time)"),
    ("elastic_interface_gap", "E.3: flyer–target gap v·clamp(t_end − 2h_t/c_L, 0, 2h_f/c_L) of an elastic symmetric impact, h_f ≤ h_t, t_end ≤ 4h_t/c_L (MPM quantity interface_gap)"),
];

/// True if `name` is a known formula.
pub fn known(name: &str) -> bool {
    FORMULAS.iter().any(|(n, _)| *n == name)
}

/// The stress quantities [`stress_quantity`] reads.
const STRESS_QUANTITIES: [&str; 8] = [
    "s11",
    "s22",
    "s33",
    "s23",
    "s13",
    "s12",
    "mean_stress",
    "von_mises",
];

/// Whether formula `name` gives a value for `quantity` with this material, decided before
/// the run (so that a check it cannot serve is bad input, not a failed check).
pub fn supports(spec: &MaterialSpec, name: &str, quantity: &str) -> Result<(), String> {
    let (quantities, needs): (&[&str], Option<&str>) = match name {
        "elastic_stress" => (&STRESS_QUANTITIES, None),
        "gtn_hydrostatic_limit" => (&["mean_stress"], Some("gtn")),
        "gtn_hydrostatic_path" => (
            &[
                "mean_stress",
                "s11",
                "s22",
                "s33",
                "porosity",
                "matrix_plastic_strain",
            ],
            Some("gtn"),
        ),
        "gtn_pure_shear_plateau" => (&["s12"], Some("gtn")),
        "gtn_uniaxial_stress_yield" => (&["s11"], Some("gtn")),
        "gtn_uniaxial_stress" => (&["s11", "von_mises", "porosity"], Some("gtn")),
        "von_mises_uniaxial_stress" => (&["s11"], Some("von_mises")),
        "decohesion_opening_energy" | "decohesion_shear_energy" => (
            &["decohesion_energy_per_area", "dissipation_per_area"],
            Some("decohesion"),
        ),
        "decohesion_uniaxial_strain" => (&["s11", "s22", "s33"], Some("decohesion")),
        "elastic_arrival_time" => (&["arrival_time"], Some("elastic")),
        "elastic_interface_gap" => (&["interface_gap"], Some("elastic")),
        other => return Err(format!("unknown formula \"{other}\"")),
    };
    if !quantities.contains(&quantity) {
        return Err(format!(
            "formula {name} gives no value for quantity \"{quantity}\"; it gives {}",
            quantities.join(", ")
        ));
    }
    match needs {
        Some("gtn") if spec.gtn().is_none() => {
            Err(format!("formula {name} needs model = \"gtn\""))
        }
        Some("von_mises")
            if spec
                .gtn()
                .is_none_or(|p| {
                    p.porosity != 0.0 || p.nucleation.is_some() || p.stress_nucleation.is_some()
                }) =>
        {
            Err(format!(
                "formula {name} needs model = \"gtn\" with porosity = 0 and no nucleation (von Mises)"
            ))
        }
        Some("decohesion") if spec.decohesion.is_none() => {
            Err(format!("formula {name} needs [decohesion]"))
        }
        Some("elastic") if spec.gtn().is_some() || spec.decohesion.is_some() => Err(format!(
            "formula {name} needs model = \"elastic\" without [decohesion] (an elastic impact)"
        )),
        _ => Ok(()),
    }
}

fn get(row: &Row, key: &str) -> Result<f64, String> {
    row.get(key)
        .copied()
        .ok_or_else(|| format!("the row has no `{key}`"))
}

fn strain_of(row: &Row) -> Result<tensor::Mandel, String> {
    let mut c = [0.0; 6];
    for (i, n) in tensor::COMPONENT_NAMES.iter().enumerate() {
        c[i] = get(row, &format!("e{n}"))?;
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

fn gtn_of(spec: &MaterialSpec) -> Result<&GtnParameters, String> {
    spec.gtn()
        .ok_or_else(|| "needs model = \"gtn\"".to_string())
}

fn wrong(name: &str, quantity: &str) -> String {
    format!("formula {name} has no value for quantity `{quantity}`")
}

/// Evaluates formula `name` for `quantity` on `row`.
pub fn evaluate(spec: &MaterialSpec, name: &str, quantity: &str, row: &Row) -> Result<f64, String> {
    match name {
        "elastic_stress" => stress_quantity(&spec.elasticity().stress(&strain_of(row)?), quantity),
        n if n.starts_with("gtn_") || n.starts_with("von_mises_") => {
            gtn_formula(gtn_of(spec)?, name, quantity, row)
        }
        n if n.starts_with("decohesion_") => decohesion_formula(spec, name, quantity, row),
        n if n.starts_with("elastic_") => flyer_plate_formula(spec, name, row),
        other => Err(format!("unknown formula {other}")),
    }
}

/// The GTN closed forms of theory B (and von Mises, f = 0).
fn gtn_formula(p: &GtnParameters, name: &str, quantity: &str, row: &Row) -> Result<f64, String> {
    match name {
        "gtn_hydrostatic_limit" => {
            let fs = effective_porosity(p, p.porosity);
            Ok(closed_form::hydrostatic_limit_stress(
                p.yield_stress,
                p.q1,
                p.q2,
                p.q3,
                fs,
            ))
        }
        "gtn_hydrostatic_path" => {
            let ev = get(row, "e11")? + get(row, "e22")? + get(row, "e33")?;
            let h = closed_form::hydrostatic_path(p, ev).map_err(|e| e.to_string())?;
            match quantity {
                "mean_stress" | "s11" | "s22" | "s33" => Ok(h.mean_stress),
                "porosity" => Ok(h.porosity),
                "matrix_plastic_strain" => Ok(h.matrix_plastic_strain),
                q => Err(wrong(name, q)),
            }
        }
        "gtn_pure_shear_plateau" => {
            let fs = effective_porosity(p, get(row, "porosity")?);
            Ok(closed_form::pure_shear_plateau(
                p.yield_stress,
                p.q1,
                p.q3,
                fs,
            ))
        }
        "gtn_uniaxial_stress_yield" => Ok(closed_form::uniaxial_stress_yield(
            p.yield_stress,
            p.q1,
            p.q2,
            p.q3,
            effective_porosity(p, p.porosity),
        )),
        "gtn_uniaxial_stress" => {
            // With coalescence f* = f up to f_c, so the ODE without it holds until f reaches f_c.
            let mut p = *p;
            let critical = p.coalescence.take().map(|c| c.critical_porosity);
            let e11 = get(row, "e11")?;
            let (s, f) =
                closed_form::uniaxial_stress_path(&p, e11, 20_000).map_err(|e| e.to_string())?;
            if let Some(fc) = critical.filter(|fc| f > *fc) {
                return Err(format!(
                    "the B.4 ODE holds only while f <= f_c = {fc}; at e11 = {e11} it gives f = {f}"
                ));
            }
            match quantity {
                "s11" | "von_mises" => Ok(s),
                "porosity" => Ok(f),
                q => Err(wrong(name, q)),
            }
        }
        "von_mises_uniaxial_stress" => {
            if p.porosity != 0.0 || p.nucleation.is_some() || p.stress_nucleation.is_some() {
                return Err("needs porosity = 0 and no nucleation (von Mises)".into());
            }
            let (e, h, s0) = (p.elasticity.young(), p.hardening_modulus, p.yield_stress);
            let eps = get(row, "e11")?;
            let s = if (e * eps).abs() <= s0 {
                e * eps
            } else {
                eps.signum() * (s0 + h * eps.abs()) / (1.0 + h / e)
            };
            Ok(s)
        }
        other => Err(format!("unknown formula {other}")),
    }
}

/// The decohesion closed forms of theory D (a crack in an elastic bulk).
fn decohesion_formula(
    spec: &MaterialSpec,
    name: &str,
    quantity: &str,
    row: &Row,
) -> Result<f64, String> {
    match name {
        "decohesion_opening_energy" | "decohesion_shear_energy" => {
            let d = spec.decohesion.ok_or("needs [decohesion]")?;
            Ok(if name == "decohesion_opening_energy" {
                d.parameters.opening_energy
            } else {
                d.parameters.shear_energy
            })
        }
        "decohesion_uniaxial_strain" => {
            let d = spec.decohesion.ok_or("needs [decohesion]")?;
            let el = spec.elasticity();
            let (m, tn0, le) = (
                el.p_wave(),
                d.parameters.normal_strength,
                d.parameters.effective_length,
            );
            let sm = tn0 / (2.0 * d.parameters.opening_energy);
            let e = get(row, "e11")?;
            let (e0, ef) = (tn0 / m, 1.0 / (sm * le));
            let s11 = if e <= e0 {
                m * e
            } else if e <= ef {
                tn0 * (1.0 - sm * le * e) / (1.0 - sm * le * tn0 / m)
            } else {
                0.0
            };
            match quantity {
                "s11" => Ok(s11),
                "s22" | "s33" => Ok(el.lame() / m * s11),
                q => Err(wrong(name, q)),
            }
        }
        other => Err(format!("unknown formula {other}")),
    }
}

/// The elastic flyer-plate closed forms of theory E.1 (the row holds the scene).
fn flyer_plate_formula(spec: &MaterialSpec, name: &str, row: &Row) -> Result<f64, String> {
    match name {
        "elastic_arrival_time" => Ok(get(row, "target_thickness")? / wave_speed(spec, row)?),
        "elastic_interface_gap" => {
            let c = wave_speed(spec, row)?;
            let (ht, hf) = (get(row, "target_thickness")?, get(row, "flyer_thickness")?);
            let (t, v) = (get(row, "end_time")?, get(row, "impact_velocity")?);
            if hf > ht || t > 4.0 * ht / c {
                return Err(format!(
                    "the closed form needs h_f <= h_t and t_end <= 4 h_t/c_L = {:e} s",
                    4.0 * ht / c
                ));
            }
            Ok(v * (t - 2.0 * ht / c).clamp(0.0, 2.0 * hf / c))
        }
        other => Err(format!("unknown formula {other}")),
    }
}

/// The longitudinal wave speed c_L = sqrt(M/ρ), M = E(1 − ν)/((1 + ν)(1 − 2ν)) (theory E.1),
/// from the material's constants and the row's `density`.
fn wave_speed(spec: &MaterialSpec, row: &Row) -> Result<f64, String> {
    let el = spec.elasticity();
    let (e, nu) = (el.young(), el.poisson());
    let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    Ok((m / get(row, "density")?).sqrt())
}

/// [`gtn_localization_residual`] at the state of a row (its stresses s11…s12, `porosity` and
/// `matrix_plastic_strain`); `None` where the row lacks them or Q is undefined.
pub fn localization_residual_of_row(p: &GtnParameters, row: &Row) -> Option<f64> {
    let mut c = [0.0; 6];
    for (i, n) in tensor::COMPONENT_NAMES.iter().enumerate() {
        c[i] = *row.get(&format!("s{n}"))?;
    }
    gtn_localization_residual(
        p,
        &tensor::from_components(c),
        *row.get("porosity")?,
        *row.get("matrix_plastic_strain")?,
    )
}

/// The GTN localization criterion at a state in closed form (theory A.7, C.2, C.5), written
/// independently of the kernel's tangent code:
///
/// ```text
/// Q = Φ_q N + (Φ_m/3) I,  N = (3/2) s/q,   W = (q Φ_q + σ_m Φ_m)/((1 − f) σ_y)
/// H_p = −[Φ_σy σ_y' W + Φ_f* κ ((1 − f) Φ_m + A W)]
/// D_ep = C − (C:Q)⊗(Q:C)/(Q:C:Q + H_p)  loses ellipticity iff  H_p ≤ H_crit = max_n H(n)  (C.2)
/// residual = (H_p − H_crit)/(Q:C:Q)     (> 0 stable, 0 at the onset)
/// ```
/// Returns `None` at an elastic or stress-free state, where Q is not defined by a plastic flow,
/// and for stress-controlled nucleation, whose rate term this form does not carry.
pub fn gtn_localization_residual(
    p: &GtnParameters,
    stress: &tensor::Mandel,
    porosity: f64,
    matrix_plastic_strain: f64,
) -> Option<f64> {
    if p.stress_nucleation.is_some() {
        return None;
    }
    let el = &p.elasticity;
    let sy = p.yield_stress + p.hardening_modulus * matrix_plastic_strain;
    let fs = effective_porosity(p, porosity);
    let kappa = match p.coalescence {
        Some(c) if porosity > c.critical_porosity && porosity < c.failure_porosity => {
            (voidlab_kernels::gtn::ultimate_porosity(p.q1, p.q3) - c.critical_porosity)
                / (c.failure_porosity - c.critical_porosity)
        }
        Some(c) if porosity >= c.failure_porosity => 0.0,
        _ => 1.0,
    };
    let sm = tensor::mean(stress);
    let s = tensor::deviator(stress);
    let q = tensor::von_mises(stress);
    if q <= 0.0 || sy <= 0.0 {
        return None;
    }
    let x = 1.5 * p.q2 * sm / sy;
    let (sh, ch) = (x.sinh(), x.cosh());
    let phi_q = 2.0 * q / (sy * sy);
    let phi_m = 3.0 * p.q1 * p.q2 * fs * sh / sy;
    let phi_f = 2.0 * p.q1 * ch - 2.0 * p.q3 * fs;
    let phi_sy = -2.0 * q * q / (sy * sy * sy) - 3.0 * p.q1 * p.q2 * fs * sm * sh / (sy * sy);
    let w = (q * phi_q + sm * phi_m) / ((1.0 - porosity) * sy);
    // nucleation acts in tension only, as in the kernel (theory A.4)
    let a = p.nucleation.filter(|_| sm > 0.0).map_or(0.0, |n| {
        let z = (matrix_plastic_strain - n.mean_strain) / n.deviation;
        n.volume_fraction / (n.deviation * (2.0 * std::f64::consts::PI).sqrt())
            * (-0.5 * z * z).exp()
    });
    let hp =
        -(phi_sy * p.hardening_modulus * w + phi_f * kappa * ((1.0 - porosity) * phi_m + a * w));
    let normal = 1.5 * s / q * phi_q + phi_m / 3.0 * tensor::identity();
    let qcq = normal.dot(&(el.stiffness() * normal));
    let crit =
        voidlab_kernels::bifurcation::closed_form::rank_one_critical_modulus(el, &normal, &normal)?;
    Some((hp - crit.modulus) / qcq)
}
