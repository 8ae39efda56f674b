//! `disasm trials`: the paper's Figure 6 experiment, success rate and steps against sigma,
//! many episodes per point, each the whole process set on an instance of its own.
//!
//! Trial `i` of a point runs seed `seed + i` (the same seeds at every sigma and for both
//! methods, so points and methods are compared on the same bolts, hex angles and noise) with
//! the planner's `--method`. Sigma is what the paper sweeps ([`Sweep`]): without obstacles,
//! the coarse pose's error (the `inaccurate` scenario, the simulator's `--sigma-mm`); with
//! obstacles, the obstacle's placement around the bolt (the `obstacle` scenario, the
//! simulator's `--obstacle-sigma-mm`, the pose's error held fixed). Trials run in parallel,
//! `jobs` at a time.
//! Every trial ends: the simulator's episode budget (the scenario's 40 s of sim time) bounds
//! it, and a trial that ends without the bolt out gets a [`FailureReason`].

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;
use services::{Instance, ShutdownFlag};
use shared_types::PrimitiveOutcome;

use crate::launch_file::LaunchFile;
use crate::summary;
use crate::supervisor::{ChildOutput, RunOutcome, run_set};
use crate::trials_journal::{self, Journal, RunIdentity};

/// What to run.
#[derive(Debug, Clone)]
pub struct TrialsConfig {
    /// `neurosymbolic` or `classic`.
    pub method: String,
    /// The points, mm.
    pub sigmas_mm: Vec<f64>,
    /// With obstacles (the `obstacles` column and the report's title).
    pub obstacles: bool,
    /// What sigma is.
    pub sweep: Sweep,
    /// The simulator's scenario: `inaccurate`, `obstacle` (with `--obstacles`), or any
    /// other (`pack`, a file).
    pub scenario: String,
    /// Trials per point.
    pub trials: usize,
    /// Seed of trial 0.
    pub seed: u64,
    /// Trials at a time.
    pub jobs: usize,
    /// Where `trials.csv`, `summary.json` and `report.md` go.
    pub out: PathBuf,
    /// Go on with the trials an earlier run of the same experiment left in `out`
    /// ([`crate::trials_journal`]).
    pub resume: bool,
}

/// What a point's sigma is the standard deviation of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sweep {
    /// The coarse pose's error, N(0, sigma^2) on the bolt's position (the paper's runs
    /// without obstacles; any scenario).
    Pose,
    /// The obstacle's placement, N(0, sigma^2) around the bolt, with the coarse pose's error
    /// held at `pose_sigma_mm` (the paper's runs with obstacles: 0).
    Obstacle {
        /// The coarse pose's error at every point, mm.
        pose_sigma_mm: f64,
    },
}

impl Sweep {
    /// The simulator's arguments for a point.
    fn sim_args(self, sigma_mm: f64) -> Vec<String> {
        match self {
            Sweep::Pose => vec!["--sigma-mm".into(), sigma_mm.to_string()],
            Sweep::Obstacle { pose_sigma_mm } => vec![
                "--sigma-mm".into(),
                pose_sigma_mm.to_string(),
                "--obstacle-sigma-mm".into(),
                sigma_mm.to_string(),
            ],
        }
    }

    /// The charts' x axis.
    pub fn axis_label(self) -> &'static str {
        match self {
            Sweep::Pose => "sigma of the coarse pose's error (mm)",
            Sweep::Obstacle { .. } => "sigma of the obstacle's placement around the bolt (mm)",
        }
    }

    /// What sigma is, in words.
    pub fn describe(self) -> String {
        match self {
            Sweep::Pose => "sigma: the coarse pose's error".into(),
            Sweep::Obstacle { pose_sigma_mm } => format!(
                "sigma: the obstacle's placement around the bolt; the coarse pose's error {pose_sigma_mm} mm"
            ),
        }
    }
}

/// Why a trial did not take the bolt out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// Insert never engaged the hex.
    NoEngagement,
    /// The socket cammed out while unscrewing.
    CamOut,
    /// Push left something in the clearance zone.
    ObstacleNotCleared,
    /// A primitive ran out of time.
    PrimitiveTimeout,
    /// The bolt did not break loose.
    SeizedBolt,
    /// Perception misled the primitive (Mate left a residual, or lost the head).
    PerceptionWrong,
    /// The controller's safety layer stopped the arm.
    SafetyStop,
    /// The episode's sim-time budget ran out with the planner still at work.
    Budget,
    /// A process of the set failed.
    ProcessFailed,
}

