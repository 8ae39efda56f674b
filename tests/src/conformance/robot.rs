//! The robot side under test: which binary, with which flags, started as a real child process.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::bin;

/// One robot-side implementation: how to start it so that it waits for the controller only.
#[derive(Debug, Clone)]
pub struct RobotSide {
    /// How failures name it, e.g. `sim --realtime`.
    pub name: String,
    /// The executable.
    pub program: PathBuf,
    /// Its flags (the suite adds `--instance` and `--report`).
    pub args: Vec<String>,
    /// The arm it drives, with its tool (the stand-in controller holds the arm with its
    /// model).
    pub arm: robot_model::ArmSource,
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|a| (*a).to_owned()).collect()
}

impl RobotSide {
    /// The simulator on its own clock, in the scenario with the bolt where the task says.
    pub fn sim_realtime() -> Self {
        Self {
            name: "sim --realtime".to_owned(),
            program: bin("sim"),
            args: strings(&[
                "--realtime",
                "--scenario",
                "accurate",
                "--peers",
                "rt_controller",
                "--duration-s",
                "120",
            ]),
            arm: robot_model::ArmSource::builtin(),
        }
    }

    /// The simulator-free model driver with its shipped cell.
    pub fn model_driver() -> Self {
        Self {
            name: "robot_driver".to_owned(),
            program: bin("robot_driver"),
            args: strings(&["--peers", "rt_controller", "--duration-s", "120"]),
            arm: robot_model::ArmSource::builtin(),
        }
    }

    /// The robot side named by the environment, for one outside this workspace (a hardware
    /// driver): `ROBOT_SIDE_UNDER_TEST` is its command line (the program's absolute path,
    /// then the flags that make it wait for the controller only; split on whitespace), `ROBOT_SIDE_URDF` its
    /// arm's URDF (default: the shipped arm). `None` when the variable is not set.
    pub fn from_env() -> Option<Self> {
        let line = std::env::var("ROBOT_SIDE_UNDER_TEST").ok()?;
        let mut words = line.split_whitespace().map(str::to_owned);
        let program = PathBuf::from(words.next()?);
        let arm = robot_model::ArmSource {
            urdf: robot_model::UrdfSource::from_option(
                std::env::var_os("ROBOT_SIDE_URDF")
                    .map(PathBuf::from)
                    .as_deref(),
            ),
            ..Default::default()
        };
        Some(Self {
            name: line.clone(),
            program,
            args: words.collect(),
            arm,
        })
    }

    /// The same implementation with `args` added to its flags.
    pub fn with_args(mut self, args: &[&str]) -> Self {
        self.args.extend(strings(args));
        self
    }

    /// The same implementation with an episode of `seconds` (its `--duration-s` replaced,
    /// or given).
    pub fn with_duration_s(mut self, seconds: f64) -> Self {
        let value = seconds.to_string();
        match self.args.iter().position(|a| a == "--duration-s") {
            Some(i) if i + 1 < self.args.len() => self.args[i + 1] = value,
            _ => self.args.extend(["--duration-s".to_owned(), value]),
        }
        self
    }

    /// The same implementation with one duty broken on purpose (`--fault NAME`).
    pub fn with_fault(mut self, fault: &str) -> Self {
        self.name = format!("{} --fault {fault}", self.name);
        self.args.extend(["--fault".to_owned(), fault.to_owned()]);
        self
    }
}

/// A started robot side; killed when dropped if it is still running.
pub struct RobotProcess {
    child: Child,
    stderr: PathBuf,
    status: Option<ExitStatus>,
}

impl RobotProcess {
    /// Starts `side` as instance `instance`, its stderr and report in `dir`.
    pub fn start(side: &RobotSide, instance: &str, dir: &Path) -> Result<Self, String> {
        let stderr = dir.join("robot.stderr");
        let file = std::fs::File::create(&stderr)
            .map_err(|e| format!("cannot create {}: {e}", stderr.display()))?;
        let child = Command::new(&side.program)
            .args(&side.args)
            .arg("--instance")
            .arg(instance)
            .arg("--report")
            .arg(dir.join("robot.json"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", side.program.display()))?;
        Ok(Self {
            child,
            stderr,
            status: None,
        })
    }

    /// Its PID.
    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Its exit status if it has ended.
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
    }

    /// Waits at most `limit` for it to end.
    pub fn wait(&mut self, limit: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + limit;
        while Instant::now() < deadline {
            if let Some(s) = self.exited() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.exited()
    }

    /// Sends `sig`.
    pub fn signal(&self, sig: i32) {
        crate::signal(self.pid(), sig);
    }

    /// The last `lines` lines of its stderr, for failure messages.
    pub fn stderr_tail(&self, lines: usize) -> String {
        let text = std::fs::read_to_string(&self.stderr).unwrap_or_default();
        let all: Vec<&str> = text.lines().collect();
        all[all.len().saturating_sub(lines)..].join("\n")
    }

    /// Asks it to stop (SIGTERM) and waits, then kills it if it would not.
    pub fn stop(&mut self) {
        if self.exited().is_none() {
            self.signal(libc::SIGTERM);
            if self.wait(Duration::from_secs(5)).is_none() {
                let _ = self.child.kill();
                self.status = self.child.wait().ok();
            }
        }
    }
}

impl Drop for RobotProcess {
    fn drop(&mut self) {
        if self.exited().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
