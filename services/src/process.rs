//! The frame every process `main` runs in: logging, real-time settings, signals, the
//! iceoryx2 node, the exit report and the exit code.

use std::process::ExitCode;

use crate::cli::ProcessArgs;
use crate::metrics::ProcessReport;
use crate::participant::Participant;
use crate::shutdown::ShutdownFlag;
use crate::trace::TraceSink;

/// Error type of a process body: anything displayable ends the process with exit code 1.
pub type BodyError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything a process body gets.
pub struct ProcessContext {
    /// The node and port factory of this process.
    pub participant: Participant,
    /// Set by SIGINT / SIGTERM.
    pub stop: ShutdownFlag,
    /// The report written on exit; the body fills in counters and latencies.
    pub report: ProcessReport,
    /// Where the body's threads hand their traces; written on exit with `--trace`.
    pub trace: TraceSink,
}

/// Runs `body` as process `name` of the set: sets up logging, applies the real-time flags,
/// installs the signal handlers, joins the instance, and on exit writes the report (also on
/// error, with the error as its outcome). Exit code 0 on success or a requested stop, 1 on
/// error.
pub fn run(
    name: &'static str,
    args: &ProcessArgs,
    body: impl FnOnce(&mut ProcessContext) -> Result<(), BodyError>,
) -> ExitCode {
    run_as(name, name, args, body)
}

/// [`run_as`] for a process that loads what it runs on first (files, arm, scenario, nets):
/// with `--check` (`ProcessArgs::check`) only `load` runs, without the bus, and the exit
/// code says whether the process would run (0, "NAME: ready" on stdout) or not (2, the
/// error on stderr); otherwise `load` runs inside the process frame (its error ends the
/// process with exit code 1 and the report, as any body's) and `body` gets what it loaded.
pub fn serve<T>(
    name: &'static str,
    node: &str,
    args: &ProcessArgs,
    load: impl FnOnce() -> Result<T, BodyError>,
    body: impl FnOnce(&mut ProcessContext, T) -> Result<(), BodyError>,
) -> ExitCode {
    if args.check {
        crate::logging::init();
        return match load() {
            Ok(_) => {
                println!("{name}: ready");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("{name}: {e}");
                ExitCode::from(2)
            }
        };
    }
    run_as(name, node, args, |ctx| {
        let loaded = load()?;
        body(ctx, loaded)
    })
}

/// [`run`] with a node name of its own: the robot side runs as process `name` (its logs
/// and report) on node [`crate::ROBOT_SIDE_NODE`], whose liveness the followers watch
/// whichever robot side it is.
pub fn run_as(
    name: &'static str,
    node: &str,
    args: &ProcessArgs,
    body: impl FnOnce(&mut ProcessContext) -> Result<(), BodyError>,
) -> ExitCode {
    crate::logging::init();
    let instance = match args.instance() {
        Ok(i) => i,
        Err(e) => {
            tracing::error!("{name}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let realtime = args.rt.apply();
    let stop = match ShutdownFlag::install() {
        Ok(s) => s,
        Err(e) => {
            tracing::error!("{name}: cannot install signal handlers: {e}");
            return ExitCode::FAILURE;
        }
    };
    let participant = match Participant::new(&instance, node) {
        Ok(p) => p,
        Err(e) => {
            tracing::error!("{name}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut report = ProcessReport::new(name, instance.as_str());
    report.realtime = realtime;
    let mut ctx = ProcessContext {
        participant,
        stop,
        report,
        trace: TraceSink::new(args.trace.clone(), args.trace_capacity),
    };
    let result = body(&mut ctx);
    let code = match &result {
        // A stop that was asked for is a clean end, even if it interrupted a wait.
        _ if ctx.stop.is_requested() => {
            ctx.report.outcome = "stopped on request".to_owned();
            ExitCode::SUCCESS
        }
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{name}: {e}");
            ctx.report.outcome = format!("error: {e}");
            ExitCode::FAILURE
        }
    };
    if let Some(path) = &args.report
        && let Err(e) = ctx.report.write(path)
    {
        tracing::error!("{name}: cannot write report {}: {e}", path.display());
    }
    if let Err(e) = ctx.trace.write(name) {
        tracing::error!("{name}: cannot write its trace: {e}");
    }
    code
}
