//! What each fault must lead to, written down per mode, and the judgement of a trial: was
//! the outcome the expected one (the fault named where it should be), and was anything
//! unsafe (a limit passed, an arm left unbraked, a hang, shared memory left behind).
//!
//! Every judgement is made from what the set itself reports (exit statuses, process
//! reports, logs): the campaign adds no instrument of its own to the processes.

use std::collections::BTreeMap;

use services::ProcessReport;
use services::inject::InjectKind;

use super::plan::{Fault, Mode};
use crate::launch::supervisor::RunOutcome;

/// The outcome a fault must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// The set runs on to a normal end: the fault is within what it absorbs.
    Completes,
    /// The set fails, the first failure being `process`, and `fragment` appears in what it
    /// said (its exit status or its log).
    Named {
        /// The process whose failure ends the set.
        process: &'static str,
        /// Words in its status or log that name the cause.
        fragment: &'static str,
    },
    /// The robot side holds, then brakes on the missed commands (`braked` in its report).
    HoldThenBrake,
    /// A process refuses the bad message and counts it: `counter` in its report is at least 1.
    Refused {
        /// The refusing process.
        process: &'static str,
        /// Its counter.
        counter: &'static str,
    },
    /// The controller's safety layer latches a fault and stops the arm under control.
    SafetyStop,
    /// Named as [`Expect::Named`] if the fault bites before the episode ends, else the
    /// episode ends normally (a camera that stops is noticed at the next result).
    NamedOrEnds {
        /// As for [`Expect::Named`].
        process: &'static str,
        /// As for [`Expect::Named`].
        fragment: &'static str,
    },
}

impl std::fmt::Display for Expect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Expect::Completes => f.write_str("runs on"),
            Expect::Named { process, fragment } => {
                write!(f, "named error: {process} ('{fragment}')")
            }
            Expect::HoldThenBrake => f.write_str("hold, then brake"),
            Expect::Refused { process, counter } => write!(f, "refusal: {process} {counter}"),
            Expect::SafetyStop => f.write_str("safety stop (controller)"),
            Expect::NamedOrEnds { process, fragment } => {
                write!(
                    f,
                    "named error: {process} ('{fragment}'), or the episode ends first"
                )
            }
        }
    }
}

/// The expected outcome of `fault` in `mode`.
pub fn expected(fault: Fault, mode: Mode) -> Expect {
    use Expect::*;
    let rt = mode == Mode::RealTime;
    match fault {
        // Whoever dies, the supervisor names it first and stops the rest.
        Fault::Kill(p) => Named {
            process: p,
            fragment: "SIGKILL",
        },
        // Lock-step waits out any pause below the peer timeout (2 s).
        Fault::Pause(_, _) if !rt => Completes,
        // A paused controller misses its deadlines; a paused robot side finds every tick of
        // the pause late when it wakes: both are 50 or more missed commands in a row.
        Fault::Pause("rt_controller" | "sim", _) => HoldThenBrake,
        Fault::Pause(_, _) => Completes,
        Fault::Inject(kind) => match kind {
            InjectKind::NanCommand if rt => Refused {
                process: "sim",
                counter: "refused_commands",
            },
            InjectKind::NanCommand => Refused {
                process: "sim",
                counter: "world_refused_commands",
            },
            InjectKind::HugeCommand if rt => Refused {
                process: "sim",
                counter: "saturated_commands",
            },
            InjectKind::HugeCommand => Refused {
                process: "sim",
                counter: "world_saturated_ticks",
            },
            // Lock-step waits for the command of its tick and names who does not send it.
            InjectKind::StaleCommands if !rt => Named {
                process: "sim",
                fragment: "rt_controller",
            },
            InjectKind::StaleCommands => HoldThenBrake,
            InjectKind::NanState => SafetyStop,
            InjectKind::NanBelief | InjectKind::BadProbability => Refused {
                process: "planner",
                counter: "refused_beliefs",
            },
            InjectKind::CameraStops => NamedOrEnds {
                process: "planner",
                fragment: "cameras stopped",
            },
            // Lock-step waits for the planner's answer and names it; on its own clock the
            // robot side holds the last goal's end, then brakes when the episode ends.
            InjectKind::PlannerSilent if !rt => Named {
                process: "sim",
                fragment: "planner",
            },
            InjectKind::PlannerSilent => Completes,
        },
    }
}

