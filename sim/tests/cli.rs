//! The simulator process's command line: another arm's URDF by path, scenarios by name
//! from anywhere or by path.
#![allow(clippy::unwrap_used)] // Tests: a failed unwrap is a failed test.

use std::process::Command;

fn sim(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(args)
        .env("DISASM_INSTANCE", format!("sim-cli-{}", std::process::id()))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn another_urdf_by_path_loads_and_a_missing_one_is_named() {
    // A ROS-style description of the arm (meshes, transmissions, gazebo tags): the world is
    // built from it, then the simulator waits for a controller that never comes.
    let ros = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../robot_model/tests/data/xmate7_ros.urdf"
    );
    let (code, stderr) = sim(&[
        "--urdf",
        ros,
        "--peers",
        "rt_controller",
        "--startup-timeout-ms",
        "200",
    ]);
    assert_ne!(code, 0);
    assert!(stderr.contains("peers not ready"), "{stderr}");
    let (code, stderr) = sim(&["--urdf", "/nonexistent/arm.urdf"]);
    assert_ne!(code, 0);
    assert!(
        stderr.contains("/nonexistent/arm.urdf: cannot read"),
        "{stderr}"
    );
}

/// A shipped scenario is compiled in: the binary builds its world from any directory (here
/// `/`), then waits for a controller that never comes; a scenario path is read from where
/// the command runs, and one that is not there is named.
#[test]
fn a_shipped_scenario_runs_from_anywhere_and_a_path_is_read() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_sim"))
            .args(args)
            .current_dir("/")
            .env(
                "DISASM_INSTANCE",
                format!("sim-cli-anywhere-{}", std::process::id()),
            )
            .output()
            .unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    for name in ["obstacle", "pack"] {
        let (code, stderr) = run(&[
            "--scenario",
            name,
            "--peers",
            "rt_controller",
            "--startup-timeout-ms",
            "200",
        ]);
        assert_ne!(code, 0);
        assert!(stderr.contains("peers not ready"), "{name}: {stderr}");
    }
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/accurate.toml");
    let (code, stderr) = run(&[
        "--scenario",
        file,
        "--peers",
        "rt_controller",
        "--startup-timeout-ms",
        "200",
    ]);
    assert_ne!(code, 0);
    assert!(stderr.contains("peers not ready"), "{stderr}");
    let (code, stderr) = run(&["--scenario", "no_such_scenario.toml"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no_such_scenario.toml: cannot read"),
        "{stderr}"
    );
}
