//! Starting, watching and stopping the process set.
//!
//! Children are started with `PR_SET_PDEATHSIG = SIGTERM`, so a launcher that is killed
//! (even with SIGKILL) takes its set down with it. A child that dies is reported by name with
//! its exit status or signal, the others get SIGTERM and, after a grace period, SIGKILL. Once
//! every child is reaped, what killed children left in shared memory is cleaned up and the
//! instance is checked for leftovers.

use std::io::{BufRead, BufReader, Write as _};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use services::peers::{InstanceResources, instance_resources};
use services::{Instance, Participant, ProcessReport, ShutdownFlag};

use crate::launch::binaries::{FindBinaryError, resolve_binary};
use crate::launch::launch_file::{LaunchFile, ProcessSpec};

/// How the run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunOutcome {
    /// The `ends_with` process finished cleanly and so did everyone else.
    Completed,
    /// SIGINT or SIGTERM stopped the run.
    Stopped,
    /// A process failed; the others were stopped.
    Failed {
        /// The first process that failed.
        process: String,
        /// Its exit status or signal, in words.
        status: String,
    },
}

/// One child's end.
#[derive(Debug, Clone)]
pub struct ChildEnd {
    /// Its name in the set.
    pub name: String,
    /// Its PID.
    pub pid: u32,
    /// Exit status or signal, in words.
    pub status: String,
    /// True for exit status 0.
    pub success: bool,
}

/// Everything the run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// How it ended.
    pub outcome: RunOutcome,
    /// The robot side of the set (the launch file's `ends_with`): its report has the verdict.
    pub robot_side: String,
    /// Each child's end, in start order.
    pub children: Vec<ChildEnd>,
    /// The reports the children wrote (a killed child writes none).
    pub reports: Vec<ProcessReport>,
    /// What the instance left in shared memory after cleanup (should be nothing).
    pub leftovers: InstanceResources,
    /// Wall time from the first start to the last exit.
    pub wall: Duration,
}

/// The run could not be started.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// A binary of the launch file was not found.
    #[error("{file}: process '{process}': {cause}")]
    Binary {
        /// Launch file.
        file: String,
        /// Process name.
        process: String,
        /// Where it was looked for.
        cause: FindBinaryError,
    },
    /// The OS refused to start it.
    #[error("cannot start '{process}' ({path}): {cause}")]
    Spawn {
        /// Process name.
        process: String,
        /// Executable path.
        path: String,
        /// The OS error.
        cause: std::io::Error,
    },
    /// The report directory could not be made.
    #[error("cannot create the report directory {dir}: {cause}")]
    ReportDir {
        /// The directory.
        dir: String,
        /// The OS error.
        cause: std::io::Error,
    },
}

/// Describes an exit status the way a user wants to read it.
pub fn describe(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        return format!("exit status {code}");
    }
    match status.signal() {
        Some(sig) => format!("killed by signal {sig} ({})", signal_name(sig)),
        None => "ended for an unknown reason".to_owned(),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGTERM => "SIGTERM",
        _ => "other",
    }
}

/// The schedule of a stop: SIGTERM at `term_at`, SIGKILL at `kill_at` to whoever is left.
struct Stopping {
    term_at: Instant,
    kill_at: Instant,
    termed: bool,
}

impl Stopping {
    /// Terminate now, kill after `grace`.
    fn now(grace: Duration) -> Self {
        let now = Instant::now();
        Self {
            term_at: now,
            kill_at: now + grace,
            termed: false,
        }
    }

    /// Let them finish on their own for `grace`, then terminate, then kill after `grace`.
    fn after(grace: Duration) -> Self {
        let now = Instant::now();
        Self {
            term_at: now + grace,
            kill_at: now + grace * 2,
            termed: false,
        }
    }
}

struct Running {
    name: String,
    child: Child,
    status: Option<ExitStatus>,
    forwarder: Option<std::thread::JoinHandle<()>>,
}

fn send_signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) with a pid we spawned and have not reaped yet (so it cannot be reused).
    unsafe { libc::kill(pid as libc::pid_t, sig) };
}

/// Starts the set of `launch` as instance `instance`, writing process reports into
/// `report_dir`, and supervises it until it ends.
pub fn run_set(
    launch: &LaunchFile,
    instance: &Instance,
    report_dir: &Path,
    stop: &ShutdownFlag,
    output: ChildOutput,
) -> Result<RunResult, StartError> {
    run_set_observed(launch, instance, report_dir, stop, output, |_| {})
}

