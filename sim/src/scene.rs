//! `sim scene -- ARGS`: the world an episode starts in, as the simulator given ARGS builds
//! it, in JSON: the pack's box, the bolt head's size, every bolt's and obstacle's true pose
//! at tick 0, the target, and where the arm comes from. A viewer (`disasm export --mcap`,
//! `disasm run --foxglove`) draws the scene from it without linking the simulator or parsing
//! its options a second time: the simulator's own parser and world builder answer.

use robot_model::arm::ArmSource;
use robot_model::builtin::UrdfSource;
use robot_model::tool::ToolSource;
use serde::{Deserialize, Serialize};
use shared_types::Pose;

use crate::obstacles::{ObstacleKind, ObstacleSpec};
use crate::{Scenario, World};

/// The scene at the start of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneStart {
    /// The pack's box: centre and full size, world, m.
    pub pack_centre: [f64; 3],
    /// The pack's full size, m.
    pub pack_size: [f64; 3],
    /// A bolt head's width across flats and height, m.
    pub head: [f64; 2],
    /// Every bolt's head top, world, m.
    pub bolts: Vec<[f64; 3]>,
    /// The target bolt's index.
    pub target_bolt: usize,
    /// Every obstacle: its pose and the box it fills.
    pub obstacles: Vec<ObstacleStart>,
    /// Where the arm comes from.
    pub arm: ArmOrigin,
}

/// One obstacle at the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleStart {
    /// Its pose, world.
    pub pose: Pose,
    /// The box it fills (a block's size; a nut's or a lying bolt's bounds), m.
    pub size: [f64; 3],
}

/// The arm's sources as files (none: the built-in one), so another process composes the
/// same arm with `robot_model`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmOrigin {
    /// The URDF file; none for the built-in arm.
    pub urdf: Option<std::path::PathBuf>,
    /// The tool's flange link; none for the end of the chain.
    pub flange: Option<String>,
    /// The tool file; none for the built-in tool.
    pub tool: Option<std::path::PathBuf>,
    /// Mesh package folders.
    pub package_paths: Vec<std::path::PathBuf>,
}

impl ArmOrigin {
    /// The origin of `source`.
    pub fn of(source: &ArmSource) -> Self {
        Self {
            urdf: match &source.urdf {
                UrdfSource::Builtin => None,
                UrdfSource::File(p) => Some(p.clone()),
            },
            flange: source.flange.clone(),
            tool: match &source.tool {
                ToolSource::Builtin => None,
                ToolSource::File(p) => Some(p.clone()),
            },
            package_paths: source.package_paths.clone(),
        }
    }

    /// The arm source again.
    pub fn source(&self) -> ArmSource {
        ArmSource {
            urdf: self
                .urdf
                .clone()
                .map_or(UrdfSource::Builtin, UrdfSource::File),
            flange: self.flange.clone(),
            tool: self
                .tool
                .clone()
                .map_or(ToolSource::Builtin, ToolSource::File),
            package_paths: self.package_paths.clone(),
        }
    }
}

/// The box an obstacle fills.
fn obstacle_size(spec: Option<&ObstacleSpec>) -> [f64; 3] {
    match spec {
        Some(s) if s.kind == ObstacleKind::WoodenBlock => s.size_m,
        Some(s) => {
            let r = s.footprint_radius();
            [2.0 * r, 2.0 * r, 2.0 * s.half_height()]
        }
        None => [0.02; 3],
    }
}

impl SceneStart {
    /// The scene of `world`, built from `scenario`, before its first tick.
    pub fn of(scenario: &Scenario, world: &World) -> Self {
        let truth = world.truth();
        let c = scenario.pack.box_centre();
        let bolt = &scenario.bolts.bolt;
        Self {
            pack_centre: [c.x, c.y, c.z],
            pack_size: scenario.pack.size_m,
            head: [bolt.across_flats_m, bolt.head_height_m],
            bolts: truth.bolts.iter().map(|b| b.head_top).collect(),
            target_bolt: truth.target_bolt,
            obstacles: truth
                .obstacles
                .iter()
                .enumerate()
                .map(|(i, o)| ObstacleStart {
                    pose: o.pose,
                    size: obstacle_size(scenario.obstacles.get(i)),
                })
                .collect(),
            arm: ArmOrigin::of(scenario.arm_source()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_is_the_worlds_at_its_start_and_reads_back_as_written() {
        let scenario = Scenario::load("obstacle").unwrap();
        let world = World::from_scenario(&scenario, 3).unwrap();
        let scene = SceneStart::of(&scenario, &world);
        let truth = world.truth();
        assert_eq!(scene.bolts.len(), truth.bolts.len());
        assert_eq!(scene.obstacles.len(), scenario.obstacles.len());
        assert_eq!(scene.obstacles[0].pose, truth.obstacles[0].pose);
        assert_eq!(scene.arm.source(), *scenario.arm_source());
        let text = serde_json::to_string(&scene).unwrap();
        assert_eq!(serde_json::from_str::<SceneStart>(&text).unwrap(), scene);
    }
}
