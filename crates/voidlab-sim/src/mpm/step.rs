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
//! first step, independently of Δt (docs/notes/mpm3.md). Deciding the remap's contact anew
//! (instead of reusing J) added a further 1 % loss in the step where the bodies separate.
//! Why MUSL: the strain increment is computed from the velocities of the *updated* particle
//! momenta, so a node that carries a tiny mass (a particle just entering a cell, the free
//! surface) never feeds its poorly determined `p_i/m_i` from step 2 into the stress update;
//! USL does, and is known to lose energy stability there. MUSL also keeps the energy balance
//! closed to a fraction of a percent here (tests/mpm_elastic.rs), which the energy ledger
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
use voidlab_kernels::material::{Behaviour, Tangents};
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
            let (up, pieces) = update_with_substeps(self.behaviour, &self.particles.state[p], &de)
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

/// Deepest halving of a strain increment in [`update_with_substeps`] (a piece is at least
/// 2⁻¹⁰ of the increment).
pub const MAX_SUBSTEP_DEPTH: u32 = 10;

/// Largest growth factor of the porosity f_{k+1}/f_k accepted in one piece of an increment.
///
/// ```text
/// tiny f, one implicit piece:  f_{k+1} = f_k/(1 − c),   continuum:  f_{k+1} = f_k e^c,
/// c = (3/2) q1 q2 sinh(x) σ_y Δε_q/q,   f_{k+1}/f_k ≤ 1.1  ⇔  c ≤ 0.091  (ln-growth error ≤ 5 %)
/// ```
/// Why: behind the compaction wave the voids are nearly closed (f ~ 1e-35) and regrow in the
/// tensile pulse at a rate ∝ sinh x, i.e. e-fold within a few 10⁻⁴ of strain. One explicit
/// step then has c ≫ 1, where the implicit growth has no root near f_k and the return map's
/// only root is far away on the relaxed branch (docs/notes/gtn.md, "Tiny porosity in tension").
/// The bound keeps every piece on the branch that starts at f_k. Unlike a kernel error it is
/// an accuracy control: at [`MAX_SUBSTEP_DEPTH`] the piece is accepted as it is.
pub const MAX_POROSITY_GROWTH: f64 = 1.1;

/// Integrates `Δε` with the behaviour in pieces of 2^−d of it, refining d when the kernel's
/// local Newton solve does not converge or has no solution, when an update violates the
/// second law (`σ:Δε_p < −1e-9 σ_scale |Δε|`, a wrong root of the return map), or when the
/// porosity grows by more than [`MAX_POROSITY_GROWTH`] in a piece; returns the update and the
/// pieces used.
///
/// ```text
/// Δε = Σ_k Δε/2^{d_k}   (d_k = 0 … 10),   dissipation summed over the pieces
/// growth refused at f_{k+1}/f_k = r:  c = 1 − 1/r,  d += ⌈log2(c/(1 − 1/1.1))⌉
/// piece accepted with 2c ≤ 1 − 1/1.1 (or no growth):  d −= 1 where the pieces realign
/// ```
/// Why: behind the impact shock the strain increment of one explicit step can be several
/// 10⁻³ on a point whose voids have just closed (f ~ 1e-7), where a return map may stall;
/// cutting the increment is the standard remedy (MFront's substepping) and does not change
/// the converged answer. The regrowth of nearly closed voids needs hundreds of pieces, so the
/// piece size is adapted as the increment is crossed (each refused size is tried once, not
/// once per piece). Any other kernel error, or a failure at the finest piece, is returned.
pub fn update_with_substeps<B: Behaviour>(
    behaviour: &B,
    state: &B::State,
    strain_increment: &Mandel,
) -> Result<
    (voidlab_kernels::material::Update<B::State>, usize),
    voidlab_kernels::error::MaterialError,
> {
    // Second law: σ_{n+1}:Δε_p ≥ 0 up to round-off of the stress work of the increment.
    let dissipation_tolerance = 1e-9 * behaviour.stress_scale() * strain_increment.norm();
    // The common case: one piece, no clone of the state.
    let mut depth = match piece(behaviour, state, strain_increment, 0, dissipation_tolerance)? {
        Piece::Accepted(u, _) => return Ok((u, 1)),
        Piece::Refused(_, halvings) => halvings,
    };
    // position in the increment, in units of its finest piece
    let end = 1u64 << MAX_SUBSTEP_DEPTH;
    let mut position = 0u64;
    let mut total = voidlab_kernels::material::Update {
        state: state.clone(),
        plastic_dissipation: 0.0,
        decohesion_dissipation: 0.0,
    };
    let mut pieces = 0;
    while position < end {
        let increment = strain_increment / f64::from(1u32 << depth);
        match piece(
            behaviour,
            &total.state,
            &increment,
            depth,
            dissipation_tolerance,
        )? {
            Piece::Accepted(u, coarsen) => {
                total.state = u.state;
                total.plastic_dissipation += u.plastic_dissipation;
                total.decohesion_dissipation += u.decohesion_dissipation;
                pieces += 1;
                position += 1 << (MAX_SUBSTEP_DEPTH - depth);
                if coarsen
                    && depth > 1
                    && position.is_multiple_of(1 << (MAX_SUBSTEP_DEPTH - depth + 1))
                {
                    depth -= 1;
                }
            }
            Piece::Refused(error, _) if depth == MAX_SUBSTEP_DEPTH => return Err(error),
            Piece::Refused(_, halvings) => depth = (depth + halvings).min(MAX_SUBSTEP_DEPTH),
        }
    }
    Ok((total, pieces))
}

