//! SIGINT / SIGTERM as a flag that every loop of a process checks.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// The flag of this process's signal handlers, once installed: lets a wait that a signal
/// interrupted tell a stop (SIGINT, SIGTERM) from a harmless one (a SIGCONT after a pause).
static SIGNALLED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// True once SIGINT or SIGTERM reached this process (after [`ShutdownFlag::install`]).
pub fn stop_signalled() -> bool {
    SIGNALLED.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// Set once SIGINT or SIGTERM arrived. Cloning shares the flag.
#[derive(Debug, Clone)]
pub struct ShutdownFlag(Arc<AtomicBool>);

impl ShutdownFlag {
    /// Registers handlers for SIGINT and SIGTERM that set the flag.
    pub fn install() -> std::io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        signal_hook::flag::register(signal_hook::consts::SIGINT, Arc::clone(&flag))?;
        signal_hook::flag::register(signal_hook::consts::SIGTERM, Arc::clone(&flag))?;
        let _ = SIGNALLED.set(Arc::clone(&flag));
        Ok(Self(flag))
    }

    /// A flag no signal sets, for tests and in-process use.
    pub fn never() -> Self {
        Self(Arc::new(AtomicBool::new(false)))
    }

    /// True once a stop was requested.
    pub fn is_requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Requests a stop from inside the process.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}
