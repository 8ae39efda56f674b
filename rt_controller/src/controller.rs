//! One tick of the controller, whatever drives it: the robot model, the primitive runner and
//! the safety layer, from a measured state (and any new goal) to the joint command.
//!
//! What the spindle may do ([`SpindleDuty`]) is decided here, from the kind of the goal the
//! runner is stepping, and handed to the safety layer: a primitive only asks.
//!
//! The process loop ([`crate::control_loop`]) calls it once per `RobotState` from the bus;
//! the in-process tests call it once per simulator step. Allocation-free.

use nalgebra::Isometry3;
use shared_types::{
    JointCommand, NUM_JOINTS, PredicateBelief, PrimitiveFeedback, PrimitiveGoal, PrimitiveKind,
    PrimitiveOutcome, PrimitiveResult, RobotState,
};

use crate::primitives::runner::{PrimitiveRunner, Stepped};
use crate::primitives::{PoseHistory, Tick};
use crate::safety::{SafetyLayer, SafetyLimits, SpindleDuty};
use robot_model::{JointVector, RobotModel};

/// The controller's tick length, s (the robot side's rate is 1 kHz).
pub const DT: f64 = 1e-3;

/// What one tick produced.
#[derive(Debug, Clone, Copy)]
pub struct TickOutput {
    /// The command for the robot side, through the safety layer.
    pub command: JointCommand,
    /// What the spindle was allowed to do on this tick.
    pub duty: SpindleDuty,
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
    /// Beliefs dropped by [`PredicateBelief::check`].
    refused_beliefs: u64,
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
            refused_beliefs: 0,
        }
    }

    /// Beliefs refused so far (not probabilities, or not finite).
    pub fn refused_beliefs(&self) -> u64 {
        self.refused_beliefs
    }

    /// Takes a belief from perception; primitives see the newest one about a frame before
    /// the tick they answer.
    pub fn observe(&mut self, belief: &PredicateBelief) {
        // A belief that is no probability or not finite never steers a primitive.
        if belief.check().is_err() {
            self.refused_beliefs += 1;
            return;
        }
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
        let duty = match out.goal {
            Some(Stepped {
                kind: PrimitiveKind::Disassemble,
                goal_id,
                started,
                thread: Some(thread),
            }) => {
                let duty =
                    self.safety
                        .unscrew((goal_id, started), thread, state.spindle_angle, &tool);
                // The feed left the pitch: the goal ends here, the spindle off.
                if duty == SpindleDuty::Off
                    && let Some(r) = self.runner.stop_feed(&tick)
                {
                    out.results[1] = Some(r);
                }
                duty
            }
            other => duty_of(other.map(|g| g.kind)),
        };
        let gravity: [f64; NUM_JOINTS] = self.model.gravity_torques(&poses).into();
        let tip: [f64; 3] = tool.translation.vector.into();
        let command = self
            .safety
            .filter(state, &out.request, &gravity, &tip, duty);
        if self.safety.fault().is_some()
            && let Some(r) = self.runner.abort(&tick, PrimitiveOutcome::SafetyStop)
        {
            out.results[1] = Some(r);
        }
        TickOutput {
            command,
            duty,
            results: out.results,
            feedback: out.feedback,
            tool,
        }
    }

    /// `states` states arrived that were skipped without an answer (the loop answers the
    /// newest waiting) and repeated an old tick: the safety layer counts them as stale.
    pub fn skipped_stale(&mut self, states: u32) {
        self.safety.skipped_stale(states);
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

/// What the spindle may do for a goal of `kind` (`None`: between goals). Only the goal's kind
/// counts: not the primitive's phase, nor its mode, nor anything else it says about itself.
/// A Disassemble goal's duty also depends on its feed ([`SafetyLayer::unscrew`]); one
/// without a thread to check it against (which the runner never starts) gets none.
fn duty_of(kind: Option<PrimitiveKind>) -> SpindleDuty {
    match kind {
        Some(PrimitiveKind::Insert) => SpindleDuty::Insert,
        Some(
            PrimitiveKind::Approach
            | PrimitiveKind::Mate
            | PrimitiveKind::Push
            | PrimitiveKind::Disassemble,
        )
        | None => SpindleDuty::Off,
    }
}

/// The newest of `beliefs` about a frame before `tick`.
fn belief_before(beliefs: &[Option<PredicateBelief>; 2], tick: u64) -> Option<&PredicateBelief> {
    beliefs.iter().flatten().find(|b| b.header.tick < tick)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::{Action, Progress};
    use crate::safety::SpindleDuty;
    use shared_types::primitive_params::{ApproachParams, DisassembleParams, InsertParams};
    use shared_types::{Header, Pose, PrimitiveKind, SpindleMode};

    /// The `accurate` scenario's start: the tool points down 30 mm above the bolt.
    const Q0: [f64; NUM_JOINTS] = [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0];

    fn controller() -> Controller {
        let arm = robot_model::ArmSource::builtin()
            .compose()
            .expect("the built-in arm composes");
        Controller::new(RobotModel::from_arm(&arm, Some("tool_tip")).expect("the arm loads"))
    }

    /// An Insert goal on a bolt 30 mm below the tool at `Q0`.
    fn insert_goal(c: &Controller, tick: u64) -> PrimitiveGoal {
        let tip = c.model.link_poses(&JointVector::from(Q0)).tip.translation;
        PrimitiveGoal {
            header: Header {
                tick,
                ..Header::default()
            },
            goal_id: 1,
            target: Pose {
                position: [tip.x, tip.y, tip.z - 0.03],
                rotation: [1.0, 0.0, 0.0, 0.0],
            },
            params: InsertParams::default().encode(),
            timeout_ms: 10_000,
            kind: PrimitiveKind::Insert.to_raw(),
            bolt_index: 0,
        }
    }

    #[test]
    fn an_insert_that_asks_for_20_nm_gets_5_and_one_that_asks_for_velocity_gets_the_spindle_off() {
        let mut c = controller();
        // A wrong Insert: 20 Nm in torque mode, in a phase it calls its last one.
        c.runner.forge = Some(|kind, action: &mut Action, progress: &mut Progress| {
            if kind == PrimitiveKind::Insert {
                action.spindle_mode = SpindleMode::Torque;
                action.spindle_setpoint = 20.0;
                *progress = Progress::Running {
                    fraction: 0.95,
                    phase: 3,
                };
            }
        });
        let goal = insert_goal(&c, 0);
        let out = c.tick(&RobotState::at_rest(0, Q0), Some(&goal));
        assert_eq!(out.duty, SpindleDuty::Insert);
        assert_eq!(out.command.mode(), Ok(SpindleMode::Torque));
        assert_eq!(
            out.command.spindle_setpoint, 5.0,
            "Insert's limit, whatever it asks"
        );
        assert_eq!(c.safety().interventions().spindle_clamped, 1);

        // The same Insert asking for the spindle's velocity loop (whose torque we do not bound).
        c.runner.forge = Some(|kind, action: &mut Action, _: &mut Progress| {
            if kind == PrimitiveKind::Insert {
                action.spindle_mode = SpindleMode::Velocity;
                action.spindle_setpoint = 10.0;
            }
        });
        let out = c.tick(&RobotState::at_rest(1, Q0), None);
        assert_eq!(out.command.mode(), Ok(SpindleMode::Off));
        assert_eq!(out.command.spindle_setpoint, 0.0);
        assert_eq!(c.safety().interventions().spindle_mode_refused, 1);

        // It ends seated while still asking for 20 Nm: from then on, between goals, the
        // spindle is off.
        c.runner.forge = Some(|kind, action: &mut Action, progress: &mut Progress| {
            if kind == PrimitiveKind::Insert {
                action.spindle_mode = SpindleMode::Torque;
                action.spindle_setpoint = 20.0;
                *progress = Progress::Done(PrimitiveOutcome::Succeeded);
            }
        });
        let out = c.tick(&RobotState::at_rest(2, Q0), None);
        assert_eq!(
            out.results[1].map(|r| r.outcome()),
            Some(Ok(PrimitiveOutcome::Succeeded))
        );
        assert!(out.command.spindle_setpoint.abs() <= 5.0);
        for tick in 3..10 {
            let out = c.tick(&RobotState::at_rest(tick, Q0), None);
            assert_eq!(out.duty, SpindleDuty::Off);
            assert_eq!(out.command.mode(), Ok(SpindleMode::Off));
        }
    }

    /// The controller and the simulator's world, in lock-step, as the process set runs them.
    struct InSim {
        world: sim::World,
        c: Controller,
        tick: u64,
        next_id: u64,
    }

    impl InSim {
        fn accurate(seed: u64) -> Self {
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
            let scenario = sim::Scenario::from_file(&root.join("sim/scenarios/accurate.toml"))
                .expect("the accurate scenario");
            Self {
                world: sim::World::from_scenario(&scenario, seed).expect("its world"),
                c: controller(),
                tick: 0,
                next_id: 1,
            }
        }

        /// Runs a goal of `kind` with `params` on the coarse bolt pose to its result; also the
        /// command sent on the tick it ended.
        fn run(
            &mut self,
            kind: PrimitiveKind,
            params: [f64; 8],
        ) -> (PrimitiveResult, JointCommand) {
            let goal = PrimitiveGoal {
                header: Header {
                    tick: self.tick,
                    ..Header::default()
                },
                goal_id: self.next_id,
                target: self.world.coarse_target_pose(),
                params,
                timeout_ms: 20_000,
                kind: kind.to_raw(),
                bolt_index: 0,
            };
            self.next_id += 1;
            let mut pending = Some(goal);
            for _ in 0..30_000 {
                let state = self.world.measure(self.tick);
                let out = self.c.tick(&state, pending.take().as_ref());
                self.world.apply(&out.command);
                self.world.step();
                self.tick += 1;
                if let Some(r) = out
                    .results
                    .into_iter()
                    .flatten()
                    .find(|r| r.goal_id == goal.goal_id)
                {
                    return (r, out.command);
                }
            }
            panic!("{kind:?} gave no result");
        }

        /// Approach and Insert: the socket seated on the bolt.
        fn seated(seed: u64) -> Self {
            let mut s = Self::accurate(seed);
            for (kind, params) in [
                (PrimitiveKind::Approach, ApproachParams::default().encode()),
                (PrimitiveKind::Insert, InsertParams::default().encode()),
            ] {
                let (r, _) = s.run(kind, params);
                assert_eq!(r.outcome(), Ok(PrimitiveOutcome::Succeeded), "{kind:?}");
            }
            s
        }
    }

    thread_local! {
        /// Where the forged Disassemble's feed started (its first target), per test thread.
        static FEED_START: std::cell::Cell<Option<nalgebra::Vector3<f64>>> =
            const { std::cell::Cell::new(None) };
    }

    /// A Disassemble that feeds `factor` times what it should, from where its feed starts.
    fn feed_off_by(factor: f64, action: &mut Action) {
        let target = &mut action.target;
        let start = FEED_START.with(|s| *s.get().get_or_insert(target.pose.translation.vector));
        FEED_START.with(|s| s.set(Some(start)));
        let fed = target.pose.translation.vector - start;
        target.pose.translation.vector = start + fed * factor;
        target.velocity *= factor;
    }

    #[test]
    fn a_disassemble_that_feeds_20_percent_off_the_pitch_is_stopped_before_the_socket_slips() {
        for (factor, forge) in [
            (
                1.2,
                (|kind, action: &mut Action, _: &mut Progress| {
                    if kind == PrimitiveKind::Disassemble {
                        feed_off_by(1.2, action);
                    }
                }) as fn(PrimitiveKind, &mut Action, &mut Progress),
            ),
            (0.8, |kind, action: &mut Action, _: &mut Progress| {
                if kind == PrimitiveKind::Disassemble {
                    feed_off_by(0.8, action);
                }
            }),
        ] {
            FEED_START.with(|s| s.set(None));
            let mut s = InSim::seated(1);
            s.c.runner.forge = Some(forge);
            let (r, command) = s.run(
                PrimitiveKind::Disassemble,
                DisassembleParams::default().encode(),
            );
            let bolt = &s.world.bolts()[0];
            eprintln!(
                "feed x{factor}: {:?} after {} ticks, rise {:.2} mm, {} cam-outs",
                r.outcome(),
                r.ticks_taken,
                bolt.rise * 1e3,
                bolt.camouts
            );
            assert_eq!(
                r.outcome(),
                Ok(PrimitiveOutcome::FeedMismatch),
                "feed x{factor}"
            );
            assert_eq!(bolt.camouts, 0, "feed x{factor}: the socket slipped first");
            assert_ne!(bolt.phase, sim::bolt::BoltPhase::Out);
            assert_eq!(
                command.mode(),
                Ok(SpindleMode::Off),
                "the spindle stops at once"
            );
            assert_eq!(s.c.safety().interventions().feed_mismatches, 1);
        }
    }
}
