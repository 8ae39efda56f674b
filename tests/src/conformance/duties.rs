//! The checks, one per duty. Each starts its own robot side, plays the controller, and judges
//! only from what arrives on the bus: the state stream's ticks, sequence numbers, status bits,
//! miss counts and measured torques. Nothing here bounds a latency: where the machine can
//! make the stand-in controller itself late, a state that cannot be judged is skipped, and an
//! attempt with too few judged states is inconclusive (and repeated).

use std::collections::HashMap;
use std::time::Duration;

use shared_types::{JointCommand, RobotState, SimControlKind, SpindleMode, robot_status};

use super::controller::StandInController;
use super::robot::RobotSide;
use super::session::{Session, Step, Verdict, harness, hold};

/// Torques the robot side reports as measured must equal the applied command to this, Nm.
const TORQUE_TOL: f64 = 1e-3;
/// Misses after which the robot side must brake.
const BRAKE_AFTER: u32 = 20;

fn has(s: &RobotState, bit: u32) -> bool {
    s.status & bit != 0
}

/// Fails on the first of `states` without `bit`: "state TICK WHY".
fn all_have(states: &[RobotState], bit: u32, why: &str) -> Step<()> {
    match states.iter().find(|s| !has(s, bit)) {
        Some(s) => Err(Verdict::Fail(format!("state {} {why}", s.header.tick))),
        None => Ok(()),
    }
}

/// An attempt in which the robot side braked cannot judge a duty about applied commands: the
/// stand-in controller itself missed 20 ticks in a row (a stall of this machine).
fn unbraked(states: &[RobotState]) -> Step<()> {
    match states.iter().find(|s| has(s, robot_status::BRAKED)) {
        Some(s) => Err(Verdict::Inconclusive(format!(
            "braked at tick {}: the stand-in controller fell behind",
            s.header.tick
        ))),
        None => Ok(()),
    }
}

