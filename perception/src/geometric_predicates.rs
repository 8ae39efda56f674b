//! `target_aim` and `target_clear` as probabilities from the wrist image's geometry: the
//! baseline `perception eval` scores the neural predicates against.
//!
//! The bolt offset and the obstacle boxes come with one-sigma uncertainties, so each predicate
//! has a probability under a Gaussian error model: `target_aim` is the probability that the
//! head's centre lies within the engagement tolerance of the tool axis, `target_clear` the
//! probability that every obstacle's footprint stays outside the clearance zone around the
//! bolt axis. Beliefs computed this way carry `GEOMETRIC_PREDICATES`. With no bolt in view,
//! `target_aim` stays the uninformed prior.

use shared_types::{PredicateBelief, belief_flags};

/// The predicates' definitions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredicateGeometry {
    /// Largest lateral offset of the head from the tool axis at which the socket engages,
    /// m (the socket's clearance plus its compliance).
    pub engagement_tolerance_m: f64,
    /// Radius of the zone around the bolt axis that must be free, m (the socket's outer
    /// radius plus the engagement tolerance).
    pub clearance_radius_m: f64,
    /// Smallest one-sigma used for a position, m (the estimates' own can be optimistic).
    pub min_sigma_m: f64,
}

impl Default for PredicateGeometry {
    fn default() -> Self {
        Self {
            engagement_tolerance_m: 1.5e-3,
            clearance_radius_m: 13.5e-3,
            min_sigma_m: 0.2e-3,
        }
    }
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26, error < 1.5e-7).
fn phi(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

fn softmax(p: f64) -> [f32; 2] {
    let p = p.clamp(1e-4, 1.0 - 1e-4);
    [p as f32, (1.0 - p) as f32]
}

/// Fills `belief.target_aim` and `belief.target_clear` from its geometry.
pub fn apply(belief: &mut PredicateBelief, g: &PredicateGeometry) {
    let seen = belief.flags & belief_flags::NO_BOLT == 0;
    let (bx, by) = if seen {
        (belief.bolt_offset[0], belief.bolt_offset[1])
    } else {
        (0.0, 0.0)
    };
    if seen {
        let r = bx.hypot(by);
        let s = belief.bolt_offset_std[0]
            .hypot(belief.bolt_offset_std[1])
            .max(g.min_sigma_m);
        belief.target_aim = softmax(phi((g.engagement_tolerance_m - r) / s));
    }
    let mut p_clear = 1.0;
    for o in belief.obstacles() {
        let d = (o.position[0] - bx).hypot(o.position[1] - by);
        let footprint = o.half_extent[0].hypot(o.half_extent[1]);
        let gap = d - footprint - g.clearance_radius_m;
        let s = o.position_std[0]
            .hypot(o.position_std[1])
            .max(g.min_sigma_m);
        p_clear *= phi(gap / s);
    }
    belief.target_clear = softmax(p_clear);
    belief.flags |= belief_flags::GEOMETRIC_PREDICATES;
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::ObstacleEstimate;

    fn seen(offset_mm: f64) -> PredicateBelief {
        let mut b = PredicateBelief::uninformed(0);
        b.flags &= !belief_flags::NO_BOLT;
        b.bolt_offset = [offset_mm * 1e-3, 0.0, 0.04];
        b.bolt_offset_std = [1e-4; 3];
        b
    }

    #[test]
    fn aim_follows_the_offset_against_the_tolerance() {
        let g = PredicateGeometry::default();
        for (mm, lo, hi) in [(0.2, 0.99, 1.0), (1.5, 0.45, 0.55), (3.0, 0.0, 0.01)] {
            let mut b = seen(mm);
            apply(&mut b, &g);
            let p = f64::from(b.target_aim[0]);
            assert!((lo..=hi).contains(&p), "{mm} mm: p {p}");
            assert!((f64::from(b.target_aim[0] + b.target_aim[1]) - 1.0).abs() < 1e-6);
        }
        let mut unseen = PredicateBelief::uninformed(0);
        apply(&mut unseen, &g);
        assert_eq!(unseen.target_aim, [0.5, 0.5], "no bolt, no opinion");
    }

    #[test]
    fn an_obstacle_in_the_zone_makes_the_bolt_unclear() {
        let g = PredicateGeometry::default();
        let mut b = seen(0.0);
        apply(&mut b, &g);
        assert!(b.target_clear[0] > 0.99, "nothing around");
        let block = |x: f64| ObstacleEstimate {
            position: [x, 0.0, 0.04],
            half_extent: [0.01, 0.005, 0.01],
            position_std: [5e-4; 3],
        };
        b.obstacles[0] = block(0.015);
        b.num_obstacles = 1;
        apply(&mut b, &g);
        assert!(
            b.target_clear[0] < 0.01,
            "block 15 mm off: {:?}",
            b.target_clear
        );
        b.obstacles[0] = block(0.05);
        apply(&mut b, &g);
        assert!(
            b.target_clear[0] > 0.99,
            "block 50 mm off: {:?}",
            b.target_clear
        );
    }

    #[test]
    fn phi_is_the_normal_distribution() {
        assert!((phi(0.0) - 0.5).abs() < 1e-7);
        assert!((phi(1.0) - 0.841_344_7).abs() < 1e-6);
        assert!((phi(-2.0) - 0.022_750_1).abs() < 1e-6);
    }
}
