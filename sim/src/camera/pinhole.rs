//! A camera as the caster uses it: its spec and intrinsics, each pixel's ray direction and the
//! inward normals of its frustum's side planes, computed once.

use rapier3d::prelude::*;
use shared_types::{CameraId, CameraIntrinsics};

use super::CameraSpec;

/// A camera: which one, its image geometry and its per-pixel ray directions.
#[derive(Debug, Clone)]
pub struct DepthCamera {
    /// Wrist or global.
    pub id: CameraId,
    /// Its spec.
    pub spec: CameraSpec,
    /// Its intrinsics.
    pub intrinsics: CameraIntrinsics,
    /// Camera-frame ray direction of each pixel, z = 1, row-major.
    pub(super) dirs: Vec<Vec3>,
    /// Inward normals of the four side planes of the frustum, camera frame.
    pub(super) planes: [Vec3; 4],
}

impl DepthCamera {
    /// A camera of the given spec.
    pub fn new(id: CameraId, spec: CameraSpec) -> Self {
        let k = spec.intrinsics();
        let mut dirs = Vec::with_capacity((spec.width * spec.height) as usize);
        for v in 0..spec.height {
            for u in 0..spec.width {
                dirs.push(Vec3::new(
                    ((u as f64 - k.cx) / k.fx) as f32,
                    ((v as f64 - k.cy) / k.fy) as f32,
                    1.0,
                ));
            }
        }
        // Edge directions of the outermost pixel rays, slightly widened.
        let x0 = (-k.cx / k.fx - 1e-3) as f32;
        let x1 = ((spec.width as f64 - 1.0 - k.cx) / k.fx + 1e-3) as f32;
        let y0 = (-k.cy / k.fy - 1e-3) as f32;
        let y1 = ((spec.height as f64 - 1.0 - k.cy) / k.fy + 1e-3) as f32;
        let planes = [
            Vec3::new(1.0, 0.0, -x0).normalize(),
            Vec3::new(-1.0, 0.0, x1).normalize(),
            Vec3::new(0.0, 1.0, -y0).normalize(),
            Vec3::new(0.0, -1.0, y1).normalize(),
        ];
        Self {
            id,
            spec,
            intrinsics: k,
            dirs,
            planes,
        }
    }
}
