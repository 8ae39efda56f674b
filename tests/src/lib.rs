//! Helpers for tests that start the real binaries: find them, start them with a watchdog,
//! write throw-away launch files, and check that nothing outlives a run.

pub mod conformance;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use services::Instance;
use services::peers::{InstanceResources, instance_resources};

/// The directory holding the workspace's binaries (`target/<profile>`), found from the
/// running test executable (`target/<profile>/deps/<test>`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>");
    dir.to_path_buf()
}

/// Path of workspace binary `name`; panics with the fix if it was not built.
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    assert!(
        p.is_file(),
        "{} is missing: build the workspace first (cargo build --release)",
        p.display()
    );
    p
}

/// A unique instance name for one test, so parallel tests never cross-talk.
pub fn unique_instance(test: &str) -> String {
    format!("t-{test}-{}", std::process::id())
}

/// A scratch directory for one test, emptied first.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("disasm-test-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// A launch file for the whole set with the simulator running `sim_args`.
pub fn launch_file(dir: &Path, sim_args: &[&str]) -> PathBuf {
    launch_file_for(dir, "sim", sim_args)
}

/// A launch file for the whole set with `robot_side` (`sim`, `robot_driver`) running `args`
/// and ending the run.
pub fn launch_file_for(dir: &Path, robot_side: &str, args: &[&str]) -> PathBuf {
    let args: Vec<String> = args.iter().map(|a| format!("{a:?}")).collect();
    let text = format!(
        "[run]\nends_with = \"{robot_side}\"\nstop_grace_ms = 1000\n\n\
         [[process]]\nname = \"{robot_side}\"\nargs = [{}]\n\n\
         [[process]]\nname = \"rt_controller\"\n\n\
         [[process]]\nname = \"perception\"\n\n\
         [[process]]\nname = \"planner\"\n",
        args.join(", ")
    );
    let path = dir.join("set.toml");
    std::fs::write(&path, text).expect("write launch file");
    path
}

/// A started `disasm` (or any) process with its output captured to files.
pub struct Started {
    /// The child.
    pub child: Child,
    stderr: PathBuf,
    stdout: PathBuf,
}

/// What a finished process printed and how it ended.
#[derive(Debug)]
pub struct Finished {
    /// Exit status.
    pub status: ExitStatus,
    /// Everything on stdout.
    pub stdout: String,
    /// Everything on stderr.
    pub stderr: String,
}

/// Starts `program args` with stdout and stderr going to files in `dir`.
pub fn start(program: &Path, args: &[&str], dir: &Path, tag: &str) -> Started {
    let stdout = dir.join(format!("{tag}.stdout"));
    let stderr = dir.join(format!("{tag}.stderr"));
    let child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).expect("stdout file"))
        .stderr(std::fs::File::create(&stderr).expect("stderr file"))
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", program.display()));
    Started {
        child,
        stderr,
        stdout,
    }
}

