//! `disasm chaos` through the whole set: each trial a real episode with one fault, judged
//! against its written-down outcome, a row in the CSV per finished trial, and the report's
//! table. The first two faults of a campaign kill the simulator and the controller.

use std::time::Duration;

use system_tests::*;

#[test]
fn a_short_campaign_names_each_fault_and_finds_nothing_unsafe() {
    let dir = scratch("chaos");
    let out = dir.join("out");
    let run = start(
        &bin("disasm"),
        &[
            "chaos",
            "--trials",
            "2",
            "--seed",
            "3",
            "--out",
            out.to_str().expect("utf-8 path"),
        ],
        &dir,
        "chaos",
    );
    let done = run.finish(Duration::from_secs(300));
    assert!(done.status.success(), "{}\n{}", done.stdout, done.stderr);
    let csv = std::fs::read_to_string(out.join("chaos.csv")).expect("chaos.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(
        rows[0].contains("kill -9 sim") && rows[0].contains("SIGKILL"),
        "{csv}"
    );
    assert!(rows[1].contains("kill -9 rt_controller"), "{csv}");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        report.contains("2 as expected, 0 not, 0 unsafe"),
        "{report}"
    );
    assert!(
        report.contains("| kill -9 sim | lock-step | 1 |"),
        "{report}"
    );
}
