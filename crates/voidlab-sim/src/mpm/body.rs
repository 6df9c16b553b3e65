//! Bodies: the flyer and the target, each a slab of particles with its own grid field.
//!
//! The flyer occupies `[−h_f, 0]` and moves in `+x` at the impact velocity; the target
//! occupies `[0, h_t]` at rest. Both touch at `x = 0` at `t = 0` (the impact). The target's
//! rear face `x = h_t` is the free surface whose velocity is recorded.

use super::particles::Particles;

/// Index of the flyer's field.
pub const FLYER: usize = 0;
/// Index of the target's field.
pub const TARGET: usize = 1;

/// A body: a contiguous range of particles.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// `"flyer"` or `"target"`.
    pub name: &'static str,
    /// First particle index.
    pub first: usize,
    /// Number of particles.
    pub count: usize,
}

impl Body {
    /// The particle indices of the body.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.first..self.first + self.count
    }
}

/// Fills the slab `[left, left + cells h]` with `particles_per_cell` equal particles per cell
/// and returns the body.
///
/// ```text
/// x_p = left + (j + (k + ½)/n_p) h,   V0_p = h/n_p,   m_p = ρ V0_p,   v_p = velocity
/// ```
#[allow(clippy::too_many_arguments)]
pub fn fill_slab<S: Clone>(
    particles: &mut Particles<S>,
    name: &'static str,
    body: usize,
    left: f64,
    cells: usize,
    cell_size: f64,
    particles_per_cell: usize,
    density: f64,
    velocity: f64,
    state: &S,
) -> Body {
    let first = particles.len();
    let volume = cell_size / particles_per_cell as f64;
    for j in 0..cells {
        for k in 0..particles_per_cell {
            let x = left + (j as f64 + (k as f64 + 0.5) / particles_per_cell as f64) * cell_size;
            particles.push(x, velocity, density * volume, volume, body, state.clone());
        }
    }
    Body {
        name,
        first,
        count: cells * particles_per_cell,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn fill_slab_works() {
        let mut p: Particles<f64> = Particles::new();
        let b = fill_slab(
            &mut p, "flyer", FLYER, -0.005, 5, 1e-3, 3, 7850.0, 500.0, &0.0,
        );
        assert_eq!(b.range(), 0..15);
        let mass: f64 = p.mass.iter().sum();
        assert_relative_eq!(mass, 7850.0 * 0.005, max_relative = 1e-12);
        assert_relative_eq!(p.position[0], -0.005 + 1e-3 / 6.0, max_relative = 1e-12);
        assert_relative_eq!(p.position[14] + p.half_length(14), 0.0, epsilon = 1e-15);
        assert_relative_eq!(p.momentum(), mass * 500.0, max_relative = 1e-12);
    }

    #[test]
    fn fill_slab_handles_errors() {
        // Zero cells give an empty body rather than a panic.
        let mut p: Particles<f64> = Particles::new();
        let b = fill_slab(&mut p, "target", TARGET, 0.0, 0, 1e-3, 3, 7850.0, 0.0, &0.0);
        assert_eq!(b.count, 0);
        assert!(p.is_empty());
    }
}
