//! `Push`: sweep obstacles out of the socket's clearance zone around the bolt, using
//! perception's obstacle estimates, without touching the target bolt.
//!
//! Phase 0 waits for a belief about a frame taken at rest above the bolt. Obstacles whose
//! footprint reaches into the clearance radius are intruders; none left is `Succeeded`. For
//! the nearest intruder phase 1 runs one sweep and returns above the bolt, then the loop looks
//! again; `ObstacleNotCleared` after `max_sweeps`.
//!
//! The sweep, seen from above with the bolt at the centre: the tool comes down beside the
//! obstacle (tangentially, one socket radius plus a margin clear of its footprint), at a
//! height within the obstacle's lower half, and moves tangentially past the bolt far enough to
//! carry the obstacle out of the zone. The line of the sweep is kept at least
//! [`BOLT_KEEP_OUT`] plus the socket radius from the bolt axis, so the socket never touches
//! the head; an obstacle lying on the head itself is swept at a height just above the head
//! top instead, straight across.

use nalgebra::{Isometry3, Point3, Vector3};
use shared_types::primitive_params::PushParams;
use shared_types::{ObstacleEstimate, PrimitiveOutcome};

use super::motion::{MAX_WAYPOINTS, Motion};
use super::{Action, Dwell, Progress, Rest, Tick, pose_above, z_axis};
use crate::impedance::TaskTarget;
use crate::trajectory::MotionLimits;

/// Radius around the bolt axis the socket's side must stay out of while low, m (the head's
/// corner radius of an M8 bolt, 7.5 mm, plus a margin).
pub const BOLT_KEEP_OUT: f64 = 0.0105;
/// Clearance kept between the socket and an obstacle's footprint when coming down, m.
const DESCENT_MARGIN: f64 = 0.005;
/// How far past the clearance zone an obstacle is carried, m.
const CARRY_MARGIN: f64 = 0.015;
/// Height of the socket mouth above the head top when sweeping something off the head, m.
const OVER_HEAD: f64 = 0.003;
/// When the tool is at rest for a look after a sweep.
const REST: Rest = Rest {
    error_m: 0.0005,
    speed_m_s: 0.003,
    ticks: 60,
};

fn limits() -> MotionLimits {
    MotionLimits {
        linear_velocity: 0.08,
        linear_acceleration: 0.5,
        ..MotionLimits::default()
    }
}

/// An obstacle in the base frame.
#[derive(Debug, Clone, Copy)]
struct Seen {
    centre: Vector3<f64>,
    /// Radius of its footprint in the pack plane, m.
    radius: f64,
    /// Height of its lowest point above the head top, along the bolt axis, m.
    bottom: f64,
    /// Its height along the bolt axis, m.
    height: f64,
}

/// The Push controller.
#[derive(Debug, Clone, Default)]
pub struct Push {
    params: Option<PushParams>,
    head: Point3<f64>,
    up: Vector3<f64>,
    above: Isometry3<f64>,
    motion: Motion,
    phase: u32,
    look_after: u64,
    sweeps: u32,
    settled: Dwell,
}

impl Push {
    /// Starts from the held pose `from`, above the bolt of pose `bolt` (where Approach or Mate
    /// left the tool).
    pub fn start(
        &mut self,
        t: &Tick,
        from: &Isometry3<f64>,
        bolt: &Isometry3<f64>,
        params: PushParams,
    ) {
        self.params = Some(params);
        self.up = z_axis(bolt);
        // The head is where the tool axis meets the bolt's head-top plane: after Mate that is
        // better than the coarse pose.
        let top = bolt.translation.vector;
        let at = from.translation.vector;
        let height = (at - top).dot(&self.up);
        self.head = Point3::from(at - self.up * height);
        self.above = pose_above(&self.head, &self.up, params.hover_m, &from.rotation);
        self.motion.start(t.tick, *from, &[self.above], limits());
        self.phase = 1;
        self.sweeps = 0;
        self.settled.reset();
    }

