//! The arm's forward kinematics and a damped-least-squares inverse kinematics, in f64, from
//! the same [`ArmModel`] the multibody is built from.
//!
//! For placing the tool where a test or a data set wants it (see
//! [`crate::World::place_tool_tip`]), not for control: the controller has its own model. A
//! link's frame at joint position `q` is its parent's frame times the joint origin times the
//! joint motion (`R(axis, q)`, or a translation `q * axis`), the convention the multibody uses,
//! so the poses agree with rapier's to its f32 precision (about 1e-7 m).

use glamx::{DPose3, DQuat, DVec3};
use nalgebra::{SMatrix, SVector};
use shared_types::NUM_JOINTS;

use crate::urdf_load::{ArmModel, JointKind};

/// Why the inverse kinematics found no joint positions for a pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The iteration ended without reaching the pose: it is out of reach, or only reachable
    /// beyond a joint limit, or too far from the seed for the local method.
    #[error(
        "pose not reached after {iterations} iterations: {position_error_m:.3e} m, {angle_error_rad:.3e} rad off"
    )]
    NotReached {
        /// Iterations run.
        iterations: usize,
        /// Remaining position error, m.
        position_error_m: f64,
        /// Remaining orientation error, rad.
        angle_error_rad: f64,
    },
    /// The target pose or the seed has a non-finite number.
    #[error("the target pose or the seed is not finite")]
    NotFinite,
}

/// Settings of [`ArmKinematics::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Most iterations.
    pub max_iterations: usize,
    /// Done when the position error is below this, m.
    pub position_tolerance_m: f64,
    /// And the orientation error below this, rad.
    pub angle_tolerance_rad: f64,
    /// Damping of the least-squares step (in the units of the scaled error, m).
    pub damping: f64,
    /// Orientation errors are weighted as position errors of this lever arm, m.
    pub angle_scale_m: f64,
    /// Largest joint change per iteration, rad (or m).
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            position_tolerance_m: 1e-9,
            angle_tolerance_rad: 1e-9,
            damping: 1e-3,
            angle_scale_m: 0.2,
            max_step: 0.2,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Joint {
    kind: JointKind,
    origin: DPose3,
    axis: DVec3,
    lower: f64,
    upper: f64,
}

/// The kinematic chain of a 7-DOF arm standing at a base pose.
#[derive(Debug, Clone)]
pub struct ArmKinematics {
    base: DPose3,
    joints: [Joint; NUM_JOINTS],
    flange: DPose3,
}

impl ArmKinematics {
    /// The chain of `model` with its base at `base` (base link to world).
    pub fn new(model: &ArmModel, base: DPose3) -> Self {
        Self {
            base,
            joints: std::array::from_fn(|i| {
                let j = &model.joints[i];
                Joint {
                    kind: j.kind,
                    origin: j.origin,
                    axis: j.axis,
                    lower: j.lower,
                    upper: j.upper,
                }
            }),
            flange: model.flange,
        }
    }

    /// The flange frame in the last link's frame.
    pub fn flange_in_last_link(&self) -> DPose3 {
        self.flange
    }

    /// The world pose of each moving link's frame at `q` (the child of joint i at index i).
    pub fn link_poses(&self, q: &[f64; NUM_JOINTS]) -> [DPose3; NUM_JOINTS] {
        let mut out = [DPose3::IDENTITY; NUM_JOINTS];
        let mut pose = self.base;
        for (i, j) in self.joints.iter().enumerate() {
            let motion = match j.kind {
                JointKind::Prismatic => DPose3::from_translation(j.axis * q[i]),
                JointKind::Revolute | JointKind::Continuous => {
                    DPose3::from_rotation(DQuat::from_axis_angle(j.axis, q[i]))
                }
            };
            pose = pose * j.origin * motion;
            out[i] = pose;
        }
        out
    }

    /// The world pose at `q` of a frame fixed to the last link (`frame` in its frame).
    pub fn frame_pose(&self, q: &[f64; NUM_JOINTS], frame: DPose3) -> DPose3 {
        self.link_poses(q)[NUM_JOINTS - 1] * frame
    }

