//! One explicit MPM step (MUSL) and the stable time step.
//!
//! Algorithm — MUSL (modified update stress last, Sulsky et al. 1994) with FLIP particle
//! velocities, per step of size Δt, with `S_ip`, `G_ip = ∂S_ip/∂x` evaluated once at the
//! start-of-step positions:
//! ```text
//! 1. P2G per body b:  m_i = Σ S_ip m_p,  p_i^old = Σ S_ip m_p v_p,  f_i = −Σ V_p σ11_p G_ip
//! 2. grid update:     p_i = p_i^old + Δt f_i;   contact (contact.rs) joins the approaching
//!                     nodes J of the updated momenta, and joins p^old on the same nodes J
//! 3. G2P:             v_p ← v_p + Σ S_ip (v_i − v_i^old),   x_p ← x_p + Δt Σ S_ip v_i
//! 4. MUSL remap:      p_i = Σ S_ip m_p v_p (updated), joined on J,  v_i = p_i/m_i
//! 5. stress:          ΔF11 = F11 Δt Σ G_ip v_i,  Δε = (ΔF11, 0, 0, 0, 0, 0),
//!                     state ← behaviour.update(state, Δε),  F11 ← F11 + ΔF11
//! ```
//! Contact: a joined node is one single-velocity node for the whole step (reference,
//! update and remap on the same set J). Then, for a fixed stencil, the step's energy change is
//! ```text
//! ΔE_kin + ΔW = −½ Δt² aᵀ M_c a + ½ Σ_p V0_p Δσ_p ΔF11_p      (a_i = f_i/m_i, M_c consistent mass)
//! ```
//! second order in Δt, as for a single-field grid: the contact does no work. Measuring the
//! FLIP increment from each body's own old velocity instead (the previous version) hands the
//! particles the impulse that equalises the two fields at the node — a perfectly inelastic
//! collision of the node's masses that removed 6.7 % of the impact energy at h = 1 mm in the
//! first step, independently of Δt (docs/notes/mpm.md). Deciding the remap's contact anew
//! (instead of reusing J) added a further 1 % loss in the step where the bodies separate.
//! Why MUSL: the strain increment is computed from the velocities of the *updated* particle
//! momenta, so a node that carries a tiny mass (a particle just entering a cell, the free
//! surface) never feeds its poorly determined `p_i/m_i` from step 2 into the stress update;
//! USL does, and is known to lose energy stability there. MUSL also keeps the energy balance
//! closed to a fraction of a percent here (crates/voidlab-sim/tests/mpm/elastic.rs), which the energy ledger
//! checks at every level.
//!
//! Strain measure: the kernels are small-strain; they receive the engineering increment
//! `ΔF11` (not `Δt ∂v/∂x`), which is work-conjugate per reference volume to σ11 (= the first
//! Piola stress in uniaxial strain, the section does not change). Then the grid's internal
//! power `Σ V_p σ11 ∂v/∂x = Σ V0_p σ11 Ḟ11` equals the kernels' stress power exactly, and a
//! linear elastic bar obeys the linear wave equation in the reference frame, whose solution
//! is the exact one the elastic tests compare with (theory E.3).

use super::body::{fill_slab, Body, FLYER, TARGET};
use super::contact;
use super::energy::EnergyLedger;
use super::grid::{Grid, NodalField};
use super::particles::Particles;
use super::scene::Scene;
use super::shape::{ShapeFunction, Stencil};
use super::MpmError;
use voidlab_kernels::material::substep::{update_with_substeps, Substepping, MAX_POROSITY_GROWTH};
use voidlab_kernels::material::{Behaviour, Increment, Tangents};
use voidlab_kernels::tensor::Mandel;

/// Largest grid accepted (nodes); a larger one means an end time far beyond the impact.
pub const MAX_NODES: usize = 10_000_000;

