//! Goal: locate the loss of ellipticity of GTN porous plasticity in uniaxial strain (the
//! flyer-plate state) with the global det A search, and confirm or correct the reference
//! figures of theory.md B.5 / C.5 (q = (1.5, 1, 2.25): onset e ≈ 0.003624, σ11 = 5945.3 bar,
//! f = 0.010635, normals on a cone at 25.5° to e1; q = (1, 1, 1): e ≈ 0.003959, 6503.5 bar,
//! f = 0.010646, 25.5°; peaks of σ11 at 5962.8 / 6521.0 bar).
//!
//! The state along ε = e e1⊗e1 is integrated from first yield with the GTN rate equations of
//! theory A.7 (RK4, non-hardening, no nucleation, exact continuum tangent
//! `D_ep = C − (C:Q)⊗(Q:C)/(Q:C:Q + Hp)`, `Hp = −Φ_f (1−f) Φ_m`); the GTN kernel itself is
//! written on another branch. Independent references for the onset: the GTN → Rudnicki–Rice
//! mapping of C.5 (closed form) and the exact simplex maximum of C.2.

use nalgebra::Vector3;
use voidlab_kernels::bifurcation::closed_form::{rank_one_critical_modulus, rank_one_tangent};
use voidlab_kernels::bifurcation::{evaluate_normal, search, Localization};
use voidlab_kernels::elasticity::IsotropicElasticity;
use voidlab_kernels::tensor::{Mandel, Mandel4};

const BAR: f64 = 1e5;

#[derive(Clone, Copy)]
struct Gtn {
    el: IsotropicElasticity,
    sy: f64,
    q: [f64; 3],
}

/// State on the uniaxial-strain path: (σ11, σ22 = σ33, f).
type State = [f64; 3];

struct Flow {
    normal: Mandel, // Q = Φ_q N + Φ_m/3 I
    hp: f64,        // plastic modulus of A.7
    phi_q: f64,
    phi_m: f64,
}

impl Gtn {
    fn yield_function(&self, s: &State) -> f64 {
        let [q1, q2, q3] = self.q;
        let (sm, q) = ((s[0] + 2.0 * s[1]) / 3.0, (s[0] - s[1]).abs());
        let x = 1.5 * q2 * sm / self.sy;
        (q / self.sy).powi(2) + 2.0 * q1 * s[2] * x.cosh() - 1.0 - q3 * s[2] * s[2]
    }

    fn flow(&self, s: &State) -> Flow {
        let [q1, q2, q3] = self.q;
        let f = s[2];
        let (sm, q) = ((s[0] + 2.0 * s[1]) / 3.0, s[0] - s[1]);
        let x = 1.5 * q2 * sm / self.sy;
        let phi_q = 2.0 * q / (self.sy * self.sy);
        let phi_m = 3.0 * q1 * q2 * f * x.sinh() / self.sy;
        let phi_f = 2.0 * q1 * x.cosh() - 2.0 * q3 * f;
        // N = (3/2) s/q = (1, −1/2, −1/2) for σ11 > σ22 = σ33.
        let n = Mandel::new(1.0, -0.5, -0.5, 0.0, 0.0, 0.0);
        let i = Mandel::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
        Flow {
            normal: phi_q * n + phi_m / 3.0 * i,
            hp: -phi_f * (1.0 - f) * phi_m,
            phi_q,
            phi_m,
        }
    }

    fn tangent(&self, s: &State) -> (Mandel4, Flow) {
        let flow = self.flow(s);
        let d = rank_one_tangent(&self.el, &flow.normal, &flow.normal, flow.hp).unwrap();
        (d, flow)
    }

    /// d(σ11, σ22, f)/de along ε̇ = e1⊗e1 (theory A.7).
    fn rate(&self, s: &State) -> State {
        let (d, flow) = self.tangent(s);
        let c = self.el.stiffness();
        let cq = c * flow.normal;
        let rate_lambda = cq[0] / (flow.normal.dot(&cq) + flow.hp);
        [
            d[(0, 0)],
            d[(1, 0)],
            (1.0 - s[2]) * rate_lambda * flow.phi_m,
        ]
    }

