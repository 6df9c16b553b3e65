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

use super::grid::NodalField;

/// Enforces contact on every shared node and returns the kinetic energy per unit area the
/// inelastic nodal collisions removed.
///
/// ```text
/// ΔE_contact = Σ_i [½ m^f (v^f)² + ½ m^t (v^t)² − ½ (m^f + m^t) v_cm²] ≥ 0   (approaching nodes)
/// ```
pub fn resolve(flyer: &mut NodalField, target: &mut NodalField) -> f64 {
    let mut dissipated = 0.0;
    for i in 0..flyer.mass.len() {
        let (mf, mt) = (flyer.mass[i], target.mass[i]);
        if mf > 0.0 && mt > 0.0 {
            let (pf, pt) = (flyer.momentum[i], target.momentum[i]);
            let (vf, vt) = (pf / mf, pt / mt);
            if vf > vt {
                let vcm = (pf + pt) / (mf + mt);
                dissipated += 0.5 * (pf * vf + pt * vt) - 0.5 * (pf + pt) * vcm;
                flyer.momentum[i] = mf * vcm;
                target.momentum[i] = mt * vcm;
            }
        }
    }
    dissipated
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
        // Approaching: common velocity, momentum conserved, energy loss = ½ μ Δv².
        let (mut a, mut b) = fields(2.0, 10.0, 3.0, 0.0);
        let loss = resolve(&mut a, &mut b);
        assert_relative_eq!(a.velocity(0), 4.0);
        assert_relative_eq!(b.velocity(0), 4.0);
        assert_relative_eq!(a.momentum[0] + b.momentum[0], 20.0);
        assert_relative_eq!(loss, 0.5 * (2.0 * 3.0 / 5.0) * 100.0, max_relative = 1e-12);
        // Separating: untouched, no loss.
        let (mut a, mut b) = fields(2.0, -1.0, 3.0, 5.0);
        assert_eq!(resolve(&mut a, &mut b), 0.0);
        assert_relative_eq!(a.velocity(0), -1.0);
        assert_relative_eq!(b.velocity(0), 5.0);
    }

    #[test]
    fn resolve_handles_errors() {
        // A node that only one body reaches is not a contact node.
        let (mut a, mut b) = fields(2.0, 10.0, 0.0, 0.0);
        assert_eq!(resolve(&mut a, &mut b), 0.0);
        assert_relative_eq!(a.velocity(0), 10.0);
        assert_eq!(b.momentum[0], 0.0);
    }
}
