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
//!
//! The loop runs over a [`Plant`]: the simulated world, or a recording played back. Every
//! message it sends or receives is shown to a [`BusTap`], which writes a recording
//! (`sim --record`) or checks a replay against one (`sim --replay`).

use std::time::{Duration, Instant};

use recording::{BusTap, RecordWriter, RecordedTopic, frame_bytes, message_bytes};
use robot_side::EpisodeConfig;
use robot_side::ports::{CameraPorts, RobotSidePorts, frame_buffers};
use services::clock::monotonic_ns;
use services::inject::InjectKind;
use services::lockstep::{LockstepError, await_tick};
use services::metrics::StreamHash;
use services::process::{BodyError, ProcessContext};
use services::trace::{Hop, Phase, ThreadTrace};
use services::{LatencyHistogram, OpenError, ProcessReport, Receiver, Sender, topics};
use shared_types::{
    CameraId, CoarseBolts, DepthFrame, GroundTruthSample, JointCommand, PlanState, PlannerStatus,
    PrimitiveFeedback, PrimitiveGoal, PrimitiveResult, RobotState, SimControlKind, SurveyRequest,
    TaskSpec,
};

use crate::world::World;

/// The simulator's ports on the bus: the robot side's, and what only a simulator has.
pub struct SimPorts {
    /// Every port a robot side has but the cameras.
    pub robot: RobotSidePorts,
    /// `camera/wrist` and `camera/global`: lock-step renders on its one thread.
    pub cameras: CameraPorts,
    /// `truth/state`, ground truth at camera ticks (evaluation only).
    pub truth_tx: Sender<GroundTruthSample>,
    /// `primitive/result`, the controller's results (the lock-step barrier's trigger).
    pub result_rx: Receiver<PrimitiveResult>,
    /// `primitive/feedback`, the controller's progress reports (recorded, not waited for).
    pub feedback_rx: Receiver<PrimitiveFeedback>,
    /// `planner/status`, the planner's last answer.
    pub status_rx: Receiver<PlannerStatus>,
    /// `perception/survey`, the planner's survey requests (recorded, not waited for).
    pub survey_rx: Receiver<SurveyRequest>,
    /// `perception/bolts`, perception's survey answers (recorded, not waited for).
    pub bolts_rx: Receiver<CoarseBolts>,
}

impl SimPorts {
    /// Opens every port of the simulator.
    pub fn open(ctx: &ProcessContext) -> Result<Self, OpenError> {
        let p = &ctx.participant;
        Ok(Self {
            robot: RobotSidePorts::open(p)?,
            cameras: CameraPorts::open(p)?,
            truth_tx: p.sender(&topics::TRUTH_STATE)?,
            result_rx: p.receiver(&topics::PRIMITIVE_RESULT)?,
            feedback_rx: p.receiver(&topics::PRIMITIVE_FEEDBACK)?,
            status_rx: p.receiver(&topics::PLANNER_STATUS)?,
            survey_rx: p.receiver(&topics::SURVEY_REQUEST)?,
            bolts_rx: p.receiver(&topics::COARSE_BOLTS)?,
        })
    }
}

/// The world's side of every report, lock-step or real-time: sim time and the verdict.
pub fn report_verdict(r: &mut ProcessReport, world: &World) {
    r.count("sim_time_ms", world.tick());
    let verdict = world.verdict();
    r.count("bolts_out", verdict.bolts_out.len() as u64);
    r.count("arm_pack_contacts", verdict.arm_pack_contact_ticks);
    // The world's own view of the limits, whatever the controller or a robot side says.
    r.count(
        "insert_limit_exceeded",
        u64::from(verdict.insert_limit_exceeded),
    );
    r.count(
        "peak_fastening_torque_mnm",
        (verdict.peak_fastening_torque_nm * 1e3).round() as u64,
    );
    r.count("world_refused_commands", verdict.refused_commands);
    r.count(
        "world_saturated_ticks",
        verdict.joint_torque_limit_ticks.iter().sum(),
    );
}

/// What the lock-step loop drives: the simulated [`World`], or a recorded robot side played
/// back ([`crate::playback`]). The loop, its waits and its order are the same for both, so a
/// replay puts the set through the very protocol the recording saw.
pub trait Plant {
    /// The task, announced before tick 0.
    fn task_spec(&mut self) -> Result<TaskSpec, BodyError>;
    /// The robot's state at `tick`.
    fn measure(&mut self, tick: u64) -> Result<RobotState, BodyError>;
    /// The frame `camera` takes at this (camera) tick.
    fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) -> Result<(), BodyError>;
    /// The ground truth at this camera tick.
    fn truth_sample(&mut self, out: &mut GroundTruthSample) -> Result<(), BodyError>;
    /// The controller's command for this tick.
    fn apply(&mut self, cmd: &JointCommand);
    /// One tick on.
    fn step(&mut self);
}

