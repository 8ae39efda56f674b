//! The paper's five primitive controllers, as goals the 1 kHz loop executes.
//!
//! A primitive is a small state machine over what the robot measures (joint state, flange
//! force/torque, spindle angle and torque) and what perception believes (bolt offset,
//! obstacles). Each tick it answers with an [`Action`]: a task-space target with the gains to
//! track it and a spindle request; and with its [`Progress`], which ends in a
//! [`PrimitiveOutcome`]. What the spindle may do is not the primitive's to say: the controller
//! derives it from the goal's kind ([`crate::safety::SpindleDuty`]). The
//! [`runner::PrimitiveRunner`] owns one preallocated instance of each, starts them from goals,
//! enforces the goal's timeout, and holds the pose between goals, so nothing in the loop
//! allocates.
//!
//! Frames: poses are of the tool frame (`tool_tip`: origin at the socket mouth, z along the
//! spindle, out of the socket) in the robot base frame. A bolt pose (the goal's `target`) has
//! its origin at the head-top centre and z along the bolt axis, out of the hole: the tool
//! points along minus that axis when it works on the bolt.

pub mod approach;
pub mod disassemble;
pub mod insert;
pub mod mate;
pub mod motion;
pub mod push;
pub mod runner;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};
use shared_types::{Pose, PredicateBelief, PrimitiveOutcome, RobotState, SpindleMode};

use crate::impedance::{ImpedanceGains, TaskTarget};

/// Ticks of tool poses kept, to place a belief taken a while ago (perception answers within
/// one camera period, 33 ticks, in lock-step; more in real time).
pub const POSE_HISTORY: usize = 256;

/// The tool poses of the last [`POSE_HISTORY`] ticks, by tick.
#[derive(Debug, Clone)]
pub struct PoseHistory {
    ticks: [u64; POSE_HISTORY],
    poses: [Isometry3<f64>; POSE_HISTORY],
}

impl Default for PoseHistory {
    fn default() -> Self {
        Self {
            ticks: [u64::MAX; POSE_HISTORY],
            poses: [Isometry3::identity(); POSE_HISTORY],
        }
    }
}

impl PoseHistory {
    /// Records the tool pose measured at `tick`.
    pub fn push(&mut self, tick: u64, pose: Isometry3<f64>) {
        let i = (tick % POSE_HISTORY as u64) as usize;
        self.ticks[i] = tick;
        self.poses[i] = pose;
    }

    /// The tool pose at `tick`, if it is still remembered.
    pub fn at(&self, tick: u64) -> Option<Isometry3<f64>> {
        let i = (tick % POSE_HISTORY as u64) as usize;
        (self.ticks[i] == tick).then_some(self.poses[i])
    }
}

/// What a primitive sees on one tick.
#[derive(Debug, Clone, Copy)]
pub struct Tick<'a> {
    /// The tick being answered.
    pub tick: u64,
    /// Tick length, s.
    pub dt: f64,
    /// The measured state.
    pub state: &'a RobotState,
    /// Tool pose from the measured joints, base frame.
    pub tool: Isometry3<f64>,
    /// Tool twist (linear, angular) from the measured joint velocities, base frame.
    pub tool_velocity: Vector6<f64>,
    /// The newest belief perception has published, if any (it may be about an older tick).
    pub belief: Option<&'a PredicateBelief>,
    /// Tool poses of recent ticks, to place that belief.
    pub history: &'a PoseHistory,
}

impl Tick<'_> {
    /// Tool origin, base frame.
    pub fn position(&self) -> Vector3<f64> {
        self.tool.translation.vector
    }

    /// Tool linear speed, m/s.
    pub fn speed(&self) -> f64 {
        self.tool_velocity.fixed_rows::<3>(0).norm()
    }

    /// The newest belief about a tick at or after `tick`, with the tool pose it was taken
    /// from: `None` until perception has looked again.
    pub fn belief_since(&self, tick: u64) -> Option<(&PredicateBelief, Isometry3<f64>)> {
        let b = self.belief?;
        if b.header.tick < tick {
            return None;
        }
        Some((b, self.history.at(b.header.tick)?))
    }
}

/// What a primitive asks of the loop this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// Where the tool should be.
    pub target: TaskTarget,
    /// The impedance to get it there with.
    pub gains: ImpedanceGains,
    /// The spindle's mode.
    pub spindle_mode: SpindleMode,
    /// The spindle's setpoint, in the mode's unit.
    pub spindle_setpoint: f64,
}

