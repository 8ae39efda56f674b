//! Every topic of the bus: its name under the instance root, its message type and its QoS.
//!
//! This is the one place where service names and their payload types are paired, so a
//! publisher and a subscriber cannot disagree by construction inside the workspace; a binary
//! built from another version is refused at open time (see [`crate::OpenError::TypeMismatch`]).

use core::marker::PhantomData;

use shared_types::{
    CoarseBolts, DepthFrame, GroundTruthSample, JointCommand, PlannerStatus, PredicateBelief,
    PrimitiveFeedback, PrimitiveGoal, PrimitiveResult, RobotState, SimControl, SurveyRequest,
    TaskSpec,
};

/// A named, typed topic with its quality of service.
#[derive(Debug)]
pub struct Topic<T> {
    /// Name below the instance root, e.g. `robot/state`.
    pub name: &'static str,
    /// Samples a subscriber can hold before the oldest is overwritten.
    pub buffer: usize,
    /// Samples kept for late subscribers.
    pub history: usize,
    /// Publishers the service admits.
    pub max_publishers: usize,
    /// Subscribers the service admits.
    pub max_subscribers: usize,
    _payload: PhantomData<fn() -> T>,
}

impl<T> Topic<T> {
    const fn new(name: &'static str, buffer: usize) -> Self {
        Self {
            name,
            buffer,
            history: 0,
            max_publishers: 2,
            max_subscribers: 8,
            _payload: PhantomData,
        }
    }

    /// The same topic keeping `history` samples for subscribers that connect late.
    const fn with_history(mut self, history: usize) -> Self {
        self.history = history;
        self
    }
}

/// Measured robot state, robot side to controller, once per tick.
pub const ROBOT_STATE: Topic<RobotState> = Topic::new("robot/state", 4);
/// Joint torques, controller to robot side, once per tick.
pub const ROBOT_COMMAND: Topic<JointCommand> = Topic::new("robot/command", 4);
/// Wrist depth camera frames.
///
/// Camera topics keep the last frame as history: a frame published while a subscriber's
/// connection is still being set up is delivered when it completes instead of being lost.
pub const CAMERA_WRIST: Topic<DepthFrame> = Topic::new("camera/wrist", 2).with_history(1);
/// Global (overhead) depth camera frames (history as for [`CAMERA_WRIST`]).
pub const CAMERA_GLOBAL: Topic<DepthFrame> = Topic::new("camera/global", 2).with_history(1);
/// Perception's belief, one per camera tick.
pub const BELIEF: Topic<PredicateBelief> = Topic::new("perception/belief", 16);
/// Survey requests, planner to perception: average these global frames.
pub const SURVEY_REQUEST: Topic<SurveyRequest> = Topic::new("perception/survey", 4);
/// Survey answers, perception to planner: the bolt heads the averaged frames show.
pub const COARSE_BOLTS: Topic<CoarseBolts> = Topic::new("perception/bolts", 4);
/// Primitive goals, planner to controller.
pub const PRIMITIVE_GOAL: Topic<PrimitiveGoal> = Topic::new("primitive/goal", 4);
/// Primitive progress, controller to planner.
pub const PRIMITIVE_FEEDBACK: Topic<PrimitiveFeedback> = Topic::new("primitive/feedback", 4);
/// Primitive results, controller to planner.
pub const PRIMITIVE_RESULT: Topic<PrimitiveResult> = Topic::new("primitive/result", 4);
/// The task (coarse bolt poses, thread), robot side to planner, once at the start; kept for
/// a planner that connects late.
pub const TASK: Topic<TaskSpec> = Topic::new("task/spec", 2).with_history(1);
/// The planner's status: done or failed ends the episode.
pub const PLANNER_STATUS: Topic<PlannerStatus> = Topic::new("planner/status", 4);
/// Episode announcements from the robot side to every participant.
pub const SIM_CONTROL: Topic<SimControl> = Topic::new("sim/control", 4);
/// Simulator ground truth, every camera tick: for the evaluation recorder only, never for a
/// process of the set (it would cheat the experiment). Nobody waits on it.
pub const TRUTH_STATE: Topic<GroundTruthSample> = Topic::new("truth/state", 4);
