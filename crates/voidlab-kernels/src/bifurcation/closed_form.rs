//! Closed-form localization results that verify the numerical search (theory C.2–C.4).
//!
//! All tangents here have the rank-one structure of theory C.2,
//!
//! ```text
//! D = C − (C:P) ⊗ (Q:C) / (H + Q:C:P)       (P: flow direction, Q: yield normal, H: plastic modulus)
//! det A(n) / det A^e = (H − H(n)) / (H + Q:C:P),   H(n) = (1/G)[a·b − (a·n)(b·n)/(2(1−ν))] − Q:C:P
//! a = (C:P)·n,  b = (C:Q)·n,   localization iff H ≤ H_crit = max_n H(n)
//! ```
//!
//! so the minimum ratio is known exactly once `H_crit` is: that is what the tests use to
//! measure the error of the search and of the grid baseline.

use crate::elasticity::IsotropicElasticity;
use crate::tensor::{self, Mandel, Mandel4};
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// The elasto-plastic tangent with rank-one plastic part (theory C.2, A.7).
///
/// ```text
/// D = C − (C:P) ⊗ (Q:C) / (H + Q:C:P)
/// ```
///
/// Returns `None` if `|H + Q:C:P| ≤ 1e-12 |Q:C:P|` (the tangent is not defined) or an input is not finite.
pub fn rank_one_tangent(
    elasticity: &IsotropicElasticity,
    flow: &Mandel,
    yield_normal: &Mandel,
    modulus: f64,
) -> Option<Mandel4> {
    let c = elasticity.stiffness();
    let cp = c * flow;
    let qc = c.transpose() * yield_normal;
    let denominator = modulus + yield_normal.dot(&cp);
    let d = c - tensor::dyad(&cp, &qc) / denominator;
    (denominator.abs() > 1e-12 * yield_normal.dot(&cp).abs() && d.iter().all(|v| v.is_finite()))
        .then_some(d)
}

/// The exact critical plastic modulus of a rank-one tangent with coaxial `P`, `Q`, the critical
/// normal and the jump direction (theory C.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalModulus {
    /// `H_crit = max_n H(n)`.
    pub modulus: f64,
    /// A normal attaining the maximum (unit; canonical sign).
    pub normal: Vector3<f64>,
    /// Jump direction `m ∝ a − (a·n) n / (2(1−ν))`, unit, `m·n ≥ 0`.
    pub mode: Vector3<f64>,
}

