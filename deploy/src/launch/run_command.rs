//! `disasm run` and `disasm check`: one run of the set with the options users pass on to
//! its processes, and the check of launch files without running them; and [`run_once`],
//! which every command that runs the set once (run, replay, bench) shares.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use services::machine::Machine;
use services::{Instance, ShutdownFlag};

use crate::launch::launch_file::{LaunchFile, add_args, give_arm};
use crate::launch::launch_option::LaunchArgs;
use crate::launch::record::record_into;
use crate::launch::summary::{self, RunProfile};
use crate::launch::supervisor::{ChildOutput, RunOutcome, RunResult, run_set};
use crate::observe::episode_plots::{self, EpisodeSeries};
use crate::observe::live_view::LiveView;
use crate::observe::mcap_run::McapJob;
use crate::observe::trace_run::TraceRun;

/// The options of `disasm run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    launch: LaunchArgs,
    /// The arm and tool, handed to the simulator, the controller and perception.
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// Instance name; defaults to a fresh one per run, so runs never cross-talk.
    #[arg(long)]
    instance: Option<String>,
    /// Also write the run's profile (per-hop latency, each process's report) as JSON here.
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Keep the processes' own reports in this directory.
    #[arg(long)]
    reports: Option<PathBuf>,
    /// Scenario for the simulator: accurate, inaccurate, obstacle, pack, or a TOML file.
    #[arg(long)]
    scenario: Option<String>,
    /// Seed of the episode (printed by the simulator; same seed, same run).
    #[arg(long)]
    seed: Option<u64>,
    /// How the planner decides: neurosymbolic (the paper's) or classic (its baseline).
    #[arg(long)]
    method: Option<String>,
    /// Standard deviation of the coarse pose's error, mm (the simulator's; a trial of
    /// `disasm trials` is `run --scenario S --seed N --sigma-mm X --method M`).
    #[arg(long)]
    sigma_mm: Option<f64>,
    /// Standard deviation of the obstacles' placement around their bolt, mm (the
    /// simulator's; a trial of `disasm trials --obstacles` sets it).
    #[arg(long)]
    obstacle_sigma_mm: Option<f64>,
    /// Print the episode (executed primitives, verdict, timing) as one JSON object instead
    /// of the tables.
    #[arg(long)]
    json: bool,
    /// Record every message of the episode into this file, for `disasm replay` (the
    /// lock-step simulator's sets only; about 3.5 MB per second of robot time, most of it
    /// depth frames).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Also write the episode as an MCAP file for Foxglove (recorded as with `--record`
    /// and exported while it is written; docs/observing.md).
    #[arg(long)]
    mcap: Option<PathBuf>,
    /// Serve the episode live to Foxglove over its WebSocket protocol on ADDR (default
    /// 127.0.0.1:8765); the set never waits for the viewer (docs/observing.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::observe::live_view::DEFAULT_ADDR)]
    foxglove: Option<std::net::SocketAddr>,
    /// Write a trace of the run here, for ui.perfetto.dev: a track per process and thread,
    /// a span per tick phase, a flow per hop (see `disasm trace-summary`).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Draw charts of the episode into this directory: joint torques, spindle torque
    /// against the 5 Nm line, flange force, the beliefs (the episode is recorded for them,
    /// into `--record`'s file or a temporary one).
    #[arg(long)]
    plots: Option<PathBuf>,
}

/// Runs the set of `launch` once as instance `instance` (a fresh one by default), its
/// processes' reports in `reports` (kept) or a temporary directory (removed); returns the
/// result and the instance.
pub fn run_once(
    launch: &LaunchFile,
    instance: Option<&str>,
    reports: Option<&PathBuf>,
) -> Result<(RunResult, Instance)> {
    let name = instance.map_or_else(|| format!("run-{}", std::process::id()), str::to_owned);
    let instance = Instance::new(&name)?;
    let dir = reports
        .cloned()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("disasm-{name}")));
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    tracing::info!("instance {instance}, launch file {}", launch.source);
    let result = run_set(launch, &instance, &dir, &stop, ChildOutput::Terminal)?;
    if reports.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok((result, instance))
}

