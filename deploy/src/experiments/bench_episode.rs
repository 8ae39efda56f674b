//! `disasm bench episode`: what an episode of the whole set costs against what its physics
//! costs, side by side in one command. Each repeat runs the set on the scenario and seed,
//! recorded (`--record`), timed from the launch to the last process's exit: what a trial of
//! a campaign pays. Then `sim drive` steps the same recording through the simulator alone
//! (the same world, every recorded command on its tick, both cameras rendered, no bus and
//! no peers), and checks that every state it measures is the recorded one, so the two
//! numbers are of one and the same episode. The ratio of the medians is the set's overhead
//! over the physics: transport, wake-ups, the controller, perception and the planner, and
//! the time they wait on one another in lock-step.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use services::{Instance, ShutdownFlag};

use crate::launch::binaries::{json_of, resolve_binary};
use crate::launch::launch_file::{LaunchFile, add_args};
use crate::launch::launch_option::LaunchArgs;
use crate::launch::record::record_into;
use crate::launch::summary;
use crate::launch::supervisor::{ChildOutput, RunOutcome, run_set};

/// The options of `disasm bench episode`.
#[derive(Debug, clap::Args)]
pub struct EpisodeBenchArgs {
    /// The scenario (shipped or a TOML file).
    #[arg(long, default_value = "obstacle")]
    scenario: String,
    /// The episode's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Runs of each, whose medians are compared.
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    #[command(flatten)]
    launch: LaunchArgs,
}

/// One repeat: the set's wall time and the simulator's alone, s.
struct Pair {
    set_s: f64,
    sim_s: f64,
    render_s: f64,
    robot_s: f64,
}

/// `disasm bench episode`.
pub fn command(args: &EpisodeBenchArgs) -> Result<ExitCode> {
    if args.repeat == 0 {
        bail!("--repeat must be at least 1");
    }
    let mut launch = args.launch.load()?;
    add_args(
        &mut launch,
        "sim",
        &[
            "--scenario".into(),
            args.scenario.clone(),
            "--seed".into(),
            args.seed.to_string(),
        ],
    )?;
    println!("machine: {}", services::machine::Machine::detect());
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    let dir = std::env::temp_dir().join(format!("disasm-bench-episode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let result = (|| {
        let mut pairs = Vec::new();
        for k in 0..args.repeat {
            let pair = one(&launch, &dir, k, &stop)?;
            eprintln!(
                "bench episode: run {}: set {:.3} s, simulator alone {:.3} s",
                k + 1,
                pair.set_s,
                pair.sim_s
            );
            pairs.push(pair);
        }
        Ok::<_, anyhow::Error>(pairs)
    })();
    let _ = std::fs::remove_dir_all(&dir);
    let pairs = result?;
    let median = |f: fn(&Pair) -> f64| {
        let mut v: Vec<f64> = pairs.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (set_s, sim_s, render_s, robot_s) = (
        median(|p| p.set_s),
        median(|p| p.sim_s),
        median(|p| p.render_s),
        median(|p| p.robot_s),
    );
    println!(
        "episode: scenario {}, seed {}, {robot_s:.1} s of robot time; medians of {} runs",
        args.scenario, args.seed, args.repeat
    );
    println!("| | wall (s) | wall per robot second (s) |");
    println!("| --- | --- | --- |");
    println!(
        "| the whole set (launch to exit) | {set_s:.3} | {:.3} |",
        set_s / robot_s
    );
    println!(
        "| the simulator alone (`sim drive`), of which rendering {render_s:.3} s | {sim_s:.3} | {:.3} |",
        sim_s / robot_s
    );
    println!(
        "set / simulator alone = {:.2}x (goal: at most 1.5x)",
        set_s / sim_s
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs the set once, recorded, then drives the recording through the simulator alone.
fn one(launch: &LaunchFile, dir: &Path, k: usize, stop: &ShutdownFlag) -> Result<Pair> {
    let rec = dir.join(format!("episode-{k}.rec"));
    let mut launch = launch.clone();
    record_into(&mut launch, &rec)?;
    let instance = Instance::new(&format!("bench-episode-{}-{k}", std::process::id()))?;
    let run_dir = dir.join(format!("run-{k}"));
    let t0 = Instant::now();
    let result = run_set(&launch, &instance, &run_dir, stop, ChildOutput::Files)?;
    let set_s = t0.elapsed().as_secs_f64();
    if result.outcome != RunOutcome::Completed {
        bail!(
            "the set did not complete: {} (logs in {})",
            summary::outcome_text(&result.outcome),
            run_dir.display()
        );
    }
    let sim = launch
        .processes
        .iter()
        .find(|p| p.name == "sim")
        .context("the launch file has no 'sim' process")?;
    let binary = resolve_binary(&sim.binary)?;
    let report: serde_json::Value = json_of(
        &binary,
        &["drive".as_ref(), rec.as_os_str(), "--json".as_ref()],
    )?;
    if let Some(tick) = report["first_state_difference"].as_u64() {
        bail!(
            "the simulator alone did not step the recorded episode: its state differs from \
             the recording's from tick {tick}"
        );
    }
    let number = |field: &str| {
        report[field]
            .as_f64()
            .with_context(|| format!("sim drive printed no '{field}'"))
    };
    let _ = std::fs::remove_file(&rec);
    Ok(Pair {
        set_s,
        sim_s: number("wall_s")?,
        render_s: number("render_s")?,
        robot_s: number("robot_s")?,
    })
}
