//! `disasm rt-check` runs cyclictest and then the real-time set, and prints both figures.
//! Here cyclictest is a stand-in script that prints a histogram, so the test needs no
//! rt-tests package, and the set runs without real-time settings for two seconds. Nothing
//! about latency is asserted: only that both figures and the loop's counters are printed.

use std::os::unix::fs::PermissionsExt;
use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(120);

#[test]
fn rt_check_prints_cyclictests_and_the_loops_lateness_with_its_counters() {
    let dir = scratch("rt-check");
    let launch = launch_file(&dir, &["--duration-s", "30", "--realtime"]);
    let fake = dir.join("cyclictest");
    let seen = dir.join("cyclictest.args");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\necho \"$@\" > '{}'\n\
             printf '# Histogram\\n000030 001900\\n000077 000080\\n000300 000020\\n\
             # Total: 000002000\\n# Max Latencies: 00345\\n# Histogram Overflows: 00000\\n'\n",
            seen.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let run = start(
        &bin("disasm"),
        &[
            "rt-check",
            "--launch",
            launch.to_str().unwrap(),
            "--duration-s",
            "2",
            "--cyclictest",
            fake.to_str().unwrap(),
        ],
        &dir,
        "rt-check",
    );
    let out = run.finish(WATCHDOG);
    assert!(out.status.success(), "{}\n{}", out.stdout, out.stderr);
    // cyclictest ran as long as the set, with a histogram, leaving the C-states alone.
    let args = std::fs::read_to_string(&seen).unwrap();
    assert!(
        args.contains("-l 2000") && args.contains("-h 20000") && args.contains("--laptop"),
        "{args}"
    );
    let line = |start: &str| {
        out.stdout
            .lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no line '{start}...':\n{}", out.stdout))
            .to_owned()
    };
    let ct: Vec<String> = line("cyclictest ")
        .split_whitespace()
        .map(str::to_owned)
        .collect();
    assert_eq!(ct[1..], ["2000", "30.0", "77.0", "345.0"], "{ct:?}");
    // The set's own line, from 2000 ticks (2001 wake-ups with tick 0's).
    let sim = line("sim (robot clock lateness)");
    assert!(sim.contains(" 2001 "), "{sim}");
    assert!(line("p99 ratio").contains("goal: at most 1.5"));
    let overruns = line("overruns");
    assert!(
        overruns.contains("right after a camera tick") && overruns.ends_with("cyclictest's: 0"),
        "{overruns}"
    );
    assert!(line("camera ticks ").starts_with("camera ticks 61,"));
    assert!(line("cpu: ").len() > "cpu: ".len());
}

#[test]
fn rt_check_says_when_cyclictest_is_missing_before_running_anything() {
    let dir = scratch("rt-check-missing");
    let run = start(
        &bin("disasm"),
        &[
            "rt-check",
            "--cyclictest",
            "/no/such/dir/cyclictest",
            "--duration-s",
            "1",
        ],
        &dir,
        "rt-check",
    );
    let out = run.finish(WATCHDOG);
    assert_eq!(out.status.code(), Some(2), "{}", out.stderr);
    assert!(
        out.stderr.contains("cyclictest not found") && out.stderr.contains("rt-tests"),
        "{}",
        out.stderr
    );
    assert!(!out.stdout.contains("running cyclictest"), "{}", out.stdout);
}
