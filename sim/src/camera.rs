//! Depth cameras rendered by ray casting against the colliders.
//!
//! One ray per pixel through a pinhole (x right, y down, z along the optical axis). Each ray's
//! direction is `R (x_n, y_n, 1)`, unnormalised, so the time of impact *is* the depth along the
//! optical axis, with no division. Before casting, the colliders are culled to the view frustum
//! (their boxes against the four side planes, bounding spheres against the range) and sorted
//! near to far by their box's nearest depth; each 8 x 8 tile of pixels keeps the candidates
//! whose box meets its own frustum, and each ray then tests only those whose box it crosses,
//! nearer than its best hit so far.
//! The candidate buffer and ray directions are allocated once, so a render allocates nothing.
//!
//! Per candidate, what every ray of a render shares is resolved once: the shape (no collider
//! lookup or dynamic dispatch per ray), the inverse rotation and the camera origin in the
//! shape's frame. A camera that never moves can also keep a [`Backdrop`], the depth of the
//! colliders that never move (those on fixed bodies), and then cast only the moving ones,
//! starting each ray from the backdrop's depth. Both give the bits a full render gives: each
//! collider's time of impact is computed by the same operations, and the nearest one wins.

use glamx::DPose3;
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query::Ray;
use rapier3d::parry::shape::{Cuboid, Shape, ShapeType};
use rapier3d::prelude::*;
use shared_types::{CameraId, CameraIntrinsics, DEPTH_MAX_HEIGHT, DEPTH_MAX_WIDTH, DepthFrame};

use crate::parts::Part;

/// `[cameras.wrist]` / `[cameras.global]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Image width, pixels (at most 128).
    pub width: u32,
    /// Image height, pixels (at most 128).
    pub height: u32,
    /// Horizontal field of view, deg.
    pub fov_deg: f64,
    /// Nearest return, m (closer surfaces give no return, as with a real depth sensor).
    pub min_range_m: f64,
    /// Farthest return, m.
    pub max_range_m: f64,
    /// Wrist camera: URDF frame (fixed to the last link) that is the optical frame.
    pub mount_frame: Option<String>,
    /// Wrist camera without `mount_frame`: optical frame origin in the flange frame, m, axes
    /// parallel to the flange (looking along the tool axis).
    pub offset_m: [f64; 3],
    /// Wrist camera without `mount_frame`: rotation of the optical frame from the flange
    /// axes, URDF roll-pitch-yaw, deg.
    pub offset_rpy_deg: [f64; 3],
    /// Global camera: height of the optical centre above the pack top, m, looking down at
    /// the pack centre.
    pub height_above_pack_m: f64,
}

impl Default for CameraSpec {
    /// The wrist default; a partly written `[cameras.global]` table takes its missing keys
    /// from here too (only `height_above_pack_m` matters to the global camera and is 1 m).
    fn default() -> Self {
        Self {
            height_above_pack_m: 1.0,
            ..Self::wrist_default()
        }
    }
}

impl CameraSpec {
    /// 64 x 64 wrist camera, 60 degrees.
    pub fn wrist_default() -> Self {
        Self {
            width: 64,
            height: 64,
            fov_deg: 60.0,
            min_range_m: 0.05,
            max_range_m: 2.0,
            mount_frame: None,
            offset_m: [0.0, 0.0, 0.0],
            offset_rpy_deg: [0.0; 3],
            height_above_pack_m: 0.0,
        }
    }

    /// 128 x 128 global camera, 60 degrees, 1 m above the pack.
    pub fn global_default() -> Self {
        Self {
            width: 128,
            height: 128,
            fov_deg: 60.0,
            min_range_m: 0.1,
            max_range_m: 3.0,
            mount_frame: None,
            offset_m: [0.0; 3],
            offset_rpy_deg: [0.0; 3],
            height_above_pack_m: 1.0,
        }
    }