    fn rk4(&self, s: &State, h: f64) -> State {
        let add =
            |a: &State, b: &State, k: f64| [a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]];
        let k1 = self.rate(s);
        let k2 = self.rate(&add(s, &k1, 0.5 * h));
        let k3 = self.rate(&add(s, &k2, 0.5 * h));
        let k4 = self.rate(&add(s, &k3, h));
        std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// First yield in uniaxial strain (bisection on the elastic path).
    fn first_yield(&self, f0: f64) -> (f64, State) {
        let (m, lame) = (self.el.p_wave(), self.el.lame());
        let elastic = |e: f64| [m * e, lame * e, f0];
        let (mut lo, mut hi) = (0.0, 0.02);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.yield_function(&elastic(mid)) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        (hi, elastic(hi))
    }

    /// C.5: GTN localizes when Hp/(3Φ_q²) ≤ −G(1+ν)/2 (N + 2μ/3)², μ = Φ_m/(√3 Φ_q),
    /// N = −1/√3 (|α| ≤ 1). Returns (criterion, α); the criterion is negative past onset.
    fn rudnicki_rice_criterion(&self, s: &State) -> (f64, f64) {
        let flow = self.flow(s);
        let (g, nu) = (self.el.shear(), self.el.poisson());
        let mu = flow.phi_m / (3.0_f64.sqrt() * flow.phi_q);
        let n = -1.0 / 3.0_f64.sqrt();
        let alpha =
            ((4.0 / 3.0) * (1.0 + nu) * mu - n * (1.0 - 2.0 * nu)) / (4.0 - 3.0 * n * n).sqrt();
        let h = flow.hp / (3.0 * flow.phi_q * flow.phi_q);
        (
            h + 0.5 * g * (1.0 + nu) * (n + 2.0 * mu / 3.0).powi(2),
            alpha,
        )
    }

    /// C.2: exact minimum ratio (Hp − H_crit)/(Hp + Q:C:Q).
    fn simplex_ratio(&self, s: &State) -> f64 {
        let flow = self.flow(s);
        let crit = rank_one_critical_modulus(&self.el, &flow.normal, &flow.normal).unwrap();
        let qcq = flow.normal.dot(&(self.el.stiffness() * flow.normal));
        (flow.hp - crit.modulus) / (flow.hp + qcq)
    }
}

struct Onset {
    strain: f64,
    state: State,
}

