//! The loop: wake on each `RobotState`, answer with the `JointCommand` of the same tick.
//!
//! Driven purely by the arrival of state, so it cannot tell a lock-step simulator from a
//! robot driver on its own clock. A loop that fell behind a robot side on its own clock finds
//! several states waiting: it answers only the newest (a command for a tick that is already
//! past helps nobody), counts the others (`skipped_states`), and tells the safety layer how
//! many of them repeated an old tick, so its stale-stream limits count every state the robot
//! side sent. In lock-step only one state is ever waiting. Each tick it also takes the newest
//! belief from perception and at most one new primitive goal, and publishes the goal's
//! feedback and result before the command, so a robot side that holds its next tick for the
//! planner (lock-step) sees the result when the command arrives.

use std::time::Duration;

use services::clock::{monotonic_ns, since_ns};
use services::process::{BodyError, ProcessContext};
use services::trace::{Hop, Phase};
use services::{EpisodeFollower, LatencyHistogram, topics};

use crate::controller::Controller;
use robot_model::RobotModel;

/// Longest sleep between checks for a stop request or the end of the episode.
const WAIT_SLICE: Duration = Duration::from_millis(50);
/// A command sent later than this after its state was published misses a 1 kHz robot
/// side's deadline, ns.
const DEADLINE_NS: u64 = 1_000_000;

/// Hands every belief waiting on the bus to the controller (the newest wins).
fn take_beliefs(
    rx: &services::Receiver<shared_types::PredicateBelief>,
    controller: &mut Controller,
) -> Result<(), services::RecvError> {
    while let Some(b) = rx.try_recv()? {
        controller.observe(&b);
    }
    Ok(())
}

/// The states waiting behind `first` (the oldest, already taken): the newest of them all,
/// how many were skipped for it, and how many of those skipped did not advance the tick past
/// `answered` (the last tick answered) or a state before them.
fn newest_state(
    rx: &services::Receiver<shared_types::RobotState>,
    first: shared_types::RobotState,
    answered: Option<u64>,
) -> Result<(shared_types::RobotState, u64, u32), services::RecvError> {
    let (mut newest, mut skipped, mut stale) = (first, 0u64, 0u32);
    let mut seen = answered;
    while let Some(next) = rx.try_recv()? {
        let tick = newest.header.tick;
        if seen.is_some_and(|t| tick <= t) {
            stale = stale.saturating_add(1);
        }
        seen = Some(seen.map_or(tick, |t| t.max(tick)));
        skipped += 1;
        newest = next;
    }
    Ok((newest, skipped, stale))
}

