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
    }
    for file in ["summary.json", "report.md"] {
        assert!(out.join(file).is_file(), "{method}: no {file}");
    }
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
