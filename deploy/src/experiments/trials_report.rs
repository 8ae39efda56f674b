//! What the rows of a run of trials add up to: each point's [`PointSummary`] (the figures
//! of `summary.json`), the markdown report with every failed trial's command, and the
//! success-rate and steps charts.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::experiments::plot;
use crate::experiments::trial_row::{FailureReason, Sweep, TrialRow, TrialsConfig};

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
    pub failures: BTreeMap<&'static str, usize>,
}

/// The figures of one point from its rows.
pub fn summarise(sigma_mm: f64, rows: &[&TrialRow]) -> PointSummary {
    let n = rows.len();
    let ok: Vec<_> = rows.iter().filter(|r| r.success).collect();
    let mean = |v: &mut dyn Iterator<Item = usize>, k: usize| {
        if k == 0 {
            0.0
        } else {
            v.sum::<usize>() as f64 / k as f64
        }
    };
    let mut failures = BTreeMap::new();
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

/// The markdown report of a run: the table of the points, then every failed trial (up to
/// [`MAX_LISTED_FAILURES`]) with the command that reproduces it; `resumed` of `rows` were
/// run by an earlier run.
pub fn report(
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
    let part = if cfg.shard.is_whole() {
        String::new()
    } else {
        let first = cfg.seed + cfg.shard.index() as u64 - 1;
        let step = cfg.shard.count() as u64;
        format!(
            " This is part {} of the sweep (`--shard`): seeds {first}, {}, {}, ... of every \
             point; `disasm merge` joins the parts.",
            cfg.shard,
            first + step,
            first + 2 * step,
        )
    };
    let mut out = format!(
        "# Trials: {} on `{}`, {} obstacles\n\n{}; {} trials per point, seeds {}..{}, {} at a time, {:.0} s wall{earlier}.{part}\n\n",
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
pub const MAX_LISTED_FAILURES: usize = 20;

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
    let line = |f: fn(&PointSummary) -> f64| -> Vec<plot::Series> {
        series
            .iter()
            .map(|(label, points)| plot::Series {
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
            plot::Chart {
                title: titles[0].into(),
                x_label: sweep.axis_label().into(),
                y_label: "success rate (%)".into(),
                y_range: 0.0..105.0,
                series: line(|p| 100.0 * p.success_rate),
            },
        ),
        (
            format!("{prefix}steps.png"),
            plot::Chart {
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
        if let Err(e) = plot::draw(&dir.join(name), chart) {
            return format!("Charts not drawn: {e}.\n");
        }
        names.push(format!("`{name}`"));
    }
    format!("Charts: {}.\n", names.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn the_figures_of_a_run_written_before_are_those_it_reported() {
        // A run's trials.csv, and the summary.json and report.md the build that wrote it
        // computed from that file (on --resume, every trial done).
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/trials-classic");
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        let rows =
            crate::experiments::trials_csv::parse(&dir.join("trials.csv"), &read("trials.csv"))
                .unwrap();
        let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
        let sigmas = [0.0, 0.5, 5.0];
        let points: Vec<PointSummary> = sigmas
            .iter()
            .map(|&s| {
                summarise(
                    s,
                    &rows.iter().filter(|r| r.sigma_mm == s).collect::<Vec<_>>(),
                )
            })
            .collect();
        assert_eq!(serde_json::to_value(&points).unwrap(), summary["points"]);
        let cfg = TrialsConfig {
            method: "classic".into(),
            sigmas_mm: sigmas.to_vec(),
            obstacles: false,
            sweep: Sweep::Pose,
            scenario: "inaccurate".into(),
            trials: 2,
            seed: 10,
            jobs: 2,
            out: dir.clone(),
            resume: true,
            shard: crate::experiments::shard::Shard::WHOLE,
        };
        let table = |text: &str| -> Vec<String> {
            text.lines()
                .filter(|l| l.starts_with('|') || l.starts_with("- sigma"))
                .map(str::to_owned)
                .collect()
        };
        let now = report(&cfg, &points, &rows, 0.0, rows.len());
        assert_eq!(table(&now), table(&read("report.md")));
        assert_eq!(table(&now).len(), 7);
    }
}
