//! `disasm merge OUT DIR...`: the parts of a sweep run with `--shard I/N` (on the nodes of a
//! cluster, say) joined into one run: the `trials.csv`, `summary.json`, `report.md` and
//! charts one machine would have written for the whole sweep, every row as that machine's
//! but for its wall time.
//!
//! A merge is a union that refuses what is not one sweep: parts of another experiment (the
//! method, scenario, first seed, or the build: process binaries, models and files the launch
//! file names; see [`RunIdentity`]), of another sweep (points, trials per point, number of
//! parts), and a union with a trial missing or run by two parts, each named by its point and
//! seed. Parts of `disasm trials` merge into a run of trials, parts of `disasm figure6` into
//! the figure (each configuration's directory merged as a run of trials).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use crate::experiments::figure6::{self, FigureConfig};
use crate::experiments::run_identity::{RunIdentity, RunRecord, SweepPoints};
use crate::experiments::shard::Shard;
use crate::experiments::trial_row::{TrialRow, TrialsConfig};
use crate::experiments::trials::{self, TrialsOutcome};
use crate::experiments::trials_csv;
use crate::experiments::trials_journal::{self, key};

/// The options of `disasm merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Where the merged run goes (created; refused if it holds a run already).
    out: PathBuf,
    /// The parts: each the --out directory of a `disasm trials` or `disasm figure6` run
    /// with --shard I/N, every part of the sweep once.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
}

