//! `rt_controller`: the 1 kHz controller process of the set, and `rt_controller model`, the
//! robot model on the command line.

use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use robot_model::cli::{ModelArgs, run as run_model};
use services::ProcessArgs;

/// Answers every robot state with a joint command of the same tick.
#[derive(Debug, Parser)]
#[command(
    name = "rt_controller",
    version,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    #[command(flatten)]
    common: ProcessArgs,
    /// Longest wait for the robot side to appear at start-up, ms.
    #[arg(long, default_value_t = 10_000)]
    startup_timeout_ms: u64,
    /// The arm and tool (the robot side must simulate or be this arm); default: the built-in
    /// arm and nutrunner.
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// The URDF link the primitives servo: the socket mouth, z along the spindle.
    #[arg(long, default_value = "tool_tip")]
    tip: String,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Print FK, Jacobian and gravity of a URDF arm as JSON (or time the model with --bench).
    Model(ModelArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(Cmd::Model(args)) = &cli.command {
        return match run_model(args) {
            Ok(json) => {
                println!("{json}");
                ExitCode::SUCCESS
            }
            Err(message) => {
                eprintln!("rt_controller model: {message}");
                ExitCode::FAILURE
            }
        };
    }
    let startup = Duration::from_millis(cli.startup_timeout_ms);
    let load = || -> Result<_, services::process::BodyError> {
        let arm = cli.arm.source().compose()?;
        tracing::info!("arm {}", arm.summary());
        let model = robot_model::RobotModel::from_arm(&arm, Some(&cli.tip))?;
        let id = shared_types::ArmId::new(arm.digest, arm.dof as u32, &arm.robot.name);
        let inject = cli.common.injection("rt_controller")?;
        Ok((model, id, inject))
    };
    services::process::serve(
        "rt_controller",
        "rt_controller",
        &cli.common,
        load,
        |ctx, (model, id, inject)| {
            rt_controller::control_loop::run(
                ctx,
                &model,
                id,
                cli.common.peer_timeout(),
                startup,
                inject,
            )
        },
    )
}
