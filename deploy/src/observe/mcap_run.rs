//! `disasm run --mcap FILE`: the episode recorded as `--record` does (by the simulator, to
//! a file of its own unless `--record` names one), then exported to MCAP once the set has
//! ended, with the plans from the planner's report. Nothing is written while the episode
//! runs besides the simulator's recording, so the MCAP costs the set nothing.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};

use crate::launch::launch_file::LaunchFile;
use crate::launch::record::record_into;
use crate::launch::supervisor::RunResult;
use crate::observe::mcap_export::{ExportSummary, export, plans_of};

/// An MCAP file to write when the run ends.
pub struct McapJob {
    out: PathBuf,
    recording: PathBuf,
    /// The recording was made for the MCAP alone and is removed afterwards.
    scratch: bool,
}

impl McapJob {
    /// Prepares `launch` to give `out` when it ends: records into `record` when the run
    /// records anyway (the caller has already added it), else into a scratch file.
    pub fn prepare(launch: &mut LaunchFile, out: &Path, record: Option<&Path>) -> Result<Self> {
        let (recording, scratch) = match record {
            Some(r) => (r.to_owned(), false),
            None => {
                let r = std::env::temp_dir().join(format!(
                    "disasm-mcap-{}-{}.rec",
                    std::process::id(),
                    out.file_name()
                        .map_or_else(|| "episode".into(), |n| n.to_string_lossy())
                ));
                record_into(launch, &r).context("--mcap records the episode first")?;
                (r, true)
            }
        };
        Ok(Self {
            out: out.to_owned(),
            recording,
            scratch,
        })
    }

    /// Writes the MCAP file from the recording of the ended run `result`.
    pub fn finish(self, result: &RunResult) -> Result<ExportSummary> {
        let plans = result
            .reports
            .iter()
            .find(|r| r.process == "planner")
            .map(plans_of)
            .unwrap_or_default();
        let written = export(&self.recording, &self.out, plans)
            .with_context(|| format!("--mcap {}", self.out.display()));
        if self.scratch {
            let _ = std::fs::remove_file(&self.recording);
        }
        written
    }
}
