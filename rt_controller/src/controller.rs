//! One tick of the controller, whatever drives it: the robot model, the primitive runner and
//! the safety layer, from a measured state (and any new goal) to the joint command.
//!
//! The process loop ([`crate::control_loop`]) calls it once per `RobotState` from the bus;
//! the in-process tests call it once per simulator step. Allocation-free.

use nalgebra::Isometry3;
use shared_types::{
    JointCommand, NUM_JOINTS, PredicateBelief, PrimitiveFeedback, PrimitiveGoal, PrimitiveOutcome,
    PrimitiveResult, RobotState,
};

use crate::primitives::runner::PrimitiveRunner;
use crate::primitives::{PoseHistory, Tick};
use crate::safety::{SafetyLayer, SafetyLimits};
use robot_model::{JointVector, RobotModel};

/// The controller's tick length, s (the robot side's rate is 1 kHz).
pub const DT: f64 = 1e-3;

/// What one tick produced.
#[derive(Debug, Clone, Copy)]
pub struct TickOutput {
    /// The command for the robot side, through the safety layer.
    pub command: JointCommand,
    /// Goals that ended on this tick.
    pub results: [Option<PrimitiveResult>; 2],
    /// Progress of the running goal, when due.
    pub feedback: Option<PrimitiveFeedback>,
    /// The tool pose measured this tick.
    pub tool: Isometry3<f64>,
}

/// The controller's state between ticks.
#[derive(Debug, Clone)]
pub struct Controller {
    model: RobotModel,
    runner: PrimitiveRunner,
    safety: SafetyLayer,
    history: PoseHistory,
    /// The newest belief and the one before it: a belief about the frame of the tick being
    /// answered may or may not have arrived yet (perception works on it while we do), so it
    /// is used from the next tick on, whatever the timing.
    beliefs: [Option<PredicateBelief>; 2],
    started: bool,
}

impl Controller {
    /// A controller for `model`; the safety layer's limits come from its drives.
    pub fn new(model: RobotModel) -> Self {
        // Stop damping bounded by the inertia of the zero posture, where the stretched arm's
        // inertia about the base axis is least.
        let limits = SafetyLimits::from_model(&model, &JointVector::zeros());
        Self {
            model,
            runner: PrimitiveRunner::new(JointVector::zeros()),
            safety: SafetyLayer::new(limits),
            history: PoseHistory::default(),
            beliefs: [None, None],
            started: false,
        }
    }

    /// Takes a belief from perception; primitives see the newest one about a frame before
    /// the tick they answer.
    pub fn observe(&mut self, belief: &PredicateBelief) {
        match self.beliefs[0] {
            Some(b) if belief.header.tick < b.header.tick => {}
            Some(b) if belief.header.tick == b.header.tick => self.beliefs[0] = Some(*belief),
            newest => self.beliefs = [Some(*belief), newest],
        }
    }

    /// The command answering `state`, with `goal` starting on this tick if one arrived.
    pub fn tick(&mut self, state: &RobotState, goal: Option<&PrimitiveGoal>) -> TickOutput {
        let q = JointVector::from(state.q);
        let qd = JointVector::from(state.qd);
        if !self.started {
            // The arm's redundancy is kept near the posture it started in.
            self.runner.set_posture(q);
            self.started = true;
        }
        let poses = self.model.link_poses(&q);
        let tool = poses.tip;
        self.history.push(state.header.tick, tool);
        let tick = Tick {
            tick: state.header.tick,
            dt: DT,
            state,
            tool,
            tool_velocity: self.model.jacobian(&poses) * qd,
            belief: belief_before(&self.beliefs, state.header.tick),
            history: &self.history,
        };
        let mut out = self.runner.tick(&tick, goal, &self.model, &poses, &q, &qd);
        let gravity: [f64; NUM_JOINTS] = self.model.gravity_torques(&poses).into();
        let tip: [f64; 3] = tool.translation.vector.into();
        let command = self
            .safety
            .filter(state, &out.request, &gravity, &tip, out.duty);
        if self.safety.fault().is_some()
            && let Some(r) = self.runner.abort(&tick, PrimitiveOutcome::SafetyStop)
        {
            out.results[1] = Some(r);
        }
        TickOutput {
            command,
            results: out.results,
            feedback: out.feedback,
            tool,
        }
    }

    /// The safety layer (its interventions and fault are reported).
    pub fn safety(&self) -> &SafetyLayer {
        &self.safety
    }

    /// The primitive runner.
    pub fn runner(&self) -> &PrimitiveRunner {
        &self.runner
    }
}

/// The newest of `beliefs` about a frame before `tick`.
fn belief_before(beliefs: &[Option<PredicateBelief>; 2], tick: u64) -> Option<&PredicateBelief> {
    beliefs.iter().flatten().find(|b| b.header.tick < tick)
}