impl Action {
    /// Holding `target` with the default gains, spindle off.
    pub fn hold(target: TaskTarget) -> Self {
        Self {
            target,
            gains: ImpedanceGains::default(),
            spindle_mode: SpindleMode::Off,
            spindle_setpoint: 0.0,
        }
    }
}

/// How a primitive is doing after this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Still working: fraction done (0..1, as the primitive understands it) and its phase.
    Running {
        /// Fraction done.
        fraction: f64,
        /// Primitive-specific phase number (documented with each primitive).
        phase: u32,
    },
    /// Finished with this outcome.
    Done(PrimitiveOutcome),
}

/// A pose off the bus as an isometry (the quaternion normalised; a zero one gives NaN, which
/// the caller's finiteness check refuses).
pub fn isometry(p: &Pose) -> Isometry3<f64> {
    let [w, x, y, z] = p.rotation;
    Isometry3::from_parts(
        Translation3::from(p.position),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// Unit z axis of a pose (the tool axis of a tool pose, the bolt axis of a bolt pose).
pub fn z_axis(pose: &Isometry3<f64>) -> Vector3<f64> {
    pose.rotation * Vector3::z()
}

/// The tool pose `height` above `head` on the bolt axis `up`, pointing down the axis, turned
/// from `current` by the smallest rotation that does so (the spindle's roll is kept).
pub fn pose_above(
    head: &Point3<f64>,
    up: &Vector3<f64>,
    height: f64,
    current: &UnitQuaternion<f64>,
) -> Isometry3<f64> {
    let now = current * Vector3::z();
    let turn = UnitQuaternion::rotation_between(&now, &(-up)).unwrap_or_else(|| {
        // Pointing exactly the wrong way: turn half a revolution about the tool x axis.
        UnitQuaternion::from_axis_angle(&(current * Vector3::x_axis()), std::f64::consts::PI)
    });
    Isometry3::from_parts(
        Translation3::from(head.coords + up * height),
        turn * current,
    )
}

/// Counts consecutive ticks on which a condition holds, for "settled for 50 ms" checks.
#[derive(Debug, Clone, Copy, Default)]
pub struct Dwell {
    ticks: u32,
}

impl Dwell {
    /// Feeds this tick's condition; true once it has held for `needed` ticks in a row.
    pub fn hold(&mut self, condition: bool, needed: u32) -> bool {
        self.ticks = if condition { self.ticks + 1 } else { 0 };
        self.ticks >= needed
    }

    /// Starts counting afresh.
    pub fn reset(&mut self) {
        self.ticks = 0;
    }

    /// Feeds this tick's "the motion is over and the tool rests on its `target`" (per
    /// `rest`); true once it has held for `rest.ticks` in a row.
    pub fn at_rest(
        &mut self,
        rest: &Rest,
        motion: &motion::Motion,
        target: &TaskTarget,
        t: &Tick,
    ) -> bool {
        let error = (target.pose.translation.vector - t.position()).norm();
        let still = motion.finished(t.tick) && error < rest.error_m && t.speed() < rest.speed_m_s;
        self.hold(still, rest.ticks)
    }
}

/// When a tool at the end of its motion counts as at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    /// Largest distance from the target, m.
    pub error_m: f64,
    /// Largest speed, m/s.
    pub speed_m_s: f64,
    /// Ticks in a row both must hold.
    pub ticks: u32,
}

/// Ramps a spindle torque down to zero at the end of a primitive: the wrist carries the
/// spindle's reaction, and letting go of it at once would snap the tool's roll.
#[derive(Debug, Clone, Copy, Default)]
pub struct Release {
    from: f64,
    over_s: f64,
    ticks: u32,
}

impl Release {
    /// Starts releasing `from` Nm over `over_s` seconds.
    pub fn start(&mut self, from: f64, over_s: f64) {
        *self = Self {
            from,
            over_s,
            ticks: 0,
        };
    }

    /// One tick of `dt` s: the torque to command now, and whether the release is over.
    pub fn step(&mut self, dt: f64) -> (f64, bool) {
        self.ticks += 1;
        let left = 1.0 - f64::from(self.ticks) * dt / self.over_s;
        (self.from * left.max(0.0), left <= 0.0)
    }
}
