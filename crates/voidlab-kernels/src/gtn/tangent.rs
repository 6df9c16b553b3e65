//! Consistent (algorithmic, theory A.6) and continuum (rate, theory A.7) tangents of the GTN
//! return map.

use super::porosity::NucleationLaw;
use super::return_map::Plastic;
use super::yield_function::YieldTerms;
use crate::error::MaterialError;
use crate::tensor::{self, Mandel, Mandel4};

/// Consistent tangent dσ_{n+1}/dε_{n+1} of a plastic step (theory A.6).
///
/// ```text
/// D = C − 6G² r P_dev + 4G² r N⊗N − K I⊗(a_v K I + b_v 2G N) − 2G N⊗(a_q K I + b_q 2G N)
/// (a, b) = d(Δε_v, Δε_q)/d(σ_m,tr, q_tr) = −J⁻¹ [R_,σm_tr, R_,q_tr]
/// r = Δε_q/q_tr   (q_tr > 0),   r = 2Δε_v/(σ_y² Φ_m + 6G Δε_v)   (q_tr = 0, the limit)
/// ```
/// `n` is N = (3/2) s_tr/q_tr, or zero when q_tr = 0. D is written into `out` (the caller's
/// storage: returning the 288-byte matrix cost a `memcpy` per plastic update); on an error
/// `out` is left unchanged.
#[allow(clippy::too_many_arguments)]
pub(crate) fn consistent_tangent(
    bulk: f64,
    shear: f64,
    q1: f64,
    q2: f64,
    n: &Mandel,
    q_tr: f64,
    pl: &Plastic,
    out: &mut Mandel4,
) -> Result<(), MaterialError> {
    let [[a_v, b_v], [a_q, b_q]] = pl.sensitivity.ok_or(MaterialError::NonFinite(
        "gtn tangent without sensitivities",
    ))?;
    let (k, g) = (bulk, shear);
    let r = if q_tr > 0.0 {
        pl.deq / q_tr
    } else if pl.fs <= 0.0 {
        // closed voids at q_tr = 0: the deviatoric response is elastic
        0.0
    } else {
        let x = 1.5 * q2 * pl.sm / pl.sy;
        let sy2_phi_m = 3.0 * q1 * q2 * pl.fs * x.sinh() * pl.sy;
        2.0 * pl.dev / (sy2_phi_m + 6.0 * g * pl.dev)
    };
    // C = λ I⊗I + 2G 𝟙 and P_dev = 𝟙 − I⊗I/3 collect D into five scalar coefficients,
    //   D = α 𝟙 + β I⊗I + γ N⊗N + δ I⊗N + ε N⊗I,
    // assembled in one pass (the matrix expression above builds five 6×6 temporaries).
    let lame = k - 2.0 * g / 3.0;
    let alpha = 2.0 * g - 6.0 * g * g * r;
    let beta = lame + 2.0 * g * g * r - k * k * a_v;
    let gamma = 4.0 * g * g * (r - b_q);
    let delta = -2.0 * g * k * b_v;
    let epsilon = -2.0 * g * k * a_q;
    if ![alpha, beta, gamma, delta, epsilon]
        .iter()
        .all(|c| c.is_finite())
    {
        return Err(MaterialError::NonFinite("gtn consistent tangent"));
    }
    let i = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    for col in 0..6 {
        for row in 0..6 {
            let diagonal = if row == col { alpha } else { 0.0 };
            out[(row, col)] = diagonal
                + i[row] * (beta * i[col] + delta * n[col])
                + n[row] * (gamma * n[col] + epsilon * i[col]);
        }
    }
    Ok(())
}

/// Continuum (rate) tangent at the end of a plastic step (theory A.7).
///
/// ```text
/// Q = Φ_q N + (Φ_m/3) I,   C:Q = 2G Φ_q N + K Φ_m I,   Q:C:Q = 3G Φ_q² + K Φ_m²,
/// m_M = (qΦ_q + σ_mΦ_m)/((1−f)σ_y)                       (ε̇_M = λ̇ m_M)
/// H_p = −[ Φ_σy σ_y' m_M + Φ_f* κ ((1−f)Φ_m + A m_M + B (σ_y' m_M − K Φ_m)) ]
/// D_ep = C − (C:Q)⊗(Q:C + Φ_f* κ B K I)/(Q:C:Q + H_p)
/// ```
/// A is the strain-controlled rate, B the stress-controlled one (Chu & Needleman 1980:
/// ḟ_nucl = B (σ̇_y + σ̇_m) with σ̇_m = K (tr ε̇ − λ̇ Φ_m)), which is nonzero only while Σ is at
/// its maximum; its K tr ε̇ part makes D_ep unsymmetric. The consistency condition
/// Q:σ̇ + Φ_σy σ̇_y + Φ_f* κ ḟ = 0 gives λ̇ and hence D_ep.
/// All Φ derivatives are divided by S (D_ep is invariant under Q → Q/S, H_p → H_p/S²).
#[allow(clippy::too_many_arguments)]
pub(crate) fn continuum_tangent<N: NucleationLaw>(
    stiffness: &Mandel4,
    bulk: f64,
    shear: f64,
    q: [f64; 3],
    hardening_modulus: f64,
    nucleation: &N,
    n: &Mandel,
    pl: &Plastic,
) -> Result<Mandel4, MaterialError> {
    let [q1, q2, q3] = q;
    let (k, g) = (bulk, shear);
    if pl.fs <= 0.0 && pl.deq <= 0.0 {
        // voids closed within the step and the deviator inside von Mises: elastic from here
        return Ok(*stiffness);
    }
    let t = YieldTerms::new(q1, q2, q3, pl.sm, pl.q, pl.sy, pl.fs);
    let dl = t.d_ln_s(q2);
    let phi_q = dl[1];
    let phi_m = dl[0];
    let phi_sy = dl[2];
    let phi_fs = t.c_f - 2.0 * q3 * pl.fs * t.inv_s;
    let work = pl.q * phi_q + pl.sm * phi_m;
    let em_rate = work / ((1.0 - pl.f) * pl.sy);
    // nucleation acts in tensile steps only (see the return map)
    let a = if pl.nucleating {
        nucleation.rate(pl.em)
    } else {
        0.0
    };
    let b = if pl.nucleating { pl.stress_rate } else { 0.0 };
    let f_rate = (1.0 - pl.f) * phi_m + a * em_rate + b * (hardening_modulus * em_rate - k * phi_m);
    let hp = -(phi_sy * hardening_modulus * em_rate + phi_fs * pl.kappa * f_rate);
    let i = tensor::identity();
    let cq = 2.0 * g * phi_q * n + k * phi_m * i;
    let qcq = 3.0 * g * phi_q * phi_q + k * phi_m * phi_m;
    let qc = cq + (phi_fs * pl.kappa * b * k) * i;
    let d = stiffness - cq * qc.transpose() / (qcq + hp);
    if d.iter().all(|v| v.is_finite()) {
        Ok(d)
    } else {
        Err(MaterialError::NonFinite(
            "gtn continuum tangent (Q:C:Q + H_p = 0)",
        ))
    }
}
