//! The options by which `disasm run`, `trials`, `figure6` and `bench ipc` choose their
//! set: a launch file, a shipped one by name, or the default; one struct, so the commands
//! cannot drift apart.

use std::path::PathBuf;

use crate::launch::launch_file::{LaunchFile, LaunchFileError};
use crate::launch::shipped;

/// Which launch file a command runs.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LaunchArgs {
    /// Launch file; without it (and without --set) the built-in deploy/launch/sim.toml.
    #[arg(long, conflicts_with = "set")]
    pub launch: Option<PathBuf>,
    /// A shipped launch file by name (deploy/launch/NAME.toml), built into disasm, so no
    /// source tree is needed; sim is the default.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(shipped::names()))]
    pub set: Option<String>,
}

impl LaunchArgs {
    /// Reads the launch file chosen.
    pub fn load(&self) -> Result<LaunchFile, LaunchFileError> {
        match (&self.launch, &self.set) {
            (Some(path), _) => LaunchFile::load(path),
            (None, Some(name)) => LaunchFile::shipped(name),
            (None, None) => LaunchFile::default_set(),
        }
    }
}
