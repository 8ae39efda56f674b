//! What every process that follows the robot side's clock does while it waits: notice a stop
//! request, the end of the episode, or the loss of the robot side.

use std::time::{Duration, Instant};

use shared_types::{SimControl, SimControlKind};

use crate::bus::{OpenError, Receiver, RecvError};
use crate::participant::Participant;
use crate::shutdown::ShutdownFlag;
use crate::topics;
use crate::watchdog::{PeerLost, PeerWatch};

/// The node name of the robot side, whichever process it is (the simulator, the model
/// driver, a hardware driver): every process that follows its clock watches this node, so
/// none of them needs to know which robot side it follows.
pub const ROBOT_SIDE_NODE: &str = "robot";

/// Why a follower stopped waiting.
#[derive(Debug, thiserror::Error)]
pub enum FollowError {
    /// The robot side is gone.
    #[error(transparent)]
    PeerLost(#[from] PeerLost),
    /// The control channel failed.
    #[error(transparent)]
    Recv(#[from] RecvError),
}

/// Follows the episode announced on `sim/control` and watches the robot side (node
/// [`ROBOT_SIDE_NODE`]).
pub struct EpisodeFollower {
    control_rx: Receiver<SimControl>,
    watch: PeerWatch,
    stop: ShutdownFlag,
}

impl EpisodeFollower {
    /// Opens `sim/control` and starts watching the robot side.
    pub fn new(
        participant: &Participant,
        stop: &ShutdownFlag,
        peer_timeout: Duration,
        startup: Duration,
    ) -> Result<Self, OpenError> {
        Ok(Self {
            control_rx: participant.receiver(&topics::SIM_CONTROL)?,
            watch: PeerWatch::new(
                ROBOT_SIDE_NODE,
                participant.instance(),
                peer_timeout,
                startup,
            ),
            stop: stop.clone(),
        })
    }

    /// A message from the robot side arrived.
    pub fn heard(&mut self) {
        self.watch.heard(Instant::now());
    }

    /// Call after a wait that brought nothing. `Ok(true)`: keep waiting; `Ok(false)`: the
    /// episode ended or a stop was requested; `Err`: the robot side is lost.
    pub fn keep_waiting(&mut self) -> Result<bool, FollowError> {
        if self.stop.is_requested() {
            return Ok(false);
        }
        while let Some(ctrl) = self.control_rx.try_recv()? {
            match ctrl.kind() {
                Ok(SimControlKind::EpisodeEnd | SimControlKind::Shutdown) => return Ok(false),
                Err(e) => tracing::warn!("ignoring sim/control message: {e}"),
            }
        }
        self.watch.check()?;
        Ok(true)
    }
}
