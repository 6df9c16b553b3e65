//! Shared helpers: the fixture's material, closed forms of J2 with linear hardening, and
//! running a case through the library or the command line.

use std::path::{Path, PathBuf};
use std::process::Command;

use voidlab::app::point;
use voidlab::report::Table;

/// The fixture's constants: E, ν, σ0, H.
pub const E: f64 = 200e9;
pub const NU: f64 = 0.3;
pub const SIGMA0: f64 = 250e6;
pub const H: f64 = 2e9;

/// Shear modulus G = E/(2(1 + ν)).
pub fn shear_modulus() -> f64 {
    E / (2.0 * (1.0 + NU))
}

/// A `[material]` table for the J2 fixture (`extra` appended to PROPS), NTENS = 6.
pub fn fixture_material(extra_props: &str) -> String {
    format!(
        "[material]\nmodel = \"umat\"\nlibrary = \"@j2_fixture\"\nproperties = [{E:e}, {NU}, {SIGMA0:e}, {H:e}{extra_props}]\nstate = [0, 0, 0, 0, 0, 0, 0]\n"
    )
}

/// A fresh scratch folder.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voidlab-umat-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` as `dir/name.toml` and runs it through the library, returning the whole
/// history and the results.
pub fn simulate(dir: &Path, name: &str, text: &str) -> (point::PointResults, Table) {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let prep = point::prepare(&file, text).unwrap_or_else(|e| panic!("{e}"));
    point::simulate_collect(&prep, &prep.path).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs `voidlab run` on `dir/name.toml` holding `text`: exit code, stderr and the
/// summary.json (if written).
pub fn run_cli(dir: &Path, name: &str, text: &str) -> (i32, String, Option<serde_json::Value>) {
    let case = dir.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    let out = dir.join(format!("out-{name}"));
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .map(|s| serde_json::from_str(&s).unwrap());
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        summary,
    )
}

/// Uniaxial stress of J2 with linear hardening, loaded monotonically to `e_max` > 0 and
/// then back to `e` (e ≤ e_max), in closed form:
///
/// ```text
/// loading:    σ = E e  (E e ≤ σ0),   σ = (σ0 + H e)/(1 + H/E)  beyond
/// unloading:  σ = σ_max − E (e_max − e)  while σ ≥ −(σ0 + H p_max),
///             σ = (H e − 2 H p_max − σ0)/(1 + H/E)  in reverse yielding,  p_max = e_max − σ_max/E
/// ```
pub fn uniaxial(e: f64, e_max: f64, unloading: bool) -> f64 {
    let loading = |e: f64| {
        if E * e.abs() <= SIGMA0 {
            E * e
        } else {
            e.signum() * (SIGMA0 + H * e.abs()) / (1.0 + H / E)
        }
    };
    if !unloading {
        return loading(e);
    }
    let s_max = loading(e_max);
    let p_max = (e_max - s_max / E).max(0.0);
    let elastic = s_max - E * (e_max - e);
    if elastic >= -(SIGMA0 + H * p_max) {
        elastic
    } else {
        (H * e - 2.0 * H * p_max - SIGMA0) / (1.0 + H / E)
    }
}

/// Simple shear through ε12 (other stresses zero), monotonic:
///
/// ```text
/// σ12 = 2G ε12  (√3 · 2G ε12 ≤ σ0),   σ12 = (ε12 + √3 σ0/(2H)) / (1/(2G) + 3/(2H))  beyond
/// ```
pub fn shear(e12: f64) -> f64 {
    let g = shear_modulus();
    if 3f64.sqrt() * 2.0 * g * e12 <= SIGMA0 {
        2.0 * g * e12
    } else {
        (e12 + 3f64.sqrt() * SIGMA0 / (2.0 * H)) / (1.0 / (2.0 * g) + 1.5 / H)
    }
}

/// Biaxial stress σ = diag(σ1, k σ1, 0) driven by ε11, monotonic:
///
/// ```text
/// c = sqrt(1 − k + k²):  σ1 = E ε11/(1 − ν k)  (c σ1 ≤ σ0),
/// σ1 = (ε11 + σ0 (2 − k)/(2 c H)) / ((1 − ν k)/E + (2 − k)/(2 H))  beyond
/// ```
/// (q = c σ1 = σ0 + H p and ε11^p = p (2 − k)/(2c)).
pub fn biaxial(e11: f64, k: f64) -> f64 {
    let c = (1.0 - k + k * k).sqrt();
    let elastic = E * e11 / (1.0 - NU * k);
    if c * elastic <= SIGMA0 {
        elastic
    } else {
        (e11 + SIGMA0 * (2.0 - k) / (2.0 * c * H)) / ((1.0 - NU * k) / E + (2.0 - k) / (2.0 * H))
    }
}

/// Asserts |a − b| ≤ 1e-9 max(|b|, σ0) for every row.
pub fn assert_close(what: &str, computed: &[f64], reference: &[f64]) {
    assert_eq!(computed.len(), reference.len());
    for (i, (a, b)) in computed.iter().zip(reference).enumerate() {
        let tol = 1e-9 * b.abs().max(SIGMA0);
        assert!(
            (a - b).abs() <= tol,
            "{what}, row {i}: {a:e} against the closed form {b:e} (difference {:e})",
            a - b
        );
    }
}
