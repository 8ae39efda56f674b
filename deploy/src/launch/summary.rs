//! What a run did, for people (a table) and for tools (JSON): the episode as the planner and
//! the robot side report it, each process's end, and the latency of every hop. The
//! percentiles are the processes' own (HDR histograms, `services::LatencyHistogram`); this
//! module only orders and prints them.

use std::fmt::Write as _;

use serde::Serialize;
use services::machine::Machine;
use services::{LatencySummary, ProcessReport};

use crate::launch::supervisor::{RunOutcome, RunResult};

/// The hops of the set in the order data flows, then the round trips. Histograms a process
/// reports under other names follow these.
pub const HOP_ORDER: [&str; 6] = [
    "state->controller",
    "command->sim",
    "tick round trip",
    "camera tick round trip",
    "frame->perception",
    "belief->planner",
];

/// The profile of one run, as written by `disasm run --profile FILE`.
#[derive(Debug, Serialize)]
pub struct RunProfile<'a> {
    /// The instance the set ran as.
    pub instance: &'a str,
    /// The launch file.
    pub launch: &'a str,
    /// `completed`, `stopped`, or `failed: ...`.
    pub outcome: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The machine it ran on.
    pub machine: &'a Machine,
    /// Latency histograms of every hop, in flow order.
    pub latency: Vec<LatencySummary>,
    /// Each process's own report.
    pub processes: &'a [ProcessReport],
}

impl<'a> RunProfile<'a> {
    /// The profile of `result`, the run of `launch` (its source) as `instance` on `machine`.
    pub fn of(
        instance: &'a str,
        launch: &'a str,
        result: &'a RunResult,
        machine: &'a Machine,
    ) -> Self {
        Self {
            instance,
            launch,
            outcome: outcome_text(&result.outcome),
            wall_s: result.wall.as_secs_f64(),
            machine,
            latency: hops(&result.reports),
            processes: &result.reports,
        }
    }

    /// Writes it to `path` as JSON.
    pub fn write(&self, path: &std::path::Path) -> anyhow::Result<()> {
        use anyhow::Context as _;
        std::fs::write(path, serde_json::to_string_pretty(self)?)
            .with_context(|| format!("writing {}", path.display()))
    }
}

/// Every latency histogram of the run, in flow order.
pub fn hops(reports: &[ProcessReport]) -> Vec<LatencySummary> {
    let mut all: Vec<LatencySummary> = reports
        .iter()
        .flat_map(|r| r.latency.iter().cloned())
        .collect();
    all.sort_by_key(|h| {
        HOP_ORDER
            .iter()
            .position(|n| *n == h.name)
            .unwrap_or(HOP_ORDER.len())
    });
    all
}

/// The outcome in words.
pub fn outcome_text(outcome: &RunOutcome) -> String {
    match outcome {
        RunOutcome::Completed => "completed".to_owned(),
        RunOutcome::Stopped => "stopped on request".to_owned(),
        RunOutcome::Failed { process, status } => format!("failed: {process} {status}"),
    }
}

/// The latency table, microseconds.
pub fn latency_table(hops: &[LatencySummary]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<26} {:>8} {:>9} {:>9} {:>9} {:>9}",
        "latency (us)", "count", "p50", "p99", "p99.9", "max"
    );
    for h in hops {
        let _ = writeln!(
            out,
            "{:<26} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            h.name, h.count, h.p50_us, h.p99_us, h.p999_us, h.max_us
        );
    }
    out
}

/// The episode as the planner and the simulator report it: the executed primitives with the
/// belief behind each, and the simulator's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    /// The executed primitives, in order (the planner's records).
    #[serde(skip)]
    pub steps: Vec<serde_json::Value>,
    /// `done`, `failed`, or `unfinished` (the episode's budget ran out first).
    pub planner: String,
    /// Bolts out of their thread at the end.
    pub bolts_out: u64,
    /// Length of the episode on the robot's clock (sim time, or the driver's), s.
    pub sim_s: f64,
    /// Ticks on which an arm link touched the pack.
    pub arm_pack_contact_ticks: u64,
    /// The bolts the planner worked on and did not take out, each with the outcome of its
    /// last failed primitive (`Seized`, `NoEngagement`, ...).
    pub bolts_not_removed: Vec<NotRemoved>,
    /// What the global camera's survey gave, when the task asked for one.
    pub survey: Option<SurveySummary>,
}

/// The survey's use, as the planner reports it: how many of the task's bolts took a head the
/// global camera found, how many lay under something else, how many were not seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SurveySummary {
    /// Bolts moved onto a detected head.
    pub refined: u64,
    /// Bolts next to an object the camera saw (debris): hidden, coarse pose kept.
    pub obstructed: u64,
    /// Bolts neither found nor hidden: coarse pose kept.
    pub unseen: u64,
    /// Heads that matched no bolt of the task.
    pub unmatched_heads: u64,
}

/// A bolt the planner worked on and did not take out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotRemoved {
    /// Its index in the task.
    pub bolt: u64,
    /// The outcome of its last failed primitive (`none` if none failed).
    pub reason: String,
}