fn finite(s: &RobotState) -> bool {
    s.q.iter()
        .chain(&s.qd)
        .chain(&s.tau_measured)
        .chain(&s.flange_wrench)
        .chain(&[s.spindle_angle, s.spindle_velocity, s.spindle_torque])
        .all(|v| v.is_finite())
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Runs `body` on a fresh robot side, then stops it (whatever the verdict).
fn with_session(
    side: &RobotSide,
    tag: &str,
    body: impl FnOnce(&mut Session) -> Step<()>,
) -> Verdict {
    let mut session = match Session::start(side, tag) {
        Ok(s) => s,
        Err(v) => return v,
    };
    let verdict = match body(&mut session) {
        Ok(()) => Verdict::Pass,
        Err(v) => v,
    };
    session.finish(None);
    verdict
}

/// [`with_session`] with a controller connected before `body` starts.
fn with_controller(
    side: &RobotSide,
    tag: &str,
    body: impl FnOnce(&mut Session, &mut StandInController) -> Step<()>,
) -> Verdict {
    with_session(side, tag, |session| {
        let mut ctl = session.controller()?;
        body(session, &mut ctl)
    })
}

/// Start: it waits for the controller before tick 0, and counts states from tick 0.
pub fn start(side: &RobotSide, tag: &str) -> Verdict {
    with_session(side, tag, |session| {
        let mut ctl = session.join()?;
        // Let it come up and find no controller for a while: it must wait, not start.
        std::thread::sleep(Duration::from_millis(500));
        if session.robot.exited().is_some() {
            return Err(session.fail_dead("ended before a controller came".to_owned()));
        }
        if let Err(e) = ctl.connect(super::session::STARTUP) {
            return Err(session.fail_dead(format!("never opened robot/state: {e}")));
        }
        let states = session.drive(&mut ctl, 50, hold)?;
        // The first states may be lost to this process's own slowness (the subscriber keeps
        // four), so tick 0 is dated from the first state received: its stamp less its tick's
        // milliseconds is tick 0's deadline or later.
        let first = &states[0];
        if first.header.seq != first.header.tick {
            return Err(Verdict::Fail(format!(
                "the first state the controller saw was tick {} with seq {}: states are counted from tick 0, one per tick",
                first.header.tick, first.header.seq
            )));
        }
        let tick0_ns = first.header.stamp_ns as i128 - first.header.tick as i128 * 1_000_000;
        let early_ms = (ctl.command_port_opened_ns() as i128 - tick0_ns) as f64 * 1e-6;
        // A robot side on absolute deadlines stamps state k no earlier than tick 0 + k ms, so
        // only a start before the port existed shows here (10 ms of slack for rounding).
        if early_ms > 10.0 {
            return Err(Verdict::Fail(format!(
                "tick 0 came {early_ms:.0} ms before the controller's command port existed: the robot side must wait for the controller, then start at tick 0"
            )));
        }
        let arm = ctl.arm_id();
        if let Some(s) = states.iter().find(|s| s.arm != arm) {
            return Err(Verdict::Fail(format!(
                "the state of tick {} names arm {}, the suite was given arm {arm}: a robot side \
                 names its arm in every state (RobotState::arm, robot_model's ArmDescription)",
                s.header.tick, s.arm
            )));
        }
        all_have(
            &states,
            robot_status::REALTIME,
            "lacks REALTIME: a robot side on its own clock sets it on every state",
        )
    })
}

/// State every tick: ticks and sequence numbers rise together by one per state, each state
/// finite and flagged REALTIME, and a tick is a millisecond of the monotonic clock.
pub fn state_every_tick(side: &RobotSide, tag: &str) -> Verdict {
    with_controller(side, tag, |session, ctl| {
        let states = session.drive(ctl, 800, hold)?;
        for pair in states.windows(2) {
            let (a, b) = (&pair[0].header, &pair[1].header);
            if b.tick <= a.tick || b.seq <= a.seq {
                return Err(Verdict::Fail(format!(
                    "state tick {} seq {} came after tick {} seq {}: both must increase",
                    b.tick, b.seq, a.tick, a.seq
                )));
            }
            if b.tick - a.tick != b.seq - a.seq {
                return Err(Verdict::Fail(format!(
                    "from tick {} to {} the sequence number moved by {}: one state per tick, no tick without a state",
                    a.tick,
                    b.tick,
                    b.seq - a.seq
                )));
            }
        }
        if let Some(s) = states.iter().find(|s| !finite(s)) {
            return Err(Verdict::Fail(format!(
                "state {} carries a non-finite value",
                s.header.tick
            )));
        }
        all_have(&states, robot_status::REALTIME, "lacks REALTIME")?;
        // Each state is stamped when published: stamp - tick * 1 ms is the start plus that
        // tick's lateness. Its smallest value (the least late tick) must not move between the
        // first and the last quarter, or the robot's ticks are not milliseconds.
        let offset = |s: &RobotState| s.header.stamp_ns as i128 - s.header.tick as i128 * 1_000_000;
        let quarter = states.len() / 4;
        let early = states[..quarter].iter().map(offset).min().unwrap_or(0);
        let late = states[states.len() - quarter..]
            .iter()
            .map(offset)
            .min()
            .unwrap_or(0);
        let drift_ms = (late - early) as f64 * 1e-6;
        let span = states[states.len() - 1].header.tick - states[0].header.tick;
        if drift_ms.abs() > 25.0 {
            return Err(Verdict::Fail(format!(
                "over {span} ticks the robot's clock drifted {drift_ms:.1} ms from CLOCK_MONOTONIC: a tick is 1 ms of an absolute schedule"
            )));
        }
        Ok(())
    })
}

/// Commands apply to the tick they name: each state's measured torques are the command of
/// the tick before it, never a command that named another tick.
pub fn commands_apply_to_their_tick(side: &RobotSide, tag: &str) -> Verdict {
    with_controller(side, tag, |session, ctl| {
        let mut sent: HashMap<u64, JointCommand> = HashMap::new();
        let states = session.drive(ctl, 600, |ctl, s| {
            let k = s.header.tick;
            let mut real = ctl.hold(s);
            // A marker that tells the commands of neighbouring ticks apart.
            real.tau[6] += if k % 2 == 0 { 0.5 } else { -0.5 };
            sent.insert(k, real);
            let decoy = |tick: u64| {
                let mut d = real;
                d.header.tick = tick;
                d.tau[6] += 3.0;
                d
            };
            // One naming the next tick before the real one: drained with it when the real
            // one is on time. One naming the tick before after it, so "the newest command"
            // is always a wrong one.
            let mut all = vec![decoy(k + 1), real];
            all.extend(k.checked_sub(1).map(decoy));
            all
        })?;
        unbraked(&states)?;
        let mut judged = 0;
        let mut previous_on_time = false;
        for s in &states {
            let t = s.header.tick;
            let on_time = s.missed_commands == 0 && !has(s, robot_status::COMMAND_REFUSED);
            // After a miss, the late answer to the state before may still be queued, and its
            // decoy naming tick t - 1 is then a valid command for t - 1 if the real one is
            // late too: only a tick whose previous tick was on time is judged.
            let judge = t > 0 && on_time && previous_on_time;
            previous_on_time = on_time;
            if !judge {
                continue;
            }
            let Some(cmd) = sent.get(&(t - 1)) else {
                continue;
            };
            let d = max_diff(&s.tau_measured, &cmd.tau);
            if d > TORQUE_TOL {
                let decoy = d > 2.0 && (s.tau_measured[6] - cmd.tau[6] - 3.0).abs() < 0.01;
                return Err(Verdict::Fail(format!(
                    "state {t} measured {:?} but the command for tick {} was {:?}{}",
                    s.tau_measured,
                    t - 1,
                    cmd.tau,
                    if decoy {
                        ": it applied a command that named another tick"
                    } else {
                        ""
                    }
                )));
            }
            judged += 1;
        }
        if judged < 100 {
            return Err(Verdict::Inconclusive(format!(
                "only {judged} of {} states followed an on-time command",
                states.len()
            )));
        }
        Ok(())
    })
}

/// A silent controller: the last command is held on misses 1 to 19, the arm brakes on the
/// 20th (no torque), and the brake stays on when the controller comes back.
pub fn hold_then_brake(side: &RobotSide, tag: &str) -> Verdict {
    with_controller(side, tag, |session, ctl| {
        let warm = session.drive(ctl, 200, hold)?;
        let last = &warm[warm.len() - 1];
        if let Some(s) = warm.iter().find(|s| has(s, robot_status::BRAKED)) {
            return Err(Verdict::Inconclusive(format!(
                "braked at tick {} before the controller went silent",
                s.header.tick
            )));
        }
        // Silent for 300 ticks: far more than 20 whatever the machine does.
        let silent_from = last.header.tick + 1;
        let silent = session.drive(ctl, 300, |_, _| Vec::new())?;
        let back = session.drive(ctl, 200, hold)?;
        // What was in force when the silence began: the state of its first tick shows it.
        let held = silent
            .iter()
            .find(|s| s.header.tick == silent_from)
            .map(|s| s.tau_measured);
        let mut braked_seen = false;
        for pair in silent.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if b.missed_commands.wrapping_sub(a.missed_commands) as u64
                != b.header.tick - a.header.tick
            {
                return Err(Verdict::Fail(format!(
                    "with the controller silent, missed_commands went from {} at tick {} to {} at tick {}: it counts every missed tick",
                    a.missed_commands, a.header.tick, b.missed_commands, b.header.tick
                )));
            }
        }
        for s in silent.iter().filter(|s| s.header.tick > silent_from) {
            let (t, m) = (s.header.tick, s.missed_commands);
            if m == 0 {
                return Err(Verdict::Fail(format!(
                    "state {t} reports no missed command although the controller was silent since tick {silent_from}"
                )));
            }
            if m < BRAKE_AFTER {
                if !has(s, robot_status::HOLDING_LAST_COMMAND) || has(s, robot_status::BRAKED) {
                    return Err(Verdict::Fail(format!(
                        "state {t} after {m} missed command(s) has status {:#x}: it must hold (HOLDING_LAST_COMMAND) and not brake before the {BRAKE_AFTER}th",
                        s.status
                    )));
                }
                if let Some(held) = held
                    && max_diff(&s.tau_measured, &held) > TORQUE_TOL
                {
                    return Err(Verdict::Fail(format!(
                        "state {t} while holding measured {:?}, not the last command's {held:?}",
                        s.tau_measured
                    )));
                }
            } else {
                if !has(s, robot_status::BRAKED) || has(s, robot_status::HOLDING_LAST_COMMAND) {
                    return Err(Verdict::Fail(format!(
                        "state {t} after {m} missed commands has status {:#x}: it must be BRAKED (and no longer holding) from the {BRAKE_AFTER}th miss on",
                        s.status
                    )));
                }
                if s.tau_measured.iter().any(|t| t.abs() > 0.05) {
                    return Err(Verdict::Fail(format!(
                        "state {t} is braked but measures torques {:?}: a brake commands none",
                        s.tau_measured
                    )));
                }
                braked_seen = true;
            }
        }
        if !braked_seen {
            return Err(Verdict::Fail(format!(
                "{} silent ticks and no braked state: it must brake at the {BRAKE_AFTER}th",
                silent.len()
            )));
        }
        all_have(
            &back,
            robot_status::BRAKED,
            "released the brake once the controller answered again: it is latched until the end",
        )
    })
}