/// A running flyer-plate simulation at one cell size.
#[derive(Debug)]
pub struct Simulation<'a, B: Behaviour> {
    behaviour: &'a B,
    /// Background grid.
    pub grid: Grid,
    /// Nodal fields of the flyer (`[0]`) and the target (`[1]`).
    pub fields: [NodalField; 2],
    /// All particles (flyer first, then target).
    pub particles: Particles<B::State>,
    /// The flyer and the target.
    pub bodies: [Body; 2],
    /// Shape function.
    pub shape: ShapeFunction,
    /// Courant number.
    pub cfl: f64,
    /// Time since impact (s).
    pub time: f64,
    /// Steps taken.
    pub steps: usize,
    /// Largest particle displacement in one step, as a fraction of the cell size.
    pub max_cell_fraction: f64,
    /// Constitutive updates that needed substepping (see [`update_with_substeps`]).
    pub substepped_updates: usize,
    /// When a particle's increment is split (the porosity-growth bound
    /// [`MAX_POROSITY_GROWTH`], kernel non-convergence, negative dissipation).
    substepping: Substepping,
    /// Nodes joined by the contact in the last step.
    joined: Vec<bool>,
    /// Half the internal work of the last step (see [`EnergyLedger::half_step_work`]).
    half_step_work: f64,
    initial_kinetic: f64,
    plastic: f64,
    decohesion: f64,
    viscous: f64,
    density: f64,
    scene: Scene,
    wave_speed: f64,
    stencils: Vec<Stencil>,
    old_momentum: [Vec<f64>; 2],
}

impl<'a, B: Behaviour> Simulation<'a, B> {
    /// Sets up the impact: flyer on `[−h_f, 0]` at `impact_velocity`, target on `[0, h_t]` at
    /// rest, `n_p` particles per cell, and a grid with margins for the motion until
    /// `end_time`.
    ///
    /// ```text
    /// margin = 1.5 v t_end + 4 h  on both sides;   c_L = sqrt(M/ρ)
    /// ```
    /// Fails for an invalid scene, or `impact_velocity ≥ c_L` (the compressive strain
    /// v/(2 c_L) would exceed 50 %, far outside a small-strain kernel).
    pub fn new(
        behaviour: &'a B,
        density: f64,
        scene: &Scene,
        impact_velocity: f64,
        cell_size: f64,
    ) -> Result<Self, MpmError> {
        scene.validate()?;
        voidlab_kernels::error::check_range("density", density, 0.0, false, f64::INFINITY, false)?;
        let wave_speed = behaviour.elasticity().longitudinal_wave_speed(density);
        voidlab_kernels::error::check_range(
            "impact_velocity",
            impact_velocity,
            0.0,
            false,
            wave_speed,
            false,
        )?;
        let margin = 1.5 * impact_velocity * scene.end_time + 4.0 * cell_size;
        let grid = Grid::covering(
            -scene.flyer_thickness - margin,
            scene.target_thickness + margin,
            cell_size,
        );
        if grid.nodes > MAX_NODES {
            // The grid spans the motion until end_time; refuse before allocating it.
            return Err(MpmError::Scene(voidlab_kernels::error::ParameterError::new(
                "end_time",
                scene.end_time,
                format!(
                    "a duration for which the grid (margin 1.5 v t_end + 4 h) keeps at most {MAX_NODES} nodes"
                ),
            )));
        }
        let mut particles = Particles::new();
        let state = behaviour.initial_state();
        let ppc = scene.particles_per_cell;
        let flyer_cells = Scene::cells(scene.flyer_thickness, cell_size);
        let target_cells = Scene::cells(scene.target_thickness, cell_size);
        let flyer = fill_slab(
            &mut particles,
            "flyer",
            FLYER,
            -(flyer_cells as f64) * cell_size,
            flyer_cells,
            cell_size,
            ppc,
            density,
            impact_velocity,
            &state,
        );
        let target = fill_slab(
            &mut particles,
            "target",
            TARGET,
            0.0,
            target_cells,
            cell_size,
            ppc,
            density,
            0.0,
            &state,
        );
        let n = particles.len();
        let initial_kinetic = particles.kinetic_energy();
        Ok(Self {
            behaviour,
            grid,
            fields: [NodalField::new(grid.nodes), NodalField::new(grid.nodes)],
            particles,
            bodies: [flyer, target],
            shape: scene.shape_function,
            cfl: scene.cfl,
            time: 0.0,
            steps: 0,
            max_cell_fraction: 0.0,
            substepped_updates: 0,
            substepping: Substepping::bounded_growth(behaviour, MAX_POROSITY_GROWTH),
            joined: vec![false; grid.nodes],
            half_step_work: 0.0,
            initial_kinetic,
            plastic: 0.0,
            decohesion: 0.0,
            viscous: 0.0,
            density,
            scene: scene.clone(),
            wave_speed,
            stencils: vec![Stencil::default(); n],
            old_momentum: [vec![0.0; grid.nodes], vec![0.0; grid.nodes]],
        })
    }

