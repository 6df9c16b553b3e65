//! Goal: voidlab's own exported GTN UMAT (`library = "@voidlab_umat"`, the `umat_` of
//! `crates/voidlab-umat` that finite-element codes call) reproduces the native GTN kernel on
//! every bundled GTN point path it can express (exponential porosity update, no decohesion,
//! strain-controlled nucleation): stresses, porosity and matrix plastic strain along the whole
//! history within 1e-10 of each column's largest magnitude, and DDSDDE within 1e-6 of
//! central differences of the UMAT itself (`[solver] check_tangent`).
//! Reference: the native run of the same case (an independent code path: the case schema's
//! GTN parameters, not PROPS, and no C boundary).

use super::common::{scratch, simulate};
use toml::{Table, Value};

/// PROPS of the exported UMAT for a bundled GTN `[material]` table, or `None` if the UMAT
/// cannot express it.
fn props(m: &Table) -> Option<Vec<f64>> {
    let num = |k: &str, d: f64| {
        m.get(k).map_or(Some(d), |v| {
            v.as_float().or(v.as_integer().map(|i| i as f64))
        })
    };
    if m.get("porosity_update").and_then(Value::as_str) == Some("backward_euler") {
        return None;
    }
    let sub = |t: &str, k: &str| {
        m.get(t).and_then(Value::as_table).map(|t| {
            t.get(k)
                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
        })
    };
    let nucleation = m.get("nucleation").and_then(Value::as_table);
    if nucleation.is_some_and(|n| n.contains_key("mean_stress")) {
        return None;
    }
    Some(vec![
        num("young", f64::NAN)?,
        num("poisson", f64::NAN)?,
        num("yield_stress", f64::NAN)?,
        num("hardening_modulus", 0.0)?,
        num("q1", 1.0)?,
        num("q2", 1.0)?,
        num("q3", 1.0)?,
        num("porosity", 0.0)?,
        sub("coalescence", "critical_porosity").map_or(Some(0.0), |v| v)?,
        sub("coalescence", "failure_porosity").map_or(Some(0.0), |v| v)?,
        sub("nucleation", "volume_fraction").map_or(Some(0.0), |v| v)?,
        sub("nucleation", "mean_strain").map_or(Some(0.0), |v| v)?,
        sub("nucleation", "deviation").map_or(Some(0.0), |v| v)?,
    ])
}

#[test]
fn exported_umat_matches_native_gtn_on_bundled_paths() {
    let dir = scratch("exported");
    let cases = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/point");
    let mut compared = Vec::new();
    for entry in std::fs::read_dir(cases).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut case: Table = text.parse().unwrap();
        let material = case["material"].as_table().unwrap().clone();
        if material.get("model").and_then(Value::as_str) != Some("gtn")
            || case.contains_key("decohesion")
        {
            continue;
        }
        let Some(props) = props(&material) else {
            continue;
        };
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        // The same path, without checks, plots or the bifurcation analysis.
        for key in ["check", "bifurcation", "output"] {
            case.remove(key);
        }
        let mut output = Table::new();
        output.insert("plots".into(), Value::Boolean(false));
        case.insert("output".into(), Value::Table(output.clone()));
        let native_text = toml::to_string(&case).unwrap();
        let mut umat = Table::new();
        umat.insert("model".into(), "umat".into());
        umat.insert("library".into(), "@voidlab_umat".into());
        umat.insert(
            "properties".into(),
            Value::Array(props.iter().map(|&p| Value::Float(p)).collect()),
        );
        umat.insert("state".into(), Value::Array(vec![Value::Float(0.0); 9]));
        case.insert("material".into(), Value::Table(umat));
        let mut solver = case
            .get("solver")
            .and_then(Value::as_table)
            .cloned()
            .unwrap_or_default();
        solver.remove("max_porosity_growth");
        solver.insert("check_tangent".into(), Value::Boolean(true));
        case.insert("solver".into(), Value::Table(solver));
        let umat_text = toml::to_string(&case).unwrap();

        let (_, native) = simulate(&dir, &format!("{name}-native"), &native_text);
        let (results, exported) = simulate(&dir, &format!("{name}-umat"), &umat_text);
        assert_eq!(
            native.rows.len(),
            exported.rows.len(),
            "{name}: history lengths"
        );
        for (a, b) in [
            ("s11", "s11"),
            ("s22", "s22"),
            ("s33", "s33"),
            ("s12", "s12"),
            ("s13", "s13"),
            ("s23", "s23"),
            ("porosity", "statev1"),
            ("matrix_plastic_strain", "statev2"),
        ] {
            let x = native.column(a).unwrap();
            let y = exported.column(b).unwrap();
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            // Row 0 is the initial state, where STATEV is still uninitialised (status 0).
            let worst = x
                .iter()
                .zip(&y)
                .skip(1)
                .map(|(u, v)| (u - v).abs() / scale)
                .fold(
                    0.0f64,
                    |m, e| if e.is_nan() { f64::INFINITY } else { m.max(e) },
                );
            assert!(worst <= 1e-10, "{name}: {a} vs {b}: {worst:e}");
        }
        let tangent = results.scalars["max_tangent_error"];
        assert!(
            tangent <= 1e-6,
            "{name}: DDSDDE vs central differences {tangent:e}"
        );
        compared.push(name);
    }
    // gtn_hydrostatic, gtn_hydrostatic_limit, gtn_pure_shear, gtn_uniaxial_stress,
    // gtn_uniaxial_stress_coalescence, gtn_uniaxial_strain_onset, von_mises_uniaxial_stress
    assert!(compared.len() >= 6, "compared only {compared:?}");
}
