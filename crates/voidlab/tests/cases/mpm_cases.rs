//! Goal: the bundled MPM cases (`cases/mpm/*.toml`) carry a `[scene]` table that the MPM
//! accepts (docs/interface.md "MPM runs": fixed keys, unknown keys rejected), with the seed's
//! conditions (1.0 cm target, 3 particles per cell, cell sizes 0.1 … 0.00625 cm,
//! 0–5 µs), the decohesion cases have a sixth, finer level, and the cure's control
//! (`flyer_plate_nucleation.toml`) runs the decohesion case's scene.

use std::path::Path;

use voidlab::app::mpm;
use voidlab::case::scene::SceneConfig;
use voidlab::mpm::Scene;

fn case_table(name: &str) -> toml::Table {
    let path = format!(
        "{}/cases/mpm/{name}",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    );
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn scene(name: &str) -> Scene {
    let value = case_table(name);
    assert_eq!(value["kind"].as_str(), Some("mpm"));
    let s: SceneConfig = value["scene"].clone().try_into().unwrap();
    let s = s.scene();
    s.validate().unwrap();
    s
}

#[test]
fn bundled_cases_work() {
    let seed = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let g = scene("flyer_plate_gurson.toml");
    assert_eq!(g.cell_sizes, seed);
    assert_eq!(
        (g.target_thickness, g.particles_per_cell, g.end_time),
        (0.01, 3, 5e-6)
    );
    let d = scene("flyer_plate_decohesion.toml");
    assert_eq!(d.cell_sizes.len(), 6);
    assert!(d.cell_sizes[5] < seed[4]);
    // The cure's control differs from the decohesion case only in its missing [decohesion].
    let c = scene("flyer_plate_nucleation.toml");
    assert_eq!(c, d);
    let (tc, td) = (
        case_table("flyer_plate_nucleation.toml"),
        case_table("flyer_plate_decohesion.toml"),
    );
    assert_eq!(tc["material"], td["material"]);
    assert!(tc.get("decohesion").is_none() && td.get("decohesion").is_some());
    let e = scene("flyer_plate_decohesion_elastic.toml");
    assert_eq!(e.cell_sizes.len(), 6);
    assert_eq!(e.cell_sizes[..5], seed);
    let v = scene("flyer_plate_velocity_sweep.toml");
    assert!(v.velocities().len() > 3);
}

#[test]
fn spall_pair_shares_its_scene() {
    // One scene, two cases: the paper's five cell sizes and a finer sixth with 3 particles
    // per cell, a flyer markedly thinner than the target; the cure adds [decohesion] only.
    let seed = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let d = scene("spall_gurson.toml");
    assert!(d.cell_sizes.len() >= 6);
    assert_eq!(d.cell_sizes[..5], seed);
    assert_eq!(d.particles_per_cell, 3);
    assert!(d.flyer_thickness <= 0.5 * d.target_thickness);
    assert_eq!(scene("spall_gurson_decohesion.toml"), d);
    let (disease, cure) = (
        case_table("spall_gurson.toml"),
        case_table("spall_gurson_decohesion.toml"),
    );
    assert_eq!(disease["material"], cure["material"]);
    assert_eq!(disease["scene"], cure["scene"]);
    assert!(disease.get("decohesion").is_none() && cure.get("decohesion").is_some());
    // nothing else differs but the title and the checks
    let keys = |t: &toml::Table| {
        let mut k: Vec<String> = t
            .keys()
            .filter(|k| !["title", "check", "decohesion"].contains(&k.as_str()))
            .cloned()
            .collect();
        k.sort();
        k
    };
    assert_eq!(keys(&disease), keys(&cure));
    // the paper's material: f0 = 0.01, 2070 bar, non-hardening, with stress-controlled
    // nucleation
    let m = &disease["material"];
    assert_eq!(m["porosity"].as_float(), Some(0.01));
    assert_eq!(m["yield_stress"].as_float(), Some(207e6));
    assert_eq!(m["hardening_modulus"].as_integer(), Some(0));
    assert!(m["nucleation"].get("mean_stress").is_some());
}

#[test]
fn elastic_impact_reports_no_spall_works() {
    // The spall detector (voidlab_sim::mpm::signal) reports a spall strength only for a
    // pullback. The bundled elastic impact has none: `spall_strength` and `pullback_velocity`
    // are null in summary.json on every level, over the case's own 5 µs and over 12 µs, where
    // the record holds the pulse's echoes from the impact face.
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/mpm/flyer_plate_elastic.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let m = mpm::prepare(&file, &text).unwrap();
    for end in [m.scene.end_time, 12e-6] {
        let scene = Scene {
            end_time: end,
            ..m.scene.clone()
        };
        let r = mpm::simulate(&m, &scene, None).unwrap();
        let summaries = mpm::level_summaries(&m, &r);
        assert_eq!(summaries.len(), 5);
        for (l, s) in r.levels.iter().zip(&summaries) {
            let json = s.to_json();
            for key in ["spall_strength", "pullback_velocity", "pullback_time"] {
                assert!(
                    json[key].is_null(),
                    "end {end:e}, h = {:e}: {key} {}",
                    l.cell_size,
                    json[key]
                );
            }
            // the first maximum is the plateau v, within the shock front's rounding
            let peak = json["max_free_surface_velocity"].as_f64().unwrap();
            assert!(
                (peak / 100.0 - 1.0).abs() < 0.15,
                "h = {:e}: {peak}",
                l.cell_size
            );
        }
        // and the free-surface plot marks no spall minimum
        let series = voidlab::mpm_output::free_surface_series(&r);
        assert!(series.iter().all(|s| s.label != "spall minima"));
    }
}

#[test]
fn bundled_cases_handle_errors() {
    // An unknown key in [scene] is rejected and named.
    let mut value = case_table("flyer_plate_gurson.toml");
    value["scene"]
        .as_table_mut()
        .unwrap()
        .insert("flyer_speed".into(), toml::Value::Float(1.0));
    let e = value["scene"]
        .clone()
        .try_into::<SceneConfig>()
        .unwrap_err()
        .to_string();
    assert!(e.contains("flyer_speed"), "{e}");
}
