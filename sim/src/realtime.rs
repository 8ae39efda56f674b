//! The simulator as a robot side on its own clock (`sim --realtime`): the world behind the
//! [`RobotHardware`] trait, run by the same real-time loop every robot side runs
//! ([`robot_side::realtime`]), so it keeps the contract exactly as a driver does.
//!
//! What only a simulator adds: the ground truth on `truth/state` with every camera tick (for
//! the evaluation recorder, never for the set) and the world's verdict in the report.

use robot_side::{EpisodeConfig, Faults, RobotHardware};
use services::process::{BodyError, ProcessContext};
use services::{ProcessReport, Sender, topics};
use shared_types::{
    CameraId, DepthFrame, GroundTruthSample, JointCommand, NUM_JOINTS, RobotState, TaskSpec,
};

use crate::server::report_verdict;
use crate::world::World;

/// The world as the real-time loop drives it.
struct RealtimeWorld<'a> {
    world: &'a mut World,
    truth_tx: Sender<GroundTruthSample>,
    truth: GroundTruthSample,
}

impl RobotHardware for RealtimeWorld<'_> {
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

    fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) {
        self.world.render(camera, frame);
    }

    fn frames_sent(&mut self) -> Result<(), BodyError> {
        self.world.truth_sample(&mut self.truth);
        self.truth_tx.send(&self.truth)?;
        Ok(())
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
    let truth_tx = ctx.participant.sender(&topics::TRUTH_STATE)?;
    let mut hw = RealtimeWorld {
        world,
        truth_tx,
        truth: GroundTruthSample::default(),
    };
    robot_side::realtime::run(ctx, cfg, Faults::NONE, &mut hw)
}
