//! The controller's side of a fault campaign (`--inject`, see `services::inject`): the
//! command it sends made bad on purpose, after the safety layer, as a corrupted bus or a
//! broken controller would send it, so the robot side's own checks are what stand between it
//! and the drives. Off in every real run.

use services::inject::{InjectKind, Injection, STALE_BURST};
use shared_types::{JointCommand, NUM_JOINTS};

/// How far back a stale command's tick is.
const STALE_BY: u64 = 3;

/// The command to send for `cmd` under `inject`: NaN in a joint torque on the injection's
/// tick, ten times a drive's limit on it, or for [`STALE_BURST`] ticks from it a command
/// naming an old tick. Anything else is `cmd` unchanged.
pub fn corrupt(
    cmd: JointCommand,
    inject: Option<Injection>,
    effort: &[f64; NUM_JOINTS],
) -> JointCommand {
    let Some(i) = inject else {
        return cmd;
    };
    let tick = cmd.header.tick;
    let mut out = cmd;
    if i.fires(InjectKind::NanCommand, tick) {
        out.tau[0] = f64::NAN;
    } else if i.fires(InjectKind::HugeCommand, tick) {
        out.tau[1] = 10.0 * effort[1];
    } else if i.active(InjectKind::StaleCommands, tick) && tick < i.tick + STALE_BURST {
        out.header.tick = tick.saturating_sub(STALE_BY);
    } else {
        return cmd;
    }
    if i.fires(i.kind, tick) {
        tracing::warn!("injected {i}: the command of tick {tick} is bad on purpose");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(tick: u64) -> JointCommand {
        JointCommand::zero(tick)
    }

    #[test]
    fn each_kind_spoils_the_command_it_names_and_no_other() {
        let effort = [100.0; NUM_JOINTS];
        let at = |s: &str| Some(s.parse::<Injection>().unwrap());
        assert!(corrupt(cmd(7), at("nan-command@7"), &effort).tau[0].is_nan());
        assert_eq!(corrupt(cmd(8), at("nan-command@7"), &effort), cmd(8));
        assert_eq!(
            corrupt(cmd(7), at("huge-command@7"), &effort).tau[1],
            1000.0
        );
        let burst = at("stale-commands@10");
        assert_eq!(corrupt(cmd(9), burst, &effort).header.tick, 9);
        assert_eq!(corrupt(cmd(10), burst, &effort).header.tick, 7);
        assert_eq!(corrupt(cmd(49), burst, &effort).header.tick, 46);
        assert_eq!(corrupt(cmd(50), burst, &effort).header.tick, 50);
        assert_eq!(corrupt(cmd(7), None, &effort), cmd(7));
    }
}
