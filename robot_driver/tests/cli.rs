//! The driver's command line refuses what it cannot run, naming what is wrong, before it
//! joins any bus.

use std::process::Command;

fn driver(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robot_driver"))
        .args(args)
        .output()
        .expect("start robot_driver");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_missing_cell_file_is_named() {
    let (code, stderr) = driver(&["--cell", "no/such/cell.toml"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("no/such/cell.toml"), "{stderr}");
}

#[test]
fn an_unknown_peer_is_named_with_the_known_ones() {
    let (code, stderr) = driver(&["--peers", "rt_controler"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("'rt_controler'") && stderr.contains("rt_controller"),
        "{stderr}"
    );
}

#[test]
fn an_unknown_fault_is_refused() {
    let (code, stderr) = driver(&["--fault", "sometimes-brake"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("never-brake"), "{stderr}");
}