    /// The behaviour the particles carry.
    pub fn behaviour(&self) -> &B {
        self.behaviour
    }

    /// Elastic longitudinal wave speed `c_L = sqrt(M/ρ)` (m/s).
    pub fn wave_speed(&self) -> f64 {
        self.wave_speed
    }

    /// Stable time step from the Courant number.
    ///
    /// ```text
    /// Δt = cfl h / max_p (c_L F11_p + |v_p| + 2 c1 c_L + 2 c2 h |L_p|)
    /// ```
    /// `c_L F11` is the speed at which the elastic wave crosses the current grid (the
    /// wave covers reference length at `c_L`, stretched by F11); `|v_p|` adds the
    /// advection, so no particle moves more than `cfl h` per step however fast the flyer.
    /// `c_L` is the elastic speed, an upper bound of the plastic and damaged wave speeds of
    /// GTN and decohesion (their uniaxial-strain tangents never exceed M). Failed particles
    /// (no stress) carry no wave and are left out; a particle moving faster than every
    /// wave still bounds Δt through the `c_L` floor of the maximum. The viscosity
    /// terms are the usual diffusive bound of an explicit viscous stress (Wilkins 1980).
    pub fn stable_time_step(&self) -> f64 {
        let p = &self.particles;
        let (c1, c2) = (self.scene.viscosity_linear, self.scene.viscosity_quadratic);
        let h = self.grid.cell_size;
        let fastest = (0..p.len())
            .filter(|&i| !self.behaviour.failed(&p.state[i]))
            .map(|i| {
                self.wave_speed * (p.stretch[i] + 2.0 * c1)
                    + p.velocity[i].abs()
                    + 2.0 * c2 * h * p.strain_rate[i].abs()
            })
            .fold(self.wave_speed, f64::max);
        let fastest_failed = (0..p.len())
            .filter(|&i| self.behaviour.failed(&p.state[i]))
            .map(|i| p.velocity[i].abs())
            .fold(0.0, f64::max);
        self.cfl * self.grid.cell_size / fastest.max(fastest_failed)
    }

    /// Axial stress σ11 of particle `p`.
    pub fn stress(&self, p: usize) -> f64 {
        self.behaviour.stress(&self.particles.state[p])[0]
    }

    /// Velocity of the target's rear (free-surface) particle.
    pub fn free_surface_velocity(&self) -> f64 {
        let b = &self.bodies[TARGET];
        self.particles.velocity[b.first + b.count - 1]
    }

    /// Momentum per unit area of body `b` (`Σ m_p v_p`).
    pub fn body_momentum(&self, b: usize) -> f64 {
        let p = &self.particles;
        self.bodies[b]
            .range()
            .map(|i| p.mass[i] * p.velocity[i])
            .sum()
    }

    /// Gap between the flyer's front face and the target's rear-facing (impact) face.
    ///
    /// ```text
    /// gap = (x_first_target − l_p) − (x_last_flyer + l_p)
    /// ```
    pub fn interface_gap(&self) -> f64 {
        let (f, t) = (&self.bodies[FLYER], &self.bodies[TARGET]);
        let last = f.first + f.count - 1;
        let p = &self.particles;
        (p.position[t.first] - p.half_length(t.first)) - (p.position[last] + p.half_length(last))
    }

    /// The energy ledger now.
    pub fn ledger(&self) -> EnergyLedger {
        let p = &self.particles;
        let stored = (0..p.len())
            .map(|i| p.reference_volume[i] * self.behaviour.stored_energy(&p.state[i]))
            .sum();
        EnergyLedger {
            initial_kinetic: self.initial_kinetic,
            kinetic: p.kinetic_energy(),
            stored,
            plastic: self.plastic,
            decohesion: self.decohesion,
            viscous: self.viscous,
            half_step_work: self.half_step_work,
        }
    }

