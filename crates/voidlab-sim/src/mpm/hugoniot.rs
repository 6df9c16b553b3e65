//! The Rankine–Hugoniot end state of the plastic wave of a symmetric impact, computed from the
//! point driver's uniaxial-strain curve of the same behaviour (theory E.2–E.3): a cross-check
//! between the point driver and the MPM.
//!
//! A wave running into the target at rest (Lagrangian speed U, particle velocity u ≥ 0,
//! compression negative) obeys across each steady jump the mass and momentum conditions
//! ```text
//! [σ11] = −ρ0 U [u],   [ε11] = −[u]/U      ⇒   ρ0 U² = [σ11]/[ε11],   [u] = [ε] U
//! ```
//! and inside a simple (fan) wave dσ = ρ0 c² dε with c² = σ'(ε)/ρ0. With s = −σ11, e = −ε11
//! and the compressive curve s(e) of uniaxial strain (point driver, monotonic), the waves from
//! rest to a state e_H follow the least concave majorant P of s on [0, e_H]: its straight
//! pieces are shocks (the chord lies above the curve), its curved pieces are fans (P = s),
//! and its slope falls from front to back as the wave speeds must (Oleinik's condition). The
//! elastic precursor is the first piece (slope M up to first yield); a porous matrix then has
//! a compaction fan before the plastic shock. The particle velocity behind the waves is
//! ```text
//! u(e_H) = ∫_0^{e_H} sqrt(P'(e)/ρ0) de,      symmetric impact of like materials: u = v/2
//! ```
//! (for one shock from the yield point this is the Rayleigh-line form u_y + (e_H − e_y) U_p).
//! s(e) is the driver's curve, linear between its steps; u(e_H) grows with e_H, so e_H is
//! found by bisection, and σ_H = −s(e_H).

use std::ops::ControlFlow;

use crate::driver::{run_path_observed, Control, LoadingPath, NoProbe, SolverSettings};
use voidlab_kernels::material::Behaviour;
use voidlab_kernels::tensor::MANDEL_WEIGHTS;

/// Driver steps along the compressive uniaxial-strain path.
pub const CURVE_STEPS: usize = 40_000;

/// The Hugoniot end state of the plastic wave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HugoniotState {
    /// Particle velocity behind the plastic wave, v/2 (m/s).
    pub particle_velocity: f64,
    /// Axial strain ε11 (negative).
    pub strain: f64,
    /// Axial stress σ11 (Pa, negative).
    pub stress: f64,
    /// Lagrangian speed of the last (plastic) shock, sqrt(P'/ρ0) of the majorant's last piece
    /// (m/s).
    pub plastic_wave_speed: f64,
    /// First yield in uniaxial strain, ε11 and σ11 (the precursor's end state).
    pub yield_point: (f64, f64),
}

