//! A 1 kHz wall clock for the robot side: absolute deadlines on `CLOCK_MONOTONIC`.
//!
//! Deadline k is `start + k * period`, computed from the start and never from the previous
//! wake-up, so lateness on one tick does not shift the ones after it (no drift). Sleeping is
//! `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`: the kernel wakes us at the instant, not
//! after a relative interval that began whenever we happened to call it.

use std::time::Duration;

use services::clock::monotonic_ns;

/// Paces a loop to absolute deadlines `start + k * period`.
#[derive(Debug, Clone)]
pub struct Pacer {
    start_ns: u64,
    period_ns: u64,
}

impl Pacer {
    /// A pacer whose deadline 0 is now. Also asks the kernel for the smallest timer slack
    /// for this thread: the default 50 us would be added to every wake-up of a normal
    /// (non-SCHED_FIFO) thread.
    pub fn start_now(period: Duration) -> Self {
        // SAFETY: PR_SET_TIMERSLACK takes one integer argument and touches no memory of ours.
        let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
        if rc != 0 {
            tracing::warn!(
                "cannot lower the timer slack: {}",
                std::io::Error::last_os_error()
            );
        }
        Self {
            start_ns: monotonic_ns(),
            period_ns: period.as_nanos().max(1) as u64,
        }
    }

    /// Absolute `CLOCK_MONOTONIC` time of deadline `k`, ns.
    pub fn deadline_ns(&self, k: u64) -> u64 {
        self.start_ns
            .saturating_add(k.saturating_mul(self.period_ns))
    }

    /// Sleeps until deadline `k` (at once if it has passed) and returns how late the wake-up
    /// was, ns.
    pub fn sleep_until(&self, k: u64) -> u64 {
        let deadline = self.deadline_ns(k);
        sleep_until_ns(deadline);
        monotonic_ns().saturating_sub(deadline)
    }
}

/// Sleeps until `CLOCK_MONOTONIC` reads `deadline_ns`; retries after signals.
fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; with TIMER_ABSTIME the remainder argument is
        // unused and may be null.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_absolute_multiples_of_the_period() {
        let p = Pacer::start_now(Duration::from_millis(1));
        assert_eq!(p.deadline_ns(5) - p.deadline_ns(0), 5_000_000);
        assert_eq!(p.deadline_ns(1000) - p.deadline_ns(999), 1_000_000);
    }

    #[test]
    fn a_passed_deadline_returns_at_once_and_reports_lateness() {
        let p = Pacer::start_now(Duration::from_millis(1));
        std::thread::sleep(Duration::from_millis(3));
        // Deadline 1 passed about 2 ms ago.
        assert!(p.sleep_until(1) >= 1_000_000);
    }

    #[test]
    fn sleeping_reaches_the_deadline() {
        let p = Pacer::start_now(Duration::from_millis(1));
        p.sleep_until(2);
        assert!(monotonic_ns() >= p.deadline_ns(2));
    }
}
