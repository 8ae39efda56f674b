//! `sim drive REC`: a recorded episode's commands through the physics alone, timed. The
//! world is built as the recording's simulator built it (its scenario, arm and seed, from
//! the arguments the recording keeps), every recorded command is applied on its tick, and
//! both cameras render on the camera ticks, with no bus, controller, perception or planner.
//! So the wall time is what the same episode costs the simulator by itself: the floor that
//! the whole set's wall time is measured against (`disasm bench episode`).
//!
//! The states the world measures are compared with the recorded ones (byte for byte, the
//! header's wall-clock stamp aside): equal states say the drive stepped the same episode,
//! and the first tick where they differ says where it did not.

use std::time::Instant;

use recording::{RecordedTopic, Recording, first_difference, frame_bytes, message_bytes};
use robot_side::ports::frame_buffers;
use serde::Serialize;
use services::process::BodyError;
use shared_types::{CameraId, GroundTruthSample, JointCommand};

use crate::world::World;

/// What driving a recording gave.
#[derive(Debug, Clone, Serialize)]
pub struct DriveReport {
    /// Ticks stepped (the recording's states).
    pub ticks: u64,
    /// The episode's robot time, s.
    pub robot_s: f64,
    /// Camera ticks rendered (both cameras each).
    pub frames: u64,
    /// Wall time of the loop (world built beforehand), s.
    pub wall_s: f64,
    /// Of that, rendering both cameras, s.
    pub render_s: f64,
    /// The first tick whose measured state differs from the recorded one; `None` when every
    /// state is the recorded one.
    pub first_state_difference: Option<u64>,
    /// The first camera tick whose wrist frame differs from the recorded one.
    pub first_frame_difference: Option<u64>,
}

/// Steps `world` through `rec`'s episode with its recorded commands.
pub fn drive(rec: &Recording, world: &mut World) -> Result<DriveReport, BodyError> {
    let ticks = rec.count(RecordedTopic::State);
    let commands = rec.count(RecordedTopic::Command);
    if commands < ticks {
        return Err(format!(
            "the recording has {ticks} states but {commands} commands: only an episode with \
             the controller on every tick can be driven"
        )
        .into());
    }
    let period = rec.header.episode.camera_period_ticks.max(1);
    let (mut wrist, mut global) = frame_buffers()?;
    let mut truth = GroundTruthSample::default();
    let mut first_state_difference = None;
    let mut first_frame_difference = None;
    let mut frames = 0u64;
    let mut render_s = 0.0;
    let t0 = Instant::now();
    for tick in 0..ticks {
        let state = world.measure(tick as u64);
        if first_state_difference.is_none()
            && rec
                .payload(RecordedTopic::State, tick)
                .is_none_or(|r| first_difference(r, message_bytes(&state)).is_some())
        {
            first_state_difference = Some(tick as u64);
        }
        if (tick as u64).is_multiple_of(period) {
            let r0 = Instant::now();
            world.render(CameraId::Wrist, &mut wrist);
            world.render(CameraId::Global, &mut global);
            render_s += r0.elapsed().as_secs_f64();
            world.truth_sample(&mut truth);
            if first_frame_difference.is_none()
                && rec
                    .payload(RecordedTopic::Wrist, frames as usize)
                    .is_none_or(|r| first_difference(r, frame_bytes(&wrist)).is_some())
            {
                first_frame_difference = Some(tick as u64);
            }
            frames += 1;
        }
        let cmd: JointCommand = rec
            .message(RecordedTopic::Command, tick)
            .ok_or_else(|| format!("the recording's command {tick} cannot be read"))?;
        world.apply(&cmd);
        world.step();
    }
    Ok(DriveReport {
        ticks: ticks as u64,
        robot_s: ticks as f64 * 1e-3,
        frames,
        wall_s: t0.elapsed().as_secs_f64(),
        render_s,
        first_state_difference,
        first_frame_difference,
    })
}
