//! `disasm trials` through the whole set: every trial a real episode on its own instance,
//! one CSV row each with the columns the report needs, and the methods telling apart where
//! the physics says they must: at sigma 5 mm the classic baseline misses the hex, the
//! neurosymbolic executive mates first and takes the bolt out.

use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(300);

fn trials(method: &str, dir: &std::path::Path) -> Vec<Vec<String>> {
    let out = dir.join(method);
    let run = start(
        &bin("disasm"),
        &[
            "trials",
            "--method",
            method,
            "--sigma-mm",
            "0,5",
            "--trials",
            "2",
            "--seed",
            "10",
            "--jobs",
            "2",
            "--out",
            out.to_str().expect("utf-8 path"),
        ],
        dir,
        method,
    );
    let done = run.finish(WATCHDOG);
    assert!(done.status.success(), "{method}:\n{}", done.stderr);
    assert!(done.stdout.contains("| sigma (mm) |"), "{}", done.stdout);
    if method == "classic" {
        // Every failure with the command that reproduces it.
        assert!(
            done.stdout.contains(
                "`disasm run --scenario inaccurate --seed 10 --sigma-mm 5 --method classic`"
            ),
            "{}",
            done.stdout
        );
        // With its processes' logs and reports; the processes' logs are not on the terminal.
        let kept = out.join("failed/sigma5-seed10");
        for file in ["planner.log", "sim.log", "planner.json"] {
            assert!(kept.join(file).is_file(), "no {file} in {}", kept.display());
        }
        assert!(!out.join("failed/sigma0-seed10").exists());
    }
    assert!(!done.stderr.contains("planner |"), "{}", done.stderr);
    for file in ["summary.json", "report.md"] {
        assert!(out.join(file).is_file(), "{method}: no {file}");
    }
    charts_as_reported(&out, &["success.png", "steps.png"]);
    let csv = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "method,sigma_mm,obstacles,seed,success,steps,failure_reason,max_insert_torque_nm,sim_s,wall_s"
        )
    );
    lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

/// The report says which charts it drew, and those are PNG files; on a machine without a
/// font it says why there are none.
fn charts_as_reported(dir: &std::path::Path, names: &[&str]) {
    let report = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    if report.contains("Charts not drawn: ") {
        assert!(report.contains("font"), "{report}");
        // CI installs the font (.ci/run): there a chart not drawn is a failure.
        assert!(std::env::var_os("CI").is_none(), "{report}");
        return;
    }
    for name in names {
        assert!(report.contains(&format!("`{name}`")), "{report}");
        let png = std::fs::read(dir.join(name)).unwrap_or_default();
        assert!(png.starts_with(b"\x89PNG"), "{name} is not a PNG");
    }
}

#[test]
fn figure6_runs_both_methods_with_and_without_obstacles_into_one_table() {
    let dir = scratch("figure6");
    let out = dir.join("fig");
    let run = start(
        &bin("disasm"),
        &[
            "figure6",
            "--sigma-mm",
            "0,5",
            "--trials",
            "1",
            "--seed",
            "10",
            "--jobs",
            "2",
            "--out",
            out.to_str().expect("utf-8 path"),
        ],
        &dir,
        "figure6",
    );
    let done = run.finish(WATCHDOG);
    assert!(done.status.success(), "{}", done.stderr);
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let rows: Vec<Vec<&str>> = report
        .lines()
        .filter(|l| l.starts_with("| 0 |") || l.starts_with("| 5 |"))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    // | sigma | ns | classic | ns obstacles | classic obstacles |
    assert_eq!(rows.len(), 2, "{report}");
    assert!(rows[0][2].starts_with("100.0 %"), "{report}");
    assert!(rows[1][2].starts_with("100.0 %"), "{report}");
    assert!(rows[1][3].starts_with("0.0 %"), "{report}");
    // With obstacles sigma places the obstacle, the pose known: the block lies on or by the
    // bolt and the neurosymbolic method pushes it away first, the paper's Approach, Push,
    // Insert, Disassemble.
    assert!(rows[0][4].starts_with("100.0 % (4.00)"), "{report}");
    let csv = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv");
    assert_eq!(csv.lines().count(), 1 + 8, "{csv}");
    for config in [
        "neurosymbolic",
        "classic",
        "neurosymbolic-obstacles",
        "classic-obstacles",
    ] {
        assert!(out.join(config).join("trials.csv").is_file(), "{config}");
    }
    charts_as_reported(
        &out,
        &[
            "no_obstacles_success.png",
            "no_obstacles_steps.png",
            "obstacles_success.png",
            "obstacles_steps.png",
        ],
    );
}

