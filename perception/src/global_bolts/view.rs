//! The global camera's fixed geometry (image size, intrinsics, pose), taken from the first
//! frame: the accumulator checks later frames against it, the estimate casts its rays.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use shared_types::{CameraIntrinsics, DepthFrame, Pose};

use super::GlobalBoltsError;

/// Largest position difference of two camera poses taken as the same pose, m.
const POSE_TOLERANCE_M: f64 = 1e-6;
/// Largest rotation difference of two camera poses taken as the same pose, rad.
const POSE_TOLERANCE_RAD: f64 = 1e-5;

/// Fixed camera geometry, taken from the first frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct View {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) pose: Pose,
    pub(super) k: CameraIntrinsics,
    rot: UnitQuaternion<f64>,
    /// Camera centre, world, m.
    pub(super) origin: Vector3<f64>,
}

impl View {
    /// The geometry of `frame` (`w` x `h` pixels), or why it is malformed: intrinsics not
    /// finite and positive, a pose not finite, a rotation not a unit quaternion.
    pub(super) fn of_frame(
        frame: &DepthFrame,
        w: usize,
        h: usize,
    ) -> Result<Self, GlobalBoltsError> {
        let k = frame.intrinsics;
        if ![k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) || k.fx <= 0.0 || k.fy <= 0.0 {
            return Err(GlobalBoltsError::BadFrame(
                "intrinsics not finite and positive",
            ));
        }
        let p = frame.camera_pose;
        if !p.position.iter().chain(&p.rotation).all(|v| v.is_finite()) {
            return Err(GlobalBoltsError::BadFrame("camera pose not finite"));
        }
        let [qw, qx, qy, qz] = p.rotation;
        let q = Quaternion::new(qw, qx, qy, qz);
        if (q.norm() - 1.0).abs() > 1e-6 {
            return Err(GlobalBoltsError::BadFrame(
                "camera rotation not a unit quaternion",
            ));
        }
        Ok(View {
            width: w,
            height: h,
            pose: p,
            k,
            rot: UnitQuaternion::from_quaternion(q),
            origin: Vector3::from(p.position),
        })
    }

    /// World direction of pixel `(u, v)`'s ray, its camera-z component 1.
    pub(super) fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        self.rot
            * Vector3::new(
                (u as f64 - self.k.cx) / self.k.fx,
                (v as f64 - self.k.cy) / self.k.fy,
                1.0,
            )
    }

    /// Pixel coordinates of a world point, or `None` behind the camera.
    pub(super) fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        let c = self.rot.inverse() * (p - self.origin);
        if c.z <= 1e-9 {
            return None;
        }
        Some((
            self.k.fx * c.x / c.z + self.k.cx,
            self.k.fy * c.y / c.z + self.k.cy,
        ))
    }
}

/// Whether two camera poses are the same within [`POSE_TOLERANCE_M`] and
/// [`POSE_TOLERANCE_RAD`] (`q` and `-q` being the same rotation).
pub(super) fn same_pose(a: &Pose, b: &Pose) -> bool {
    let dp = (0..3)
        .map(|i| (a.position[i] - b.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let dot: f64 = (0..4).map(|i| a.rotation[i] * b.rotation[i]).sum();
    // Angle between the rotations; q and -q are the same rotation.
    let angle = 2.0 * dot.abs().min(1.0).acos();
    dp <= POSE_TOLERANCE_M && angle <= POSE_TOLERANCE_RAD && angle.is_finite()
}
