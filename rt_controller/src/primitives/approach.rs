//! `Approach(coarse_pose)`: to the hover pose above the bolt, tool axis along the bolt axis.
//!
//! Phases: 0 moving (first straight up along the bolt axis if the socket is below the hover
//! height, so it never drags across the pack, then to the hover pose), 1 settling (position
//! error under the tolerance and the tool at rest for 50 ms), 2 dwelling (holding the pose
//! for the goal's `dwell_s`, while the global camera surveys the cover); then `Succeeded`.

use nalgebra::{Isometry3, Point3};
use shared_types::PrimitiveOutcome;
use shared_types::primitive_params::ApproachParams;

use super::motion::Motion;
use super::{Action, Dwell, Progress, Rest, Tick, pose_above, z_axis};
use crate::trajectory::MotionLimits;

/// Tool speed below which it counts as at rest, m/s.
const REST_SPEED: f64 = 0.005;
/// Ticks at rest within tolerance that end the primitive.
const SETTLE_TICKS: u32 = 50;

/// The Approach controller.
#[derive(Debug, Clone, Default)]
pub struct Approach {
    motion: Motion,
    params: Option<ApproachParams>,
    settled: Dwell,
    /// The tick the pose was reached, once it was.
    reached: Option<u64>,
}

impl Approach {
    /// Starts from the held pose `from` towards the hover pose above `bolt` (a bolt pose:
    /// head top, z out of the hole).
    pub fn start(
        &mut self,
        t: &Tick,
        from: &Isometry3<f64>,
        bolt: &Isometry3<f64>,
        params: ApproachParams,
    ) {
        let up = z_axis(bolt);
        let head = Point3::from(bolt.translation.vector);
        let hover = pose_above(&head, &up, params.hover_m, &from.rotation);
        let height = (from.translation.vector - head.coords).dot(&up);
        let mut lift = *from;
        lift.translation.vector += up * (params.hover_m - height).max(0.0);
        lift.rotation = hover.rotation;
        let limits = MotionLimits::default();
        if height < params.hover_m {
            self.motion.start(t.tick, *from, &[lift, hover], limits);
        } else {
            self.motion.start(t.tick, *from, &[hover], limits);
        }
        self.params = Some(params);
        self.settled.reset();
        self.reached = None;
    }

    /// One tick.
    pub fn step(&mut self, t: &Tick) -> (Action, Progress) {
        let target = self.motion.sample(t.tick);
        let action = Action::hold(target);
        let Some(params) = self.params else {
            return (action, Progress::Done(PrimitiveOutcome::InvalidGoal));
        };
        if !self.motion.finished(t.tick) {
            let fraction = 0.9 * self.motion.fraction(t.tick);
            return (action, Progress::Running { fraction, phase: 0 });
        }
        let rest = Rest {
            error_m: params.tolerance_m,
            speed_m_s: REST_SPEED,
            ticks: SETTLE_TICKS,
        };
        if self.reached.is_none() && self.settled.at_rest(&rest, &self.motion, &target, t) {
            self.reached = Some(t.tick);
        }
        if let Some(reached) = self.reached {
            // Ticks are milliseconds; the range check of `dwell_s` bounds the product.
            let dwell_ticks = (params.dwell_s * 1e3).round() as u64;
            if t.tick >= reached + dwell_ticks {
                return (action, Progress::Done(PrimitiveOutcome::Succeeded));
            }
            return (
                action,
                Progress::Running {
                    fraction: 0.95,
                    phase: 2,
                },
            );
        }
        (
            action,
            Progress::Running {
                fraction: 0.95,
                phase: 1,
            },
        )
    }
}