impl FailureReason {
    const ALL: [FailureReason; 9] = [
        FailureReason::NoEngagement,
        FailureReason::CamOut,
        FailureReason::ObstacleNotCleared,
        FailureReason::PrimitiveTimeout,
        FailureReason::SeizedBolt,
        FailureReason::PerceptionWrong,
        FailureReason::SafetyStop,
        FailureReason::Budget,
        FailureReason::ProcessFailed,
    ];

    /// The reason named `name` in `trials.csv`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.as_str() == name)
    }

    /// Its name in `trials.csv` and the reports.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureReason::NoEngagement => "no_engagement",
            FailureReason::CamOut => "cam_out",
            FailureReason::ObstacleNotCleared => "obstacle_not_cleared",
            FailureReason::PrimitiveTimeout => "primitive_timeout",
            FailureReason::SeizedBolt => "seized_bolt",
            FailureReason::PerceptionWrong => "perception_wrong",
            FailureReason::SafetyStop => "safety_stop",
            FailureReason::Budget => "budget",
            FailureReason::ProcessFailed => "process_failed",
        }
    }

    /// The reason a primitive's outcome (as the planner records it, by name) stands for;
    /// `None` for a success, a preempted goal or a name no outcome has.
    fn of_outcome(outcome: &str) -> Option<Self> {
        let outcome: PrimitiveOutcome =
            serde_json::from_value(serde_json::Value::String(outcome.to_owned())).ok()?;
        Some(match outcome {
            PrimitiveOutcome::Succeeded | PrimitiveOutcome::Preempted => return None,
            // Insert did not seat on the hex: it searched its turns without dropping, or the
            // spindle jammed short of the depth (the socket on a block's edge).
            PrimitiveOutcome::NoEngagement | PrimitiveOutcome::DepthNotReached => {
                FailureReason::NoEngagement
            }
            PrimitiveOutcome::CamOut => FailureReason::CamOut,
            PrimitiveOutcome::ObstacleNotCleared => FailureReason::ObstacleNotCleared,
            PrimitiveOutcome::Timeout => FailureReason::PrimitiveTimeout,
            PrimitiveOutcome::Seized => FailureReason::SeizedBolt,
            PrimitiveOutcome::ResidualTooLarge | PrimitiveOutcome::TargetNotSeen => {
                FailureReason::PerceptionWrong
            }
            PrimitiveOutcome::SafetyStop => FailureReason::SafetyStop,
            // The controller refused a goal of the planner's: a fault of the set.
            PrimitiveOutcome::InvalidGoal => FailureReason::ProcessFailed,
        })
    }
}

/// One row of `trials.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct TrialRow {
    /// `neurosymbolic` or `classic`.
    pub method: String,
    /// The point.
    pub sigma_mm: f64,
    /// With an obstacle.
    pub obstacles: bool,
    /// The episode's seed.
    pub seed: u64,
    /// The bolt came out and the planner finished.
    pub success: bool,
    /// Primitives executed.
    pub steps: usize,
    /// Why not, for a failed trial.
    pub failure_reason: Option<FailureReason>,
    /// Largest spindle torque of any Insert, Nm (0 without one).
    pub max_insert_torque_nm: f64,
    /// The episode's length on the robot's clock, s.
    pub sim_s: f64,
    /// Its wall time, s.
    pub wall_s: f64,
}

/// The result of one point: what `summary.json` holds per sigma.
#[derive(Debug, Clone, Serialize)]
pub struct PointSummary {
    /// The point.
    pub sigma_mm: f64,
    /// Trials.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// Mean steps over all trials.
    pub mean_steps: f64,
    /// Mean steps over the successful trials.
    pub mean_steps_success: f64,
    /// Largest Insert torque of any trial, Nm.
    pub max_insert_torque_nm: f64,
    /// Failed trials per reason.
    pub failures: std::collections::BTreeMap<&'static str, usize>,
}