/// `disasm merge`: joins the parts and prints the merged report.
pub fn command(args: &MergeArgs) -> Result<ExitCode> {
    let figure = args
        .parts
        .iter()
        .map(|p| is_figure(p))
        .collect::<Result<Vec<bool>>>()?;
    let report = if figure.iter().all(|&f| f) {
        merge_figure(&args.out, &args.parts)?
    } else if figure.iter().all(|&f| !f) {
        merge_trials(&args.out, &args.parts)?.outcome.report
    } else {
        bail!(
            "the parts mix runs of `disasm trials` and of `disasm figure6`: {} is the figure, {} is not",
            args.parts[figure.iter().position(|&f| f).unwrap_or(0)].display(),
            args.parts[figure.iter().position(|&f| !f).unwrap_or(0)].display()
        );
    };
    println!("{report}");
    println!(
        "merged {} parts into {}",
        args.parts.len(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Whether `dir` is a part of `disasm figure6` (its configurations in directories of their
/// own) rather than of `disasm trials` (a `run.json` of its own).
fn is_figure(dir: &Path) -> Result<bool> {
    if dir.join("run.json").is_file() {
        return Ok(false);
    }
    let (_, _, first) = figure6::configurations()
        .next()
        .context("the figure has no configuration")?;
    if dir.join(first).join("run.json").is_file() {
        return Ok(true);
    }
    bail!(
        "{}: not the --out of a run of `disasm trials` or `disasm figure6` (no run.json in it \
         or in its configurations' directories)",
        dir.display()
    )
}

/// One part as its directory holds it.
struct Part {
    dir: PathBuf,
    identity: RunIdentity,
    points: SweepPoints,
    rows: Vec<TrialRow>,
    /// From its `summary.json`, absent for a part that stopped before its end (whose missing
    /// trials the merge then names).
    wall_s: f64,
    jobs: usize,
    resumed: usize,
}

fn read_part(dir: &Path) -> Result<Part> {
    let path = dir.join("run.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let record: RunRecord =
        serde_json::from_str(&text).with_context(|| format!("reading {}", path.display()))?;
    let Some(points) = record.points else {
        bail!(
            "{}: holds no sweep points (written before runs kept them), so which trials the \
             whole run has is not known: run the part again",
            path.display()
        );
    };
    let path = dir.join("trials.csv");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let rows = trials_csv::parse(&path, &text)?;
    let path = dir.join("summary.json");
    let (wall_s, jobs, resumed) = match std::fs::read_to_string(&path) {
        Ok(text) => {
            let v: serde_json::Value = serde_json::from_str(&text)
                .with_context(|| format!("reading {}", path.display()))?;
            let number = |field: &str| {
                v[field].as_f64().with_context(|| {
                    format!(
                        "{}: field '{field}' is missing or no number",
                        path.display()
                    )
                })
            };
            (
                number("wall_s")?,
                number("jobs")? as usize,
                number("resumed_trials")? as usize,
            )
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (0.0, 0, 0),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    Ok(Part {
        dir: dir.to_owned(),
        identity: record.identity,
        points,
        rows,
        wall_s,
        jobs,
        resumed,
    })
}

/// A merged run of trials: its configuration, what it gave, and its wall time (the longest
/// part's: the parts ran side by side).
pub struct Merged {
    /// The whole sweep's configuration, as one machine would have run it.
    pub config: TrialsConfig,
    /// Its rows, points and report, as written.
    pub outcome: TrialsOutcome,
    /// The longest part's wall time, s.
    pub wall_s: f64,
}

/// Merges parts of `disasm trials` into `out`.
pub fn merge_trials(out: &Path, dirs: &[PathBuf]) -> Result<Merged> {
    let parts = dirs
        .iter()
        .map(|d| read_part(d))
        .collect::<Result<Vec<_>>>()?;
    let Some(first) = parts.first() else {
        bail!("no parts to merge");
    };
    let count = first.identity.shard.count();
    for p in &parts[1..] {
        let (mut a, mut b) = (first.identity.clone(), p.identity.clone());
        a.shard = Shard::WHOLE;
        b.shard = Shard::WHOLE;
        if let Some(diff) = a.difference(&b) {
            bail!(
                "{} and {} are not parts of one experiment ({diff}; 'then' is the first part)",
                first.dir.display(),
                p.dir.display(),
            );
        }
        if let Some(diff) = sweep_difference(&first.points, &p.points) {
            bail!(
                "{} is a part of another sweep than {} ({diff})",
                p.dir.display(),
                first.dir.display()
            );
        }
        if p.identity.shard.count() != count {
            bail!(
                "{} is part {} and {} part {}: parts of one cut of the sweep only",
                p.dir.display(),
                p.identity.shard,
                first.dir.display(),
                first.identity.shard
            );
        }
    }
    let identity = &first.identity;
    let points = &first.points;
    let config = TrialsConfig {
        method: identity.method.clone(),
        sigmas_mm: points.sigmas_mm.clone(),
        obstacles: identity.obstacles,
        sweep: points.sweep(),
        scenario: identity.scenario.clone(),
        trials: points.trials,
        seed: identity.seed,
        jobs: parts.iter().map(|p| p.jobs).sum::<usize>().max(1),
        out: out.to_owned(),
        resume: false,
        shard: Shard::WHOLE,
    };
    let rows = union(&config, &parts)?;

    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    if out.join("trials.csv").exists() {
        bail!(
            "{} holds a run already: merge into a new directory",
            out.display()
        );
    }
    let record = RunRecord {
        identity: RunIdentity {
            shard: Shard::WHOLE,
            ..identity.clone()
        },
        points: Some(points.clone()),
    };
    let path = out.join("run.json");
    std::fs::write(&path, serde_json::to_string_pretty(&record)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    trials_journal::write_csv(&out.join("trials.csv"), &rows)?;
    for p in &parts {
        keep_failed(&p.dir, out);
    }
    let wall_s = parts.iter().map(|p| p.wall_s).fold(0.0, f64::max);
    let resumed = parts.iter().map(|p| p.resumed).sum();
    let outcome = trials::write_results(&config, rows, wall_s, resumed)?;
    Ok(Merged {
        config,
        outcome,
        wall_s,
    })
}

/// Where two parts' sweeps differ, if they do.
fn sweep_difference(a: &SweepPoints, b: &SweepPoints) -> Option<String> {
    let bits = |p: &SweepPoints| p.sigmas_mm.iter().map(|s| s.to_bits()).collect::<Vec<_>>();
    if bits(a) != bits(b) {
        return Some(format!(
            "sigmas {:?} mm then, {:?} mm now",
            a.sigmas_mm, b.sigmas_mm
        ));
    }
    if a.trials != b.trials {
        return Some(format!(
            "{} trials per point then, {} now",
            a.trials, b.trials
        ));
    }
    if a.pose_sigma_mm.map(f64::to_bits) != b.pose_sigma_mm.map(f64::to_bits) {
        return Some(format!(
            "the pose's error {:?} mm then, {:?} mm now",
            a.pose_sigma_mm, b.pose_sigma_mm
        ));
    }
    None
}

/// The rows of every trial of `config`'s sweep, in the order of the points and seeds, taken
/// from the parts; refused, with each trial named, when one is missing, run by two parts,
/// or not of the sweep at all.
fn union(config: &TrialsConfig, parts: &[Part]) -> Result<Vec<TrialRow>> {
    let mut by_trial: BTreeMap<(u64, u64), Vec<(usize, &TrialRow)>> = BTreeMap::new();
    for (k, p) in parts.iter().enumerate() {
        for row in &p.rows {
            by_trial
                .entry(key(row.sigma_mm, row.seed))
                .or_default()
                .push((k, row));
        }
    }
    let all = trials::trials_of(config);
    let mut problems = String::new();
    let mut missing: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    for &(s, seed) in &all {
        if !by_trial.contains_key(&key(s, seed)) {
            missing.entry(s.to_bits()).or_default().push(seed);
        }
    }
    for (s, seeds) in &missing {
        let _ = writeln!(
            problems,
            "- missing at sigma {} mm: seeds {}",
            f64::from_bits(*s),
            list(seeds)
        );
    }
    let asked: std::collections::HashSet<_> = all.iter().map(|&(s, seed)| key(s, seed)).collect();
    for ((s, seed), runs) in &by_trial {
        let dirs: Vec<String> = runs
            .iter()
            .map(|(k, _)| parts[*k].dir.display().to_string())
            .collect();
        if !asked.contains(&(*s, *seed)) {
            let _ = writeln!(
                problems,
                "- not of the sweep: sigma {} mm, seed {seed}, in {}",
                f64::from_bits(*s),
                dirs.join(", ")
            );
        } else if runs.len() > 1 {
            let _ = writeln!(
                problems,
                "- doubled at sigma {} mm: seed {seed}, in {}",
                f64::from_bits(*s),
                dirs.join(" and ")
            );
        }
    }
    let count = parts.first().map_or(1, |p| p.identity.shard.count());
    let given: std::collections::HashSet<usize> =
        parts.iter().map(|p| p.identity.shard.index()).collect();
    let absent: Vec<String> = (1..=count)
        .filter(|i| !given.contains(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !problems.is_empty() {
        let absent = if absent.is_empty() {
            String::new()
        } else {
            format!(" (parts not given: {})", absent.join(", "))
        };
        bail!(
            "the parts are not the whole sweep once{absent}; nothing was written:\n{}",
            problems.trim_end()
        );
    }
    Ok(all
        .iter()
        .filter_map(|&(s, seed)| {
            by_trial
                .get(&key(s, seed))
                .and_then(|runs| runs.first())
                .map(|(_, row)| (*row).clone())
        })
        .collect())
}

/// Seeds as a short list: the first few, then how many more.
fn list(seeds: &[u64]) -> String {
    const SHOWN: usize = 12;
    let mut text: Vec<String> = seeds.iter().take(SHOWN).map(u64::to_string).collect();
    if seeds.len() > SHOWN {
        text.push(format!("and {} more", seeds.len() - SHOWN));
    }
    text.join(", ")
}

/// Copies a part's kept failed trials (`failed/<trial>/`) into the merged run's.
fn keep_failed(part: &Path, out: &Path) {
    let Ok(entries) = std::fs::read_dir(part.join("failed")) else {
        return;
    };
    for dir in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if let Some(name) = dir.file_name() {
            trials::keep_logs(&dir, &out.join("failed").join(name));
        }
    }
}

/// Merges parts of `disasm figure6` into `out`: each configuration as a run of trials, then
/// the figure's table, charts and files. Returns the report.
pub fn merge_figure(out: &Path, dirs: &[PathBuf]) -> Result<String> {
    let mut results = Vec::new();
    let mut wall_s = 0.0;
    let mut config = None;
    for (obstacles, method, dir) in figure6::configurations() {
        let parts: Vec<PathBuf> = dirs.iter().map(|d| d.join(&dir)).collect();
        let merged = merge_trials(&out.join(&dir), &parts)
            .with_context(|| format!("merging the figure's {dir}"))?;
        wall_s += merged.wall_s;
        config.get_or_insert_with(|| merged.config.clone());
        results.push((obstacles, method, merged.outcome));
    }
    let Some(c) = config else {
        bail!("the figure has no configuration");
    };
    let figure = FigureConfig {
        sigmas_mm: c.sigmas_mm,
        trials: c.trials,
        seed: c.seed,
        jobs: c.jobs,
        out: out.to_owned(),
        resume: false,
        shard: Shard::WHOLE,
    };
    figure6::write_figure(&figure, &results, wall_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A part of a classic sweep at sigma 0 and 5 mm, 4 trials a point from seed 10, cut
    /// in two: written as a run of trials writes it.
    fn write_part(dir: &Path, shard: &str, seeds: &[u64], method: &str) {
        std::fs::create_dir_all(dir).unwrap();
        let record = RunRecord {
            identity: RunIdentity {
                method: method.into(),
                obstacles: false,
                sweep: "sigma: the coarse pose's error".into(),
                scenario: "inaccurate".into(),
                seed: 10,
                shard: shard.parse().unwrap(),
                build: "0badf00d".into(),
            },
            points: Some(SweepPoints {
                sigmas_mm: vec![0.0, 5.0],
                trials: 4,
                pose_sigma_mm: None,
            }),
        };
        std::fs::write(
            dir.join("run.json"),
            serde_json::to_string(&record).unwrap(),
        )
        .unwrap();
        let rows: Vec<TrialRow> = [0.0, 5.0]
            .iter()
            .flat_map(|&s| {
                seeds.iter().map(move |&seed| TrialRow {
                    method: method.into(),
                    sigma_mm: s,
                    seed,
                    success: s == 0.0,
                    steps: 3,
                    sim_s: 8.0 + seed as f64,
                    wall_s: 1.0,
                    ..TrialRow::default()
                })
            })
            .collect();
        trials_journal::write_csv(&dir.join("trials.csv"), &rows).unwrap();
        std::fs::write(
            dir.join("summary.json"),
            r#"{"wall_s": 3.0, "jobs": 1, "resumed_trials": 0}"#,
        )
        .unwrap();
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("deploy-merge-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn two_parts_merge_into_every_trial_in_the_order_of_one_run() {
        let dir = scratch("whole");
        write_part(&dir.join("b"), "2/2", &[11, 13], "classic");
        write_part(&dir.join("a"), "1/2", &[10, 12], "classic");
        let merged = merge_trials(&dir.join("out"), &[dir.join("b"), dir.join("a")]).unwrap();
        let order: Vec<(f64, u64)> = merged
            .outcome
            .rows
            .iter()
            .map(|r| (r.sigma_mm, r.seed))
            .collect();
        let expected: Vec<(f64, u64)> = [0.0, 5.0]
            .iter()
            .flat_map(|&s| (10..14).map(move |seed| (s, seed)))
            .collect();
        assert_eq!(order, expected);
        assert_eq!(merged.config.jobs, 2);
        assert_eq!(merged.outcome.points[0].successes, 4);
        let record: RunRecord =
            serde_json::from_str(&std::fs::read_to_string(dir.join("out/run.json")).unwrap())
                .unwrap();
        assert!(record.identity.shard.is_whole());
        for f in ["trials.csv", "summary.json", "report.md"] {
            assert!(dir.join("out").join(f).is_file(), "{f}");
        }
        let again = merge_trials(&dir.join("out"), &[dir.join("a"), dir.join("b")]);
        assert!(
            again
                .err()
                .unwrap()
                .to_string()
                .contains("holds a run already"),
            "a merge does not overwrite"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn missing_and_doubled_trials_are_named_by_seed_and_nothing_is_written() {
        let dir = scratch("holes");
        write_part(&dir.join("a"), "1/2", &[10, 12], "classic");
        write_part(&dir.join("a-again"), "1/2", &[10, 12], "classic");
        write_part(&dir.join("b-cut-short"), "2/2", &[11], "classic");
        let e = merge_trials(
            &dir.join("out"),
            &[dir.join("a"), dir.join("a-again"), dir.join("b-cut-short")],
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("- missing at sigma 0 mm: seeds 13"), "{e}");
        assert!(e.contains("- missing at sigma 5 mm: seeds 13"), "{e}");
        assert!(e.contains("- doubled at sigma 5 mm: seed 12, in "), "{e}");
        assert!(!dir.join("out").exists(), "nothing written");
        let e = merge_trials(&dir.join("out"), &[dir.join("a")])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("(parts not given: 2/2)"), "{e}");
        assert!(e.contains("seeds 11, 13"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn parts_of_other_experiments_or_sweeps_are_refused_by_field() {
        let dir = scratch("other");
        write_part(&dir.join("a"), "1/2", &[10, 12], "classic");
        write_part(&dir.join("b"), "2/2", &[11, 13], "neurosymbolic");
        let e = merge_trials(&dir.join("out"), &[dir.join("a"), dir.join("b")])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("not parts of one experiment (method: 'classic' then"),
            "{e}"
        );
        write_part(&dir.join("c"), "2/3", &[11, 14], "classic");
        let e = merge_trials(&dir.join("out"), &[dir.join("a"), dir.join("c")])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is part 2/3 and"), "{e}");
        write_part(&dir.join("d"), "2/2", &[11, 13], "classic");
        let path = dir.join("d/run.json");
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("\"trials\":4", "\"trials\":5")).unwrap();
        let e = merge_trials(&dir.join("out"), &[dir.join("a"), dir.join("d")])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("another sweep") && e.contains("4 trials per point then, 5"),
            "{e}"
        );
        let e = command(&MergeArgs {
            out: dir.join("out"),
            parts: vec![dir.join("a"), dir.join("nowhere")],
        })
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("nowhere: not the --out of a run"), "{e}");
        assert!(!dir.join("out").exists(), "nothing written");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
