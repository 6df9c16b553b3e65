//! The flyer-plate scene of an MPM run, with validation.
//!
//! It mirrors the `[scene]` table of an MPM case (docs/interface.md "MPM runs"; the case
//! schema lives in the application crate): `flyer_thickness`, `target_thickness`,
//! `impact_velocity` or a sweep `impact_velocities`, `end_time`, `particles_per_cell`,
//! `cell_sizes`, `cfl`, `shape_function` and the artificial bulk viscosity
//! `viscosity_linear`, `viscosity_quadratic` (default 0 = off).

use super::shape::ShapeFunction;
use voidlab_kernels::error::{check_range, ParameterError};

/// Largest particle count per cell accepted (more gives no benefit in 1D and costs time).
pub const MAX_PARTICLES_PER_CELL: usize = 16;

/// Largest number of particles of one level: a bound that keeps a level's memory below about
/// a gigabyte (a GTN particle with decohesion carries a few hundred bytes).
pub const MAX_PARTICLES: f64 = 2e6;

/// Largest number of grid nodes of one level. The grid covers the bodies and the distance
/// they may travel, 1.5 v end_time on each side ([`crate::mpm::Simulation::new`]).
pub const MAX_GRID_NODES: f64 = 1e7;

/// The flyer-plate scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Flyer thickness h_f (m).
    pub flyer_thickness: f64,
    /// Target thickness h_t (m).
    pub target_thickness: f64,
    /// Flyer velocity at impact, moving `+x` toward the target at rest (m/s).
    pub impact_velocity: Option<f64>,
    /// A list of impact velocities (velocity sweep), used instead of `impact_velocity`.
    pub impact_velocities: Option<Vec<f64>>,
    /// Simulated time after impact (s).
    pub end_time: f64,
    /// Particles per cell n_p (in 1D the decohesion length is `L_e = h/n_p`, theory D.1).
    pub particles_per_cell: usize,
    /// Cell sizes h (m); more than one is a mesh study.
    pub cell_sizes: Vec<f64>,
    /// Courant number: `Δt = cfl h / max_p(c_L (F11_p + 2 c1) + |v_p| + 2 c2 h |L_p|)` (the
    /// viscosity terms keep the damped wave stable), allowed `(0, 1]`.
    pub cfl: f64,
    /// Shape function (default GIMP).
    pub shape_function: ShapeFunction,
    /// Linear artificial-viscosity coefficient c1 (default 0, off), see [`Scene::viscous_stress`].
    pub viscosity_linear: f64,
    /// Quadratic (von Neumann–Richtmyer) artificial-viscosity coefficient c2 (default 0, off).
    pub viscosity_quadratic: f64,
}

