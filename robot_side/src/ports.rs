//! The robot side's ports on the bus, the wait for peers before tick 0, and the end of the
//! episode on `sim/control`.
//!
//! The camera ports are apart ([`CameraPorts`]) because in real time they belong to the
//! render thread, which opens them on a node of its own: an iceoryx2 port of the `ipc`
//! service cannot move between threads.

use std::time::{Duration, Instant};

use services::lockstep::{LockstepError, ReadinessCheck, wait_until_ready};
use services::process::BodyError;
use services::{OpenError, Participant, Receiver, SendError, Sender, ShutdownFlag, topics};
use shared_types::{
    CameraId, DepthFrame, Header, JointCommand, PredicateBelief, PrimitiveGoal, RobotState,
    SimControl, SimControlKind, TaskSpec,
};

use crate::episode::EpisodeConfig;

/// Every port a robot side has, lock-step or real time, simulated or not.
pub struct RobotSidePorts {
    /// `robot/state`, every tick, whatever the peers do.
    pub state_tx: Sender<RobotState>,
    /// `robot/command`, the controller's answers: only the one naming the tick counts,
    /// only if it came before the deadline.
    pub cmd_rx: Receiver<JointCommand>,
    /// `perception/belief`: awaited in lock-step, only counted in real time (a robot side
    /// on its own clock never waits for perception).
    pub belief_rx: Receiver<PredicateBelief>,
    /// `sim/control`, the end of the episode.
    pub control_tx: Sender<SimControl>,
    /// `task/spec`, the task, once before tick 0 (history 1: a planner that connects late
    /// still gets it).
    pub task_tx: Sender<TaskSpec>,
    /// `primitive/goal`: the planner is ready once it has a publisher here.
    pub goal_rx: Receiver<PrimitiveGoal>,
}

impl RobotSidePorts {
    /// Opens every port.
    pub fn open(p: &Participant) -> Result<Self, OpenError> {
        Ok(Self {
            state_tx: p.sender(&topics::ROBOT_STATE)?,
            cmd_rx: p.receiver(&topics::ROBOT_COMMAND)?,
            belief_rx: p.receiver(&topics::BELIEF)?,
            control_tx: p.sender(&topics::SIM_CONTROL)?,
            task_tx: p.sender(&topics::TASK)?,
            goal_rx: p.receiver(&topics::PRIMITIVE_GOAL)?,
        })
    }

    /// Waits (bounded by `cfg.startup_timeout`) until every peer of `cfg.peers` has opened
    /// its ports, so nothing of tick 0 is lost: those on these ports and, given `cameras`,
    /// perception's subscription to the wrist camera. Without `cameras` the camera ports'
    /// owner waits for that itself ([`CameraPorts::wait_for_peers`]).
    pub fn wait_for_peers(
        &self,
        cfg: &EpisodeConfig,
        cameras: Option<&CameraPorts>,
        stop: &ShutdownFlag,
    ) -> Result<(), LockstepError> {
        let wants = |peer: &str| cfg.peers.contains(&peer);
        let mut checks = Vec::new();
        if wants("rt_controller") {
            checks.push(ReadinessCheck::subscribed("rt_controller", &self.state_tx));
            checks.push(ReadinessCheck::publishing("rt_controller", &self.cmd_rx));
        }
        if let Some(cameras) = cameras {
            checks.extend(cameras.readiness(cfg));
        }
        if wants("perception") {
            checks.push(ReadinessCheck::publishing("perception", &self.belief_rx));
        }
        if wants("planner") {
            // The planner connects to the beliefs first, then opens the port it dispatches
            // primitives on: once that exists, no belief from tick 0 on is lost to it.
            checks.push(ReadinessCheck::publishing("planner", &self.goal_rx));
        }
        wait_until_ready(&checks, cfg.startup_timeout, stop)
    }

    /// Tells everyone the episode is over after `ticks` (`EpisodeEnd`, or `Shutdown` when
    /// stopped or failed), so nobody waits for us, then stays until the followers have read
    /// it (bounded by the peer timeout). Returns the announcement.
    pub fn announce_end(
        &mut self,
        cfg: &EpisodeConfig,
        ticks: u64,
        kind: SimControlKind,
    ) -> SimControl {
        let end = SimControl {
            header: Header {
                tick: ticks,
                ..Header::default()
            },
            seed: cfg.seed,
            ticks,
            kind: kind.to_raw(),
            reserved: 0,
        };
        match self.control_tx.send(&end) {
            Ok(()) => wait_for_followers_to_leave(&self.control_tx, cfg.peer_timeout),
            Err(e) => tracing::warn!("cannot announce the end of the episode: {e}"),
        }
        end
    }
}

/// The camera ports of a robot side: `camera/wrist` and `camera/global`.
pub struct CameraPorts {
    /// `camera/wrist` and `camera/global`, at camera ticks (history 1, so a subscriber that
    /// connects late still gets the last frame), in [`CameraId`] order.
    pub camera_tx: [Sender<DepthFrame>; 2],
}

impl CameraPorts {
    /// Opens both camera ports on `p`.
    pub fn open(p: &Participant) -> Result<Self, OpenError> {
        Ok(Self {
            camera_tx: [
                p.sender(&topics::CAMERA_WRIST)?,
                p.sender(&topics::CAMERA_GLOBAL)?,
            ],
        })
    }

    /// What the start waits for on these ports: perception subscribed to the wrist camera,
    /// when it is a peer of `cfg`.
    pub fn readiness(&self, cfg: &EpisodeConfig) -> Vec<ReadinessCheck<'_>> {
        if cfg.peers.contains(&"perception") {
            vec![ReadinessCheck::subscribed(
                "perception",
                &self.camera_tx[CameraId::Wrist as usize],
            )]
        } else {
            Vec::new()
        }
    }

    /// Waits (bounded by `cfg.startup_timeout`) for what [`CameraPorts::readiness`] names.
    pub fn wait_for_peers(
        &self,
        cfg: &EpisodeConfig,
        stop: &ShutdownFlag,
    ) -> Result<(), LockstepError> {
        wait_until_ready(&self.readiness(cfg), cfg.startup_timeout, stop)
    }

    /// Publishes a frame pair (wrist, then global). Allocation-free.
    pub fn send(&mut self, wrist: &DepthFrame, global: &DepthFrame) -> Result<(), SendError> {
        let [wrist_tx, global_tx] = &mut self.camera_tx;
        wrist_tx.send(wrist)?;
        global_tx.send(global)
    }
}

/// The two depth frames, allocated once per episode.
pub fn frame_buffers() -> Result<(Box<DepthFrame>, Box<DepthFrame>), BodyError> {
    let wrist = DepthFrame::empty(CameraId::Wrist, 0, 0).ok_or("an empty wrist frame")?;
    let global = DepthFrame::empty(CameraId::Global, 0, 0).ok_or("an empty global frame")?;
    Ok((Box::new(wrist), Box::new(global)))
}

/// The announcement lives in our shared memory: stay until every follower has read it and
/// closed its port, or they would find it gone. Bounded by `limit`.
fn wait_for_followers_to_leave(control_tx: &Sender<SimControl>, limit: Duration) {
    let start = Instant::now();
    while control_tx.subscriber_count() > 0 {
        if start.elapsed() >= limit {
            tracing::warn!(
                "{} follower(s) still on '{}' {} ms after the end of the episode",
                control_tx.subscriber_count(),
                control_tx.service(),
                limit.as_millis()
            );
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
