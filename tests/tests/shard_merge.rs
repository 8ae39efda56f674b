//! A sweep cut into parts (`--shard I/N`) and joined again (`disasm merge`) is the sweep one
//! machine runs: every trial a real episode, the merged rows those of the whole run but for
//! their wall times, the same points in `summary.json` and the same table in `report.md`;
//! for `trials` and for `figure6`.

use std::path::Path;
use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(300);

fn disasm(dir: &Path, name: &str, args: &[&str]) -> Finished {
    let done = start(&bin("disasm"), args, dir, name).finish(WATCHDOG);
    assert!(done.status.success(), "{name}:\n{}", done.stderr);
    done
}

/// A `trials.csv`'s rows without their wall time (the last column).
fn rows_but_wall(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(rest, _)| rest).to_owned())
        .collect()
}

/// The figures of a `summary.json`'s points.
fn points(summary: &Path) -> serde_json::Value {
    let text =
        std::fs::read_to_string(summary).unwrap_or_else(|e| panic!("{}: {e}", summary.display()));
    let v: serde_json::Value = serde_json::from_str(&text).expect("summary.json is JSON");
    v["points"].clone()
}

/// A report's table and failed trials, the lines that do not hold times.
fn table(report: &Path) -> Vec<String> {
    std::fs::read_to_string(report)
        .unwrap_or_else(|e| panic!("{}: {e}", report.display()))
        .lines()
        .filter(|l| l.starts_with('|') || l.starts_with("- sigma"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn trials_run_in_two_parts_merge_into_the_rows_of_one_run() {
    let dir = scratch("shard-trials");
    // The sweep's command into `out`, with `extra` options.
    let sweep_args = |out: &Path, extra: &[&str]| -> Vec<String> {
        let mut args: Vec<String> = [
            "trials",
            "--method",
            "classic",
            "--sigma-mm",
            "0,5",
            "--trials",
            "3",
            "--seed",
            "10",
            "--jobs",
            "2",
            "--out",
        ]
        .map(String::from)
        .into();
        args.push(out.to_str().expect("utf-8 path").to_owned());
        args.extend(extra.iter().map(|a| (*a).to_owned()));
        args
    };
    let sweep = |out: &str, extra: &[&str]| {
        let args = sweep_args(&dir.join(out), extra);
        disasm(
            &dir,
            out,
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
        )
    };
    sweep("whole", &[]);
    let part = sweep("part1", &["--shard", "1/2"]);
    assert!(
        part.stdout.contains("part 1/2 of the sweep"),
        "{}",
        part.stdout
    );
    sweep("part2", &["--shard", "2/2"]);
    // A part holds its seeds at every point: 10 and 12, then 11.
    let seeds = |part: &str| -> Vec<String> {
        rows_but_wall(&dir.join(part).join("trials.csv"))[1..]
            .iter()
            .map(|r| r.split(',').nth(3).unwrap_or("").to_owned())
            .collect()
    };
    assert_eq!(seeds("part1"), ["10", "12", "10", "12"]);
    assert_eq!(seeds("part2"), ["11", "11"]);

    let merged = dir.join("merged");
    let path = |p: &Path| p.to_str().expect("utf-8 path").to_owned();
    let (part1, part2) = (path(&dir.join("part1")), path(&dir.join("part2")));
    disasm(&dir, "merge", &["merge", &path(&merged), &part2, &part1]);
    assert_eq!(
        rows_but_wall(&merged.join("trials.csv")),
        rows_but_wall(&dir.join("whole/trials.csv"))
    );
    assert_eq!(
        points(&merged.join("summary.json")),
        points(&dir.join("whole/summary.json"))
    );
    assert_eq!(
        table(&merged.join("report.md")),
        table(&dir.join("whole/report.md"))
    );
    // The classic method misses at 5 mm: its kept logs come along.
    assert!(merged.join("failed/sigma5-seed11/sim.log").is_file());

    // A part missing: refused, the seeds named, nothing written.
    let run = start(
        &bin("disasm"),
        &["merge", &path(&dir.join("half")), &part1],
        &dir,
        "merge-half",
    )
    .finish(WATCHDOG);
    assert!(!run.status.success());
    assert!(
        run.stderr.contains("missing at sigma 0 mm: seeds 11")
            && run.stderr.contains("parts not given: 2/2"),
        "{}",
        run.stderr
    );
    assert!(!dir.join("half/trials.csv").exists());
    // A resumed part must be the same part.
    let again = sweep_args(&dir.join("part1"), &["--resume", "--shard", "2/2"]);
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    let run = start(&bin("disasm"), &again, &dir, "resume-other-part").finish(WATCHDOG);
    assert!(!run.status.success());
    assert!(
        run.stderr.contains("shard: '1/2' then, '2/2' now"),
        "{}",
        run.stderr
    );
}

#[test]
fn figure6_run_in_two_parts_merges_into_the_figure_of_one_run() {
    let dir = scratch("shard-figure6");
    let figure = |out: &str, extra: &[&str]| {
        let path = dir.join(out);
        let mut args = vec![
            "figure6",
            "--sigma-mm",
            "5",
            "--trials",
            "2",
            "--seed",
            "10",
            "--jobs",
            "2",
            "--out",
        ];
        let path = path.to_str().expect("utf-8 path").to_owned();
        args.push(&path);
        args.extend_from_slice(extra);
        disasm(&dir, out, &args);
    };
    figure("whole", &[]);
    figure("part1", &["--shard", "1/2"]);
    figure("part2", &["--shard", "2/2"]);
    let merged = dir.join("merged");
    disasm(
        &dir,
        "merge",
        &[
            "merge",
            merged.to_str().expect("utf-8"),
            dir.join("part1").to_str().expect("utf-8"),
            dir.join("part2").to_str().expect("utf-8"),
        ],
    );
    assert_eq!(
        rows_but_wall(&merged.join("trials.csv")),
        rows_but_wall(&dir.join("whole/trials.csv"))
    );
    assert_eq!(rows_but_wall(&merged.join("trials.csv")).len(), 1 + 8);
    assert_eq!(
        table(&merged.join("report.md")),
        table(&dir.join("whole/report.md"))
    );
    for config in ["neurosymbolic", "classic-obstacles"] {
        assert_eq!(
            points(&merged.join(config).join("summary.json")),
            points(&dir.join("whole").join(config).join("summary.json")),
            "{config}"
        );
    }
    let text = std::fs::read_to_string(merged.join("report.md")).expect("report.md");
    for chart in ["no_obstacles_success.png", "obstacles_steps.png"] {
        if !text.contains("Charts not drawn") {
            assert!(merged.join(chart).is_file(), "{chart}");
        }
    }
}
