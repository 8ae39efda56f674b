//! The simulator process: owns time and steps a deterministic physics world in lock-step with
//! its peers.
//!
//! A rapier3d world stepped at 1 kHz: a 7-DOF arm loaded from any 7-DOF URDF, torque-driven
//! through saturating drives; a nutrunner with a spindle, a compliant hex socket and a
//! flange force/torque sensor; a battery pack with screw-modelled bolts; loose obstacles; and
//! ray-cast depth cameras. A scenario file plus a seed determines the whole episode, and the
//! same seed gives bit-identical [`shared_types::RobotState`] streams.
//!
//! The interface is the robot-side contract: [`World::apply`] a [`shared_types::JointCommand`],
//! [`World::step`] 1 ms, [`World::measure`] a [`shared_types::RobotState`] (only what real
//! sensors give), [`World::render`] a [`shared_types::DepthFrame`]. Ground truth
//! ([`World::truth`]) and the episode [`World::verdict`] are for evaluation only;
//! [`server`] runs the world in lock-step over the bus, [`realtime`] paced by the wall clock
//! without waiting for anyone.

pub mod arm;
pub mod bench;
pub mod bolt;
pub mod camera;
pub mod dataset;
pub mod drive;
pub mod mesh;
pub mod noise;
pub mod nutrunner;
pub mod obstacles;
pub mod pack;
pub mod parts;
pub mod playback;
pub mod realtime;
pub mod rng;
pub mod scenario;
pub mod scene;
pub mod server;
pub mod truth;
pub mod urdf_load;
pub mod world;

pub use robot_model::{ArmSource, IkError, IkOptions, ToolSource, UrdfSource};
pub use scenario::{Scenario, ScenarioError};
pub use truth::{GroundTruth, Verdict};
pub use urdf_load::{ArmModel, LoadOptions, UrdfLoadError};
pub use world::{
    DT, JointPositionError, StartError, World, WorldBuildError, check_reach, start_posture,
};