/// Integrates from first yield with step `h` and finds the first sign change of `indicator`
/// by bisection of one RK4 sub-step inside the step.
fn locate(model: &Gtn, h: f64, indicator: &dyn Fn(&State) -> f64) -> Onset {
    let (mut e, mut s) = model.first_yield(0.01);
    assert!(indicator(&s) > 0.0);
    loop {
        let next = model.rk4(&s, h);
        if indicator(&next) <= 0.0 {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if indicator(&model.rk4(&s, mid)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Onset {
                strain: e + hi,
                state: model.rk4(&s, hi),
            };
        }
        (e, s) = (e + h, next);
        assert!(e < 0.01, "no onset");
    }
}

fn steel(q: [f64; 3]) -> Gtn {
    Gtn {
        el: crate::common::steel_elasticity(),
        sy: crate::common::YIELD_STRESS,
        q,
    }
}

/// The figures theory B.5 gives for one q: onset strain, σ11 (bar), f and cone angle (deg),
/// peak σ11 (bar) and peak strain.
struct B5Figures {
    q: [f64; 3],
    onset_strain: f64,
    onset_stress: f64,
    onset_porosity: f64,
    cone_angle: f64,
    peak_stress: f64,
    peak_strain: f64,
}

#[test]
fn gtn_uniaxial_strain_onset_matches_rudnicki_rice_mapping() {
    let references = [
        B5Figures {
            q: [1.5, 1.0, 2.25],
            onset_strain: 0.003624,
            onset_stress: 5945.3,
            onset_porosity: 0.010635,
            cone_angle: 25.5,
            peak_stress: 5962.8,
            peak_strain: 0.0039,
        },
        B5Figures {
            q: [1.0, 1.0, 1.0],
            onset_strain: 0.003959,
            onset_stress: 6503.5,
            onset_porosity: 0.010646,
            cone_angle: 25.5,
            peak_stress: 6521.0,
            peak_strain: 0.0042,
        },
    ];
    for r in references {
        let model = steel(r.q);
        let (e_yield, s_yield) = model.first_yield(0.01);
        let onset = onset_by_three_methods(&model);
        let (loc, alpha) = onset_plane_and_mode(&model, &onset);
        let theta = loc.normal_angle_deg(&Vector3::x());
        // Peak of σ11: D_1111 = 0, i.e. det A(e1) = 0 (theory B.5).
        let peak = locate(&model, 1e-6, &|s: &State| {
            evaluate_normal(&model.tangent(s).0, &model.el, &Vector3::x()).det_ratio
        });
        let after = model.rk4(&peak.state, 1e-5);
        let before = model.rk4(&peak.state, -1e-5);
        assert!(after[0] < peak.state[0] && before[0] < peak.state[0]);

        println!(
            "q = {:?}: first yield e = {e_yield:.6} σ11 = {:.2} bar; onset e = {:.9} σ11 = {:.3} bar f = {:.9} θ = {theta:.3}° α = {alpha:.4} m·n = {:.4} mode {:?}; peak e = {:.7} σ11 = {:.3} bar f = {:.7}",
            r.q,
            s_yield[0] / BAR,
            onset.strain,
            onset.state[0] / BAR,
            onset.state[2],
            loc.opening_fraction(),
            loc.mode.as_slice(),
            peak.strain,
            peak.state[0] / BAR,
            peak.state[2],
        );
        check_b5_figures(&r, &onset, theta, &peak);
        print_vertex_and_peak(&model, &peak);
    }
}

/// The onset by the global det A search, converged in the step and equal to the independent
/// closed forms (C.5 mapping, C.2 simplex maximum), on the yield surface and with the exact
/// porosity of theory B.2.
fn onset_by_three_methods(model: &Gtn) -> Onset {
    let search_ratio = |s: &State| search(&model.tangent(s).0, &model.el).det_ratio;
    let onset = locate(model, 1e-6, &search_ratio);
    // Converged in the step: a half step changes the onset by < 1e-12.
    let fine = locate(model, 5e-7, &search_ratio);
    assert!(
        (onset.strain - fine.strain).abs() < 1e-12,
        "step: {} vs {}",
        onset.strain,
        fine.strain
    );
    // Independent closed forms (C.5 mapping, C.2 simplex maximum) give the same onset.
    let rr = locate(model, 1e-6, &|s: &State| model.rudnicki_rice_criterion(s).0);
    let simplex = locate(model, 1e-6, &|s: &State| model.simplex_ratio(s));
    assert!(
        (onset.strain - rr.strain).abs() < 1e-11,
        "{} vs C.5 {}",
        onset.strain,
        rr.strain
    );
    assert!(
        (onset.strain - simplex.strain).abs() < 1e-11,
        "{} vs C.2 {}",
        onset.strain,
        simplex.strain
    );
    // The integrated state stays on the yield surface.
    assert!(model.yield_function(&onset.state).abs() < 1e-9);
    // Porosity growth df = (1−f) dε_v^p integrates exactly to 1 − f = (1 − f0) exp(−ε_v^p)
    // with ε_v^p = e − tr σ/(3K) (theory B.2), whatever the path.
    let plastic_volume =
        onset.strain - (onset.state[0] + 2.0 * onset.state[1]) / (3.0 * model.el.bulk());
    let f_exact = 1.0 - 0.99 * (-plastic_volume).exp();
    assert!(
        (onset.state[2] - f_exact).abs() < 1e-11,
        "f {} vs exact {f_exact}",
        onset.state[2]
    );
    onset
}

/// The critical plane at the onset: its cone angle equals the C.5 mapping's and the C.2
/// maximum's, and its mode is the C.2 jump direction. Returns the search and C.5's α.
fn onset_plane_and_mode(model: &Gtn, onset: &Onset) -> (Localization, f64) {
    let loc: Localization = search(&model.tangent(&onset.state).0, &model.el);
    let theta = loc.normal_angle_deg(&Vector3::x());
    let (_, alpha) = model.rudnicki_rice_criterion(&onset.state);
    let theta_rr = 0.5 * alpha.acos().to_degrees();
    assert!(
        (theta - theta_rr).abs() < 0.01,
        "θ {theta} vs C.5 {theta_rr}"
    );
    // Axisymmetric state: compare the cone angle only; the mode is the C.2 jump direction.
    let flow = model.flow(&onset.state);
    let crit = rank_one_critical_modulus(&model.el, &flow.normal, &flow.normal).unwrap();
    assert!((crit.normal.x.abs().acos().to_degrees() - theta).abs() < 0.01);
    let a = voidlab_kernels::tensor::traction(&(model.el.stiffness() * flow.normal), &loc.normal);
    let m = (a - a.dot(&loc.normal) * loc.normal / (2.0 * (1.0 - 0.3))).normalize();
    assert!(m.dot(&loc.mode).abs() > 1.0 - 1e-6);
    (loc, alpha)
}

/// The reference figures of B.5 to the digits given there.
fn check_b5_figures(r: &B5Figures, onset: &Onset, theta: f64, peak: &Onset) {
    assert!(
        (onset.strain - r.onset_strain).abs() < 1e-6,
        "onset strain {} vs {}",
        onset.strain,
        r.onset_strain
    );
    assert!(
        (onset.state[0] / BAR - r.onset_stress).abs() < 0.1,
        "σ11 {} vs {}",
        onset.state[0] / BAR,
        r.onset_stress
    );
    assert!(
        (onset.state[2] - r.onset_porosity).abs() < 1e-6,
        "f {} vs {}",
        onset.state[2],
        r.onset_porosity
    );
    assert!(
        (theta - r.cone_angle).abs() < 0.05,
        "θ {theta} vs {}",
        r.cone_angle
    );
    // The peak figures of B.5 are given as "≈ 0.0039", "≈ 0.0109" and to 5 digits in σ11.
    assert!(
        (peak.strain - r.peak_strain).abs() < 5e-5,
        "peak strain {}",
        peak.strain
    );
    if r.q[0] == 1.5 {
        assert!(
            (peak.state[2] - 0.0109).abs() < 5e-5,
            "peak f {}",
            peak.state[2]
        );
    }
    assert!(
        (peak.state[0] / BAR - r.peak_stress).abs() < 5e-5 * r.peak_stress,
        "peak {} vs {}",
        peak.state[0] / BAR,
        r.peak_stress
    );
}

/// Prints where the C.5 orientation parameter reaches the vertex α = 1, and the analysis at
/// the peak.
fn print_vertex_and_peak(model: &Gtn, peak: &Onset) {
    let (_, alpha_peak) = model.rudnicki_rice_criterion(&peak.state);
    let at_peak = search(&model.tangent(&peak.state).0, &model.el);
    let vertex = locate(model, 1e-6, &|s: &State| {
        1.0 - model.rudnicki_rice_criterion(s).1
    });
    let at_vertex = search(&model.tangent(&vertex.state).0, &model.el);
    println!(
        "  α = 1 at e = {:.6} (σ11 = {:.2} bar, f = {:.6}): search θ = {:.3}°, m·n = {:.6}",
        vertex.strain,
        vertex.state[0] / BAR,
        vertex.state[2],
        at_vertex.normal_angle_deg(&Vector3::x()),
        at_vertex.opening_fraction()
    );
    println!(
        "  at peak: α = {alpha_peak:.4}, min ratio {:.3e} at θ = {:.3}°, ratio(e1) = {:.1e}, m·n = {:.4}",
        at_peak.det_ratio,
        at_peak.normal_angle_deg(&Vector3::x()),
        evaluate_normal(&model.tangent(&peak.state).0, &model.el, &Vector3::x()).det_ratio,
        at_peak.opening_fraction()
    );
}
