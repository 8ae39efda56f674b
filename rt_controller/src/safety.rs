//! The safety layer: the last thing every joint command passes through, in every mode.
//!
//! Whatever a primitive or control law asks, what leaves the controller obeys:
//! - joint torques within the drive limits of the URDF (`effort`) and a torque-rate limit,
//!   which steps from whatever was sent last (a filtered command, a held one or a stop) and,
//!   before the first command, from the gravity torques of the first state (what a robot
//!   side holding its arm applies);
//! - no torque that accelerates a joint further past its velocity limit: such a joint gets
//!   gravity compensation and the stop's damping instead;
//! - the spindle does what the running goal's kind allows ([`SpindleDuty`], which the
//!   controller derives from the goal it runs, never from what a primitive says about
//!   itself): off between goals and during Approach, Mate and Push; during Insert torque
//!   mode only, at most 5 Nm (the paper's seating limit); during Disassemble up to the tool's
//!   maximum. A command held for a stale state obeys the duty of the tick it is sent on;
//! - the unscrew feed, checked below the primitive ([`SafetyLayer::unscrew`]): during a
//!   Disassemble goal the tool's measured travel away from the head along its axis must stay
//!   within [`FEED_AHEAD_TOLERANCE_M`] ahead of and [`FEED_BEHIND_TOLERANCE_M`] behind the
//!   thread's pitch times the turns the spindle has made since the goal began, until the
//!   thread is out; outside it the spindle is off for the rest of that goal, and the
//!   controller ends the goal `FeedMismatch` (a cam-out risk);
//! - NaN or infinity anywhere, in the measured state or in the request, is a safe stop;
//! - a stale state stream (the same or an older tick again) holds the last safe command after
//!   3 stale ticks, and after 20 gives a controlled stop with a latched fault, as libfranka does;
//! - the tool leaving its workspace box is a controlled stop with a latched fault.
//!
//! A controlled stop commands gravity compensation (with the newest finite gravity torques, so
//! a NaN in the posture does not drop the arm) plus joint damping on fresh velocities only,
//! and the spindle off, and stays latched until [`SafetyLayer::reset`]. Every intervention is
//! counted.
//! Allocation-free.

use std::f64::consts::TAU;

use nalgebra::Isometry3;
use shared_types::{JointCommand, NUM_JOINTS, RobotState, SpindleMode};

pub use shared_types::primitive_params::{FEED_AHEAD_TOLERANCE_M, FEED_BEHIND_TOLERANCE_M};

/// The paper's limit for seating the socket: the spindle never pushes harder during Insert.
pub const INSERT_SPINDLE_TORQUE_NM: f64 = 5.0;

/// Stale ticks after which the last safe command is held.
pub const HOLD_AFTER_STALE: u32 = 3;

/// Stale ticks after which the arm is stopped and the fault latched.
pub const STOP_AFTER_STALE: u32 = 20;

/// Limits the layer enforces.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyLimits {
    /// Joint torque limits, Nm (URDF `effort`).
    pub tau_max: [f64; NUM_JOINTS],
    /// Largest change of a joint torque per tick, Nm.
    pub tau_step_max: [f64; NUM_JOINTS],
    /// Joint velocity limits, rad/s (URDF `velocity`).
    pub qd_max: [f64; NUM_JOINTS],
    /// Damping of a controlled stop, Nm s/rad.
    pub stop_damping: [f64; NUM_JOINTS],
    /// Spindle torque limit during Disassemble, Nm (the tool's maximum).
    pub spindle_torque_max: f64,
    /// Workspace box of the tool tip, base frame, m: `[min, max]` per axis.
    pub workspace: [[f64; 2]; 3],
}

impl SafetyLimits {
    /// Limits from the drive data of a URDF: effort and velocity limits per joint, a torque
    /// step of 2% of the effort limit per tick (full scale in 50 ms), a 30 Nm spindle, and a
    /// 2 m box around the base.
    pub fn from_drives(tau_max: [f64; NUM_JOINTS], qd_max: [f64; NUM_JOINTS]) -> Self {
        Self {
            tau_max,
            tau_step_max: tau_max.map(|t| 0.02 * t),
            qd_max,
            stop_damping: tau_max.map(|t| 0.2 * t),
            spindle_torque_max: 30.0,
            workspace: [[-1.0, 1.0], [-1.0, 1.0], [-0.2, 1.5]],
        }
    }

