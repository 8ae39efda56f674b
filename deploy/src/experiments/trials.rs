//! `disasm trials`: the paper's Figure 6 experiment, success rate and steps against sigma,
//! many episodes per point, each the whole process set on an instance of its own.
//!
//! Trial `i` of a point runs seed `seed + i` (the same seeds at every sigma and for both
//! methods, so points and methods are compared on the same bolts, hex angles and noise) with
//! the planner's `--method`. Sigma is what the paper sweeps ([`Sweep`](crate::experiments::trial_row::Sweep)): without obstacles,
//! the coarse pose's error (the `inaccurate` scenario, the simulator's `--sigma-mm`); with
//! obstacles, the obstacle's placement around the bolt (the `obstacle` scenario, the
//! simulator's `--obstacle-sigma-mm`, the pose's error held fixed). Trials run in parallel,
//! `jobs` at a time.
//! Every trial ends: the simulator's episode budget (the scenario's 40 s of sim time) bounds
//! it, and a trial that ends without the bolt out gets a [`FailureReason`]. The types of a run, its rows, journal and report are the
//! modules beside this one.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use services::{Instance, ShutdownFlag};

use crate::experiments::run_identity::RunRecord;
use crate::experiments::trial_row::{FailureReason, TrialRow, TrialsConfig};
use crate::experiments::trials_journal::{self, Journal};
use crate::experiments::trials_report::{PointSummary, draw_charts, report, summarise};
use crate::launch::launch_file::{LaunchFile, add_args};
use crate::launch::summary;
use crate::launch::supervisor::{ChildOutput, RunOutcome, run_set};

/// What a run of trials gave.
#[derive(Debug, Clone)]
pub struct TrialsOutcome {
    /// One per trial, in the order of the points and seeds.
    pub rows: Vec<TrialRow>,
    /// One per sigma, in the order given.
    pub points: Vec<PointSummary>,
    /// The markdown report.
    pub report: String,
}

fn launch_for(
    base: &LaunchFile,
    cfg: &TrialsConfig,
    sigma_mm: f64,
    seed: u64,
) -> Result<LaunchFile> {
    let scenario = cfg.scenario.as_str();
    let mut launch = base.clone();
    add_args(
        &mut launch,
        "sim",
        &[
            "--scenario".into(),
            scenario.into(),
            "--seed".into(),
            seed.to_string(),
        ],
    )?;
    add_args(&mut launch, "sim", &cfg.sweep.sim_args(sigma_mm))?;
    add_args(
        &mut launch,
        "planner",
        &["--method".into(), cfg.method.clone()],
    )?;
    Ok(launch)
}

/// Runs one trial on its own instance.
fn run_trial(
    launch: &LaunchFile,
    cfg: &TrialsConfig,
    sigma_mm: f64,
    seed: u64,
    index: usize,
    stop: &ShutdownFlag,
) -> Result<TrialRow> {
    let name = format!("trial-{}-{index}", std::process::id());
    let instance = Instance::new(&name)?;
    let dir = std::env::temp_dir().join(format!("disasm-{name}"));
    let t0 = Instant::now();
    let result = run_set(launch, &instance, &dir, stop, ChildOutput::Files);
    let keep = |row: &TrialRow| {
        // A failed trial keeps its processes' logs and reports; a successful one leaves
        // nothing.
        if !row.success && !stop.is_requested() {
            keep_failed(&dir, &cfg.out, row);
        }
        let _ = std::fs::remove_dir_all(&dir);
    };
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&dir);
            return Err(e.into());
        }
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let episode = summary::episode(&result.reports, &result.robot_side);
    let mut row = TrialRow {
        method: cfg.method.clone(),
        sigma_mm,
        obstacles: cfg.obstacles,
        seed,
        success: false,
        steps: 0,
        failure_reason: Some(FailureReason::ProcessFailed),
        max_insert_torque_nm: 0.0,
        sim_s: 0.0,
        wall_s,
    };
    let (Some(e), RunOutcome::Completed) = (episode, &result.outcome) else {
        keep(&row);
        return Ok(row);
    };
    row.steps = e.steps.len();
    row.sim_s = e.sim_s;
    row.max_insert_torque_nm = e
        .steps
        .iter()
        .filter(|s| s["primitive"] == "Insert")
        .filter_map(|s| s["max_spindle_torque_nm"].as_f64())
        .fold(0.0, f64::max);
    // Every bolt of the task out (the planner is done only then), as the simulator saw it.
    row.success = e.bolts_out >= 1 && e.planner == "done" && e.bolts_not_removed.is_empty();
    row.failure_reason = if row.success {
        None
    } else {
        // The last failed primitive says why; without one the budget ran out.
        Some(
            e.steps
                .iter()
                .rev()
                .filter_map(|s| s["outcome"].as_str().and_then(FailureReason::of_outcome))
                .next()
                .unwrap_or(FailureReason::Budget),
        )
    };
    keep(&row);
    Ok(row)
}