/// The bolts of `steps` without a successful Disassemble, in the order first worked on.
fn not_removed(steps: &[serde_json::Value]) -> Vec<NotRemoved> {
    let mut bolts: Vec<u64> = Vec::new();
    for s in steps {
        if let Some(b) = s["bolt"].as_u64()
            && !bolts.contains(&b)
        {
            bolts.push(b);
        }
    }
    let of = |b: u64| steps.iter().filter(move |s| s["bolt"].as_u64() == Some(b));
    bolts
        .into_iter()
        .filter(|&b| !of(b).any(|s| s["primitive"] == "Disassemble" && s["outcome"] == "Succeeded"))
        .map(|b| NotRemoved {
            bolt: b,
            reason: of(b)
                .rfind(|s| s["outcome"] != "Succeeded")
                .and_then(|s| s["outcome"].as_str())
                .unwrap_or("none")
                .to_owned(),
        })
        .collect()
}

/// The episode of a run, when the set had a robot side (`robot_side`, the process whose
/// end ends the run) and a planner. A robot side without bolts (a driver) reports none out.
pub fn episode(reports: &[ProcessReport], robot_side: &str) -> Option<Episode> {
    let sim = reports.iter().find(|r| r.process == robot_side)?;
    let planner = reports.iter().find(|r| r.process == "planner")?;
    let count = |r: &ProcessReport, k: &str| r.counters.get(k).copied().unwrap_or(0);
    let state = if count(planner, "done") == 1 {
        "done"
    } else if count(planner, "failed") == 1 {
        "failed"
    } else {
        "unfinished"
    };
    Some(Episode {
        steps: planner.records.clone(),
        planner: state.to_owned(),
        bolts_out: count(sim, "bolts_out"),
        sim_s: count(sim, "ticks") as f64 * 1e-3,
        arm_pack_contact_ticks: count(sim, "arm_pack_contacts"),
        bolts_not_removed: not_removed(&planner.records),
        survey: planner
            .counters
            .contains_key("survey_bolts_refined")
            .then(|| SurveySummary {
                refined: count(planner, "survey_bolts_refined"),
                obstructed: count(planner, "survey_bolts_obstructed"),
                unseen: count(planner, "survey_bolts_unseen"),
                unmatched_heads: count(planner, "survey_heads_unmatched"),
            }),
    })
}

/// The episode as a table: one line per executed primitive.
pub fn episode_table(e: &Episode) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "episode: planner {}, {} step(s), {} bolt(s) out, {:.2} s on the robot's clock",
        e.planner,
        e.steps.len(),
        e.bolts_out,
        e.sim_s
    );
    if let Some(s) = e.survey {
        let _ = writeln!(
            out,
            "survey: {} bolt(s) found by the global camera, {} hidden by debris, {} not seen, {} other head(s)",
            s.refined, s.obstructed, s.unseen, s.unmatched_heads
        );
    }
    let _ = writeln!(
        out,
        "{:>4} {:>4}  {:<12} {:<18} {:>7} {:>8} {:>7} {:>9}  plan chosen",
        "step", "bolt", "primitive", "outcome", "p(aim)", "p(clear)", "ticks", "max Nm"
    );
    for (i, s) in e.steps.iter().enumerate() {
        let text = |k: &str| s[k].as_str().unwrap_or("?").to_owned();
        let num = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            out,
            "{:>4} {:>4}  {:<12} {:<18} {:>7.3} {:>8.3} {:>7} {:>9.2}  {}",
            i + 1,
            s["bolt"]
                .as_u64()
                .map_or_else(|| "-".to_owned(), |b| b.to_string()),
            text("primitive"),
            text("outcome"),
            num("p_aim"),
            num("p_clear"),
            s["ticks"].as_u64().unwrap_or(0),
            num("max_spindle_torque_nm"),
            text("plan")
        );
    }
    if !e.bolts_not_removed.is_empty() {
        let list: Vec<String> = e
            .bolts_not_removed
            .iter()
            .map(|b| format!("bolt {} ({})", b.bolt, b.reason))
            .collect();
        let _ = writeln!(out, "not removed: {}", list.join(", "));
    }
    out
}

/// The human-readable summary of a run.
pub fn render(result: &RunResult, machine: &Machine) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "run {} in {:.2} s wall",
        outcome_text(&result.outcome),
        result.wall.as_secs_f64()
    );
    let _ = writeln!(out, "machine: {machine}");
    let _ = writeln!(out);
    if let Some(e) = episode(&result.reports, &result.robot_side) {
        out.push_str(&episode_table(&e));
        let _ = writeln!(out);
    }
    let _ = writeln!(out, "{:<14} {:>8}  {:<26} did", "process", "pid", "exit");
    for c in &result.children {
        let did = result
            .reports
            .iter()
            .find(|r| r.process == c.name)
            .map(|r| {
                let counters: Vec<String> =
                    r.counters.iter().map(|(k, v)| format!("{k}={v}")).collect();
                let mut s = counters.join(" ");
                if r.outcome != "ok" {
                    let _ = write!(s, " [{}]", r.outcome);
                }
                s
            })
            .unwrap_or_else(|| "(no report)".to_owned());
        let _ = writeln!(out, "{:<14} {:>8}  {:<26} {did}", c.name, c.pid, c.status);
    }
    for r in &result.reports {
        for line in r.realtime.iter().filter(|l| l.starts_with("warning")) {
            let _ = writeln!(out, "{:<14} {line}", r.process);
        }
    }
    let _ = writeln!(out);
    out.push_str(&latency_table(&hops(&result.reports)));
    if result.leftovers.is_empty() {
        let _ = writeln!(out, "\nshared memory: nothing left behind");
    } else {
        let _ = writeln!(
            out,
            "\nshared memory: left behind nodes {:?} services {:?}",
            result.leftovers.nodes, result.leftovers.services
        );
    }
    out
}