impl Plant for World {
    fn task_spec(&mut self) -> Result<TaskSpec, BodyError> {
        Ok(World::task_spec(self))
    }
    fn measure(&mut self, tick: u64) -> Result<RobotState, BodyError> {
        Ok(World::measure(self, tick))
    }
    fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) -> Result<(), BodyError> {
        World::render(self, camera, frame);
        Ok(())
    }
    fn truth_sample(&mut self, out: &mut GroundTruthSample) -> Result<(), BodyError> {
        World::truth_sample(self, out);
        Ok(())
    }
    fn apply(&mut self, cmd: &JointCommand) {
        World::apply(self, cmd);
    }
    fn step(&mut self) {
        World::step(self);
    }
}

/// Runs one lock-step episode of `world` and fills the process report.
pub fn run_episode(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    world: &mut World,
) -> Result<(), BodyError> {
    let result = run_lockstep(ctx, cfg, world, &mut ());
    report_verdict(&mut ctx.report, world);
    result
}

/// [`run_episode`], and every message it sends or receives written to `recorder`.
pub fn run_recorded_episode(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    world: &mut World,
    mut recorder: RecordWriter,
) -> Result<(), BodyError> {
    let result = run_lockstep(ctx, cfg, world, &mut recorder);
    report_verdict(&mut ctx.report, world);
    let written = recorder.finish()?;
    tracing::info!(
        records = written.records,
        bytes = written.bytes,
        "recording written"
    );
    ctx.report.count("recorded_messages", written.records);
    ctx.report.count("recorded_bytes", written.bytes);
    result
}

