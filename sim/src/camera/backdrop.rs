//! The backdrop: the depth of the colliders that never move, as one camera sees them from one
//! pose, rendered once; a render over it casts only the moving colliders and gives the bits a
//! full render gives.

use glamx::DPose3;
use rapier3d::prelude::*;
use shared_types::{CameraId, DepthFrame};

use super::caster::{Take, clip, set_geometry};
use super::{CameraSpec, DepthCamera, RayCaster};
use crate::parts::Part;

/// The depth of the colliders that never move (no parent body or a fixed one) as one camera
/// sees them from one pose: rendered once by [`RayCaster::backdrop`], then the start of every
/// ray of [`RayCaster::render_over`], which casts only the moving colliders. Valid as long as
/// the fixed bodies and their colliders stay as they were; the world never changes them.
#[derive(Debug, Clone)]
pub struct Backdrop {
    camera: CameraId,
    spec: CameraSpec,
    pose: DPose3,
    /// Time of impact per pixel, `max_range_m` where no static collider is hit, row-major.
    depth: Vec<f32>,
}

impl Backdrop {
    /// Whether this backdrop was rendered for `camera` at `pose`.
    pub fn fits(&self, camera: &DepthCamera, pose: DPose3) -> bool {
        self.camera == camera.id && self.spec == camera.spec && self.pose == pose
    }
}

impl RayCaster {
    /// The [`Backdrop`] of `camera` at `camera_pose`: the colliders that never move, without
    /// those for which `skip` is true. Allocates its image.
    pub fn backdrop(
        &mut self,
        camera: &DepthCamera,
        camera_pose: DPose3,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        skip: impl Fn(Part) -> bool,
    ) -> Backdrop {
        let n = (camera.spec.width * camera.spec.height) as usize;
        let mut depth = vec![0.0; n];
        self.trace(
            camera,
            camera_pose,
            colliders,
            bodies,
            &skip,
            Take::Static,
            None,
            &mut depth,
        );
        Backdrop {
            camera: camera.id,
            spec: camera.spec.clone(),
            pose: camera_pose,
            depth,
        }
    }

    /// What [`RayCaster::render`] gives, bit for bit, casting only the moving colliders over
    /// `backdrop` (rendered with the same `skip`). A backdrop of another camera or pose is not
    /// used: then this is [`RayCaster::render`].
    #[allow(clippy::too_many_arguments)]
    pub fn render_over(
        &mut self,
        camera: &DepthCamera,
        camera_pose: DPose3,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        skip: impl Fn(Part) -> bool,
        backdrop: &Backdrop,
        frame: &mut DepthFrame,
    ) {
        if !backdrop.fits(camera, camera_pose) {
            self.render(camera, camera_pose, colliders, bodies, skip, frame);
            return;
        }
        set_geometry(camera, camera_pose, frame);
        let n = (camera.spec.width * camera.spec.height) as usize;
        let out = &mut frame.depth[..n];
        self.trace(
            camera,
            camera_pose,
            colliders,
            bodies,
            &skip,
            Take::Moving,
            Some(&backdrop.depth),
            out,
        );
        clip(&camera.spec, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over a backdrop of the fixed colliders, a render gives the bits of a full render; a
    /// backdrop of another pose is not used.
    #[test]
    fn a_render_over_a_backdrop_is_the_full_render() {
        let (mut bodies, mut colliders) = (RigidBodySet::new(), ColliderSet::new());
        let fixed = bodies.insert(RigidBodyBuilder::fixed());
        let tilted = Pose::from_parts(
            Vec3::new(0.1, -0.05, 0.2),
            Rotation::from_euler(glamx::EulerRot::XYZ, 0.3, -0.2, 0.5),
        );
        let moving = bodies.insert(RigidBodyBuilder::dynamic().pose(tilted));
        let mut add = |b: ColliderBuilder, parent| {
            colliders.insert_with_parent(b, parent, &mut bodies);
        };
        add(ColliderBuilder::cuboid(1.0, 1.0, 0.05), fixed);
        add(
            ColliderBuilder::cylinder(0.1, 0.05).translation(Vec3::new(-0.2, 0.1, 0.15)),
            fixed,
        );
        add(ColliderBuilder::cuboid(0.05, 0.08, 0.03), moving);
        add(
            ColliderBuilder::cylinder(0.05, 0.02).translation(Vec3::new(0.1, 0.0, 0.0)),
            moving,
        );
        add(
            ColliderBuilder::ball(0.03).translation(Vec3::new(-0.1, 0.05, 0.0)),
            moving,
        );
        let hex = crate::obstacles::hex_prism_points(0.05, 0.03);
        if let Some(c) = ColliderBuilder::convex_hull(&hex) {
            add(c.translation(Vec3::new(0.0, -0.1, 0.02)), moving);
        }
        let camera = DepthCamera::new(CameraId::Global, CameraSpec::global_default());
        let pose = DPose3::from_parts(
            glamx::DVec3::new(0.05, 0.0, 1.0),
            glamx::DQuat::from_rotation_x(3.0),
        );
        let mut caster = RayCaster::default();
        let mut full = DepthFrame::empty(CameraId::Global, 1, 1).expect("frame");
        let mut over = full;
        caster.render(&camera, pose, &colliders, &bodies, |_| false, &mut full);
        let backdrop = caster.backdrop(&camera, pose, &colliders, &bodies, |_| false);
        caster.render_over(
            &camera,
            pose,
            &colliders,
            &bodies,
            |_| false,
            &backdrop,
            &mut over,
        );
        let n = 128 * 128;
        let bits = |f: &DepthFrame| f.depth[..n].iter().map(|d| d.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&full), bits(&over));
        let moving_px = full.depth[..n]
            .iter()
            .zip(&backdrop.depth)
            .filter(|(d, b)| **d > 0.0 && **d < **b)
            .count();
        assert!(moving_px > 500, "the moving body is in view: {moving_px}");

        // Another pose: the backdrop does not fit and is not used.
        let moved = DPose3::from_translation(glamx::DVec3::X * 0.1) * pose;
        caster.render(&camera, moved, &colliders, &bodies, |_| false, &mut full);
        caster.render_over(
            &camera,
            moved,
            &colliders,
            &bodies,
            |_| false,
            &backdrop,
            &mut over,
        );
        assert_eq!(bits(&full), bits(&over));
    }
}