/// [`run_set`], telling `started` each process's name and PID once all are started (a
/// fault campaign signals them).
pub fn run_set_observed(
    launch: &LaunchFile,
    instance: &Instance,
    report_dir: &Path,
    stop: &ShutdownFlag,
    output: ChildOutput,
    started: impl FnOnce(&[(String, u32)]),
) -> Result<RunResult, StartError> {
    // A set among many (trials) keeps its comings and goings out of the terminal.
    let note = |msg: String| match output {
        ChildOutput::Terminal => tracing::info!("{msg}"),
        ChildOutput::Files => tracing::debug!("{msg}"),
    };
    std::fs::create_dir_all(report_dir).map_err(|cause| StartError::ReportDir {
        dir: report_dir.display().to_string(),
        cause,
    })?;
    // Resolve every binary first: a typo fails before anything starts.
    let mut paths = Vec::new();
    for spec in &launch.processes {
        let path = resolve_binary(&spec.binary).map_err(|cause| StartError::Binary {
            file: launch.source.clone(),
            process: spec.name.clone(),
            cause,
        })?;
        paths.push(path);
    }
    // Remove what earlier, killed runs left behind before we start.
    cleanup_dead(instance);

    let t0 = Instant::now();
    let mut running: Vec<Running> = Vec::new();
    for (spec, path) in launch.processes.iter().zip(&paths) {
        match spawn(spec, path, instance, report_dir, output) {
            Ok(r) => {
                note(format!("started {} (pid {})", r.name, r.child.id()));
                running.push(r);
            }
            Err(e) => {
                stop_all(
                    &mut running,
                    Duration::from_millis(launch.run.stop_grace_ms),
                );
                return Err(e);
            }
        }
    }

    let pids: Vec<(String, u32)> = running
        .iter()
        .map(|r| (r.name.clone(), r.child.id()))
        .collect();
    started(&pids);
    let grace = Duration::from_millis(launch.run.stop_grace_ms);
    let mut outcome: Option<RunOutcome> = None;
    let mut stopping: Option<Stopping> = None;
    let mut ended: Vec<(usize, ExitStatus)> = Vec::with_capacity(running.len());
    loop {
        ended.clear();
        for (i, r) in running.iter_mut().enumerate() {
            if r.status.is_none()
                && let Ok(Some(status)) = r.child.try_wait()
            {
                ended.push((i, status));
            }
        }
        causes_first(&mut ended);
        for &(i, status) in &ended {
            let r = &mut running[i];
            r.status = Some(status);
            let described = describe(status);
            let pid = r.child.id();
            let terminated = stopping.as_ref().is_some_and(|s| s.termed);
            if status.success() {
                note(format!("{} (pid {pid}) exited cleanly", r.name));
                if r.name == launch.run.ends_with && stopping.is_none() {
                    stopping = Some(Stopping::after(grace));
                }
            } else if outcome.is_none() && !terminated {
                tracing::error!(
                    "{} (pid {pid}) died: {described}; stopping the others",
                    r.name
                );
                outcome = Some(RunOutcome::Failed {
                    process: r.name.clone(),
                    status: described,
                });
                stopping = Some(Stopping::now(grace));
            } else {
                tracing::warn!("{} (pid {pid}) ended: {described}", r.name);
            }
        }
        if stop.is_requested() && outcome.is_none() {
            tracing::info!("stop requested: stopping the set");
            outcome = Some(RunOutcome::Stopped);
            stopping = Some(Stopping::now(grace));
        }
        if running.iter().all(|r| r.status.is_some()) {
            break;
        }
        if let Some(s) = &mut stopping {
            let now = Instant::now();
            if !s.termed && now >= s.term_at {
                for r in running.iter().filter(|r| r.status.is_none()) {
                    note(format!(
                        "sending SIGTERM to {} (pid {})",
                        r.name,
                        r.child.id()
                    ));
                    send_signal(r.child.id(), libc::SIGTERM);
                }
                s.termed = true;
            } else if s.termed && now >= s.kill_at {
                for r in running.iter_mut().filter(|r| r.status.is_none()) {
                    tracing::warn!(
                        "{} (pid {}) ignored SIGTERM: sending SIGKILL",
                        r.name,
                        r.child.id()
                    );
                    let _ = r.child.kill();
                }
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let wall = t0.elapsed();

    let mut children = Vec::new();
    for r in &mut running {
        if let Some(f) = r.forwarder.take() {
            let _ = f.join();
        }
        let status = r
            .status
            .expect("loop ends only when every child has a status");
        children.push(ChildEnd {
            name: r.name.clone(),
            pid: r.child.id(),
            status: describe(status),
            success: status.success(),
        });
    }
    let outcome = outcome.unwrap_or_else(|| match children.iter().find(|c| !c.success) {
        Some(c) => RunOutcome::Failed {
            process: c.name.clone(),
            status: c.status.clone(),
        },
        None => RunOutcome::Completed,
    });
    cleanup_dead(instance);
    let leftovers = instance_resources(instance);
    let reports = launch
        .processes
        .iter()
        .filter_map(|spec| {
            ProcessReport::read(&report_dir.join(format!("{}.json", spec.name))).ok()
        })
        .collect();
    Ok(RunResult {
        outcome,
        robot_side: launch.run.ends_with.clone(),
        children,
        reports,
        leftovers,
        wall,
    })
}

/// Orders the children seen ending in one poll so that those killed by a signal come first,
/// each group in start order: when others ended in the same poll they exited on losing the
/// killed one (a descheduled launcher can see both at once), and the report names the cause.
fn causes_first(ended: &mut [(usize, ExitStatus)]) {
    ended.sort_by_key(|&(i, status)| (status.signal().is_none(), i));
}

/// Removes the shared-memory resources of every dead node (killed children are reaped by now,
/// so iceoryx2 can tell they are dead).
fn cleanup_dead(instance: &Instance) {
    match Participant::new(instance, "launcher") {
        Ok(p) => drop(p),
        Err(e) => tracing::warn!("cannot check for stale resources: {e}"),
    }
}

/// Where the children's stderr (their logs) goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChildOutput {
    /// To the launcher's stderr, each line prefixed with the process's name (one run).
    Terminal,
    /// To `<report dir>/<process>.log` (one of many runs: trials keep a failed trial's).
    Files,
}

fn spawn(
    spec: &ProcessSpec,
    path: &PathBuf,
    instance: &Instance,
    report_dir: &Path,
    output: ChildOutput,
) -> Result<Running, StartError> {
    let report = report_dir.join(format!("{}.json", spec.name));
    let _ = std::fs::remove_file(&report);
    let mut cmd = Command::new(path);
    cmd.args(&spec.args)
        .arg("--instance")
        .arg(instance.as_str())
        .arg("--report")
        .arg(&report)
        .args(spec.rt.to_flags())
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    let parent = std::process::id() as libc::pid_t;
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid, _exit).
    unsafe {
        cmd.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            // The launcher may have died before prctl took effect.
            if libc::getppid() != parent {
                libc::_exit(1);
            }
            Ok(())
        });
    }
    let mut child = cmd.spawn().map_err(|cause| StartError::Spawn {
        process: spec.name.clone(),
        path: path.display().to_string(),
        cause,
    })?;
    let log = match output {
        ChildOutput::Terminal => None,
        ChildOutput::Files => {
            let path = report_dir.join(format!("{}.log", spec.name));
            match std::fs::File::create(&path) {
                Ok(f) => Some(f),
                Err(e) => {
                    tracing::warn!(
                        "cannot write {}: {e}; its log goes to stderr",
                        path.display()
                    );
                    None
                }
            }
        }
    };
    let forwarder = child.stderr.take().map(|stderr| {
        let name = spec.name.clone();
        std::thread::spawn(move || {
            let mut log = log.map(std::io::BufWriter::new);
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                match log.as_mut() {
                    Some(f) => {
                        let _ = writeln!(f, "{line}");
                    }
                    None => eprintln!("{name:>13} | {line}"),
                }
            }
        })
    });
    Ok(Running {
        name: spec.name.clone(),
        child,
        status: None,
        forwarder,
    })
}

fn stop_all(running: &mut [Running], grace: Duration) {
    for r in running.iter() {
        send_signal(r.child.id(), libc::SIGTERM);
    }
    let until = Instant::now() + grace;
    for r in running.iter_mut() {
        while Instant::now() < until {
            if let Ok(Some(_)) = r.child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let _ = r.child.kill();
        let _ = r.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_killed_by_a_signal_is_the_cause_among_those_ending_in_one_poll() {
        let exited = |code: i32| ExitStatus::from_raw(code << 8);
        let killed = |sig: i32| ExitStatus::from_raw(sig);
        // The simulator (0) exited on losing the planner (3), which was killed.
        let mut ended = vec![(0, exited(1)), (2, exited(0)), (3, killed(libc::SIGKILL))];
        causes_first(&mut ended);
        let order: Vec<usize> = ended.iter().map(|&(i, _)| i).collect();
        assert_eq!(order, [3, 0, 2]);
        assert_eq!(describe(ended[0].1), "killed by signal 9 (SIGKILL)");
        // Among exits alone, start order stands.
        let mut exits = vec![(2, exited(2)), (1, exited(1))];
        causes_first(&mut exits);
        assert_eq!(exits[0].0, 1);
    }
}
