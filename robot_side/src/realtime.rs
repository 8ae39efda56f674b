//! The real-time loop: the robot side paces itself to the wall clock at 1 kHz and never waits
//! for a peer, as a hardware driver must.
//!
//! Wake-up k (an absolute deadline, see [`Pacer`]) closes the window of tick k-1: the newest
//! `JointCommand{k-1}` published before the deadline is checked ([`command_check`]) and
//! applied; a command of another tick is stale and ignored. Without a usable command (none,
//! late, or refused) the last one is held and the miss counted, and after
//! [`BRAKE_AFTER_MISSES`] consecutive misses the hardware brakes until the end (see
//! [`CommandWatch`]). Then the hardware steps 1 ms and `RobotState{k}` goes out with the
//! status bits of what happened; at camera ticks the hardware's snapshot of the scene is
//! handed to the render thread, which renders and publishes both depth frames, stamped k,
//! while the loop goes on ([`crate::render`]). Beliefs are drained and counted but never
//! awaited. The controller cannot tell this from lock-step: it answers each state as it
//! arrives.
//!
//! Besides `overruns` (wake-ups more than a tick late) the report counts
//! `camera_tick_overruns`, the overruns of the wake-up right after a camera tick (the ones
//! rendering on this thread used to cause), `camera_ticks` (snapshots handed over),
//! `frames` (pairs the render thread published) and `dropped_frames` (snapshots overwritten
//! before the render thread took them).
//!
//! However the episode ends, the arm is left braked: the window of the last tick, and of the
//! wake-up that finds a stop requested, closes with the brake instead of a command, and the
//! state that follows (the episode's last) says `BRAKED`; after an error the hardware is
//! braked and stepped once more (where it still steps), and one last braked state is
//! published if the bus still takes it. Only then is the end announced.
//!
//! [`command_check`]: crate::command_check

use std::time::Duration;

use services::LatencyHistogram;
use services::clock::monotonic_ns;
use services::inject::InjectKind;
use services::process::{BodyError, ProcessContext};
use shared_types::{JointCommand, SimControlKind, robot_status};

use crate::command_check::{Checked, check, refusal};
use crate::command_watch::{Action, BRAKE_AFTER_MISSES, CommandWatch};
use crate::episode::EpisodeConfig;
use crate::fault::{Faults, InjectedFault};
use crate::hardware::RobotHardware;
use crate::pacer::Pacer;
use crate::ports::RobotSidePorts;
use crate::render::{CameraRenderer as _, RenderThread};

/// The length of a tick, ns.
pub const TICK_NS: u64 = 1_000_000;

/// How much longer than the peers the render thread may take to be ready: it waits for
/// perception with the same bound, started a moment earlier.
const RENDER_READY_SLACK: Duration = Duration::from_secs(1);

/// What the loop counted besides the [`CommandWatch`].
#[derive(Debug, Default)]
struct Counts {
    ticks: u64,
    camera_ticks: u64,
    dropped_frames: u64,
    beliefs: u64,
    late_commands: u64,
    refused_commands: u64,
    saturated_commands: u64,
    overruns: u64,
    camera_tick_overruns: u64,
    /// Applied commands with a torque above a drive limit or not finite: zero unless the
    /// loop itself is broken (the campaigns check it).
    applied_over_limit: u64,
}

/// The command window of one tick: what arrived for it, and what became of it.
struct Window<'a> {
    watch: &'a mut CommandWatch,
    counts: &'a mut Counts,
    faults: Faults,
}

impl Window<'_> {
    /// Picks the newest command of `tick` stamped before `deadline_ns` from `rx`.
    fn take(
        &mut self,
        rx: &services::Receiver<JointCommand>,
        tick: u64,
        deadline_ns: u64,
        answer: &mut LatencyHistogram,
        sent_at: u64,
    ) -> Result<Option<JointCommand>, BodyError> {
        let mut fresh = None;
        while let Some(cmd) = rx.try_recv()? {
            if cmd.header.tick != tick && !self.faults.has(InjectedFault::AnyTick) {
                self.watch.stale();
            } else if cmd.header.stamp_ns > deadline_ns {
                self.counts.late_commands += 1;
                // Never applied, but a bad one is still counted as refused: the report says
                // what the controller sent, whenever it came.
                if refusal(&cmd).is_some() {
                    self.counts.refused_commands += 1;
                }
            } else {
                answer.record_ns(cmd.header.stamp_ns.saturating_sub(sent_at));
                fresh = Some(cmd);
            }
        }
        Ok(fresh)
    }

    /// Checks `fresh` against `limits`: `(usable command, refused, saturated)`.
    fn check(
        &mut self,
        fresh: Option<JointCommand>,
        limits: &[f64; shared_types::NUM_JOINTS],
    ) -> (Option<JointCommand>, bool, bool) {
        let Some(cmd) = fresh else {
            return (None, false, false);
        };
        if self.faults.has(InjectedFault::AcceptNonFinite) && !cmd.is_finite() {
            return (Some(cmd), false, false);
        }
        match check(&cmd, limits) {
            Checked::Accepted { .. } if self.faults.has(InjectedFault::NoSaturation) => {
                (Some(cmd), false, false)
            }
            Checked::Accepted { cmd, saturated } => {
                self.counts.saturated_commands += u64::from(saturated);
                (Some(cmd), false, saturated)
            }
            Checked::Refused(reason) => {
                self.counts.refused_commands += 1;
                tracing::debug!(tick = cmd.header.tick, ?reason, "command refused");
                (None, true, false)
            }
        }
    }
}

