//! The controller's primitives against the simulator's world, in one process: the
//! controller's tick (the same the process runs) answers every state the world measures. Perception is replaced by `oracle_belief`, which reads the true bolt and obstacles
//! (plus noise the test chooses), so a primitive is judged on its control, not on vision.

use std::path::Path;

use nalgebra::{Isometry3, Point3};
use rt_controller::controller::Controller;
use rt_controller::primitives::isometry;
use rt_controller::safety::SpindleDuty;
use shared_types::{
    Header, MAX_OBSTACLES, ObstacleEstimate, Pose, PredicateBelief, PrimitiveGoal, PrimitiveKind,
    PrimitiveOutcome, PrimitiveResult, SpindleMode, belief_flags,
};
use sim::{Scenario, World};

/// Camera period in ticks (30 Hz).
pub const CAMERA_TICKS: u64 = 33;

pub struct SimEpisode {
    pub world: World,
    pub controller: Controller,
    pub tick: u64,
    next_goal: u64,
    /// Lateral error added to the oracle's bolt offset, m (tool frame x, y).
    pub offset_bias: [f64; 2],
    /// Whether the oracle reports obstacles.
    pub see_obstacles: bool,
    /// Whether the oracle sees the bolt.
    pub see_bolt: bool,
    /// An obstacle the oracle reports at this world position whatever happens (a 20 mm cube
    /// that nothing can move).
    pub phantom_obstacle: Option<[f64; 3]>,
    /// The runner's last feedback.
    pub feedback: Option<shared_types::PrimitiveFeedback>,
    /// Ticks on which the socket touched the target bolt's head (resting or engaged).
    pub bolt_touched_ticks: u64,
    /// Largest spindle torque sent in torque mode during Insert, Nm.
    pub max_insert_command: f64,
    /// Ticks on which Insert sent a velocity-mode spindle command.
    pub insert_velocity_ticks: u64,
}

impl SimEpisode {
    pub fn new(scenario: &str, seed: u64) -> Self {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let scenario = Scenario::from_file(&root.join(format!("sim/scenarios/{scenario}.toml")))
            .expect("scenario");
        Self::from_scenario(&scenario, seed)
    }

    pub fn from_scenario(scenario: &Scenario, seed: u64) -> Self {
        let world = World::from_scenario(scenario, seed).expect("world");
        let model = super::xmate(Some("tool_tip"));
        Self {
            world,
            controller: Controller::new(model),
            tick: 0,
            next_goal: 1,
            offset_bias: [0.0; 2],
            see_obstacles: true,
            see_bolt: true,
            bolt_touched_ticks: 0,
            feedback: None,
            phantom_obstacle: None,
            max_insert_command: 0.0,
            insert_velocity_ticks: 0,
        }
    }

    /// The coarse bolt pose the planner would send.
    pub fn coarse(&self) -> Pose {
        self.world.coarse_target_pose()
    }

    /// The true bolt pose (head top, z up).
    pub fn true_bolt(&self) -> Pose {
        let t = self.world.truth();
        let b = &t.bolts[t.target_bolt];
        Pose {
            position: b.head_top,
            rotation: [1.0, 0.0, 0.0, 0.0],
        }
    }

    pub fn goal(&mut self, kind: PrimitiveKind, target: Pose, params: [f64; 8]) -> PrimitiveGoal {
        let id = self.next_goal;
        self.next_goal += 1;
        PrimitiveGoal {
            header: Header {
                tick: self.tick,
                ..Header::default()
            },
            goal_id: id,
            target,
            params,
            timeout_ms: 20_000,
            kind: kind.to_raw(),
            bolt_index: 0,
        }
    }

