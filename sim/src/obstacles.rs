//! Loose obstacles: wooden blocks, nuts and bolts lying on the pack top, dynamic bodies the
//! tool can push away.
//!
//! Placement is the scenario's (N(0, sigma^2) around the target bolt, random yaw); an
//! obstacle whose footprint would overlap a bolt head starts on top of it instead, so no
//! episode begins with interpenetration (which rapier resolves with a violent kick). Every
//! kind starts in a pose it rests in on the pack (a loose bolt on a flat of its head and the
//! end of its shank), so a frame rendered before any step shows it where physics leaves it;
//! only one lying on a head settles (tilts off it) in the first steps.

use glamx::{DQuat, DVec3};
use rapier3d::prelude::*;

use crate::parts::Part;

/// What an obstacle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleKind {
    /// A wooden block (box).
    WoodenBlock,
    /// A loose hex nut.
    Nut,
    /// A loose hex bolt lying on its side.
    Bolt,
}

/// `[[obstacles]]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// What it is.
    pub kind: ObstacleKind,
    /// Standard deviation of its position around its bolt, m.
    pub sigma_m: f64,
    /// Mean offset of its position from its bolt, m (default none).
    #[serde(default)]
    pub offset_m: [f64; 2],
    /// The bolt it lies around, by layout index (default: the target bolt).
    #[serde(default)]
    pub near_bolt: Option<usize>,
    /// For a wooden block: its size, m (default 40 x 25 x 20 mm).
    #[serde(default = "default_block")]
    pub size_m: [f64; 3],
    /// Its rotation about the vertical, deg (default: drawn uniformly from the seed).
    #[serde(default)]
    pub yaw_deg: Option<f64>,
}

/// The default wooden block's size, m.
pub fn default_block() -> [f64; 3] {
    [0.04, 0.025, 0.02]
}

impl ObstacleSpec {
    /// Checks the spec; on error the key and the reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.sigma_m.is_finite() && self.sigma_m >= 0.0) {
            return Err(("sigma_m", format!("must be >= 0, got {}", self.sigma_m)));
        }
        if self.yaw_deg.is_some_and(|y| !y.is_finite()) {
            return Err(("yaw_deg", "must be a finite angle".into()));
        }
        if self.size_m.iter().any(|v| !(v.is_finite() && *v > 0.002)) {
            return Err((
                "size_m",
                format!("sizes must exceed 2 mm, got {:?}", self.size_m),
            ));
        }
        Ok(())
    }

    /// Height of its body origin above the surface it rests on, m.
    pub fn half_height(&self) -> f64 {
        match self.kind {
            ObstacleKind::WoodenBlock => 0.5 * self.size_m[2],
            ObstacleKind::Nut => 0.5 * NUT_HEIGHT,
            ObstacleKind::Bolt => {
                // The lower of the two contacts: the head flat's edge towards the shank
                // (0.5 * LOOSE_BOLT_SPAN - LOOSE_BOLT_HEAD from the origin along x) and the
                // shank's end, at the same height by the choice of the tilt.
                let (s, c) = loose_bolt_tilt().sin_cos();
                0.5 * NUT_AF * c - (0.5 * LOOSE_BOLT_SPAN - LOOSE_BOLT_HEAD) * s
            }
        }
    }

    /// Radius of a circle around it in the horizontal plane, m.
    pub fn footprint_radius(&self) -> f64 {
        match self.kind {
            ObstacleKind::WoodenBlock => 0.5 * self.size_m[0].hypot(self.size_m[1]),
            ObstacleKind::Nut => NUT_AF / 3f64.sqrt(),
            // The head's outer corners are the farthest points from the middle of the span.
            ObstacleKind::Bolt => (0.5 * LOOSE_BOLT_SPAN).hypot(NUT_AF / 3f64.sqrt()),
        }
    }

    /// Distance in the horizontal plane from `point` (x, y) to its footprint centred at
    /// `centre` (x, y) and turned by `yaw`, m; zero inside. The footprint is the block's
    /// rectangle, the circle round a nut's corners, and for a loose bolt its outline seen from
    /// above: the head (as wide as its corners, since it lies on a flat) and the thinner shank.
    pub fn footprint_distance(&self, centre: [f64; 2], yaw: f64, point: [f64; 2]) -> f64 {
        // The point in the obstacle's frame.
        let (dx, dy) = (point[0] - centre[0], point[1] - centre[1]);
        let (s, c) = yaw.sin_cos();
        let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
        match self.kind {
            ObstacleKind::WoodenBlock => {
                let ox = (x.abs() - 0.5 * self.size_m[0]).max(0.0);
                let oy = (y.abs() - 0.5 * self.size_m[1]).max(0.0);
                ox.hypot(oy)
            }
            ObstacleKind::Nut => (x.hypot(y) - NUT_AF / 3f64.sqrt()).max(0.0),
            ObstacleKind::Bolt => {
                // Seen from above: the head at -x and the shank, each a rectangle, a little
                // longer than the parts for the rest tilt (their ends lean out).
                let (st, ct) = loose_bolt_tilt().sin_cos();
                let rect = |centre_x: f64, length: f64, height: f64, half_width: f64| {
                    let half_x = 0.5 * (length * ct + height * st);
                    let ox = ((x - centre_x * ct).abs() - half_x).max(0.0);
                    let oy = (y.abs() - half_width).max(0.0);
                    ox.hypot(oy)
                };
                let head = rect(
                    -0.5 * LOOSE_BOLT_LENGTH,
                    LOOSE_BOLT_HEAD,
                    NUT_AF,
                    NUT_AF / 3f64.sqrt(),
                );
                let shank = rect(
                    0.5 * LOOSE_BOLT_HEAD,
                    LOOSE_BOLT_LENGTH,
                    2.0 * LOOSE_BOLT_RADIUS,
                    LOOSE_BOLT_RADIUS,
                );
                head.min(shank)
            }
        }
    }

    /// True when its footprint, centred at `centre` (x, y) and turned by `yaw`, comes within
    /// `radius` of `point` (x, y): it would stand on a bolt head there.
    pub fn footprint_reaches(
        &self,
        centre: [f64; 2],
        yaw: f64,
        point: [f64; 2],
        radius: f64,
    ) -> bool {
        self.footprint_distance(centre, yaw, point) < radius
    }
}

