//! Shared helpers of the controller's integration tests: the shipped arm, and an episode in
//! the simulator's world.
#![allow(dead_code)]

use std::path::PathBuf;

use robot_model::RobotModel;

pub fn xmate_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../sim/assets/xmate7.urdf")
}

pub fn xmate(tip: Option<&str>) -> RobotModel {
    RobotModel::load(xmate_path(), tip).expect("sim/assets/xmate7.urdf loads")
}

/// Largest absolute entry of a difference.
pub fn max_abs<I: IntoIterator<Item = f64>>(values: I) -> f64 {
    values.into_iter().fold(0.0, |m, v| m.max(v.abs()))
}

pub mod sim_episode;