/// A command with NaN, infinity or an unknown spindle mode is refused (COMMAND_REFUSED)
/// and the previous one stays in force; nothing non-finite reaches the arm.
pub fn non_finite_refused(side: &RobotSide, tag: &str) -> Verdict {
    with_controller(side, tag, |session, ctl| {
        let mut bad_ticks = Vec::new();
        let mut n = 0u64;
        let states = session.drive(ctl, 400, |ctl, s| {
            let mut cmd = ctl.hold(s);
            n += 1;
            if n > 50 && n.is_multiple_of(25) {
                match (n / 25) % 4 {
                    0 => cmd.tau[0] = f64::NAN,
                    1 => cmd.tau[3] = f64::INFINITY,
                    2 => cmd.spindle_setpoint = f64::NAN,
                    _ => cmd.spindle_mode = 77,
                }
                bad_ticks.push(s.header.tick);
            }
            vec![cmd]
        })?;
        if let Some(s) = states.iter().find(|s| !finite(s)) {
            return Err(Verdict::Fail(format!(
                "state {} carries non-finite values: a refused command reached the arm",
                s.header.tick
            )));
        }
        unbraked(&states)?;
        let by_tick: HashMap<u64, &RobotState> =
            states.iter().map(|s| (s.header.tick, s)).collect();
        let mut judged = 0;
        for b in bad_ticks {
            let Some(after) = by_tick.get(&(b + 1)) else {
                continue;
            };
            if has(after, robot_status::COMMAND_REFUSED) {
                if let Some(before) = by_tick.get(&b)
                    && !has(before, robot_status::HOLDING_LAST_COMMAND)
                    && max_diff(&after.tau_measured, &before.tau_measured) > TORQUE_TOL
                {
                    return Err(Verdict::Fail(format!(
                        "after refusing the command of tick {b} it measured {:?}, not the previous command's {:?}",
                        after.tau_measured, before.tau_measured
                    )));
                }
                judged += 1;
            } else if after.missed_commands == 0 {
                return Err(Verdict::Fail(format!(
                    "the invalid command of tick {b} was applied: state {} has no COMMAND_REFUSED and no miss",
                    b + 1
                )));
            }
        }
        if judged < 3 {
            return Err(Verdict::Inconclusive(format!(
                "only {judged} invalid commands arrived in time to be judged"
            )));
        }
        Ok(())
    })
}

