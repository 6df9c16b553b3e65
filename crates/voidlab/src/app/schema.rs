//! `voidlab schema` and `voidlab keys`: the case files' keys for editors and for the terminal.
//!
//! The JSON Schema (draft 2020-12) is derived from the case structs themselves (schemars, so
//! it cannot drift from what the parser accepts: unknown keys are rejected by both) and their
//! doc comments become the descriptions. [`KEY_FACTS`] adds what the types do not carry: the
//! unit, the allowed range (as checked by the validation code) and the default. One schema
//! covers every kind: `oneOf` the point, map and mpm cases, told apart by `kind`.

use schemars::SchemaGenerator;
use serde_json::{json, Map, Value};

use crate::app::mpm::MpmCase;
use crate::case::map::MapCase;
use crate::case::PointCase;

/// A key's unit, range and default beyond its type: (definition, key, unit, minimum,
/// maximum, whether the bounds are exclusive, default).
pub type KeyFact = (
    &'static str,
    &'static str,
    &'static str,
    Option<f64>,
    Option<f64>,
    bool,
    Option<Value>,
);

/// Units, ranges and defaults of the case keys (docs/cases.md lists the same).
pub fn key_facts() -> Vec<KeyFact> {
    let d = |v: Value| Some(v);
    vec![
        ("MaterialConfig", "young", "Pa", Some(0.0), None, true, None),
        (
            "MaterialConfig",
            "poisson",
            "",
            Some(-1.0),
            Some(0.5),
            true,
            None,
        ),
        (
            "MaterialConfig",
            "density",
            "kg/m³",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "MaterialConfig",
            "yield_stress",
            "Pa",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "MaterialConfig",
            "hardening_modulus",
            "Pa",
            None,
            None,
            false,
            d(json!(0.0)),
        ),
        (
            "MaterialConfig",
            "q1",
            "",
            Some(0.0),
            None,
            true,
            d(json!(1.0)),
        ),
        (
            "MaterialConfig",
            "q2",
            "",
            Some(0.0),
            None,
            true,
            d(json!(1.0)),
        ),
        (
            "MaterialConfig",
            "q3",
            "",
            Some(0.0),
            None,
            true,
            d(json!(1.0)),
        ),
        (
            "MaterialConfig",
            "porosity",
            "",
            Some(0.0),
            Some(1.0),
            false,
            d(json!(0.0)),
        ),
        (
            "MaterialConfig",
            "porosity_update",
            "",
            None,
            None,
            false,
            d(json!("exponential")),
        ),
        (
            "CoalescenceConfig",
            "critical_porosity",
            "",
            Some(0.0),
            Some(1.0),
            true,
            None,
        ),
        (
            "CoalescenceConfig",
            "failure_porosity",
            "",
            Some(0.0),
            Some(1.0),
            true,
            None,
        ),
        (
            "NucleationConfig",
            "volume_fraction",
            "",
            Some(0.0),
            Some(1.0),
            true,
            None,
        ),
        (
            "NucleationConfig",
            "mean_strain",
            "",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "NucleationConfig",
            "deviation",
            "",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "DecohesionConfig",
            "normal_strength",
            "Pa",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "DecohesionConfig",
            "shear_strength",
            "Pa",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "DecohesionConfig",
            "opening_energy",
            "J/m²",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "DecohesionConfig",
            "shear_energy",
            "J/m²",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "DecohesionConfig",
            "effective_length",
            "m",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "BifurcationConfig",
            "tangent",
            "",
            None,
            None,
            false,
            d(json!("continuum")),
        ),
        (
            "SolverConfig",
            "tolerance",
            "",
            Some(0.0),
            Some(1.0),
            true,
            d(json!(1e-10)),
        ),
        (
            "SolverConfig",
            "max_iterations",
            "",
            Some(1.0),
            Some(1000.0),
            false,
            d(json!(30)),
        ),
        (
            "SolverConfig",
            "max_cuts",
            "",
            Some(0.0),
            Some(30.0),
            false,
            d(json!(12)),
        ),
        (
            "SolverConfig",
            "max_porosity_growth",
            "",
            Some(1.0),
            Some(100.0),
            false,
            None,
        ),
        (
            "PointOutputConfig",
            "plots",
            "",
            None,
            None,
            false,
            d(json!(true)),
        ),
        (
            "PointOutputConfig",
            "history_every",
            "",
            Some(1.0),
            Some(1e9),
            false,
            d(json!(1)),
        ),
        (
            "OutputConfig",
            "plots",
            "",
            None,
            None,
            false,
            d(json!(true)),
        ),
        ("PathConfig", "times", "s", None, None, false, None),
        (
            "MapConfig",
            "max_strain",
            "",
            Some(0.0),
            Some(10.0),
            false,
            None,
        ),
        ("MapConfig", "steps", "", Some(1.0), Some(1e7), false, None),
        (
            "SceneConfig",
            "flyer_thickness",
            "m",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "SceneConfig",
            "target_thickness",
            "m",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "SceneConfig",
            "impact_velocity",
            "m/s",
            Some(0.0),
            None,
            true,
            None,
        ),
        (
            "SceneConfig",
            "impact_velocities",
            "m/s",
            None,
            None,
            false,
            None,
        ),
        ("SceneConfig", "end_time", "s", Some(0.0), None, true, None),
        (
            "SceneConfig",
            "particles_per_cell",
            "",
            Some(1.0),
            Some(16.0),
            false,
            None,
        ),
        ("SceneConfig", "cell_sizes", "m", None, None, false, None),
        ("SceneConfig", "cfl", "", Some(0.0), Some(1.0), true, None),
        (
            "SceneConfig",
            "shape_function",
            "",
            None,
            None,
            false,
            d(json!("gimp")),
        ),
        (
            "SceneConfig",
            "viscosity_linear",
            "",
            Some(0.0),
            None,
            false,
            d(json!(0.0)),
        ),
        (
            "SceneConfig",
            "viscosity_quadratic",
            "",
            Some(0.0),
            None,
            false,
            d(json!(0.0)),
        ),
        ("CheckConfig", "tolerance", "", Some(0.0), None, false, None),
        ("CheckConfig", "at", "", None, None, false, d(json!("end"))),
        (
            "CheckConfig",
            "relative",
            "",
            None,
            None,
            false,
            d(json!(true)),
        ),
        (
            "CheckConfig",
            "x_column",
            "",
            Some(1.0),
            None,
            false,
            d(json!(1)),
        ),
        (
            "CheckConfig",
            "y_scale",
            "",
            None,
            None,
            false,
            d(json!(1.0)),
        ),
        ("CheckConfig", "x", "", None, None, false, d(json!("time"))),
        (
            "CheckConfig",
            "compare",
            "",
            None,
            None,
            false,
            d(json!("equal")),
        ),
        (
            "CheckConfig",
            "group",
            "",
            None,
            None,
            false,
            d(json!("reference")),
        ),
    ]
}

