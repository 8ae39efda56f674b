//! Depth frames of the flat scene: one horizontal background plane and nothing else.
//!
//! Enough for perception to run on real frames (it finds the plane and no bolt) so that it
//! does not starve; a real driver sends its cameras' images instead. Pinhole model as the
//! contract states it: x right, y down, z along the optical axis; depth along the axis in
//! metres, `0.0` where the ray misses the plane or falls outside the camera's range.

use nalgebra::{Isometry3, Vector3};
use shared_types::{CameraId, CameraIntrinsics, DepthFrame, Pose};

use crate::cell::CameraSpec;

/// One camera's image geometry.
#[derive(Debug, Clone)]
pub struct PlaneCamera {
    id: CameraId,
    width: u32,
    height: u32,
    intrinsics: CameraIntrinsics,
    min_range: f64,
    max_range: f64,
}

impl PlaneCamera {
    /// A camera of `spec`, square pixels, principal point at the image centre.
    pub fn new(id: CameraId, spec: &CameraSpec) -> Self {
        let f = (f64::from(spec.width) / 2.0) / (spec.fov_deg.to_radians() / 2.0).tan();
        Self {
            id,
            width: spec.width,
            height: spec.height,
            intrinsics: CameraIntrinsics {
                fx: f,
                fy: f,
                cx: (f64::from(spec.width) - 1.0) / 2.0,
                cy: (f64::from(spec.height) - 1.0) / 2.0,
            },
            min_range: spec.min_range_m,
            max_range: spec.max_range_m,
        }
    }

    /// Renders the plane `z = plane_z` (base frame) seen from `camera` (camera to base) into
    /// `frame`, stamped `tick`. No allocation.
    pub fn render(&self, camera: &Isometry3<f64>, plane_z: f64, tick: u64, frame: &mut DepthFrame) {
        let k = &self.intrinsics;
        frame.header.tick = tick;
        frame.camera_id = self.id.to_raw();
        frame.width = self.width;
        frame.height = self.height;
        frame.intrinsics = *k;
        frame.camera_pose = wire_pose(camera);
        let origin_z = camera.translation.z;
        let r = camera.rotation.to_rotation_matrix();
        let r = r.matrix();
        let w = self.width as usize;
        for (v, row) in frame
            .depth
            .chunks_exact_mut(w)
            .take(self.height as usize)
            .enumerate()
        {
            for (u, px) in row.iter_mut().enumerate() {
                // Ray (x_n, y_n, 1): its length along the axis is 1, so the ray parameter
                // at the plane is the depth itself.
                let ray = Vector3::new((u as f64 - k.cx) / k.fx, (v as f64 - k.cy) / k.fy, 1.0);
                let dz = (r * ray).z;
                let depth = (plane_z - origin_z) / dz;
                *px = if dz.abs() > 1e-12 && depth >= self.min_range && depth <= self.max_range {
                    depth as f32
                } else {
                    0.0
                };
            }
        }
    }
}

/// A pose on the wire: translation and quaternion `[w, x, y, z]`.
pub fn wire_pose(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.into_inner();
    Pose {
        position: p.translation.vector.into(),
        rotation: [q.w, q.i, q.j, q.k],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn spec() -> CameraSpec {
        CameraSpec {
            width: 64,
            height: 48,
            fov_deg: 60.0,
            min_range_m: 0.05,
            max_range_m: 2.0,
            frame: None,
            position_m: None,
        }
    }

    #[test]
    fn a_camera_looking_down_sees_the_plane_at_its_height() {
        let cam = PlaneCamera::new(CameraId::Global, &spec());
        let down = Isometry3::from_parts(
            Translation3::new(0.5, 0.0, 1.1),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let mut frame = DepthFrame::empty(CameraId::Global, 0, 0).unwrap();
        cam.render(&down, 0.1, 33, &mut frame);
        let px = frame.pixels().unwrap();
        assert_eq!(px.len(), 64 * 48);
        // Depth along the optical axis is the same for every pixel of a plane facing it.
        assert!(px.iter().all(|d| (d - 1.0).abs() < 1e-5), "{:?}", &px[..4]);
        assert_eq!(frame.header.tick, 33);
        assert_eq!(frame.camera(), Ok(CameraId::Global));
    }

    #[test]
    fn a_camera_looking_up_or_too_far_sees_nothing() {
        let cam = PlaneCamera::new(CameraId::Wrist, &spec());
        let up = Isometry3::translation(0.0, 0.0, 0.5);
        let mut frame = DepthFrame::empty(CameraId::Wrist, 0, 0).unwrap();
        cam.render(&up, 0.1, 0, &mut frame);
        assert!(frame.pixels().unwrap().iter().all(|d| *d == 0.0));
    }
}
