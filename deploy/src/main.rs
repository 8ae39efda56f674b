//! `disasm`: run, supervise, profile and benchmark the disassembly process set.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use deploy::bench_ipc::{self, Wakeup};
use deploy::launch_file::{LaunchFile, add_args};
use deploy::summary::{self, RunProfile};
use deploy::supervisor::{ChildOutput, RunOutcome, RunResult, run_set};
use services::machine::Machine;
use services::{Instance, ShutdownFlag};

#[derive(Debug, Parser)]
#[command(
    name = "disasm",
    version,
    about = "Run the NeuroSymbolic bolt-disassembly process set"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Start the set, supervise it until it ends, print what each process did and the
    /// latency of every hop.
    Run(RunArgs),
    /// The paper's Figure 6: success rate and steps against the coarse pose's error, many
    /// episodes per point, each the whole set on its own instance, several at a time.
    /// Writes DIR/trials.csv (one row per trial), DIR/summary.json and DIR/report.md.
    Trials(TrialsArgs),
    /// The paper's Figure 6 (a) to (d) in one command: `trials` for both methods, without
    /// and with obstacles, on the same seeds. Writes DIR/report.md (the table), the charts,
    /// DIR/trials.csv with every trial, and each configuration's own output in DIR/<config>/.
    Figure6(SeriesArgs),
    /// Play a recording (`run --record FILE`) back through the real controller, perception
    /// and planner, and report whether they sent the recorded commands and decisions
    /// exactly (exit status 0) or where they first differ (exit status 1).
    Replay(ReplayArgs),
    /// Check launch files without running them.
    Check {
        /// Launch files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        bench: BenchCmd,
    },
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Launch file; without it the built-in deploy/launch/sim.toml is used.
    #[arg(long)]
    launch: Option<PathBuf>,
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
}