/// `disasm run`: starts the set, supervises it until it ends, prints what each process did
/// and the latency of every hop. Exit status 0 when it completed and left nothing in shared
/// memory, 3 when it completed with leftovers, 130 when stopped, 1 when a process failed.
pub fn run(args: &RunArgs) -> Result<ExitCode> {
    let mut launch = args.launch.load()?;
    give_arm(&mut launch, &args.arm)?;
    let mut sim_args = Vec::new();
    if let Some(scenario) = &args.scenario {
        sim_args.extend(["--scenario".to_owned(), scenario.clone()]);
    }
    if let Some(seed) = args.seed {
        sim_args.extend(["--seed".to_owned(), seed.to_string()]);
    }
    if let Some(sigma) = args.sigma_mm {
        sim_args.extend(["--sigma-mm".to_owned(), sigma.to_string()]);
    }
    if let Some(sigma) = args.obstacle_sigma_mm {
        sim_args.extend(["--obstacle-sigma-mm".to_owned(), sigma.to_string()]);
    }
    if !sim_args.is_empty() {
        add_args(&mut launch, "sim", &sim_args)?;
    }
    if let Some(method) = &args.method {
        add_args(
            &mut launch,
            "planner",
            &["--method".to_owned(), method.clone()],
        )?;
    }
    // The charts are drawn from the episode's recording: the user's, or one of our own.
    let plot_source = match (&args.plots, &args.record) {
        (None, _) => None,
        (Some(_), Some(file)) => Some((file.clone(), false)),
        (Some(_), None) => Some((
            std::env::temp_dir().join(format!("disasm-plots-{}.rec", std::process::id())),
            true,
        )),
    };
    if let Some(file) = args.record.as_ref().or(plot_source.as_ref().map(|p| &p.0)) {
        record_into(&mut launch, file).with_context(|| {
            if args.plots.is_some() {
                "--plots draws the episode from its recording"
            } else {
                "--record"
            }
        })?;
    }
    // The MCAP file follows the episode's recording: the user's, the plots', or its own.
    let recorded = args
        .record
        .as_deref()
        .or(plot_source.as_ref().map(|p| p.0.as_path()));
    let mcap = args
        .mcap
        .as_deref()
        .map(|out| McapJob::prepare(&mut launch, out, recorded))
        .transpose()?;
    let trace = match &args.trace {
        Some(file) => Some(TraceRun::prepare(&mut launch, file)?),
        None => None,
    };
    let (result, instance) = match args.foxglove {
        Some(addr) => {
            let name = args
                .instance
                .clone()
                .unwrap_or_else(|| format!("run-{}", std::process::id()));
            let view = LiveView::start(&launch, &Instance::new(&name)?, addr)?;
            let (mut result, instance) = run_once(&launch, Some(&name), args.reports.as_ref())?;
            let served = view.finish(&instance, &mut result)?;
            eprintln!(
                "live view: {} of {} states served in {} updates",
                served.states_served, served.states_read, served.updates
            );
            (result, instance)
        }
        None => run_once(&launch, args.instance.as_deref(), args.reports.as_ref())?,
    };
    if let (Some(t), Some(file)) = (trace, &args.trace) {
        let stats = t.finish()?;
        tracing::info!(
            spans = stats.spans,
            flows = stats.flows,
            dropped = stats.dropped,
            "trace written to {}",
            file.display()
        );
    }
    // A run whose MCAP file could not be written fails, after its own report.
    let mcap_failed = mcap.map(|job| job.finish(&result)).and_then(|r| r.err());
    if let (Some(dir), Some((file, temporary))) = (&args.plots, &plot_source) {
        let drawn = EpisodeSeries::read(file).and_then(|s| episode_plots::write(&s, dir));
        if *temporary {
            let _ = std::fs::remove_file(file);
        }
        for f in drawn? {
            tracing::info!("chart written to {}", f.display());
        }
    }
    let machine = Machine::detect();
    if args.json {
        let episode = summary::episode(&result.reports, &result.robot_side);
        let out = serde_json::json!({
            "outcome": summary::outcome_text(&result.outcome),
            "wall_s": result.wall.as_secs_f64(),
            "scenario": args.scenario,
            "seed": args.seed,
            "steps": episode.as_ref().map(|e| e.steps.clone()).unwrap_or_default(),
            "verdict": episode,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("{}", summary::render(&result, &machine));
    }
    if let Some(path) = &args.profile {
        RunProfile::of(instance.as_str(), &launch.source, &result, &machine).write(path)?;
        println!("profile written to {}", path.display());
    }
    if let Some(e) = mcap_failed {
        eprintln!("disasm: {e:#}");
        return Ok(ExitCode::FAILURE);
    }
    Ok(match result.outcome {
        RunOutcome::Completed if result.leftovers.is_empty() => ExitCode::SUCCESS,
        RunOutcome::Completed => ExitCode::from(3),
        RunOutcome::Stopped => ExitCode::from(130),
        RunOutcome::Failed { .. } => ExitCode::FAILURE,
    })
}

/// `disasm check`: reads every launch file of `files`, prints each one's verdict, and fails
/// if any is unusable.
pub fn check(files: &[PathBuf]) -> ExitCode {
    let mut ok = true;
    for f in files {
        match LaunchFile::load(f) {
            Ok(l) => println!("{}: ok ({} processes)", f.display(), l.processes.len()),
            Err(e) => {
                eprintln!("{e}");
                ok = false;
            }
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