impl Scene {
    /// Checks every key and returns the first violation, naming the key and its allowed range.
    ///
    /// ```text
    /// h_f, h_t, end_time, h > 0;  1 ≤ n_p ≤ 16;  0 < cfl ≤ 1;  v > 0;
    /// h_f/h and h_t/h integers (a node sits on the impact plane and every particle has
    /// the same size, so L_e = h/n_p exactly)
    /// ```
    pub fn validate(&self) -> Result<(), ParameterError> {
        let pos = |name, v| check_range(name, v, 0.0, false, f64::INFINITY, false);
        pos("flyer_thickness", self.flyer_thickness)?;
        pos("target_thickness", self.target_thickness)?;
        pos("end_time", self.end_time)?;
        check_range("cfl", self.cfl, 0.0, false, 1.0, true)?;
        check_range(
            "viscosity_linear",
            self.viscosity_linear,
            0.0,
            true,
            2.0,
            true,
        )?;
        check_range(
            "viscosity_quadratic",
            self.viscosity_quadratic,
            0.0,
            true,
            4.0,
            true,
        )?;
        check_range(
            "particles_per_cell",
            self.particles_per_cell as f64,
            1.0,
            true,
            MAX_PARTICLES_PER_CELL as f64,
            true,
        )?;
        match (&self.impact_velocity, &self.impact_velocities) {
            (Some(v), None) => pos("impact_velocity", *v)?,
            (None, Some(list)) if !list.is_empty() => {
                for v in list {
                    pos("impact_velocities", *v)?;
                }
            }
            (None, Some(_)) => {
                return Err(ParameterError::new(
                    "impact_velocities",
                    f64::NAN,
                    "a non-empty list of velocities in (0, inf)",
                ))
            }
            (Some(v), Some(_)) => {
                return Err(ParameterError::new(
                    "impact_velocity",
                    *v,
                    "absent when impact_velocities is given (give one of the two)",
                ))
            }
            (None, None) => {
                return Err(ParameterError::new(
                    "impact_velocity",
                    f64::NAN,
                    "(0, inf); required unless impact_velocities is given",
                ))
            }
        }
        if self.cell_sizes.is_empty() {
            return Err(ParameterError::new(
                "cell_sizes",
                f64::NAN,
                "a non-empty list of sizes in (0, inf)",
            ));
        }
        for &h in &self.cell_sizes {
            pos("cell_sizes", h)?;
            for t in [self.flyer_thickness, self.target_thickness] {
                let n = t / h;
                if (n - n.round()).abs() > 1e-6 * n.max(1.0) || n.round() < 1.0 {
                    return Err(ParameterError::new(
                        "cell_sizes",
                        h,
                        "sizes that divide flyer_thickness and target_thickness into whole cells",
                    ));
                }
            }
            let particles =
                (self.flyer_thickness + self.target_thickness) / h * self.particles_per_cell as f64;
            if particles > MAX_PARTICLES {
                return Err(ParameterError::new(
                    "cell_sizes",
                    h,
                    "sizes that give at most 2e6 particles per level ((flyer_thickness + target_thickness) / h × particles_per_cell)",
                ));
            }
            for v in self.velocities() {
                let span = self.flyer_thickness
                    + self.target_thickness
                    + 2.0 * (1.5 * v * self.end_time + 4.0 * h);
                if span.is_nan() || span / h > MAX_GRID_NODES {
                    let t_max =
                        ((MAX_GRID_NODES * h - self.flyer_thickness - self.target_thickness) / 2.0
                            - 4.0 * h)
                            / (1.5 * v);
                    return Err(ParameterError::new(
                        "end_time",
                        self.end_time,
                        format!(
                            "(0, {}] s at h = {h:e} m and v = {v} m/s (the grid covers the bodies' travel, 1.5 v end_time on each side, with at most 1e7 nodes)",
                            voidlab_kernels::error::show(t_max)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A single-velocity scene with GIMP shape functions and no artificial viscosity.
    ///
    /// # Examples
    /// ```
    /// use voidlab_sim::mpm::Scene;
    /// let s = Scene::flyer_plate(0.005, 0.01, 150.0, 5e-6, 3, vec![1e-3, 5e-4], 0.5);
    /// s.validate().unwrap();
    /// assert_eq!(s.velocities(), vec![150.0]);
    /// assert_eq!(Scene::cells(s.target_thickness, 5e-4), 20);
    /// ```
    pub fn flyer_plate(
        flyer_thickness: f64,
        target_thickness: f64,
        impact_velocity: f64,
        end_time: f64,
        particles_per_cell: usize,
        cell_sizes: Vec<f64>,
        cfl: f64,
    ) -> Self {
        Self {
            flyer_thickness,
            target_thickness,
            impact_velocity: Some(impact_velocity),
            impact_velocities: None,
            end_time,
            particles_per_cell,
            cell_sizes,
            cfl,
            shape_function: ShapeFunction::Gimp,
            viscosity_linear: 0.0,
            viscosity_quadratic: 0.0,
        }
    }

    /// The impact velocities to run (one, or the sweep).
    pub fn velocities(&self) -> Vec<f64> {
        match (&self.impact_velocity, &self.impact_velocities) {
            (Some(v), _) => vec![*v],
            (None, Some(list)) => list.clone(),
            (None, None) => Vec::new(),
        }
    }

    /// The decohesion element length of a level (theory D.1, 1D bar of unit section).
    ///
    /// ```text
    /// L_e = V_p/A = h/n_p
    /// ```
    pub fn effective_length(&self, cell_size: f64) -> f64 {
        cell_size / self.particles_per_cell as f64
    }

    /// Artificial bulk viscosity, acting in compression only (von Neumann & Richtmyer 1950,
    /// with Landshoff's linear term), as an extra axial stress on the grid forces.
    ///
    /// ```text
    /// σ_v = −ρ h (c1 c_L |L| + c2 h L²)   if L = Ḟ11/F11 < 0,   else 0;   ρ = ρ0/F11
    /// ```
    /// It spreads a shock over a few cells instead of letting it ring; its work is a ledger
    /// term of its own (`energy.rs`). Zero when both coefficients are zero.
    pub fn viscous_stress(&self, density: f64, cell_size: f64, wave_speed: f64, rate: f64) -> f64 {
        if rate < 0.0 {
            -density
                * cell_size
                * (self.viscosity_linear * wave_speed * (-rate)
                    + self.viscosity_quadratic * cell_size * rate * rate)
        } else {
            0.0
        }
    }

    /// Number of whole cells in a thickness.
    pub fn cells(thickness: f64, cell_size: f64) -> usize {
        (thickness / cell_size).round() as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::flyer_plate(0.005, 0.01, 500.0, 5e-6, 3, vec![1e-3, 5e-4], 0.5)
    }

    #[test]
    fn scene_works() {
        let s = scene();
        s.validate().unwrap();
        assert_eq!(s.velocities(), vec![500.0]);
        assert_eq!(s.shape_function, ShapeFunction::Gimp);
        assert!((s.effective_length(1e-3) - 1e-3 / 3.0).abs() < 1e-18);
        assert_eq!(Scene::cells(0.01, 5e-4), 20);
        // Viscosity: zero in tension, −ρ h (c1 c |L| + c2 h L²) in compression.
        let mut v = s.clone();
        v.viscosity_linear = 0.2;
        v.viscosity_quadratic = 1.0;
        assert_eq!(v.viscous_stress(7850.0, 1e-3, 5958.0, 1e4), 0.0);
        let q = v.viscous_stress(7850.0, 1e-3, 5958.0, -1e4);
        assert!((q + 7850.0 * 1e-3 * (0.2 * 5958.0 * 1e4 + 1e-3 * 1e8)).abs() < 1e-6 * q.abs());
    }

    #[test]
    fn scene_handles_errors() {
        let bad = |change: &dyn Fn(&mut Scene)| {
            let mut s = scene();
            change(&mut s);
            s.validate().unwrap_err()
        };
        let e = bad(&|s| s.cfl = 1.5);
        assert_eq!(e.name, "cfl");
        assert_eq!(e.allowed, "(0, 1]");
        assert_eq!(bad(&|s| s.cell_sizes = vec![3e-3]).name, "cell_sizes");
        assert_eq!(bad(&|s| s.cell_sizes = vec![]).name, "cell_sizes");
        assert_eq!(
            bad(&|s| s.particles_per_cell = 0).name,
            "particles_per_cell"
        );
        assert_eq!(
            bad(&|s| s.impact_velocity = Some(-1.0)).name,
            "impact_velocity"
        );
        assert_eq!(bad(&|s| s.impact_velocity = None).name, "impact_velocity");
        assert_eq!(
            bad(&|s| s.impact_velocities = Some(vec![100.0])).name,
            "impact_velocity"
        );
        assert_eq!(bad(&|s| s.viscosity_linear = 3.0).name, "viscosity_linear");
        assert_eq!(bad(&|s| s.cell_sizes = vec![1e-9]).name, "cell_sizes");
        assert_eq!(bad(&|s| s.end_time = 1e300).name, "end_time");
    }
}
