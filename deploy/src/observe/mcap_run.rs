//! `disasm run --mcap FILE`: the episode recorded as `--record` does (by the simulator, to
//! a file of its own unless `--record` names one) and exported to MCAP while it runs: a
//! thread of the launcher, at nice 10, follows the recording as the simulator writes it
//! ([`recording::RecordStream`]) and writes each record's messages as it comes, so little
//! is left to do when the set ends; then the log goes in with the plans from the planner's
//! report, and the file is closed. The set never waits for it: the simulator writes its
//! recording as before, and the thread only reads the file. The file is the one `disasm
//! export` writes from the same recording, byte for byte.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context as _, Result, anyhow};
use recording::RecordStream;

use crate::launch::launch_file::LaunchFile;
use crate::launch::record::record_into;
use crate::launch::supervisor::RunResult;
use crate::observe::mcap_export::{ExportSummary, Exporter, plans_of};

/// How often the thread looks for what the simulator has appended.
const FOLLOW_PERIOD: Duration = Duration::from_millis(50);

/// An MCAP file being written while the run goes on.
pub struct McapJob {
    recording: PathBuf,
    /// The recording was made for the MCAP alone and is removed afterwards.
    scratch: bool,
    /// The plans, sent when the set has ended.
    done: mpsc::Sender<Vec<String>>,
    thread: JoinHandle<Result<ExportSummary>>,
}

impl McapJob {
    /// Prepares `launch` to give `out`: records into `record` when the run records anyway
    /// (the caller has already added it), else into a scratch file; starts following it.
    pub fn prepare(launch: &mut LaunchFile, out: &Path, record: Option<&Path>) -> Result<Self> {
        let (recording, scratch) = match record {
            Some(r) => (
                std::path::absolute(r).unwrap_or_else(|_| r.to_owned()),
                false,
            ),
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
        let sim = launch
            .processes
            .iter()
            .find(|p| p.name == crate::launch::record::SIMULATOR)
            .map(|p| crate::launch::binaries::resolve_binary(&p.binary))
            .context("--mcap: the launch file has no 'sim' process")??;
        // The simulator creates the file anew; a stale one must not be followed meanwhile.
        let _ = std::fs::remove_file(&recording);
        let (done, plans) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("mcap-export".into())
            .spawn({
                let (recording, out) = (recording.clone(), out.to_owned());
                move || follow(&recording, &out, &sim, &plans)
            })
            .context("starting the MCAP writer's thread")?;
        Ok(Self {
            recording,
            scratch,
            done,
            thread,
        })
    }

    /// Finishes the MCAP file once the run `result` has ended.
    pub fn finish(self, result: &RunResult) -> Result<ExportSummary> {
        let plans = result
            .reports
            .iter()
            .find(|r| r.process == "planner")
            .map(plans_of)
            .unwrap_or_default();
        let _ = self.done.send(plans);
        let written = self
            .thread
            .join()
            .map_err(|_| anyhow!("the MCAP writer's thread panicked"))?;
        if self.scratch {
            let _ = std::fs::remove_file(&self.recording);
        }
        written
    }
}

/// Follows `recording` into `out` until the plans arrive (the set has ended), then reads
/// the rest and closes the file.
fn follow(
    recording: &Path,
    out: &Path,
    sim: &Path,
    plans: &mpsc::Receiver<Vec<String>>,
) -> Result<ExportSummary> {
    crate::observe::lower_priority("the MCAP writer");
    let mut stream: Option<RecordStream> = None;
    let mut exporter: Option<Exporter> = None;
    loop {
        let ended = match plans.recv_timeout(FOLLOW_PERIOD) {
            Ok(p) => Some(p),
            Err(mpsc::RecvTimeoutError::Timeout) => None,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(anyhow!("the run ended without finishing the MCAP file"));
            }
        };
        if stream.is_none() && recording.exists() {
            stream = Some(RecordStream::open(recording)?);
        }
        let Some(s) = stream.as_mut() else {
            if ended.is_some() {
                return Err(anyhow!(
                    "the simulator wrote no recording {} to export",
                    recording.display()
                ));
            }
            continue;
        };
        match exporter.as_mut() {
            Some(e) => feed(s, e)?,
            None => {
                // Until the header is whole there is nothing to write with: hold the first
                // records it comes with, then write them.
                let mut first = Vec::new();
                s.poll(|t, b| first.push((t, b.to_vec())))?;
                if let Some(header) = s.header() {
                    let mut e = Exporter::create(header, recording, out, sim)?;
                    for (t, b) in &first {
                        e.record(*t, b)?;
                    }
                    exporter = Some(e);
                }
            }
        }
        if let Some(plans) = ended {
            let mut e = exporter.with_context(|| {
                format!(
                    "{}: the recording ended before its header",
                    recording.display()
                )
            })?;
            if let Some(s) = stream.take() {
                let mut failed = None;
                s.finish(|t, b| {
                    if failed.is_none() {
                        failed = e.record(t, b).err();
                    }
                })?;
                if let Some(err) = failed {
                    return Err(err);
                }
            }
            return e.finish(plans);
        }
    }
}

/// Writes the records appended since the last look.
fn feed(s: &mut RecordStream, e: &mut Exporter) -> Result<()> {
    let mut failed = None;
    s.poll(|t, b| {
        if failed.is_none() {
            failed = e.record(t, b).err();
        }
    })?;
    failed.map_or(Ok(()), Err)
}
