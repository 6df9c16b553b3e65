//! Energy ledger of the whole domain, per unit cross-section area (J/m²).
//!
//! The bar is free (no external work), so the impact kinetic energy must be found again
//! as kinetic + stored energy + dissipation:
//! ```text
//! E_kin     = Σ_p ½ m_p v_p²
//! E_stored  = Σ_p V0_p w(σ_p),            w = behaviour.stored_energy (½ σ:C⁻¹:σ)
//! D_pl      = Σ_p V0_p Σ_steps σ:Δε_p,     D_dec = Σ_p V0_p Σ_steps τ·Δ[u]/L_e
//! D_visc    = Σ_p V0_p Σ_steps σ_v ΔF11                (artificial viscosity, scene.rs)
//! W_half    = ½ Σ_p V0_p (σ11 + σ_v)_p^{n+1} ΔF11_p^{n+1}   (last step; time centring)
//! energy_error = |E_kin + E_stored + D_pl + D_dec + D_visc − W_half − E_kin0| / E_kin0
//! ```
//! Densities are per reference volume `V0_p` because the kernels receive the engineering
//! strain increment `ΔF11` (see `step.rs`), which is work-conjugate to σ11 per reference
//! volume in uniaxial strain; the ledger then closes up to the time-integration error.
//!
//! Time centring (`W_half`): the step is a symplectic Euler (velocity first, then the strain
//! from the new velocity), so the particle velocities after step n+1 are the velocities that
//! carried the bar from t_n to t_{n+1}: they belong to t_{n+½}, while the stresses, stored
//! energy and dissipation are those at t_{n+1}. For one mode q̈ = −ω²q the scheme
//! `v_{n+1} = v_n − Δt ω² q_n, q_{n+1} = q_n + Δt v_{n+1}` conserves exactly
//! ```text
//! Ẽ = ½ v_n v_{n+1} + ½ ω² q_n² = ½ v_{n+1}² + ½ ω² q_{n+1}² − ½ ω² q_{n+1} (q_{n+1} − q_n)
//! ```
//! (substitute v_n = v_{n+1} + Δt ω² q_n and q_{n+1} − q_n = Δt v_{n+1}), and
//! ω² q_{n+1}(q_{n+1} − q_n) is the stress of t_{n+1} times the strain increment of the step.
//! Without `W_half` the residual swings by ±½ Δt dE_kin/dt (±2–3 % at h = 1 mm, cfl 0.5) with
//! the exchange between kinetic and stored energy, a bookkeeping offset of O(Δt) that is no
//! loss. `W_half` is not a dissipation: it is zero at rest and returns to ≈ 0 whenever the
//! internal power vanishes.

/// The energy terms at one instant, per unit area (J/m²).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// Kinetic energy at impact, `½ m_flyer v²`.
    pub initial_kinetic: f64,
    /// Current kinetic energy.
    pub kinetic: f64,
    /// Current stored (recoverable elastic) energy.
    pub stored: f64,
    /// Accumulated plastic dissipation.
    pub plastic: f64,
    /// Accumulated decohesion dissipation.
    pub decohesion: f64,
    /// Work of the artificial viscosity.
    pub viscous: f64,
    /// Half the internal work of the last step at the end-of-step stresses (time centring of
    /// the kinetic energy, see the module documentation).
    pub half_step_work: f64,
}

impl EnergyLedger {
    /// Sum of all terms that must equal the initial kinetic energy.
    ///
    /// ```text
    /// E_total = E_kin + E_stored + D_pl + D_dec + D_visc − W_half
    /// ```
    pub fn total(&self) -> f64 {
        self.kinetic + self.stored + self.plastic + self.decohesion + self.viscous
            - self.half_step_work
    }

    /// Relative balance residual.
    ///
    /// ```text
    /// energy_error = |E_total − E_kin0| / E_kin0     (NaN if E_kin0 = 0)
    /// ```
    pub fn error(&self) -> f64 {
        if self.initial_kinetic > 0.0 {
            (self.total() - self.initial_kinetic).abs() / self.initial_kinetic
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ledger_works() {
        let l = EnergyLedger {
            initial_kinetic: 10.0,
            kinetic: 4.0,
            stored: 3.0,
            plastic: 1.5,
            decohesion: 1.0,
            viscous: 0.4,
            half_step_work: 0.2,
        };
        assert_relative_eq!(l.total(), 9.7);
        assert_relative_eq!(l.error(), 0.03, max_relative = 1e-12);
    }

    #[test]
    fn ledger_handles_errors() {
        // Without an impact there is nothing to normalise by: NaN, not a division panic.
        assert!(EnergyLedger::default().error().is_nan());
    }
}