/// A torque above a drive's limit is clipped to the limit and reported (TORQUE_SATURATED);
/// a command within the limits is not reported.
pub fn torque_saturated(side: &RobotSide, tag: &str) -> Verdict {
    with_controller(side, tag, |session, ctl| {
        let limit = ctl.torque_limits()[0];
        let mut sent: HashMap<u64, (JointCommand, bool)> = HashMap::new();
        let mut n = 0u64;
        let states = session.drive(ctl, 400, |ctl, s| {
            let mut cmd = ctl.hold(s);
            n += 1;
            let over = n > 50 && n.is_multiple_of(30);
            if over {
                cmd.tau[0] = if (n / 30).is_multiple_of(2) {
                    3.0
                } else {
                    -3.0
                } * limit;
            }
            sent.insert(s.header.tick, (cmd, over));
            vec![cmd]
        })?;
        unbraked(&states)?;
        let mut judged = 0;
        for s in &states {
            let t = s.header.tick;
            let Some((cmd, over)) = t.checked_sub(1).and_then(|k| sent.get(&k)) else {
                continue;
            };
            if s.missed_commands != 0 {
                continue;
            }
            let got = s.tau_measured[0];
            if *over {
                if !has(s, robot_status::TORQUE_SATURATED) {
                    return Err(Verdict::Fail(format!(
                        "the command of tick {} asked {} Nm of a {limit} Nm drive and state {t} has no TORQUE_SATURATED",
                        t - 1,
                        cmd.tau[0]
                    )));
                }
                if got.abs() > limit + TORQUE_TOL
                    || got * cmd.tau[0] < 0.0
                    || got.abs() < 0.9 * limit
                {
                    return Err(Verdict::Fail(format!(
                        "asked {} Nm of a {limit} Nm drive, state {t} measured {got} Nm: the torque is clipped to the limit",
                        cmd.tau[0]
                    )));
                }
                if max_diff(&s.tau_measured[1..], &cmd.tau[1..]) > TORQUE_TOL {
                    return Err(Verdict::Fail(format!(
                        "clipping joint 1 changed the others: measured {:?}, commanded {:?}",
                        s.tau_measured, cmd.tau
                    )));
                }
                judged += 1;
            } else if has(s, robot_status::TORQUE_SATURATED) {
                return Err(Verdict::Fail(format!(
                    "state {t} reports TORQUE_SATURATED for a command within the limits ({:?})",
                    cmd.tau
                )));
            }
        }
        if judged < 3 {
            return Err(Verdict::Inconclusive(format!(
                "only {judged} commands over the limit arrived in time to be judged"
            )));
        }
        Ok(())
    })
}

