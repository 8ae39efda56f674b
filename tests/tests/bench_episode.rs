//! `disasm bench episode` and `sim drive`: the set's episode against the simulator alone
//! stepping the same recorded episode. The drive must measure every state the recording
//! holds, bit for bit (the bench refuses to compare otherwise), so the two wall times are of
//! one episode.

use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(300);

#[test]
fn the_simulator_alone_steps_the_recorded_episode_state_for_state() {
    let dir = scratch("bench-episode");
    let run = start(
        &bin("disasm"),
        &[
            "bench",
            "episode",
            "--scenario",
            "accurate",
            "--seed",
            "3",
            "--repeat",
            "1",
        ],
        &dir,
        "bench-episode",
    )
    .finish(WATCHDOG);
    assert!(run.status.success(), "{}", run.stderr);
    assert!(
        run.stdout.contains("| the whole set (launch to exit) |"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout.contains("set / simulator alone = "),
        "{}",
        run.stdout
    );

    // sim drive by hand on a recording of its own: every state as recorded, and the wrist
    // frames too.
    let rec = dir.join("accurate.rec");
    let recorded = start(
        &bin("disasm"),
        &[
            "run",
            "--scenario",
            "accurate",
            "--seed",
            "3",
            "--record",
            rec.to_str().expect("utf-8 path"),
        ],
        &dir,
        "record",
    )
    .finish(WATCHDOG);
    assert!(recorded.status.success(), "{}", recorded.stderr);
    let drive = start(
        &bin("sim"),
        &["drive", rec.to_str().expect("utf-8 path"), "--json"],
        &dir,
        "drive",
    )
    .finish(WATCHDOG);
    assert!(drive.status.success(), "{}", drive.stderr);
    let report: serde_json::Value = serde_json::from_str(drive.stdout.trim()).expect("JSON");
    assert!(report["first_state_difference"].is_null(), "{report}");
    assert!(report["first_frame_difference"].is_null(), "{report}");
    assert!(report["ticks"].as_u64().unwrap_or(0) > 1000, "{report}");
    assert!(report["frames"].as_u64().unwrap_or(0) > 10, "{report}");

    let missing = dir.join("no-such.rec");
    let refused = start(
        &bin("sim"),
        &["drive", missing.to_str().expect("utf-8 path")],
        &dir,
        "drive-missing",
    )
    .finish(WATCHDOG);
    assert!(!refused.status.success());
    assert!(refused.stderr.contains("no-such.rec"), "{}", refused.stderr);
}