    /// Checks the spec; on error the key and the reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if self.width == 0 || self.width as usize > DEPTH_MAX_WIDTH {
            return Err((
                "width",
                format!("must be 1 to {DEPTH_MAX_WIDTH}, got {}", self.width),
            ));
        }
        if self.height == 0 || self.height as usize > DEPTH_MAX_HEIGHT {
            return Err((
                "height",
                format!("must be 1 to {DEPTH_MAX_HEIGHT}, got {}", self.height),
            ));
        }
        if !(self.fov_deg > 1.0 && self.fov_deg < 170.0) {
            return Err((
                "fov_deg",
                format!("must be between 1 and 170, got {}", self.fov_deg),
            ));
        }
        if !(self.min_range_m >= 0.0 && self.max_range_m > self.min_range_m) {
            return Err((
                "max_range_m",
                format!(
                    "needs 0 <= min_range_m < max_range_m, got {} and {}",
                    self.min_range_m, self.max_range_m
                ),
            ));
        }
        Ok(())
    }

    /// Pinhole intrinsics: square pixels, principal point at the image centre.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        let f = (self.width as f64 / 2.0) / (self.fov_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            fx: f,
            fy: f,
            cx: (self.width as f64 - 1.0) / 2.0,
            cy: (self.height as f64 - 1.0) / 2.0,
        }
    }
}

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
    dirs: Vec<Vec3>,
    /// Inward normals of the four side planes of the frustum, camera frame.
    planes: [Vec3; 4],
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

/// Solid ray cast in the shape's frame: analytic for cylinders and convex polyhedra (parry
/// runs GJK for those, several times slower), parry's own for the rest (cuboids, balls and
/// capsules are analytic there already). `ray.dir` need not be unit: the result is in units
/// of it.
pub fn cast_local(shape: &dyn Shape, ray: &Ray, max: f32) -> Option<f32> {
    match shape.shape_type() {
        ShapeType::Cylinder => shape
            .as_cylinder()
            .and_then(|c| cylinder_y(c.half_height, c.radius, ray, max)),
        ShapeType::ConvexPolyhedron => shape
            .as_convex_polyhedron()
            .and_then(|p| convex(p, ray, max)),
        _ => shape.cast_local_ray(ray, max, true),
    }
}

/// Entry time into the interval `[lo, hi]` clipped to `[0, max]`.
fn enter(lo: f32, hi: f32, max: f32) -> Option<f32> {
    let t = lo.max(0.0);
    (t <= hi && t <= max).then_some(t)
}

fn cylinder_y(h: f32, r: f32, ray: &Ray, max: f32) -> Option<f32> {
    let (o, d) = (ray.origin, ray.dir);
    // The y slab.
    let (y0, y1) = if d.y != 0.0 {
        let a = (-h - o.y) / d.y;
        let b = (h - o.y) / d.y;
        (a.min(b), a.max(b))
    } else if o.y.abs() <= h {
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        return None;
    };
    // The infinite cylinder x^2 + z^2 <= r^2.
    let a = d.x * d.x + d.z * d.z;
    let b = o.x * d.x + o.z * d.z;
    let c = o.x * o.x + o.z * o.z - r * r;
    let (l0, l1) = if a > 0.0 {
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        ((-b - s) / a, (-b + s) / a)
    } else if c <= 0.0 {
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        return None;
    };
    enter(y0.max(l0), y1.min(l1), max)
}

