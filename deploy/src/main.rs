//! `disasm`: run, supervise, profile and benchmark the disassembly process set. A thin
//! command line over the library: each subcommand's options and work live beside its
//! module.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use deploy::experiments::bench_ipc::{self, BenchCmd};
use deploy::experiments::replay::{self, ReplayArgs};
use deploy::experiments::rt_check::{self, RtCheckArgs};
use deploy::experiments::trials_command::{self, SeriesArgs, TrialsArgs};
use deploy::launch::run_command::{self, RunArgs};
use deploy::observe::mcap_export::{self, ExportArgs};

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
    /// Join the parts of a sweep run with --shard I/N (by `trials` or `figure6`, on many
    /// machines) into OUT: the trials.csv, summary.json, report.md and charts one machine
    /// would write. Refuses parts of another experiment or sweep, and names every trial
    /// missing or run twice by its sigma and seed.
    Merge(deploy::experiments::merge::MergeArgs),
    /// Play a recording (`run --record FILE`) back through the real controller, perception
    /// and planner, and report whether they sent the recorded commands and decisions
    /// exactly (exit status 0) or where they first differ (exit status 1).
    Replay(ReplayArgs),
    /// Write a recording (`run --record FILE`) as an MCAP file for Foxglove: the arm's
    /// transforms, joint states, both depth images, the scene, the plotted signals and the
    /// log, in robot time (docs/observing.md).
    Export(ExportArgs),
    /// A fault campaign: real episodes, lock-step and real time, each with one fault at a
    /// random tick (a process killed or paused, a bad command, state or belief, stale
    /// commands, cameras that stop, a silent planner), each fault's expected outcome checked
    /// and nothing unsafe allowed. Writes DIR/chaos.csv and DIR/report.md; exits non-zero
    /// if any trial was unsafe or not as expected.
    Chaos(deploy::experiments::chaos::ChaosArgs),
    /// The robot side's 1 kHz wake-up lateness against cyclictest's on the same CPU at the
    /// same priority, one after the other in the same minutes, with the loop's overruns
    /// (those on camera ticks apart) and the frames its render thread dropped. Runs the set
    /// of deploy/launch/sim-realtime-rt.toml by default (60 s; --duration-s for less).
    RtCheck(RtCheckArgs),
    /// Check launch files without running them.
    Check {
        /// Launch files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// The slowest ticks of a trace (`run --trace FILE`) with their phases, and every
    /// hop's latency from the trace's flows.
    TraceSummary(deploy::observe::trace_summary::TraceSummaryArgs),
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        bench: BenchCmd,
    },
}

fn main() -> ExitCode {
    services::logging::init();
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Run(args) => run_command::run(&args),
        Cmd::Trials(args) => trials_command::trials(&args),
        Cmd::Figure6(args) => trials_command::figure6(&args),
        Cmd::Merge(args) => deploy::experiments::merge::command(&args),
        Cmd::Replay(args) => replay::command(&args),
        Cmd::RtCheck(args) => rt_check::command(&args),
        Cmd::Export(args) => mcap_export::command(&args),
        Cmd::Check { files } => Ok(run_command::check(&files)),
        Cmd::Bench { bench } => bench_ipc::command(&bench),
        Cmd::TraceSummary(args) => {
            deploy::observe::trace_summary::command(&args).map(|()| ExitCode::SUCCESS)
        }
        Cmd::Chaos(args) => deploy::experiments::chaos::chaos(&args).map(|clean| {
            if clean {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }),
    };
    result.unwrap_or_else(|e| {
        eprintln!("disasm: {e:#}");
        ExitCode::FAILURE
    })
}
