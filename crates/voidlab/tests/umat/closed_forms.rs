//! Goal: the C J2 fixture, called through the UMAT interface, follows the closed forms of J2
//! with linear isotropic hardening to 1e-9 in uniaxial stress with a reversal, in simple
//! shear through e12 (also with NTENS = 4), and under a stress ratio; a PNEWDT < 1 cuts the
//! step and the run completes on the same answer. Reference: the closed forms in
//! `common` (radial return is exact on these proportional paths, so the steps do not
//! matter).

use crate::common::*;

#[test]
fn uniaxial_stress_with_reversal_works() {
    let d = scratch("uniaxial");
    let text = format!(
        "kind = \"point\"\n{}[path]\ntimes = [0, 1, 3]\nsteps = [40, 90]\ne11 = [0, 5e-3, -5e-3]\n[output]\nplots = false\n",
        fixture_material("")
    );
    let (r, t) = simulate(&d, "uniaxial", &text);
    let (time, e11, s11) = (
        t.column("time").unwrap(),
        t.column("e11").unwrap(),
        t.column("s11").unwrap(),
    );
    let reference: Vec<f64> = time
        .iter()
        .zip(&e11)
        .map(|(t, e)| uniaxial(*e, 5e-3, *t > 1.0))
        .collect();
    assert_close("s11", &s11, &reference);
    // the path reaches reverse yielding, so the closed form's three branches are all seen
    assert!(s11.last().unwrap() < &-(SIGMA0 + 1e6));
    // lateral stresses stay zero to the Newton tolerance (1e-10 × 1e-3 E = 0.02 Pa), and
    // STATEV(1) is the accumulated p of the closed form
    for c in ["s22", "s33", "s12"] {
        assert!(t.column(c).unwrap().iter().all(|v| v.abs() <= 2e-2), "{c}");
    }
    let p_max = 5e-3 - uniaxial(5e-3, 5e-3, false) / E;
    let p_end = 2.0 * p_max - (-5e-3 - s11.last().unwrap() / E);
    let statev1 = t.column("statev1").unwrap();
    assert!(
        (statev1.last().unwrap() - p_end).abs() < 1e-12,
        "{statev1:?}"
    );
    // the energies come from SSE and SPD, the creep column from SCD (zero for J2)
    assert!(t.column("d_creep").unwrap().iter().all(|v| *v == 0.0));
    let (w, ws, dp) = (
        t.column("w_ext").unwrap(),
        t.column("w_stored").unwrap(),
        t.column("d_plastic").unwrap(),
    );
    let n = w.len() - 1;
    let sse = 0.5 * s11[n] * s11[n] / E;
    assert!((ws[n] - sse).abs() < 1e-9 * sse, "SSE {} vs {sse}", ws[n]);
    assert!(dp[n] > 0.0);
    assert!(r.scalars["relative_energy_residual"] < 1e-2);
}

#[test]
fn simple_shear_works() {
    let d = scratch("shear");
    for ntens in [6, 4] {
        let material = if ntens == 6 {
            fixture_material("")
        } else {
            fixture_material("").replace(
                "state = [0, 0, 0, 0, 0, 0, 0]",
                "state = [0, 0, 0, 0, 0]\nntens = 4",
            )
        };
        let text = format!(
            "kind = \"point\"\n{material}[path]\ntimes = [0, 1]\nsteps = [60]\ne12 = [0, 6e-3]\n[output]\nplots = false\n"
        );
        let (_, t) = simulate(&d, &format!("shear{ntens}"), &text);
        let e12 = t.column("e12").unwrap();
        let reference: Vec<f64> = e12.iter().map(|e| shear(*e)).collect();
        assert_close(
            &format!("s12, NTENS = {ntens}"),
            &t.column("s12").unwrap(),
            &reference,
        );
        assert!(t.column("s12").unwrap().last().unwrap() > &(SIGMA0 / 3f64.sqrt()));
        for c in ["e11", "e22", "e33", "e13", "e23"] {
            assert!(t.column(c).unwrap().iter().all(|v| v.abs() < 1e-12), "{c}");
        }
    }
}