/// Tilt of a loose bolt about its body y axis at rest, rad: on the flat of its head (the
/// edge towards the shank) and the end of its shank.
fn loose_bolt_tilt() -> f64 {
    (0.5 * NUT_AF - LOOSE_BOLT_RADIUS).atan2(LOOSE_BOLT_LENGTH)
}

/// M8 nut: 13 mm across flats, 6.5 mm high.
const NUT_AF: f64 = 0.013;
const NUT_HEIGHT: f64 = 0.0065;
/// M8 x 30 bolt: shank length and radius, head height, and its whole length (head and
/// shank), centred on the body origin.
const LOOSE_BOLT_LENGTH: f64 = 0.03;
const LOOSE_BOLT_RADIUS: f64 = 0.004;
const LOOSE_BOLT_HEAD: f64 = 0.0053;
const LOOSE_BOLT_SPAN: f64 = LOOSE_BOLT_LENGTH + LOOSE_BOLT_HEAD;
const STEEL: f32 = 7850.0;
const WOOD: f32 = 600.0;

/// The 12 corners of a hex prism with `across_flats`, from z = -h/2 to h/2, a corner on +x.
pub fn hex_prism_points(across_flats: f64, height: f64) -> Vec<Vec3> {
    let r = across_flats / 3f64.sqrt();
    let mut pts = Vec::with_capacity(12);
    for z in [-0.5 * height, 0.5 * height] {
        for k in 0..6 {
            let a = k as f64 * std::f64::consts::FRAC_PI_3;
            pts.push(DVec3::new(r * a.cos(), r * a.sin(), z).as_vec3());
        }
    }
    pts
}

