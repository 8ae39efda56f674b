//! `disasm run --record FILE` and `disasm replay FILE`: a lock-step episode recorded message
//! by message, and played back through the real controller, perception and planner.
//!
//! Recording adds `--record FILE --record-set JSON` to the simulator's arguments: the
//! simulator writes every message it sends and receives (see `recording`), and the
//! JSON, the rest of the set as launched, goes into the file's header. A replay starts that
//! set again, with the simulator playing the recording back (`sim --replay FILE`) instead of
//! simulating, and reads the simulator's report: for each topic the set sends, how many
//! messages were recorded and replayed, how many are the same, and where they first part.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use recording::{RecordedProcess, Recording, TopicReplay};
use serde::Serialize;
use services::ProcessReport;
use services::realtime::RtArgs;

use crate::launch_file::{LaunchFile, ProcessSpec, RunSettings, add_args};

/// The robot side that records and replays: the lock-step simulator.
const SIMULATOR: &str = "sim";

/// Makes `launch` record its episode into `file`: the simulator gets the file and the rest
/// of the set. Refused for a set without the lock-step simulator, which is the one robot
/// side that records.
pub fn record_into(launch: &mut LaunchFile, file: &Path) -> Result<()> {
    let Some(sim) = launch.processes.iter().find(|p| p.name == SIMULATOR) else {
        bail!(
            "--record: {} has no '{SIMULATOR}' process; only the lock-step simulator records",
            launch.source
        );
    };
    if sim.args.iter().any(|a| a == "--realtime") {
        bail!(
            "--record: {}'s simulator runs --realtime; only a lock-step episode can be recorded and replayed",
            launch.source
        );
    }
    let set: Vec<RecordedProcess> = launch
        .processes
        .iter()
        .filter(|p| p.name != SIMULATOR)
        .map(|p| RecordedProcess {
            name: p.name.clone(),
            binary: p.binary.clone(),
            args: p.args.clone(),
        })
        .collect();
    let file = std::path::absolute(file).unwrap_or_else(|_| file.to_owned());
    add_args(
        launch,
        SIMULATOR,
        &[
            "--record".to_owned(),
            file.display().to_string(),
            "--record-set".to_owned(),
            serde_json::to_string(&set)?,
        ],
    )
}