fn launch_for(
    base: &LaunchFile,
    cfg: &TrialsConfig,
    sigma_mm: f64,
    seed: u64,
) -> Result<LaunchFile> {
    let scenario = cfg.scenario.as_str();
    let mut launch = base.clone();
    crate::launch_file::add_args(
        &mut launch,
        "sim",
        &[
            "--scenario".into(),
            scenario.into(),
            "--seed".into(),
            seed.to_string(),
        ],
    )?;
    crate::launch_file::add_args(&mut launch, "sim", &cfg.sweep.sim_args(sigma_mm))?;
    crate::launch_file::add_args(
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
    let to = failed_dir(out, row.sigma_mm, row.seed);
    if let Err(e) = std::fs::create_dir_all(&to) {
        tracing::warn!(
            "cannot keep the logs of a failed trial in {}: {e}",
            to.display()
        );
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

fn summarise(sigma_mm: f64, rows: &[&TrialRow]) -> PointSummary {
    let n = rows.len();
    let ok: Vec<_> = rows.iter().filter(|r| r.success).collect();
    let mean = |v: &mut dyn Iterator<Item = usize>, k: usize| {
        if k == 0 {
            0.0
        } else {
            v.sum::<usize>() as f64 / k as f64
        }
    };
    let mut failures = std::collections::BTreeMap::new();
    for r in rows {
        if let Some(f) = r.failure_reason {
            *failures.entry(f.as_str()).or_insert(0) += 1;
        }
    }
    PointSummary {
        sigma_mm,
        trials: n,
        successes: ok.len(),
        success_rate: if n == 0 {
            0.0
        } else {
            ok.len() as f64 / n as f64
        },
        mean_steps: mean(&mut rows.iter().map(|r| r.steps), n),
        mean_steps_success: mean(&mut ok.iter().map(|r| r.steps), ok.len()),
        max_insert_torque_nm: rows
            .iter()
            .map(|r| r.max_insert_torque_nm)
            .fold(0.0, f64::max),
        failures,
    }
}

fn report(
    cfg: &TrialsConfig,
    points: &[PointSummary],
    rows: &[TrialRow],
    wall_s: f64,
    resumed: usize,
) -> String {
    let earlier = if resumed > 0 {
        format!(
            " for the {} run now ({resumed} were run before, by a run this one resumed)",
            rows.len().saturating_sub(resumed)
        )
    } else {
        String::new()
    };
    let mut out = format!(
        "# Trials: {} on `{}`, {} obstacles\n\n{}; {} trials per point, seeds {}..{}, {} at a time, {:.0} s wall{earlier}.\n\n",
        cfg.method,
        cfg.scenario,
        if cfg.obstacles { "with" } else { "without" },
        cfg.sweep.describe(),
        cfg.trials,
        cfg.seed,
        cfg.seed + cfg.trials as u64,
        cfg.jobs,
        wall_s
    );
    out.push_str("| sigma (mm) | success | mean steps | mean steps (successes) | max Insert torque (Nm) | failures |\n");
    out.push_str("| --- | --- | --- | --- | --- | --- |\n");
    for p in points {
        let failures: Vec<String> = p.failures.iter().map(|(k, v)| format!("{k} {v}")).collect();
        out.push_str(&format!(
            "| {} | {:.1} % ({}/{}) | {:.2} | {:.2} | {:.2} | {} |\n",
            p.sigma_mm,
            100.0 * p.success_rate,
            p.successes,
            p.trials,
            p.mean_steps,
            p.mean_steps_success,
            p.max_insert_torque_nm,
            if failures.is_empty() {
                "none".into()
            } else {
                failures.join(", ")
            }
        ));
    }
    let failed: Vec<&TrialRow> = rows.iter().filter(|r| !r.success).collect();
    if !failed.is_empty() {
        out.push_str(
            "\nFailed trials, each reproduced by its command (the processes' logs and reports \
             of each are in `failed/sigma<S>-seed<N>/`):\n\n",
        );
        let scenario = &cfg.scenario;
        for r in failed.iter().take(MAX_LISTED_FAILURES) {
            out.push_str(&format!(
                "- sigma {} mm, seed {}: {} after {} steps: \
                 `disasm run --scenario {scenario} --seed {} {} --method {}`\n",
                r.sigma_mm,
                r.seed,
                r.failure_reason.map_or("?", FailureReason::as_str),
                r.steps,
                r.seed,
                cfg.sweep.sim_args(r.sigma_mm).join(" "),
                r.method
            ));
        }
        if failed.len() > MAX_LISTED_FAILURES {
            let more = failed.len() - MAX_LISTED_FAILURES;
            out.push_str(&format!("- and {more} more (trials.csv has them all)\n"));
        }
    }
    out
}

/// Failed trials the report lists with their command.
const MAX_LISTED_FAILURES: usize = 20;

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

/// The success-rate and mean-steps charts of `series` (a line each), into `dir` as
/// `{prefix}success.png` and `{prefix}steps.png`; the markdown line that names them, or
/// says why there are none.
pub fn draw_charts(
    dir: &Path,
    prefix: &str,
    titles: [&str; 2],
    sweep: Sweep,
    series: &[(String, &[PointSummary])],
) -> String {
    let line = |f: fn(&PointSummary) -> f64| -> Vec<crate::plot::Series> {
        series
            .iter()
            .map(|(label, points)| crate::plot::Series {
                label: label.clone(),
                points: points.iter().map(|p| (p.sigma_mm, f(p))).collect(),
            })
            .collect()
    };
    let max_steps = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|p| p.mean_steps))
        .fold(5.0, f64::max);
    let charts = [
        (
            format!("{prefix}success.png"),
            crate::plot::Chart {
                title: titles[0].into(),
                x_label: sweep.axis_label().into(),
                y_label: "success rate (%)".into(),
                y_range: 0.0..105.0,
                series: line(|p| 100.0 * p.success_rate),
            },
        ),
        (
            format!("{prefix}steps.png"),
            crate::plot::Chart {
                title: titles[1].into(),
                x_label: sweep.axis_label().into(),
                y_label: "mean steps".into(),
                y_range: 0.0..(max_steps + 1.0).ceil(),
                series: line(|p| p.mean_steps),
            },
        ),
    ];
    let mut names = Vec::new();
    for (name, chart) in &charts {
        if let Err(e) = crate::plot::draw(&dir.join(name), chart) {
            return format!("Charts not drawn: {e}.\n");
        }
        names.push(format!("`{name}`"));
    }
    format!("Charts: {}.\n", names.join(", "))
}

/// Runs every trial of `cfg` on `base`, writes `trials.csv`, `summary.json`, `report.md` and
/// the charts `success.png` and `steps.png` into `cfg.out`, and returns what they hold.
pub fn run(base: &LaunchFile, cfg: &TrialsConfig, stop: &ShutdownFlag) -> Result<TrialsOutcome> {
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    let all: Vec<(f64, u64)> = cfg
        .sigmas_mm
        .iter()
        .flat_map(|&s| (0..cfg.trials).map(move |i| (s, cfg.seed + i as u64)))
        .collect();
    let (journal, mut earlier) = Journal::open(&cfg.out, &RunIdentity::of(base, cfg)?, cfg.resume)?;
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
             resume with the same --sigma-mm and at least as many --trials",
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
    if rows.len() < all.len() {
        anyhow::bail!(
            "stopped after {} of {} trials; the finished ones are in {} (--resume goes on with them)",
            rows.len(),
            all.len(),
            path.display()
        );
    }
    let wall_s = t0.elapsed().as_secs_f64();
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
    let summary = serde_json::json!({
        "method": cfg.method, "obstacles": cfg.obstacles, "sigma": cfg.sweep.describe(),
        "trials": cfg.trials, "resumed_trials": resumed,
        "seed": cfg.seed, "jobs": cfg.jobs, "wall_s": wall_s, "points": points,
    });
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_primitives_name_the_reason_and_unknown_outcomes_do_not() {
        assert_eq!(
            FailureReason::of_outcome("NoEngagement"),
            Some(FailureReason::NoEngagement)
        );
        assert_eq!(
            FailureReason::of_outcome("ResidualTooLarge"),
            Some(FailureReason::PerceptionWrong)
        );
        // Jammed short of the depth: the socket did not seat either.
        assert_eq!(
            FailureReason::of_outcome("DepthNotReached"),
            Some(FailureReason::NoEngagement)
        );
        assert_eq!(FailureReason::of_outcome("Succeeded"), None);
        assert_eq!(FailureReason::of_outcome("Preempted"), None);
        assert_eq!(FailureReason::of_outcome("NoSuchOutcome"), None);
        // Every failure an Insert, Mate, Push or Disassemble can report has a reason.
        for o in PrimitiveOutcome::ALL {
            let name = serde_json::to_value(o).unwrap();
            let reason = FailureReason::of_outcome(name.as_str().unwrap());
            let benign = matches!(o, PrimitiveOutcome::Succeeded | PrimitiveOutcome::Preempted);
            assert_eq!(reason.is_none(), benign, "{o:?}");
        }
    }

    #[test]
    fn a_point_counts_its_successes_steps_and_reasons() {
        let row = |success: bool, steps: usize, reason| TrialRow {
            method: "classic".into(),
            sigma_mm: 2.0,
            obstacles: false,
            seed: 0,
            success,
            steps,
            failure_reason: reason,
            max_insert_torque_nm: if success { 4.9 } else { 3.0 },
            sim_s: 1.0,
            wall_s: 1.0,
        };
        let rows = [
            row(true, 3, None),
            row(true, 4, None),
            row(false, 5, Some(FailureReason::NoEngagement)),
            row(false, 5, Some(FailureReason::NoEngagement)),
        ];
        let p = summarise(2.0, &rows.iter().collect::<Vec<_>>());
        assert_eq!((p.trials, p.successes), (4, 2));
        assert!((p.success_rate - 0.5).abs() < 1e-12);
        assert!((p.mean_steps - 4.25).abs() < 1e-12);
        assert!((p.mean_steps_success - 3.5).abs() < 1e-12);
        assert_eq!(p.failures.get("no_engagement"), Some(&2));
        assert!((p.max_insert_torque_nm - 4.9).abs() < 1e-12);
    }
}