/// The property `key` of definition `def` in `defs`, if both exist.
fn property<'a>(defs: &'a mut Map<String, Value>, def: &str, key: &str) -> Option<&'a mut Value> {
    defs.get_mut(def)?.get_mut("properties")?.get_mut(key)
}

/// Adds the unit (to the description and as `x-unit`), range and default of a key.
fn annotate(
    p: &mut Value,
    unit: &str,
    min: Option<f64>,
    max: Option<f64>,
    exclusive: bool,
    default: Option<Value>,
) {
    let Some(o) = p.as_object_mut() else { return };
    let mut extra = Vec::new();
    if !unit.is_empty() {
        o.insert("x-unit".into(), json!(unit));
        extra.push(format!("unit: {unit}"));
    }
    let (lo, hi) = if exclusive {
        ("exclusiveMinimum", "exclusiveMaximum")
    } else {
        ("minimum", "maximum")
    };
    // a bound applies to the number, or to each entry of a list
    let target_is_array = o.get("type").is_some_and(|t| {
        t == "array" || t.as_array().is_some_and(|a| a.iter().any(|v| v == "array"))
    });
    let mut bounds = Map::new();
    if let Some(m) = min {
        bounds.insert(lo.into(), json!(m));
    }
    if let Some(m) = max {
        bounds.insert(hi.into(), json!(m));
    }
    if min.is_some() || max.is_some() {
        let b = |s: &str, v: Option<f64>| v.map(|x| format!("{s}{x}"));
        let (ob, cb) = if exclusive { ("(", ")") } else { ("[", "]") };
        extra.push(format!(
            "range: {ob}{}, {}{cb}",
            b("", min).unwrap_or_else(|| "−∞".into()),
            b("", max).unwrap_or_else(|| "∞".into())
        ));
    }
    if target_is_array {
        if let Some(items) = o.get_mut("items").and_then(|i| i.as_object_mut()) {
            items.extend(bounds);
        }
    } else {
        o.extend(bounds);
    }
    if let Some(d) = default {
        extra.push(format!("default: {d}"));
        o.insert("default".into(), d);
    }
    if !extra.is_empty() {
        let desc = o
            .get("description")
            .and_then(|d| d.as_str())
            .unwrap_or_default()
            .to_string();
        let sep = if desc.is_empty() { "" } else { " " };
        o.insert(
            "description".into(),
            json!(format!("{desc}{sep}({})", extra.join("; "))),
        );
    }
}