/// Least concave majorant of the points `curve` (e increasing from 0): the indices of its
/// vertices (monotone-chain upper hull).
fn concave_majorant(curve: &[(f64, f64)]) -> Vec<usize> {
    let mut hull: Vec<usize> = Vec::with_capacity(curve.len());
    for (i, &c) in curve.iter().enumerate() {
        while hull.len() >= 2 {
            let (a, b) = (curve[hull[hull.len() - 2]], curve[hull[hull.len() - 1]]);
            // drop b when it lies on or below the chord a–c
            if (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0) >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(i);
    }
    hull
}

/// s on the curve at `e` (linear between the driver's steps) and the index of the step after.
fn on_curve(curve: &[(f64, f64)], e: f64) -> (f64, usize) {
    let k = curve.partition_point(|p| p.0 < e).clamp(1, curve.len() - 1);
    let (a, b) = (curve[k - 1], curve[k]);
    (a.1 + (e - a.0) / (b.0 - a.0) * (b.1 - a.1), k)
}

/// The particle velocity behind the waves to `e` and the slope of the last majorant piece.
fn velocity_behind(curve: &[(f64, f64)], e: f64, density: f64) -> (f64, f64) {
    let (s, k) = on_curve(curve, e);
    let mut points = curve[..k].to_vec();
    points.push((e, s));
    let hull = concave_majorant(&points);
    let mut u = 0.0;
    let mut slope = f64::NAN;
    for w in hull.windows(2) {
        let (p, q) = (points[w[0]], points[w[1]]);
        slope = (q.1 - p.1) / (q.0 - p.0);
        u += (q.0 - p.0) * (slope.max(0.0) / density).sqrt();
    }
    (u, slope)
}

/// The compressive uniaxial-strain curve `(e, s) = (−ε11, −σ11)` of `behaviour` from the point
/// driver, to ε11 = `end` (< 0); `None` if a step does not converge.
pub fn uniaxial_strain_curve<B: Behaviour>(behaviour: &B, end: f64) -> Option<Vec<(f64, f64)>> {
    let zero = Control::Strain(vec![0.0, 0.0]);
    let path = LoadingPath {
        times: vec![0.0, 1.0],
        steps: vec![CURVE_STEPS],
        controls: [
            Control::Strain(vec![0.0, end]),
            zero.clone(),
            zero.clone(),
            zero.clone(),
            zero.clone(),
            zero,
        ],
    };
    let mut curve = Vec::with_capacity(CURVE_STEPS + 1);
    let run = run_path_observed(
        behaviour,
        &path,
        &SolverSettings::default(),
        &NoProbe,
        (),
        &mut |r| {
            curve.push((-r.strain[0] / MANDEL_WEIGHTS[0], -r.stress[0]));
            ControlFlow::Continue(())
        },
    );
    run.into_result().ok()?;
    Some(curve)
}

/// The Hugoniot end state of the symmetric impact at `impact_velocity`, from the point
/// driver's uniaxial-strain curve of `behaviour`; `None` if the curve cannot be computed, the
/// impact stays elastic, or the curve is too short for u = v/2.
pub fn symmetric_impact<B: Behaviour>(
    behaviour: &B,
    density: f64,
    impact_velocity: f64,
) -> Option<HugoniotState> {
    let elasticity = behaviour.elasticity();
    let m = elasticity.p_wave();
    let u = 0.5 * impact_velocity;
    // twice the bulk-wave estimate of the strain: far enough for any plastic branch
    let c_b = (elasticity.bulk() / density).sqrt();
    let curve = uniaxial_strain_curve(behaviour, -2.0 * u / c_b)?;
    // first yield: the last step on the elastic line
    let elastic = |&(e, s): &(f64, f64)| (s - m * e).abs() <= 1e-9 * (m * e).abs().max(1.0);
    let iy = curve
        .iter()
        .take_while(|p| elastic(p))
        .count()
        .checked_sub(1)?;
    let (ey, sy) = curve[iy];
    let e_max = curve[curve.len() - 1].0;
    if iy + 1 >= curve.len() || velocity_behind(&curve, e_max, density).0 < u {
        return None;
    }
    if velocity_behind(&curve, curve[iy + 1].0, density).0 >= u {
        return None; // the impact stays (nearly) elastic
    }
    let (mut lo, mut hi) = (curve[iy + 1].0, e_max);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if velocity_behind(&curve, mid, density).0 < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let e = 0.5 * (lo + hi);
    let (_, slope) = velocity_behind(&curve, e, density);
    Some(HugoniotState {
        particle_velocity: u,
        strain: -e,
        stress: -on_curve(&curve, e).0,
        plastic_wave_speed: (slope / density).sqrt(),
        yield_point: (-ey, -sy),
    })
}

/// The plateau of a gauge record `(t, σ11, u)` behind the plastic wave: the medians of σ11
/// and u over the samples whose velocity is within 1 % of `particle_velocity` (v/2).
pub fn gauge_plateau(record: &[(f64, f64, f64)], particle_velocity: f64) -> Option<(f64, f64)> {
    let mut on: Vec<(f64, f64)> = record
        .iter()
        .filter(|(_, _, u)| (u - particle_velocity).abs() <= 0.01 * particle_velocity.abs())
        .map(|&(_, s, u)| (s, u))
        .collect();
    if on.is_empty() {
        return None;
    }
    let mid = on.len() / 2;
    on.sort_by(|a, b| a.0.total_cmp(&b.0));
    let stress = on[mid].0;
    on.sort_by(|a, b| a.1.total_cmp(&b.1));
    Some((stress, on[mid].1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use voidlab_kernels::elastic::Elastic;
    use voidlab_kernels::elasticity::IsotropicElasticity;
    use voidlab_kernels::gtn::{Gtn, GtnParameters, NoCoalescence, NoHardening, NoNucleation};

    #[test]
    fn symmetric_impact_works() {
        // A dense von Mises matrix (f0 = 0): elastic precursor at σ_HEL = (1−ν)/(1−2ν) σ_0,
        // then, the plastic slope being K, a plastic wave at the bulk speed c_B = sqrt(K/ρ)
        // with σ_H = σ_HEL + ρ c_B (v/2 − u_HEL) (theory E.2–E.3, exact for this curve).
        let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
        let p = GtnParameters::gurson(el, 207e6, 0.0);
        let b = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
        let rho = 7850.0;
        let h = symmetric_impact(&b, rho, 200.0).unwrap();
        let hel = -(0.7 / 0.4) * 207e6;
        let u_hel = -hel / (rho * el.longitudinal_wave_speed(rho));
        let c_b = (el.bulk() / rho).sqrt();
        assert_relative_eq!(h.yield_point.1, hel, max_relative = 2e-3);
        assert_relative_eq!(h.plastic_wave_speed, c_b, max_relative = 1e-3);
        assert_relative_eq!(
            h.stress,
            hel - rho * c_b * (100.0 - u_hel),
            max_relative = 1e-3
        );
        assert_eq!(h.particle_velocity, 100.0);
    }

    #[test]
    fn concave_majorant_works() {
        // a convex kink (slope 1 then 3) is bridged by one chord; a concave one is kept
        let convex = [(0.0, 0.0), (1.0, 1.0), (2.0, 4.0)];
        assert_eq!(concave_majorant(&convex), vec![0, 2]);
        let concave = [(0.0, 0.0), (1.0, 3.0), (2.0, 4.0)];
        assert_eq!(concave_majorant(&concave), vec![0, 1, 2]);
    }

    #[test]
    fn symmetric_impact_handles_errors() {
        // An elastic bulk never yields: no plastic wave.
        let b = Elastic::new(IsotropicElasticity::new(207e9, 0.3).unwrap());
        assert!(symmetric_impact(&b, 7850.0, 100.0).is_none());
        // An impact below the HEL's particle velocity stays elastic.
        let el = IsotropicElasticity::new(207e9, 0.3).unwrap();
        let p = GtnParameters::gurson(el, 207e6, 0.0);
        let b = Gtn::<NoHardening, NoCoalescence, NoNucleation>::new(p).unwrap();
        assert!(symmetric_impact(&b, 7850.0, 1.0).is_none());
    }

    #[test]
    fn gauge_plateau_works() {
        let rec = [
            (0.0, 0.0, 0.0),
            (1.0, -1.0, 99.5),
            (2.0, -2.0, 100.0),
            (3.0, -3.0, 100.4),
            (4.0, -9.0, 80.0),
        ];
        assert_eq!(gauge_plateau(&rec, 100.0), Some((-2.0, 100.0)));
        assert_eq!(gauge_plateau(&rec[..1], 100.0), None);
    }
}