#[test]
fn trials_write_one_row_per_episode_and_the_methods_differ_where_the_pose_is_off() {
    let dir = scratch("trials");
    let neuro = trials("neurosymbolic", &dir);
    let classic = trials("classic", &dir);
    for rows in [&neuro, &classic] {
        assert_eq!(rows.len(), 4, "{rows:?}");
        for r in rows.iter() {
            assert_eq!(r.len(), 10, "{r:?}");
            let torque: f64 = r[7].parse().expect("torque");
            assert!(torque <= 5.0 + 1e-9, "Insert torque {torque} Nm: {r:?}");
            // A failed trial has a reason, a successful one none.
            assert_eq!(r[4] == "true", r[6].is_empty(), "{r:?}");
        }
    }
    // Seeds 10 and 11 at both points, in order.
    let seeds: Vec<&str> = neuro.iter().map(|r| r[3].as_str()).collect();
    assert_eq!(seeds, ["10", "11", "10", "11"]);
    assert!(neuro.iter().all(|r| r[4] == "true"), "{neuro:?}");
    // Exact coarse pose: the classic baseline succeeds too; 5 mm off it never engages.
    assert!(classic[..2].iter().all(|r| r[4] == "true"), "{classic:?}");
    assert!(
        classic[2..]
            .iter()
            .all(|r| r[4] == "false" && r[6] == "no_engagement"),
        "{classic:?}"
    );
    // The executive mated before inserting where the pose was off.
    assert!(
        neuro[2..]
            .iter()
            .all(|r| r[5].parse::<usize>().unwrap_or(0) >= 4),
        "{neuro:?}"
    );
}

#[test]
fn trials_stopped_by_sigint_keep_the_finished_ones() {
    let dir = scratch("trials_stopped");
    let out = dir.join("stopped");
    let run = start(
        &bin("disasm"),
        &[
            "trials",
            "--sigma-mm",
            "0",
            "--trials",
            "40",
            "--seed",
            "10",
            "--jobs",
            "2",
            "--out",
            out.to_str().expect("utf-8 path"),
        ],
        &dir,
        "stopped",
    );
    // The progress line counts finished trials: stop once three are in.
    run.wait_for_stderr(" 3/40,", WATCHDOG);
    signal(run.child.id() as i32, libc::SIGINT);
    let done = run.finish(WATCHDOG);
    assert!(!done.status.success(), "a stopped sweep is not a success");
    assert!(
        done.stderr.contains("stopped after") && done.stderr.contains("trials.csv"),
        "{}",
        done.stderr
    );
    let csv = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv kept");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!((3..40).contains(&rows.len()), "{csv}");
    // Every kept row is a finished episode, not one cut short by the stop.
    for r in &rows {
        assert!(r.contains(",true,3,"), "{r}");
    }

    // Run again: not over the kept trials, nor on them with another experiment.
    let again = |name: &str, extra: &[&str]| {
        let mut args = vec!["trials", "--sigma-mm", "0", "--seed", "10", "--jobs", "2"];
        args.extend_from_slice(&["--out", out.to_str().expect("utf-8 path")]);
        args.extend_from_slice(extra);
        start(&bin("disasm"), &args, &dir, name).finish(WATCHDOG)
    };
    let refused = again("not-resumed", &["--trials", "40"]);
    assert!(!refused.status.success());
    assert!(refused.stderr.contains("--resume"), "{}", refused.stderr);
    let refused = again(
        "other-method",
        &["--trials", "40", "--resume", "--method", "classic"],
    );
    assert!(!refused.status.success());
    assert!(
        refused.stderr.contains("another experiment (method"),
        "{}",
        refused.stderr
    );
    // --resume runs only the missing trials (those the stop cut short, and one more) and
    // keeps the finished ones as they were.
    let seeds: Vec<u64> = rows
        .iter()
        .map(|r| {
            r.split(',')
                .nth(3)
                .and_then(|s| s.parse().ok())
                .expect("seed")
        })
        .collect();
    let trials = seeds.iter().max().expect("rows") - 10 + 2;
    let resumed = again("resumed", &["--trials", &trials.to_string(), "--resume"]);
    assert!(resumed.status.success(), "{}", resumed.stderr);
    assert!(
        resumed.stderr.contains(&format!(
            "{} of {trials} done by an earlier run",
            rows.len()
        )),
        "{}",
        resumed.stderr
    );
    let csv = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv");
    let all: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(all.len() as u64, trials, "{csv}");
    for (i, r) in all.iter().enumerate() {
        assert!(
            r.starts_with(&format!("neurosymbolic,0,false,{},true,3,", 10 + i)),
            "{r}"
        );
    }
    for r in &rows {
        assert!(all.contains(r), "{r} was run again or changed");
    }
}

