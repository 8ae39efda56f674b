//! What the seed decides of an episode: the true bolt poses, break-loose torques and hex
//! angles, the coarse poses handed to the planner, and where the obstacles lie, each drawn
//! from its own [`Stream`] so that one draw does not shift another.

use glamx::DVec3;

use super::Scenario;
use crate::rng::{Rng, Stream};

/// One bolt as drawn for an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoltDraw {
    /// Seat centre (head bearing face) in the world, m.
    pub seat: DVec3,
    /// Hex angle, rad.
    pub angle: f64,
    /// Break-loose torque, Nm.
    pub break_loose_nm: f64,
}

/// One obstacle as drawn for an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleDraw {
    /// Index into [`Scenario::obstacles`].
    pub spec: usize,
    /// Centre in the pack-top plane (x, y), world, m.
    pub xy: [f64; 2],
    /// Rotation about the vertical, rad.
    pub yaw: f64,
}

/// Everything the seed decides.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeDraw {
    /// The bolts, in layout order.
    pub bolts: Vec<BoltDraw>,
    /// The coarse position of the target bolt's head top, world, m.
    pub coarse_target: DVec3,
    /// The coarse head-top position of every bolt, in layout order (the target's is
    /// `coarse_target`), world, m: the true one plus the same N(0, sigma^2) error.
    pub coarse_bolts: Vec<DVec3>,
    /// The obstacles.
    pub obstacles: Vec<ObstacleDraw>,
}

impl Scenario {
    /// Draws the episode for `seed`.
    pub fn draw(&self, seed: u64) -> EpisodeDraw {
        let mut rb = Rng::new(seed, Stream::Bolts);
        let top = self.pack.top_z();
        let spec = &self.bolts;
        let bolts: Vec<BoltDraw> = self
            .pack
            .bolt_positions()
            .iter()
            .enumerate()
            .map(|(i, xy)| {
                let dx = rb.normal(0.0, spec.position_sigma_m);
                let dy = rb.normal(0.0, spec.position_sigma_m);
                let angle = rb.range(0.0, std::f64::consts::FRAC_PI_3);
                let drawn = rb.normal(spec.break_loose_mean_nm, spec.break_loose_std_nm);
                let break_loose_nm = if spec.seized.contains(&i) {
                    2.0 * self.nutrunner.max_torque_nm
                } else {
                    drawn.clamp(spec.break_loose_min_nm, 0.95 * self.nutrunner.max_torque_nm)
                };
                BoltDraw {
                    seat: DVec3::new(xy[0] + dx, xy[1] + dy, top),
                    angle,
                    break_loose_nm,
                }
            })
            .collect();
        let target = bolts[self.pack.target_bolt];
        let mut rc = Rng::new(seed, Stream::CoarsePose);
        let head_top = target.seat + DVec3::Z * spec.bolt.head_height_m;
        let coarse_target = head_top
            + DVec3::new(
                rc.normal(0.0, self.coarse_pose.sigma_m),
                rc.normal(0.0, self.coarse_pose.sigma_m),
                0.0,
            );
        // The other bolts' errors are drawn after the target's, which stays as it was.
        let coarse_bolts = bolts
            .iter()
            .enumerate()
            .map(|(i, b)| {
                if i == self.pack.target_bolt {
                    coarse_target
                } else {
                    b.seat
                        + DVec3::new(
                            rc.normal(0.0, self.coarse_pose.sigma_m),
                            rc.normal(0.0, self.coarse_pose.sigma_m),
                            spec.bolt.head_height_m,
                        )
                }
            })
            .collect();
        let mut ro = Rng::new(seed, Stream::Obstacles);
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| ObstacleDraw {
                spec: i,
                xy: {
                    let near = o.near_bolt.and_then(|b| bolts.get(b)).unwrap_or(&target);
                    [
                        near.seat.x + o.offset_m[0] + ro.normal(0.0, o.sigma_m),
                        near.seat.y + o.offset_m[1] + ro.normal(0.0, o.sigma_m),
                    ]
                },
                // Drawn even when fixed, so the other draws do not shift.
                yaw: {
                    let drawn = ro.range(0.0, std::f64::consts::TAU);
                    o.yaw_deg.map_or(drawn, f64::to_radians)
                },
            })
            .collect();
        EpisodeDraw {
            bolts,
            coarse_target,
            coarse_bolts,
            obstacles,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;

    fn scenarios() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }

    #[test]
    fn the_same_seed_draws_the_same_episode_and_another_seed_does_not() {
        let s = Scenario::from_file(&scenarios().join("obstacle.toml")).unwrap();
        assert_eq!(s.draw(3), s.draw(3));
        assert_ne!(s.draw(3), s.draw(4));
        let d = s.draw(3);
        assert!(
            d.bolts
                .iter()
                .all(|b| b.break_loose_nm > 5.0 && b.break_loose_nm < 30.0)
        );
    }

    #[test]
    fn the_coarse_pose_error_has_the_scenario_sigma() {
        let s = Scenario::from_file(&scenarios().join("inaccurate.toml")).unwrap();
        let sigma = s.coarse_pose.sigma_m;
        assert!(sigma > 0.0);
        let n = 4000;
        let var: f64 = (0..n)
            .map(|seed| {
                let d = s.draw(seed);
                let t = d.bolts[s.pack.target_bolt].seat;
                (d.coarse_target.x - t.x).powi(2)
            })
            .sum::<f64>()
            / n as f64;
        assert!(
            (var.sqrt() / sigma - 1.0).abs() < 0.05,
            "{} vs {sigma}",
            var.sqrt()
        );
    }
}