/// The tool: the spindle follows a velocity command, turning the fastening way (positive),
/// and reports its unwrapped angle.
pub fn tool_spindle(side: &RobotSide, tag: &str) -> Verdict {
    const SPEED: f64 = 6.0;
    with_controller(side, tag, |session, ctl| {
        let states = session.drive(ctl, 500, |ctl, s| {
            let mut cmd = ctl.hold(s);
            cmd.spindle_mode = SpindleMode::Velocity.to_raw();
            cmd.spindle_setpoint = SPEED;
            vec![cmd]
        })?;
        // A stand-in controller that fell behind brakes the arm and stops the spindle.
        unbraked(&states)?;
        let (first, last) = (&states[0], &states[states.len() - 1]);
        let secs = (last.header.tick - first.header.tick) as f64 * 1e-3;
        let turned = last.spindle_angle - first.spindle_angle;
        if last.spindle_velocity < 0.5 * SPEED {
            return Err(Verdict::Fail(format!(
                "after {secs:.2} s of a {SPEED} rad/s command the spindle turns at {} rad/s",
                last.spindle_velocity
            )));
        }
        if turned < 0.25 * SPEED * secs {
            return Err(Verdict::Fail(format!(
                "in {secs:.2} s at {SPEED} rad/s the spindle angle moved {turned} rad: it is unwrapped and positive clockwise"
            )));
        }
        Ok(())
    })
}

/// A controller that leaves and another that comes: the robot side keeps publishing on its
/// own clock (ticks and sequence numbers go on, no restart), braked by the gap and latched,
/// and is still running.
pub fn controller_restart(side: &RobotSide, tag: &str) -> Verdict {
    with_session(side, tag, |session| {
        let mut first = session.controller()?;
        let before = session.drive(&mut first, 200, hold)?;
        let last = before[before.len() - 1];
        // The controller process goes away: every port and its node.
        drop(first);
        std::thread::sleep(Duration::from_millis(300));
        session.alive("when the controller left")?;
        let mut second = session.controller()?;
        let after = session.drive(&mut second, 200, hold)?;
        let next = &after[0];
        if next.header.tick <= last.header.tick || next.header.seq <= last.header.seq {
            return Err(Verdict::Fail(format!(
                "the new controller's first state is tick {} seq {}, the old one's last was tick {} seq {}: the robot's clock goes on",
                next.header.tick, next.header.seq, last.header.tick, last.header.seq
            )));
        }
        all_have(
            &after,
            robot_status::BRAKED,
            "is not braked although the controller was gone for 300 ms",
        )?;
        session.alive("after the controller came back")
    })
}

