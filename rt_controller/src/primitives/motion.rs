//! A short sequence of straight-line tool motions (up to [`MAX_WAYPOINTS`]), each timed by a
//! [`CartesianTrajectory`], followed one after the other; built without allocating.

use nalgebra::Isometry3;

use crate::impedance::TaskTarget;
use crate::trajectory::{CartesianTrajectory, MotionLimits};

/// Most waypoints in one motion.
pub const MAX_WAYPOINTS: usize = 6;

/// A motion through waypoints.
#[derive(Debug, Clone)]
pub struct Motion {
    waypoints: [Isometry3<f64>; MAX_WAYPOINTS],
    len: usize,
    segment: usize,
    segment_start: u64,
    limits: MotionLimits,
    traj: CartesianTrajectory,
}

impl Default for Motion {
    fn default() -> Self {
        Self {
            waypoints: [Isometry3::identity(); MAX_WAYPOINTS],
            len: 0,
            segment: 0,
            segment_start: 0,
            limits: MotionLimits::default(),
            traj: CartesianTrajectory::still(Isometry3::identity()),
        }
    }
}

impl Motion {
    /// Starts moving from `from` through `waypoints` (extra ones beyond the capacity are
    /// dropped) at tick `tick`.
    pub fn start(
        &mut self,
        tick: u64,
        from: Isometry3<f64>,
        waypoints: &[Isometry3<f64>],
        limits: MotionLimits,
    ) {
        self.len = waypoints.len().min(MAX_WAYPOINTS);
        self.waypoints[..self.len].copy_from_slice(&waypoints[..self.len]);
        self.segment = 0;
        self.segment_start = tick;
        self.limits = limits;
        let first = self.waypoints[..self.len].first().copied().unwrap_or(from);
        self.traj.retarget(from, first, &limits);
    }

    /// The target at `tick`; moves on to the next segment when one is done.
    pub fn sample(&mut self, tick: u64) -> TaskTarget {
        let mut t = tick.saturating_sub(self.segment_start) as f64 * 1e-3;
        while t >= self.traj.duration() && self.segment + 1 < self.len {
            let from = self.waypoints[self.segment];
            self.segment += 1;
            self.segment_start += (self.traj.duration() * 1e3).ceil() as u64;
            self.traj
                .retarget(from, self.waypoints[self.segment], &self.limits);
            t = tick.saturating_sub(self.segment_start) as f64 * 1e-3;
        }
        self.traj.sample(t)
    }

    /// True when the last segment's time is over (the tool may still be settling).
    pub fn finished(&self, tick: u64) -> bool {
        self.segment + 1 >= self.len
            && tick.saturating_sub(self.segment_start) as f64 * 1e-3 >= self.traj.duration()
    }

    /// Where the motion ends.
    pub fn end(&self) -> Isometry3<f64> {
        self.traj.end()
    }

    /// Fraction of the segments done, 0..1.
    pub fn fraction(&self, tick: u64) -> f64 {
        if self.len == 0 {
            return 1.0;
        }
        let within =
            (tick.saturating_sub(self.segment_start) as f64 * 1e-3 / self.traj.duration()).min(1.0);
        (self.segment as f64 + within) / self.len as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_visits_every_waypoint_in_turn_and_ends_at_the_last() {
        let a = Isometry3::translation(0.5, 0.0, 0.3);
        let b = Isometry3::translation(0.5, 0.0, 0.4);
        let c = Isometry3::translation(0.6, 0.1, 0.4);
        let mut m = Motion::default();
        m.start(100, a, &[b, c], MotionLimits::default());
        let mut passed_b = false;
        let mut tick = 100;
        while !m.finished(tick) {
            let p = m.sample(tick).pose.translation.vector;
            passed_b |= (p - b.translation.vector).norm() < 1e-4;
            tick += 1;
            assert!(tick < 10_000, "never finished");
        }
        assert!(passed_b, "went straight to the last waypoint");
        let end = m.sample(tick).pose.translation.vector;
        assert!((end - c.translation.vector).norm() < 1e-9);
        assert!((m.fraction(tick) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_waypoints_holds_the_start_even_after_a_longer_motion() {
        let a = Isometry3::translation(0.5, 0.0, 0.3);
        let b = Isometry3::translation(0.6, 0.1, 0.4);
        let mut m = Motion::default();
        m.start(0, a, &[b], MotionLimits::default());
        m.start(10, a, &[], MotionLimits::default());
        for tick in [10, 20, 500, 5000] {
            let p = m.sample(tick).pose.translation.vector;
            assert!((p - a.translation.vector).norm() < 1e-12, "moved at {tick}");
        }
        assert!(m.finished(30));
    }
}