/// Runs one real-time episode of `hw`: opens the ports, waits for the peers of `cfg`,
/// publishes the task, runs `cfg.ticks` ticks, announces the end and fills the report.
pub fn run<H: RobotHardware>(
    ctx: &mut ProcessContext,
    cfg: &EpisodeConfig,
    faults: Faults,
    hw: &mut H,
) -> Result<(), BodyError> {
    let mut ports = RobotSidePorts::open(&ctx.participant)?;
    let wait = !faults.has(InjectedFault::StartEarly);
    // The render thread opens the camera ports on a node of its own and waits for
    // perception's subscription there, while this thread waits for the rest.
    let mut render = RenderThread::start(
        hw.cameras()?,
        ctx.participant.instance(),
        &format!("{}-cameras", ctx.participant.process()),
        cfg,
        wait,
        &ctx.stop,
    )?;
    if wait {
        ports.wait_for_peers(cfg, None, &ctx.stop)?;
    }
    render.wait_ready(cfg.startup_timeout + RENDER_READY_SLACK)?;
    if let Some(task) = hw.task_spec() {
        ports.task_tx.send(&task)?;
    }
    tracing::info!(
        ticks = cfg.ticks,
        peers = ?cfg.peers,
        "peers ready, starting real-time at 1 kHz (brakes after {BRAKE_AFTER_MISSES} missed ticks)"
    );
    let limits = hw.torque_limits();
    let mut lateness = LatencyHistogram::new("robot clock lateness");
    let mut answer = LatencyHistogram::new("state->command");
    let mut watch = CommandWatch::default();
    let mut n = Counts::default();
    let pacer = Pacer::start_now(Duration::from_nanos(TICK_NS));
    let mut sent_at = 0u64;
    // Status bits of the command in force: they stay with it while it is held.
    let mut in_force_saturated = false;
    let mut stopped = false;

    // The tick of the next state to publish: where the last, braked one goes after an error.
    let mut next_state = 0u64;

    let result: Result<(), BodyError> = (|| {
        for k in 0..=cfg.ticks {
            let late = pacer.sleep_until(k);
            lateness.record_ns(late);
            if late > TICK_NS {
                n.overruns += 1;
                if k > 0 && (k - 1) % cfg.camera_period_ticks == 0 {
                    n.camera_tick_overruns += 1;
                }
            }
            if let Some(e) = render.failure() {
                return Err(e.into());
            }
            // The last tick of the episode, or a stop: this window closes with the brake, so
            // the episode's last state shows the arm braked, whoever stops driving it next.
            stopped = ctx.stop.is_requested();
            let ending = stopped || k == cfg.ticks;
            if ending && !(stopped && faults.has(InjectedFault::NeverBrakeAtStop)) {
                watch.end();
                if k == 0 {
                    hw.brake();
                }
            }
            let mut refused = false;
            if k > 0 {
                let mut window = Window {
                    watch: &mut watch,
                    counts: &mut n,
                    faults,
                };
                let fresh = window.take(
                    &ports.cmd_rx,
                    k - 1,
                    pacer.deadline_ns(k),
                    &mut answer,
                    sent_at,
                )?;
                let (usable, was_refused, saturated) = window.check(fresh, &limits);
                refused = was_refused;
                let mut action = watch.decide(k - 1, usable);
                if faults.has(InjectedFault::NeverBrake)
                    && action == Action::Brake
                    && watch.braked_at().is_some()
                    && !ending
                {
                    action = Action::Hold;
                }
                match action {
                    Action::Apply(cmd) => {
                        in_force_saturated = saturated;
                        if cmd
                            .tau
                            .iter()
                            .zip(&limits)
                            .any(|(t, l)| t.is_nan() || t.abs() > *l)
                        {
                            n.applied_over_limit += 1;
                        }
                        hw.apply(&cmd);
                    }
                    Action::Hold => {}
                    Action::Brake => {
                        in_force_saturated = false;
                        hw.brake();
                    }
                }
                hw.step()?;
                n.ticks += 1;
                if cfg.fail_at_tick == Some(k - 1) {
                    return Err(format!(
                        "the hardware failed after the step of tick {} (--fail-at-tick)",
                        k - 1
                    )
                    .into());
                }
            }
            let mut state = hw.measure(k);
            if cfg.inject.is_some_and(|i| i.fires(InjectKind::NanState, k)) {
                tracing::warn!("injected nan-state: the state of tick {k} has a NaN joint angle");
                state.q[0] = f64::NAN;
            }
            let (mut bits, missed) = watch.status();
            if faults.has(InjectedFault::NeverBrake) && bits & robot_status::BRAKED != 0 && !ending
            {
                bits = (bits & !robot_status::BRAKED) | robot_status::HOLDING_LAST_COMMAND;
            }
            if refused {
                bits |= robot_status::COMMAND_REFUSED;
            }
            if in_force_saturated {
                bits |= robot_status::TORQUE_SATURATED;
            }
            state.status |= bits;
            state.missed_commands = missed;
            sent_at = monotonic_ns();
            ports.state_tx.send(&state)?;
            next_state = k + 1;
            if ending {
                return Ok(());
            }
            let cameras_stopped = cfg
                .inject
                .is_some_and(|i| i.active(InjectKind::CameraStops, k));
            if k % cfg.camera_period_ticks == 0 && !cameras_stopped {
                if render.hand_over(k, |scene| hw.snapshot(scene)) {
                    n.dropped_frames += 1;
                }
                n.camera_ticks += 1;
            }
            while ports.belief_rx.try_recv_with(|_| ())?.is_some() {
                n.beliefs += 1;
            }
        }
        Ok(())
    })();

    if let Err(e) = &result {
        // An error ends the episode braked too: the brake first, then one last state that
        // says so, if the bus still takes it.
        watch.end();
        hw.brake();
        // One more step carries the brake to the drives where the hardware still steps.
        if let Err(step) = hw.step() {
            tracing::warn!("braked after '{e}'; the step that applies the brake failed: {step}");
        }
        let mut state = hw.measure(next_state);
        let (bits, missed) = watch.status();
        state.status |= bits;
        state.missed_commands = missed;
        if let Err(send) = ports.state_tx.send(&state) {
            tracing::warn!("braked after '{e}', but cannot publish the braked state: {send}");
        }
    }
    // The last frames go out before the end is announced.
    let rendered = render.finish(cfg.peer_timeout);
    let result = match (result, rendered.error) {
        (Ok(()), Some(e)) => Err(e.into()),
        (result, _) => result,
    };
    if let Some(tick) = watch.braked_at() {
        tracing::warn!(
            "braked at tick {tick} after {BRAKE_AFTER_MISSES} consecutive missed commands"
        );
    }
    let kind = if stopped || result.is_err() {
        SimControlKind::Shutdown
    } else {
        SimControlKind::EpisodeEnd
    };
    ports.announce_end(cfg, n.ticks, kind);
    let r = &mut ctx.report;
    r.count("ticks", n.ticks);
    r.count("camera_ticks", n.camera_ticks);
    r.count("dropped_frames", n.dropped_frames);
    r.count("realtime", 1);
    r.count("deadline_misses", watch.total_misses());
    r.count("held_commands", watch.holds());
    r.count("stale_commands", watch.stale_commands());
    r.count("late_commands", n.late_commands);
    r.count("refused_commands", n.refused_commands);
    r.count("saturated_commands", n.saturated_commands);
    r.count("braked", u64::from(watch.braked_at().is_some()));
    if let Some(tick) = watch.braked_at() {
        r.count("braked_at_tick", tick);
    }
    r.count("overruns", n.overruns);
    r.count("camera_tick_overruns", n.camera_tick_overruns);
    r.count("applied_over_limit", n.applied_over_limit);
    r.count("ended_braked", u64::from(watch.ended()));
    r.count("longest_miss_run", u64::from(watch.longest_miss_run()));
    r.count("beliefs", n.beliefs);
    r.latency = vec![lateness.summary(), answer.summary()];
    if let Some(stats) = &rendered.stats {
        stats.report(r);
    }
    if let Some(cameras) = &rendered.renderer {
        cameras.report(r);
    }
    hw.report(r);
    result
}
