//! The caster: colliders culled to the view frustum and sorted near to far, 8 x 8 tiles of
//! pixels that keep the candidates whose box meets their frustum, and each ray's nearest hit
//! among its tile's candidates. What every ray of a render shares about a candidate (shape,
//! inverse rotation, camera origin in its frame) is resolved once per render.

use glamx::DPose3;
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query::Ray;
use rapier3d::parry::shape::{Cuboid, Shape, ShapeType};
use rapier3d::prelude::*;
use shared_types::DepthFrame;

use super::intersect::{cast_local, cylinder_y};
use super::{CameraSpec, DepthCamera};
use crate::parts::Part;

/// Nearest hit of one ray among `which` candidates (sorted near to far), or `best` if none is
/// nearer.
fn cast_pixel(
    candidates: &[Candidate],
    which: impl Iterator<Item = usize>,
    origin: Vec3,
    dir: Vec3,
    mut best: f32,
    colliders: &ColliderSet,
) -> f32 {
    let inv_dir = Vec3::ONE / dir;
    for i in which {
        let cand = &candidates[i];
        if cand.near > best {
            break;
        }
        // Slab test against the candidate's box; for a box that is its own AABB the cast
        // below is that test already.
        if !cand.axis_aligned_box {
            let t0 = (cand.aabb.mins - origin) * inv_dir;
            let t1 = (cand.aabb.maxs - origin) * inv_dir;
            let tmin = t0.min(t1).max_element();
            let tmax = t0.max(t1).min_element();
            if tmax < tmin.max(0.0) || tmin > best {
                continue;
            }
        }
        // What `Ray::inverse_transform_by(pose)` gives, with the origin part precomputed (an
        // identity rotation returns `dir` itself, up to the sign of a zero component, which
        // no cast below tells apart).
        let local_dir = if cand.turned {
            cand.inv_rotation * dir
        } else {
            dir
        };
        let local = Ray::new(cand.local_origin, local_dir);
        let toi = match cand.shape {
            LocalShape::Cuboid(half) => Cuboid::new(half).cast_local_ray(&local, best, true),
            LocalShape::Cylinder {
                half_height,
                radius,
            } => cylinder_y(half_height, radius, &local, best),
            LocalShape::Other(handle) => colliders
                .get(handle)
                .and_then(|c| cast_local(c.shape(), &local, best)),
        };
        if let Some(toi) = toi {
            best = best.min(toi);
        }
    }
    best
}

/// A candidate's shape, resolved once per render.
#[derive(Debug, Clone, Copy)]
enum LocalShape {
    /// Half extents (parry's own cast, as [`cast_local`] does).
    Cuboid(Vec3),
    /// Along local y (the analytic cast of [`cast_local`]).
    Cylinder { half_height: f32, radius: f32 },
    /// Anything else: looked up and cast by [`cast_local`].
    Other(ColliderHandle),
}

impl LocalShape {
    fn of(handle: ColliderHandle, shape: &dyn Shape) -> Self {
        match shape.shape_type() {
            ShapeType::Cuboid => shape
                .as_cuboid()
                .map_or(Self::Other(handle), |c| Self::Cuboid(c.half_extents)),
            ShapeType::Cylinder => {
                shape
                    .as_cylinder()
                    .map_or(Self::Other(handle), |c| Self::Cylinder {
                        half_height: c.half_height,
                        radius: c.radius,
                    })
            }
            _ => Self::Other(handle),
        }
    }
}

/// A collider in view, with what every ray of the render needs of it.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    shape: LocalShape,
    /// Inverse of the collider's world rotation.
    inv_rotation: Rotation,
    /// The camera origin in the collider's frame.
    local_origin: Vec3,
    /// Whether the collider's rotation is not the identity.
    turned: bool,
    /// An unturned cuboid: its AABB is the shape.
    axis_aligned_box: bool,
    aabb: Aabb,
    near: f32,
    /// Box centre in the camera frame and half extents in the world, for tile culling.
    centre: Vec3,
    half: Vec3,
}