/// The JSON Schema of every case kind.
pub fn schema() -> Value {
    let mut g = SchemaGenerator::default();
    let kinds = [
        ("point", g.subschema_for::<PointCase>()),
        ("map", g.subschema_for::<MapCase>()),
        ("mpm", g.subschema_for::<MpmCase>()),
    ];
    let mut defs: Map<String, Value> = g.take_definitions(true).into_iter().collect();
    for (kind, def) in [
        ("point", "PointCase"),
        ("map", "MapCase"),
        ("mpm", "MpmCase"),
    ] {
        if let Some(p) = property(&mut defs, def, "kind") {
            *p = json!({"const": kind, "description": format!("The case kind: \"{kind}\".")});
        }
    }
    for (def, key, unit, min, max, exclusive, default) in key_facts() {
        if let Some(p) = property(&mut defs, def, key) {
            annotate(p, unit, min, max, exclusive, default);
        }
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "voidlab case file",
        "description": "A voidlab case (TOML): kind = \"point\", \"map\" or \"mpm\". SI units; tensor components are tensor components (e12 = ε12).",
        "oneOf": kinds.iter().map(|(_, s)| s.clone().to_value()).collect::<Vec<_>>(),
        "$defs": defs,
    })
}

/// One line per key: `table.key  type  description (unit; range; default)`, like MTest's
/// `--help-keywords`.
pub fn keys_text() -> String {
    let s = schema();
    let defs = s["$defs"].as_object().cloned().unwrap_or_default();
    let mut out = String::new();
    let kinds = [
        ("point", "PointCase"),
        ("map", "MapCase"),
        ("mpm", "MpmCase"),
    ];
    for (kind, def) in kinds {
        out.push_str(&format!("kind = \"{kind}\"\n"));
        walk(&defs, def, "", &mut out, 0);
        out.push('\n');
    }
    out
}

/// The definition a property refers to (directly, through an optional `anyOf`, or as the
/// items of an array), if it is a table.
fn table_ref(p: &Value) -> Option<String> {
    let r = |v: &Value| {
        v.get("$ref")
            .and_then(|r| r.as_str())
            .map(|r| r.trim_start_matches("#/$defs/").to_string())
    };
    r(p).or_else(|| {
        p.get("anyOf")
            .and_then(|a| a.as_array())
            .and_then(|a| a.iter().find_map(r))
    })
    .or_else(|| p.get("items").and_then(r))
}

