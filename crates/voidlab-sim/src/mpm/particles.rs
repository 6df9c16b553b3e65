//! Material points: position, velocity, mass, reference volume, stretch and the full 3D
//! material state of the behaviour they carry.
//!
//! Uniaxial strain: the deformation gradient is `F = diag(F11, 1, 1)`, so the current volume
//! and GIMP half-length scale with `F11` (the stretch) and the cross-section stays 1 m².

/// Particles of all bodies in structure-of-arrays form.
#[derive(Debug, Clone)]
pub struct Particles<S> {
    /// Current positions x_p (m).
    pub position: Vec<f64>,
    /// Velocities v_p (m/s).
    pub velocity: Vec<f64>,
    /// Masses per unit area m_p = ρ V0_p (kg/m²).
    pub mass: Vec<f64>,
    /// Reference volumes per unit area V0_p (m).
    pub reference_volume: Vec<f64>,
    /// Stretch F11 (current length over reference length).
    pub stretch: Vec<f64>,
    /// Body index of each particle (0 = flyer, 1 = target).
    pub body: Vec<usize>,
    /// Artificial viscous stress of the last step (Pa, ≤ 0), added to σ11 in the grid forces.
    pub viscous_stress: Vec<f64>,
    /// Axial strain rate `L = Ḟ11/F11` of the last step (1/s).
    pub strain_rate: Vec<f64>,
    /// Material state at each particle (holds the stress).
    pub state: Vec<S>,
    /// Accumulated plastic dissipation per unit area, V0_p Σ σ:Δε_p (J/m²).
    pub plastic_dissipation: Vec<f64>,
    /// Accumulated decohesion dissipation per unit area (J/m²).
    pub decohesion_dissipation: Vec<f64>,
}

impl<S: Clone> Particles<S> {
    /// No particles.
    pub fn new() -> Self {
        Self {
            position: Vec::new(),
            velocity: Vec::new(),
            mass: Vec::new(),
            reference_volume: Vec::new(),
            stretch: Vec::new(),
            body: Vec::new(),
            viscous_stress: Vec::new(),
            strain_rate: Vec::new(),
            state: Vec::new(),
            plastic_dissipation: Vec::new(),
            decohesion_dissipation: Vec::new(),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends one particle at rest in the virgin state.
    pub fn push(
        &mut self,
        position: f64,
        velocity: f64,
        mass: f64,
        volume: f64,
        body: usize,
        state: S,
    ) {
        self.position.push(position);
        self.velocity.push(velocity);
        self.mass.push(mass);
        self.reference_volume.push(volume);
        self.stretch.push(1.0);
        self.body.push(body);
        self.viscous_stress.push(0.0);
        self.strain_rate.push(0.0);
        self.state.push(state);
        self.plastic_dissipation.push(0.0);
        self.decohesion_dissipation.push(0.0);
    }

    /// Current GIMP half-length of particle `p`.
    ///
    /// ```text
    /// l_p = F11 V0_p / 2      (cpGIMP: the particle domains keep tiling the body)
    /// ```
    pub fn half_length(&self, p: usize) -> f64 {
        0.5 * self.stretch[p] * self.reference_volume[p]
    }

    /// Total momentum per unit area `Σ m_p v_p`.
    pub fn momentum(&self) -> f64 {
        self.mass
            .iter()
            .zip(&self.velocity)
            .map(|(m, v)| m * v)
            .sum()
    }

    /// Total kinetic energy per unit area `Σ ½ m_p v_p²`.
    pub fn kinetic_energy(&self) -> f64 {
        self.mass
            .iter()
            .zip(&self.velocity)
            .map(|(m, v)| 0.5 * m * v * v)
            .sum()
    }
}

impl<S: Clone> Default for Particles<S> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn particles_works() {
        let mut p: Particles<f64> = Particles::new();
        assert!(p.is_empty());
        p.push(0.1, 2.0, 3.0, 0.01, 0, 0.0);
        p.push(0.2, -1.0, 1.0, 0.01, 1, 0.0);
        assert_eq!(p.len(), 2);
        assert_relative_eq!(p.momentum(), 5.0);
        assert_relative_eq!(p.kinetic_energy(), 6.5);
        p.stretch[0] = 0.9;
        assert_relative_eq!(p.half_length(0), 0.0045);
    }

    #[test]
    fn particles_handles_errors() {
        // An empty set has zero momentum and energy, not NaN.
        let p: Particles<f64> = Particles::default();
        assert_eq!(p.momentum(), 0.0);
        assert_eq!(p.kinetic_energy(), 0.0);
    }
}