/// Slack of a candidate's nearest depth, m.
const NEAR_MARGIN: f32 = 1e-4;

/// Tiles of this many pixels square are culled together.
const TILE: u32 = 8;
/// Most candidates a tile keeps; a tile that would keep more tests all of them.
const TILE_MAX: usize = 96;

/// The ray caster with its reusable candidate buffer.
#[derive(Debug, Default, Clone)]
pub struct RayCaster {
    candidates: Vec<Candidate>,
}

/// World pose of a collider from its parent body's current pose (valid right after the
/// arm's initial placement too, before rapier has synchronised collider poses).
pub fn collider_pose(c: &Collider, bodies: &RigidBodySet) -> Pose {
    match (c.parent(), c.position_wrt_parent()) {
        (Some(parent), Some(rel)) => bodies
            .get(parent)
            .map_or(*c.position(), |rb| *rb.position() * *rel),
        _ => *c.position(),
    }
}

/// Whether a collider never moves: it has no parent body or a fixed one.
pub(super) fn is_static(c: &Collider, bodies: &RigidBodySet) -> bool {
    c.parent()
        .is_none_or(|h| bodies.get(h).is_some_and(|rb| rb.is_fixed()))
}

/// Which colliders a pass of the caster takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Take {
    /// Every collider.
    All,
    /// Those that never move.
    Static,
    /// Those on bodies that may move.
    Moving,
}

