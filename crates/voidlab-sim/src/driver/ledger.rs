//! Energy ledger of a material point, per unit volume.
//!
//! ```text
//! W_ext = Σ ½ (σ_n + σ_{n+1}) : Δε            (trapezoidal external work ∫ σ : dε)
//! W_stored = ½ σ : C⁻¹ : σ                    (recoverable elastic energy at the current state)
//! D_p = Σ σ_{n+1} : Δε_p,   D_d = Σ τ · Δ[u] / L_e,   D_c = Σ creep dissipation (SCD)
//! residual = W_ext − W_stored − D_p − D_d − D_c     (→ 0 as the steps are refined)
//! ```

use voidlab_kernels::material::Update;
use voidlab_kernels::tensor::Mandel;

/// Energies per unit volume (J/m³).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// External work `∫ σ : dε`.
    pub external_work: f64,
    /// Stored elastic energy.
    pub stored: f64,
    /// Plastic dissipation.
    pub plastic_dissipation: f64,
    /// Decohesion dissipation.
    pub decohesion_dissipation: f64,
    /// Creep dissipation (foreign models that report it).
    pub creep_dissipation: f64,
}

impl EnergyLedger {
    /// Books one step: the stresses at its ends, its strain increment, the stored energy at
    /// its end and the dissipation of its update.
    pub fn book<S>(
        &mut self,
        stress_n: &Mandel,
        stress_np1: &Mandel,
        strain_increment: &Mandel,
        stored_np1: f64,
        update: &Update<S>,
    ) {
        self.external_work += 0.5 * (stress_n + stress_np1).dot(strain_increment);
        self.stored = stored_np1;
        self.plastic_dissipation += update.plastic_dissipation;
        self.decohesion_dissipation += update.decohesion_dissipation;
        self.creep_dissipation += update.creep_dissipation;
    }

    /// Balance residual `W_ext − W_stored − D_p − D_d − D_c`.
    pub fn residual(&self) -> f64 {
        self.external_work
            - self.stored
            - self.plastic_dissipation
            - self.decohesion_dissipation
            - self.creep_dissipation
    }

    /// Residual relative to the largest energy in the ledger (0 when nothing happened).
    pub fn relative_residual(&self) -> f64 {
        let scale = self
            .external_work
            .abs()
            .max(self.stored.abs())
            .max(self.plastic_dissipation.abs())
            .max(self.decohesion_dissipation.abs())
            .max(self.creep_dissipation.abs());
        if scale > 0.0 {
            self.residual().abs() / scale
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elasticity::IsotropicElasticity;

    #[test]
    fn book_works() {
        // Elastic loading: trapezoidal work equals stored energy exactly (quadratic energy).
        let e = IsotropicElasticity::new(200e9, 0.3).unwrap();
        let mut l = EnergyLedger::default();
        let mut eps = Mandel::zeros();
        for _ in 0..10 {
            let de = Mandel::new(1e-4, -3e-5, 0.0, 1e-5, 0.0, 0.0);
            let (s0, s1) = (e.stress(&eps), e.stress(&(eps + de)));
            eps += de;
            l.book(&s0, &s1, &de, e.stored_energy(&s1), &Update::elastic(()));
        }
        assert_relative_eq!(l.external_work, l.stored, max_relative = 1e-12);
        assert!(l.relative_residual() < 1e-12);
        assert_eq!(EnergyLedger::default().relative_residual(), 0.0);
    }
}