fn convex(p: &rapier3d::parry::shape::ConvexPolyhedron, ray: &Ray, max: f32) -> Option<f32> {
    let (o, d) = (ray.origin, ray.dir);
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    let points = p.points();
    let adj = p.vertices_adj_to_face();
    for f in p.faces() {
        let p0 = points[adj[f.first_vertex_or_edge as usize] as usize];
        let n = f.normal;
        let denom = n.dot(d);
        let dist = n.dot(p0 - o);
        if denom == 0.0 {
            if dist < 0.0 {
                return None;
            }
        } else {
            let t = dist / denom;
            if denom < 0.0 {
                lo = lo.max(t);
            } else {
                hi = hi.min(t);
            }
            if lo > hi {
                return None;
            }
        }
    }
    enter(lo, hi, max)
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
#[derive(Debug, Default)]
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
fn is_static(c: &Collider, bodies: &RigidBodySet) -> bool {
    c.parent()
        .is_none_or(|h| bodies.get(h).is_some_and(|rb| rb.is_fixed()))
}

/// Which colliders a pass of the caster takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Take {
    All,
    Static,
    Moving,
}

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

    /// The nearest time of impact per pixel among the colliders of `take` into `out`,
    /// starting from `start` (or `max_range_m`): never more than that.
    #[allow(clippy::too_many_arguments)]
    fn trace(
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
fn set_geometry(camera: &DepthCamera, camera_pose: DPose3, frame: &mut DepthFrame) {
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
fn clip(spec: &CameraSpec, depth: &mut [f32]) {
    let (near, far) = (spec.min_range_m as f32, spec.max_range_m as f32);
    for d in depth {
        if !(*d < far && *d >= near) {
            *d = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::parry::shape::{ConvexPolyhedron, Cylinder};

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

    /// The analytic casts hit where parry's GJK casts hit, and exactly on the surface: just
    /// before the hit is outside, just after inside (parry's GJK is off by up to a millimetre).
    #[test]
    fn analytic_casts_hit_the_surface_exactly() {
        let cyl = Cylinder::new(0.05, 0.02);
        let pts = crate::obstacles::hex_prism_points(0.013, 0.0053);
        let hex = ConvexPolyhedron::from_convex_hull(&pts).expect("hull");
        let mut n = 0;
        for i in 0..400 {
            let a = i as f32 * 0.37;
            let origin = Vec3::new(0.1 * a.cos(), 0.08 * (a * 1.3).sin(), 0.1 * a.sin());
            let target = Vec3::new(
                0.01 * (a * 2.1).sin(),
                0.003 * a.cos(),
                0.01 * (a * 0.7).cos(),
            );
            let ray = Ray::new(origin, (target - origin) * 1.7);
            for shape in [&cyl as &dyn Shape, &hex as &dyn Shape] {
                // Signed distance to the surface (max over the bounding planes).
                let sd = |q: Vec3| {
                    if shape.shape_type() == ShapeType::Cylinder {
                        (q.x.hypot(q.z) - 0.02).max(q.y.abs() - 0.05)
                    } else {
                        let adj = hex.vertices_adj_to_face();
                        hex.faces()
                            .iter()
                            .map(|f| {
                                let p0 =
                                    hex.points()[adj[f.first_vertex_or_edge as usize] as usize];
                                f.normal.dot(q - p0)
                            })
                            .fold(f32::NEG_INFINITY, f32::max)
                    }
                };
                let ours = cast_local(shape, &ray, 10.0);
                let theirs = shape.cast_local_ray(&ray, 10.0, true);
                if let Some(t) = ours {
                    // On the surface, and just before it outside: the first entry.
                    assert!(sd(ray.point_at(t)).abs() < 1e-6, "ray {i}: off the surface");
                    let before = ray.point_at(t - 1e-4 / ray.dir.length());
                    assert!(sd(before) > 0.0, "ray {i}: not the first entry");
                    n += 1;
                }
                match (ours, theirs) {
                    // Where parry's GJK hits and we do not, its point is not inside: a graze
                    // its tolerance turned into a hit. (It also misses some real hits: ray 357.)
                    (None, Some(g)) => assert!(sd(ray.point_at(g)) > -1e-5, "ray {i}: missed"),
                    (Some(_), _) => {}
                    (None, None) => {}
                }
            }
        }
        assert!(n > 100, "{n} hits");
    }
}
