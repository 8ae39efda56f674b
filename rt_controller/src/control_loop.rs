//! The loop: wake on each `RobotState`, answer with the `JointCommand` of the same tick.
//!
//! Driven purely by the arrival of state, so it cannot tell a lock-step simulator from a
//! robot driver on its own clock.

use std::time::Duration;

use services::clock::{monotonic_ns, since_ns};
use services::process::{BodyError, ProcessContext};
use services::{EpisodeFollower, LatencyHistogram, topics};
use shared_types::NUM_JOINTS;

use crate::joint_hold::JointHold;
use crate::model::{JointVector, RobotModel};
use crate::safety::{SafetyLayer, SafetyLimits, SpindleDuty};

/// Longest sleep between checks for a stop request or the end of the episode.
const WAIT_SLICE: Duration = Duration::from_millis(50);

/// Runs the control loop until the episode ends, a stop is requested, or the robot side is
/// lost (then it returns the error naming it; without commands the robot side brakes).
pub fn run(
    ctx: &mut ProcessContext,
    model: &RobotModel,
    peer_timeout: Duration,
    startup: Duration,
) -> Result<(), BodyError> {
    let p = &ctx.participant;
    let state_rx = p.receiver(&topics::ROBOT_STATE)?;
    // Inputs connected before outputs exist: the robot side starts when it sees our outputs.
    state_rx.connect(startup, &ctx.stop)?;
    let mut cmd_tx = p.sender(&topics::ROBOT_COMMAND)?;
    let mut follower = EpisodeFollower::new(p, &ctx.stop, peer_timeout, startup)?;

    let mut law = JointHold::default();
    // Stop damping bounded by the inertia of the zero posture, where the stretched arm's
    // inertia about the base axis is least.
    let mut safety = SafetyLayer::new(SafetyLimits::from_model(model, &JointVector::zeros()));
    let mut state_hop = LatencyHistogram::new("state->controller");
    let mut compute = LatencyHistogram::new("controller compute");
    // Time between consecutive states: the loop's period as the robot side drives it.
    let mut period = LatencyHistogram::new("controller period");
    let mut last_wake: Option<u64> = None;
    let mut ticks = 0u64;
    let mut last_tick = None;
    let mut out_of_order = 0u64;

    let result: Result<(), BodyError> = loop {
        match state_rx.recv_timeout(WAIT_SLICE) {
            Ok(Some(state)) => {
                state_hop.record_ns(since_ns(state.header.stamp_ns));
                let woke = monotonic_ns();
                if let Some(prev) = last_wake {
                    period.record_ns(woke.saturating_sub(prev));
                }
                last_wake = Some(woke);
                follower.heard();
                let t0 = monotonic_ns();
                let poses = model.link_poses(&JointVector::from(state.q));
                let gravity: [f64; NUM_JOINTS] = model.gravity_torques(&poses).into();
                let tip: [f64; 3] = poses.tip.translation.vector.into();
                let request = law.command(&state, &gravity);
                let cmd = safety.filter(&state, &request, &gravity, &tip, SpindleDuty::Normal);
                compute.record_ns(since_ns(t0));
                if let Err(e) = cmd_tx.send(&cmd) {
                    break Err(e.into());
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

    let r = &mut ctx.report;
    r.count("ticks", ticks);
    r.count("out_of_order_states", out_of_order);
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
    if let Some(fault) = safety.fault() {
        tracing::warn!("safety fault latched: {fault:?}");
    }
    r.latency = vec![state_hop.summary(), compute.summary(), period.summary()];
    result
}