/// The set that replays `rec`: the recorded processes (or, for a recording made without
/// the launcher, those of `fallback`), and the simulator playing the recording back.
pub fn replay_set(rec: &Recording, fallback: &LaunchFile) -> Result<LaunchFile> {
    let path = std::path::absolute(&rec.path).unwrap_or_else(|_| rec.path.clone());
    let mut processes = vec![ProcessSpec {
        name: SIMULATOR.to_owned(),
        binary: SIMULATOR.to_owned(),
        args: vec!["--replay".to_owned(), path.display().to_string()],
        rt: RtArgs::default(),
    }];
    if rec.header.set.is_empty() {
        processes.extend(
            fallback
                .processes
                .iter()
                .filter(|p| p.name != fallback.run.ends_with)
                .cloned(),
        );
    } else {
        processes.extend(rec.header.set.iter().map(|p| ProcessSpec {
            name: p.name.clone(),
            binary: p.binary.clone(),
            args: p.args.clone(),
            rt: RtArgs::default(),
        }));
    }
    Ok(LaunchFile {
        source: format!("the set recorded in {}", rec.path.display()),
        run: RunSettings {
            ends_with: SIMULATOR.to_owned(),
            stop_grace_ms: fallback.run.stop_grace_ms,
        },
        processes,
    })
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayVerdict {
    /// The recording.
    pub file: PathBuf,
    /// The recorded episode's seed.
    pub seed: u64,
    /// Ticks in the recording, and ticks the replay played.
    pub ticks_recorded: u64,
    /// Ticks the replay played.
    pub ticks_played: u64,
    /// Every topic the set sends.
    pub topics: Vec<TopicReplay>,
    /// Every command and decision the same, on the same ticks, and the episode as long.
    pub reproduced: bool,
}

/// Reads the verdict from the simulator's report of a replay.
pub fn verdict(rec: &Recording, reports: &[ProcessReport]) -> Result<ReplayVerdict> {
    let sim = reports
        .iter()
        .find(|r| r.process == SIMULATOR)
        .context("the simulator wrote no report: the replay did not finish")?;
    let count = |k: &str| sim.counters.get(k).copied();
    let topics: Vec<TopicReplay> = sim
        .records
        .iter()
        .map(|v| serde_json::from_value(v.clone()))
        .collect::<Result<_, _>>()
        .context("reading the simulator's replay records")?;
    let ticks_recorded = count("replay_ticks_recorded").context("no replay counters")?;
    let ticks_played = count("replay_ticks_played").unwrap_or(0);
    let reproduced = !topics.is_empty()
        && topics.iter().all(|t| t.divergence.is_none())
        && ticks_played == ticks_recorded
        && sim.outcome == "ok";
    Ok(ReplayVerdict {
        file: rec.path.clone(),
        seed: rec.header.episode.seed,
        ticks_recorded,
        ticks_played,
        topics,
        reproduced,
    })
}

/// The verdict as a table, with the first divergence of each topic that has one.
pub fn render(v: &ReplayVerdict) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "replay of {} (seed {}): {} of {} recorded ticks played",
        v.file.display(),
        v.seed,
        v.ticks_played,
        v.ticks_recorded
    );
    let _ = writeln!(
        out,
        "{:<22} {:>9} {:>9} {:>9}  first difference",
        "topic", "recorded", "replayed", "identical"
    );
    for t in &v.topics {
        let first = t.divergence.as_ref().map_or_else(
            || "-".to_owned(),
            |d| {
                format!(
                    "message {} (tick {} recorded, {} replayed): {}",
                    d.index,
                    d.recorded_tick.map_or("-".to_owned(), |t| t.to_string()),
                    d.replayed_tick.map_or("-".to_owned(), |t| t.to_string()),
                    d.field
                )
            },
        );
        let _ = writeln!(
            out,
            "{:<22} {:>9} {:>9} {:>9}  {first}",
            t.topic, t.recorded, t.replayed, t.identical
        );
    }
    for t in &v.topics {
        if let Some(d) = &t.divergence {
            let _ = writeln!(out, "{}, message {}:", t.topic, d.index);
            let _ = writeln!(out, "  recorded: {}", d.recorded.as_deref().unwrap_or("-"));
            let _ = writeln!(out, "  replayed: {}", d.replayed.as_deref().unwrap_or("-"));
        }
    }
    let _ = write!(
        out,
        "{}",
        if v.reproduced {
            "reproduced exactly: every command and decision, on the same ticks"
        } else {
            "NOT reproduced"
        }
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recording_is_refused_for_a_set_without_the_lock_step_simulator() {
        let mut rt = LaunchFile::parse(
            "rt.toml",
            "[run]\nends_with = \"sim\"\n[[process]]\nname = \"sim\"\nargs = [\"--realtime\"]\n",
        )
        .unwrap();
        let e = record_into(&mut rt, Path::new("x.rec")).unwrap_err();
        assert!(e.to_string().contains("--realtime"), "{e}");
        let mut driver = LaunchFile::parse(
            "d.toml",
            "[run]\nends_with = \"robot_driver\"\n[[process]]\nname = \"robot_driver\"\n",
        )
        .unwrap();
        let e = record_into(&mut driver, Path::new("x.rec")).unwrap_err();
        assert!(e.to_string().contains("no 'sim' process"), "{e}");
    }

    #[test]
    fn the_simulator_gets_the_file_and_the_rest_of_the_set() {
        let mut l = LaunchFile::default_set().unwrap();
        record_into(&mut l, Path::new("/tmp/a.rec")).unwrap();
        let sim = l.processes.iter().find(|p| p.name == "sim").unwrap();
        let at = sim.args.iter().position(|a| a == "--record").unwrap();
        assert_eq!(sim.args[at + 1], "/tmp/a.rec");
        let set: Vec<RecordedProcess> = serde_json::from_str(&sim.args[at + 3]).unwrap();
        let names: Vec<&str> = set.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["rt_controller", "perception", "planner"]);
    }
}