impl RayCaster {
    /// A caster whose buffer holds `capacity` colliders without growing.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            candidates: Vec::with_capacity(capacity),
        }
    }

    /// Renders `camera` at `camera_pose` (camera to world) into `frame`, ignoring colliders
    /// for which `skip` is true. Sets the frame's geometry fields; leaves its header's tick to
    /// the caller.
    pub fn render(
        &mut self,
        camera: &DepthCamera,
        camera_pose: DPose3,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        skip: impl Fn(Part) -> bool,
        frame: &mut DepthFrame,
    ) {
        set_geometry(camera, camera_pose, frame);
        let n = (camera.spec.width * camera.spec.height) as usize;
        let out = &mut frame.depth[..n];
        self.trace(
            camera,
            camera_pose,
            colliders,
            bodies,
            &skip,
            Take::All,
            None,
            out,
        );
        clip(&camera.spec, out);
    }

    /// The nearest time of impact per pixel among the colliders of `take` into `out`,
    /// starting from `start` (or `max_range_m`): never more than that.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn trace(
        &mut self,
        camera: &DepthCamera,
        camera_pose: DPose3,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        skip: &impl Fn(Part) -> bool,
        take: Take,
        start: Option<&[f32]>,
        out: &mut [f32],
    ) {
        let spec = &camera.spec;
        let pose: Pose = camera_pose.into();
        let origin = pose.translation;
        let rot = pose.rotation;
        let inv = rot.inverse();
        let (near, far) = (spec.min_range_m as f32, spec.max_range_m as f32);
        // The optical axis in the world, for the nearest depth of a box.
        let axis = (rot * Vec3::Z).abs();

        self.candidates.clear();
        for (handle, c) in colliders.iter() {
            if !c.is_enabled() || Part::from_user_data(c.user_data).is_some_and(skip) {
                continue;
            }
            match take {
                Take::All => {}
                Take::Static if !is_static(c, bodies) => continue,
                Take::Moving if is_static(c, bodies) => continue,
                Take::Static | Take::Moving => {}
            }
            let cp = collider_pose(c, bodies);
            let aabb = c.shape().compute_aabb(&cp);
            let centre = inv * (aabb.center() - origin);
            let radius = aabb.half_extents().length();
            if centre.z + radius < near || centre.z - radius > far {
                continue;
            }
            let half = aabb.half_extents();
            if camera
                .planes
                .iter()
                .any(|n| n.dot(centre) < -(rot * *n).abs().dot(half))
            {
                continue;
            }
            let inv_rotation = cp.rotation.inverse();
            let turned = inv_rotation != Rotation::IDENTITY;
            let shape = LocalShape::of(handle, c.shape());
            // The box's nearest corner along the optical axis, less a margin far above the
            // rounding of any time of impact: no hit of the collider is nearer. Tighter than
            // the bounding sphere for flat boxes (floor, pack), so they sort behind what
            // stands on them.
            let box_near = centre.z - axis.dot(aabb.half_extents()) - NEAR_MARGIN;
            self.candidates.push(Candidate {
                shape,
                inv_rotation,
                local_origin: inv_rotation * (origin - cp.translation),
                turned,
                axis_aligned_box: !turned && matches!(shape, LocalShape::Cuboid(_)),
                aabb,
                near: box_near.max(centre.z - radius),
                centre,
                half,
            });
        }
        self.candidates
            .sort_unstable_by(|a, b| a.near.total_cmp(&b.near));

        let k = &camera.intrinsics;
        let (w, h) = (spec.width, spec.height);
        let mut tile = [0u16; TILE_MAX];
        for ty in (0..h).step_by(TILE as usize) {
            for tx in (0..w).step_by(TILE as usize) {
                let (u1, v1) = ((tx + TILE).min(w), (ty + TILE).min(h));
                // The tile's frustum, half a pixel wider on each side.
                let x0 = ((tx as f64 - 0.5 - k.cx) / k.fx) as f32;
                let x1 = ((u1 as f64 - 0.5 - k.cx) / k.fx) as f32;
                let y0 = ((ty as f64 - 0.5 - k.cy) / k.fy) as f32;
                let y1 = ((v1 as f64 - 0.5 - k.cy) / k.fy) as f32;
                let planes = [
                    Vec3::new(1.0, 0.0, -x0).normalize(),
                    Vec3::new(-1.0, 0.0, x1).normalize(),
                    Vec3::new(0.0, 1.0, -y0).normalize(),
                    Vec3::new(0.0, -1.0, y1).normalize(),
                ];
                // Their normals in the world, made positive for the boxes' extents.
                let world = planes.map(|n| (rot * n).abs());
                let mut count = 0;
                let mut overflow = false;
                for (i, c) in self.candidates.iter().enumerate() {
                    if (0..4).all(|p| planes[p].dot(c.centre) >= -world[p].dot(c.half)) {
                        if count == TILE_MAX {
                            overflow = true;
                            break;
                        }
                        tile[count] = i as u16;
                        count += 1;
                    }
                }
                for v in ty..v1 {
                    for u in tx..u1 {
                        let i = (v * w + u) as usize;
                        let first = start.map_or(far, |s| s[i]);
                        out[i] = if overflow {
                            let dir = rot * camera.dirs[i];
                            let all = 0..self.candidates.len();
                            cast_pixel(&self.candidates, all, origin, dir, first, colliders)
                        } else if count > 0 {
                            let dir = rot * camera.dirs[i];
                            let some = tile[..count].iter().map(|&j| j as usize);
                            cast_pixel(&self.candidates, some, origin, dir, first, colliders)
                        } else {
                            first
                        };
                    }
                }
            }
        }
    }
}

/// The frame's camera fields for `camera` at `camera_pose`.
pub(super) fn set_geometry(camera: &DepthCamera, camera_pose: DPose3, frame: &mut DepthFrame) {
    let spec = &camera.spec;
    frame.camera_id = camera.id.to_raw();
    frame.width = spec.width;
    frame.height = spec.height;
    frame.intrinsics = camera.intrinsics;
    frame.camera_pose = shared_types::Pose {
        position: camera_pose.translation.to_array(),
        rotation: {
            let q = camera_pose.rotation;
            [q.w, q.x, q.y, q.z]
        },
    };
}

/// Times of impact to depths: 0 (no return) outside `[min_range_m, max_range_m)`.
pub(super) fn clip(spec: &CameraSpec, depth: &mut [f32]) {
    let (near, far) = (spec.min_range_m as f32, spec.max_range_m as f32);
    for d in depth {
        if !(*d < far && *d >= near) {
            *d = 0.0;
        }
    }
}