    /// Limits from the drive data of `model`, with each joint's stop damping also bounded by
    /// its inertia at `q` (the diagonal of the mass matrix): a damper `d` on an inertia `I`
    /// applied once per tick `dt` is stable only while `d dt / I < 2`, and the distal joints
    /// of an arm carry very little inertia (the last one mostly the tool's roll). Half the
    /// velocity is taken out per tick at most.
    pub fn from_model(model: &robot_model::RobotModel, q: &robot_model::JointVector) -> Self {
        let l = model.limits();
        let mut limits = Self::from_drives(l.effort.into(), l.velocity.into());
        let m = model.mass_matrix(&model.link_poses(q));
        for j in 0..NUM_JOINTS {
            let bound = 0.5 * m[(j, j)] / TICK_S;
            limits.stop_damping[j] = limits.stop_damping[j].min(bound);
        }
        limits
    }
}

/// The tick the stop damping is designed for, s.
const TICK_S: f64 = 1e-3;

/// Why the layer stopped the arm (latched until reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// NaN or infinity in the measured state.
    NonFiniteState,
    /// NaN or infinity in the requested command.
    NonFiniteCommand,
    /// The state stream went stale for [`STOP_AFTER_STALE`] ticks.
    StaleState,
    /// The tool left the workspace box.
    OutsideWorkspace,
}

/// What the spindle may do this tick. The controller derives it from the kind of the goal it
/// runs (a primitive has no say), so a primitive that gets its own phase or mode wrong
/// cannot loosen a limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpindleDuty {
    /// No goal that turns the spindle: between goals (after a seated Insert too, whose
    /// socket stays pressed on its head) and during Approach, Mate and Push. The spindle is
    /// off.
    Off,
    /// An Insert goal, seating the socket: torque mode only (a velocity loop's torque is the
    /// tool's to choose), never above [`INSERT_SPINDLE_TORQUE_NM`].
    Insert,
    /// A Disassemble goal: either mode, up to the tool's maximum torque.
    Unscrew,
}

/// Counts of every intervention since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Interventions {
    /// Joint torques clamped to the drive limit.
    pub torque_clamped: u64,
    /// Joint torques held back by the rate limit.
    pub torque_rate_limited: u64,
    /// Joint torques removed because the joint was past its velocity limit.
    pub velocity_limited: u64,
    /// Spindle torques clamped (5 Nm in Insert, the tool maximum otherwise).
    pub spindle_clamped: u64,
    /// Spindle requests switched off: any mode while the duty is [`SpindleDuty::Off`],
    /// velocity mode during Insert (only torque mode seats safely), an unknown mode.
    pub spindle_mode_refused: u64,
    /// Ticks on which the last safe command was held for a stale state.
    pub stale_holds: u64,
    /// Ticks under a controlled stop.
    pub stopped_ticks: u64,
    /// Faults latched.
    pub faults: u64,
    /// Disassemble goals whose feed left the thread's pitch: the spindle went off and the
    /// goal ended `FeedMismatch`.
    pub feed_mismatches: u64,
}

/// The thread a Disassemble goal unscrews, as its parameters state it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thread {
    /// Pitch, m per revolution.
    pub pitch_m: f64,
    /// Engaged length, m: once the turns have taken the head this far the bolt is out, and the
    /// tool may lift off it.
    pub length_m: f64,
}

/// The largest feed mismatches a layer has seen: how close the unscrews came to the
/// tolerances.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FeedPeak {
    /// The tool ahead of the head's rise (lifting off it), m.
    pub ahead_m: f64,
    /// The tool behind it (the head pushing into the socket), m.
    pub behind_m: f64,
}

/// The feed of the Disassemble goal being watched: where it started and how it stands.
#[derive(Debug, Clone, Copy)]
struct FeedWatch {
    /// The goal's id and start tick.
    goal: (u64, u64),
    thread: Thread,
    /// Spindle angle at the goal's first tick, rad.
    start_angle: f64,
    /// Tool position and unit tool axis at the goal's first tick, base frame.
    start: nalgebra::Vector3<f64>,
    axis: nalgebra::Vector3<f64>,
    /// The turns have taken the thread out: the check is over for this goal.
    out: bool,
    /// The feed left the tolerance: the spindle is off for the rest of this goal.
    tripped: bool,
}