/// Runs the control loop until the episode ends, a stop is requested, or the robot side is
/// lost (then it returns the error naming it; without commands the robot side brakes).
pub fn run(
    ctx: &mut ProcessContext,
    model: &RobotModel,
    arm: shared_types::ArmId,
    peer_timeout: Duration,
    startup: Duration,
    inject: Option<services::inject::Injection>,
) -> Result<(), BodyError> {
    let effort: [f64; shared_types::NUM_JOINTS] = model.limits().effort.into();
    let p = &ctx.participant;
    // Goals and beliefs may come later (or never, without a planner): not waited for.
    let goal_rx = p.receiver(&topics::PRIMITIVE_GOAL)?;
    let belief_rx = p.receiver(&topics::BELIEF)?;
    let mut feedback_tx = p.sender(&topics::PRIMITIVE_FEEDBACK)?;
    let mut result_tx = p.sender(&topics::PRIMITIVE_RESULT)?;
    let state_rx = p.receiver(&topics::ROBOT_STATE)?;
    // Inputs connected before outputs exist: the robot side starts when it sees our outputs.
    state_rx.connect(startup, &ctx.stop)?;
    let mut cmd_tx = p.sender(&topics::ROBOT_COMMAND)?;
    let mut follower = EpisodeFollower::new(p, &ctx.stop, peer_timeout, startup)?;

    let mut controller = Controller::new(model.clone());
    let mut state_hop = LatencyHistogram::new("state->controller");
    let mut compute = LatencyHistogram::new("controller compute");
    // Time between consecutive states: the loop's period as the robot side drives it.
    let mut period = LatencyHistogram::new("controller period");
    let mut last_wake: Option<u64> = None;
    let mut ticks = 0u64;
    let mut last_tick = None;
    let mut out_of_order = 0u64;
    let mut skipped_states = 0u64;
    let (mut goals, mut results) = (0u64, 0u64);
    let mut deadline_misses = 0u64;
    let mut goal_hash = services::metrics::StreamHash::default();
    let mut waiting_goal: Option<shared_types::PrimitiveGoal> = None;
    // Spans of each tick (wait for the state, compute, publish), kept until the exit.
    let mut trace = ctx.trace.thread("control loop");
    let mut wait_start = trace.now();

    let result: Result<(), BodyError> = loop {
        match state_rx.recv_timeout(WAIT_SLICE) {
            Ok(Some(first)) => {
                let state = match newest_state(&state_rx, first, last_tick) {
                    Ok((newest, skipped, stale)) => {
                        skipped_states += skipped;
                        controller.skipped_stale(stale);
                        newest
                    }
                    Err(e) => break Err(e.into()),
                };
                // Another arm than the one modelled: no command, the robot side brakes.
                if let Err(e) = arm.check(&state.arm) {
                    break Err(e.into());
                }
                let woke = monotonic_ns();
                state_hop.record_ns(woke.saturating_sub(state.header.stamp_ns));
                let tick = state.header.tick;
                trace.hop(Hop::StateToController, tick, state.header.stamp_ns, woke);
                trace.span(Phase::WaitState, tick, wait_start, woke);
                if let Some(prev) = last_wake {
                    period.record_ns(woke.saturating_sub(prev));
                }
                last_wake = Some(woke);
                follower.heard();
                let t0 = monotonic_ns();
                if let Err(e) = take_beliefs(&belief_rx, &mut controller) {
                    break Err(e.into());
                }
                if waiting_goal.is_none() {
                    match goal_rx.try_recv() {
                        Ok(g) => waiting_goal = g,
                        Err(e) => break Err(e.into()),
                    }
                }
                // A goal starts on the tick it names, not on whichever tick it arrived by.
                let goal = waiting_goal.take_if(|g| g.header.tick <= state.header.tick);
                if let Some(g) = &goal {
                    tracing::debug!(goal = g.goal_id, tick = state.header.tick, "goal arrived");
                    goals += 1;
                    // When each goal started: equal hashes, equal dispatch of equal runs.
                    goal_hash.add_u64(g.goal_id);
                    goal_hash.add_u64(state.header.tick);
                }
                let out = controller.tick(&state, goal.as_ref());
                let computed = monotonic_ns();
                compute.record_ns(computed.saturating_sub(t0));
                trace.span(Phase::Control, tick, woke, computed);
                let mut sent = Ok(());
                for r in out.results.iter().flatten() {
                    results += 1;
                    sent = sent.and_then(|()| result_tx.send(r));
                }
                if let Err(e) = sent {
                    break Err(e.into());
                }
                if let Some(f) = &out.feedback
                    && let Err(e) = feedback_tx.send(f)
                {
                    break Err(e.into());
                }
                let command = crate::inject::corrupt(out.command, inject, &effort);
                if let Err(e) = cmd_tx.send(&command) {
                    break Err(e.into());
                }
                let published = trace.now();
                trace.span(Phase::PublishCommand, tick, computed, published);
                trace.span(Phase::Tick, tick, wait_start, published);
                wait_start = published;
                // From the state's publication to our command's: what the robot side waited.
                if since_ns(state.header.stamp_ns) > DEADLINE_NS {
                    deadline_misses += 1;
                }
                if last_tick.is_some_and(|t| state.header.tick <= t) {
                    out_of_order += 1;
                }
                last_tick = Some(state.header.tick);
                ticks += 1;
            }
            Ok(None) => match follower.keep_waiting() {
                Ok(true) => {}
                Ok(false) => break Ok(()),
                Err(e) => break Err(e.into()),
            },
            Err(e) => break Err(e.into()),
        }
    };

    ctx.trace.keep(trace);
    let r = &mut ctx.report;
    r.count("ticks", ticks);
    r.count("out_of_order_states", out_of_order);
    r.count("skipped_states", skipped_states);
    r.count("deadline_misses", deadline_misses);
    r.count("goals", goals);
    r.count("refused_beliefs", controller.refused_beliefs());
    r.count("goal_hash", goal_hash.value());
    r.count("results", results);
    let safety = controller.safety();
    let n = safety.interventions();
    r.count("safety_torque_clamped", n.torque_clamped);
    r.count("safety_rate_limited", n.torque_rate_limited);
    r.count("safety_velocity_limited", n.velocity_limited);
    r.count(
        "safety_spindle_clamped",
        n.spindle_clamped + n.spindle_mode_refused,
    );
    r.count("safety_stale_holds", n.stale_holds);
    r.count("safety_stopped_ticks", n.stopped_ticks);
    r.count("safety_faults", n.faults);
    r.count("safety_feed_mismatches", n.feed_mismatches);
    // How close the unscrews came to the feed tolerances, micrometres.
    let peak = safety.feed_mismatch_peak();
    r.count("feed_ahead_peak_um", (peak.ahead_m * 1e6).round() as u64);
    r.count("feed_behind_peak_um", (peak.behind_m * 1e6).round() as u64);
    if let Some(fault) = safety.fault() {
        tracing::warn!("safety fault latched: {fault:?}");
    }
    r.latency = vec![state_hop.summary(), compute.summary(), period.summary()];
    result
}
