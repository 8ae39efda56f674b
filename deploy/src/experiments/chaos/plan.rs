//! The campaign's trials: which fault, in which mode, at which tick, all drawn from the
//! campaign's seed, so the same seed gives the same campaign.
//!
//! The faults go round in a fixed order (every kind as often as the others), the mode
//! alternates per round (lock-step, then real time), and the tick of each is drawn uniformly
//! from the part of the episode where primitives run.

use std::fmt;

use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::SplitMix64;
use services::inject::InjectKind;

/// The processes of the set a fault can hit from outside.
pub const PROCESSES: [&str; 4] = ["sim", "rt_controller", "perception", "planner"];

/// The pauses (SIGSTOP, then SIGCONT), ms.
pub const PAUSES_MS: [u64; 2] = [50, 500];

/// How the set keeps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mode {
    /// The simulator holds every tick for its peers.
    LockStep,
    /// The simulator on its own 1 kHz wall clock (`sim --realtime`).
    RealTime,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Mode::LockStep => "lock-step",
            Mode::RealTime => "real time",
        })
    }
}

/// One fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// SIGKILL of the process.
    Kill(&'static str),
    /// SIGSTOP of the process for this many ms, then SIGCONT.
    Pause(&'static str, u64),
    /// A message made bad by its own publisher (`--inject`).
    Inject(InjectKind),
}

impl Fault {
    /// Every fault of a round, in order.
    pub fn all() -> Vec<Fault> {
        let mut all: Vec<Fault> = PROCESSES.iter().map(|p| Fault::Kill(p)).collect();
        for ms in PAUSES_MS {
            all.extend(PROCESSES.iter().map(|p| Fault::Pause(p, ms)));
        }
        all.extend(InjectKind::ALL.iter().map(|(_, k, _)| Fault::Inject(*k)));
        all
    }

    /// The process the fault hits (for an injection, the one that publishes the message).
    pub fn process(&self) -> &'static str {
        match self {
            Fault::Kill(p) | Fault::Pause(p, _) => p,
            Fault::Inject(k) if k.process() == services::inject::ROBOT_SIDE => "sim",
            Fault::Inject(k) => k.process(),
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Kill(p) => write!(f, "kill -9 {p}"),
            Fault::Pause(p, ms) => write!(f, "SIGSTOP {p} {ms} ms"),
            Fault::Inject(k) => write!(f, "{} ({})", k.name(), self.process()),
        }
    }
}

/// One trial of the campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChaosTrial {
    /// Its place in the campaign.
    pub index: usize,
    /// The episode's seed.
    pub seed: u64,
    /// How the set keeps time.
    pub mode: Mode,
    /// What goes wrong.
    pub fault: Fault,
    /// At which tick of the robot's clock.
    pub tick: u64,
}

/// Ticks a fault may come at: after the first goals have started, before a short episode
/// ends (lock-step episodes of the scenario take 6-12 s of the robot's clock; a real-time one
/// runs `realtime_ticks`).
fn tick_range(mode: Mode, realtime_ticks: u64) -> (u64, u64) {
    match mode {
        Mode::LockStep => (300, 6_000),
        Mode::RealTime => (300, realtime_ticks.saturating_sub(1_500).max(301)),
    }
}

/// The campaign of `trials` trials from `seed`.
pub fn plan(trials: usize, seed: u64, realtime_ticks: u64) -> Vec<ChaosTrial> {
    let faults = Fault::all();
    let mut rng = SplitMix64::seed_from_u64(seed);
    (0..trials)
        .map(|index| {
            let round = index / faults.len();
            let mode = if round.is_multiple_of(2) {
                Mode::LockStep
            } else {
                Mode::RealTime
            };
            let (lo, hi) = tick_range(mode, realtime_ticks);
            let tick = lo + rng.next_u64() % (hi - lo);
            ChaosTrial {
                index,
                seed: seed.wrapping_add(index as u64),
                mode,
                fault: faults[index % faults.len()],
                tick,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fault_comes_in_both_modes_and_the_same_seed_gives_the_same_campaign() {
        let n = Fault::all().len();
        assert_eq!(n, 4 + 8 + InjectKind::ALL.len());
        let a = plan(2 * n, 7, 6_000);
        assert_eq!(a, plan(2 * n, 7, 6_000));
        assert_ne!(a, plan(2 * n, 8, 6_000));
        for f in Fault::all() {
            for m in [Mode::LockStep, Mode::RealTime] {
                assert_eq!(
                    a.iter().filter(|t| t.fault == f && t.mode == m).count(),
                    1,
                    "{f} {m}"
                );
            }
        }
        for t in &a {
            let (lo, hi) = tick_range(t.mode, 6_000);
            assert!((lo..hi).contains(&t.tick), "{t:?}");
        }
    }
}
