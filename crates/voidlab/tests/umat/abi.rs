//! Goal: a Fortran UMAT built with gfortran runs through voidlab: the 37 arguments by
//! reference and CMNAME as an 80-character blank-padded buffer whose length is passed as a
//! hidden trailing argument. The fixture (`j2_umat.f90`, the J2 model of the C fixture)
//! checks the name and, in `umat_len`, the hidden length itself; a wrong one gives a NaN
//! stress, which voidlab reports. Reference: the closed form of uniaxial J2 (`common`).
//!
//! gfortran comes from `scripts/install-test-deps`; `VOIDLAB_SKIP_FORTRAN=1` skips the test
//! on a machine without it.

use std::process::Command;

use crate::common::*;

/// Builds the Fortran fixture into `dir/libj2_fortran.so`; `None` when skipped.
fn build_fortran(dir: &std::path::Path) -> Option<std::path::PathBuf> {
    let found = Command::new("gfortran")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        if std::env::var("VOIDLAB_SKIP_FORTRAN").as_deref() == Ok("1") {
            eprintln!("gfortran not found; skipped (VOIDLAB_SKIP_FORTRAN=1)");
            return None;
        }
        panic!("gfortran not found: run scripts/install-test-deps (or set VOIDLAB_SKIP_FORTRAN=1 to skip)");
    }
    let so = dir.join("libj2_fortran.so");
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/umat/j2_umat.f90");
    let o = Command::new("gfortran")
        .args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&so)
        .arg(src)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "gfortran failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(so)
}

fn case(symbol: &str, name: &str) -> String {
    format!(
        "kind = \"point\"\n[material]\nmodel = \"umat\"\nlibrary = \"libj2_fortran.so\"\nsymbol = \"{symbol}\"\nmaterial_name = \"{name}\"\nproperties = [{E:e}, {NU}, {SIGMA0:e}, {H:e}]\nstate = [0, 0, 0, 0, 0, 0, 0]\n[path]\ntimes = [0, 1]\nsteps = [20]\ne11 = [0, 4e-3]\n[solver]\ncheck_tangent = true\n[output]\nplots = false\n[[check]]\nname = \"s11\"\nquantity = \"s11\"\nvalue = {:.17e}\ntolerance = 1e-9\n[[check]]\nname = \"tangent\"\nquantity = \"max_tangent_error\"\nvalue = 0\nrelative = false\ntolerance = 1e-6\n",
        uniaxial(4e-3, 4e-3, false)
    )
}

#[test]
fn fortran_umat_works() {
    let d = scratch("fortran");
    let Some(_) = build_fortran(&d) else {
        return;
    };
    for symbol in ["umat_", "umat_len_"] {
        let (code, stderr, _) = run_cli(&d, symbol, &case(symbol, "J2_FORTRAN"));
        assert_eq!(code, 0, "{symbol}: {stderr}");
    }
    // the fixture refuses another CMNAME: its NaN stress is reported, never a pass
    let (code, stderr, summary) = run_cli(&d, "other", &case("umat_", "J2_OTHER"));
    assert_eq!(code, 2, "{stderr}");
    assert!(summary.is_none());
    assert!(
        stderr.contains("STRESS") && stderr.contains("material.library"),
        "{stderr}"
    );
}
