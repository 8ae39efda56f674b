//! `disasm run --trace FILE`: every process of the set records its spans and hops
//! (`--trace PART`, see `services::trace`) into a part file of a directory of its own, and
//! after the run the parts are merged into one Chrome trace ([`super::chrome_trace`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::launch::launch_file::{LaunchFile, add_args};
use crate::observe::chrome_trace::{self, MergeStats};

/// A run's trace under way: the directory of the processes' parts and the file to merge to.
#[derive(Debug)]
pub struct TraceRun {
    parts: PathBuf,
    out: PathBuf,
}

impl TraceRun {
    /// Gives every process of `launch` a part file in a fresh directory beside nothing the
    /// user owns (the system's temporary directory), to be merged into `out`.
    pub fn prepare(launch: &mut LaunchFile, out: &Path) -> Result<Self> {
        let parts = std::env::temp_dir().join(format!("disasm-trace-{}", std::process::id()));
        if parts.exists() {
            std::fs::remove_dir_all(&parts)
                .with_context(|| format!("clearing {}", parts.display()))?;
        }
        std::fs::create_dir_all(&parts).with_context(|| format!("creating {}", parts.display()))?;
        let names: Vec<String> = launch.processes.iter().map(|p| p.name.clone()).collect();
        for name in names {
            let part = parts.join(format!("{name}.trace.json"));
            add_args(
                launch,
                &name,
                &["--trace".to_owned(), part.display().to_string()],
            )?;
        }
        Ok(Self {
            parts,
            out: out.to_owned(),
        })
    }

    /// Merges the parts the processes wrote into the trace file, then removes them.
    pub fn finish(self) -> Result<MergeStats> {
        let started = std::time::Instant::now();
        let parts = chrome_trace::read_parts(&self.parts)?;
        let stats = chrome_trace::write(&parts, &self.out);
        let _ = std::fs::remove_dir_all(&self.parts);
        tracing::info!("trace merged in {:.3} s", started.elapsed().as_secs_f64());
        stats
    }
}