/// The safety layer. One per control loop; feed it every state and every command.
#[derive(Debug, Clone)]
pub struct SafetyLayer {
    limits: SafetyLimits,
    last_tau: Option<[f64; NUM_JOINTS]>,
    last_safe: Option<JointCommand>,
    /// The newest finite gravity torque of each joint: what a stop holds the arm with when
    /// the state's posture cannot give one (a NaN in it).
    last_gravity: [f64; NUM_JOINTS],
    last_tick: Option<u64>,
    stale: u32,
    fault: Option<Fault>,
    counts: Interventions,
    feed: Option<FeedWatch>,
    /// Largest feed mismatches seen while a check was on.
    feed_peak: FeedPeak,
}

impl SafetyLayer {
    /// A layer enforcing `limits`.
    pub fn new(limits: SafetyLimits) -> Self {
        Self {
            limits,
            last_tau: None,
            last_safe: None,
            last_gravity: [0.0; NUM_JOINTS],
            last_tick: None,
            stale: 0,
            fault: None,
            counts: Interventions::default(),
            feed: None,
            feed_peak: FeedPeak::default(),
        }
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Intervention counts.
    pub fn interventions(&self) -> Interventions {
        self.counts
    }

    /// The spindle duty of one tick of a Disassemble goal on `thread` (`goal`: its id and the
    /// tick it started on), from the feed invariant; call it on every tick of the goal,
    /// before [`SafetyLayer::filter`], with the measured spindle angle and tool pose.
    ///
    /// On the goal's first tick it notes where the feed starts. From then on the tool's
    /// travel away from the head (along minus the tool axis of that first tick) must stay
    /// close to the pitch times the turns the spindle has made counter-clockwise since: at
    /// most [`FEED_AHEAD_TOLERANCE_M`] ahead of it and [`FEED_BEHIND_TOLERANCE_M`] behind,
    /// for only then does the socket go up with the head. Until the turns have taken the
    /// thread out the duty is [`SpindleDuty::Unscrew`]; from the first tick outside it is
    /// [`SpindleDuty::Off`] for the rest of the goal (counted once), and the caller ends the
    /// goal. Nothing the primitive says enters.
    pub fn unscrew(
        &mut self,
        goal: (u64, u64),
        thread: Thread,
        spindle_angle: f64,
        tool: &Isometry3<f64>,
    ) -> SpindleDuty {
        let position = tool.translation.vector;
        let mut w = match self.feed {
            Some(w) if w.goal == goal => w,
            _ => FeedWatch {
                goal,
                thread,
                start_angle: spindle_angle,
                start: position,
                axis: tool.rotation * nalgebra::Vector3::z(),
                out: false,
                tripped: false,
            },
        };
        if !w.out && !w.tripped {
            let turns = (w.start_angle - spindle_angle) / TAU;
            let rise = w.thread.pitch_m * turns;
            let travel = (w.start - position).dot(&w.axis);
            let ahead = travel - rise;
            if rise >= w.thread.length_m {
                w.out = true;
            } else if (-FEED_BEHIND_TOLERANCE_M..=FEED_AHEAD_TOLERANCE_M).contains(&ahead) {
                let peak = &mut self.feed_peak;
                peak.ahead_m = peak.ahead_m.max(ahead);
                peak.behind_m = peak.behind_m.max(-ahead);
            } else {
                // Also a NaN: a feed that cannot be checked is not a feed that holds.
                w.tripped = true;
                self.counts.feed_mismatches += 1;
                tracing::warn!(
                    goal = goal.0,
                    travel_mm = travel * 1e3,
                    expected_mm = rise * 1e3,
                    "unscrew feed off the thread's pitch: spindle off"
                );
            }
        }
        self.feed = Some(w);
        if w.tripped {
            SpindleDuty::Off
        } else {
            SpindleDuty::Unscrew
        }
    }

    /// The largest feed mismatches seen while [`SafetyLayer::unscrew`] was checking: how
    /// close pitch-matched unscrews come to the tolerances.
    pub fn feed_mismatch_peak(&self) -> FeedPeak {
        self.feed_peak
    }

    /// Counts `states` robot states that repeated an old tick but were never filtered (a loop
    /// that fell behind answers only the newest state waiting) towards the stale-stream
    /// limits, as if each had been: the next filtered state, if stale too, is judged with
    /// them. A fresh one clears them as it clears any stale count.
    pub fn skipped_stale(&mut self, states: u32) {
        self.stale = self.stale.saturating_add(states);
    }

    /// Clears a latched fault (an operator's decision, never automatic).
    pub fn reset(&mut self) {
        self.fault = None;
        self.stale = 0;
    }

    fn latch(&mut self, fault: Fault) {
        if self.fault.is_none() {
            self.fault = Some(fault);
            self.counts.faults += 1;
        }
    }

    /// The command that leaves the controller for `state`, given the control law's `request`,
    /// the gravity torques at the measured posture, and the tool tip position (base frame).
    pub fn filter(
        &mut self,
        state: &RobotState,
        request: &JointCommand,
        gravity: &[f64; NUM_JOINTS],
        tool_position: &[f64; 3],
        duty: SpindleDuty,
    ) -> JointCommand {
        let state_finite = state
            .q
            .iter()
            .chain(&state.qd)
            .chain(gravity)
            .chain(tool_position)
            .all(|v| v.is_finite());
        if !state_finite {
            self.latch(Fault::NonFiniteState);
        } else if !request.is_finite() {
            self.latch(Fault::NonFiniteCommand);
        }
        let outside = tool_position
            .iter()
            .zip(&self.limits.workspace)
            .any(|(p, [lo, hi])| !(lo..=hi).contains(&p));
        if state_finite && outside {
            self.latch(Fault::OutsideWorkspace);
        }

        let tick = state.header.tick;
        let fresh = self.last_tick.is_none_or(|t| tick > t);
        if fresh {
            self.stale = 0;
            self.last_tick = Some(tick);
        } else {
            self.stale = self.stale.saturating_add(1);
            if self.stale >= STOP_AFTER_STALE {
                self.latch(Fault::StaleState);
            }
        }

        for (last, g) in self.last_gravity.iter_mut().zip(gravity) {
            if g.is_finite() {
                *last = *g;
            }
        }
        // The rate limit steps from what was sent last, whichever path sent it: a stop, a
        // hold or a filtered request.
        if self.fault.is_some() {
            self.counts.stopped_ticks += 1;
            let stop = self.controlled_stop(state, fresh, tick);
            self.last_tau = Some(stop.tau);
            return stop;
        }
        if self.stale >= HOLD_AFTER_STALE
            && let Some(mut held) = self.last_safe
        {
            self.counts.stale_holds += 1;
            held.header.tick = tick;
            // Held from an earlier tick, perhaps of another goal: today's duty applies.
            self.limit_spindle(&mut held, duty);
            self.last_tau = Some(held.tau);
            return held;
        }
        // Before the first command the robot side holds the arm against gravity: the first
        // step is measured from there (the state is finite here, so its gravity is too).
        let last = self.last_tau.unwrap_or(*gravity);

        let mut out = *request;
        out.header.tick = tick;
        for j in 0..NUM_JOINTS {
            let mut tau = out.tau[j];
            // No push further past the velocity limit: what accelerates a joint is the torque
            // beyond its gravity's, and a joint that gets one in the direction it already
            // moves too fast gets the stop's brake instead, on top of gravity compensation
            // (without it a joint falling under gravity would be dropped, not braked).
            if state.qd[j].abs() > self.limits.qd_max[j] && (tau - gravity[j]) * state.qd[j] > 0.0 {
                tau = gravity[j] - self.limits.stop_damping[j] * state.qd[j];
                self.counts.velocity_limited += 1;
            }
            let max = self.limits.tau_max[j];
            if tau.abs() > max {
                tau = tau.clamp(-max, max);
                self.counts.torque_clamped += 1;
            }
            let step = self.limits.tau_step_max[j];
            let limited = tau.clamp(last[j] - step, last[j] + step);
            if limited != tau {
                tau = limited;
                self.counts.torque_rate_limited += 1;
            }
            out.tau[j] = tau;
        }
        self.limit_spindle(&mut out, duty);
        self.last_tau = Some(out.tau);
        // What a hold repeats: the last command computed from fresh data.
        if fresh {
            self.last_safe = Some(out);
        }
        out
    }

    fn limit_spindle(&mut self, out: &mut JointCommand, duty: SpindleDuty) {
        let limit = match duty {
            SpindleDuty::Insert => INSERT_SPINDLE_TORQUE_NM,
            SpindleDuty::Unscrew => self.limits.spindle_torque_max,
            SpindleDuty::Off => 0.0,
        };
        match out.mode() {
            Ok(SpindleMode::Off) => {}
            Ok(_) if duty == SpindleDuty::Off => {
                out.spindle_mode = SpindleMode::Off.to_raw();
                out.spindle_setpoint = 0.0;
                self.counts.spindle_mode_refused += 1;
            }
            Ok(SpindleMode::Torque) => {
                if out.spindle_setpoint.abs() > limit {
                    out.spindle_setpoint = out.spindle_setpoint.clamp(-limit, limit);
                    self.counts.spindle_clamped += 1;
                }
            }
            // A velocity loop's torque is the tool's to choose; during Insert only a torque
            // setpoint is bounded by what we send, so velocity requests are refused.
            Ok(SpindleMode::Velocity) if duty == SpindleDuty::Insert => {
                out.spindle_mode = SpindleMode::Off.to_raw();
                out.spindle_setpoint = 0.0;
                self.counts.spindle_mode_refused += 1;
            }
            Ok(_) => {}
            Err(_) => {
                out.spindle_mode = SpindleMode::Off.to_raw();
                out.spindle_setpoint = 0.0;
                self.counts.spindle_mode_refused += 1;
            }
        }
    }

    /// Gravity compensation plus joint damping, spindle off: the arm comes to rest where it
    /// is. The gravity torques are the newest finite ones (this tick's unless its posture
    /// had a NaN in it); the damping acts on the measured velocity only when the state is
    /// `fresh`, since a damper on a velocity the robot side keeps repeating is a constant
    /// push, not a brake.
    fn controlled_stop(&self, state: &RobotState, fresh: bool, tick: u64) -> JointCommand {
        let mut cmd = JointCommand::zero(tick);
        for j in 0..NUM_JOINTS {
            let g = self.last_gravity[j];
            let qd = if fresh && state.qd[j].is_finite() {
                state.qd[j]
            } else {
                0.0
            };
            let max = self.limits.tau_max[j];
            cmd.tau[j] = (g - self.limits.stop_damping[j] * qd).clamp(-max, max);
        }
        cmd
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: [f64; NUM_JOINTS] = [0.0, 40.0, 0.0, -15.0, 0.0, 2.0, 0.0];
    const TIP: [f64; 3] = [0.5, 0.0, 0.3];

    fn layer() -> SafetyLayer {
        SafetyLayer::new(SafetyLimits::from_drives(
            [90.0, 90.0, 90.0, 90.0, 30.0, 30.0, 30.0],
            [2.4; NUM_JOINTS],
        ))
    }

    fn state(tick: u64) -> RobotState {
        RobotState::at_rest(tick, [0.1; NUM_JOINTS])
    }

    fn request(tick: u64, tau: f64) -> JointCommand {
        let mut c = JointCommand::zero(tick);
        c.tau = [tau; NUM_JOINTS];
        c
    }

    #[test]
    fn torques_are_clamped_to_the_drive_limits_and_rate_limited() {
        let mut s = layer_stepping(1000.0);
        let out = s.filter(&state(0), &request(0, 500.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(out.tau[0], 90.0);
        assert_eq!(out.tau[6], 30.0);
        assert_eq!(s.interventions().torque_clamped, 7);

        let mut s = layer();
        for tick in 0..100 {
            s.filter(
                &state(tick),
                &request(tick, 90.0),
                &G,
                &TIP,
                SpindleDuty::Off,
            );
        }
        // From 90 Nm, a request of -90 moves at most 2% of 90 = 1.8 Nm per tick.
        let out = s.filter(
            &state(100),
            &request(100, -90.0),
            &G,
            &TIP,
            SpindleDuty::Off,
        );
        assert!((out.tau[0] - 88.2).abs() < 1e-12, "{}", out.tau[0]);
        assert_eq!(out.tau[6], 30.0 - 0.6);
    }

    #[test]
    fn insert_never_commands_more_than_five_newton_metres() {
        let mut s = layer();
        for (tick, asked) in [(0, 12.0), (1, -30.0), (2, 4.0)] {
            let mut req = request(tick, 0.0);
            req.spindle_mode = SpindleMode::Torque.to_raw();
            req.spindle_setpoint = asked;
            let out = s.filter(&state(tick), &req, &G, &TIP, SpindleDuty::Insert);
            assert!(
                out.spindle_setpoint.abs() <= INSERT_SPINDLE_TORQUE_NM,
                "{asked} -> {}",
                out.spindle_setpoint
            );
        }
        let mut req = request(3, 0.0);
        req.spindle_mode = SpindleMode::Velocity.to_raw();
        req.spindle_setpoint = 10.0;
        let out = s.filter(&state(3), &req, &G, &TIP, SpindleDuty::Insert);
        assert_eq!(
            out.mode(),
            Ok(SpindleMode::Off),
            "velocity mode is refused during Insert"
        );
        // Unscrewing, the tool's full torque is allowed.
        let mut req = request(4, 0.0);
        req.spindle_mode = SpindleMode::Torque.to_raw();
        req.spindle_setpoint = 25.0;
        let out = s.filter(&state(4), &req, &G, &TIP, SpindleDuty::Unscrew);
        assert_eq!(out.spindle_setpoint, 25.0);
        assert_eq!(s.interventions().spindle_clamped, 2);
    }

    #[test]
    fn nan_in_state_or_command_gives_a_latched_controlled_stop() {
        let mut s = layer();
        let mut bad = request(0, 1.0);
        bad.tau[3] = f64::NAN;
        let out = s.filter(&state(0), &bad, &G, &TIP, SpindleDuty::Off);
        assert_eq!(s.fault(), Some(Fault::NonFiniteCommand));
        assert!(out.is_finite());
        assert_eq!(
            out.tau, G,
            "at rest a controlled stop is gravity compensation alone"
        );
        // Latched: a good command afterwards still gets the stop.
        let out = s.filter(&state(1), &request(1, 5.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(out.tau, G);
        s.reset();
        let out = s.filter(&state(2), &gravity_request(2), &G, &TIP, SpindleDuty::Off);
        assert_eq!(out.tau, G);

        let mut s = layer();
        let mut st = state(0);
        st.qd[1] = f64::INFINITY;
        let out = s.filter(&st, &request(0, 1.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(s.fault(), Some(Fault::NonFiniteState));
        assert!(out.is_finite());
    }

    #[test]
    fn a_stale_state_stream_holds_after_three_and_stops_after_twenty() {
        let mut s = layer();
        let first = s.filter(&state(5), &request(5, 3.0), &G, &TIP, SpindleDuty::Off);
        for n in 1..=19u32 {
            // The same tick again: nothing new from the robot side.
            let out = s.filter(&state(5), &request(5, 50.0), &G, &TIP, SpindleDuty::Off);
            if n >= HOLD_AFTER_STALE {
                assert_eq!(out.tau, first.tau, "held after {n} stale ticks");
            }
            assert_eq!(s.fault(), None);
        }
        s.filter(&state(5), &request(5, 50.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(s.fault(), Some(Fault::StaleState));
        assert_eq!(s.interventions().stale_holds, 17);
    }

    #[test]
    fn past_the_velocity_limit_only_braking_torque_passes() {
        let mut s = layer_stepping(1000.0);
        let mut st = state(0);
        st.qd[2] = 3.0;
        let out = s.filter(&st, &request(0, 1.0), &G, &TIP, SpindleDuty::Off);
        assert!(
            out.tau[2] < 0.0,
            "brakes the joint that is too fast: {}",
            out.tau[2]
        );
        assert_eq!(out.tau[1], 1.0, "other joints untouched");
        assert_eq!(s.interventions().velocity_limited, 1);
    }

    #[test]
    fn with_no_goal_that_turns_it_the_spindle_is_off_whatever_is_asked() {
        let mut s = layer();
        for (tick, mode, setpoint) in [
            (0, SpindleMode::Torque, 2.0),
            (1, SpindleMode::Velocity, -12.0),
            (2, SpindleMode::Torque, 0.0),
        ] {
            let mut req = request(tick, 0.0);
            req.spindle_mode = mode.to_raw();
            req.spindle_setpoint = setpoint;
            let out = s.filter(&state(tick), &req, &G, &TIP, SpindleDuty::Off);
            assert_eq!(out.mode(), Ok(SpindleMode::Off), "{mode:?} {setpoint}");
            assert_eq!(out.spindle_setpoint, 0.0);
        }
        assert_eq!(s.interventions().spindle_mode_refused, 3);
    }

    #[test]
    fn leaving_the_workspace_stops_the_arm() {
        let mut s = layer();
        s.filter(
            &state(0),
            &request(0, 1.0),
            &G,
            &[0.5, 0.0, -0.5],
            SpindleDuty::Off,
        );
        assert_eq!(s.fault(), Some(Fault::OutsideWorkspace));
    }

    /// A request of exactly the gravity torques (what holds the arm at rest).
    fn gravity_request(tick: u64) -> JointCommand {
        let mut c = JointCommand::zero(tick);
        c.tau = G;
        c
    }

    #[test]
    fn a_held_command_obeys_the_duty_of_the_tick_it_is_sent_on() {
        let mut s = layer();
        let mut req = gravity_request(5);
        req.spindle_mode = SpindleMode::Torque.to_raw();
        req.spindle_setpoint = 20.0;
        s.filter(&state(5), &req, &G, &TIP, SpindleDuty::Unscrew);
        for _ in 0..5 {
            let out = s.filter(&state(5), &req, &G, &TIP, SpindleDuty::Insert);
            assert!(
                out.spindle_setpoint.abs() <= INSERT_SPINDLE_TORQUE_NM,
                "{} Nm held into an Insert",
                out.spindle_setpoint
            );
        }
    }
    /// A layer whose torque steps are `step` Nm per tick on every joint.
    fn layer_stepping(step: f64) -> SafetyLayer {
        let mut limits = SafetyLimits::from_drives(
            [90.0, 90.0, 90.0, 90.0, 30.0, 30.0, 30.0],
            [2.4; NUM_JOINTS],
        );
        limits.tau_step_max = [step; NUM_JOINTS];
        SafetyLayer::new(limits)
    }

    #[test]
    fn the_first_command_steps_from_the_gravity_torques_not_from_anything() {
        let mut s = layer();
        let out = s.filter(&state(0), &request(0, 500.0), &G, &TIP, SpindleDuty::Off);
        for j in 0..NUM_JOINTS {
            let step = s.limits.tau_step_max[j];
            assert!(
                (out.tau[j] - G[j]).abs() <= step + 1e-12,
                "joint {j}: {} from gravity {}",
                out.tau[j],
                G[j]
            );
        }
    }

    #[test]
    fn after_a_reset_the_torque_steps_from_the_stop_not_from_before_the_fault() {
        let mut s = layer_stepping(1.0);
        for tick in 0..100 {
            s.filter(
                &state(tick),
                &request(tick, 10.0),
                &G,
                &TIP,
                SpindleDuty::Off,
            );
        }
        let mut bad = request(100, 10.0);
        bad.tau[0] = f64::NAN;
        let stop = s.filter(&state(100), &bad, &G, &TIP, SpindleDuty::Off);
        assert_eq!(stop.tau, G, "at rest the stop is gravity compensation");
        s.reset();
        let out = s.filter(&state(101), &request(101, 10.0), &G, &TIP, SpindleDuty::Off);
        for j in 0..NUM_JOINTS {
            assert!(
                (out.tau[j] - stop.tau[j]).abs() <= 1.0 + 1e-12,
                "joint {j} jumped from {} to {}",
                stop.tau[j],
                out.tau[j]
            );
        }
    }

    #[test]
    fn after_a_stale_hold_the_torque_steps_from_the_held_command() {
        let mut s = layer_stepping(1.0);
        let first = s.filter(&state(5), &gravity_request(5), &G, &TIP, SpindleDuty::Off);
        let mut held = first;
        for _ in 0..5 {
            // The same tick again, the law asking ever more.
            held = s.filter(&state(5), &request(5, 30.0), &G, &TIP, SpindleDuty::Off);
        }
        assert_eq!(held.tau, first.tau, "held");
        let out = s.filter(&state(6), &request(6, 30.0), &G, &TIP, SpindleDuty::Off);
        for j in 0..NUM_JOINTS {
            assert!(
                (out.tau[j] - held.tau[j]).abs() <= 1.0 + 1e-12,
                "joint {j} jumped from {} to {}",
                held.tau[j],
                out.tau[j]
            );
        }
    }
    #[test]
    fn past_the_velocity_limit_a_joint_under_gravity_is_braked_not_dropped() {
        let mut s = layer_stepping(1000.0);
        let mut st = state(0);
        // Joint 2 falls the way its 40 Nm of gravity pulls it, faster than its limit, and the
        // law has lost its gravity term: braking must not drop the arm.
        st.qd[1] = -2.5;
        let d = s.limits.stop_damping[1];
        let mut req = gravity_request(0);
        req.tau[1] = 0.0;
        let out = s.filter(&st, &req, &G, &TIP, SpindleDuty::Off);
        assert_eq!(out.tau[1], G[1] + d * 2.5, "gravity plus the brake");
        assert_eq!(s.interventions().velocity_limited, 1);
    }
    #[test]
    fn a_stop_on_a_state_the_model_cannot_use_keeps_the_last_gravity_it_had() {
        let mut s = layer();
        s.filter(&state(0), &gravity_request(0), &G, &TIP, SpindleDuty::Off);
        let mut st = state(1);
        st.q[3] = f64::NAN;
        // Gravity from a posture with a NaN in it is NaN everywhere.
        let out = s.filter(
            &st,
            &gravity_request(1),
            &[f64::NAN; NUM_JOINTS],
            &TIP,
            SpindleDuty::Off,
        );
        assert_eq!(s.fault(), Some(Fault::NonFiniteState));
        assert_eq!(out.tau, G, "the arm is held, not dropped");
    }

    #[test]
    fn a_stop_on_a_stale_stream_does_not_keep_pushing_with_the_last_velocity() {
        let mut s = layer();
        let mut st = state(5);
        st.qd[1] = 0.5;
        s.filter(&st, &gravity_request(5), &G, &TIP, SpindleDuty::Off);
        // The robot side repeats that state: its velocity is no longer the arm's.
        let mut out = gravity_request(5);
        for _ in 0..25 {
            out = s.filter(&st, &gravity_request(5), &G, &TIP, SpindleDuty::Off);
        }
        assert_eq!(s.fault(), Some(Fault::StaleState));
        assert_eq!(
            out.tau, G,
            "a damper on a velocity from the past is a constant push"
        );
    }

    #[test]
    fn skipped_states_that_repeated_an_old_tick_count_towards_the_stale_limits() {
        let mut s = layer();
        let first = s.filter(&state(5), &request(5, 3.0), &G, &TIP, SpindleDuty::Off);
        // Two repeats of tick 5 were skipped; the third one answered makes three: a hold.
        s.skipped_stale(2);
        let out = s.filter(&state(5), &request(5, 50.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(out.tau, first.tau);
        assert_eq!(s.interventions().stale_holds, 1);
        // Skipped repeats up to the stop limit: the next stale state stops the arm.
        s.skipped_stale(STOP_AFTER_STALE);
        s.filter(&state(5), &request(5, 50.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!(s.fault(), Some(Fault::StaleState));
        // A fresh state after skipped repeats is fresh.
        let mut s = layer();
        s.filter(&state(5), &request(5, 3.0), &G, &TIP, SpindleDuty::Off);
        s.skipped_stale(10);
        s.filter(&state(6), &request(6, 3.0), &G, &TIP, SpindleDuty::Off);
        assert_eq!((s.fault(), s.interventions().stale_holds), (None, 0));
    }
}