#[test]
fn stress_ratio_works() {
    let d = scratch("ratio");
    let k = 0.5;
    let text = format!(
        "kind = \"point\"\n{}[path]\ntimes = [0, 1]\nsteps = [50]\ne11 = [0, 8e-3]\n[[path.ratio]]\ncomponent = \"s22\"\nof = \"s11\"\nfactor = {k}\n[output]\nplots = false\n",
        fixture_material("")
    );
    let (_, t) = simulate(&d, "ratio", &text);
    let (e11, s11, s22) = (
        t.column("e11").unwrap(),
        t.column("s11").unwrap(),
        t.column("s22").unwrap(),
    );
    let reference: Vec<f64> = e11.iter().map(|e| biaxial(*e, k)).collect();
    assert_close("s11", &s11, &reference);
    let half: Vec<f64> = reference.iter().map(|s| k * s).collect();
    assert_close("s22", &s22, &half);
    assert!(s11.last().unwrap() * (1.0 - k + k * k).sqrt() > SIGMA0 * 1.01);
}

#[test]
fn pnewdt_cuts_the_step_works() {
    // The fixture refuses increments with |DSTRAN_i| > 1.5e-4 (PNEWDT = 0.5); each 2e-4 step
    // is then cut once, and the answer is still the closed form.
    let d = scratch("pnewdt");
    let text = format!(
        "kind = \"point\"\n{}[path]\ntimes = [0, 1]\nsteps = [20]\ne11 = [0, 4e-3]\n[output]\nplots = false\n",
        fixture_material(", 0, 1.5e-4")
    );
    let (r, t) = simulate(&d, "pnewdt", &text);
    assert!(
        matches!(r.status, voidlab::app::RunStatus::Complete),
        "{:?}",
        r.status
    );
    assert!(r.extra_substeps >= 20, "{} cuts", r.extra_substeps);
    let e11 = t.column("e11").unwrap();
    let reference: Vec<f64> = e11.iter().map(|e| uniaxial(*e, 4e-3, false)).collect();
    assert_close("s11", &t.column("s11").unwrap(), &reference);
}

#[test]
fn same_history_as_native_von_mises_works() {
    // The UMAT and voidlab's own GTN kernel with f0 = 0 (von Mises) integrate the same model:
    // their histories agree, including the localization analysis on DDSDDE.
    let d = scratch("native");
    let path = "[path]\ntimes = [0, 1]\nsteps = [30]\ne11 = [0, 4e-3]\ne22 = [0, -1e-3]\n[bifurcation]\ntangent = \"consistent\"\n[output]\nplots = false\n";
    let umat = format!("kind = \"point\"\n{}{path}", fixture_material(""));
    let native = format!(
        "kind = \"point\"\n[material]\nmodel = \"gtn\"\nyoung = {E:e}\npoisson = {NU}\nyield_stress = {SIGMA0:e}\nhardening_modulus = {H:e}\nporosity = 0\n{path}"
    );
    let (_, a) = simulate(&d, "umat", &umat);
    let (_, b) = simulate(&d, "native", &native);
    for c in ["s11", "s22", "s33", "e33", "det_a_ratio"] {
        let (x, y) = (a.column(c).unwrap(), b.column(c).unwrap());
        // stresses against σ0 (the lateral ones are zero to the Newton tolerance 0.02 Pa)
        let floor = if c.starts_with('s') { SIGMA0 } else { 0.0 };
        let scale = y.iter().fold(floor, |m, v| m.max(v.abs()));
        for (i, (u, v)) in x.iter().zip(&y).enumerate() {
            assert!(
                (u - v).abs() <= 1e-8 * scale,
                "{c} row {i}: UMAT {u:e}, native {v:e}"
            );
        }
    }
    let p = a.column("statev1").unwrap();
    let q = b.column("matrix_plastic_strain").unwrap();
    assert!(p.last().unwrap() > &1e-3);
    assert!((p.last().unwrap() - q.last().unwrap()).abs() < 1e-10);
}
