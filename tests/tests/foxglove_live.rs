//! `disasm run --foxglove ADDR`: a WebSocket client (Python `websockets`, in
//! `tests/scripts/foxglove_ws_client.py`) speaks Foxglove's protocol to the live view of a
//! real-time run: it reads the server's channels, subscribes to `/joint_states` and receives
//! joint states of the arm during the run, and the run ends cleanly with nothing left in
//! shared memory. How much the viewer costs the 1 kHz loop is measured, not asserted here
//! (docs/observing.md).

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(120);

fn client_python() -> Result<String, String> {
    python_with(
        &["websockets", "google.protobuf"],
        "python3 -m pip install websockets mcap-protobuf-support==0.6.0",
    )
}

/// A port nobody listens on now.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a local port");
    l.local_addr().expect("its address").port()
}

#[test]
fn a_websocket_client_receives_joint_states_of_a_live_realtime_run() {
    let python = match client_python() {
        Ok(p) => p,
        Err(missing) => {
            // Under CI the client must be there: a missing tool is a failure, not a pass.
            assert!(std::env::var_os("CI").is_none(), "{missing}");
            println!("skipped: {missing}");
            return;
        }
    };
    let dir = scratch("foxglove_live");
    let launch = launch_file(&dir, &["--duration-s", "4", "--realtime"]);
    let addr = format!("127.0.0.1:{}", free_port());
    let instance = unique_instance("live");
    let run = start(
        &bin("disasm"),
        &[
            "run",
            "--launch",
            &launch.display().to_string(),
            "--instance",
            &instance,
            "--foxglove",
            &addr,
            "--json",
        ],
        &dir,
        "run --foxglove",
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/foxglove_ws_client.py");
    let client = Command::new(&python)
        .arg(&script)
        .args([addr.as_str(), "/joint_states", "60"])
        .output()
        .expect("running the client");
    let out = run.finish(WATCHDOG);
    let stdout = String::from_utf8_lossy(&client.stdout);
    assert!(
        client.status.success(),
        "client: {stdout}\n{}\nrun: {}",
        String::from_utf8_lossy(&client.stderr),
        out.stderr
    );
    assert!(
        out.status.success(),
        "{:?}\n{}\n{}",
        out.status,
        out.stdout,
        out.stderr
    );
    let seen: serde_json::Value = serde_json::from_str(stdout.trim()).expect("the client's JSON");
    println!("{seen}");
    assert_eq!(seen["server"], "disasm", "{seen}");
    let channels: Vec<&str> = seen["channels"]
        .as_array()
        .map(|c| c.iter().filter_map(|t| t.as_str()).collect())
        .unwrap_or_default();
    for topic in [
        "/joint_states",
        "/tf",
        "/camera/wrist/image",
        "/belief",
        "/log",
    ] {
        assert!(channels.contains(&topic), "{topic} not advertised: {seen}");
    }
    assert!(
        seen["received"].as_u64() > Some(0),
        "no joint states received: {seen}\n{}",
        out.stderr
    );
    assert_eq!(seen["joints"], 7, "{seen}");
    assert!(
        seen["last_ns"].as_u64() >= seen["first_ns"].as_u64(),
        "{seen}"
    );
    assert!(out.stderr.contains("live view:"), "{}", out.stderr);
    assert!(
        leftovers(&instance).is_empty(),
        "{:?}",
        leftovers(&instance)
    );
}
