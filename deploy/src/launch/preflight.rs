//! Before a set is started many times (a series of trials, a figure, a fault campaign), each
//! of its processes is asked whether it would run: its binary with the set's arguments and
//! `--check`, which loads everything it runs on (scenario, arm, tool, meshes, nets, domain)
//! and exits without joining the bus. A misspelt scenario or a missing URDF is then refused
//! once, naming the process, its command line and its own words, instead of failing in
//! every one of hundreds of trials.
//!
//! Only the workspace's own role binaries know `--check`; another program in a launch file
//! (a hardware driver) is started unchecked, as before.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::launch::binaries::resolve_binary;
use crate::launch::launch_file::{LaunchFile, ProcessSpec};

/// The binaries that take `--check` (`services::process::serve`).
const CHECKED: [&str; 5] = [
    "sim",
    "rt_controller",
    "perception",
    "planner",
    "robot_driver",
];

/// Longest a `--check` may take: it reads files and builds one world, nothing more.
const CHECK_LIMIT: Duration = Duration::from_secs(60);

/// A process of the set would not run.
#[derive(Debug, thiserror::Error)]
#[error("process '{process}' of the set would not run: `{command}`: {reason}")]
pub struct PreflightError {
    /// The process's name in the set.
    pub process: String,
    /// Its command line, as the set would start it.
    pub command: String,
    /// What it said (its stderr), or why it could not be asked.
    pub reason: String,
}

/// Asks every process of every set in `sets` whether it would run; a process with the same
/// binary and arguments in several sets is asked once. The first that would not is the error.
pub fn check_sets<'a>(
    sets: impl IntoIterator<Item = &'a LaunchFile>,
) -> Result<(), PreflightError> {
    let mut asked: Vec<(&str, &[String])> = Vec::new();
    for set in sets {
        for spec in &set.processes {
            let key = (spec.binary.as_str(), spec.args.as_slice());
            if asked.contains(&key) {
                continue;
            }
            asked.push(key);
            check_process(spec)?;
        }
    }
    Ok(())
}

fn checked(binary: &str) -> bool {
    Path::new(binary)
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| CHECKED.contains(&n))
}

fn check_process(spec: &ProcessSpec) -> Result<(), PreflightError> {
    let command = std::iter::once(spec.binary.as_str())
        .chain(spec.args.iter().map(String::as_str))
        .collect::<Vec<_>>()
        .join(" ");
    let fail = |reason: String| PreflightError {
        process: spec.name.clone(),
        command: command.clone(),
        reason,
    };
    if !checked(&spec.binary) {
        return Ok(());
    }
    let path = resolve_binary(&spec.binary).map_err(|e| fail(e.to_string()))?;
    let mut child = Command::new(&path)
        .args(&spec.args)
        .arg("--check")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| fail(format!("cannot start {}: {e}", path.display())))?;
    // Read while it runs, so a talkative check never blocks on a full pipe.
    let reader = child.stderr.take().map(|mut pipe| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = std::io::Read::read_to_string(&mut pipe, &mut text);
            text
        })
    });
    let t0 = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if t0.elapsed() > CHECK_LIMIT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(fail(format!(
                    "its --check did not end within {} s",
                    CHECK_LIMIT.as_secs()
                )));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(fail(format!("cannot wait for it: {e}"))),
        }
    };
    if status.success() {
        return Ok(());
    }
    let stderr = reader.and_then(|r| r.join().ok()).unwrap_or_default();
    let code = status
        .code()
        .map_or_else(|| status.to_string(), |c| format!("exit code {c}"));
    Err(fail(format!("{} ({code})", what_it_said(&stderr))))
}

/// The line of a failed check's stderr that says why: the option parser's `error:` line,
/// else the last line with anything on it (the process's own error).
fn what_it_said(stderr: &str) -> String {
    let lines = || stderr.lines().map(str::trim).filter(|l| !l.is_empty());
    lines()
        .find(|l| l.starts_with("error:"))
        .or_else(|| lines().next_back())
        .unwrap_or("no message")
        .to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_role_binaries_are_asked() {
        assert!(checked("sim"));
        assert!(checked("/opt/disasm/bin/rt_controller"));
        assert!(!checked("my_arm_driver"));
        assert!(!checked("/usr/bin/env"));
    }

    #[test]
    fn the_reason_is_the_parsers_error_or_the_last_word() {
        let clap = "error: invalid value 'fast' for '--method <METHOD>'\n  [possible values: neurosymbolic, classic]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            what_it_said(clap),
            "error: invalid value 'fast' for '--method <METHOD>'"
        );
        let own = "2026-01-01T00:00:00Z  INFO arm 'x'\nsim: unknown scenario 'pack-rael'\n\n";
        assert_eq!(what_it_said(own), "sim: unknown scenario 'pack-rael'");
        assert_eq!(what_it_said(""), "no message");
    }
}