/// Exact maximum of `H(n)` for coaxial `P`, `Q` (theory C.2): with `x_i = n_i²` in the common
/// principal frame, `H` is quadratic on the simplex, so the maximum is at a vertex, at the
/// stationary point of an edge, or at the interior stationary point.
///
/// ```text
/// u_i = 2G P_i + λ tr P,  v_i = 2G Q_i + λ tr Q,  κ = 1/(2(1−ν))
/// H(x) = (1/G)[Σ u_i v_i x_i − κ (Σ u_i x_i)(Σ v_i x_i)] − Q:C:P
/// ```
///
/// Returns `None` if an input is not finite. `P` and `Q` must share principal axes (not checked
/// beyond using the axes of `P + 0.618 Q`).
pub fn rank_one_critical_modulus(
    elasticity: &IsotropicElasticity,
    flow: &Mandel,
    yield_normal: &Mandel,
) -> Option<CriticalModulus> {
    if !flow
        .iter()
        .chain(yield_normal.iter())
        .all(|v| v.is_finite())
    {
        return None;
    }
    let (g, lame, nu) = (elasticity.shear(), elasticity.lame(), elasticity.poisson());
    let kappa = 1.0 / (2.0 * (1.0 - nu));
    let frame = tensor::to_matrix3(&(flow + 0.618 * yield_normal)).symmetric_eigen();
    let axes = frame.eigenvectors;
    let pm = tensor::to_matrix3(flow);
    let qm = tensor::to_matrix3(yield_normal);
    let principal = |m: &Matrix3<f64>, i: usize| {
        let e = axes.column(i);
        e.dot(&(m * e))
    };
    let (tr_p, tr_q) = (tensor::trace(flow), tensor::trace(yield_normal));
    let u: [f64; 3] = std::array::from_fn(|i| 2.0 * g * principal(&pm, i) + lame * tr_p);
    let v: [f64; 3] = std::array::from_fn(|i| 2.0 * g * principal(&qm, i) + lame * tr_q);
    let qcp = yield_normal.dot(&(elasticity.stiffness() * flow));
    let objective = |x: &[f64; 3]| {
        let w: f64 = (0..3).map(|i| u[i] * v[i] * x[i]).sum();
        let yu: f64 = (0..3).map(|i| u[i] * x[i]).sum();
        let yv: f64 = (0..3).map(|i| v[i] * x[i]).sum();
        (w - kappa * yu * yv) / g - qcp
    };

    let mut candidates: Vec<[f64; 3]> = (0..3)
        .map(|i| std::array::from_fn(|k| if k == i { 1.0 } else { 0.0 }))
        .collect();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let (du, dv) = (u[i] - u[j], v[i] - v[j]);
        let dw = u[i] * v[i] - u[j] * v[j];
        let curvature = 2.0 * kappa * du * dv;
        if curvature != 0.0 {
            let s = (dw - kappa * (du * v[j] + dv * u[j])) / curvature;
            if s > 0.0 && s < 1.0 {
                let mut x = [0.0; 3];
                x[i] = s;
                x[j] = 1.0 - s;
                candidates.push(x);
            }
        }
    }
    // Interior: w_i − κ(u_i Σ v x + v_i Σ u x) = μ,  Σ x = 1.
    let system = Matrix4::from_fn(|r, c| match (r, c) {
        (3, 3) => 0.0,
        (3, _) => 1.0,
        (_, 3) => 1.0,
        (r, c) => kappa * (u[r] * v[c] + v[r] * u[c]),
    });
    let rhs = Vector4::new(u[0] * v[0], u[1] * v[1], u[2] * v[2], 1.0);
    if let Some(sol) = system.lu().solve(&rhs) {
        if (0..3).all(|i| sol[i] > 0.0) {
            candidates.push([sol[0], sol[1], sol[2]]);
        }
    }
    let best = candidates
        .iter()
        .map(|x| (objective(x), *x))
        .max_by(|a, b| a.0.total_cmp(&b.0))?;
    let local = Vector3::new(best.1[0].sqrt(), best.1[1].sqrt(), best.1[2].sqrt());
    let normal = super::canonical_sign(&(axes * local));
    let a = tensor::traction(&(elasticity.stiffness() * flow), &normal);
    let m = a - kappa * a.dot(&normal) * normal;
    let m = if m.dot(&normal) < 0.0 { -m } else { m };
    Some(CriticalModulus {
        modulus: best.0,
        normal,
        mode: m.normalize(),
    })
}

/// Unit deviator `N̂ = s/|s|` of a stress; `None` for a (nearly) hydrostatic or non-finite stress.
///
/// ```text
/// N̂ = dev σ / |dev σ|
/// ```
pub fn unit_deviator(stress: &Mandel) -> Option<Mandel> {
    let s = tensor::deviator(stress);
    let length = s.norm();
    (length.is_finite() && length > 1e-14 * stress.amax()).then(|| s / length)
}

/// Associated J2 continuum tangent with the plastic modulus `H` of theory C.3 (`|s| = R(λ)`,
/// `λ` the rate of `|ε_p|`, so that `Q:C:P = 2G`).
///
/// ```text
/// D = C − (2G)² N̂ ⊗ N̂ / (2G + H),   N̂ = s/|s|     (H = (2/3) h for the uniaxial modulus h)
/// ```
///
/// `None` for a hydrostatic stress or `H = −2G`.
pub fn j2_tangent(
    elasticity: &IsotropicElasticity,
    stress: &Mandel,
    hardening: f64,
) -> Option<Mandel4> {
    let n = unit_deviator(stress)?;
    rank_one_tangent(elasticity, &n, &n, hardening)
}

/// Critical plastic modulus of associated J2 (Rice 1976; theory C.3).
///
/// ```text
/// H_crit = −E N̂2²,   N̂2 = intermediate principal value of s/|s|
/// ```
pub fn j2_critical_hardening(elasticity: &IsotropicElasticity, stress: &Mandel) -> Option<f64> {
    let n2 = tensor::principal_values(&unit_deviator(stress)?)[1];
    Some(-elasticity.young() * n2 * n2)
}

/// Angle between the critical normal of associated J2 and the major principal stress axis,
/// in radians; the normal lies in the plane of the major and minor axes (theory C.3).
///
/// ```text
/// tan²θ = (N̂1 + (1−ν) N̂2) / (−N̂3 − (1−ν) N̂2)
/// ```
pub fn j2_critical_angle(poisson: f64, stress: &Mandel) -> Option<f64> {
    let [n1, n2, n3] = tensor::principal_values(&unit_deviator(stress)?);
    let ratio = (n1 + (1.0 - poisson) * n2) / (-n3 - (1.0 - poisson) * n2);
    (ratio >= 0.0).then(|| ratio.sqrt().atan())
}

