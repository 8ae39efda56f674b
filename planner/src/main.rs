//! `planner`: the planner process of the set, and offline PDDL commands (`planner solve`,
//! `planner bench`, `planner ground`, `planner gen-pack`).

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use planner::commands::{Cmd, run};
use services::ProcessArgs;

/// Without a command: the executive of the set (plans, dispatches primitives, replans from
/// the beliefs). With one: plans offline.
#[derive(Parser)]
#[command(name = "planner", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    #[command(flatten)]
    common: ProcessArgs,
    /// Longest wait for the robot side to appear at start-up, ms.
    #[arg(long, default_value_t = 10_000)]
    startup_timeout_ms: u64,
    /// The PDDL domain of the primitives the executive plans with [default: the shipped
    /// bolt.pddl, built in].
    #[arg(long, value_name = "FILE")]
    domain: Option<std::path::PathBuf>,
    /// How the executive decides: by the neural predicates, or the classic baseline.
    #[arg(long, value_enum, default_value_t = planner::executive::Method::Neurosymbolic)]
    method: planner::executive::Method,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(cmd) = cli.command {
        return match run(cmd) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let startup = Duration::from_millis(cli.startup_timeout_ms);
    let load = || -> Result<_, services::process::BodyError> {
        let inject = cli.common.injection("planner")?;
        Ok((
            planner::domains::bolt_domain_or_file(cli.domain.as_deref())?,
            inject,
        ))
    };
    services::process::serve(
        "planner",
        "planner",
        &cli.common,
        load,
        |ctx, (domain, inject)| {
            planner::executive::run(
                ctx,
                domain,
                cli.method,
                cli.common.peer_timeout(),
                startup,
                inject,
            )
        },
    )
}
