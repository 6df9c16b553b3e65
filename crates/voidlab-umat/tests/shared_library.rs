//! The built `libvoidlab_umat.so` loaded with dlopen, as a finite-element code loads it:
//! `umat_` and `UMAT` are exported with the C ABI and integrate like the kernel.

mod support;

use std::path::PathBuf;

use support::*;
use voidlab_umat::{UmatFn, VumatFn};

/// The shared library cargo built beside this test (`target/<profile>/` or its `deps/`).
fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let candidates = [
        deps.join("libvoidlab_umat.so"),
        deps.parent().unwrap().join("libvoidlab_umat.so"),
    ];
    candidates
        .iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("libvoidlab_umat.so not found in {candidates:?}"))
        .clone()
}

#[test]
fn shared_library_exports_umat() {
    // SAFETY: loading the crate's own library, whose initialisers are Rust's.
    let lib = unsafe { libloading::Library::new(library()) }.unwrap();
    // SAFETY: the symbols have the UMAT/VUMAT ABI (crates/voidlab-umat/src/umat.rs).
    let (lower, upper, _vumat) = unsafe {
        (
            *lib.get::<UmatFn>(b"umat_").unwrap(),
            *lib.get::<UmatFn>(b"UMAT").unwrap(),
            *lib.get::<VumatFn>(b"vumat_").unwrap(),
        )
    };
    let props = all_effects();
    let steps = straight([0.1, 0.0, 0.0, 0.0, 0.0, 0.02], 50);
    let reference = kernel_path(&props, &steps);
    let mut a = UmatPoint::new(6, 9);
    let mut b = UmatPoint::new(6, 9);
    for (de, r) in steps.iter().zip(&reference) {
        a.call_with(lower, &props, &umat_increment(de), 3, 3);
        b.call_with(upper, &props, &umat_increment(de), 3, 3);
        assert!(relative_error(&from_umat_order(&a.stress), &r.stress, props[2]) <= 1e-10);
        assert!((a.statev[0] - r.porosity).abs() <= 1e-10 * r.porosity);
        assert_eq!(a.stress, b.stress);
    }
    assert!(a.statev[0] > props[7]);
    // bad input through the library: refused without crashing the host
    let mut bad = props;
    bad[1] = 0.7;
    let mut c = UmatPoint::new(6, 9);
    c.call_with(lower, &bad, &[1e-3; 6], 3, 3);
    assert_eq!((c.pnewdt, c.stress[0]), (0.25, 0.0));
}
