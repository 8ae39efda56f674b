//! Cartesian point-to-point trajectories, time-parametrised under velocity and acceleration
//! limits with the `splines` crate.
//!
//! The path is the straight line between two tool poses (position lerp, orientation slerp);
//! its timing is a path parameter `s(t)` from 0 to 1 keyed on scalars with a cosine
//! interpolation, which starts and ends at rest. For a cosine profile over distance `L` in
//! time `T` the peak speed is `pi L / 2T` and the peak acceleration `pi^2 L / 2T^2`, so the
//! duration is the smallest `T` that keeps both within the limits, for translation and
//! rotation alike. Built once per goal (it allocates its two keys); sampling allocates nothing.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, Vector3, Vector6};
use splines::{Interpolation, Key, Spline};

use crate::impedance::{TaskTarget, rotation_error};

/// Limits of a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    /// Tool speed, m/s.
    pub linear_velocity: f64,
    /// Tool acceleration, m/s^2.
    pub linear_acceleration: f64,
    /// Tool angular speed, rad/s.
    pub angular_velocity: f64,
    /// Tool angular acceleration, rad/s^2.
    pub angular_acceleration: f64,
}

impl Default for MotionLimits {
    fn default() -> Self {
        Self {
            linear_velocity: 0.25,
            linear_acceleration: 1.0,
            angular_velocity: 0.8,
            angular_acceleration: 3.0,
        }
    }
}

/// A timed straight-line motion between two tool poses.
///
/// The timing spline is built once on the normalised time `t / duration`; [`Self::retarget`]
/// reuses it, so a primitive that owns a trajectory starts new motions in the 1 kHz loop
/// without allocating.
#[derive(Debug, Clone)]
pub struct CartesianTrajectory {
    start: Isometry3<f64>,
    end: Isometry3<f64>,
    duration: f64,
    profile: Spline<f64, f64>,
}

fn cosine_duration(distance: f64, v_max: f64, a_max: f64) -> f64 {
    (PI * distance / (2.0 * v_max)).max(PI * (distance / (2.0 * a_max)).sqrt())
}

impl CartesianTrajectory {
    /// The motion from `start` to `end` as fast as `limits` allow (at least 10 ms).
    /// Allocates the timing spline's two keys.
    pub fn new(start: Isometry3<f64>, end: Isometry3<f64>, limits: &MotionLimits) -> Self {
        let mut traj = Self {
            start,
            end,
            duration: 0.01,
            profile: Spline::from_vec(vec![
                Key::new(0.0, 0.0, Interpolation::Cosine),
                Key::new(1.0, 1.0, Interpolation::Cosine),
            ]),
        };
        traj.retarget(start, end, limits);
        traj
    }

    /// A motion that stays at `pose`.
    pub fn still(pose: Isometry3<f64>) -> Self {
        Self::new(pose, pose, &MotionLimits::default())
    }

    /// Makes this the motion from `start` to `end` under `limits`, without allocating.
    pub fn retarget(&mut self, start: Isometry3<f64>, end: Isometry3<f64>, limits: &MotionLimits) {
        let distance = (end.translation.vector - start.translation.vector).norm();
        let angle = rotation_error(&end.rotation, &start.rotation).norm();
        self.duration =
            cosine_duration(distance, limits.linear_velocity, limits.linear_acceleration)
                .max(cosine_duration(
                    angle,
                    limits.angular_velocity,
                    limits.angular_acceleration,
                ))
                .max(0.01);
        self.start = start;
        self.end = end;
    }

    /// Where the motion ends.
    pub fn end(&self) -> Isometry3<f64> {
        self.end
    }

    /// Total time, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    fn s(&self, t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else if t >= self.duration {
            1.0
        } else {
            self.profile
                .clamped_sample(t / self.duration)
                .unwrap_or(1.0)
        }
    }

    /// The target at time `t` since the start (held at the end afterwards).
    pub fn sample(&self, t: f64) -> TaskTarget {
        let s = self.s(t);
        let h = 1e-4;
        let ds = (self.s(t + h) - self.s(t - h)) / (2.0 * h);
        let dp = self.end.translation.vector - self.start.translation.vector;
        let dr = rotation_error(&self.end.rotation, &self.start.rotation);
        let position = self.start.translation.vector + dp * s;
        let rotation = self.start.rotation.slerp(&self.end.rotation, s);
        let mut velocity = Vector6::zeros();
        for i in 0..3 {
            velocity[i] = dp[i] * ds;
            velocity[i + 3] = dr[i] * ds;
        }
        TaskTarget {
            pose: Isometry3::from_parts(Translation3::from(position), rotation),
            velocity,
            force: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn the_profile_starts_and_ends_at_rest_within_the_limits() {
        let a = Isometry3::translation(0.4, 0.0, 0.3);
        let b = Isometry3::from_parts(
            Translation3::new(0.6, 0.1, 0.2),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.3, 0.0)),
        );
        let limits = MotionLimits::default();
        let traj = CartesianTrajectory::new(a, b, &limits);
        let first = traj.sample(0.0).pose;
        assert!((first.translation.vector - a.translation.vector).norm() < 1e-12);
        assert!(first.rotation.angle_to(&a.rotation) < 1e-9);
        let end = traj.sample(traj.duration() + 1.0).pose;
        assert!((end.translation.vector - b.translation.vector).norm() < 1e-12);
        assert!(traj.sample(0.0).velocity.norm() < 1e-3);
        let (mut v_peak, mut a_peak, dt) = (0.0f64, 0.0f64, 1e-3);
        let mut prev = traj.sample(0.0).velocity;
        let mut t = dt;
        while t < traj.duration() {
            let v = traj.sample(t).velocity;
            v_peak = v_peak.max(v.fixed_rows::<3>(0).norm());
            a_peak = a_peak.max((v - prev).fixed_rows::<3>(0).norm() / dt);
            prev = v;
            t += dt;
        }
        assert!(v_peak <= limits.linear_velocity * 1.001, "{v_peak}");
        assert!(a_peak <= limits.linear_acceleration * 1.01, "{a_peak}");
        assert!(
            v_peak > 0.5 * limits.linear_velocity,
            "not needlessly slow: {v_peak}"
        );
    }
}