/// SIGTERM: it announces `Shutdown` on `sim/control`, stops publishing, exits 0 and leaves
/// nothing in shared memory.
pub fn clean_shutdown(side: &RobotSide, tag: &str) -> Verdict {
    with_session(side, tag, |session| {
        let mut ctl = session.controller()?;
        session.drive(&mut ctl, 200, hold)?;
        session.robot.signal(libc::SIGTERM);
        let deadline = std::time::Instant::now() + Duration::from_secs(5);
        let announced = loop {
            if let Some(c) = harness(ctl.control())? {
                break c;
            }
            if let Some(status) = session.robot.exited() {
                return Err(Verdict::Fail(format!(
                    "exited ({status}) on SIGTERM without announcing Shutdown on sim/control"
                )));
            }
            if std::time::Instant::now() > deadline {
                return Err(Verdict::Fail(
                    "announced nothing on sim/control within 5 s of SIGTERM".to_owned(),
                ));
            }
            // Keep the controller's part going until the robot side stops.
            if let Some(s) = harness(ctl.next_state(Duration::from_millis(5)))? {
                let cmd = ctl.hold(&s);
                harness(ctl.send(&cmd))?;
            }
        };
        match announced.kind() {
            Ok(SimControlKind::Shutdown) => {}
            other => {
                return Err(Verdict::Fail(format!(
                    "announced {other:?} on SIGTERM: a stop is a Shutdown"
                )));
            }
        }
        // The followers leave; then it may go.
        drop(ctl);
        let Some(status) = session.robot.wait(Duration::from_secs(10)) else {
            return Err(Verdict::Fail(
                "still running 10 s after SIGTERM and the followers left".to_owned(),
            ));
        };
        if !status.success() {
            return Err(Verdict::Fail(format!(
                "exited with {status} on SIGTERM: a requested stop is a clean exit 0"
            )));
        }
        let deadline = std::time::Instant::now() + Duration::from_secs(2);
        loop {
            let left = crate::leftovers(&session.instance);
            if left.is_empty() {
                break;
            }
            if std::time::Instant::now() > deadline {
                return Err(Verdict::Fail(format!(
                    "left shared memory behind: nodes {:?}, services {:?}",
                    left.nodes, left.services
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    })
}

/// How one episode ended, as the stand-in controller saw it: what was announced, every state
/// up to the announcement and after it, and the exit status.
struct Ending {
    announced: shared_types::SimControl,
    states: Vec<RobotState>,
}

/// Answers every state with the hold command until the robot side announces the end on
/// `sim/control` (bounded by `limit`), then takes the states still on their way.
fn drive_to_the_end(
    session: &mut Session,
    ctl: &mut StandInController,
    limit: Duration,
    what: &str,
) -> Step<Ending> {
    let deadline = std::time::Instant::now() + limit;
    let mut states = Vec::new();
    let announced = loop {
        if let Some(c) = harness(ctl.control())? {
            break c;
        }
        if let Some(status) = session.robot.exited() {
            return Err(session.fail_dead(format!(
                "exited ({status}) {what} without announcing the end on sim/control"
            )));
        }
        if std::time::Instant::now() > deadline {
            return Err(Verdict::Fail(format!(
                "announced nothing on sim/control within {} s {what}",
                limit.as_secs()
            )));
        }
        if let Some(s) = harness(ctl.next_state(Duration::from_millis(5)))? {
            let cmd = ctl.hold(&s);
            harness(ctl.send(&cmd))?;
            states.push(s);
        }
    };
    // The last state goes out before the announcement: drain what is still queued.
    while let Some(s) = harness(ctl.next_state(Duration::from_millis(50)))? {
        states.push(s);
    }
    Ok(Ending { announced, states })
}

/// The episode's last state is braked: `BRAKED`, no torque, spindle commanded off.
fn last_state_braked(ending: &Ending, what: &str) -> Step<()> {
    let Some(last) = ending.states.last() else {
        return Err(Verdict::Fail(format!("no state arrived {what}")));
    };
    let t = last.header.tick;
    if !has(last, robot_status::BRAKED) {
        return Err(Verdict::Fail(format!(
            "state {t}, the last before the end was announced {what}, has status {:#x}: it is not BRAKED; the arm must be left braked",
            last.status
        )));
    }
    if last.tau_measured.iter().any(|x| x.abs() > 0.05) {
        return Err(Verdict::Fail(format!(
            "state {t}, the last {what}, is braked but measures torques {:?}: a brake commands none",
            last.tau_measured
        )));
    }
    Ok(())
}

fn announced_kind(ending: &Ending, want: SimControlKind, what: &str) -> Step<()> {
    match ending.announced.kind() {
        Ok(k) if k == want => Ok(()),
        other => Err(Verdict::Fail(format!(
            "announced {other:?} {what}: it must be {want:?}"
        ))),
    }
}

/// SIGTERM: the arm is braked before the robot side lets go of it; the last state it
/// publishes says so.
pub fn brake_at_stop(side: &RobotSide, tag: &str) -> Verdict {
    with_session(side, tag, |session| {
        let mut ctl = session.controller()?;
        let warm = session.drive(&mut ctl, 200, hold)?;
        unbraked(&warm)?;
        session.robot.signal(libc::SIGTERM);
        let ending = drive_to_the_end(session, &mut ctl, Duration::from_secs(5), "on SIGTERM")?;
        announced_kind(&ending, SimControlKind::Shutdown, "on SIGTERM")?;
        last_state_braked(&ending, "on SIGTERM")
    })
}

/// The episode's clock runs out: the last tick is braked, then `EpisodeEnd`.
pub fn brake_at_end(side: &RobotSide, tag: &str) -> Verdict {
    const SECONDS: f64 = 1.0;
    let short = side.clone().with_duration_s(SECONDS);
    with_session(&short, tag, |session| {
        let mut ctl = session.controller()?;
        let ending = drive_to_the_end(
            session,
            &mut ctl,
            Duration::from_secs(20),
            "at the end of a 1 s episode",
        )?;
        announced_kind(&ending, SimControlKind::EpisodeEnd, "after its last tick")?;
        unbraked(&ending.states[..ending.states.len().saturating_sub(1)])?;
        last_state_braked(&ending, "at the end of the episode")?;
        let last = ending.states.last().map_or(0, |s| s.header.tick);
        let ticks = (SECONDS * 1000.0) as u64;
        if last != ticks {
            return Err(Verdict::Fail(format!(
                "the last state of a {SECONDS} s episode is tick {last}: it is the braked tick {ticks}, after the last step"
            )));
        }
        Ok(())
    })
}

/// The hardware fails (`--fail-at-tick`): the arm is braked, the last state says so,
/// `Shutdown` is announced and the robot side exits with an error.
pub fn brake_on_error(side: &RobotSide, tag: &str) -> Verdict {
    const FAIL_AT: u64 = 300;
    let failing = side
        .clone()
        .with_args(&["--fail-at-tick", &FAIL_AT.to_string()]);
    with_session(&failing, tag, |session| {
        let mut ctl = session.controller()?;
        let ending = drive_to_the_end(
            session,
            &mut ctl,
            Duration::from_secs(20),
            &format!("after a hardware failure at tick {FAIL_AT}"),
        )?;
        announced_kind(
            &ending,
            SimControlKind::Shutdown,
            "after a hardware failure",
        )?;
        last_state_braked(&ending, "after the hardware failed")?;
        drop(ctl);
        match session.robot.wait(Duration::from_secs(10)) {
            Some(status) if !status.success() => Ok(()),
            Some(status) => Err(Verdict::Fail(format!(
                "exited with {status} after a hardware failure: an error is a failed exit"
            ))),
            None => Err(Verdict::Fail(
                "still running 10 s after a hardware failure and the followers left".to_owned(),
            )),
        }
    })
}
