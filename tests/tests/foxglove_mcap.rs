//! `disasm export REC --mcap FILE` and `disasm run --mcap FILE` through the whole set, the
//! file read back by an independent reader (PyPI `mcap` with its CRCs checked, and
//! `mcap-protobuf-support`) in `tests/scripts/check_mcap.py`: every topic there, message
//! counts equal to the run's own, robot-time stamps running forward, the transform tree
//! rooted at the base, the socket tip equal to forward kinematics of the recorded joints
//! (1e-9 m) and to the simulator's single-precision ground truth (1e-5 m). The same seed
//! gives the same file, byte for byte.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use recording::{RecordedTopic, Recording};
use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(300);

/// The Python that has the reader, or why there is none.
fn reader_python() -> Result<String, String> {
    python_with(
        &["mcap", "mcap_protobuf"],
        "python3 -m pip install mcap==1.6.0 mcap-protobuf-support==0.6.0",
    )
}

fn disasm(args: &[&str], dir: &Path, tag: &str) -> String {
    let out = start(&bin("disasm"), args, dir, tag).finish(WATCHDOG);
    assert!(
        out.status.success(),
        "{tag}: {:?}\n{}\n{}",
        out.status,
        out.stdout,
        out.stderr
    );
    out.stdout
}

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_mcap.py")
}

#[test]
fn an_episode_exported_to_mcap_reads_back_whole_in_robot_time() {
    let python = match reader_python() {
        Ok(p) => p,
        Err(missing) => {
            // Under CI the reader must be there: a missing tool is a failure, not a pass.
            assert!(std::env::var_os("CI").is_none(), "{missing}");
            println!("skipped: {missing}");
            return;
        }
    };
    let dir = scratch("foxglove_mcap");
    let rec = dir.join("obstacle.rec");
    let reports = dir.join("reports");
    let exported = dir.join("exported.mcap");
    let run = dir.join("run.mcap");
    let s = |p: &Path| p.display().to_string();
    disasm(
        &[
            "run",
            "--instance",
            &unique_instance("mcap-rec"),
            "--seed",
            "11",
            "--record",
            &s(&rec),
            "--reports",
            &s(&reports),
            "--json",
        ],
        &dir,
        "record",
    );
    let printed = disasm(
        &[
            "export",
            &s(&rec),
            "--mcap",
            &s(&exported),
            "--reports",
            &s(&reports),
        ],
        &dir,
        "export",
    );
    assert!(printed.contains("exported to"), "{printed}");

    let recording = Recording::open(&rec).unwrap();
    let want = serde_json::json!({
        "ticks": counter(&report(&reports, "sim"), "ticks"),
        "commands": counter(&report(&reports, "rt_controller"), "ticks"),
        "frames": counter(&report(&reports, "sim"), "frames"),
        "beliefs": counter(&report(&reports, "perception"), "beliefs"),
        "goals": counter(&report(&reports, "rt_controller"), "goals"),
        "results": counter(&report(&reports, "rt_controller"), "results"),
        "plans": counter(&report(&reports, "planner"), "steps"),
        "truth": recording.count(RecordedTopic::Truth),
    });
    assert!(want["truth"].as_u64() > Some(0), "{want}");
    let want_file = dir.join("expected.json");
    std::fs::write(&want_file, want.to_string()).unwrap();
    let check = Command::new(&python)
        .arg(script())
        .arg(&exported)
        .arg(&want_file)
        .output()
        .expect("running the checker");
    let stdout = String::from_utf8_lossy(&check.stdout);
    let stderr = String::from_utf8_lossy(&check.stderr);
    println!("{stdout}");
    assert!(check.status.success(), "{stdout}\n{stderr}");
    let numbers: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(numbers["root"], "base_link", "{numbers}");

    // The same seed again, straight to MCAP: the same bytes.
    disasm(
        &[
            "run",
            "--instance",
            &unique_instance("mcap-run"),
            "--seed",
            "11",
            "--mcap",
            &s(&run),
            "--json",
        ],
        &dir,
        "run --mcap",
    );
    let (a, b) = (
        std::fs::read(&exported).unwrap(),
        std::fs::read(&run).unwrap(),
    );
    assert!(
        a == b,
        "run --mcap ({} bytes) differs from export ({} bytes)",
        b.len(),
        a.len()
    );

    // A broken recording is refused with its name.
    std::fs::write(dir.join("bad.rec"), b"not a recording").unwrap();
    let out = start(
        &bin("disasm"),
        &[
            "export",
            &s(&dir.join("bad.rec")),
            "--mcap",
            &s(&dir.join("bad.mcap")),
        ],
        &dir,
        "bad",
    )
    .finish(WATCHDOG);
    assert!(!out.status.success());
    assert!(
        out.stderr.contains("bad.rec") && out.stderr.contains("not a recording"),
        "{}",
        out.stderr
    );
}
