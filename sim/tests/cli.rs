//! The simulator process's command line: another arm's URDF by path, scenarios by name
//! from anywhere or by path.
#![allow(clippy::unwrap_used)] // Tests: a failed unwrap is a failed test.

use std::process::Command;

/// Runs `sim` with `args` in `dir` on an instance of its own (`instance` tells apart tests
/// that run side by side); its exit code and stderr.
fn sim_in(dir: &str, instance: &str, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(args)
        .current_dir(dir)
        .env(
            "DISASM_INSTANCE",
            format!("{instance}-{}", std::process::id()),
        )
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `sim` with `flag value` builds its world, then stops waiting for a controller that never
/// comes.
fn builds_then_waits_for_peers(dir: &str, instance: &str, flag: &str, value: &str) {
    let (code, stderr) = sim_in(
        dir,
        instance,
        &[
            flag,
            value,
            "--peers",
            "rt_controller",
            "--startup-timeout-ms",
            "200",
        ],
    );
    assert_ne!(code, 0);
    assert!(stderr.contains("peers not ready"), "{value}: {stderr}");
}

#[test]
fn another_urdf_by_path_loads_and_a_missing_one_is_named() {
    // A ROS-style description of the arm (meshes, transmissions, gazebo tags): the world is
    // built from it, then the simulator waits for a controller that never comes.
    let ros = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../robot_model/tests/data/xmate7_ros.urdf"
    );
    builds_then_waits_for_peers(".", "sim-cli", "--urdf", ros);
    let (code, stderr) = sim_in(".", "sim-cli", &["--urdf", "/nonexistent/arm.urdf"]);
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
    let instance = "sim-cli-anywhere";
    for name in ["obstacle", "pack"] {
        builds_then_waits_for_peers("/", instance, "--scenario", name);
    }
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/accurate.toml");
    builds_then_waits_for_peers("/", instance, "--scenario", file);
    let (code, stderr) = sim_in("/", instance, &["--scenario", "no_such_scenario.toml"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("no_such_scenario.toml: cannot read"),
        "{stderr}"
    );
}
