//! The last check every command passes before it reaches the drives: refuse what cannot be
//! meant, saturate what asks for more than the drives give.
//!
//! Another process wrote the command, so nothing in it is trusted: a NaN or infinite number,
//! or a spindle mode that does not exist, refuses the whole command (the robot side then holds
//! the previous one, as for a missing command). A joint torque above its drive's limit is
//! clipped to the limit, and the state reports `TORQUE_SATURATED`, so the controller learns
//! that the arm did not get what it asked for.

use shared_types::{JointCommand, NUM_JOINTS};

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// A torque or the spindle setpoint is NaN or infinite.
    NonFinite,
    /// `spindle_mode` names no [`shared_types::SpindleMode`].
    UnknownSpindleMode(u32),
}

/// The outcome of [`check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Checked {
    /// The command may be applied; `saturated` when a torque was clipped to its limit.
    Accepted {
        /// The command with every torque within its limit.
        cmd: JointCommand,
        /// At least one torque was clipped.
        saturated: bool,
    },
    /// The command must not be applied.
    Refused(Refusal),
}

/// Why `cmd` must not reach the drives, if it must not: the refusal half of [`check`], for
/// a command that is judged but never applied (one that came late).
pub fn refusal(cmd: &JointCommand) -> Option<Refusal> {
    if !cmd.is_finite() {
        return Some(Refusal::NonFinite);
    }
    if cmd.mode().is_err() {
        return Some(Refusal::UnknownSpindleMode(cmd.spindle_mode));
    }
    None
}

/// Checks `cmd` against the drives' torque limits `limits` (Nm, positive).
pub fn check(cmd: &JointCommand, limits: &[f64; NUM_JOINTS]) -> Checked {
    if let Some(r) = refusal(cmd) {
        return Checked::Refused(r);
    }
    let mut out = *cmd;
    let mut saturated = false;
    for (tau, limit) in out.tau.iter_mut().zip(limits) {
        // max then min: a NaN limit from a broken configuration cannot panic here.
        let clipped = tau.max(-limit).min(*limit);
        saturated |= clipped != *tau;
        *tau = clipped;
    }
    Checked::Accepted {
        cmd: out,
        saturated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: [f64; NUM_JOINTS] = [90.0, 90.0, 90.0, 90.0, 30.0, 30.0, 30.0];

    #[test]
    fn a_command_within_the_limits_passes_unchanged() {
        let mut cmd = JointCommand::zero(3);
        cmd.tau = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0, 7.0];
        assert_eq!(
            check(&cmd, &LIMITS),
            Checked::Accepted {
                cmd,
                saturated: false
            }
        );
    }

    #[test]
    fn torques_above_the_limit_are_clipped_and_reported() {
        let mut cmd = JointCommand::zero(3);
        cmd.tau[0] = 500.0;
        cmd.tau[6] = -31.0;
        let Checked::Accepted {
            cmd: out,
            saturated,
        } = check(&cmd, &LIMITS)
        else {
            panic!("refused");
        };
        assert!(saturated);
        assert_eq!(out.tau[0], 90.0);
        assert_eq!(out.tau[6], -30.0);
        assert_eq!(out.tau[1..6], cmd.tau[1..6]);
    }

    #[test]
    fn non_finite_values_and_unknown_modes_are_refused() {
        let mut cmd = JointCommand::zero(3);
        cmd.tau[2] = f64::NAN;
        assert_eq!(check(&cmd, &LIMITS), Checked::Refused(Refusal::NonFinite));
        let mut cmd = JointCommand::zero(3);
        cmd.spindle_setpoint = f64::INFINITY;
        assert_eq!(check(&cmd, &LIMITS), Checked::Refused(Refusal::NonFinite));
        let mut cmd = JointCommand::zero(3);
        cmd.spindle_mode = 77;
        assert_eq!(
            check(&cmd, &LIMITS),
            Checked::Refused(Refusal::UnknownSpindleMode(77))
        );
    }
}
