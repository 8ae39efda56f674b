//! The simulator as a robot side on its own clock (`sim --realtime`): the world behind the
//! [`RobotHardware`] trait, run by the same real-time loop every robot side runs
//! ([`robot_side::realtime`]), so it keeps the contract exactly as a driver does.
//!
//! The cameras render off the 1 kHz thread ([`robot_side::render`]): at the start the world's
//! camera rig, colliders and bodies are copied once into [`SimCameras`], which the loop moves
//! onto its render thread. At a camera tick the 1 kHz thread copies only the pose of every
//! body that can move, and the ground truth, into a [`SceneSnapshot`]; the render thread
//! puts its bodies where the snapshot says and renders through the same rig code as the
//! world does in lock-step, so a frame shows exactly the scene of the tick it is stamped
//! with. The colliders themselves never change during an episode (none is added, removed or
//! reshaped; only bodies move), which is what makes a copy of them at the start enough.
//!
//! What only a simulator adds: the ground truth on `truth/state` with every frame pair (for
//! the evaluation recorder, never for the set), published by the render thread after the
//! frames, and the world's verdict in the report.

use rapier3d::prelude::*;
use robot_side::{CameraRenderer, EpisodeConfig, Faults, RobotHardware};
use services::process::BodyError;
use services::process::ProcessContext;
use services::{OpenError, Participant, ProcessReport, Sender, topics};
use shared_types::{
    CameraId, DepthFrame, GroundTruthSample, JointCommand, NUM_JOINTS, RobotState, TaskSpec,
};

use crate::camera::CameraRig;
use crate::server::report_verdict;
use crate::world::World;

/// What the cameras need of one camera tick, filled on the 1 kHz thread without allocating.
#[derive(Debug, Clone)]
pub struct SceneSnapshot {
    /// The pose of every body that can move, in the order of [`SimCameras`]' list.
    pub poses: Vec<Pose>,
    /// The ground truth of the tick, published with its frames.
    pub truth: GroundTruthSample,
}

/// The world's cameras apart from the world: its rig (noise streams as they were at the
/// start), and copies of its colliders and bodies that follow the snapshots.
pub struct SimCameras {
    rig: CameraRig,
    colliders: ColliderSet,
    bodies: RigidBodySet,
    /// The bodies that can move (not fixed), in the snapshots' order.
    moving: Vec<RigidBodyHandle>,
}

impl SimCameras {
    /// The cameras of `world` as it is now (allocates: start-up only).
    pub fn of(world: &World) -> Self {
        let phys = world.physics();
        Self {
            rig: world.camera_rig().clone(),
            colliders: phys.colliders.clone(),
            bodies: phys.bodies.clone(),
            moving: moving_bodies(world),
        }
    }
}

/// The bodies of `world` that can move, in a fixed order.
fn moving_bodies(world: &World) -> Vec<RigidBodyHandle> {
    world
        .physics()
        .bodies
        .iter()
        .filter(|(_, rb)| !rb.is_fixed())
        .map(|(h, _)| h)
        .collect()
}

/// Writes the pose of each of `moving` in `world` and its ground truth into `scene`.
fn fill_snapshot(world: &World, moving: &[RigidBodyHandle], scene: &mut SceneSnapshot) {
    let bodies = &world.physics().bodies;
    for (pose, h) in scene.poses.iter_mut().zip(moving) {
        if let Some(rb) = bodies.get(*h) {
            *pose = *rb.position();
        }
    }
    world.truth_sample(&mut scene.truth);
}

impl CameraRenderer for SimCameras {
    type Scene = SceneSnapshot;
    type Ports = Sender<GroundTruthSample>;

    fn scene_buffer(&self) -> SceneSnapshot {
        SceneSnapshot {
            poses: vec![Pose::IDENTITY; self.moving.len()],
            truth: GroundTruthSample::default(),
        }
    }

    fn open_ports(&mut self, participant: &Participant) -> Result<Self::Ports, OpenError> {
        participant.sender(&topics::TRUTH_STATE)
    }

    fn render(
        &mut self,
        scene: &SceneSnapshot,
        wrist: &mut DepthFrame,
        global: &mut DepthFrame,
    ) -> Result<(), BodyError> {
        for (h, pose) in self.moving.iter().zip(&scene.poses) {
            if let Some(rb) = self.bodies.get_mut(*h) {
                rb.set_position(*pose, false);
            }
        }
        let tick = scene.truth.header.tick;
        let (colliders, bodies) = (&self.colliders, &self.bodies);
        self.rig
            .render(CameraId::Wrist, colliders, bodies, tick, wrist);
        self.rig
            .render(CameraId::Global, colliders, bodies, tick, global);
        Ok(())
    }

