//! The hand that strikes from outside: a thread beside the supervisor that follows the
//! robot's clock on `robot/state` (a subscriber like any observer; nobody waits for it) and
//! at the trial's tick kills or pauses the process, and a watchdog that stops a trial that
//! runs past its bound (a hang is an unsafe outcome, and must not hang the campaign).
//!
//! It leaves the bus as soon as it has struck or the robot side has gone quiet, so what the
//! instance leaves in shared memory afterwards is the set's alone.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use services::{Instance, Participant, ShutdownFlag, topics};

use super::plan::Fault;

/// What the injector saw.
#[derive(Debug, Clone, Copy, Default)]
pub struct Struck {
    /// The tick on `robot/state` when it struck (none: the episode ended first).
    pub at_tick: Option<u64>,
    /// The watchdog stopped the trial.
    pub hung: bool,
    /// The newest tick it saw.
    pub last_tick: Option<u64>,
}

/// What one injector is to do.
pub struct Strike {
    /// The trial's instance.
    pub instance: Instance,
    /// The fault: only `Kill` and `Pause` are struck from here.
    pub fault: Fault,
    /// At which tick.
    pub tick: u64,
    /// The longest the trial may take.
    pub bound: Duration,
}

/// Silence on `robot/state`, after states have come, that means the robot side is gone.
const QUIET: Duration = Duration::from_millis(300);

fn signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) on a child of the supervisor that has not been reaped: the supervisor
    // reaps only after a child ended, and `done` is set before the set's PIDs can be reused.
    unsafe { libc::kill(pid as libc::pid_t, sig) };
}

/// Runs `strike` until `done` is set: the set's PIDs come on `pids` once it has started;
/// the trial is stopped through `trial_stop` at its bound.
pub fn run(
    strike: Strike,
    pids: Receiver<Vec<(String, u32)>>,
    done: Arc<AtomicBool>,
    trial_stop: ShutdownFlag,
) -> Struck {
    let mut struck = Struck::default();
    let t0 = Instant::now();
    let target = match strike.fault {
        Fault::Kill(p) | Fault::Pause(p, _) => Some(p),
        Fault::Inject(_) => None,
    };
    let pid = target.and_then(|name| {
        let list = pids.recv_timeout(Duration::from_secs(30)).ok()?;
        list.into_iter()
            .find(|(n, _)| n == name)
            .map(|(_, pid)| pid)
    });
    let mut observer = pid.and_then(|_| {
        let p = Participant::new(&strike.instance, "chaos").ok()?;
        let rx = p.receiver(&topics::ROBOT_STATE).ok()?;
        Some((p, rx))
    });
    let mut heard = Instant::now();
    while !done.load(Ordering::Relaxed) {
        if t0.elapsed() > strike.bound && !struck.hung {
            tracing::warn!(
                "chaos: the trial runs past its bound of {} s: stopping it",
                strike.bound.as_secs()
            );
            struck.hung = true;
            trial_stop.request();
        }
        if let (Some((_, rx)), Some(pid)) = (&observer, pid) {
            while let Ok(Some(s)) = rx.try_recv() {
                struck.last_tick = Some(s.header.tick);
                heard = Instant::now();
            }
            if struck.last_tick.is_some_and(|t| t >= strike.tick) {
                struck.at_tick = struck.last_tick;
                match strike.fault {
                    Fault::Kill(_) => signal(pid, libc::SIGKILL),
                    Fault::Pause(_, ms) => {
                        signal(pid, libc::SIGSTOP);
                        std::thread::sleep(Duration::from_millis(ms));
                        signal(pid, libc::SIGCONT);
                    }
                    Fault::Inject(_) => {}
                }
                observer = None;
            } else if struck.last_tick.is_some() && heard.elapsed() > QUIET {
                // The episode ended before the fault's tick.
                observer = None;
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    struck
}