    fn seen(&self, o: &ObstacleEstimate, tool_then: &Isometry3<f64>) -> Seen {
        let centre = tool_then.transform_point(&Point3::from(o.position)).coords;
        // Half extents are along the tool axes of that frame: the footprint is what lies
        // across the bolt axis, the height what lies along it.
        let h = Vector3::from(o.half_extent);
        let axes = [
            tool_then.rotation * Vector3::x(),
            tool_then.rotation * Vector3::y(),
            tool_then.rotation * Vector3::z(),
        ];
        let mut along = 0.0;
        let mut across = 0.0f64;
        for (a, e) in axes.iter().zip(h.iter()) {
            let c = a.dot(&self.up).abs();
            along += c * e;
            across = across.hypot((1.0 - c * c).max(0.0).sqrt() * e);
        }
        let rel = (centre - self.head.coords).dot(&self.up);
        Seen {
            centre,
            radius: across,
            bottom: rel - along,
            height: 2.0 * along,
        }
    }

    fn lateral(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let rel = v - self.head.coords;
        rel - self.up * rel.dot(&self.up)
    }

    /// The waypoints of one sweep of `o`.
    fn sweep(&self, o: &Seen, p: &PushParams, tool: &Isometry3<f64>) -> [Isometry3<f64>; 4] {
        let r_tool = p.tool_radius_m;
        let rel = self.lateral(&o.centre);
        let dist = rel.norm();
        let radial = if dist > 1e-4 {
            rel / dist
        } else {
            let x = tool.rotation * Vector3::x();
            (x - self.up * x.dot(&self.up)).normalize()
        };
        let tangent = self.up.cross(&radial);
        let on_head = o.bottom > -0.001;
        let (line, height) = if on_head {
            (rel, OVER_HEAD)
        } else {
            let keep = BOLT_KEEP_OUT + r_tool;
            let line = rel + radial * (keep - dist).max(0.0);
            let height = (o.bottom + 0.4 * o.height).max(o.bottom + 0.002);
            (line, height)
        };
        let start_off = o.radius + r_tool + DESCENT_MARGIN;
        let travel = start_off + p.clearance_radius_m + o.radius + CARRY_MARGIN;
        let at = |lat: Vector3<f64>, h: f64| {
            pose_above(
                &Point3::from(self.head.coords + lat),
                &self.up,
                h,
                &self.above.rotation,
            )
        };
        let start = line + tangent * start_off;
        let end = line + tangent * (start_off - travel);
        [
            at(start, p.hover_m),
            at(start, height),
            at(end, height),
            at(end, p.hover_m),
        ]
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
            TaskTarget::hold(self.above)
        };
        let action = Action::hold(target);
        let fraction = (self.sweeps as f64 / p.max_sweeps).min(0.9);
        if self.phase == 1 {
            if self.settled.at_rest(&REST, &self.motion, &target, t) {
                self.phase = 0;
                self.look_after = t.tick;
            }
            return (action, Progress::Running { fraction, phase: 1 });
        }
        let Some((belief, tool_then)) = t.belief_since(self.look_after) else {
            return (action, Progress::Running { fraction, phase: 0 });
        };
        self.look_after = belief.header.tick + 1;
        let mut nearest: Option<(f64, Seen)> = None;
        for o in belief.obstacles() {
            let seen = self.seen(o, &tool_then);
            let gap = self.lateral(&seen.centre).norm() - seen.radius;
            if gap < p.clearance_radius_m && nearest.is_none_or(|(g, _)| gap < g) {
                nearest = Some((gap, seen));
            }
        }
        let Some((_, seen)) = nearest else {
            return (action, Progress::Done(PrimitiveOutcome::Succeeded));
        };
        if self.sweeps as f64 >= p.max_sweeps {
            return (action, Progress::Done(PrimitiveOutcome::ObstacleNotCleared));
        }
        self.sweeps += 1;
        let legs = self.sweep(&seen, &p, &t.tool);
        let mut waypoints = [self.above; MAX_WAYPOINTS];
        waypoints[..4].copy_from_slice(&legs);
        self.motion
            .start(t.tick, self.above, &waypoints[..5], limits());
        self.settled.reset();
        self.phase = 1;
        (action, Progress::Running { fraction, phase: 1 })
    }
}