/// Where a failed trial's logs and reports are kept: `out/failed/sigma<S>-seed<N>/`.
pub fn failed_dir(out: &Path, sigma_mm: f64, seed: u64) -> PathBuf {
    out.join("failed")
        .join(format!("sigma{sigma_mm}-seed{seed}"))
}

/// Copies the files of a failed trial's run directory (`<process>.log`, `<process>.json`)
/// to [`failed_dir`]; a file that cannot be copied is skipped with a warning, not fatal.
fn keep_failed(run_dir: &Path, out: &Path, row: &TrialRow) {
    keep_logs(run_dir, &failed_dir(out, row.sigma_mm, row.seed));
}

/// Copies the files of a run directory to `to` (created); best effort: what cannot be
/// copied is a warning, not fatal. Trials and fault campaigns keep their odd runs with it.
pub(crate) fn keep_logs(run_dir: &Path, to: &Path) {
    if let Err(e) = std::fs::create_dir_all(to) {
        tracing::warn!("cannot keep a run's logs in {}: {e}", to.display());
        return;
    }
    let Ok(entries) = std::fs::read_dir(run_dir) else {
        return;
    };
    for f in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if let Some(name) = f.file_name()
            && let Err(e) = std::fs::copy(&f, to.join(name))
        {
            tracing::warn!("cannot keep {}: {e}", f.display());
        }
    }
}

/// Runs every trial of `cfg` on `base`, writes `trials.csv`, `summary.json`, `report.md` and
/// the charts `success.png` and `steps.png` into `cfg.out`, and returns what they hold.
pub fn run(base: &LaunchFile, cfg: &TrialsConfig, stop: &ShutdownFlag) -> Result<TrialsOutcome> {
    // Every point's set would run, or nothing starts (and nothing is written).
    let first_of_each_point = cfg
        .sigmas_mm
        .iter()
        .map(|&s| launch_for(base, cfg, s, cfg.seed))
        .collect::<Result<Vec<_>>>()?;
    crate::launch::preflight::check_sets(&first_of_each_point)?;
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    let all = trials_of(cfg);
    let (journal, mut earlier) = Journal::open(&cfg.out, &RunRecord::of(base, cfg)?, cfg.resume)?;
    let asked: std::collections::HashSet<_> = all
        .iter()
        .map(|&(s, seed)| trials_journal::key(s, seed))
        .collect();
    if let Some(extra) = earlier
        .values()
        .find(|r| !asked.contains(&trials_journal::key(r.sigma_mm, r.seed)))
    {
        anyhow::bail!(
            "{}: the earlier run has a trial this one does not ask for (sigma {} mm, seed {}): \
             resume with the same --sigma-mm, --shard and at least as many --trials",
            cfg.out.join("trials.csv").display(),
            extra.sigma_mm,
            extra.seed
        );
    }
    // Every earlier trial is one this run asks for.
    let resumed = earlier.len();
    if resumed > 0 {
        eprintln!(
            "trials: {resumed} of {} done by an earlier run, {} to go",
            all.len(),
            all.len() - resumed
        );
    }
    let work = all
        .iter()
        .filter(|(s, seed)| !earlier.contains_key(&trials_journal::key(*s, *seed)))
        .map(|&(s, seed)| Ok((s, seed, launch_for(base, cfg, s, seed)?)))
        .collect::<Result<Vec<_>>>()?;
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<(Journal, Vec<Option<Result<TrialRow>>>)> =
        Mutex::new((journal, (0..work.len()).map(|_| None).collect()));
    let t0 = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..cfg.jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= work.len() || stop.is_requested() {
                        break;
                    }
                    let (sigma, seed, launch) = &work[k];
                    let row = run_trial(launch, cfg, *sigma, *seed, k, stop);
                    if stop.is_requested() {
                        // Cut short by the stop: not a result.
                        break;
                    }
                    if let Ok(mut guard) = rows.lock() {
                        let (journal, rows) = &mut *guard;
                        // A trial that is not on disk is not done: its error ends the run.
                        let row = row.and_then(|r| journal.append(&r).map(|()| r));
                        rows[k] = Some(row);
                    }
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(n, work.len(), t0.elapsed().as_secs_f64());
                }
            });
        }
    });
    eprintln!();
    let (_journal, new_rows) = rows
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a trial worker panicked"))?;
    for (k, row) in new_rows.into_iter().enumerate() {
        if let Some(row) = row {
            let row = row?;
            earlier.insert(trials_journal::key(work[k].0, work[k].1), row);
        }
    }
    // Every finished trial, in the order of the points and seeds.
    let rows: Vec<TrialRow> = all
        .iter()
        .filter_map(|(s, seed)| earlier.remove(&trials_journal::key(*s, *seed)))
        .collect();
    let path = cfg.out.join("trials.csv");
    trials_journal::write_csv(&path, &rows)?;
    // The rows as the file holds them (torques and times to three decimals) are what the
    // figures are of, so a resumed run, a merge of parts (`disasm merge`) and a run in one go
    // sum up the same numbers.
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let rows = crate::experiments::trials_csv::parse(&path, &text)?;
    if rows.len() < all.len() {
        anyhow::bail!(
            "stopped after {} of {} trials; the finished ones are in {} (--resume goes on with them)",
            rows.len(),
            all.len(),
            path.display()
        );
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let outcome = write_results(cfg, rows, wall_s, resumed)?;
    let failed_to_run = outcome
        .rows
        .iter()
        .filter(|r| r.failure_reason == Some(FailureReason::ProcessFailed))
        .count();
    if !outcome.rows.is_empty() && failed_to_run == outcome.rows.len() {
        anyhow::bail!(
            "every one of the {} trials failed to run (process_failed): nothing was measured; \
             each trial's logs are in {}",
            outcome.rows.len(),
            cfg.out.join("failed").display()
        );
    }
    Ok(outcome)
}