/// Builds the obstacle's body and colliders at `centre` with `rotation`.
pub fn build(
    spec: &ObstacleSpec,
    index: u16,
    centre: DVec3,
    rotation: DQuat,
    world: &mut PhysicsWorld,
) -> RigidBodyHandle {
    let body = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(centre.as_vec3(), rotation.as_quat()))
            .linear_damping(0.5)
            .angular_damping(0.5),
    );
    let part = Part::Obstacle(index);
    let tag = |c: ColliderBuilder| {
        c.collision_groups(part.groups())
            .user_data(part.to_user_data())
            .friction(0.5)
    };
    let mut shapes: Vec<ColliderBuilder> = Vec::new();
    match spec.kind {
        ObstacleKind::WoodenBlock => {
            let [x, y, z] = spec.size_m;
            shapes.push(
                ColliderBuilder::cuboid(0.5 * x as f32, 0.5 * y as f32, 0.5 * z as f32)
                    .density(WOOD),
            );
        }
        ObstacleKind::Nut => {
            if let Some(c) = ColliderBuilder::convex_hull(&hex_prism_points(NUT_AF, NUT_HEIGHT)) {
                shapes.push(c.density(STEEL));
            }
        }
        ObstacleKind::Bolt => {
            // Lying along its local x, head at -x, tilted about y so that a flat of the head
            // and the end of the shank rest on the surface below.
            let tilt = DQuat::from_rotation_y(loose_bolt_tilt());
            let at = |x: f64, q: DQuat| {
                Pose::from_parts(
                    (tilt * DVec3::new(x, 0.0, 0.0)).as_vec3(),
                    (tilt * q).as_quat(),
                )
            };
            let shank =
                ColliderBuilder::cylinder(0.5 * LOOSE_BOLT_LENGTH as f32, LOOSE_BOLT_RADIUS as f32)
                    .position(at(
                        0.5 * LOOSE_BOLT_HEAD,
                        DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
                    ))
                    .density(STEEL);
            shapes.push(shank);
            if let Some(head) =
                ColliderBuilder::convex_hull(&hex_prism_points(NUT_AF, LOOSE_BOLT_HEAD))
            {
                // The prism's axis along x, a flat (not a corner) facing down.
                let q = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2)
                    * DQuat::from_rotation_z(std::f64::consts::FRAC_PI_6);
                shapes.push(
                    head.position(at(-0.5 * LOOSE_BOLT_LENGTH, q))
                        .density(STEEL),
                );
            }
        }
    }
    for s in shapes {
        world.insert_collider(tag(s), Some(body));
    }
    body
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: ObstacleKind) -> ObstacleSpec {
        ObstacleSpec {
            kind,
            sigma_m: 0.0,
            offset_m: [0.0; 2],
            near_bolt: None,
            size_m: default_block(),
            yaw_deg: None,
        }
    }

    #[test]
    fn a_footprint_reaches_a_head_only_where_it_overlaps_it() {
        // A 40 x 25 mm block: its bounding circle (23.6 mm) reaches a head 25 mm away along
        // its short side, its footprint does not.
        let block = spec(ObstacleKind::WoodenBlock);
        let r = 0.0075;
        assert!(!block.footprint_reaches([0.0, 0.0], 0.0, [0.0, 0.021], r));
        assert!(block.footprint_reaches([0.0, 0.0], 0.0, [0.0, 0.019], r));
        assert!(block.footprint_reaches([0.0, 0.0], 0.0, [0.026, 0.0], r));
        // Turned by 90 degrees its long side faces y.
        let quarter = std::f64::consts::FRAC_PI_2;
        assert!(block.footprint_reaches([0.0, 0.0], quarter, [0.0, 0.026], r));
        let bolt = spec(ObstacleKind::Bolt);
        assert!(bolt.footprint_reaches([0.0, 0.0], 0.0, [0.024, 0.0], r));
        assert!(!bolt.footprint_reaches([0.0, 0.0], 0.0, [0.026, 0.0], r));
        assert!(!bolt.footprint_reaches([0.0, 0.0], 0.0, [0.0, 0.016], r));
        let nut = spec(ObstacleKind::Nut);
        assert!(nut.footprint_reaches([0.0, 0.0], 1.0, [0.0, 0.0145], r));
        assert!(!nut.footprint_reaches([0.0, 0.0], 1.0, [0.0, 0.0155], r));
    }

    /// The world boxes of the colliders of a loose bolt resting at the origin, unturned.
    fn resting_bolt_boxes(s: &ObstacleSpec) -> Vec<Aabb> {
        let mut world = PhysicsWorld::new();
        let body = build(
            s,
            0,
            DVec3::new(0.0, 0.0, s.half_height()),
            DQuat::IDENTITY,
            &mut world,
        );
        world
            .colliders
            .iter()
            .map(|(_, c)| {
                let pose = world.bodies[body].position()
                    * c.position_wrt_parent().copied().unwrap_or_default();
                c.shape().compute_aabb(&pose)
            })
            .collect()
    }

    #[test]
    fn a_loose_bolts_footprint_is_its_outline_from_above() {
        let s = spec(ObstacleKind::Bolt);
        // Each collider's box seen from above: the middles of its sides lie on the
        // footprint's edge, and 1 mm beyond them is 1 mm away.
        for aabb in resting_bolt_boxes(&s) {
            let (lo, hi) = (aabb.mins, aabb.maxs);
            let mid_y = 0.5 * f64::from(lo.y + hi.y);
            let mid_x = 0.5 * f64::from(lo.x + hi.x);
            for (x, y) in [
                (f64::from(lo.x), mid_y),
                (f64::from(hi.x), mid_y),
                (mid_x, f64::from(lo.y)),
                (mid_x, f64::from(hi.y)),
            ] {
                let d = s.footprint_distance([0.0, 0.0], 0.0, [x, y]);
                assert!(d < 1e-5, "({x}, {y}) is {d} m off the footprint");
            }
            let beyond = s.footprint_distance([0.0, 0.0], 0.0, [mid_x, f64::from(hi.y) + 1e-3]);
            assert!((beyond - 1e-3).abs() < 1e-5, "{beyond}");
        }
        // The shank is thinner than the head, and the bolt about 36 mm long, no longer.
        assert!((s.footprint_distance([0.0; 2], 0.0, [0.0, 0.005]) - 0.001).abs() < 1e-9);
        assert!(s.footprint_distance([0.0; 2], 0.0, [0.0189, 0.0]) > 0.0009);
        assert!(s.footprint_distance([0.0; 2], 0.0, [-0.015, 0.007]) == 0.0);
    }

    #[test]
    fn a_loose_bolt_rests_on_its_head_flat_and_its_shank_end() {
        // The lowest point of each collider is at the surface (z = 0).
        let lows: Vec<f32> = resting_bolt_boxes(&spec(ObstacleKind::Bolt))
            .iter()
            .map(|b| b.mins.z)
            .collect();
        assert_eq!(lows.len(), 2);
        for z in lows {
            assert!(z.abs() < 1e-6, "{z}");
        }
    }
}
