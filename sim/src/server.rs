//! The lock-step server: the simulator owns time and steps it only when every peer answered.
//!
//! Tick k: measure, publish `RobotState{k}` (and at camera ticks the depth frames of k), wait
//! for `JointCommand{k}` (and `PredicateBelief{k}`), apply the command, step 1 ms. Camera
//! ticks also publish the ground truth on `truth/state`, which nobody waits for. The waits
//! are bounded; a peer that does not answer is named and the episode ends with an error
//! instead of hanging. After the last tick an `EpisodeEnd` goes out on `sim/control`.
//!
//! With a planner in the set, the task goes out on `task/spec` before tick 0, and the planner
//! is a barrier too: after the belief of tick 0, and after every tick on which the controller
//! reported a primitive's result, the next tick waits for the planner's answer (a new goal,
//! or a `Done`/`Failed` status, which ends the episode). Thinking costs no sim time, so the
//! episode is the same however long the planner takes.

use std::time::{Duration, Instant};

use services::clock::{monotonic_ns, since_ns};
use services::lockstep::{LockstepError, ReadinessCheck, await_tick, wait_until_ready};
use services::metrics::StreamHash;
use services::process::{BodyError, ProcessContext};
use services::{LatencyHistogram, OpenError, Receiver, Sender, topics};
use shared_types::{
    CameraId, DepthFrame, GroundTruthSample, Header, JointCommand, PlanState, PlannerStatus,
    PredicateBelief, PrimitiveGoal, PrimitiveResult, RobotState, SimControl, SimControlKind,
    TaskSpec,
};

use crate::world::World;

/// The peers a lock-step episode can wait for.
pub const KNOWN_PEERS: [&str; 3] = ["rt_controller", "perception", "planner"];

/// What one episode is: its length, its camera rate, whom to wait for.
#[derive(Debug, Clone)]
pub struct EpisodeConfig {
    /// Ticks to step (1 tick = 1 ms of sim time).
    pub ticks: u64,
    /// A camera frame every this many ticks (33 = 30 Hz).
    pub camera_period_ticks: u64,
    /// Seed of the episode, announced with `EpisodeEnd`.
    pub seed: u64,
    /// Peers that must be up before tick 0 (a subset of [`KNOWN_PEERS`]).
    pub peers: Vec<&'static str>,
    /// Bound on each wait for a peer's answer.
    pub peer_timeout: Duration,
    /// Bound on the wait for peers before tick 0.
    pub startup_timeout: Duration,
}

/// The simulator's ports on the bus, opened once per episode.
pub struct SimPorts {
    /// `robot/state`, every tick.
    pub state_tx: Sender<RobotState>,
    /// `robot/command`, the controller's answers.
    pub cmd_rx: Receiver<JointCommand>,
    /// `camera/wrist`.
    pub wrist_tx: Sender<DepthFrame>,
    /// `camera/global`.
    pub global_tx: Sender<DepthFrame>,
    /// `perception/belief`.
    pub belief_rx: Receiver<PredicateBelief>,
    /// `sim/control`, the end of the episode.
    pub control_tx: Sender<SimControl>,
    /// `truth/state`, ground truth at camera ticks (evaluation only).
    pub truth_tx: Sender<GroundTruthSample>,
    /// `task/spec`, the task, once at the start.
    pub task_tx: Sender<TaskSpec>,
    /// `primitive/result`, the controller's results (the barrier's trigger).
    pub result_rx: Receiver<PrimitiveResult>,
    /// `primitive/goal`, the planner's answers (the controller executes them).
    pub goal_rx: Receiver<PrimitiveGoal>,
    /// `planner/status`, the planner's last answer.
    pub status_rx: Receiver<PlannerStatus>,
}

impl SimPorts {
    /// Opens every port of the simulator.
    pub fn open(ctx: &ProcessContext) -> Result<Self, OpenError> {
        let p = &ctx.participant;
        Ok(Self {
            state_tx: p.sender(&topics::ROBOT_STATE)?,
            cmd_rx: p.receiver(&topics::ROBOT_COMMAND)?,
            wrist_tx: p.sender(&topics::CAMERA_WRIST)?,
            global_tx: p.sender(&topics::CAMERA_GLOBAL)?,
            belief_rx: p.receiver(&topics::BELIEF)?,
            control_tx: p.sender(&topics::SIM_CONTROL)?,
            truth_tx: p.sender(&topics::TRUTH_STATE)?,
            task_tx: p.sender(&topics::TASK)?,
            result_rx: p.receiver(&topics::PRIMITIVE_RESULT)?,
            goal_rx: p.receiver(&topics::PRIMITIVE_GOAL)?,
            status_rx: p.receiver(&topics::PLANNER_STATUS)?,
        })
    }