    /// Joint positions within the limits that put `frame` (fixed to the last link, given in
    /// its frame) at `target` (world), by damped least squares from `seed`. Local: it finds
    /// the solution nearest the seed's branch, so seed it near the answer (the present
    /// configuration for moves of a few centimetres).
    pub fn solve(
        &self,
        target: DPose3,
        frame: DPose3,
        seed: &[f64; NUM_JOINTS],
        options: &IkOptions,
    ) -> Result<[f64; NUM_JOINTS], IkError> {
        if !(target.translation.is_finite()
            && target.rotation.is_finite()
            && seed.iter().all(|q| q.is_finite()))
        {
            return Err(IkError::NotFinite);
        }
        let target_rot = target.rotation.normalize();
        let mut q = *seed;
        for (i, j) in self.joints.iter().enumerate() {
            q[i] = q[i].clamp(j.lower, j.upper);
        }
        let s = options.angle_scale_m;
        let reached = |dp: DVec3, dr: DVec3| {
            dp.length() <= options.position_tolerance_m
                && dr.length() <= options.angle_tolerance_rad
        };
        let error = |q: &[f64; NUM_JOINTS]| {
            let links = self.link_poses(q);
            let pose = links[NUM_JOINTS - 1] * frame;
            let dp = target.translation - pose.translation;
            let dr = (target_rot * pose.rotation.inverse()).to_scaled_axis();
            (
                links,
                pose,
                dp,
                if dr.is_finite() { dr } else { DVec3::ZERO },
            )
        };
        for _ in 0..options.max_iterations {
            let (links, pose, dp, dr) = error(&q);
            if reached(dp, dr) {
                return Ok(q);
            }
            let mut jac = SMatrix::<f64, 6, NUM_JOINTS>::zeros();
            for (i, j) in self.joints.iter().enumerate() {
                let axis = links[i].rotation * j.axis;
                let (lin, ang) = match j.kind {
                    JointKind::Prismatic => (axis, DVec3::ZERO),
                    _ => (axis.cross(pose.translation - links[i].translation), axis),
                };
                for k in 0..3 {
                    jac[(k, i)] = lin[k];
                    jac[(k + 3, i)] = s * ang[k];
                }
            }
            let e = SVector::<f64, 6>::new(dp.x, dp.y, dp.z, s * dr.x, s * dr.y, s * dr.z);
            let jjt = jac * jac.transpose()
                + SMatrix::<f64, 6, 6>::identity() * (options.damping * options.damping);
            let Some(chol) = jjt.cholesky() else {
                break;
            };
            let mut dq = jac.transpose() * chol.solve(&e);
            let biggest = dq.amax();
            if biggest > options.max_step {
                dq *= options.max_step / biggest;
            }
            for (i, j) in self.joints.iter().enumerate() {
                q[i] = (q[i] + dq[i]).clamp(j.lower, j.upper);
            }
        }
        let (_, _, dp, dr) = error(&q);
        if reached(dp, dr) {
            return Ok(q);
        }
        Err(IkError::NotReached {
            iterations: options.max_iterations,
            position_error_m: dp.length(),
            angle_error_rad: dr.length(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf_load::LoadOptions;
    use std::path::Path;

    fn xmate() -> ArmKinematics {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/xmate7.urdf");
        let model = ArmModel::from_file(&path, &LoadOptions::default()).expect("loads");
        ArmKinematics::new(&model, DPose3::IDENTITY)
    }

    #[test]
    fn the_stretched_arm_puts_its_flange_at_the_stated_height() {
        let k = xmate();
        let flange = k.frame_pose(&[0.0; NUM_JOINTS], k.flange_in_last_link());
        // 0.2 + 0.14 + 0.38 + 0.35 + 0.12 m (xmate7.urdf's comment).
        assert!((flange.translation - DVec3::new(0.0, 0.0, 1.19)).length() < 1e-12);
    }

    #[test]
    fn inverse_kinematics_reaches_poses_around_the_hover_pose_and_refuses_the_unreachable() {
        let k = xmate();
        let tip = DPose3::from_translation(DVec3::new(0.0, 0.0, 0.25));
        let frame = k.flange_in_last_link() * tip;
        let q0 = [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0];
        let start = k.frame_pose(&q0, frame);
        for (dx, dy, dz, yaw) in [
            (0.0, 0.0, 0.0, 0.0),
            (0.01, -0.01, 0.03, 0.0),
            (-0.02, 0.015, 0.05, 0.7),
            (0.05, 0.08, -0.02, -1.5),
        ] {
            let target = DPose3::from_parts(
                start.translation + DVec3::new(dx, dy, dz),
                DQuat::from_rotation_z(yaw) * start.rotation,
            );
            let q = k
                .solve(target, frame, &q0, &IkOptions::default())
                .unwrap_or_else(|e| panic!("({dx}, {dy}, {dz}, {yaw}): {e}"));
            let got = k.frame_pose(&q, frame);
            assert!((got.translation - target.translation).length() < 1e-9);
            let rel = got.rotation * target.rotation.inverse();
            assert!(rel.xyz().length() < 1e-9, "{rel}");
        }
        let far = DPose3::from_translation(DVec3::new(2.0, 0.0, 0.5));
        assert!(matches!(
            k.solve(far, frame, &q0, &IkOptions::default()),
            Err(IkError::NotReached { .. })
        ));
        let bad = DPose3::from_translation(DVec3::new(f64::NAN, 0.0, 0.5));
        assert_eq!(
            k.solve(bad, frame, &q0, &IkOptions::default()),
            Err(IkError::NotFinite)
        );
    }
}
