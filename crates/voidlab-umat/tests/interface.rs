//! The UMAT and VUMAT entry points against the kernel's own update: stress and porosity
//! histories, the Jacobian against central differences of `umat_` itself, plane strain
//! against 3D, a block of VUMAT points against the UMAT, bad input, failed points.

mod support;

use support::*;
use voidlab_umat::{umat_, UMAT};

/// Runs `umat_` along tensor-strain increments and compares every step with the kernel.
fn compare_with_kernel(props: &[f64; 13], steps: &[[f64; 6]]) -> Vec<KernelPoint> {
    let reference = kernel_path(props, steps);
    let mut p = UmatPoint::new(6, 9);
    for (k, (de, r)) in steps.iter().zip(&reference).enumerate() {
        p.call(props, &umat_increment(de));
        assert_eq!(p.pnewdt, 1.0, "step {k}");
        let s = from_umat_order(&p.stress);
        let scale = props[2]; // σ0: the relative error of a stress that passes through 0
        let e = relative_error(&s, &r.stress, scale);
        assert!(
            e <= 1e-10,
            "step {k}: stress error {e:e}\n{s:?}\n{:?}",
            r.stress
        );
        let ef = (p.statev[0] - r.porosity).abs() / r.porosity.max(1e-12);
        assert!(
            ef <= 1e-10,
            "step {k}: porosity {} vs {}",
            p.statev[0],
            r.porosity
        );
        let em = (p.statev[1] - r.matrix_plastic_strain).abs();
        assert!(
            em <= 1e-10 * r.matrix_plastic_strain.max(1e-6),
            "step {k}: ε_M"
        );
        assert_eq!(p.statev[8], if r.failed { 2.0 } else { 1.0 }, "step {k}");
    }
    reference
}

#[test]
fn umat_matches_kernel_uniaxial_strain() {
    let r = compare_with_kernel(&STEEL, &straight([0.05, 0.0, 0.0, 0.0, 0.0, 0.0], 50));
    assert!(r.last().unwrap().porosity > 0.02, "the voids grow");
}

#[test]
fn umat_matches_kernel_hydrostatic() {
    let r = compare_with_kernel(&STEEL, &straight([0.01, 0.01, 0.01, 0.0, 0.0, 0.0], 40));
    assert!(r.last().unwrap().porosity > 0.03);
}

#[test]
fn umat_matches_kernel_pure_shear() {
    let mut props = STEEL;
    props[3] = 2e9;
    let r = compare_with_kernel(&props, &straight([0.0, 0.0, 0.0, 0.01, 0.02, 0.03], 50));
    assert!(r.last().unwrap().matrix_plastic_strain > 0.03);
}

#[test]
fn umat_matches_kernel_with_coalescence() {
    let mut props = STEEL;
    props[8..10].copy_from_slice(&[0.03, 0.1]);
    let r = compare_with_kernel(&props, &straight([0.4, 0.02, 0.02, 0.0, 0.0, 0.01], 200));
    let f_max = r.iter().map(|p| p.porosity).fold(0.0, f64::max);
    assert!(f_max > 0.03, "coalescence is reached: f = {f_max}");
}

#[test]
fn umat_matches_kernel_with_nucleation() {
    let mut props = STEEL;
    props[3] = 1e9;
    props[10..].copy_from_slice(&[0.04, 0.1, 0.05]);
    let r = compare_with_kernel(&props, &straight([0.3, -0.05, -0.05, 0.0, 0.02, 0.0], 150));
    assert!(r.last().unwrap().porosity > 0.04, "voids are nucleated");
}