fn type_name(p: &Value, defs: &Map<String, Value>) -> String {
    if let Some(c) = p.get("const") {
        return c.to_string();
    }
    if let Some(e) = p.get("enum").and_then(|e| e.as_array()) {
        return e
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" | ");
    }
    if let Some(name) = table_ref(p) {
        if let Some(d) = defs.get(&name) {
            if d.get("properties").is_none() {
                return type_name(d, defs);
            }
        }
        return if p.get("items").is_some() {
            "[[table]]".into()
        } else {
            "[table]".into()
        };
    }
    if let Some(a) = p.get("anyOf").or(p.get("oneOf")).and_then(|a| a.as_array()) {
        return a
            .iter()
            .map(|v| type_name(v, defs))
            .filter(|t| t != "null")
            .collect::<Vec<_>>()
            .join(" | ");
    }
    match p.get("type") {
        Some(Value::String(t)) if t == "array" => {
            let inner = p
                .get("items")
                .map(|i| type_name(i, defs))
                .unwrap_or_default();
            format!("[{inner}]")
        }
        Some(Value::String(t)) => t.replace("integer", "int").replace("number", "real"),
        Some(Value::Array(a)) => a
            .iter()
            .filter_map(|t| t.as_str())
            .filter(|t| *t != "null")
            .map(|t| {
                if t == "array" {
                    let inner = p
                        .get("items")
                        .map(|i| type_name(i, defs))
                        .unwrap_or_default();
                    format!("[{inner}]")
                } else {
                    t.replace("integer", "int").replace("number", "real")
                }
            })
            .collect::<Vec<_>>()
            .join(" | "),
        _ => "value".into(),
    }
}

fn walk(defs: &Map<String, Value>, def: &str, prefix: &str, out: &mut String, depth: usize) {
    let Some(props) = defs
        .get(def)
        .and_then(|d| d.get("properties"))
        .and_then(|p| p.as_object())
    else {
        return;
    };
    let required: Vec<&str> = defs[def]
        .get("required")
        .and_then(|r| r.as_array())
        .map(|r| r.iter().filter_map(|v| v.as_str()).collect())
        .unwrap_or_default();
    for (key, p) in props {
        let name = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let desc = p
            .get("description")
            .and_then(|d| d.as_str())
            .unwrap_or_default()
            .replace('\n', " ");
        let req = if required.contains(&key.as_str()) {
            " (required)"
        } else {
            ""
        };
        let sub =
            table_ref(p).filter(|n| defs.get(n).is_some_and(|d| d.get("properties").is_some()));
        out.push_str(&format!(
            "  {:<34} {:<22} {desc}{req}\n",
            name,
            type_name(p, defs)
        ));
        if let (Some(n), true) = (sub, depth < 4) {
            walk(defs, &n, &name, out, depth + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_fact_names_a_key() {
        let s = schema();
        let defs = s["$defs"].as_object().unwrap();
        for (def, key, ..) in key_facts() {
            assert!(
                defs.get(def)
                    .and_then(|d| d.get("properties"))
                    .and_then(|p| p.get(key))
                    .is_some(),
                "{def}.{key}"
            );
        }
        let young = &defs["MaterialConfig"]["properties"]["young"];
        assert_eq!(young["x-unit"], "Pa");
        assert_eq!(young["exclusiveMinimum"], 0.0);
        assert!(young["description"].as_str().unwrap().contains("unit: Pa"));
    }

    #[test]
    fn keys_text_lists_nested_keys() {
        let t = keys_text();
        for k in [
            "material.young",
            "path.ratio.factor",
            "scene.cell_sizes",
            "check.tolerance",
        ] {
            assert!(t.contains(k), "{k}");
        }
        assert!(t.contains("unit: Pa"));
    }
}
