//! Ray-shape intersections in a shape's own frame: analytic for cylinders and convex
//! polyhedra, where parry runs GJK (several times slower, and up to a millimetre off).

use rapier3d::parry::query::Ray;
use rapier3d::parry::shape::{Shape, ShapeType};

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

/// Solid cast against the cylinder of half height `h` and radius `r` along local y.
pub(super) fn cylinder_y(h: f32, r: f32, ray: &Ray, max: f32) -> Option<f32> {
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

/// Solid cast against a convex polyhedron: the ray clipped by each face's half-space.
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

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::parry::shape::{ConvexPolyhedron, Cylinder};
    use rapier3d::prelude::Vec3;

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
