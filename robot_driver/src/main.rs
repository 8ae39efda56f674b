//! `robot_driver`: the model driver as a process of the set.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use robot_driver::{Cell, ModelDriver};
use robot_side::{EpisodeArgs, Faults, InjectedFault};
use services::ProcessArgs;

/// The robot side without a simulator: the URDF's rigid-body dynamics on its own 1 kHz clock,
/// publishing robot state every tick and flat-scene depth frames at the cell's camera rate.
/// It never waits for a peer: a late command is missed (the last one held), and 20 missed
/// ticks in a row brake the arm.
#[derive(Debug, Parser)]
#[command(name = "robot_driver", version)]
struct Cli {
    #[command(flatten)]
    common: ProcessArgs,
    /// The cell file: arm URDF and start pose, tool, cameras, background plane, task
    /// (default: the built-in cell, `robot_driver/cell.toml`).
    #[arg(long)]
    cell: Option<PathBuf>,
    /// Length (default: the cell's), peers, start-up bound.
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Breaks one duty of the contract on purpose, for the conformance suite's own tests.
    #[arg(long, hide = true)]
    fault: Option<InjectedFault>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let cell = match Cell::from_option(cli.cell.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("robot_driver: {e}");
            return ExitCode::from(2);
        }
    };
    let cfg = match cli.episode.config_for(
        &cli.common,
        cell.episode.duration_s,
        cell.camera_period_ticks(),
        0,
    ) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("robot_driver: {e}");
            return ExitCode::from(2);
        }
    };
    let faults = cli.fault.map_or(Faults::NONE, Faults::only);
    services::process::serve(
        "robot_driver",
        services::ROBOT_SIDE_NODE,
        &cli.common,
        || Ok(ModelDriver::new(cell)?),
        |ctx, driver| {
            if let Some(f) = cli.fault {
                tracing::warn!(
                    "fault injected: {f}; this robot side breaks the contract on purpose"
                );
            }
            let mut driver = driver;
            tracing::info!(
                urdf = %driver.arm().model().source().display(),
                "model driver ready"
            );
            robot_side::realtime::run(ctx, &cfg, faults, &mut driver)
        },
    )
}