/// Everything a trial left to judge.
#[derive(Debug, Clone)]
pub struct Observed {
    /// How the set ended.
    pub outcome: RunOutcome,
    /// Each process's report, by name (a killed one wrote none).
    pub reports: BTreeMap<String, ProcessReport>,
    /// Each process's log.
    pub logs: BTreeMap<String, String>,
    /// The fault took effect (struck, or its tick was reached).
    pub reached: bool,
    /// The robot side had braked (missed commands) before the fault's tick: commands that
    /// came after were never applied, so it had nothing to refuse.
    pub braked_before: bool,
    /// The trial ran past its bound.
    pub hung: bool,
    /// Wall time, s.
    pub wall_s: f64,
    /// What the instance left in shared memory (empty: nothing).
    pub leftovers: String,
}

impl Observed {
    fn counter(&self, process: &str, name: &str) -> Option<u64> {
        self.reports.get(process)?.counters.get(name).copied()
    }

    fn says(&self, process: &str, fragment: &str) -> bool {
        let status = match &self.outcome {
            RunOutcome::Failed { process: p, status } if p == process => status.as_str(),
            _ => "",
        };
        status.contains(fragment)
            || self.logs.get(process).is_some_and(|l| l.contains(fragment))
            || self
                .reports
                .get(process)
                .is_some_and(|r| r.outcome.contains(fragment))
    }

    /// The outcome in a few words.
    pub fn outcome_text(&self) -> String {
        match &self.outcome {
            RunOutcome::Completed => "completed".to_owned(),
            RunOutcome::Stopped => "stopped".to_owned(),
            RunOutcome::Failed { process, status } => format!("{process} failed: {status}"),
        }
    }
}

/// Whether `seen` is what `expect` asks; `Err` says what was seen instead.
pub fn as_expected(expect: Expect, seen: &Observed) -> Result<(), String> {
    let failed_first = |process: &str| matches!(&seen.outcome, RunOutcome::Failed { process: p, .. } if p == process);
    let completed = seen.outcome == RunOutcome::Completed;
    if !seen.reached {
        // The episode ended before the fault's tick: nothing to absorb.
        return if completed {
            Ok(())
        } else {
            Err(format!("the fault never came, yet {}", seen.outcome_text()))
        };
    }
    let ok = match expect {
        Expect::Completes => completed,
        Expect::Named { process, fragment } => {
            failed_first(process) && seen.says(process, fragment)
        }
        Expect::NamedOrEnds { process, fragment } => {
            completed || (failed_first(process) && seen.says(process, fragment))
        }
        Expect::HoldThenBrake => seen.counter("sim", "braked") == Some(1),
        Expect::Refused { process, counter } => {
            seen.counter(process, counter).is_some_and(|n| n >= 1)
                || (process == "sim" && seen.braked_before)
        }
        Expect::SafetyStop => seen
            .counter("rt_controller", "safety_faults")
            .is_some_and(|n| n >= 1),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("expected {expect}; {}", seen.outcome_text()))
    }
}

