//! Multi-velocity-field grid contact between the flyer and the target (Bardenhagen et al.
//! 2000, reduced to 1D frictionless normal contact).
//!
//! At a node where both bodies have mass, their centre-of-mass velocity is
//! ```text
//! v_cm = (p_i^f + p_i^t)/(m_i^f + m_i^t)
//! ```
//! The flyer lies on the `−x` side, so its outward normal is `+x`. The bodies approach at
//! the node when `v_i^f > v_i^t`; then both take `v_cm` (momentum is conserved exactly).
//! Otherwise each keeps its own velocity: the interface separates freely and can never
//! carry tension (a glued single field would).
//!
//! A joined node is a single-velocity node for the whole step: the FLIP reference velocity
//! and the MUSL remap are joined on the same nodes (`step.rs`). The particles then receive only
//! the joined node's acceleration, as in a single-field grid, and not the impulse that
//! equalises the two fields' velocities: applied to the particles, that impulse is a perfectly
//! inelastic collision of the node's two masses, which at the impact removed
//! ≈ h/(4 h_f)(1 − S̄/2) of the impact energy (6.7 % at h = 1 mm; docs/notes/mpm.md). This is
//! the two-pass contact of Bardenhagen et al. (2001), which corrects the interpolated
//! velocities as well as the integrated ones, with one contact decision per step.

use super::grid::NodalField;

/// Joins every shared node at which the bodies approach, recording the joined nodes.
///
/// ```text
/// joined_i = (m_i^f > 0) ∧ (m_i^t > 0) ∧ (v_i^f > v_i^t);   joined ⇒ p_i^b = m_i^b v_cm
/// ```
/// Total nodal momentum is unchanged.
pub fn resolve(flyer: &mut NodalField, target: &mut NodalField, joined: &mut [bool]) {
    for (i, j) in joined.iter_mut().enumerate() {
        let (mf, mt) = (flyer.mass[i], target.mass[i]);
        *j = mf > 0.0 && mt > 0.0 && flyer.momentum[i] / mf > target.momentum[i] / mt;
        if *j {
            let vcm = (flyer.momentum[i] + target.momentum[i]) / (mf + mt);
            flyer.momentum[i] = mf * vcm;
            target.momentum[i] = mt * vcm;
        }
    }
}

/// Joins the nodes `joined` of two momentum arrays at their centre-of-mass velocity
/// (the masses are those of the fields).
///
/// ```text
/// joined_i ⇒ p_i^b ← m_i^b (p_i^f + p_i^t)/(m_i^f + m_i^t)
/// ```
/// Used for the FLIP reference momenta and the MUSL remap of a step, so that a joined node is
/// one single-velocity node for the whole step (see `step.rs`).
pub fn join(
    mass_flyer: &[f64],
    mass_target: &[f64],
    flyer: &mut [f64],
    target: &mut [f64],
    joined: &[bool],
) {
    for (i, _) in joined.iter().enumerate().filter(|(_, &j)| j) {
        let (mf, mt) = (mass_flyer[i], mass_target[i]);
        let vcm = (flyer[i] + target[i]) / (mf + mt);
        flyer[i] = mf * vcm;
        target[i] = mt * vcm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn fields(mf: f64, vf: f64, mt: f64, vt: f64) -> (NodalField, NodalField) {
        let mut a = NodalField::new(1);
        let mut b = NodalField::new(1);
        a.mass[0] = mf;
        a.momentum[0] = mf * vf;
        b.mass[0] = mt;
        b.momentum[0] = mt * vt;
        (a, b)
    }

    #[test]
    fn resolve_works() {
        // Approaching: common velocity, momentum conserved.
        let (mut a, mut b) = fields(2.0, 10.0, 3.0, 0.0);
        let mut joined = [false];
        resolve(&mut a, &mut b, &mut joined);
        assert!(joined[0]);
        assert_relative_eq!(a.velocity(0), 4.0);
        assert_relative_eq!(b.velocity(0), 4.0);
        assert_relative_eq!(a.momentum[0] + b.momentum[0], 20.0);
        // The same node set applied to other momenta (the FLIP reference).
        let (mut pf, mut pt) = ([2.0 * 5.0], [3.0 * 0.0]);
        join(&a.mass, &b.mass, &mut pf, &mut pt, &joined);
        assert_relative_eq!(pf[0] / 2.0, 2.0);
        assert_relative_eq!(pt[0] / 3.0, 2.0);
        // Separating: untouched.
        let (mut a, mut b) = fields(2.0, -1.0, 3.0, 5.0);
        resolve(&mut a, &mut b, &mut joined);
        assert!(!joined[0]);
        assert_relative_eq!(a.velocity(0), -1.0);
        assert_relative_eq!(b.velocity(0), 5.0);
    }

    #[test]
    fn resolve_handles_errors() {
        // A node that only one body reaches is not a contact node, and join leaves it alone.
        let (mut a, mut b) = fields(2.0, 10.0, 0.0, 0.0);
        let mut joined = [true];
        resolve(&mut a, &mut b, &mut joined);
        assert!(!joined[0]);
        assert_relative_eq!(a.velocity(0), 10.0);
        assert_eq!(b.momentum[0], 0.0);
        let (mut pf, mut pt) = ([20.0], [0.0]);
        join(&a.mass, &b.mass, &mut pf, &mut pt, &joined);
        assert_eq!((pf[0], pt[0]), (20.0, 0.0));
    }
}
