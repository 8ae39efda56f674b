//! `rt_controller model`: one JSON object on stdout, clear errors and no panic on bad input.

mod common;

use std::process::Command;

use common::{max_abs, xmate};
use robot_model::JointVector;
use robot_model::report::ModelReport;

fn model_cmd(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rt_controller"))
        .arg("model")
        .args(args)
        .output()
        .expect("model binary runs")
}

#[test]
fn prints_one_json_object_matching_the_library() {
    let urdf = common::xmate_path();
    let out = model_cmd(&[
        "--urdf",
        urdf.to_str().expect("utf-8 path"),
        "--tip",
        "tool_tip",
        "--q",
        "0.1,-0.5,0.3,-1.2,0.4,0.9,-0.2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    assert_eq!(stdout.trim().lines().count(), 1, "one line of JSON");
    let value: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    for key in ["position", "rotation", "jacobian", "gravity"] {
        assert!(value.get(key).is_some(), "missing {key}");
    }
    assert_eq!(value["rotation"].as_array().map(Vec::len), Some(3));
    assert_eq!(value["jacobian"].as_array().map(Vec::len), Some(6));
    assert!(value.get("inverse_dynamics").is_none());

    let report: ModelReport = serde_json::from_value(value).expect("report shape");
    let model = xmate(Some("tool_tip"));
    let q = JointVector::from([0.1, -0.5, 0.3, -1.2, 0.4, 0.9, -0.2]);
    let expected = ModelReport::evaluate(&model, &q, None);
    assert_eq!(report, expected, "JSON round-trips the f64 values exactly");
}

#[test]
fn dynamics_fields_with_velocities() {
    let urdf = common::xmate_path();
    let out = model_cmd(&[
        "--urdf",
        urdf.to_str().expect("utf-8 path"),
        "--q",
        "0,0.5,0,-1,0,0.5,0",
        "--qd",
        "-0.5,0.2,0.1,0,0,0,1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: ModelReport = serde_json::from_slice(&out.stdout).expect("report JSON");
    let tau = report.inverse_dynamics.expect("inverse_dynamics present");
    let m = report.mass_matrix.expect("mass_matrix present");
    assert!(max_abs((0..7).map(|i| m[i][i])) > 0.0);
    assert!(max_abs(tau.iter().zip(report.gravity.iter()).map(|(a, b)| a - b)) > 1e-6);
}

#[test]
fn bad_input_gives_clear_errors_without_panics() {
    let urdf = common::xmate_path();
    let urdf = urdf.to_str().expect("utf-8 path");
    let cases: [(&[&str], &str); 5] = [
        (
            &["--urdf", "/nonexistent.urdf", "--q", "0,0,0,0,0,0,0"],
            "/nonexistent.urdf: cannot read",
        ),
        (&["--urdf", urdf, "--q", "0,0,0"], "--q: expected 7"),
        (
            &["--urdf", urdf, "--q", "0,0,0,0,0,0,zero"],
            "--q: value 7 (`zero`) is not a number",
        ),
        (
            &["--urdf", urdf, "--q", "0,0,0,0,0,0,0", "--tip", "hand"],
            "tip link `hand` is not defined",
        ),
        (
            &["--urdf", urdf, "--q", "0,0,0,0,0,0,0", "--qd", "1,2"],
            "--qd: expected 7",
        ),
    ];
    for (args, expected) in cases {
        let out = model_cmd(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn bench_prints_percentiles() {
    let urdf = common::xmate_path();
    let out = model_cmd(&[
        "--urdf",
        urdf.to_str().expect("utf-8 path"),
        "--bench",
        "--iterations",
        "200",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("bench JSON");
    let sections = value["sections"].as_array().expect("sections");
    assert_eq!(sections.len(), 4);
    for s in sections {
        assert!(s["p50_us"].as_f64().is_some_and(|v| v > 0.0));
        assert!(s["p99_us"].as_f64() >= s["p50_us"].as_f64());
    }
}
