//! Flags every process of the set takes.

use std::path::PathBuf;
use std::time::Duration;

use crate::instance::{Instance, InstanceNameError};
use crate::realtime::RtArgs;

/// Common flags: which instance to join, where to write the exit report, how long to wait for
/// a peer, and real-time settings.
#[derive(Debug, Clone, clap::Args)]
pub struct ProcessArgs {
    /// Instance root; every service name of the set starts with `disasm/<instance>/`.
    #[arg(long, env = "DISASM_INSTANCE", default_value = "default")]
    pub instance: String,
    /// Write a JSON report of counters and latencies here on exit.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Longest wait for a peer's answer before it is reported as not answering, ms.
    #[arg(long, default_value_t = 2000)]
    pub peer_timeout_ms: u64,
    /// Real-time settings.
    #[command(flatten)]
    pub rt: RtArgs,
    /// Load and check everything this process would run on (files, arm, scenario, nets),
    /// then exit without joining the bus: 0 if it would run, 2 with what would not. A
    /// launcher asks every process of a set this before it starts many of them.
    #[arg(long)]
    pub check: bool,
    /// A fault to act out on purpose, `KIND@TICK` (see [`crate::inject`]); for fault
    /// campaigns only.
    #[arg(long, hide = true)]
    pub inject: Option<crate::inject::Injection>,
    /// Record the spans of every tick's phases and the hops of every message taken, and
    /// write them to this file on exit (`disasm run --trace` merges the files of the set).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Spans (and hops) each thread keeps with `--trace`; beyond it the oldest are dropped
    /// and counted.
    #[arg(long, default_value_t = crate::trace::DEFAULT_CAPACITY)]
    pub trace_capacity: usize,
}

impl ProcessArgs {
    /// The instance, checked.
    pub fn instance(&self) -> Result<Instance, InstanceNameError> {
        Instance::new(&self.instance)
    }

    /// The injection this process `process` was given, refused if another process
    /// injects that kind.
    pub fn injection(&self, process: &str) -> Result<Option<crate::inject::Injection>, String> {
        self.inject.map(|i| i.check_for(process)).transpose()
    }

    /// The peer timeout as a duration.
    pub fn peer_timeout(&self) -> Duration {
        Duration::from_millis(self.peer_timeout_ms)
    }
}
