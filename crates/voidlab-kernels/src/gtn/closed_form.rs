//! Analytic and semi-analytic references for a single GTN material point (theory B).
//!
//! These are independent of the return map: they use the yield condition and the flow rule
//! in closed form (B.1, B.2, B.3) or integrate the rate equations with RK4 (B.4).

use super::parameters::GtnParameters;
use crate::error::ParameterError;

/// Hydrostatic limit stress (theory B.1): the mean stress at which Φ = 0 with q = 0.
///
/// ```text
/// σ_m,lim = (2 σ_y/(3 q2)) arccosh((1 + q3 f*²)/(2 q1 f*))     (= (2/3) σ_y ln(1/f) for q = 1,1,1)
/// ```
/// Positive (the tensile limit; the compressive one is its negative). +∞ for f* = 0,
/// 0 for f* ≥ f_u.
pub fn hydrostatic_limit_stress(yield_stress: f64, q1: f64, q2: f64, q3: f64, fs: f64) -> f64 {
    if fs <= 0.0 {
        return f64::INFINITY;
    }
    let z = (1.0 + q3 * fs * fs) / (2.0 * q1 * fs);
    if z <= 1.0 {
        return 0.0;
    }
    2.0 * yield_stress / (3.0 * q2) * (z + (z * z - 1.0).sqrt()).ln()
}

/// One point of the hydrostatic strain-controlled path (theory B.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydrostaticPoint {
    /// Porosity f.
    pub porosity: f64,
    /// Mean stress σ_m (Pa).
    pub mean_stress: f64,
    /// Total volumetric strain e_v = tr ε.
    pub volumetric_strain: f64,
    /// Plastic volumetric strain ε_v,p = ln((1 − f_0)/(1 − f)).
    pub plastic_volumetric_strain: f64,
    /// Matrix plastic strain ε_M.
    pub matrix_plastic_strain: f64,
}