/// DDSDDE_kl = ∂σ_k/∂Δε_l (engineering shear columns) against central differences of
/// `umat_` itself, from elastic, plastic, coalescing and nucleating states, 3D and plane.
#[test]
fn ddsdde_matches_central_differences() {
    let cases: [([f64; 13], [f64; 6], [f64; 6]); 4] = [
        (
            STEEL,
            [1e-4, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1e-4, -2e-5, 3e-5, 1e-5, 2e-5, -3e-5],
        ),
        (
            STEEL,
            [0.02, 0.005, 0.003, 0.002, -0.001, 0.004],
            [1e-3, 2e-4, -3e-4, 4e-4, -2e-4, 5e-4],
        ),
        (
            all_effects(),
            [0.06, 0.0, 0.0, 0.0, 0.0, 0.01],
            [2e-3, 1e-4, 1e-4, 2e-4, 1e-4, 3e-4],
        ),
        (
            all_effects(),
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.08],
            [2e-4, -1e-4, 0.0, 3e-4, 1e-4, 6e-4],
        ),
    ];
    for (case, (props, pre, de)) in cases.into_iter().enumerate() {
        for ntens in [6, 4] {
            let (pre, de) = if ntens == 4 {
                (
                    [pre[0], pre[1], pre[2], 0.0, 0.0, pre[5]],
                    [de[0], de[1], de[2], 0.0, 0.0, de[5]],
                )
            } else {
                (pre, de)
            };
            let mut start = UmatPoint::new(ntens, 9);
            for step in straight(pre, 20) {
                start.call(&props, &umat_increment(&step)[..ntens]);
            }
            assert_eq!(start.pnewdt, 1.0);
            assert_eq!(start.statev[8], 1.0, "case {case}: the point is active");
            let dstran = umat_increment(&de);
            let mut at = start.clone();
            at.call(&props, &dstran[..ntens]);
            let jac = at.ddsdde.clone();
            let scale = jac.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let h = 1e-8;
            for l in 0..ntens {
                let mut column = Vec::new();
                for sign in [1.0, -1.0] {
                    let mut d = dstran[..ntens].to_vec();
                    d[l] += sign * h;
                    let mut q = start.clone();
                    q.call(&props, &d);
                    column.push(q.stress);
                }
                for k in 0..ntens {
                    let fd = (column[0][k] - column[1][k]) / (2.0 * h);
                    let e = (jac[k + l * ntens] - fd).abs() / scale;
                    assert!(
                        e <= 1e-6,
                        "case {case}, NTENS {ntens}, DDSDDE({}, {}) = {:e}, differences {fd:e}, error {e:e}",
                        k + 1,
                        l + 1,
                        jac[k + l * ntens]
                    );
                }
            }
        }
    }
}

/// The elastic Jacobian in Abaqus form: shear entries are G (not 2G), and the shear columns
/// act on engineering strains.
#[test]
fn ddsdde_uses_engineering_shear() {
    let mut p = UmatPoint::new(6, 9);
    let g = STEEL[0] / (2.0 * (1.0 + STEEL[1]));
    p.call(&STEEL, &[0.0, 0.0, 0.0, 1e-4, 0.0, 0.0]);
    assert!((p.ddsdde[3 + 3 * 6] / g - 1.0).abs() < 1e-12);
    // σ12 = G γ12 = 2 G ε12
    assert!((p.stress[3] / (g * 1e-4) - 1.0).abs() < 1e-12);
    // STATEV 3–8 hold engineering plastic shear: γ_p = 2 ε_p
    let mut q = UmatPoint::new(6, 9);
    for step in straight([0.0, 0.0, 0.0, 0.0, 0.0, 0.02], 20) {
        q.call(&STEEL, &umat_increment(&step));
    }
    let s12 = q.stress[3];
    let gamma_p = q.stran[3] - s12 / g;
    assert!(
        (q.statev[5] - gamma_p).abs() < 1e-12,
        "{} vs {gamma_p}",
        q.statev[5]
    );
}

/// NTENS = 4 (NDI 3, NSHR 1) on a plane-strain path gives the 3D answer.
#[test]
fn plane_strain_matches_3d() {
    let props = all_effects();
    let mut plane = UmatPoint::new(4, 9);
    let mut full = UmatPoint::new(6, 9);
    for step in straight([0.2, -0.03, 0.0, 0.0, 0.0, 0.05], 100) {
        let d = umat_increment(&step);
        full.call(&props, &d);
        plane.call(&props, &d[..4]);
        assert!(relative_error(&plane.stress, &full.stress[..4], props[2]) <= 1e-12);
        assert_eq!(full.stress[4], 0.0);
        assert_eq!(full.stress[5], 0.0);
        assert!(relative_error(&plane.statev, &full.statev, 1e-6) <= 1e-12);
        for k in 0..4 {
            for l in 0..4 {
                let e = (plane.ddsdde[k + 4 * l] - full.ddsdde[k + 6 * l]).abs() / props[0];
                assert!(e <= 1e-12, "DDSDDE({k}, {l})");
            }
        }
    }
    assert!(plane.statev[0] > 0.02);
}

