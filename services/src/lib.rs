//! The bus: service names, typed ports, the lock-step protocol, and what every process of the
//! set needs around them (signals, real-time settings, latency metrics, common flags).
//!
//! All service names live under an instance root, `disasm/<instance>/<topic>`, so two sets on
//! one machine (or tests running in parallel) never see each other's samples. Every topic is a
//! publish-subscribe service paired with an event service of the same name: a [`Sender`]
//! publishes then notifies, a [`Receiver`] drains its samples and sleeps on the event with a
//! bounded wait. Nothing here waits forever.

pub mod bus;
pub mod cli;
pub mod clock;
pub mod follower;
pub mod inject;
pub mod instance;
pub mod lockstep;
pub mod logging;
pub mod machine;
pub mod metrics;
pub mod participant;
pub mod peers;
pub mod process;
pub mod realtime;
pub mod shutdown;
pub mod topics;
pub mod trace;
pub mod watchdog;

pub use bus::{ConnectError, OpenError, Receiver, RecvError, SendError, Sender, TypeInfo};
pub use cli::ProcessArgs;
pub use follower::{EpisodeFollower, FollowError, ROBOT_SIDE_NODE};
pub use instance::{Instance, InstanceNameError};
pub use lockstep::{LockstepError, ReadinessCheck, await_tick, wait_until_ready};
pub use metrics::{LatencyHistogram, LatencySummary, ProcessReport};
pub use participant::{Participant, ParticipantError};
pub use shutdown::ShutdownFlag;
pub use topics::Topic;
pub use watchdog::{PeerLost, PeerWatch};
