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
//!
//! Files: `spec` (the scenario's camera table and its intrinsics), `pinhole` (a camera's
//! per-pixel rays and frustum), `intersect` (ray-shape intersections in a shape's frame),
//! `caster` (culling, tiles and the per-pixel nearest hit), `backdrop` (the cached depth of
//! what never moves), `rig` (the world's two cameras with their mounts and noise, what the
//! world and the real-time render thread render through).

mod backdrop;
mod caster;
mod intersect;
mod pinhole;
mod rig;
mod spec;

pub use backdrop::Backdrop;
pub use caster::{RayCaster, collider_pose};
pub use intersect::cast_local;
pub use pinhole::DepthCamera;
pub use rig::CameraRig;
pub use spec::CameraSpec;