    fn material_error(
        &self,
        particle: usize,
        error: voidlab_kernels::error::MaterialError,
    ) -> MpmError {
        MpmError::Material {
            cell_size: self.grid.cell_size,
            time: self.time,
            particle,
            error,
        }
    }

    /// Advances by `dt` (MUSL, see the module documentation).
    pub fn step(&mut self, dt: f64) -> Result<(), MpmError> {
        let h = self.grid.cell_size;
        let n = self.particles.len();
        // Stencils at the start-of-step positions, shared by every transfer of the step.
        for p in 0..n {
            let st = self
                .shape
                .stencil(
                    self.particles.position[p],
                    // A strongly stretched (spalled) particle would outgrow the GIMP
                    // support; l_p ≤ h/2 keeps the stencil at ≤ 3 nodes.
                    self.particles.half_length(p).min(0.5 * h),
                    self.grid.origin,
                    h,
                    self.grid.nodes,
                )
                .ok_or(MpmError::LeftGrid {
                    cell_size: h,
                    time: self.time,
                    particle: p,
                    position: self.particles.position[p],
                })?;
            self.stencils[p] = st;
        }
        // 1. particle to grid.
        for f in &mut self.fields {
            f.clear();
        }
        for p in 0..n {
            let b = self.particles.body[p];
            let st = self.stencils[p];
            let m = self.particles.mass[p];
            let mv = m * self.particles.velocity[p];
            let volume = self.particles.reference_volume[p] * self.particles.stretch[p];
            let axial = self.behaviour.stress(&self.particles.state[p])[0]
                + self.particles.viscous_stress[p];
            let vs = volume * axial;
            let f = &mut self.fields[b];
            for k in 0..st.len {
                let i = st.first + k;
                f.mass[i] += st.weight[k] * m;
                f.momentum[i] += st.weight[k] * mv;
                f.force[i] -= vs * st.gradient[k];
            }
        }
        // 2. grid momentum update and contact.
        for (f, old) in self.fields.iter_mut().zip(&mut self.old_momentum) {
            old.copy_from_slice(&f.momentum);
            for (pm, fi) in f.momentum.iter_mut().zip(&f.force) {
                *pm += dt * fi;
            }
        }
        let [flyer, target] = &mut self.fields;
        contact::resolve(flyer, target, &mut self.joined);
        let [old_flyer, old_target] = &mut self.old_momentum;
        contact::join(
            &flyer.mass,
            &target.mass,
            old_flyer,
            old_target,
            &self.joined,
        );
        // 3. grid to particles (FLIP velocity, position from the updated grid velocity).
        for p in 0..n {
            let b = self.particles.body[p];
            let st = self.stencils[p];
            let f = &self.fields[b];
            let old = &self.old_momentum[b];
            let (mut dv, mut vx) = (0.0, 0.0);
            for k in 0..st.len {
                let i = st.first + k;
                let m = f.mass[i];
                if m > 0.0 {
                    let v_new = f.momentum[i] / m;
                    dv += st.weight[k] * (v_new - old[i] / m);
                    vx += st.weight[k] * v_new;
                }
            }
            let dx = dt * vx;
            if !(dx.is_finite() && dv.is_finite()) {
                return Err(MpmError::NonFinite {
                    cell_size: h,
                    time: self.time,
                    what: "particle velocity",
                });
            }
            let fraction = dx.abs() / h;
            self.max_cell_fraction = self.max_cell_fraction.max(fraction);
            if fraction > 1.0 {
                return Err(MpmError::TooFast {
                    cell_size: h,
                    time: self.time,
                    particle: p,
                    displacement: dx,
                });
            }
            self.particles.velocity[p] += dv;
            self.particles.position[p] += dx;
        }
        // 4. MUSL: remap the updated particle momenta, contact again.
        for f in &mut self.fields {
            f.momentum.fill(0.0);
        }
        for p in 0..n {
            let b = self.particles.body[p];
            let st = self.stencils[p];
            let mv = self.particles.mass[p] * self.particles.velocity[p];
            let f = &mut self.fields[b];
            for k in 0..st.len {
                f.momentum[st.first + k] += st.weight[k] * mv;
            }
        }
        let [flyer, target] = &mut self.fields;
        contact::join(
            &flyer.mass,
            &target.mass,
            &mut flyer.momentum,
            &mut target.momentum,
            &self.joined,
        );
        // 5. strain increments and constitutive updates.
        let mut work = 0.0;
        for p in 0..n {
            let b = self.particles.body[p];
            let st = self.stencils[p];
            let f = &self.fields[b];
            let mut grad_v = 0.0;
            for k in 0..st.len {
                grad_v += st.gradient[k] * f.velocity(st.first + k);
            }
            let stretch = self.particles.stretch[p];
            let d_stretch = stretch * grad_v * dt;
            let mut de = Mandel::zeros();
            de[0] = d_stretch;
            let (up, pieces) = update_with_substeps(
                self.behaviour,
                &self.particles.state[p],
                &Increment::new(de, self.time, dt),
                &self.substepping,
                Tangents::NONE,
            )
            .map_err(|e| self.material_error(p, e))?;
            if pieces > 1 {
                self.substepped_updates += 1;
            }
            let new_stretch = stretch + d_stretch;
            if !(new_stretch > 0.0 && new_stretch.is_finite()) {
                return Err(MpmError::Inverted {
                    cell_size: h,
                    time: self.time,
                    particle: p,
                    stretch: new_stretch,
                });
            }
            let v0 = self.particles.reference_volume[p];
            // The viscous stress that acted in this step's forces does work on ΔF11;
            // the new one (from this step's rate) acts in the next step.
            self.viscous += v0 * self.particles.viscous_stress[p] * d_stretch;
            self.particles.strain_rate[p] = grad_v;
            self.particles.viscous_stress[p] =
                self.scene
                    .viscous_stress(self.density / new_stretch, h, self.wave_speed, grad_v);
            self.particles.stretch[p] = new_stretch;
            // Internal work of the step at the end-of-step stresses (the forces of the next
            // step), for the ledger's time-centring term.
            work += v0
                * (self.behaviour.stress(&up.state)[0] + self.particles.viscous_stress[p])
                * d_stretch;
            self.particles.state[p] = up.state;
            self.particles.plastic_dissipation[p] += v0 * up.plastic_dissipation;
            self.particles.decohesion_dissipation[p] += v0 * up.decohesion_dissipation;
            self.plastic += v0 * up.plastic_dissipation;
            self.decohesion += v0 * up.decohesion_dissipation;
        }
        self.half_step_work = 0.5 * work;
        self.time += dt;
        self.steps += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;

    fn scene() -> Scene {
        Scene::flyer_plate(0.005, 0.01, 100.0, 2e-6, 3, vec![5e-4], 0.5)
    }

    #[test]
    fn step_works() {
        // Total momentum is conserved to round-off by every transfer and by the contact.
        let m = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let s = scene();
        let mut sim = Simulation::new(&m, 7850.0, &s, 100.0, 5e-4).unwrap();
        let p0 = sim.particles.momentum();
        assert_relative_eq!(p0, 7850.0 * 0.005 * 100.0, max_relative = 1e-12);
        for _ in 0..100 {
            let dt = sim.stable_time_step();
            sim.step(dt).unwrap();
        }
        assert_relative_eq!(sim.particles.momentum(), p0, max_relative = 1e-12);
        assert!(sim.ledger().error() < 0.05);
        assert!(sim.max_cell_fraction < 0.5);
    }

    #[test]
    fn step_handles_errors() {
        let m = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let s = scene();
        let c = m.elasticity.longitudinal_wave_speed(7850.0);
        match Simulation::new(&m, 7850.0, &s, 1.2 * c, 5e-4) {
            Err(MpmError::Scene(e)) => assert_eq!(e.name, "impact_velocity"),
            other => panic!("expected a scene error, got {other:?}"),
        }
        let mut long = s.clone();
        long.end_time = 1e3;
        match Simulation::new(&m, 7850.0, &long, 100.0, 5e-4) {
            Err(MpmError::Scene(e)) => assert_eq!(e.name, "end_time"),
            other => panic!("expected a scene error, got {other:?}"),
        }
        match Simulation::new(&m, -1.0, &s, 100.0, 5e-4) {
            Err(MpmError::Scene(e)) => assert_eq!(e.name, "density"),
            other => panic!("expected a scene error, got {other:?}"),
        }
    }
}