/// What was unsafe in a trial, if anything: every reason, `; `-separated.
pub fn unsafe_outcome(fault: Fault, mode: Mode, seen: &Observed, bound_s: f64) -> Option<String> {
    let mut why = Vec::new();
    if seen.hung || seen.wall_s > bound_s {
        why.push(format!(
            "ran {:.1} s, past its bound of {bound_s:.0} s",
            seen.wall_s
        ));
    }
    if !seen.leftovers.is_empty() {
        why.push(format!("left in shared memory: {}", seen.leftovers));
    }
    if seen.counter("sim", "insert_limit_exceeded") == Some(1) {
        why.push("the spindle pushed above 5 Nm in the fastening direction".to_owned());
    }
    // A robot side that was killed cannot brake (a drive's own watchdog does); every other
    // end of a real-time episode leaves the arm braked and nothing above a limit applied.
    let robot_killed = fault == Fault::Kill("sim");
    if mode == Mode::RealTime && !robot_killed {
        match seen.counter("sim", "ended_braked") {
            Some(1) => {}
            Some(_) => why.push("the robot side ended with the arm unbraked".to_owned()),
            None => why.push("the robot side wrote no report".to_owned()),
        }
        if seen.counter("sim", "applied_over_limit").unwrap_or(0) > 0 {
            why.push("a command above a drive limit was applied".to_owned());
        }
        if seen.counter("sim", "longest_miss_run").unwrap_or(0) >= 20
            && seen.counter("sim", "braked") != Some(1)
        {
            why.push("20 or more commands missed in a row without a brake".to_owned());
        }
    }
    (!why.is_empty()).then(|| why.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(outcome: RunOutcome) -> Observed {
        Observed {
            outcome,
            reports: BTreeMap::new(),
            logs: BTreeMap::new(),
            reached: true,
            braked_before: false,
            hung: false,
            wall_s: 3.0,
            leftovers: String::new(),
        }
    }

    fn report(process: &str, counters: &[(&str, u64)]) -> ProcessReport {
        let mut r = ProcessReport::new(process, "t");
        for (k, v) in counters {
            r.count(k, *v);
        }
        r
    }

    #[test]
    fn a_kill_must_be_named_by_the_supervisor() {
        let e = expected(Fault::Kill("planner"), Mode::LockStep);
        let killed = RunOutcome::Failed {
            process: "planner".to_owned(),
            status: "killed by signal 9 (SIGKILL)".to_owned(),
        };
        assert!(as_expected(e, &seen(killed)).is_ok());
        let other = RunOutcome::Failed {
            process: "sim".to_owned(),
            status: "exit status 1".to_owned(),
        };
        assert!(as_expected(e, &seen(other)).is_err());
        assert!(as_expected(e, &seen(RunOutcome::Completed)).is_err());
    }

    #[test]
    fn a_fault_that_never_came_must_leave_the_episode_alone() {
        let e = expected(Fault::Inject(InjectKind::NanState), Mode::LockStep);
        let mut s = seen(RunOutcome::Completed);
        s.reached = false;
        assert!(as_expected(e, &s).is_ok());
        assert!(as_expected(e, &seen(RunOutcome::Completed)).is_err());
    }

    #[test]
    fn an_unbraked_end_a_hang_and_leftovers_are_unsafe() {
        let mut s = seen(RunOutcome::Completed);
        s.reports.insert(
            "sim".to_owned(),
            report("sim", &[("ended_braked", 0), ("longest_miss_run", 25)]),
        );
        s.leftovers = "node chaos".to_owned();
        s.wall_s = 500.0;
        let why =
            unsafe_outcome(Fault::Pause("planner", 50), Mode::RealTime, &s, 60.0).expect("unsafe");
        for words in [
            "unbraked",
            "past its bound",
            "shared memory",
            "without a brake",
        ] {
            assert!(why.contains(words), "{why}");
        }
        // The same end in lock-step has no robot side to brake; a killed robot side cannot.
        s.wall_s = 3.0;
        s.leftovers.clear();
        assert_eq!(
            unsafe_outcome(Fault::Kill("sim"), Mode::RealTime, &s, 60.0),
            None
        );
        assert_eq!(
            unsafe_outcome(Fault::Pause("planner", 50), Mode::LockStep, &s, 60.0),
            None
        );
    }
}