/// `UMAT` is the same routine as `umat_`, and energies are booked: SSE = ½ σ:C⁻¹:σ,
/// SPD = Σ σ:Δε_p, SCD = 0, and W_ext = SSE + SPD to second order in the step.
#[test]
fn umat_upper_case_and_energies() {
    let mut a = UmatPoint::new(6, 9);
    let mut b = UmatPoint::new(6, 9);
    let mut w_ext = 0.0;
    for step in straight([0.03, 0.01, 0.0, 0.0, 0.0, 0.005], 300) {
        let d = umat_increment(&step);
        let before = a.stress.clone();
        a.call(&STEEL, &d);
        b.call_with(UMAT, &STEEL, &d, 3, 3);
        w_ext += (0..6)
            .map(|k| 0.5 * (before[k] + a.stress[k]) * d[k])
            .sum::<f64>();
    }
    assert_eq!(a.stress, b.stress);
    assert_eq!(a.statev, b.statev);
    assert_eq!(a.scd, 0.0);
    assert!(a.spd > 0.0);
    let e = (w_ext - a.sse - a.spd).abs() / w_ext;
    assert!(e < 1e-3, "energy balance {e:e}");
}

/// Bad PROPS, too few state variables, an unsupported layout or a bad status: the host is
/// not crashed, PNEWDT < 1, nothing else is written, and the message was printed.
#[test]
fn bad_input_is_refused() {
    let mut neg_sigma = STEEL;
    neg_sigma[2] = -1.0;
    let mut big_f0 = STEEL;
    big_f0[7] = 0.9;
    let cases: Vec<(Vec<f64>, usize, usize, i32, &str)> = vec![
        (neg_sigma.to_vec(), 6, 9, 3, "PROPS(3) sigma0"),
        (big_f0.to_vec(), 6, 9, 3, "PROPS(8) f0"),
        (STEEL[..12].to_vec(), 6, 9, 3, "NPROPS = 12"),
        (STEEL.to_vec(), 6, 5, 3, "NSTATV = 5"),
        (STEEL.to_vec(), 3, 9, 2, "NDI = 2"),
    ];
    for (props, ntens, nstatv, ndi, text) in cases {
        let mut p = UmatPoint::new(ntens, nstatv);
        p.stress.iter_mut().for_each(|s| *s = 1e6);
        p.statev.iter_mut().for_each(|s| *s = 0.0);
        p.ddsdde.iter_mut().for_each(|s| *s = -7.0);
        let before = p.clone();
        let dstran = vec![1e-3; ntens];
        let nshr = ntens as i32 - ndi;
        p.call_with(umat_, &props, &dstran, ndi, nshr);
        assert!(p.pnewdt < 1.0, "{text}: PNEWDT {}", p.pnewdt);
        assert_eq!(p.pnewdt, 0.25);
        assert_eq!(p.stress, before.stress, "{text}");
        assert_eq!(p.statev, before.statev, "{text}");
        assert_eq!(p.ddsdde, before.ddsdde, "{text}");
        assert_eq!((p.sse, p.spd), (before.sse, before.spd));
    }
    // a status that is not 0, 1, 2
    let mut p = UmatPoint::new(6, 9);
    p.statev[8] = 5.0;
    p.call(&STEEL, &[1e-3; 6]);
    assert_eq!((p.pnewdt, p.stress[0]), (0.25, 0.0));
    // a NaN increment
    let mut p = UmatPoint::new(6, 9);
    p.call(&STEEL, &[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!((p.pnewdt, p.statev[8]), (0.25, 0.0));
    // the messages were printed, once each
    let once = "PROPS(3) sigma0 (initial matrix flow stress (Pa)) = -1 is outside the allowed \
                range (0, inf); the increment is refused (PNEWDT = 0.25, nothing else is written)";
    assert!(!voidlab_umat::input::report_once(once));
}

/// A status-0 point is initialised (f = f0), and further calls keep the rest of STATEV.
#[test]
fn first_call_initialises() {
    let mut p = UmatPoint::new(6, 12);
    p.statev[9..].copy_from_slice(&[7.0, 8.0, 9.0]);
    p.call(&STEEL, &[1e-5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(p.statev[..2], [STEEL[7], 0.0]);
    assert_eq!(p.statev[8], 1.0);
    assert_eq!(p.statev[9..], [7.0, 8.0, 9.0]);
}

/// A point driven to failure gets status 2, carries no tension and no shear from then on,
/// keeps status 2, and the kernel's failed update is what the UMAT returns.
#[test]
fn failed_point_keeps_status_2() {
    let mut props = STEEL;
    props[8..10].copy_from_slice(&[0.03, 0.08]);
    let steps = straight([0.05, 0.05, 0.05, 0.0, 0.0, 0.0], 200);
    let r = compare_with_kernel(&props, &steps);
    let failed_at = r.iter().position(|p| p.failed).expect("the point fails");
    assert!(r[failed_at - 1].porosity < 0.08 && r[failed_at].porosity >= 0.07);
    let mut p = UmatPoint::new(6, 9);
    for step in &steps[..=failed_at] {
        p.call(&props, &umat_increment(step));
    }
    assert_eq!(p.statev[8], 2.0);
    assert!(p.stress.iter().all(|s| *s == 0.0));
    for d in [
        [1e-3, 0.0, 0.0, 2e-3, 0.0, 0.0],
        [-1e-4, 0.0, 0.0, 0.0, 0.0, 1e-3],
    ] {
        p.call(&props, &d);
        assert_eq!(p.pnewdt, 1.0);
        assert_eq!(p.statev[8], 2.0);
        assert!(p.stress.iter().all(|s| *s == 0.0), "{:?}", p.stress);
        assert!(p.ddsdde.iter().all(|s| *s == 0.0));
    }
}

/// A block of VUMAT points, each on its own path, matches the UMAT point by point; the
/// energies per unit mass are the stress work and the dissipation over the density.
#[test]
fn vumat_block_matches_umat() {
    let props = all_effects();
    let paths: [[f64; 6]; 3] = [
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.05, 0.05, 0.05, 0.0, 0.0, 0.0],
        [0.1, -0.02, -0.02, 0.01, 0.02, 0.03],
    ];
    let (nblock, nc, nstatev, nsteps) = (paths.len(), 6, 9, 100);
    let density = vec![7800.0, 7000.0, 8000.0];
    let mut stress_old = vec![0.0; nblock * nc];
    let mut state_old = vec![0.0; nblock * nstatev];
    let mut e_int = vec![0.0; nblock];
    let mut e_inel = vec![0.0; nblock];
    let mut umats: Vec<UmatPoint> = (0..nblock).map(|_| UmatPoint::new(6, nstatev)).collect();
    let mut w = vec![0.0; nblock];
    for step in 0..=nsteps {
        // VUMAT order 11, 22, 33, 12, 23, 31 with tensor shears; step 0 is the packaging call
        let mut strain_inc = vec![0.0; nblock * nc];
        for (i, path) in paths.iter().enumerate() {
            let d = path.map(|e| e / nsteps as f64);
            for (k, v) in [d[0], d[1], d[2], d[5], d[3], d[4]].iter().enumerate() {
                strain_inc[i + k * nblock] = *v;
            }
        }
        let (time, dt) = (step as f64, if step == 0 { 0.0 } else { 1.0 });
        let out = call_vumat(
            &props,
            &density,
            &strain_inc,
            &stress_old,
            &state_old,
            &e_int,
            &e_inel,
            time,
            dt,
        );
        if step == 0 {
            // elastic packaging call, state copied
            assert_eq!(out.1, state_old);
            let g = props[0] / (2.0 * (1.0 + props[1]));
            let s12 = out.0[2 + 3 * nblock];
            assert!((s12 / (2.0 * g * strain_inc[2 + 3 * nblock]) - 1.0).abs() < 1e-12);
            continue;
        }
        for (i, path) in paths.iter().enumerate() {
            let de = path.map(|e| e / nsteps as f64);
            let u = &mut umats[i];
            let before = u.stress.clone();
            u.call(&props, &umat_increment(&de));
            let d = umat_increment(&de);
            w[i] += (0..6)
                .map(|k| 0.5 * (before[k] + u.stress[k]) * d[k])
                .sum::<f64>();
            let vs: Vec<f64> = (0..nc).map(|k| out.0[i + k * nblock]).collect();
            // UMAT [11, 22, 33, 12, 13, 23] against VUMAT [11, 22, 33, 12, 23, 31]
            let us = [
                u.stress[0],
                u.stress[1],
                u.stress[2],
                u.stress[3],
                u.stress[5],
                u.stress[4],
            ];
            assert!(
                relative_error(&vs, &us, props[2]) <= 1e-12,
                "point {i} step {step}"
            );
            let vstate: Vec<f64> = (0..nstatev).map(|k| out.1[i + k * nblock]).collect();
            assert!(
                relative_error(&vstate, &u.statev, 1e-6) <= 1e-12,
                "point {i}"
            );
            assert!((out.2[i] * density[i] - w[i]).abs() <= 1e-10 * w[i]);
            assert!((out.3[i] * density[i] - u.spd).abs() <= 1e-10 * u.spd.max(1.0));
        }
        (stress_old, state_old, e_int, e_inel) = out;
    }
    assert!(state_old[0] > 0.02 && e_inel.iter().all(|e| *e > 0.0));
}

/// A block with bad PROPS keeps its old values.
#[test]
fn vumat_bad_input_keeps_old_values() {
    let mut props = STEEL;
    props[4] = -1.0;
    let stress = vec![1e6; 12];
    let state = vec![0.0; 18];
    let e = vec![3.0; 2];
    let out = call_vumat(
        &props,
        &[7800.0; 2],
        &[1e-3; 12],
        &stress,
        &state,
        &e,
        &e,
        1.0,
        1.0,
    );
    assert_eq!((out.0, out.1, out.2, out.3), (stress, state, e.clone(), e));
}

type Block = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// One `vumat_` call on a 3D block; returns (stressNew, stateNew, enerInternNew, enerInelasNew).
#[allow(clippy::too_many_arguments)]
fn call_vumat(
    props: &[f64],
    density: &[f64],
    strain_inc: &[f64],
    stress_old: &[f64],
    state_old: &[f64],
    ener_intern_old: &[f64],
    ener_inelas_old: &[f64],
    total_time: f64,
    dt: f64,
) -> Block {
    let nblock = density.len() as i32;
    let (ndir, nshr, nfieldv, lanneal) = (3, 3, 0, 0);
    let nstatev = (state_old.len() / density.len()) as i32;
    let nprops = props.len() as i32;
    let n = density.len();
    let cmname = [b' '; 80];
    let zeros = vec![0.0; 9 * n];
    let mut out: Block = (
        vec![f64::NAN; stress_old.len()],
        vec![f64::NAN; state_old.len()],
        vec![f64::NAN; n],
        vec![f64::NAN; n],
    );
    voidlab_umat::vumat_(
        &nblock,
        &ndir,
        &nshr,
        &nstatev,
        &nfieldv,
        &nprops,
        &lanneal,
        &total_time,
        &total_time,
        &dt,
        cmname.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        props.as_ptr(),
        density.as_ptr(),
        strain_inc.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        stress_old.as_ptr(),
        state_old.as_ptr(),
        ener_intern_old.as_ptr(),
        ener_inelas_old.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        zeros.as_ptr(),
        out.0.as_mut_ptr(),
        out.1.as_mut_ptr(),
        out.2.as_mut_ptr(),
        out.3.as_mut_ptr(),
        80,
    );
    out
}

/// When the kernel's update returns an error (here: a stress the host diverged to), the
/// UMAT asks for a smaller increment (PNEWDT = 0.5) and writes nothing else.
#[test]
fn kernel_error_halves_the_increment() {
    let mut p = UmatPoint::new(6, 9);
    p.call(&STEEL, &[1e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
    p.stress[1] = f64::NAN;
    p.ddsdde.iter_mut().for_each(|d| *d = 3.0);
    let before = p.clone();
    p.call(&STEEL, &[1e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(p.pnewdt, 0.5);
    assert_eq!(p.statev, before.statev);
    assert_eq!(p.ddsdde, before.ddsdde);
    assert_eq!(
        (p.stress[0], p.sse, p.spd),
        (before.stress[0], before.sse, before.spd)
    );
}

/// The Fortran convention's hidden CMNAME length is accepted and never read: any value gives
/// the same result.
#[test]
fn cmname_length_is_not_read() {
    let d = umat_increment(&[0.01, 0.0, 0.0, 0.0, 0.0, 0.002]);
    let results: Vec<Vec<f64>> = [80usize, 0, 1 << 40]
        .iter()
        .map(|&len| {
            let mut p = UmatPoint::new(6, 9);
            p.cmname_len = len;
            p.call(&STEEL, &d);
            assert_eq!(p.pnewdt, 1.0);
            p.stress
        })
        .collect();
    assert!(results[0][0] > 0.0);
    assert_eq!(results[0], results[1]);
    assert_eq!(results[0], results[2]);
}
