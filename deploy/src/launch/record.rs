//! `disasm run --record FILE`: a lock-step episode recorded message by message, for
//! `disasm replay` to play back.
//!
//! Recording adds `--record FILE --record-set JSON` to the simulator's arguments: the
//! simulator writes every message it sends and receives (see `recording`), and the
//! JSON, the rest of the set as launched, goes into the file's header, so a replay can start
//! that set again.

use std::path::Path;

use anyhow::{Result, bail};
use recording::RecordedProcess;

use crate::launch::launch_file::{LaunchFile, add_args};

/// The robot side that records and replays: the lock-step simulator.
pub const SIMULATOR: &str = "sim";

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