fn require_plain(params: &GtnParameters, formula: &str) -> Result<(), ParameterError> {
    params.validate()?;
    if params.hardening_modulus != 0.0 {
        return Err(ParameterError::new(
            "hardening_modulus",
            params.hardening_modulus,
            format!("[0, 0] (closed form {formula} is for a non-hardening matrix)"),
        ));
    }
    if let Some(f) = params
        .nucleation
        .map(|n| n.volume_fraction)
        .or(params.stress_nucleation.map(|n| n.volume_fraction))
    {
        return Err(ParameterError::new(
            "volume_fraction",
            f,
            format!("absent (closed form {formula} has no nucleation)"),
        ));
    }
    if let Some(c) = params.coalescence {
        return Err(ParameterError::new(
            "critical_porosity",
            c.critical_porosity,
            format!("absent (closed form {formula} has no coalescence)"),
        ));
    }
    if params.porosity <= 0.0 {
        return Err(ParameterError::new(
            "porosity",
            params.porosity,
            format!("(0, f_u) (closed form {formula} needs voids)"),
        ));
    }
    Ok(())
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// Composite 8-point Gauss–Legendre quadrature of `g` over [a, b] on `panels` panels.
fn quadrature(g: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|i| {
            let mid = a + (i as f64 + 0.5) * h;
            GL8.iter()
                .map(|&(x, w)| w * g(mid + 0.5 * h * x))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// The plastic hydrostatic path at porosity f (theory B.2, parametric form).
///
/// ```text
/// ε_v,p(f) = ln((1 − f_0)/(1 − f)),  σ_m(f) = ± σ_m,lim(f),  e_v(f) = ε_v,p(f) + σ_m(f)/K
/// ε_M(f) = ∫_{f0}^{f} σ_m(g) dg / (σ_y (1 − g)²)          (± : f > f_0 tension, f < f_0 compression)
/// ```
/// ε_M uses 8-point Gauss–Legendre on 400 panels (relative error below 1e-13 here).
pub fn hydrostatic_path_at_porosity(
    params: &GtnParameters,
    f: f64,
) -> Result<HydrostaticPoint, ParameterError> {
    require_plain(params, "B.2")?;
    let (f0, sy) = (params.porosity, params.yield_stress);
    let sign = if f >= f0 { 1.0 } else { -1.0 };
    let lim = |g: f64| hydrostatic_limit_stress(sy, params.q1, params.q2, params.q3, g);
    let sm = sign * lim(f);
    let ev_p = ((1.0 - f0) / (1.0 - f)).ln();
    let em = quadrature(|g| sign * lim(g) / (sy * (1.0 - g) * (1.0 - g)), f0, f, 400);
    Ok(HydrostaticPoint {
        porosity: f,
        mean_stress: sm,
        volumetric_strain: ev_p + sm / params.elasticity.bulk(),
        plastic_volumetric_strain: ev_p,
        matrix_plastic_strain: em,
    })
}

/// The hydrostatic strain-controlled path at total volumetric strain e_v = tr ε, monotonic
/// from 0 (theory B.2, the inverse of [`hydrostatic_path_at_porosity`] by bisection on f).
///
/// ```text
/// |e_v| ≤ σ_m,lim(f_0)/K:  σ_m = K e_v, f = f_0;   else  e_v(f) = e_v solved for f
/// ```
/// The plastic branch is monotone in f when 1/(1 − f) > |dσ_m,lim/df|/K (true for the
/// steel of theory 0 with f_0 ≥ 1e-3).
pub fn hydrostatic_path(
    params: &GtnParameters,
    volumetric_strain: f64,
) -> Result<HydrostaticPoint, ParameterError> {
    require_plain(params, "B.2")?;
    let k = params.elasticity.bulk();
    let f0 = params.porosity;
    let lim0 = hydrostatic_limit_stress(params.yield_stress, params.q1, params.q2, params.q3, f0);
    if volumetric_strain.abs() * k <= lim0 {
        return Ok(HydrostaticPoint {
            porosity: f0,
            mean_stress: k * volumetric_strain,
            volumetric_strain,
            plastic_volumetric_strain: 0.0,
            matrix_plastic_strain: 0.0,
        });
    }
    let fu = super::porosity::ultimate_porosity(params.q1, params.q3);
    let ev_of = |f: f64| -> f64 {
        let sign = if f >= f0 { 1.0 } else { -1.0 };
        ((1.0 - f0) / (1.0 - f)).ln()
            + sign
                * hydrostatic_limit_stress(params.yield_stress, params.q1, params.q2, params.q3, f)
                / k
    };
    if volumetric_strain > 0.0 {
        let (mut lo, mut hi) = (f0, fu);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if ev_of(mid) < volumetric_strain {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hydrostatic_path_at_porosity(params, 0.5 * (lo + hi))
    } else {
        // compaction drives f towards 0 exponentially: bisect on ln f
        let (mut lo, mut hi) = ((1e-300_f64).ln(), f0.ln());
        for _ in 0..300 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if ev_of(mid.exp()) < volumetric_strain {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hydrostatic_path_at_porosity(params, (0.5 * (lo + hi)).exp())
    }
}

/// Closed-form ε_M along the Gurson (q1 = q2 = q3 = 1) hydrostatic path (theory B.2).
///
/// ```text
/// ε_M(f) = (2/3) [ −g ln g/(1 − g) − ln(1 − g) ]_{g = f0}^{g = f}
/// ```
pub fn gurson_hydrostatic_matrix_strain(f0: f64, f: f64) -> f64 {
    let prim = |g: f64| -g * g.ln() / (1.0 - g) - (1.0 - g).ln();
    2.0 / 3.0 * (prim(f) - prim(f0))
}

/// Shear stress of the pure-shear plateau (theory B.3), σ_m = 0.
///
/// ```text
/// q = σ_y sqrt(1 − 2 q1 f* + q3 f*²),   τ = σ12 = q/√3
/// ```
pub fn pure_shear_plateau(yield_stress: f64, q1: f64, q3: f64, fs: f64) -> f64 {
    yield_stress * (1.0 - 2.0 * q1 * fs + q3 * fs * fs).max(0.0).sqrt() / 3.0_f64.sqrt()
}

/// Uniaxial-stress yield stress s at porosity f (theory B.4): the root in (0, σ_y] of
///
/// ```text
/// (s/σ_y)² + 2 q1 f cosh(q2 s/(2σ_y)) − 1 − q3 f² = 0
/// ```
/// (bisection to machine precision; 2046.69 / 2035.06 bar for f = 0.01, q = (1,1,1) / (1.5,1,2.25)).
pub fn uniaxial_stress_yield(yield_stress: f64, q1: f64, q2: f64, q3: f64, f: f64) -> f64 {
    let phi = |s: f64| {
        let u = s / yield_stress;
        u * u + 2.0 * q1 * f * (0.5 * q2 * u).cosh() - 1.0 - q3 * f * f
    };
    let (mut lo, mut hi) = (0.0, yield_stress);
    if phi(lo) >= 0.0 {
        return 0.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if phi(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Stress and porosity under monotonic uniaxial stress at axial strain ε11 (theory B.4),
/// integrating the rate equations with `steps` classical RK4 steps in ε11.
///
/// ```text
/// df/dε11 = g/(1 + s'(f) g/E),   g = df/dε11,p = (1 − f) Φ_m/(Φ_q + Φ_m/3),
/// s'(f) = −Φ_f/Φ_s,  ε11 = s(f)/E + ε11,p;  elastic (s = E ε11) before first yield
/// ```
/// Returns `(s, f)`. Reference: q = (1.5, 1, 2.25), ε11 = 0.30 → s = 2020.7456 bar, f = 0.0141092.
pub fn uniaxial_stress_path(
    params: &GtnParameters,
    strain: f64,
    steps: usize,
) -> Result<(f64, f64), ParameterError> {
    require_plain(params, "B.4")?;
    let (q1, q2, q3) = (params.q1, params.q2, params.q3);
    let sy = params.yield_stress;
    let e = params.elasticity.young();
    let s0 = uniaxial_stress_yield(sy, q1, q2, q3, params.porosity);
    let eps_y = s0 / e;
    if strain <= eps_y {
        return Ok((e * strain, params.porosity));
    }
    let rate = |f: f64| -> f64 {
        let s = uniaxial_stress_yield(sy, q1, q2, q3, f);
        let x = 0.5 * q2 * s / sy;
        // Φ in (s, f): Φ_q = 2s/σ_y², Φ_m = 3 q1 q2 f sinh(3 q2 σ_m/(2σ_y))/σ_y with σ_m = s/3
        let phi_q = 2.0 * s / (sy * sy);
        let phi_m = 3.0 * q1 * q2 * f * x.sinh() / sy;
        let g = (1.0 - f) * phi_m / (phi_q + phi_m / 3.0);
        // dΦ/ds along uniaxial stress = Φ_q + Φ_m/3
        let phi_s = phi_q + phi_m / 3.0;
        let phi_f = 2.0 * q1 * x.cosh() - 2.0 * q3 * f;
        let ds_df = -phi_f / phi_s;
        g / (1.0 + ds_df * g / e)
    };
    let h = (strain - eps_y) / steps as f64;
    let mut f = params.porosity;
    for _ in 0..steps {
        let k1 = rate(f);
        let k2 = rate(f + 0.5 * h * k1);
        let k3 = rate(f + 0.5 * h * k2);
        let k4 = rate(f + h * k3);
        f += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    Ok((uniaxial_stress_yield(sy, q1, q2, q3, f), f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elasticity::IsotropicElasticity;

    fn steel(q: [f64; 3]) -> GtnParameters {
        let mut p = GtnParameters::gurson(
            IsotropicElasticity::new(2.07e11, 0.3).unwrap(),
            2.07e8,
            0.01,
        );
        p.q1 = q[0];
        p.q2 = q[1];
        p.q3 = q[2];
        p
    }

    #[test]
    fn closed_forms_work() {
        // B.1 numbers (bar → Pa)
        let s = hydrostatic_limit_stress(2.07e8, 1.0, 1.0, 1.0, 0.01);
        assert!((s - 2.0 / 3.0 * 2.07e8 * 100f64.ln()).abs() < 1e-6);
        assert!((s / 1e5 - 6355.13).abs() < 0.01);
        let s = hydrostatic_limit_stress(2.07e8, 1.5, 1.0, 2.25, 0.01);
        assert!((s / 1e5 - 5795.59).abs() < 0.01);
        // B.2 quadrature equals the Gurson closed form
        let pt = hydrostatic_path_at_porosity(&steel([1.0, 1.0, 1.0]), 0.2).unwrap();
        let exact = gurson_hydrostatic_matrix_strain(0.01, 0.2);
        assert!((pt.matrix_plastic_strain - exact).abs() < 1e-13 * exact);
        // B.3 numbers
        assert!((pure_shear_plateau(2070.0, 1.0, 1.0, 0.01) - 1183.16).abs() < 0.01);
        assert!((pure_shear_plateau(2070.0, 1.5, 2.25, 0.01) - 1177.19).abs() < 0.01);
        // B.4 first yield
        assert!((uniaxial_stress_yield(2070.0, 1.0, 1.0, 1.0, 0.01) - 2046.69).abs() < 0.01);
        assert!((uniaxial_stress_yield(2070.0, 1.5, 1.0, 2.25, 0.01) - 2035.06).abs() < 0.01);
    }

    #[test]
    fn closed_forms_handle_errors() {
        let mut p = steel([1.0, 1.0, 1.0]);
        p.hardening_modulus = 1e9;
        assert_eq!(
            hydrostatic_path(&p, 0.1).unwrap_err().name,
            "hardening_modulus"
        );
        let mut p = steel([1.0, 1.0, 1.0]);
        p.porosity = 0.0;
        assert_eq!(
            uniaxial_stress_path(&p, 0.1, 10).unwrap_err().name,
            "porosity"
        );
        assert_eq!(
            hydrostatic_limit_stress(1.0, 1.0, 1.0, 1.0, 0.0),
            f64::INFINITY
        );
        assert_eq!(hydrostatic_limit_stress(1.0, 1.0, 1.0, 1.0, 1.0), 0.0);
    }
}