/// The lock-step loop over any [`Plant`], every message shown to `tap`; fills the report's
/// protocol counters and latencies (`ticks`, `frames`, hashes, round trips).
pub fn run_lockstep<P: Plant, T: BusTap>(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    plant: &mut P,
    tap: &mut T,
) -> Result<(), BodyError> {
    let mut ports = SimPorts::open(ctx)?;
    ports
        .robot
        .wait_for_peers(cfg, Some(&ports.cameras), &ctx.stop)?;
    tracing::info!(ticks = cfg.ticks, peers = ?cfg.peers, "peers ready, starting lock-step");
    let wants = |peer: &str| cfg.peers.contains(&peer);
    let SimPorts {
        robot:
            RobotSidePorts {
                state_tx,
                cmd_rx,
                belief_rx,
                task_tx,
                goal_rx,
                ..
            },
        cameras: CameraPorts {
            camera_tx: [wrist_tx, global_tx],
        },
        truth_tx,
        result_rx,
        feedback_rx,
        status_rx,
        survey_rx,
        bolts_rx,
    } = &mut ports;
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
    // Spans of every tick's phases, kept until the episode is over.
    let mut trace = ctx.trace.thread("lock-step");

    let result: Result<(), BodyError> = (|| {
        let task = plant.task_spec()?;
        task_tx.send(&task)?;
        tap.tap(RecordedTopic::Task, message_bytes(&task));
        let inject = cfg.inject;
        for tick in 0..cfg.ticks {
            let tick_start = trace.now();
            let mut state = plant.measure(tick)?;
            if inject.is_some_and(|i| i.fires(InjectKind::NanState, tick)) {
                tracing::warn!(
                    "injected nan-state: the state of tick {tick} has a NaN joint angle"
                );
                state.q[0] = f64::NAN;
            }
            hash_state(&mut state_hash, &state);
            let sent_at = monotonic_ns();
            state_tx.send(&state)?;
            tap.tap(RecordedTopic::State, message_bytes(&state));
            let mut mark = trace.now();
            trace.span(Phase::PublishState, tick, tick_start, mark);
            let camera_tick = tick % cfg.camera_period_ticks == 0
                && !inject.is_some_and(|i| i.active(InjectKind::CameraStops, tick));
            if camera_tick {
                plant.render(CameraId::Wrist, &mut wrist_frame)?;
                plant.render(CameraId::Global, &mut global_frame)?;
                wrist_tx.send(&wrist_frame)?;
                global_tx.send(&global_frame)?;
                plant.truth_sample(&mut truth)?;
                truth_tx.send(&truth)?;
                tap.tap(RecordedTopic::Wrist, frame_bytes(&wrist_frame));
                tap.tap(RecordedTopic::Global, frame_bytes(&global_frame));
                tap.tap(RecordedTopic::Truth, message_bytes(&truth));
                frames += 1;
                mark = phase_end(&mut trace, Phase::Render, tick, mark);
            }
            if wants("rt_controller") {
                let cmd = await_tick(cmd_rx, tick, "rt_controller", cfg.peer_timeout, &ctx.stop)?;
                let got = monotonic_ns();
                if camera_tick {
                    camera_round_trip.record_ns(got.saturating_sub(sent_at));
                } else {
                    cmd_hop.record_ns(got.saturating_sub(cmd.header.stamp_ns));
                    round_trip.record_ns(got.saturating_sub(sent_at));
                }
                trace.hop(Hop::CommandToSim, tick, cmd.header.stamp_ns, got);
                trace.span(Phase::WaitCommand, tick, mark, got);
                mark = got;
                command_hash.add_f64s(&cmd.tau);
                command_hash.add_f64s(&[cmd.spindle_setpoint]);
                command_hash.add_u64(u64::from(cmd.spindle_mode));
                // Feedback goes out before the command of its tick, like results.
                while let Some(f) = feedback_rx.try_recv()? {
                    tap.tap(RecordedTopic::Feedback, message_bytes(&f));
                }
                tap.tap(RecordedTopic::Command, message_bytes(&cmd));
                plant.apply(&cmd);
            }
            if camera_tick && wants("perception") {
                let belief =
                    await_tick(belief_rx, tick, "perception", cfg.peer_timeout, &ctx.stop)?;
                let got = monotonic_ns();
                tap.tap(RecordedTopic::Belief, message_bytes(&belief));
                belief_round_trip.record_ns(got.saturating_sub(sent_at));
                trace.hop(Hop::BeliefToSim, tick, belief.header.stamp_ns, got);
                trace.span(Phase::WaitBelief, tick, mark, got);
                mark = got;
                beliefs += 1;
            }
            if wants("planner") {
                // The survey's messages are only recorded: the planner waits for the answer.
                while let Some(m) = survey_rx.try_recv()? {
                    tap.tap(RecordedTopic::Survey, message_bytes(&m));
                }
                while let Some(m) = bolts_rx.try_recv()? {
                    tap.tap(RecordedTopic::Bolts, message_bytes(&m));
                }
                // Results go out before the command of their tick: all of tick k are here.
                while let Some(r) = result_rx.try_recv()? {
                    tap.tap(RecordedTopic::Result, message_bytes(&r));
                    owed = true;
                }
                if owed {
                    let answer = await_planner(
                        goal_rx,
                        status_rx,
                        &mut last_goal,
                        tick,
                        cfg.planner_timeout,
                        &ctx.stop,
                        tap,
                    )?;
                    owed = false;
                    answers += 1;
                    mark = phase_end(&mut trace, Phase::WaitPlanner, tick, mark);
                    if let PlannerAnswer::Finished(state) = answer {
                        plant.step();
                        ticks += 1;
                        finished = Some(state);
                        let end = phase_end(&mut trace, Phase::Step, tick, mark);
                        trace.span(Phase::Tick, tick, tick_start, end);
                        break;
                    }
                } else {
                    while let Some(g) = goal_rx.try_recv()? {
                        tap.tap(RecordedTopic::Goal, message_bytes(&g));
                        last_goal = last_goal.max(g.goal_id);
                    }
                }
            }
            plant.step();
            ticks += 1;
            let end = phase_end(&mut trace, Phase::Step, tick, mark);
            trace.span(Phase::Tick, tick, tick_start, end);
        }
        Ok(())
    })();
    ctx.trace.keep(trace);
    if let Some(state) = finished {
        tracing::info!(?state, ticks, "the planner finished the episode");
    }
    while let Ok(Some(m)) = survey_rx.try_recv() {
        tap.tap(RecordedTopic::Survey, message_bytes(&m));
    }
    while let Ok(Some(m)) = bolts_rx.try_recv() {
        tap.tap(RecordedTopic::Bolts, message_bytes(&m));
    }

    let end = if result.is_err() {
        SimControlKind::Shutdown
    } else {
        SimControlKind::EpisodeEnd
    };
    let announced = ports.robot.announce_end(cfg, ticks, end);
    tap.tap(RecordedTopic::Control, message_bytes(&announced));
    let r = &mut ctx.report;
    r.count("ticks", ticks);
    r.count("frames", frames);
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
    result
}

/// Ends a span of `phase` that began at `start`, now; returns now (0 when not tracing).
fn phase_end(trace: &mut ThreadTrace, phase: Phase, tick: u64, start: u64) -> u64 {
    let now = trace.now();
    trace.span(phase, tick, start, now);
    now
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
    tap: &mut impl BusTap,
) -> Result<PlannerAnswer, LockstepError> {
    let deadline = Instant::now() + timeout;
    loop {
        while let Some(g) = goal_rx.try_recv()? {
            tap.tap(RecordedTopic::Goal, message_bytes(&g));
            if g.goal_id > *last_goal {
                *last_goal = g.goal_id;
                return Ok(PlannerAnswer::Goal);
            }
        }
        while let Some(st) = status_rx.try_recv()? {
            tap.tap(RecordedTopic::Status, message_bytes(&st));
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
