//! What a viewer needs besides the bus messages: the arm (its URDF with the tool) and the
//! world the simulator built (the pack, the bolts' and obstacles' true poses at tick 0).
//!
//! The simulator answers that itself: `sim scene -- ARGS` parses the options as the
//! simulator of the episode did and builds its world from the scenario and the seed, which
//! fix it, so the launcher neither links the simulator nor reads its options a second time.

use std::path::Path;

use anyhow::{Context, Result, bail};
use robot_model::ArmDescription;
use robot_model::arm::{ArmArgs, ArmSource};
use shared_types::scene::SceneStart;

/// The arm and the world of one episode.
pub struct EpisodeSetup {
    /// The arm with its tool, as the simulator composed it.
    pub arm: ArmDescription,
    /// The world before the first tick.
    pub scene: SceneStart,
}

impl EpisodeSetup {
    /// Asks the simulator `sim` (its binary) what world it starts with the arguments
    /// `sim_args` (as a recording's header keeps them, or as the launch file gives them),
    /// and composes the arm it names.
    pub fn from_simulator(sim: &Path, sim_args: &[String]) -> Result<Self> {
        if sim_args.iter().any(|a| a == "--replay") {
            bail!("the simulator replayed a recording; export the recording it played instead");
        }
        let mut args: Vec<&std::ffi::OsStr> = vec!["scene".as_ref(), "--".as_ref()];
        args.extend(sim_args.iter().map(std::ffi::OsStr::new));
        let scene: SceneStart = crate::launch::binaries::json_of(sim, &args)?;
        Self::of(scene)
    }

    /// The setup of `scene`, its arm composed from the files it names.
    pub fn of(scene: SceneStart) -> Result<Self> {
        let files = &scene.arm;
        let args = ArmArgs {
            urdf: files.urdf.clone(),
            flange: files.flange.clone(),
            tool: files.tool.clone(),
            package_paths: files.package_paths.clone(),
        };
        let arm = args
            .over(&ArmSource::default())
            .compose()
            .with_context(|| format!("composing the episode's arm from {files:?}"))?;
        Ok(Self { arm, scene })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use shared_types::scene::{ArmFiles, ObstacleStart};

    /// A scene of one bolt and one block, the built-in arm.
    pub(crate) fn scene() -> SceneStart {
        SceneStart {
            pack_centre: [0.5, 0.0, 0.05],
            pack_size: [0.6, 0.9, 0.1],
            head: [0.013, 0.0053],
            bolts: vec![[0.5, 0.0, 0.1053]],
            target_bolt: 0,
            obstacles: vec![ObstacleStart {
                pose: shared_types::Pose::default(),
                size: [0.04, 0.025, 0.02],
            }],
            arm: ArmFiles::default(),
        }
    }

    #[test]
    fn the_built_in_arm_is_composed_from_no_files() {
        let s = EpisodeSetup::of(scene()).unwrap();
        assert_eq!(s.arm.dof, 7);
        let bad = SceneStart {
            arm: ArmFiles {
                urdf: Some("no-such.urdf".into()),
                ..ArmFiles::default()
            },
            ..scene()
        };
        let e = EpisodeSetup::of(bad).err().unwrap();
        assert!(format!("{e:#}").contains("no-such.urdf"), "{e:#}");
    }

    #[test]
    fn a_simulator_that_cannot_answer_is_named() {
        let e = EpisodeSetup::from_simulator(Path::new("/no/such/sim"), &[])
            .err()
            .unwrap();
        assert!(format!("{e:#}").contains("/no/such/sim"), "{e:#}");
    }
}
