//! What the robot side does with the controller's commands when it does not wait for them.
//!
//! Each tick the command of that tick either arrived before the deadline (apply it) or not
//! (hold the last one and count the miss). After [`BRAKE_AFTER_MISSES`] consecutive misses
//! the robot side brakes and stays braked until the end of the episode: a controller that
//! went silent must not leave a torque-driven arm holding an old command forever. Kept apart
//! from the bus so the policy is tested without processes.

use shared_types::{JointCommand, robot_status};

/// Consecutive missed ticks after which the robot side brakes.
pub const BRAKE_AFTER_MISSES: u32 = 20;

/// What to do with the world on this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// A fresh command of this tick: apply it.
    Apply(JointCommand),
    /// No fresh command: keep the last one applied.
    Hold,
    /// Braked: damp the joints, spindle off.
    Brake,
}

/// Counts misses and decides between apply, hold and brake.
#[derive(Debug, Clone, Default)]
pub struct CommandWatch {
    consecutive: u32,
    total_misses: u64,
    holds: u64,
    stale: u64,
    braked_at: Option<u64>,
    /// The episode is over (its end, a stop or an error): braked whatever came.
    ended: bool,
    /// The longest run of consecutive misses.
    longest_run: u32,
}

impl CommandWatch {
    /// Decides tick `tick` given the newest command of that tick that arrived in time.
    pub fn decide(&mut self, tick: u64, fresh: Option<JointCommand>) -> Action {
        match fresh {
            _ if self.ended => Action::Brake,
            Some(cmd) if self.braked_at.is_none() => {
                self.consecutive = 0;
                Action::Apply(cmd)
            }
            Some(_) => Action::Brake,
            None => {
                self.consecutive = self.consecutive.saturating_add(1);
                self.longest_run = self.longest_run.max(self.consecutive);
                self.total_misses += 1;
                if self.braked_at.is_none() && self.consecutive >= BRAKE_AFTER_MISSES {
                    self.braked_at = Some(tick);
                }
                if self.braked_at.is_some() {
                    Action::Brake
                } else {
                    self.holds += 1;
                    Action::Hold
                }
            }
        }
    }

    /// The episode ends (its last tick, a stop request or an error): from now on every tick
    /// is braked, so the arm is never left holding a command once nobody drives it. Not a
    /// miss: [`braked_at`](Self::braked_at) keeps naming only a brake for missed commands.
    pub fn end(&mut self) {
        self.ended = true;
    }

    /// The longest run of consecutive misses so far.
    pub fn longest_miss_run(&self) -> u32 {
        self.longest_run
    }

    /// True once [`end`](Self::end) was called: the episode ended braked.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Counts a command that arrived for another tick than the current one (ignored).
    pub fn stale(&mut self) {
        self.stale += 1;
    }

    /// The status bits and consecutive-miss count to publish with the next state.
    pub fn status(&self) -> (u32, u32) {
        let mut bits = robot_status::REALTIME;
        if self.braked_at.is_some() || self.ended {
            bits |= robot_status::BRAKED;
        } else if self.consecutive > 0 {
            bits |= robot_status::HOLDING_LAST_COMMAND;
        }
        (bits, self.consecutive)
    }

    /// Ticks whose command did not arrive before the deadline.
    pub fn total_misses(&self) -> u64 {
        self.total_misses
    }

    /// Ticks on which the last command was held.
    pub fn holds(&self) -> u64 {
        self.holds
    }

    /// Commands ignored because their tick was not the current one.
    pub fn stale_commands(&self) -> u64 {
        self.stale
    }

    /// The tick on which the robot side braked, if it did.
    pub fn braked_at(&self) -> Option<u64> {
        self.braked_at
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fresh_command_is_applied_and_resets_the_count() {
        let mut w = CommandWatch::default();
        assert_eq!(w.decide(0, None), Action::Hold);
        assert_eq!(
            w.status(),
            (
                robot_status::REALTIME | robot_status::HOLDING_LAST_COMMAND,
                1
            )
        );
        let cmd = JointCommand::zero(1);
        assert_eq!(w.decide(1, Some(cmd)), Action::Apply(cmd));
        assert_eq!(w.status(), (robot_status::REALTIME, 0));
        assert_eq!((w.total_misses(), w.holds()), (1, 1));
    }

    #[test]
    fn twenty_consecutive_misses_brake_for_good() {
        let mut w = CommandWatch::default();
        for t in 0..19 {
            assert_eq!(w.decide(t, None), Action::Hold, "tick {t}");
        }
        assert_eq!(w.decide(19, None), Action::Brake);
        assert_eq!(w.braked_at(), Some(19));
        assert_eq!(w.decide(20, Some(JointCommand::zero(20))), Action::Brake);
        let (bits, missed) = w.status();
        assert_ne!(bits & robot_status::BRAKED, 0);
        assert_eq!(bits & robot_status::HOLDING_LAST_COMMAND, 0);
        assert_eq!(missed, 20);
        assert_eq!((w.total_misses(), w.holds()), (20, 19));
    }

    #[test]
    fn the_end_of_an_episode_brakes_whatever_arrives() {
        let mut w = CommandWatch::default();
        assert_eq!(
            w.decide(0, Some(JointCommand::zero(0))),
            Action::Apply(JointCommand::zero(0))
        );
        w.end();
        assert_eq!(w.decide(1, Some(JointCommand::zero(1))), Action::Brake);
        let (bits, missed) = w.status();
        assert_ne!(bits & robot_status::BRAKED, 0);
        assert_eq!(missed, 0);
        assert_eq!(w.braked_at(), None, "not a brake for missed commands");
    }

    #[test]
    fn misses_that_are_not_consecutive_do_not_brake() {
        let mut w = CommandWatch::default();
        for t in 0..100 {
            let fresh = (t % 10 != 0).then(|| JointCommand::zero(t));
            assert_ne!(w.decide(t, fresh), Action::Brake);
        }
        assert_eq!(w.total_misses(), 10);
        assert_eq!(w.braked_at(), None);
    }
}