    /// Waits (bounded by `cfg.startup_timeout`) until every peer of `cfg.peers` has opened
    /// its ports, so nothing of tick 0 is lost.
    pub fn wait_for_peers(
        &self,
        ctx: &ProcessContext,
        cfg: &EpisodeConfig,
    ) -> Result<(), BodyError> {
        let wants = |peer: &str| cfg.peers.contains(&peer);
        let mut checks = Vec::new();
        if wants("rt_controller") {
            checks.push(ReadinessCheck::subscribed("rt_controller", &self.state_tx));
            checks.push(ReadinessCheck::publishing("rt_controller", &self.cmd_rx));
        }
        if wants("perception") {
            checks.push(ReadinessCheck::subscribed("perception", &self.wrist_tx));
            checks.push(ReadinessCheck::publishing("perception", &self.belief_rx));
        }
        if wants("planner") {
            // The planner connects to the beliefs first, then opens the port it dispatches
            // primitives on: once that exists, no belief from tick 0 on is lost to it.
            checks.push(ReadinessCheck::publishing("planner", &self.goal_rx));
        }
        wait_until_ready(&checks, cfg.startup_timeout, &ctx.stop)?;
        Ok(())
    }

    /// Tells everyone the episode is over after `ticks` (as a shutdown when it `failed`), so
    /// nobody waits for us, then stays until the followers have read it (bounded).
    pub fn announce_end(&mut self, cfg: &EpisodeConfig, ticks: u64, failed: bool) {
        let kind = if failed {
            SimControlKind::Shutdown
        } else {
            SimControlKind::EpisodeEnd
        };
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
    }
}

/// The two depth frames, allocated once per episode.
pub fn frame_buffers() -> Result<(Box<DepthFrame>, Box<DepthFrame>), BodyError> {
    let wrist = DepthFrame::empty(CameraId::Wrist, 0, 0).ok_or("an empty wrist frame")?;
    let global = DepthFrame::empty(CameraId::Global, 0, 0).ok_or("an empty global frame")?;
    Ok((Box::new(wrist), Box::new(global)))
}

/// Counters every episode reports, lock-step or real-time.
pub fn report_world(ctx: &mut ProcessContext, world: &World, ticks: u64, frames: u64) {
    let r = &mut ctx.report;
    r.count("ticks", ticks);
    r.count("frames", frames);
    r.count("sim_time_ms", ticks);
    let verdict = world.verdict();
    r.count("bolts_out", verdict.bolts_out.len() as u64);
    r.count("arm_pack_contacts", verdict.arm_pack_contact_ticks);
}