/// Flow direction `P` and yield normal `Q` of the Rudnicki–Rice model (theory C.4).
///
/// ```text
/// P = N̂/√2 + (β/3) I,   Q = N̂/√2 + (μ/3) I     (μ: friction, β: dilatancy)
/// ```
pub fn rudnicki_rice_directions(
    stress: &Mandel,
    friction: f64,
    dilatancy: f64,
) -> Option<(Mandel, Mandel)> {
    let n = unit_deviator(stress)? / std::f64::consts::SQRT_2;
    let i = tensor::identity();
    Some((n + dilatancy / 3.0 * i, n + friction / 3.0 * i))
}

/// Rudnicki–Rice pressure-sensitive, non-associated tangent with hardening `h = dτ/dγ̄_p`
/// (theory C.4); `Q:C:P = G + K μ β`.
///
/// ```text
/// D = C − (C:P) ⊗ (Q:C) / (h + Q:C:P)
/// ```
pub fn rudnicki_rice_tangent(
    elasticity: &IsotropicElasticity,
    stress: &Mandel,
    friction: f64,
    dilatancy: f64,
    hardening: f64,
) -> Option<Mandel4> {
    let (p, q) = rudnicki_rice_directions(stress, friction, dilatancy)?;
    rank_one_tangent(elasticity, &p, &q, hardening)
}

/// Rudnicki–Rice critical hardening and band orientation (theory C.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RudnickiRiceCritical {
    /// Critical hardening `h_crit` (Pa).
    pub hardening: f64,
    /// Orientation parameter `α`; the band formula holds for `|α| ≤ 1`.
    pub alpha: f64,
    /// Angle between the critical normal and the most tensile principal axis (rad), from
    /// `cos 2θ = α`; `None` in the vertex regime (`|α| > 1`).
    pub angle: Option<f64>,
    /// In the vertex regime: the principal axis index (0 = most tensile) the normal lies along.
    pub vertex_axis: Option<usize>,
}

