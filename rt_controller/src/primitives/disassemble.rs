//! `Disassemble`: turn counter-clockwise at a set speed and feed away by exactly the pitch per
//! revolution, until the torque drops and the travel equals the thread length.
//!
//! Phases:
//! - 0 breaking loose: the spindle runs counter-clockwise in velocity mode (the nutrunner
//!   builds torque at stall up to its maximum); the tool holds its axial position;
//! - 1 unscrewing: the feed target moves away along the tool axis by `feed_ratio x pitch` per
//!   revolution the spindle encoder has turned since the start, through an axis that is stiff
//!   enough to carry the socket with the head and compliant across it;
//! - 2 releasing: the thread is out, or the primitive failed; the spindle goes to torque mode
//!   and its torque ramps down to zero (the wrist carries its reaction: dropping up to 30 Nm
//!   at once would snap the tool's roll);
//! - 3 retracting: after a success the tool lifts off.
//!
//! Failures: `Seized` when the spindle stalls at the tool's maximum torque for a second
//! without turning; `CamOut` when the torque drops to that of a free spindle before the
//! spindle has turned the thread out (the socket has slipped off the head).
//!
//! The feed is not this primitive's to vouch for: below it the controller compares the tool's
//! measured travel with the pitch times the turns and stops the spindle when they part
//! ([`crate::safety::SafetyLayer::unscrew`], `FeedMismatch`), whatever is asked here.

use std::f64::consts::TAU;

use nalgebra::Isometry3;
use shared_types::primitive_params::DisassembleParams;
use shared_types::{PrimitiveOutcome, SpindleMode};

use super::motion::Motion;
use super::{Action, Dwell, Progress, Release, Tick, z_axis};
use crate::impedance::{ImpedanceGains, TaskTarget};
use crate::trajectory::MotionLimits;

/// Spindle angle turned that means the bolt has broken loose, rad.
const BROKEN_LOOSE_RAD: f64 = 0.3;
/// Ticks stalled at the tool's maximum that mean a seized bolt (a stall this long at full
/// torque does not end in break-loose; holding it longer only loads the wrist).
const SEIZED_TICKS: u32 = 250;
/// Ticks at free-spindle torque that mean nothing is on the socket any more.
const FREE_TICKS: u32 = 40;
/// How close to the thread length the turned-out rise must be for a drop in torque to mean
/// "out" rather than "cammed out", m.
const OUT_MARGIN: f64 = 0.0008;

/// The gains of the feed: stiff along the tool axis so the socket follows its target with the
/// head (a mismatched feed then loads the socket and cams it out, as on a real tool); across
/// it the motion gains hold the axis where Insert seated it (the socket's compliance takes
/// the rest); the axial integral removes the model's weight error. The roll about the tool axis keeps the motion gains: stiffer, it
/// couples through the (not dynamically consistent) null-space term into an oscillation of
/// the four near-vertical joints once the bolt turns.
fn feed_gains() -> ImpedanceGains {
    let motion = ImpedanceGains::default();
    ImpedanceGains {
        k_pos: [motion.k_pos[0], motion.k_pos[1], 15_000.0],
        d_pos: [motion.d_pos[0], motion.d_pos[1], 250.0],
        ki_pos: [0.0, 0.0, 20_000.0],
        ki_rot: [0.0; 3],
        ..motion
    }
}

/// Time over which the spindle speed ramps up, s: a soft start, so the reaction torque on
/// the wrist builds up instead of kicking it.
const SOFT_START_S: f64 = 0.25;

/// The Disassemble controller.
#[derive(Debug, Clone, Default)]
pub struct Disassemble {
    params: Option<DisassembleParams>,
    start: Isometry3<f64>,
    start_angle: f64,
    started: u64,
    phase: u32,
    stall: Dwell,
    free: Dwell,
    retract: Motion,
    /// The outcome decided, reported after the release (and, on success, the retract).
    pending: Option<PrimitiveOutcome>,
    release: Release,
    /// Where the feed stood when the release began.
    hold: TaskTarget,
}

/// Time over which the spindle torque is released, s.
const RELEASE_S: f64 = 0.2;

impl Disassemble {
    /// Starts unscrewing the bolt the socket is seated on, from where the tool is, with the
    /// held pose `from`'s orientation (the held position may press on the head).
    pub fn start(&mut self, t: &Tick, from: &Isometry3<f64>, params: DisassembleParams) {
        self.params = Some(params);
        self.start = Isometry3::from_parts(t.tool.translation, from.rotation);
        self.start_angle = t.state.spindle_angle;
        self.started = t.tick;
        self.phase = 0;
        self.stall.reset();
        self.free.reset();
        self.pending = None;
        self.hold = TaskTarget::hold(t.tool);
    }

