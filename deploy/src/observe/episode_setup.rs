//! What a viewer needs besides the bus messages: the arm (its URDF with the tool) and the
//! world the simulator built (the pack, the bolts' and obstacles' true poses at tick 0),
//! rebuilt from the simulator's own arguments and the episode's seed.
//!
//! The simulator builds its world from the scenario and the seed alone, so building it
//! again here gives the same bolts and obstacles the episode started with.

use anyhow::{Context, Result, bail};
use robot_model::ArmDescription;
use robot_model::arm::ArmArgs;
use sim::{GroundTruth, Scenario, World};

/// The arm and the world of one episode.
pub struct EpisodeSetup {
    /// The arm with its tool, as the simulator composed it.
    pub arm: ArmDescription,
    /// The scenario, with the simulator's overrides applied.
    pub scenario: Scenario,
    /// The world's truth before the first tick.
    pub start: GroundTruth,
}

/// The value of `--name VALUE` in `args` (the last one wins, as with clap).
pub fn option<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.windows(2)
        .filter(|w| w[0] == name)
        .map(|w| w[1].as_str())
        .next_back()
}

fn millimetres(args: &[String], name: &str) -> Result<Option<f64>> {
    option(args, name)
        .map(|v| {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .with_context(|| {
                    format!("the simulator's {name} is {v:?}, not a number of mm >= 0")
                })
        })
        .transpose()
}

impl EpisodeSetup {
    /// Rebuilds the episode's arm and world from the simulator's arguments `sim_args` (as
    /// a recording's header keeps them, or as the launch file gives them) and `seed`.
    pub fn from_sim_args(sim_args: &[String], seed: u64) -> Result<Self> {
        let name = option(sim_args, "--scenario").unwrap_or("obstacle");
        let mut scenario = Scenario::load(name)
            .with_context(|| format!("loading the simulator's scenario {name:?}"))?;
        if let Some(sigma) = millimetres(sim_args, "--sigma-mm")? {
            scenario.coarse_pose.sigma_m = sigma * 1e-3;
        }
        if let Some(sigma) = millimetres(sim_args, "--obstacle-sigma-mm")? {
            for o in &mut scenario.obstacles {
                o.sigma_m = sigma * 1e-3;
            }
        }
        let arm_args = ArmArgs {
            urdf: option(sim_args, "--urdf").map(Into::into),
            flange: option(sim_args, "--flange").map(Into::into),
            tool: option(sim_args, "--tool").map(Into::into),
            package_paths: sim_args
                .windows(2)
                .filter(|w| w[0] == "--package-path")
                .map(|w| w[1].clone().into())
                .collect(),
        };
        if !arm_args.is_empty() {
            let arm = arm_args.over(scenario.arm_source());
            scenario
                .set_arm(arm)
                .with_context(|| format!("the simulator's arm options {sim_args:?}"))?;
        }
        let arm = scenario
            .arm_source()
            .compose()
            .with_context(|| format!("composing the arm of scenario {name:?}"))?;
        if sim_args.iter().any(|a| a == "--replay") {
            bail!("the simulator replayed a recording; export the recording it played instead");
        }
        let world = World::from_scenario(&scenario, seed)
            .with_context(|| format!("building the world of scenario {name:?}, seed {seed}"))?;
        let start = world.truth();
        Ok(Self {
            arm,
            scenario,
            start,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_overrides_are_refused_by_name() {
        let args: Vec<String> = ["--scenario", "obstacle", "--sigma-mm", "-1"]
            .map(String::from)
            .into();
        let e = EpisodeSetup::from_sim_args(&args, 0).err().unwrap();
        assert!(format!("{e:#}").contains("--sigma-mm"), "{e:#}");
        let args: Vec<String> = ["--scenario", "no-such-scenario"].map(String::from).into();
        let e = EpisodeSetup::from_sim_args(&args, 0).err().unwrap();
        assert!(format!("{e:#}").contains("no-such-scenario"), "{e:#}");
    }

    #[test]
    fn the_default_episode_has_its_pack_bolts_and_obstacles() {
        let s = EpisodeSetup::from_sim_args(&[], 11).unwrap();
        assert!(!s.start.bolts.is_empty());
        assert_eq!(s.start.obstacles.len(), s.scenario.obstacles.len());
        assert_eq!(s.arm.dof, 7);
    }
}
