//! Joint limits and joint friction as the URDF states them.
//!
//! The controller's safety layer clamps against these, and its friction compensation uses the
//! `<dynamics>` values; the rigid-body dynamics (`inverse_dynamics`, `gravity_torques`) never
//! include damping or friction, exactly like Pinocchio's RNEA.

use crate::JointVector;

/// Per-joint limits and `<dynamics>` values of the seven chain joints, root first.
///
/// A continuous joint has position limits of minus and plus infinity. URDF 1.2 files that omit
/// a limit get infinity too (urdf-rs's reading of the 1.2 specification).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad (or m for a prismatic joint).
    pub position_lower: JointVector,
    /// Upper position limit, rad (or m).
    pub position_upper: JointVector,
    /// Maximum speed, rad/s (or m/s).
    pub velocity: JointVector,
    /// Maximum torque, Nm (or force, N).
    pub effort: JointVector,
    /// Viscous damping coefficient, Nm s/rad (0 where the URDF has no `<dynamics>`).
    pub damping: JointVector,
    /// Coulomb friction, Nm (0 where the URDF has no `<dynamics>`).
    pub friction: JointVector,
}

impl JointLimits {
    /// Whether every joint of `q` lies inside its position range (bounds included).
    pub fn contains_position(&self, q: &JointVector) -> bool {
        q.iter()
            .zip(self.position_lower.iter().zip(self.position_upper.iter()))
            .all(|(q, (lo, hi))| *lo <= *q && *q <= *hi)
    }

    /// `q` with each joint clamped into its position range (`max` then `min`, so it cannot
    /// panic even on hand-built limits with NaN or lower > upper, unlike `f64::clamp`).
    pub fn clamp_position(&self, q: &JointVector) -> JointVector {
        q.zip_zip_map(&self.position_lower, &self.position_upper, |q, lo, hi| {
            q.max(lo).min(hi)
        })
    }
}
