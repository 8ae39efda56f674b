//! `robot_driver`: a robot side without a simulator, and the place a hardware driver starts
//! from.
//!
//! It integrates the URDF's rigid-body dynamics (the controller's own model:
//! [`robot_model::RobotModel`]) on its own 1 kHz clock, with an unloaded nutrunner
//! spindle, and renders depth frames of a flat background plane, all described by a cell file
//! ([`cell`]). The bus side, the clock, deadlines, hold, brake, refusal and saturation are the
//! shared real-time loop's ([`robot_side::realtime`]), as they would be in a driver for a real
//! arm: [`driver::ModelDriver`] implements only [`robot_side::RobotHardware`]. The README
//! next to this crate walks through writing a real driver from it.

pub mod arm;
pub mod cell;
pub mod depth;
pub mod driver;
pub mod spindle;

pub use cell::{Cell, CellError};
pub use driver::{DriverError, ModelDriver, PlaneCameras, WristPose};
