//! The robot side of the bus in code: what every process that owns the arm and the nutrunner
//! (the simulator with `--realtime`, the model driver, a driver for a real arm) does the same
//! way, so that the controller, perception and the planner cannot tell them apart.
//!
//! An implementation provides a [`RobotHardware`]: apply a command, brake, step one tick,
//! measure, snapshot what the cameras need at a camera tick; and its cameras as a
//! [`CameraRenderer`], which renders those snapshots on a thread of its own ([`render`]).
//! [`realtime::run`] does the rest, as the contract
//! (`docs/robot_side_contract.md`) asks: it paces 1 kHz absolute deadlines ([`Pacer`]),
//! applies only the command of the tick it names and only if it came before the deadline,
//! refuses non-finite commands and saturates torques above the drive limits
//! ([`command_check`]), holds the last command and brakes after
//! [`BRAKE_AFTER_MISSES`] consecutive misses ([`CommandWatch`]), publishes the state of every
//! tick with its status bits, the camera frames and the task, and announces the end of the
//! episode on `sim/control`. Keeping all of that in one place means a new driver cannot get
//! one of those duties subtly different; the conformance suite in the `tests` crate checks
//! them over the bus against each implementation.

pub mod command_check;
pub mod command_watch;
pub mod episode;
pub mod fault;
pub mod hardware;
pub mod pacer;
pub mod ports;
pub mod realtime;
pub mod render;

pub use command_check::{Checked, Refusal};
pub use command_watch::{Action, BRAKE_AFTER_MISSES, CommandWatch};
pub use episode::{EpisodeArgs, EpisodeConfig, KNOWN_PEERS};
pub use fault::{Faults, InjectedFault};
pub use hardware::RobotHardware;
pub use pacer::Pacer;
pub use ports::{CameraPorts, RobotSidePorts};
pub use render::{CameraRenderer, RenderError, RenderThread};