#[test]
fn a_series_that_cannot_run_is_refused_before_its_first_trial() {
    let dir = scratch("trials-refused");
    let out = dir.join("out");
    let out_arg = out.to_str().expect("utf-8 path");
    // A misspelt scenario: refused at once, naming the process and the scenario.
    let run = start(
        &bin("disasm"),
        &[
            "trials",
            "--scenario",
            "pack-rael",
            "--trials",
            "400",
            "--out",
            out_arg,
        ],
        &dir,
        "misspelt",
    );
    let done = run.finish(Duration::from_secs(60));
    assert!(!done.status.success(), "{}", done.stderr);
    assert!(
        done.stderr.contains("process 'sim'")
            && done.stderr.contains("unknown scenario 'pack-rael'"),
        "{}",
        done.stderr
    );
    assert!(
        !out.exists(),
        "nothing is written for a series that cannot run"
    );
    // A planner option the planner does not know, through the launch file.
    let launch = dir.join("bad-method.toml");
    std::fs::write(
        &launch,
        "[run]\nends_with = \"sim\"\n\n[[process]]\nname = \"sim\"\nargs = [\"--peers\", \"rt_controller,perception,planner\"]\n\n[[process]]\nname = \"rt_controller\"\nargs = []\n\n[[process]]\nname = \"perception\"\nargs = []\n\n[[process]]\nname = \"planner\"\nargs = [\"--search\", \"fast\"]\n",
    )
    .expect("launch file");
    let run = start(
        &bin("disasm"),
        &[
            "trials",
            "--trials",
            "3",
            "--sigma-mm",
            "0",
            "--launch",
            launch.to_str().expect("utf-8 path"),
            "--out",
            out_arg,
        ],
        &dir,
        "bad-option",
    );
    let done = run.finish(Duration::from_secs(60));
    assert!(!done.status.success(), "{}", done.stderr);
    assert!(
        done.stderr.contains("process 'planner'") && done.stderr.contains("--search"),
        "{}",
        done.stderr
    );
}

#[test]
fn a_series_in_which_every_trial_failed_to_run_exits_non_zero() {
    let dir = scratch("trials-all-failed");
    let out = dir.join("out");
    // Every trial's robot side fails after its 50th tick: the set checks out, the trials do
    // not run to an end.
    let launch = dir.join("failing.toml");
    std::fs::write(
        &launch,
        "[run]\nends_with = \"sim\"\n\n[[process]]\nname = \"sim\"\nargs = [\"--peers\", \"rt_controller,perception,planner\", \"--realtime\", \"--fail-at-tick\", \"50\"]\n\n[[process]]\nname = \"rt_controller\"\nargs = []\n\n[[process]]\nname = \"perception\"\nargs = []\n\n[[process]]\nname = \"planner\"\nargs = []\n",
    )
    .expect("launch file");
    let run = start(
        &bin("disasm"),
        &[
            "trials",
            "--trials",
            "2",
            "--sigma-mm",
            "0",
            "--jobs",
            "2",
            "--launch",
            launch.to_str().expect("utf-8 path"),
            "--out",
            out.to_str().expect("utf-8 path"),
        ],
        &dir,
        "all-failed",
    );
    let done = run.finish(WATCHDOG);
    assert!(!done.status.success(), "{}", done.stderr);
    assert!(
        done.stderr
            .contains("every one of the 2 trials failed to run"),
        "{}",
        done.stderr
    );
    // What was measured is kept all the same: one row per trial.
    let csv = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv");
    assert_eq!(
        csv.lines().filter(|l| l.contains("process_failed")).count(),
        2,
        "{csv}"
    );
}
