//! Goal: the bundled MPM cases (`cases/mpm/*.toml`) carry a `[scene]` table that the MPM
//! accepts (docs/interface.md "MPM runs": fixed keys, unknown keys rejected), with the seed's
//! conditions (1.0 cm target, 3 particles per cell, cell sizes 0.1 … 0.00625 cm,
//! 0–5 µs), the decohesion cases have a sixth, finer level, and the cure's control
//! (`flyer_plate_nucleation.toml`) runs the decohesion case's scene.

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