#[derive(Debug, clap::Args)]
struct ReplayArgs {
    /// The recording.
    file: PathBuf,
    /// Instance name; defaults to a fresh one.
    #[arg(long)]
    instance: Option<String>,
    /// Keep the processes' own reports in this directory.
    #[arg(long)]
    reports: Option<PathBuf>,
    /// Print the verdict as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Args)]
struct TrialsArgs {
    /// neurosymbolic (the paper's method) or classic (its baseline).
    #[arg(long, default_value = "neurosymbolic")]
    method: String,
    /// The paper's runs with obstacles: sigma is the obstacle's placement around the bolt
    /// (the obstacle scenario), the coarse pose's error held at --pose-sigma-mm. (Without
    /// it, and with --scenario, sigma is the coarse pose's error.)
    #[arg(long)]
    obstacles: bool,
    /// With --obstacles: the coarse pose's error at every point, mm (the paper: 0).
    #[arg(long, requires = "obstacles", default_value_t = 0.0)]
    pose_sigma_mm: f64,
    /// Another scenario: `pack` (a trial succeeds when every bolt is out) or a TOML file.
    #[arg(long, conflicts_with = "obstacles")]
    scenario: Option<String>,
    #[command(flatten)]
    series: SeriesArgs,
}

/// What a series of trials is, whichever experiment it serves.
#[derive(Debug, clap::Args)]
struct SeriesArgs {
    /// The points: the standard deviation swept, mm (the coarse pose's error; with
    /// obstacles, the obstacle's placement around the bolt).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0])]
    sigma_mm: Vec<f64>,
    /// Trials per point.
    #[arg(long, default_value_t = 400)]
    trials: usize,
    /// Seed of the first trial; trial i runs seed + i at every point.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Trials at a time (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Launch file; without it the built-in deploy/launch/sim.toml is used.
    #[arg(long)]
    launch: Option<PathBuf>,
    /// Go on with the trials a stopped run of the same experiment left in --out: the
    /// finished ones are kept, only the missing ones run.
    #[arg(long)]
    resume: bool,
}

#[derive(Debug, Subcommand)]
enum BenchCmd {
    /// Bare iceoryx2 ping-pong (event and spin wake-up) against the set's tick round trip,
    /// measured in the same run.
    Ipc {
        /// Round trips per ping-pong mode.
        #[arg(long, default_value_t = 20_000)]
        samples: u64,
        /// Launch file of the set to compare with (default: the built-in one).
        #[arg(long)]
        launch: Option<PathBuf>,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The echo side of the ping-pong (started by `bench ipc`).
    #[command(hide = true)]
    IpcEcho {
        #[arg(long)]
        root: String,
        #[arg(long, value_enum)]
        wakeup: Wakeup,
    },
}

fn main() -> ExitCode {
    services::logging::init();
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Run(args) => run(&args),
        Cmd::Trials(args) => trials(&args),
        Cmd::Figure6(args) => figure6(&args),
        Cmd::Replay(args) => replay(&args),
        Cmd::Check { files } => check(&files),
        Cmd::Bench {
            bench:
                BenchCmd::Ipc {
                    samples,
                    launch,
                    json,
                },
        } => bench(samples, launch, json),
        Cmd::Bench {
            bench: BenchCmd::IpcEcho { root, wakeup },
        } => bench_ipc::echo(&root, wakeup).map(|()| ExitCode::SUCCESS),
    };
    result.unwrap_or_else(|e| {
        eprintln!("disasm: {e:#}");
        ExitCode::FAILURE
    })
}

fn load_launch(path: &Option<PathBuf>) -> Result<LaunchFile> {
    Ok(match path {
        Some(p) => LaunchFile::load(p)?,
        None => LaunchFile::default_set()?,
    })
}

/// Runs the set once; returns the result and where the reports are.
fn run_once(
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

fn run(args: &RunArgs) -> Result<ExitCode> {
    let mut launch = load_launch(&args.launch)?;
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
    if let Some(file) = &args.record {
        deploy::replay::record_into(&mut launch, file)?;
    }
    let (result, instance) = run_once(&launch, args.instance.as_deref(), args.reports.as_ref())?;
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
        let profile = RunProfile {
            instance: instance.as_str(),
            launch: &launch.source,
            outcome: summary::outcome_text(&result.outcome),
            wall_s: result.wall.as_secs_f64(),
            machine: &machine,
            latency: summary::hops(&result.reports),
            processes: &result.reports,
        };
        std::fs::write(path, serde_json::to_string_pretty(&profile)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("profile written to {}", path.display());
    }
    Ok(match result.outcome {
        RunOutcome::Completed if result.leftovers.is_empty() => ExitCode::SUCCESS,
        RunOutcome::Completed => ExitCode::from(3),
        RunOutcome::Stopped => ExitCode::from(130),
        RunOutcome::Failed { .. } => ExitCode::FAILURE,
    })
}

fn replay(args: &ReplayArgs) -> Result<ExitCode> {
    let rec = recording::Recording::open(&args.file)?;
    let launch = deploy::replay::replay_set(&rec, &LaunchFile::default_set()?)?;
    let (result, _) = run_once(&launch, args.instance.as_deref(), args.reports.as_ref())?;
    let verdict = deploy::replay::verdict(&rec, &result.reports);
    let verdict = match verdict {
        Ok(v) => v,
        Err(e) => {
            println!("{}", summary::render(&result, &Machine::detect()));
            return Err(e);
        }
    };
    if args.json {
        let episode = summary::episode(&result.reports, &result.robot_side);
        let out = serde_json::json!({
            "outcome": summary::outcome_text(&result.outcome),
            "replay": verdict,
            "steps": episode.map(|e| e.steps).unwrap_or_default(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        if let Some(e) = summary::episode(&result.reports, &result.robot_side) {
            println!("{}", summary::episode_table(&e));
        }
        println!("{}", deploy::replay::render(&verdict));
    }
    Ok(
        if verdict.reproduced && result.outcome == RunOutcome::Completed {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        },
    )
}

/// The sweep's points, checked; and the jobs, by default one per core.
fn points_and_jobs(sigma_mm: &[f64], jobs: Option<usize>) -> Result<usize> {
    if let Some(bad) = sigma_mm.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
        anyhow::bail!("--sigma-mm: every value must be a finite number >= 0, got {bad}");
    }
    Ok(jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    }))
}

fn trials(args: &TrialsArgs) -> Result<ExitCode> {
    let series = &args.series;
    if !matches!(args.method.as_str(), "neurosymbolic" | "classic") {
        anyhow::bail!("--method: neurosymbolic or classic, got '{}'", args.method);
    }
    let cfg = deploy::trials::TrialsConfig {
        method: args.method.clone(),
        sigmas_mm: series.sigma_mm.clone(),
        obstacles: args.obstacles || matches!(args.scenario.as_deref(), Some("obstacle" | "pack")),
        sweep: if args.obstacles {
            if !(args.pose_sigma_mm.is_finite() && args.pose_sigma_mm >= 0.0) {
                anyhow::bail!(
                    "--pose-sigma-mm must be a finite number >= 0, got {}",
                    args.pose_sigma_mm
                );
            }
            deploy::trials::Sweep::Obstacle {
                pose_sigma_mm: args.pose_sigma_mm,
            }
        } else {
            deploy::trials::Sweep::Pose
        },
        scenario: args.scenario.clone().unwrap_or_else(|| {
            if args.obstacles {
                "obstacle"
            } else {
                "inaccurate"
            }
            .into()
        }),
        trials: series.trials,
        seed: series.seed,
        jobs: points_and_jobs(&series.sigma_mm, series.jobs)?,
        out: series.out.clone(),
        resume: series.resume,
    };
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    let outcome = deploy::trials::run(&load_launch(&series.launch)?, &cfg, &stop)?;
    println!("{}", outcome.report);
    println!(
        "written: {}/trials.csv, summary.json, report.md",
        series.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn figure6(series: &SeriesArgs) -> Result<ExitCode> {
    let cfg = deploy::figure6::FigureConfig {
        sigmas_mm: series.sigma_mm.clone(),
        trials: series.trials,
        seed: series.seed,
        jobs: points_and_jobs(&series.sigma_mm, series.jobs)?,
        out: series.out.clone(),
        resume: series.resume,
    };
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    let report = deploy::figure6::run(&load_launch(&series.launch)?, &cfg, &stop)?;
    println!("{report}");
    println!(
        "written: {}/report.md, trials.csv, summary.json, the charts",
        series.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn check(files: &[PathBuf]) -> Result<ExitCode> {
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
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn bench(samples: u64, launch: Option<PathBuf>, json: Option<PathBuf>) -> Result<ExitCode> {
    let machine = Machine::detect();
    println!("machine: {machine}");
    let event = bench_ipc::ping_pong(samples, Wakeup::Event)?.summary();
    let spin = bench_ipc::ping_pong(samples, Wakeup::Spin)?.summary();
    let launch = load_launch(&launch)?;
    let (result, _) = run_once(&launch, None, None)?;
    if result.outcome != RunOutcome::Completed {
        anyhow::bail!(
            "the set did not complete: {}",
            summary::outcome_text(&result.outcome)
        );
    }
    let hops = summary::hops(&result.reports);
    let tick = hops
        .iter()
        .find(|h| h.name == "tick round trip")
        .cloned()
        .context("the simulator reported no tick round trip")?;
    let mut table = vec![event.clone(), spin.clone()];
    table.extend(hops.iter().cloned());
    println!("{}", summary::latency_table(&table));
    let ratio = tick.p50_us / event.p50_us;
    println!(
        "tick round trip p50 / bare event ping-pong p50 = {:.1} us / {:.1} us = {ratio:.2}x (goal: at most 3x)",
        tick.p50_us, event.p50_us
    );
    if let Some(path) = json {
        let out = serde_json::json!({
            "machine": machine,
            "bare_event": event,
            "bare_spin": spin,
            "hops": hops,
            "ratio_tick_p50_over_bare_event_p50": ratio,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&out)?)?;
        println!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