    fn frames_sent(
        &mut self,
        scene: &SceneSnapshot,
        truth_tx: &mut Self::Ports,
    ) -> Result<(), BodyError> {
        truth_tx.send(&scene.truth)?;
        Ok(())
    }
}

/// The world as the real-time loop drives it.
pub struct RealtimeWorld<'a> {
    world: &'a mut World,
    /// The bodies the snapshots carry, in the cameras' order.
    moving: Vec<RigidBodyHandle>,
}

impl<'a> RealtimeWorld<'a> {
    /// `world` behind the robot side's hardware trait.
    pub fn new(world: &'a mut World) -> Self {
        Self {
            world,
            moving: Vec::new(),
        }
    }
}

impl RobotHardware for RealtimeWorld<'_> {
    type Cameras = SimCameras;

    fn torque_limits(&self) -> [f64; NUM_JOINTS] {
        self.world.torque_limits()
    }

    fn task_spec(&self) -> Option<TaskSpec> {
        Some(self.world.task_spec())
    }

    fn apply(&mut self, cmd: &JointCommand) {
        self.world.apply(cmd);
    }

    fn brake(&mut self) {
        self.world.brake();
    }

    fn step(&mut self) -> Result<(), BodyError> {
        self.world.step();
        Ok(())
    }

    fn measure(&mut self, tick: u64) -> RobotState {
        self.world.measure(tick)
    }

    fn cameras(&mut self) -> Result<SimCameras, BodyError> {
        let cameras = SimCameras::of(self.world);
        self.moving.clone_from(&cameras.moving);
        Ok(cameras)
    }

    fn snapshot(&mut self, scene: &mut SceneSnapshot) {
        fill_snapshot(self.world, &self.moving, scene);
    }

    fn report(&self, report: &mut ProcessReport) {
        report_verdict(report, self.world);
    }
}

/// Runs one real-time episode of `world` and fills the process report.
pub fn run_episode(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    world: &mut World,
) -> Result<(), BodyError> {
    let mut hw = RealtimeWorld::new(world);
    robot_side::realtime::run(ctx, cfg, Faults::NONE, &mut hw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    /// The frames the render thread's copy gives from a snapshot are the world's own, bit for
    /// bit, tick after tick while the arm moves and the noise streams advance.
    #[test]
    fn frames_rendered_from_a_snapshot_are_the_worlds_own_bits() {
        let scenario = Scenario::load("obstacle").unwrap();
        let mut world = World::from_scenario(&scenario, 3).unwrap();
        let mut cameras = SimCameras::of(&world);
        let moving = cameras.moving.clone();
        let mut scene = cameras.scene_buffer();
        let blank = || Box::new(DepthFrame::empty(CameraId::Wrist, 0, 0).unwrap());
        let (mut w_world, mut g_world, mut w_copy, mut g_copy) =
            (blank(), blank(), blank(), blank());
        let mut cmd = JointCommand::zero(0);
        for tick in 0..200u64 {
            if tick % 33 == 0 {
                fill_snapshot(&world, &moving, &mut scene);
                assert_eq!(scene.truth.header.tick, tick);
                cameras.render(&scene, &mut w_copy, &mut g_copy).unwrap();
                world.render(CameraId::Wrist, &mut w_world);
                world.render(CameraId::Global, &mut g_world);
                for (a, b) in [(&w_world, &w_copy), (&g_world, &g_copy)] {
                    assert_eq!(a.header.tick, b.header.tick);
                    assert_eq!(a.camera_pose, b.camera_pose, "tick {tick}");
                    let bits = |f: &DepthFrame| -> Vec<u32> {
                        f.pixels().unwrap().iter().map(|d| d.to_bits()).collect()
                    };
                    assert_eq!(bits(a), bits(b), "tick {tick}");
                }
            }
            // Gravity plus a push on the second joint, so the wrist camera moves.
            cmd.header.tick = tick;
            cmd.tau = world.gravity_torques();
            cmd.tau[1] += 5.0;
            world.apply(&cmd);
            world.step();
        }
        assert!(!moving.is_empty());
    }
}