    /// What perception would report from a frame taken now, computed from the truth.
    fn oracle_belief(&self, tool: &Isometry3<f64>) -> PredicateBelief {
        let truth = self.world.truth();
        let head = Point3::from(truth.bolts[truth.target_bolt].head_top);
        let local = tool.inverse_transform_point(&head);
        let mut b = PredicateBelief::uninformed(self.tick);
        b.flags = belief_flags::NO_MODEL;
        b.bolt_offset = [
            local.x + self.offset_bias[0],
            local.y + self.offset_bias[1],
            local.z,
        ];
        b.bolt_offset_std = [2e-4; 3];
        if !self.see_bolt {
            b.flags |= belief_flags::NO_BOLT;
        }
        if self.see_obstacles {
            let mut n = 0;
            for (o, spec) in truth.obstacles.iter().zip(&self.world.scenario().obstacles) {
                if n == MAX_OBSTACLES {
                    break;
                }
                let pose = isometry(&o.pose);
                let c = tool.inverse_transform_point(&Point3::from(pose.translation.vector));
                // A conservative box: the footprint radius across, the rest height along.
                let r = spec.footprint_radius();
                let h = spec.half_height();
                b.obstacles[n] = ObstacleEstimate {
                    position: [c.x, c.y, c.z],
                    half_extent: [r / 2f64.sqrt(), r / 2f64.sqrt(), h],
                    position_std: [1e-3; 3],
                };
                n += 1;
            }
            if let (Some(w), true) = (self.phantom_obstacle, n < MAX_OBSTACLES) {
                let c = tool.inverse_transform_point(&Point3::from(w));
                b.obstacles[n] = ObstacleEstimate {
                    position: [c.x, c.y, c.z],
                    half_extent: [0.01; 3],
                    position_std: [1e-3; 3],
                };
                n += 1;
            }
            b.num_obstacles = n as u32;
        }
        b
    }

    /// Steps one tick with `goal` (if any) arriving; returns the results of this tick.
    pub fn step(&mut self, goal: Option<&PrimitiveGoal>) -> [Option<PrimitiveResult>; 2] {
        let state = self.world.measure(self.tick);
        let out = self.controller.tick(&state, goal);
        if out.feedback.is_some() {
            self.feedback = out.feedback;
        }
        let cmd = out.command;
        let tool = out.tool;
        if out.duty == SpindleDuty::Insert {
            match cmd.mode() {
                Ok(SpindleMode::Torque) => {
                    self.max_insert_command =
                        self.max_insert_command.max(cmd.spindle_setpoint.abs())
                }
                Ok(SpindleMode::Velocity) => self.insert_velocity_ticks += 1,
                _ => {}
            }
        }
        // The camera's frame of this tick becomes a belief the controller sees next tick.
        let camera_tick = self.tick.is_multiple_of(CAMERA_TICKS);
        self.world.apply(&cmd);
        self.world.step();
        let truth = self.world.truth();
        if truth.bolts[truth.target_bolt].contact != sim::bolt::SocketContact::Free {
            self.bolt_touched_ticks += 1;
        }
        if camera_tick {
            let belief = self.oracle_belief(&tool);
            self.controller.observe(&belief);
        }
        self.tick += 1;
        out.results
    }

    /// Runs `goal` to its result (at most `max_ticks`).
    pub fn run(&mut self, goal: PrimitiveGoal, max_ticks: u64) -> PrimitiveResult {
        let end = self.tick + max_ticks;
        let mut pending = Some(goal);
        while self.tick < end {
            let results = self.step(pending.take().as_ref());
            for r in results.into_iter().flatten() {
                if r.goal_id == goal.goal_id {
                    return r;
                }
            }
        }
        panic!("goal {goal:?} gave no result within {max_ticks} ticks");
    }

    /// Runs `kind` toward `target` with `params`; returns its outcome.
    pub fn primitive(
        &mut self,
        kind: PrimitiveKind,
        target: Pose,
        params: [f64; 8],
    ) -> (PrimitiveOutcome, PrimitiveResult) {
        let goal = self.goal(kind, target, params);
        let r = self.run(goal, 30_000);
        let outcome = r.outcome().expect("a known outcome");
        eprintln!(
            "{kind:?}: {outcome:?} after {} ticks, max spindle torque {:.2} Nm",
            r.ticks_taken, r.max_spindle_torque
        );
        (outcome, r)
    }

    /// Holds for `ticks` without a goal.
    pub fn idle(&mut self, ticks: u64) {
        for _ in 0..ticks {
            self.step(None);
        }
    }

    /// Lateral distance of the socket axis from the true bolt axis, m.
    pub fn lateral_error(&self) -> f64 {
        let t = self.world.truth();
        let head = t.bolts[t.target_bolt].head_top;
        let tip = self.world.socket_tip_pose().translation;
        (tip.x - head[0]).hypot(tip.y - head[1])
    }
}