/// Rudnicki & Rice (1975) critical hardening, with `N = s_II/τ̄ = √2 N̂2` (theory C.4).
///
/// ```text
/// h_crit/G = (1+ν)(β−μ)²/(9(1−ν)) − ((1+ν)/2)(N + (β+μ)/3)²
/// α = [(2/3)(1+ν)(β+μ) − N(1−2ν)] / √(4 − 3N²),   cos 2θ = α   (|α| ≤ 1)
/// |α| > 1:  h_vertex = max_i (C:P)_ii (C:Q)_ii / M − Q:C:P,   M = λ + 2G
/// ```
pub fn rudnicki_rice_critical(
    elasticity: &IsotropicElasticity,
    stress: &Mandel,
    friction: f64,
    dilatancy: f64,
) -> Option<RudnickiRiceCritical> {
    let (g, nu) = (elasticity.shear(), elasticity.poisson());
    let nh = tensor::principal_values(&unit_deviator(stress)?);
    let big_n = std::f64::consts::SQRT_2 * nh[1];
    let (mu, beta) = (friction, dilatancy);
    let alpha = ((2.0 / 3.0) * (1.0 + nu) * (beta + mu) - big_n * (1.0 - 2.0 * nu))
        / (4.0 - 3.0 * big_n * big_n).sqrt();
    if alpha.abs() <= 1.0 {
        let h = g
            * ((1.0 + nu) * (beta - mu).powi(2) / (9.0 * (1.0 - nu))
                - 0.5 * (1.0 + nu) * (big_n + (beta + mu) / 3.0).powi(2));
        return Some(RudnickiRiceCritical {
            hardening: h,
            alpha,
            angle: Some(0.5 * alpha.acos()),
            vertex_axis: None,
        });
    }
    let (p, q) = rudnicki_rice_directions(stress, friction, dilatancy)?;
    let c = elasticity.stiffness();
    let qcp = q.dot(&(c * p));
    // Principal values of C:P and C:Q in the order of the principal deviatoric stresses.
    let (lame, tr_p, tr_q) = (elasticity.lame(), tensor::trace(&p), tensor::trace(&q));
    let (best, axis) = (0..3)
        .map(|i| {
            let cp = 2.0 * g * (nh[i] / std::f64::consts::SQRT_2 + beta / 3.0) + lame * tr_p;
            let cq = 2.0 * g * (nh[i] / std::f64::consts::SQRT_2 + mu / 3.0) + lame * tr_q;
            (cp * cq / elasticity.p_wave() - qcp, i)
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))?;
    Some(RudnickiRiceCritical {
        hardening: best,
        alpha,
        angle: None,
        vertex_axis: Some(axis),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn uniaxial() -> Mandel {
        tensor::from_components([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    }

    #[test]
    fn j2_closed_form_works() {
        // Theory C.3 table (ν = 0.3): H_crit/E and θ.
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        assert_relative_eq!(
            j2_critical_hardening(&el, &uniaxial()).unwrap(),
            -1.0 / 6.0,
            epsilon = 1e-15
        );
        let theta = j2_critical_angle(0.3, &uniaxial()).unwrap().to_degrees();
        assert_relative_eq!(
            theta,
            (1.3_f64 / 1.7).sqrt().atan().to_degrees(),
            epsilon = 1e-12
        );
        assert!((theta - 41.17).abs() < 0.005);
        let generic = tensor::from_components([1.0, 0.3, -0.2, 0.0, 0.0, 0.0]);
        assert!((j2_critical_hardening(&el, &generic).unwrap() + 0.006116).abs() < 5e-7);
        assert!((j2_critical_angle(0.3, &generic).unwrap().to_degrees() - 44.36).abs() < 0.005);
        // The simplex enumeration of C.2 gives the same H_crit and θ.
        let n = unit_deviator(&generic).unwrap();
        let crit = rank_one_critical_modulus(&el, &n, &n).unwrap();
        assert_relative_eq!(
            crit.modulus,
            j2_critical_hardening(&el, &generic).unwrap(),
            epsilon = 1e-14
        );
        assert_relative_eq!(
            crit.normal.x.abs().acos(),
            j2_critical_angle(0.3, &generic).unwrap(),
            epsilon = 1e-10
        );
        assert_relative_eq!(crit.normal.y, 0.0, epsilon = 1e-12);
        // J2 tangent: D:N̂ = 2G H/(2G+H) N̂ and D = C on deviators orthogonal to N̂.
        let d = j2_tangent(&el, &generic, 0.1).unwrap();
        let g2 = 2.0 * el.shear();
        assert_relative_eq!(d * n, g2 * 0.1 / (g2 + 0.1) * n, epsilon = 1e-14);
    }

    #[test]
    fn rudnicki_rice_closed_form_works() {
        // Theory C.4 checks (ν = 0.25, E = 1): h/G and θ to the 4–5 digits given there.
        let el = IsotropicElasticity::new(1.0, 0.25).unwrap();
        let g = el.shear();
        let plane = tensor::from_components([1.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
        let cases = [
            (uniaxial(), 0.3, 0.3, -0.08900, Some(31.46)),
            (plane, 0.6, 0.2, -0.01481, Some(35.26)),
            (uniaxial(), 1.2, 1.2, -0.08262, None),
            (plane, -0.4, -0.4, -0.04444, Some(54.74)),
        ];
        for (stress, mu, beta, h_over_g, theta) in cases {
            let rr = rudnicki_rice_critical(&el, &stress, mu, beta).unwrap();
            assert!(
                (rr.hardening / g - h_over_g).abs() < 1e-5,
                "{} vs {h_over_g}",
                rr.hardening / g
            );
            match theta {
                Some(t) => assert!((rr.angle.unwrap().to_degrees() - t).abs() < 0.005),
                None => {
                    assert!(rr.alpha > 1.0);
                    assert_eq!(rr.vertex_axis, Some(0));
                }
            }
            let (p, q) = rudnicki_rice_directions(&stress, mu, beta).unwrap();
            assert_relative_eq!(
                q.dot(&(el.stiffness() * p)),
                g + el.bulk() * mu * beta,
                epsilon = 1e-14
            );
            let crit = rank_one_critical_modulus(&el, &p, &q).unwrap();
            assert_relative_eq!(crit.modulus, rr.hardening, epsilon = 1e-13);
        }
    }

    #[test]
    fn closed_form_handles_errors() {
        let el = IsotropicElasticity::new(1.0, 0.3).unwrap();
        let hydro = tensor::identity();
        assert!(unit_deviator(&hydro).is_none());
        assert!(j2_tangent(&el, &hydro, 0.0).is_none());
        assert!(j2_critical_hardening(&el, &hydro).is_none());
        assert!(rudnicki_rice_critical(&el, &hydro, 0.3, 0.3).is_none());
        let n = unit_deviator(&uniaxial()).unwrap();
        assert!(rank_one_tangent(&el, &n, &n, -2.0 * el.shear()).is_none());
        let bad = Mandel::from_element(f64::NAN);
        assert!(rank_one_critical_modulus(&el, &bad, &n).is_none());
    }
}
