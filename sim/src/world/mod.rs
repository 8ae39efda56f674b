//! The world: everything stepped together at 1 kHz, and its public interface.
//!
//! One tick is `apply(command)`, `step()`, `measure(tick)`. Within `step`, in this order: the
//! drives turn commanded torques into delivered ones; the socket-bolt interaction is computed
//! from the socket frame at the start of the tick and the spindle is integrated against it;
//! joint torques, socket forces and the motor reaction are applied; bolts move to their new
//! kinematic poses; rapier steps 1 ms; then the sensors (F/T, spindle, joint torques) are read
//! and the verdict updated. Everything is single-threaded and seeded, and nothing reads a
//! clock, so the same scenario and seed give the same bits.
//!
//! This file holds the [`World`] type and its small accessors; the rest of its methods live
//! in files of one concern each: `build` (assembly from a scenario), `step` (commands and
//! the tick), `sensors` (what the robot measures and the cameras see), `verdict` (the
//! episode's safety record), `truth` (ground truth for evaluation) and `placement` (scenes
//! set up by hand for tests and data sets, and the inverse kinematics that places the tool).

mod build;
mod placement;
mod sensors;
mod start;
mod step;
mod truth;
mod verdict;

pub use start::{StartError, check_reach, start_posture};

use glamx::{DPose3, DVec3};
use rapier3d::prelude::*;
use shared_types::{NUM_JOINTS, Pose as WirePose, RobotState, TaskSpec};

use crate::arm::Arm;
use crate::bolt::Bolt;
use crate::camera::CameraRig;
use crate::nutrunner::ToolGeometry as _;
use crate::nutrunner::{NutrunnerSpec, Spindle};
use crate::obstacles::ObstacleKind;
use crate::rng::Rng;
use crate::scenario::Scenario;
use crate::truth::Verdict;

pub use build::WorldBuildError;
pub use placement::JointPositionError;

/// Length of one tick, s.
pub const DT: f64 = 0.001;

/// Joint damping of the brake, Nm s/rad: stops the arm within a few ticks and lets it sag
/// under gravity at no more than about 0.2 rad/s.
pub const BRAKE_DAMPING: f64 = 300.0;

/// The simulated world.
pub struct World {
    phys: PhysicsWorld,
    scenario: Scenario,
    arm: Arm,
    /// Made and used only in `placement.rs`.
    kinematics: robot_model::RobotModel,
    tool: NutrunnerSpec,
    spindle: Spindle,
    bolts: Vec<Bolt>,
    bolt_bodies: Vec<RigidBodyHandle>,
    pack_collider: ColliderHandle,
    tool_colliders: [ColliderHandle; 2],
    obstacles: Vec<(ObstacleKind, RigidBodyHandle)>,
    /// Which obstacles were placed on a bolt head (they settle in the first steps).
    obstacles_on_head: Vec<bool>,
    /// Both cameras, their mounts and noise.
    cameras: CameraRig,
    rng_sensor: Rng,
    coarse_target: DVec3,
    coarse_bolts: Vec<DVec3>,
    tick: u64,
    /// The joint positions at tick 0 ([`start_posture`]).
    start_q: [f64; NUM_JOINTS],
    /// The arm every state and frame names.
    arm_id: shared_types::ArmId,
    tau_cmd: [f64; NUM_JOINTS],
    tau_applied: [f64; NUM_JOINTS],
    saturated: bool,
    refused: bool,
    /// Set by [`World::brake`]; never cleared.
    braked: bool,
    /// An arm link touched the pack during the last step.
    arm_touching_pack: bool,
    /// The target bolt's head angle at the start, rad (turns are counted from it).
    target_angle0: f64,
    /// Tool centre-of-mass velocity at the end of the last step, for the F/T inertial term.
    tool_com_velocity: DVec3,
    /// Socket-bolt force on the tool applied during the last step, world, N, and its point.
    socket_force: (DVec3, DVec3),
    measured: RobotState,
    verdict: Verdict,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("scenario", &self.scenario.episode.name)
            .field("tick", &self.tick)
            .finish_non_exhaustive()
    }
}

/// A pose as the wire carries it.
fn wire_pose(p: DPose3) -> WirePose {
    let q = p.rotation;
    WirePose {
        position: p.translation.to_array(),
        rotation: [q.w, q.x, q.y, q.z],
    }
}

impl World {
    /// The scenario the world was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Ticks stepped so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The coarse pose of the target bolt handed to the planner: head top centre, bolt axis
    /// up (as a tool pose it points the other way), with the scenario's N(0, sigma^2) error.
    pub fn coarse_target_pose(&self) -> WirePose {
        wire_pose(DPose3::from_translation(self.coarse_target))
    }

    /// The task for the planner: every bolt's coarse pose (the target's is
    /// [`World::coarse_target_pose`]), the thread, and which bolt is the target.
    pub fn task_spec(&self) -> TaskSpec {
        let sigma = self.scenario.coarse_pose.sigma_m;
        TaskSpec {
            survey_pose: wire_pose(DPose3::from_translation(DVec3::from_array(
                self.scenario.survey.tool_position_m,
            ))),
            // The coarse error is drawn in x and y; the pack's height is known.
            coarse_sigma_m: [sigma, sigma, 0.0],
            target_bolt: self.scenario.pack.target_bolt as u32,
            survey_frames: self.scenario.survey.frames,
            ..TaskSpec::new(
                self.coarse_bolts.iter().map(|c| c.to_array()),
                self.scenario.bolts.bolt.pitch_m,
                self.scenario.bolts.bolt.thread_length_m,
                self.scenario.camera_period_ticks() as u32,
            )
        }
    }

    /// The joint positions at tick 0, rad: the start pose's inverse kinematics.
    pub fn start_posture(&self) -> [f64; NUM_JOINTS] {
        self.start_q
    }

    /// The joint positions now, rad.
    pub fn joint_positions(&self) -> [f64; NUM_JOINTS] {
        self.arm.joint_state(&self.phys).0
    }

    /// Each joint drive's effort limit, Nm: the drives clip commands to these.
    pub fn torque_limits(&self) -> [f64; NUM_JOINTS] {
        std::array::from_fn(|i| self.arm.drive(i).effort)
    }

    /// Torques holding the arm against gravity now (see [`Arm::gravity_torques`]): for
    /// controller stubs in tests and benchmarks, not part of the robot interface.
    pub fn gravity_torques(&self) -> [f64; NUM_JOINTS] {
        self.arm.gravity_torques(&self.phys)
    }

    /// The bolts (evaluation and tests).
    pub fn bolts(&self) -> &[Bolt] {
        &self.bolts
    }

    /// Mutable bolts, for tests that script a bolt's state.
    pub fn bolts_mut(&mut self) -> &mut [Bolt] {
        &mut self.bolts
    }

    /// The physics world, read-only (evaluation and tests).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.phys
    }

    /// The cameras as they are now (their noise streams included): what a copy renders
    /// from off the world's thread.
    pub fn camera_rig(&self) -> &CameraRig {
        &self.cameras
    }

    /// The socket tip pose in the world (evaluation and tests).
    pub fn socket_tip_pose(&self) -> DPose3 {
        self.arm.flange_pose(&self.phys) * self.tool.tip_in_flange()
    }

    /// For each obstacle, whether it was placed on a bolt head: such a one is not at rest
    /// before the first steps (it tilts or slides off); all others are.
    pub fn obstacles_placed_on_heads(&self) -> &[bool] {
        &self.obstacles_on_head
    }

    /// Body handles of the obstacles.
    pub fn obstacle_bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.obstacles.iter().map(|(_, h)| *h)
    }
}
