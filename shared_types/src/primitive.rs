//! Primitive goals, feedback and results between the planner and the controller.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::impl_message;
use crate::{Header, InvalidDiscriminant, Pose, wire_enum};

wire_enum! {
    /// The five primitives of the paper (section 3).
    PrimitiveKind {
        /// Move to a hover pose above the bolt, tool axis along the bolt axis.
        Approach = 0,
        /// Align the tool axis with the bolt from the wrist camera, closed loop.
        Mate = 1,
        /// Sweep obstacles out of the socket's clearance zone.
        Push = 2,
        /// Descend, rotate slowly clockwise until the socket seats; stop above 5 Nm.
        Insert = 3,
        /// Rotate counter-clockwise and feed away at pitch x revolutions per second.
        Disassemble = 4,
    }
}

wire_enum! {
    /// How a primitive ended: success, or the reason it failed.
    PrimitiveOutcome {
        /// The primitive reached its effect.
        Succeeded = 0,
        /// It did not finish within its timeout.
        Timeout = 1,
        /// The socket never engaged the bolt head.
        NoEngagement = 2,
        /// The expected depth was not reached.
        DepthNotReached = 3,
        /// The socket cammed out of the head while unscrewing.
        CamOut = 4,
        /// The bolt did not break loose within the tool's maximum torque.
        Seized = 5,
        /// The safety layer stopped the arm.
        SafetyStop = 6,
        /// The goal was malformed (unknown kind, non-finite parameters).
        InvalidGoal = 7,
        /// A newer goal or a shutdown replaced it.
        Preempted = 8,
        /// Obstacles were still inside the clearance zone afterwards.
        ObstacleNotCleared = 9,
        /// The alignment residual stayed above the engagement tolerance.
        ResidualTooLarge = 10,
        /// The wrist camera did not see the target bolt.
        TargetNotSeen = 11,
        /// Unscrewing, the tool's travel away from the head left the thread's pitch times
        /// the turns by more than the tolerance: a cam-out risk, stopped by the controller
        /// below the primitive (the spindle off for the rest of the goal) before the socket
        /// slipped off the head.
        FeedMismatch = 12,
    }
}

/// A primitive to execute. `params` are primitive-specific (documented with each primitive
/// controller); unused entries are zero.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/PrimitiveGoal/v1")]
pub struct PrimitiveGoal {
    /// Sequence number, the tick at which the goal starts, publish time. The controller
    /// starts it on the first state of that tick or later: a goal answering tick k says k + 1,
    /// so it starts on the same tick however early it arrives.
    pub header: Header,
    /// Identifies this goal in feedback and result; increasing per planner.
    pub goal_id: u64,
    /// Target pose (for example the coarse bolt pose of Approach), base frame.
    pub target: Pose,
    /// Primitive-specific parameters.
    pub params: [f64; 8],
    /// Sim-time budget, ms; the controller reports `Timeout` when it is spent.
    pub timeout_ms: u64,
    /// A [`PrimitiveKind`] as `u32`.
    pub kind: u32,
    /// Which bolt of the scenario the goal is about.
    pub bolt_index: u32,
}

impl PrimitiveGoal {
    /// The primitive, checked.
    pub fn kind(&self) -> Result<PrimitiveKind, InvalidDiscriminant> {
        PrimitiveKind::from_raw(self.kind)
    }
}

/// Progress of the running goal, published by the controller while it runs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/PrimitiveFeedback/v1")]
pub struct PrimitiveFeedback {
    /// Sequence number, tick, publish time.
    pub header: Header,
    /// The goal this is about.
    pub goal_id: u64,
    /// Fraction done, 0..1, as the primitive understands it.
    pub progress: f64,
    /// Spindle torque now, Nm.
    pub spindle_torque: f64,
    /// Tool position error to the primitive's current target, m.
    pub position_error: f64,
    /// A [`PrimitiveKind`] as `u32`.
    pub kind: u32,
    /// Primitive-specific phase number.
    pub phase: u32,
}

/// How a goal ended.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/PrimitiveResult/v2")]
pub struct PrimitiveResult {
    /// Sequence number, tick at which it ended, publish time.
    pub header: Header,
    /// The goal this is about.
    pub goal_id: u64,
    /// Ticks from start to end.
    pub ticks_taken: u64,
    /// Largest spindle torque measured while it ran, Nm.
    pub max_spindle_torque: f64,
    /// A [`PrimitiveKind`] as `u32`.
    pub kind: u32,
    /// A [`PrimitiveOutcome`] as `u32` (v2: `FeedMismatch` added, which a v1 reader would
    /// not know).
    pub outcome: u32,
}

impl PrimitiveResult {
    /// The outcome, checked.
    pub fn outcome(&self) -> Result<PrimitiveOutcome, InvalidDiscriminant> {
        PrimitiveOutcome::from_raw(self.outcome)
    }
}

impl_message!(PrimitiveGoal, PrimitiveFeedback, PrimitiveResult);

const _: () = assert!(core::mem::size_of::<PrimitiveGoal>() == 24 + 8 + 56 + 64 + 8 + 8);
const _: () = assert!(core::mem::size_of::<PrimitiveFeedback>() == 24 + 32 + 8);
const _: () = assert!(core::mem::size_of::<PrimitiveResult>() == 24 + 24 + 8);