/// The trials of `cfg`'s part of its sweep, as (sigma, seed), in the order of the points and
/// seeds: trial `i` of a point runs seed `seed + i`.
pub fn trials_of(cfg: &TrialsConfig) -> Vec<(f64, u64)> {
    cfg.sigmas_mm
        .iter()
        .flat_map(|&s| {
            (0..cfg.trials as u64)
                .filter(|&i| cfg.shard.takes(i))
                .map(move |i| (s, cfg.seed + i))
        })
        .collect()
}

/// Writes what the finished `rows` of `cfg` add up to into `cfg.out`: `summary.json`,
/// `report.md` and the charts `success.png` and `steps.png` (`trials.csv` is the journal's).
/// A run of trials ends with it, and so does a merge of parts (`disasm merge`), so both
/// write the same files from the same rows.
pub fn write_results(
    cfg: &TrialsConfig,
    rows: Vec<TrialRow>,
    wall_s: f64,
    resumed: usize,
) -> Result<TrialsOutcome> {
    let points: Vec<PointSummary> = cfg
        .sigmas_mm
        .iter()
        .map(|&s| {
            summarise(
                s,
                &rows.iter().filter(|r| r.sigma_mm == s).collect::<Vec<_>>(),
            )
        })
        .collect();
    let mut summary = serde_json::json!({
        "method": cfg.method, "obstacles": cfg.obstacles, "sigma": cfg.sweep.describe(),
        "trials": cfg.trials, "resumed_trials": resumed,
        "seed": cfg.seed, "jobs": cfg.jobs, "wall_s": wall_s, "points": points,
    });
    if !cfg.shard.is_whole() {
        summary["shard"] = serde_json::json!(cfg.shard.to_string());
    }
    let path = cfg.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;
    let mut text = report(cfg, &points, &rows, wall_s, resumed);
    let obstacles = if cfg.obstacles { "with" } else { "without" };
    text.push('\n');
    text.push_str(&draw_charts(
        &cfg.out,
        "",
        [
            &format!("Success rate, {obstacles} obstacles"),
            &format!("Mean steps, {obstacles} obstacles"),
        ],
        cfg.sweep,
        &[(cfg.method.clone(), &points)],
    ));
    let path = cfg.out.join("report.md");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    Ok(TrialsOutcome {
        rows,
        points,
        report: text,
    })
}

/// One line on stderr, rewritten in place: trials done, of how many, and the time left.
fn progress(done: usize, total: usize, elapsed_s: f64) {
    let width = 30;
    let filled = width * done / total.max(1);
    let eta = elapsed_s / done.max(1) as f64 * (total - done) as f64;
    let mut err = std::io::stderr().lock();
    let _ = write!(
        err,
        "\rtrials [{}{}] {done}/{total}, {elapsed_s:.0} s, about {eta:.0} s left ",
        "#".repeat(filled),
        "-".repeat(width - filled)
    );
    let _ = err.flush();
}
