//! The uniform 1D background grid and its per-body nodal fields.
//!
//! ```text
//! x_i = origin + i h,   i = 0 … nodes−1
//! ```
//! Each body has its own mass, momentum and force on every node (multi-velocity-field
//! MPM, Bardenhagen et al. 2000); the fields are combined only where [`super::contact`]
//! says the bodies approach each other.

/// Uniform grid geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Position of node 0 (m).
    pub origin: f64,
    /// Cell size h (m).
    pub cell_size: f64,
    /// Number of nodes.
    pub nodes: usize,
}

impl Grid {
    /// A grid with a node exactly at `x = 0` (the impact plane) that covers `[left, right]`.
    ///
    /// ```text
    /// origin = −ceil(−left/h) h,   nodes = ceil(right/h) + ceil(−left/h) + 1
    /// ```
    pub fn covering(left: f64, right: f64, cell_size: f64) -> Self {
        let below = (-left / cell_size).ceil().max(0.0) as usize;
        let above = (right / cell_size).ceil().max(0.0) as usize;
        Self {
            origin: -(below as f64) * cell_size,
            cell_size,
            nodes: below + above + 1,
        }
    }

    /// Position of node `i`.
    pub fn node_position(&self, i: usize) -> f64 {
        self.origin + i as f64 * self.cell_size
    }
}

/// Nodal fields of one body: lumped mass `m_i`, momentum `p_i` and internal force `f_i`.
///
/// ```text
/// m_i = Σ_p S_ip m_p,   p_i = Σ_p S_ip m_p v_p,   f_i = −Σ_p V_p σ_p ∂S_ip/∂x
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodalField {
    /// Lumped mass per unit area (kg/m²).
    pub mass: Vec<f64>,
    /// Momentum per unit area (kg/(m s)).
    pub momentum: Vec<f64>,
    /// Internal force per unit area (Pa).
    pub force: Vec<f64>,
}

impl NodalField {
    /// Zero fields on `nodes` nodes.
    pub fn new(nodes: usize) -> Self {
        Self {
            mass: vec![0.0; nodes],
            momentum: vec![0.0; nodes],
            force: vec![0.0; nodes],
        }
    }

    /// Resets every field to zero, keeping the allocation.
    pub fn clear(&mut self) {
        self.mass.fill(0.0);
        self.momentum.fill(0.0);
        self.force.fill(0.0);
    }

    /// Nodal velocity `p_i / m_i`, or 0 on an empty node.
    ///
    /// ```text
    /// v_i = p_i/m_i  if m_i > 0,  else 0
    /// ```
    pub fn velocity(&self, i: usize) -> f64 {
        if self.mass[i] > 0.0 {
            self.momentum[i] / self.mass[i]
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn covering_works() {
        let g = Grid::covering(-0.0051, 0.0102, 1e-3);
        assert_relative_eq!(g.node_position(6), 0.0, epsilon = 1e-18);
        assert!(g.node_position(0) <= -0.0051);
        assert!(g.node_position(g.nodes - 1) >= 0.0102);
        let mut f = NodalField::new(g.nodes);
        f.mass[2] = 2.0;
        f.momentum[2] = 3.0;
        assert_relative_eq!(f.velocity(2), 1.5);
        f.clear();
        assert_eq!(f.mass[2], 0.0);
    }

    #[test]
    fn velocity_handles_errors() {
        // An empty node has no velocity; it must not produce 0/0.
        let f = NodalField::new(3);
        assert_eq!(f.velocity(1), 0.0);
    }
}
