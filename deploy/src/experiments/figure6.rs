//! `disasm figure6`: the paper's Figure 6 (a) to (d) from one command. Both methods, without
//! and with obstacles (sigma the obstacle's placement), the same seeds at every point; one
//! table, four charts and all the trials in one CSV.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use services::ShutdownFlag;

use crate::experiments::shard::Shard;
use crate::experiments::trial_row::{Sweep, TrialsConfig};
use crate::experiments::trials::{self, TrialsOutcome};
use crate::experiments::trials_journal;
use crate::experiments::trials_report::{PointSummary, draw_charts};
use crate::launch::launch_file::LaunchFile;

/// What to run: every configuration gets these points, trials, seeds and jobs.
#[derive(Debug, Clone)]
pub struct FigureConfig {
    /// The points, mm.
    pub sigmas_mm: Vec<f64>,
    /// Trials per point.
    pub trials: usize,
    /// Seed of trial 0.
    pub seed: u64,
    /// Trials at a time.
    pub jobs: usize,
    /// Where everything goes; each configuration's own output in a directory of it.
    pub out: PathBuf,
    /// Go on with the trials a stopped run left in each configuration's directory.
    pub resume: bool,
    /// The part of every configuration's sweep to run.
    pub shard: Shard,
}

/// What sigma is in each half of the figure: the paper's runs with obstacles place the
/// obstacle at N(0, sigma^2) around the bolt, the pose known.
fn sweep(obstacles: bool) -> Sweep {
    if obstacles {
        Sweep::Obstacle { pose_sigma_mm: 0.0 }
    } else {
        Sweep::Pose
    }
}

/// The methods, in the order of the table's columns.
const METHODS: [&str; 2] = ["neurosymbolic", "classic"];

/// The four configurations, in the order of the table's columns: (obstacles, method, the
/// directory of its own output).
pub fn configurations() -> impl Iterator<Item = (bool, &'static str, String)> {
    [false, true].into_iter().flat_map(|obstacles| {
        METHODS.into_iter().map(move |method| {
            let dir = if obstacles {
                format!("{method}-obstacles")
            } else {
                method.to_string()
            };
            (obstacles, method, dir)
        })
    })
}

/// Runs the four configurations and writes `trials.csv`, `summary.json`, `report.md` and
/// the charts into `cfg.out`; returns the report.
pub fn run(base: &LaunchFile, cfg: &FigureConfig, stop: &ShutdownFlag) -> Result<String> {
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    let t0 = Instant::now();
    let mut results: Vec<(bool, &str, TrialsOutcome)> = Vec::new();
    for (obstacles, method, dir) in configurations() {
        eprintln!(
            "figure6: {method}, {} obstacles",
            if obstacles { "with" } else { "without" }
        );
        let outcome = trials::run(
            base,
            &TrialsConfig {
                method: method.into(),
                sigmas_mm: cfg.sigmas_mm.clone(),
                obstacles,
                sweep: sweep(obstacles),
                scenario: if obstacles { "obstacle" } else { "inaccurate" }.into(),
                trials: cfg.trials,
                seed: cfg.seed,
                jobs: cfg.jobs,
                out: cfg.out.join(dir),
                resume: cfg.resume,
                shard: cfg.shard,
            },
            stop,
        )?;
        results.push((obstacles, method, outcome));
    }
    write_figure(cfg, &results, t0.elapsed().as_secs_f64())
}

/// Writes what the four configurations' `results` add up to into `cfg.out`: every trial in
/// `trials.csv`, `summary.json`, the table in `report.md` and the charts; returns the report.
/// A run of the figure ends with it, and so does a merge of its parts.
pub fn write_figure(
    cfg: &FigureConfig,
    results: &[(bool, &str, TrialsOutcome)],
    wall_s: f64,
) -> Result<String> {
    let rows: Vec<_> = results
        .iter()
        .flat_map(|(_, _, o)| o.rows.iter().cloned())
        .collect();
    trials_journal::write_csv(&cfg.out.join("trials.csv"), &rows)?;
    let summary: Vec<_> = results
        .iter()
        .map(|(obstacles, method, o)| {
            serde_json::json!({"method": method, "obstacles": obstacles, "points": o.points})
        })
        .collect();
    let path = cfg.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("writing {}", path.display()))?;

    let mut text = table(cfg, results, wall_s);
    for (obstacles, prefix, panels) in [
        (false, "no_obstacles_", "(a) and (c)"),
        (true, "obstacles_", "(b) and (d)"),
    ] {
        let series: Vec<(String, &[PointSummary])> = results
            .iter()
            .filter(|(o, _, _)| *o == obstacles)
            .map(|(_, m, o)| (m.to_string(), o.points.as_slice()))
            .collect();
        let with = if obstacles { "with" } else { "without" };
        let _ = write!(text, "Figure 6 {panels}, {with} obstacles. ");
        text.push_str(&draw_charts(
            &cfg.out,
            prefix,
            [
                &format!("Success rate, {with} obstacles"),
                &format!("Mean steps, {with} obstacles"),
            ],
            sweep(obstacles),
            &series,
        ));
    }
    text.push_str(
        "\nEach configuration's own `trials.csv`, `summary.json`, `report.md` (with every \
         failed trial and the command that reproduces it) and charts are in its directory: \
         `neurosymbolic/`, `classic/`, `neurosymbolic-obstacles/`, `classic-obstacles/`.\n",
    );
    let path = cfg.out.join("report.md");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    Ok(text)
}

/// The report's table: a row per sigma, success and mean steps of each configuration.
fn table(cfg: &FigureConfig, results: &[(bool, &str, TrialsOutcome)], wall_s: f64) -> String {
    let trials: usize = results.iter().map(|(_, _, o)| o.rows.len()).sum();
    let max_torque = results
        .iter()
        .flat_map(|(_, _, o)| o.points.iter().map(|p| p.max_insert_torque_nm))
        .fold(0.0, f64::max);
    let mut out = format!(
        "# Figure 6: success rate and steps against sigma\n\n\
         Without obstacles sigma is the coarse pose's error (N(0, sigma^2) on the bolt's \
         position); with obstacles it is the obstacle's placement around the bolt, the pose \
         known, as in the paper. \
         {} trials per point, seeds {}..{} at every point and for both methods, {} at a time; \
         {trials} trials in {:.0} s wall. Largest Insert torque of any trial: {max_torque:.2} Nm.\n\n",
        cfg.trials,
        cfg.seed,
        cfg.seed + cfg.trials as u64,
        cfg.jobs,
        wall_s,
    );
    out.push_str("| sigma (mm) |");
    for (obstacles, method, _) in results {
        let with = if *obstacles {
            "obstacles"
        } else {
            "no obstacles"
        };
        let _ = write!(out, " {method}, {with}: success (steps) |");
    }
    out.push_str("\n| --- |");
    out.push_str(&" --- |".repeat(results.len()));
    out.push('\n');
    for (i, sigma) in cfg.sigmas_mm.iter().enumerate() {
        let _ = write!(out, "| {sigma} |");
        for (_, _, o) in results {
            match o.points.get(i) {
                Some(p) => {
                    let _ = write!(
                        out,
                        " {:.1} % ({:.2}) |",
                        100.0 * p.success_rate,
                        p.mean_steps
                    );
                }
                None => out.push_str(" |"),
            }
        }
        out.push('\n');
    }
    out.push('\n');
    out
}
