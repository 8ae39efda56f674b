//! The set with the robot side on its own wall clock (`sim --realtime`, `robot_driver`),
//! started through `disasm run` like users do.

use std::path::{Path, PathBuf};
use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(90);

/// Runs `launch` through `disasm run` to its end, checks that it succeeded and left nothing
/// in shared memory, and returns what it printed and where the reports are.
fn run_cleanly(launch: &Path, dir: &Path, tag: &str) -> (Finished, PathBuf) {
    let ReportedRun {
        instance,
        reports,
        launcher,
    } = start_reported(launch, dir, tag);
    let out = launcher.finish(WATCHDOG);
    assert!(
        out.status.success(),
        "disasm run failed:\n{}\n{}",
        out.stdout,
        out.stderr
    );
    let left = leftovers(&instance);
    assert!(left.is_empty(), "{left:?}");
    (out, reports)
}

#[test]
fn a_realtime_run_completes_and_reports_its_clock() {
    let dir = scratch("rt-complete");
    let launch = launch_file(&dir, &["--duration-s", "2", "--realtime"]);
    let (out, reports) = run_cleanly(&launch, &dir, "rt-complete");
    let sim = report(&reports, "sim");
    // The robot side steps every tick whatever the peers do.
    assert_eq!(counter(&sim, "ticks"), 2_000);
    assert_eq!(counter(&sim, "realtime"), 1);
    // Every camera tick's scene went to the render thread, which published it or, when it
    // was still busy with the one before, had it overwritten and counted.
    assert_eq!(counter(&sim, "camera_ticks"), 61);
    assert_eq!(
        counter(&sim, "frames") + counter(&sim, "dropped_frames"),
        61,
        "{sim}"
    );
    // Present whatever their values (a loaded machine may miss ticks, even brake).
    for name in [
        "deadline_misses",
        "held_commands",
        "braked",
        "overruns",
        "camera_tick_overruns",
    ] {
        counter(&sim, name);
    }
    assert!(
        out.stdout.contains("robot clock lateness"),
        "latency table lacks the clock's lateness:\n{}",
        out.stdout
    );
}

#[test]
fn a_stopped_controller_makes_the_realtime_sim_brake_and_the_run_still_ends() {
    let dir = scratch("rt-brake");
    let launch = launch_file(&dir, &["--duration-s", "4", "--realtime"]);
    let ReportedRun {
        instance,
        reports,
        launcher: run,
    } = start_reported(&launch, &dir, "rt-brake");
    let stderr = run.wait_for_stderr("starting real-time", WATCHDOG);
    let pids = started_pids(&stderr);
    let controller = pids
        .iter()
        .find(|(n, _)| n == "rt_controller")
        .map(|(_, p)| *p)
        .expect("rt_controller was started");
    // Let the set run a little first, so the controller is stopped mid-run (a pause, not a
    // bound: the assertions hold whenever the stop lands).
    std::thread::sleep(Duration::from_millis(500));
    signal(controller, libc::SIGSTOP);
    let out = run.finish(WATCHDOG);

    // The simulator ran to the end of its duration and exited cleanly...
    assert!(
        out.stdout
            .lines()
            .any(|l| l.starts_with("sim") && l.contains("exit status 0")),
        "sim did not exit cleanly:\n{}\n{}",
        out.stdout,
        out.stderr
    );
    let sim = report(&reports, "sim");
    assert_eq!(counter(&sim, "ticks"), 4_000);
    // ... having braked after 20 consecutive misses.
    assert_eq!(counter(&sim, "braked"), 1, "{sim}");
    assert!(counter(&sim, "deadline_misses") >= 20, "{sim}");
    // Before braking it held the last command on the 19 misses that came first.
    assert!(counter(&sim, "held_commands") >= 19, "{sim}");
    assert!(out.stderr.contains("braked at tick"), "{}", out.stderr);
    // The stopped controller was then stopped by the launcher, and nothing outlived the run.
    assert!(
        out.stdout
            .lines()
            .any(|l| l.starts_with("rt_controller") && l.contains("signal")),
        "{}",
        out.stdout
    );
    let all: Vec<i32> = pids.iter().map(|(_, p)| *p).collect();
    assert!(
        wait_all_gone(&all, Duration::from_secs(10)).is_empty(),
        "processes left"
    );
    assert!(
        leftovers(&instance).is_empty(),
        "{:?}",
        leftovers(&instance)
    );
}

#[test]
fn the_whole_set_runs_against_the_model_driver_and_ends_with_a_verdict() {
    let dir = scratch("rt-driver");
    // driver-realtime.toml, shortened: the same peers, the model driver as the robot side.
    let launch = launch_file_for(
        &dir,
        "robot_driver",
        &[
            "--duration-s",
            "3",
            "--peers",
            "rt_controller,perception,planner",
        ],
    );
    let (out, reports) = run_cleanly(&launch, &dir, "rt-driver");
    let driver = report(&reports, "robot_driver");
    assert_eq!(counter(&driver, "ticks"), 3_000);
    assert_eq!(counter(&driver, "realtime"), 1);
    assert_eq!(counter(&driver, "camera_ticks"), 91);
    assert_eq!(
        counter(&driver, "frames") + counter(&driver, "dropped_frames"),
        91,
        "{driver}"
    );
    // The controller followed the driver's states, perception its frames, as with the sim.
    assert!(counter(&report(&reports, "rt_controller"), "ticks") > 0);
    assert!(counter(&report(&reports, "perception"), "wrist_frames") > 0);
    // The episode's verdict: the planner's word and no bolt out of an empty cell.
    assert!(
        out.stdout.contains("episode: planner") && out.stdout.contains("0 bolt(s) out"),
        "{}",
        out.stdout
    );
}
