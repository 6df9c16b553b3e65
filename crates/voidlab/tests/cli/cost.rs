//! Goal: `voidlab cost` reruns a case on a geometric ladder of step counts, writes cost.csv with
//! the interface columns, cost.json and the work–precision plot, and measures the convergence
//! order against the case's own reference: backward Euler on the exact hydrostatic path of
//! theory B.2 converges at first order.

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
    assert_eq!(csv.lines().next(), Some("steps,wall_seconds,error,status"));
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let (numbers, status) = l.rsplit_once(',').unwrap();
            assert_eq!(status, "ok");
            numbers.split(',').map(|v| v.parse().unwrap()).collect()
        })
        .collect();
    assert!(rows.len() >= 5);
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