    /// The failure it has decided and not yet reported (it reports after releasing the
    /// spindle's torque): what a goal stopped during that release ended with in fact.
    pub fn decided_failure(&self) -> Option<PrimitiveOutcome> {
        self.pending.filter(|o| *o != PrimitiveOutcome::Succeeded)
    }

    /// Revolutions turned counter-clockwise since the start.
    fn revolutions(&self, t: &Tick) -> f64 {
        (self.start_angle - t.state.spindle_angle) / TAU
    }

    /// One tick.
    pub fn step(&mut self, t: &Tick) -> (Action, Progress) {
        let Some(p) = self.params else {
            let action = Action::hold(TaskTarget::hold(t.tool));
            return (action, Progress::Done(PrimitiveOutcome::InvalidGoal));
        };
        let axis = z_axis(&self.start);
        let revs = self.revolutions(t).max(0.0);
        let rise = revs * p.pitch_m;
        let since = t.tick.saturating_sub(self.started) as f64 * t.dt;
        let speed = -p.speed_rev_s * TAU * (since / SOFT_START_S).min(1.0);
        if self.phase == 3 {
            let target = self.retract.sample(t.tick);
            let progress = if self.retract.finished(t.tick) {
                Progress::Done(PrimitiveOutcome::Succeeded)
            } else {
                Progress::Running {
                    fraction: 0.9 + 0.1 * self.retract.fraction(t.tick),
                    phase: 3,
                }
            };
            return (Action::hold(target), progress);
        }
        if self.phase == 2 {
            let (torque, released) = self.release.step(t.dt);
            let mut action = Action::hold(self.hold);
            action.gains = feed_gains();
            action.spindle_mode = SpindleMode::Torque;
            action.spindle_setpoint = torque;
            if !released {
                let progress = Progress::Running {
                    fraction: 0.9,
                    phase: 2,
                };
                return (action, progress);
            }
            let outcome = self.pending.unwrap_or(PrimitiveOutcome::Succeeded);
            if outcome != PrimitiveOutcome::Succeeded {
                return (action, Progress::Done(outcome));
            }
            self.phase = 3;
            let mut up = self.hold.pose;
            up.translation.vector -= axis * p.retract_m;
            self.retract
                .start(t.tick, self.hold.pose, &[up], MotionLimits::default());
            let progress = Progress::Running {
                fraction: 0.9,
                phase: 3,
            };
            return (action, progress);
        }
        let mut outcome = None;
        let torque = t.state.spindle_torque.abs();
        let free = self.free.hold(torque < p.free_torque_nm, FREE_TICKS);
        if self.phase == 0 {
            if revs * TAU > BROKEN_LOOSE_RAD {
                self.phase = 1;
                self.free.reset();
            } else if self
                .stall
                .hold(torque >= 0.95 * p.tool_max_torque_nm, SEIZED_TICKS)
            {
                outcome = Some(PrimitiveOutcome::Seized);
            } else if free && revs * TAU > 0.05 {
                // Turning with nothing on the socket before anything broke loose.
                outcome = Some(PrimitiveOutcome::CamOut);
            }
        } else if free {
            outcome = Some(if rise >= p.thread_length_m - OUT_MARGIN {
                PrimitiveOutcome::Succeeded
            } else {
                PrimitiveOutcome::CamOut
            });
        }
        // Feed away (minus the tool axis) by the ratio times the pitch per revolution.
        let feed = p.feed_ratio * rise;
        let mut target = TaskTarget::hold(self.start);
        target.pose.translation.vector -= axis * feed;
        let feed_speed = p.feed_ratio * p.pitch_m * (-t.state.spindle_velocity / TAU).max(0.0);
        for i in 0..3 {
            target.velocity[i] = -axis[i] * feed_speed;
        }
        let action = Action {
            target,
            gains: feed_gains(),
            spindle_mode: SpindleMode::Velocity,
            spindle_setpoint: speed,
        };
        if outcome.is_some() {
            // Release the spindle from the torque it has now, holding where the feed is.
            self.pending = outcome;
            self.release.start(t.state.spindle_torque, RELEASE_S);
            self.hold = TaskTarget::hold(target.pose);
            self.phase = 2;
        }
        let progress = Progress::Running {
            fraction: (0.1 + 0.8 * rise / p.thread_length_m).min(0.9),
            phase: self.phase,
        };
        (action, progress)
    }
}
