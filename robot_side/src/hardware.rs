//! What a robot side must be able to do with its arm, tool and cameras; the rest of the
//! contract is [`crate::realtime::run`]'s.

use services::ProcessReport;
use services::process::BodyError;
use shared_types::{JointCommand, NUM_JOINTS, RobotState, TaskSpec};

use crate::render::CameraRenderer;

/// The arm, the nutrunner and the cameras of one robot side: simulated, modelled or real.
///
/// [`crate::realtime::run`] calls [`cameras`](Self::cameras) once before tick 0 and moves
/// what it returns onto its render thread (see [`crate::render`]). Then, every tick k: for
/// k > 0 [`apply`](Self::apply) (a fresh, checked command) or [`brake`](Self::brake) (or
/// neither, to hold), then [`step`](Self::step); then [`measure`](Self::measure)`(k)`, and
/// at camera ticks [`snapshot`](Self::snapshot), which copies what the cameras need of tick
/// k's scene; the render thread renders and publishes the frames from that copy. None of
/// these may block for longer than a small part of the 1 ms tick, and none may allocate
/// after start-up.
///
/// For a real arm: `apply` hands the torques to the drive bus for the coming cycle, `step`
/// completes that bus cycle, `measure` reads the encoders, torque sensors and the spindle,
/// `snapshot` notes the pose the wrist camera had, and the [`CameraRenderer`] copies the
/// cameras' latest images from their own drivers' buffers.
pub trait RobotHardware {
    /// The cameras, as the render thread drives them.
    type Cameras: CameraRenderer;

    /// Each joint drive's torque limit, Nm (positive). Commands are clipped to these before
    /// [`apply`](Self::apply) sees them, and the state reports the clipping.
    fn torque_limits(&self) -> [f64; NUM_JOINTS];

    /// The task to publish on `task/spec` before tick 0 (every bolt's coarse pose and the
    /// thread), or `None` when this robot side has none to give.
    fn task_spec(&self) -> Option<TaskSpec>;

    /// Takes `cmd` for the coming tick and every tick after it until the next call. Every
    /// value is finite, the spindle mode valid, each torque within [`torque_limits`].
    ///
    /// [`torque_limits`]: Self::torque_limits
    fn apply(&mut self, cmd: &JointCommand);

    /// Safe stop from now on: joint damping, no commanded torque, spindle off. Called on
    /// every tick once braked, and at the end of every episode (its last tick, a stop, an
    /// error: then one more [`step`](Self::step) is tried, which may fail again, so the
    /// brake must hold by itself); commands are never applied again in this episode.
    fn brake(&mut self);

    /// Advances one tick (1 ms). An error ends the episode (the robot side announces a
    /// shutdown and exits 1 with it).
    fn step(&mut self) -> Result<(), BodyError>;

    /// What the sensors read now, stamped `tick`. The status bits are the hardware's own
    /// (e.g. a drive that saturated on its speed envelope); the loop adds its own.
    fn measure(&mut self, tick: u64) -> RobotState;

    /// The cameras for this episode, which the loop moves onto its render thread. Called
    /// once, before tick 0 (it may allocate); an error ends the episode before it starts.
    fn cameras(&mut self) -> Result<Self::Cameras, BodyError>;

    /// At camera ticks, right after [`measure`](Self::measure): writes into `scene` what the
    /// cameras need to show the scene as it is now (every field: the buffer holds an older
    /// scene). On the 1 kHz thread: copies only, no allocation, no lock.
    fn snapshot(&mut self, scene: &mut <Self::Cameras as CameraRenderer>::Scene);

    /// Adds this robot side's own counters to the process report at the end of the episode.
    fn report(&self, report: &mut ProcessReport) {
        let _ = report;
    }
}