/// Outcome of one piece of [`update_with_substeps`].
enum Piece<S> {
    /// Accepted; `true` if a piece twice as large would likely have been accepted too.
    Accepted(voidlab_kernels::material::Update<S>, bool),
    /// Refused, with the reason and the halvings the next try needs.
    Refused(voidlab_kernels::error::MaterialError, u32),
}

/// Integrates one piece at depth `depth` and decides whether it is accepted.
fn piece<B: Behaviour>(
    behaviour: &B,
    state: &B::State,
    increment: &Mandel,
    depth: u32,
    dissipation_tolerance: f64,
) -> Result<Piece<B::State>, voidlab_kernels::error::MaterialError> {
    use voidlab_kernels::error::MaterialError;
    let bound = 1.0 - 1.0 / MAX_POROSITY_GROWTH;
    match behaviour.update(state, increment, Tangents::NONE) {
        Ok(u) if u.plastic_dissipation < -dissipation_tolerance => Ok(Piece::Refused(
            MaterialError::NotConverged {
                solver: "mpm acceptance of the update (negative plastic dissipation)",
                iterations: 1 << depth,
                residual: u.plastic_dissipation,
            },
            1,
        )),
        Ok(u) => {
            let (f, grown) = (behaviour.porosity(state), behaviour.porosity(&u.state));
            // growth from f = 0 is nucleation, which the bound does not limit
            if f == 0.0 || grown <= f {
                return Ok(Piece::Accepted(u, true));
            }
            // f_{k+1}/f_k = 1/(1 − c) on the branch from f_k: c/N per piece meets the bound
            let c = 1.0 - f / grown;
            if depth == MAX_SUBSTEP_DEPTH || c <= bound {
                return Ok(Piece::Accepted(u, 2.0 * c <= bound));
            }
            let halvings = ((c / bound).log2().ceil() as u32).max(1);
            Ok(Piece::Refused(
                MaterialError::NotConverged {
                    solver: "mpm porosity growth bound",
                    iterations: 1 << depth,
                    residual: grown / f,
                },
                halvings,
            ))
        }
        Err(e @ (MaterialError::NotConverged { .. } | MaterialError::NoSolution { .. })) => {
            Ok(Piece::Refused(e, 1))
        }
        Err(e) => Err(e),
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

    /// Elastic in σ11 only, refusing increments larger than `limit` (as a stalled Newton
    /// solve would), optionally reporting a negative dissipation.
    #[derive(Debug, Clone)]
    struct Picky {
        elastic: Elastic,
        limit: f64,
        dissipation: f64,
    }

    impl Behaviour for Picky {
        type State = Mandel;
        fn elasticity(&self) -> &IsotropicElasticity {
            &self.elastic.elasticity
        }
        fn stress_scale(&self) -> f64 {
            1e8
        }
        fn initial_state(&self) -> Mandel {
            Mandel::zeros()
        }
        fn update(
            &self,
            state: &Mandel,
            de: &Mandel,
            tangents: Tangents<'_>,
        ) -> Result<voidlab_kernels::material::Update<Mandel>, voidlab_kernels::error::MaterialError>
        {
            if de.norm() > self.limit {
                return Err(voidlab_kernels::error::MaterialError::NotConverged {
                    solver: "picky",
                    iterations: 1,
                    residual: 1.0,
                });
            }
            let mut u = self.elastic.update(state, de, tangents)?;
            u.plastic_dissipation = self.dissipation * de.norm();
            Ok(u)
        }
        fn stress(&self, state: &Mandel) -> Mandel {
            *state
        }
    }

    #[test]
    fn update_with_substeps_works() {
        let elastic = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let b = Picky {
            elastic,
            limit: 1e-3,
            dissipation: 1e6,
        };
        let mut de = Mandel::zeros();
        de[0] = 3.5e-3;
        let (u, pieces) = update_with_substeps(&b, &Mandel::zeros(), &de).unwrap();
        assert_eq!(pieces, 4);
        assert_relative_eq!(
            u.state[0],
            elastic.elasticity.p_wave() * 3.5e-3,
            max_relative = 1e-12
        );
        assert_relative_eq!(u.plastic_dissipation, 1e6 * 3.5e-3, max_relative = 1e-12);
        let (_, one) = update_with_substeps(&elastic, &Mandel::zeros(), &de).unwrap();
        assert_eq!(one, 1);
    }

    #[test]
    fn update_with_substeps_handles_errors() {
        let elastic = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        // Still too large after 1024 pieces: the kernel's error is returned.
        let b = Picky {
            elastic,
            limit: 1e-6,
            dissipation: 0.0,
        };
        assert!(matches!(
            update_with_substeps(&b, &Mandel::zeros(), &de),
            Err(voidlab_kernels::error::MaterialError::NotConverged {
                solver: "picky",
                ..
            })
        ));
        // A negative dissipation (second-law violation) is never accepted.
        let b = Picky {
            elastic,
            limit: 1.0,
            dissipation: -1e6,
        };
        let e = update_with_substeps(&b, &Mandel::zeros(), &de).unwrap_err();
        assert!(
            e.to_string().contains("negative plastic dissipation"),
            "{e}"
        );
        // Non-convergence is the only error that triggers substepping.
        de[0] = f64::NAN;
        assert!(matches!(
            update_with_substeps(&elastic, &Mandel::zeros(), &de),
            Err(voidlab_kernels::error::MaterialError::NonFinite(_))
        ));
    }

    /// Voids that grow as backward Euler does for tiny f: f_{n+1} = f_n/(1 − k|Δε|).
    struct Voids {
        elastic: Elastic,
        rate: f64,
    }

    impl Behaviour for Voids {
        type State = (Mandel, f64);
        fn elasticity(&self) -> &IsotropicElasticity {
            &self.elastic.elasticity
        }
        fn stress_scale(&self) -> f64 {
            1e8
        }
        fn initial_state(&self) -> (Mandel, f64) {
            (Mandel::zeros(), 0.0)
        }
        fn update(
            &self,
            state: &(Mandel, f64),
            de: &Mandel,
            tangents: Tangents<'_>,
        ) -> Result<
            voidlab_kernels::material::Update<(Mandel, f64)>,
            voidlab_kernels::error::MaterialError,
        > {
            let c = self.rate * de.norm();
            // past the fold a far root: the voids jump to 0.5
            let f = if c < 1.0 { state.1 / (1.0 - c) } else { 0.5 };
            let u = self.elastic.update(&state.0, de, tangents)?;
            Ok(voidlab_kernels::material::Update {
                state: (u.state, f),
                plastic_dissipation: 0.0,
                decohesion_dissipation: 0.0,
            })
        }
        fn stress(&self, state: &(Mandel, f64)) -> Mandel {
            state.0
        }
        fn porosity(&self, state: &(Mandel, f64)) -> f64 {
            state.1
        }
    }

    #[test]
    fn porosity_growth_bound_works() {
        // c = 3 in one increment: e^3 = 20.1 in the continuum, no root near f_n in one piece
        let b = Voids {
            elastic: Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap()),
            rate: 300.0,
        };
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        let f0 = 1e-30;
        let (u, pieces) = update_with_substeps(&b, &(Mandel::zeros(), f0), &de).unwrap();
        // every piece grows f by at most 1.1: c/N ≤ 1 − 1/1.1
        let c = 3.0;
        assert!(
            pieces as f64 >= c / (1.0 - 1.0 / MAX_POROSITY_GROWTH),
            "{pieces}"
        );
        // and the product of the pieces is backward Euler's at that N, within 5 % of e^c
        let n = pieces as f64;
        assert_relative_eq!(u.state.1, f0 / (1.0 - c / n).powf(n), max_relative = 1e-12);
        assert_relative_eq!(u.state.1 / f0, c.exp(), max_relative = 0.1);
        // growth from f = 0 (nucleation) is not limited: one piece, even to the far root
        let (u, one) = update_with_substeps(&b, &(Mandel::zeros(), 0.0), &de).unwrap();
        assert_eq!((u.state.1, one), (0.5, 1));
    }

    #[test]
    fn porosity_growth_bound_handles_errors() {
        // growth faster than the deepest halving can bound is accepted, not an error: the
        // bound is an accuracy control
        let b = Voids {
            elastic: Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap()),
            rate: 1e7,
        };
        let mut de = Mandel::zeros();
        de[0] = 1e-2;
        let (u, pieces) = update_with_substeps(&b, &(Mandel::zeros(), 1e-30), &de).unwrap();
        // the first piece of the finest size reaches the far root; the others keep it
        assert_eq!(u.state.1, 0.5);
        assert!(pieces > 1 && pieces < 1 << MAX_SUBSTEP_DEPTH, "{pieces}");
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
