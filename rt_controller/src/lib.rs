//! The controller process: one `JointCommand` for every `RobotState`, at the robot's rate.
//! The arm's kinematics and dynamics come from the `robot_model` crate.

pub mod control_loop;
pub mod controller;
pub mod impedance;
pub mod inject;
pub mod primitives;
pub mod safety;
pub mod trajectory;
