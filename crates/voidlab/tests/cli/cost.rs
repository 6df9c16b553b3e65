//! Goal: `voidlab cost` reruns a case on a geometric ladder of step counts, writes cost.csv with
//! the interface columns, cost.json and the work–precision plot, and measures the convergence
//! order against a converged reference (16 × the finest rung, its own error estimated by
//! Richardson): backward Euler on the hydrostatic path of theory B.2 converges at first
//! order, and every porosity update and substepping choice is on the same diagram.

use std::process::Command;

#[test]
fn cost_measures_first_order_for_backward_euler() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = std::env::temp_dir().join(format!("voidlab-cost-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .args([
            "cost",
            &format!("{root}/cases/point/gtn_hydrostatic_backward_euler.toml"),
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("cost.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("steps,wall_seconds,error,status,method,check_error")
    );
    // the case's own method: backward Euler without substepping
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains(",backward Euler,"))
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells[3], "ok");
            cells[..3].iter().map(|v| v.parse().unwrap()).collect()
        })
        .collect();
    assert_eq!(rows.len(), 7);
    // every method of a porous GTN point is in the study
    for m in [
        "exponential,",
        "\"exponential, substepped",
        "\"backward Euler, substepped",
    ] {
        assert!(csv.contains(m), "{m}: {csv}");
    }
    // error falls monotonically with the steps
    assert!(
        rows.windows(2)
            .all(|w| w[1][0] > w[0][0] && w[1][2] < w[0][2]),
        "{rows:?}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cost.json")).unwrap()).unwrap();
    let order = summary["order"].as_f64().unwrap();
    assert!((order - 1.0).abs() < 0.1, "order {order}");
    // each method reports its order and its cost at the target errors; the exponential
    // update is exact on the hydrostatic path (its error sits at the reference's own error)
    let methods = summary["methods"].as_array().unwrap();
    assert_eq!(methods.len(), 4);
    assert_eq!(methods[0]["method"], "backward Euler");
    assert!(methods[0]["own"].as_bool().unwrap());
    assert!(methods
        .iter()
        .all(|m| m["cost_at_error"].as_array().unwrap().len() == 3));
    assert!(summary["reference_error"].as_f64().unwrap() < 1e-5);
    assert!(out.join("cost.png").exists() && out.join("cost.svg").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn cost_handles_errors() {
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .args(["cost", "no/such.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