impl Started {
    /// Waits at most `limit` (a watchdog, not a performance bound); kills and panics past it.
    pub fn finish(mut self, limit: Duration) -> Finished {
        let deadline = Instant::now() + limit;
        let status = loop {
            if let Some(s) = self.child.try_wait().expect("try_wait") {
                break s;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!(
                    "process did not end within {limit:?}; stderr:\n{}",
                    read(&self.stderr)
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        Finished {
            status,
            stdout: read(&self.stdout),
            stderr: read(&self.stderr),
        }
    }

    /// What it printed on stderr so far.
    pub fn stderr_so_far(&self) -> String {
        read(&self.stderr)
    }

    /// Waits until stderr contains `needle`, at most `limit`.
    pub fn wait_for_stderr(&self, needle: &str, limit: Duration) -> String {
        let deadline = Instant::now() + limit;
        loop {
            let text = self.stderr_so_far();
            if text.contains(needle) {
                return text;
            }
            assert!(
                Instant::now() < deadline,
                "'{needle}' not seen within {limit:?}; stderr:\n{text}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

fn read(path: &Path) -> String {
    let mut s = String::new();
    if let Ok(mut f) = std::fs::File::open(path) {
        let _ = f.read_to_string(&mut s);
    }
    s
}

/// PIDs the launcher reported as `started NAME (pid N)`.
pub fn started_pids(stderr: &str) -> Vec<(String, i32)> {
    stderr
        .lines()
        .filter_map(|l| {
            let rest = &l[l.find("started ")? + 8..];
            let (name, pid) = rest.split_once(" (pid ")?;
            Some((name.to_owned(), pid.trim_end_matches(')').parse().ok()?))
        })
        .collect()
}

/// True while a process with `pid` exists and is not a zombie.
pub fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// Waits until none of `pids` is alive, at most `limit`; returns the ones still alive.
pub fn wait_all_gone(pids: &[i32], limit: Duration) -> Vec<i32> {
    let deadline = Instant::now() + limit;
    loop {
        let left: Vec<i32> = pids.iter().copied().filter(|p| alive(*p)).collect();
        if left.is_empty() || Instant::now() > deadline {
            return left;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What instance `name` still has in shared memory.
pub fn leftovers(name: &str) -> InstanceResources {
    instance_resources(&Instance::new(name).expect("instance name"))
}

/// Sends `sig` to `pid`.
pub fn signal(pid: i32, sig: i32) {
    // SAFETY: kill(2) has no memory-safety preconditions.
    unsafe { libc::kill(pid, sig) };
}

/// Reads the JSON report a process wrote.
pub fn report(dir: &Path, process: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(format!("{process}.json")))
        .unwrap_or_else(|e| panic!("report of {process}: {e}"));
    serde_json::from_str(&text).expect("report JSON")
}

/// A set started by `disasm run` from a generated launch file, caught once lock-step began.
pub struct RunningSet {
    /// Its instance name.
    pub instance: String,
    /// The test's scratch directory.
    pub dir: PathBuf,
    /// The launcher.
    pub launcher: Started,
    /// `(name, pid)` of each child, in start order.
    pub pids: Vec<(String, i32)>,
}

impl RunningSet {
    /// The PID of child `name`.
    pub fn pid(&self, name: &str) -> i32 {
        self.pids
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| *p)
            .unwrap_or_else(|| panic!("no child named {name} in {:?}", self.pids))
    }

    /// Every child's PID.
    pub fn all_pids(&self) -> Vec<i32> {
        self.pids.iter().map(|(_, p)| *p).collect()
    }
}

/// Starts the whole set (simulator with `sim_args`) as a fresh instance tagged `tag`, and
/// returns once the simulator has begun stepping (at most `watchdog`).
pub fn start_set(tag: &str, sim_args: &[&str], watchdog: Duration) -> RunningSet {
    let dir = scratch(tag);
    let instance = unique_instance(tag);
    let launch = launch_file(&dir, sim_args);
    let launch = launch.to_str().expect("utf-8 path");
    let launcher = start(
        &bin("disasm"),
        &["run", "--instance", &instance, "--launch", launch],
        &dir,
        "disasm",
    );
    let stderr = launcher.wait_for_stderr("starting lock-step", watchdog);
    let pids = started_pids(&stderr);
    assert_eq!(pids.len(), 4, "four children started:\n{stderr}");
    RunningSet {
        instance,
        dir,
        launcher,
        pids,
    }
}

/// A `disasm run` of `launch` as a fresh instance tagged `tag`, keeping the processes'
/// reports in `dir/reports-<tag>`.
pub struct ReportedRun {
    /// Its instance name.
    pub instance: String,
    /// Where the processes write their reports.
    pub reports: PathBuf,
    /// The launcher.
    pub launcher: Started,
}

/// Starts `disasm run --launch launch` with its own instance and report directory.
pub fn start_reported(launch: &Path, dir: &Path, tag: &str) -> ReportedRun {
    let instance = unique_instance(tag);
    let reports = dir.join(format!("reports-{tag}"));
    let args = [
        "run",
        "--instance",
        &instance,
        "--launch",
        launch.to_str().expect("utf-8 path"),
        "--reports",
        reports.to_str().expect("utf-8 path"),
    ];
    let launcher = start(&bin("disasm"), &args, dir, tag);
    ReportedRun {
        instance,
        reports,
        launcher,
    }
}

/// Counter `name` of a process report; panics naming it when absent.
pub fn counter(report: &serde_json::Value, name: &str) -> u64 {
    report["counters"][name]
        .as_u64()
        .unwrap_or_else(|| panic!("counter {name} in {report}"))
}

/// A Python (`$MCAP_PYTHON`, else `python3`) that imports every one of `modules`, for the
/// tests whose independent reference is a Python package; `Err` says what is missing and
/// how to install it (`install`, a pip command line).
pub fn python_with(modules: &[&str], install: &str) -> Result<String, String> {
    let python = std::env::var("MCAP_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let probe = Command::new(&python)
        .args(["-c", &format!("import {}", modules.join(", "))])
        .output();
    match probe {
        Ok(o) if o.status.success() => Ok(python),
        _ => Err(format!(
            "{python} cannot import {} ({install})",
            modules.join(" and ")
        )),
    }
}
