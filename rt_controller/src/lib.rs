//! The controller process: one `JointCommand` for every `RobotState`, at the robot's rate,
//! and the robot model it computes with.

pub mod control_loop;
pub mod controller;
pub mod impedance;
pub mod model;
pub mod primitives;
pub mod safety;
pub mod trajectory;