/// Runs one lock-step episode of `world` and fills the process report.
pub fn run_episode(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    world: &mut World,
) -> Result<(), BodyError> {
    let mut ports = SimPorts::open(ctx)?;
    ports.wait_for_peers(ctx, cfg)?;
    tracing::info!(ticks = cfg.ticks, peers = ?cfg.peers, "peers ready, starting lock-step");
    let wants = |peer: &str| cfg.peers.contains(&peer);
    let SimPorts {
        state_tx,
        cmd_rx,
        wrist_tx,
        global_tx,
        belief_rx,
        truth_tx,
        task_tx,
        result_rx,
        goal_rx,
        status_rx,
        ..
    } = &mut ports;
    task_tx.send(&world.task_spec())?;
    // The planner owes an answer after the first belief, and after every result.
    let mut owed = wants("planner");
    let mut last_goal = 0u64;
    let mut answers = 0u64;
    let mut finished = None;
    let mut truth = GroundTruthSample::default();

    let (mut wrist_frame, mut global_frame) = frame_buffers()?;

    // Camera ticks render while the controller computes, so their round trip includes the
    // render; they are kept apart so the plain tick shows the transport.
    let mut round_trip = LatencyHistogram::new("tick round trip");
    let mut camera_round_trip = LatencyHistogram::new("camera tick round trip");
    let mut cmd_hop = LatencyHistogram::new("command->sim");
    let mut belief_round_trip = LatencyHistogram::new("frame->belief round trip");
    let mut frames = 0u64;
    let mut beliefs = 0u64;
    let mut ticks = 0u64;
    // The exact bits of every state sent and command applied: equal hashes, equal runs.
    let mut state_hash = StreamHash::default();
    let mut command_hash = StreamHash::default();

    let result: Result<(), LockstepError> = (|| {
        for tick in 0..cfg.ticks {
            let state = world.measure(tick);
            hash_state(&mut state_hash, &state);
            let sent_at = monotonic_ns();
            state_tx.send(&state)?;
            let camera_tick = tick % cfg.camera_period_ticks == 0;
            if camera_tick {
                world.render(CameraId::Wrist, &mut wrist_frame);
                world.render(CameraId::Global, &mut global_frame);
                wrist_tx.send(&wrist_frame)?;
                global_tx.send(&global_frame)?;
                world.truth_sample(&mut truth);
                truth_tx.send(&truth)?;
                frames += 1;
            }
            if wants("rt_controller") {
                let cmd = await_tick(cmd_rx, tick, "rt_controller", cfg.peer_timeout, &ctx.stop)?;
                if camera_tick {
                    camera_round_trip.record_ns(since_ns(sent_at));
                } else {
                    cmd_hop.record_ns(since_ns(cmd.header.stamp_ns));
                    round_trip.record_ns(since_ns(sent_at));
                }
                command_hash.add_f64s(&cmd.tau);
                command_hash.add_f64s(&[cmd.spindle_setpoint]);
                command_hash.add_u64(u64::from(cmd.spindle_mode));
                world.apply(&cmd);
            }
            if camera_tick && wants("perception") {
                await_tick(belief_rx, tick, "perception", cfg.peer_timeout, &ctx.stop)?;
                belief_round_trip.record_ns(since_ns(sent_at));
                beliefs += 1;
            }
            if wants("planner") {
                // Results go out before the command of their tick: all of tick k are here.
                while result_rx.try_recv()?.is_some() {
                    owed = true;
                }
                if owed {
                    let answer = await_planner(
                        goal_rx,
                        status_rx,
                        &mut last_goal,
                        tick,
                        cfg.peer_timeout,
                        &ctx.stop,
                    )?;
                    owed = false;
                    answers += 1;
                    if let PlannerAnswer::Finished(state) = answer {
                        world.step();
                        ticks += 1;
                        finished = Some(state);
                        break;
                    }
                } else {
                    while let Some(g) = goal_rx.try_recv()? {
                        last_goal = last_goal.max(g.goal_id);
                    }
                }
            }
            world.step();
            ticks += 1;
        }
        Ok(())
    })();
    if let Some(state) = finished {
        tracing::info!(?state, ticks, "the planner finished the episode");
    }

    ports.announce_end(cfg, ticks, result.is_err());
    report_world(ctx, world, ticks, frames);
    let r = &mut ctx.report;
    r.count("beliefs_awaited", beliefs);
    r.count("planner_answers", answers);
    r.count(
        "planner_done",
        u64::from(matches!(finished, Some(PlanState::Done))),
    );
    r.count("state_hash", state_hash.value());
    r.count("command_hash", command_hash.value());
    r.latency = vec![
        round_trip.summary(),
        camera_round_trip.summary(),
        cmd_hop.summary(),
        belief_round_trip.summary(),
    ];
    result.map_err(Into::into)
}

/// How the planner answered.
enum PlannerAnswer {
    /// A new goal: the controller starts it next tick.
    Goal,
    /// Done or failed: the episode is over.
    Finished(PlanState),
}

/// Waits (bounded) for the planner's answer: a goal newer than `last_goal`, or a final
/// status. Goals it sent earlier are skipped.
fn await_planner(
    goal_rx: &Receiver<PrimitiveGoal>,
    status_rx: &Receiver<PlannerStatus>,
    last_goal: &mut u64,
    tick: u64,
    timeout: Duration,
    stop: &services::ShutdownFlag,
) -> Result<PlannerAnswer, LockstepError> {
    let deadline = Instant::now() + timeout;
    loop {
        while let Some(g) = goal_rx.try_recv()? {
            if g.goal_id > *last_goal {
                *last_goal = g.goal_id;
                return Ok(PlannerAnswer::Goal);
            }
        }
        while let Some(st) = status_rx.try_recv()? {
            if let Ok(state @ (PlanState::Done | PlanState::Failed)) = st.state() {
                return Ok(PlannerAnswer::Finished(state));
            }
        }
        if stop.is_requested() {
            return Err(LockstepError::Stopped { peer: "planner" });
        }
        let now = Instant::now();
        if now >= deadline {
            return Err(LockstepError::PeerTimeout {
                peer: "planner",
                service: goal_rx.service().to_owned(),
                tick,
                waited_ms: timeout.as_millis() as u64,
            });
        }
        // Goals wake us; a status is seen at the next slice.
        goal_rx.wait_for_wakeup(deadline.min(now + Duration::from_millis(1)))?;
    }
}

/// Folds every measured value of `state` into `hash` (not the header: its stamp is wall time).
fn hash_state(hash: &mut StreamHash, state: &RobotState) {
    hash.add_u64(state.header.tick);
    hash.add_f64s(&state.q);
    hash.add_f64s(&state.qd);
    hash.add_f64s(&state.tau_measured);
    hash.add_f64s(&state.flange_wrench);
    hash.add_f64s(&[
        state.spindle_angle,
        state.spindle_velocity,
        state.spindle_torque,
    ]);
    hash.add_u64(u64::from(state.status));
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
