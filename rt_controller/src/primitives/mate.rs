//! `Mate`: align the tool axis with the bolt from perception's bolt-offset estimate, closed
//! loop, until the residual is below the tolerance.
//!
//! A look-then-move loop, as a camera at 30 Hz allows: phase 0 waits for a belief about a
//! frame taken after the tool came to rest; its bolt offset (tool frame, at the tick of the
//! frame) places the head in the base frame through the tool pose of that tick; if the
//! lateral residual is within the tolerance the primitive succeeds, otherwise phase 1 moves
//! the tool to hover above the head as seen and settles, and the loop looks again. Fails with
//! `TargetNotSeen` when several fresh beliefs in a row found no bolt, and with
//! `ResidualTooLarge` when `max_corrections` moves did not bring the residual down.

use nalgebra::{Isometry3, Point3, Vector3};
use shared_types::primitive_params::MateParams;
use shared_types::{PrimitiveOutcome, belief_flags};

use super::motion::Motion;
use super::{Action, Dwell, Progress, Rest, Tick, pose_above, z_axis};
use crate::impedance::TaskTarget;
use crate::trajectory::MotionLimits;

/// Fresh beliefs without a bolt that end the primitive.
const MAX_UNSEEN: u32 = 3;
/// When the tool is at rest for a look: a look taken while it still lags its target would
/// correct for the lag and never converge.
const REST: Rest = Rest {
    error_m: 0.0003,
    speed_m_s: 0.005,
    ticks: 30,
};
/// Ticks after a move after which the loop looks even if the tool has not come to rest
/// (the look is placed by its frame's tool pose, so it is still right, only less useful).
const MAX_SETTLE_TICKS: u64 = 1500;

/// Slow, short moves: the correction is millimetres.
fn limits() -> MotionLimits {
    MotionLimits {
        linear_velocity: 0.05,
        linear_acceleration: 0.5,
        ..MotionLimits::default()
    }
}

/// The Mate controller.
#[derive(Debug, Clone, Default)]
pub struct Mate {
    params: Option<MateParams>,
    up: Vector3<f64>,
    motion: Motion,
    hold: Option<TaskTarget>,
    phase: u32,
    look_after: u64,
    corrections: u32,
    unseen: u32,
    settled: Dwell,
    moved_at: u64,
}

impl Mate {
    /// Starts from the held pose `from`; `bolt` gives the bolt axis (its pose is only coarse).
    pub fn start(
        &mut self,
        t: &Tick,
        from: &Isometry3<f64>,
        bolt: &Isometry3<f64>,
        params: MateParams,
    ) {
        self.params = Some(params);
        self.up = z_axis(bolt);
        self.hold = Some(TaskTarget::hold(*from));
        self.phase = 1;
        self.motion.start(t.tick, *from, &[], limits());
        self.moved_at = t.tick;
        self.corrections = 0;
        self.unseen = 0;
        self.settled.reset();
    }

    /// One tick.
    pub fn step(&mut self, t: &Tick) -> (Action, Progress) {
        let Some(p) = self.params else {
            let action = Action::hold(TaskTarget::hold(t.tool));
            return (action, Progress::Done(PrimitiveOutcome::InvalidGoal));
        };
        let target = if self.phase == 1 {
            self.motion.sample(t.tick)
        } else {
            self.hold.unwrap_or(TaskTarget::hold(t.tool))
        };
        let action = Action::hold(target);
        let fraction = 1.0 - 1.0 / (2.0 + self.corrections as f64);
        let running = |phase| Progress::Running { fraction, phase };
        if self.phase == 1 {
            let waited = t.tick.saturating_sub(self.moved_at) > MAX_SETTLE_TICKS;
            if self.settled.at_rest(&REST, &self.motion, &target, t) || waited {
                self.phase = 0;
                self.hold = Some(target);
                self.look_after = t.tick;
            }
            return (action, running(1));
        }
        let Some((belief, tool_then)) = t.belief_since(self.look_after) else {
            return (action, running(0));
        };
        self.look_after = belief.header.tick + 1;
        if belief.flags & belief_flags::NO_BOLT != 0 {
            self.unseen += 1;
            if self.unseen >= MAX_UNSEEN {
                return (action, Progress::Done(PrimitiveOutcome::TargetNotSeen));
            }
            return (action, running(0));
        }
        self.unseen = 0;
        let offset = Vector3::from(belief.bolt_offset);
        let residual = offset.x.hypot(offset.y);
        tracing::debug!(
            tick = t.tick,
            belief_tick = belief.header.tick,
            residual_mm = residual * 1e3,
            offset_mm = ?[offset.x * 1e3, offset.y * 1e3],
            corrections = self.corrections,
            hold_error_mm = ?self.hold.map(|h| (h.pose.translation.vector - t.position()) * 1e3),
            tilt_deg = (tool_then.rotation * Vector3::z())
                .angle(&(-self.up))
                .to_degrees(),
            "mate look"
        );
        if residual <= p.tolerance_m {
            return (action, Progress::Done(PrimitiveOutcome::Succeeded));
        }
        if self.corrections as f64 >= p.max_corrections {
            return (action, Progress::Done(PrimitiveOutcome::ResidualTooLarge));
        }
        self.corrections += 1;
        let head = Point3::from(tool_then.transform_point(&Point3::from(offset)));
        let from = self.hold.map_or(t.tool, |h| h.pose);
        let hover = pose_above(&head, &self.up, p.hover_m, &from.rotation);
        self.motion.start(t.tick, from, &[hover], limits());
        self.moved_at = t.tick;
        self.settled.reset();
        self.phase = 1;
        (action, running(1))
    }
}
