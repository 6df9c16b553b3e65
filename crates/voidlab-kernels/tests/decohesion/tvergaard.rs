//! Goal: the optional Needleman cubic cohesive law reproduces MFront's cohesive reference
//! `reference/tvergaard.ref` (opening-controlled with unloading, compression and
//! reloading; k_n = 2e16 Pa/m, σ_max = 200 MPa, δ = 3e-6 m; law in `reference/README.md`,
//! from thelfer/tfel `mfront/tests/behaviours/Tvergaard.mfront`).

/// Needleman's cubic cohesive law in the damage form of MFront's `Tvergaard` behaviour
/// (a traction–separation law driven by the opening directly, from an initial elastic
/// branch: kept here as the reading of the MFront reference, since voidlab's cracks are
/// rigid until onset and soften linearly, theory D.3).
///
/// ```text
/// K1 = (27/4) σ_max/δ,   d = min(max(d_n, u_n/δ), 0.99)
/// u_n ≥ 0:  t_n = K1 (1 − d)² u_n            (peak σ_max at u_n = δ/3; unloading linear to 0)
/// u_n < 0:  t_n = k_n u_n                    (contact, linear in compression)
/// G = ∫_0^δ K1 (1 − u/δ)² u du = (9/16) σ_max δ
/// ```
/// Source: `reference/README.md` (thelfer/tfel `mfront/tests/behaviours/Tvergaard.mfront`,
/// with k_n = 2e16 Pa/m, σ_max = 200 MPa, δ = 3e-6 m in `tvergaard.ref`); Tvergaard (1990).
/// Only the normal part is provided: the reference does not exercise the tangential law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeedlemanCubic {
    /// Normal stiffness in compression k_n (Pa/m).
    pub normal_stiffness: f64,
    /// Peak traction σ_max (Pa).
    pub max_traction: f64,
    /// Critical opening δ (m).
    pub critical_opening: f64,
}

/// Response of [`NeedlemanCubic::normal_response`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveResponse {
    /// Normal traction t_n (Pa).
    pub traction: f64,
    /// Damage d after the step.
    pub damage: f64,
    /// Consistent tangent `dt_n/du_n` (Pa/m).
    pub tangent: f64,
}

impl NeedlemanCubic {
    /// Largest damage, which keeps a residual stiffness (as MFront does).
    pub const MAX_DAMAGE: f64 = 0.99;

    /// Initial stiffness `K1 = (27/4) σ_max/δ` (Pa/m).
    pub fn initial_stiffness(&self) -> f64 {
        6.75 * self.max_traction / self.critical_opening
    }

    /// Fracture energy `G = (9/16) σ_max δ` (J/m²) of a monotone opening to δ.
    pub fn fracture_energy(&self) -> f64 {
        9.0 / 16.0 * self.max_traction * self.critical_opening
    }

    /// Normal traction, damage and tangent at opening `u_n` from damage `d_n` (see the type).
    pub fn normal_response(&self, damage: f64, opening: f64) -> CohesiveResponse {
        if opening < 0.0 {
            return CohesiveResponse {
                traction: self.normal_stiffness * opening,
                damage,
                tangent: self.normal_stiffness,
            };
        }
        let k1 = self.initial_stiffness();
        let trial = opening / self.critical_opening;
        let (d, tangent) = if trial > damage && trial < Self::MAX_DAMAGE {
            // Loading: d = u/δ, t = K1 (1 − u/δ)² u.
            let d = trial;
            (d, k1 * (1.0 - d) * (1.0 - 3.0 * d))
        } else {
            let d = damage.max(trial).min(Self::MAX_DAMAGE);
            (d, k1 * (1.0 - d) * (1.0 - d))
        };
        CohesiveResponse {
            traction: k1 * (1.0 - d) * (1.0 - d) * opening,
            damage: d,
            tangent,
        }
    }
}

#[test]
fn needleman_cubic_works() {
    let law = NeedlemanCubic {
        normal_stiffness: 2e16,
        max_traction: 2e8,
        critical_opening: 3e-6,
    };
    // Peak σ_max at δ/3, energy (9/16) σ_max δ by the midpoint rule, tangent by FD.
    let r = law.normal_response(0.0, 1e-6);
    assert!((r.traction - 2e8).abs() < 1e-6);
    let n = 100_000;
    let h = 0.99 * 3e-6 / n as f64;
    let mut d = 0.0;
    let mut work = 0.0;
    for i in 0..n {
        let r = law.normal_response(d, (i as f64 + 0.5) * h);
        work += r.traction * h;
        d = r.damage.min((i as f64 + 0.5) * h / 3e-6);
    }
    // ∫_0^{0.99δ} K1 (1 − u/δ)² u du = K1 δ² [x²/2 − 2x³/3 + x⁴/4]_0^{0.99}
    let x: f64 = 0.99;
    let exact =
        law.initial_stiffness() * 9e-12 * (x * x / 2.0 - 2.0 * x.powi(3) / 3.0 + x.powi(4) / 4.0);
    assert!((work - exact).abs() < 1e-8 * exact, "{work} {exact}");
    assert!((exact - law.fracture_energy()).abs() < 1e-5 * law.fracture_energy());
    for (dn, u) in [(0.0, 1.3e-6), (0.5, 0.7e-6), (0.5, -1e-9)] {
        let fd = (law.normal_response(dn, u + 1e-13).traction
            - law.normal_response(dn, u - 1e-13).traction)
            / 2e-13;
        let t = law.normal_response(dn, u).tangent;
        assert!((t - fd).abs() < 1e-6 * t.abs(), "{t} {fd}");
    }
}

fn reference() -> String {
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/../../reference/tvergaard.ref");
    std::fs::read_to_string(local).expect("reference/tvergaard.ref is part of the repository")
}

#[test]
fn needleman_cubic_reproduces_mfront_tvergaard_ref() {
    let law = NeedlemanCubic {
        normal_stiffness: 2e16,
        max_traction: 2e8,
        critical_opening: 3e-6,
    };
    let mut damage = 0.0;
    let mut rows = 0;
    for line in reference().lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let c: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let (opening, traction, d_ref) = (c[1], c[4], c[7]);
        let r = law.normal_response(damage, opening);
        damage = r.damage;
        // The file keeps 6 significant digits.
        assert!(
            (r.traction - traction).abs() <= 1e-5 * traction.abs().max(1e3),
            "t = {}: {} vs {traction}",
            c[0],
            r.traction
        );
        assert!(
            (damage - d_ref).abs() <= 1e-6,
            "t = {}: d {damage} vs {d_ref}",
            c[0]
        );
        rows += 1;
    }
    assert_eq!(rows, 38);
}
