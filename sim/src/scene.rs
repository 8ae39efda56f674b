//! `sim scene -- ARGS`: the world an episode starts in, as the simulator given ARGS builds
//! it, in JSON ([`SceneStart`]): the pack's box, the bolt head's size, every bolt's and obstacle's true pose
//! at tick 0, the target, and where the arm comes from. A viewer (`disasm export --mcap`,
//! `disasm run --foxglove`) draws the scene from it without linking the simulator or parsing
//! its options a second time: the simulator's own parser and world builder answer.

use robot_model::arm::ArmSource;
use robot_model::builtin::UrdfSource;
use robot_model::tool::ToolSource;
use shared_types::scene::{ArmFiles, ObstacleStart, SceneStart};

use crate::obstacles::{ObstacleKind, ObstacleSpec};
use crate::{Scenario, World};

/// The arm's files of `source` (none for the built-in ones).
pub fn arm_files(source: &ArmSource) -> ArmFiles {
    ArmFiles {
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

/// The scene of `world`, built from `scenario`, before its first tick.
pub fn scene_start(scenario: &Scenario, world: &World) -> SceneStart {
    let truth = world.truth();
    let c = scenario.pack.box_centre();
    let bolt = &scenario.bolts.bolt;
    SceneStart {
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
        arm: arm_files(scenario.arm_source()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_is_the_worlds_at_its_start_and_reads_back_as_written() {
        let scenario = Scenario::load("obstacle").unwrap();
        let world = World::from_scenario(&scenario, 3).unwrap();
        let scene = scene_start(&scenario, &world);
        let truth = world.truth();
        assert_eq!(scene.bolts.len(), truth.bolts.len());
        assert_eq!(scene.obstacles.len(), scenario.obstacles.len());
        assert_eq!(scene.obstacles[0].pose, truth.obstacles[0].pose);
        assert_eq!(scene.arm, ArmFiles::default(), "the built-in arm and tool");
        let text = serde_json::to_string(&scene).unwrap();
        assert_eq!(serde_json::from_str::<SceneStart>(&text).unwrap(), scene);
    }
}
