//! The planner process on the bus: follows perception's beliefs, waits for the task, feeds
//! the executive every result once the belief about its frame is in, sends its goals and
//! survey requests, and reports what it did when the episode ends. All the deciding is the
//! executive's; this loop only moves messages and measures latencies.

use std::time::Duration;

use services::process::{BodyError, ProcessContext};
use shared_types::{CoarseBolts, Header, PlanState, PlannerStatus, PrimitiveResult};

use services::inject::{InjectKind, Injection};

use super::Method;
use super::state_machine::{Decision, Executive};
use crate::ast::Domain;

/// How long the executive waits for a result between checks for beliefs and the episode's
/// end: short, because in lock-step the simulator holds time until the answer.
const POLL: Duration = Duration::from_millis(1);

/// The planner process: follows the beliefs, waits for the task, and runs the executive until
/// it finishes, then follows the episode to its end.
pub fn run(
    ctx: &mut ProcessContext,
    domain: Domain,
    method: Method,
    peer_timeout: Duration,
    startup: Duration,
    inject: Option<Injection>,
) -> std::result::Result<(), BodyError> {
    use services::{EpisodeFollower, LatencyHistogram, topics};

    let p = &ctx.participant;
    let belief_rx = p.receiver(&topics::BELIEF)?;
    let task_rx = p.receiver(&topics::TASK)?;
    let result_rx = p.receiver(&topics::PRIMITIVE_RESULT)?;
    let bolts_rx = p.receiver(&topics::COARSE_BOLTS)?;
    let mut survey_tx = p.sender(&topics::SURVEY_REQUEST)?;
    // Inputs connected before outputs exist: the robot side starts when it sees our outputs.
    belief_rx.connect(startup, &ctx.stop)?;
    let mut status_tx = p.sender(&topics::PLANNER_STATUS)?;
    // Its existence tells the simulator we are up.
    let mut goal_tx = p.sender(&topics::PRIMITIVE_GOAL)?;
    let mut follower = EpisodeFollower::new(p, &ctx.stop, peer_timeout, startup)?;
    let mut hop = LatencyHistogram::new("belief->planner");
    let mut think = LatencyHistogram::new("planner decision");
    let mut log = crate::belief_log::BeliefLog::default();
    let mut exec: Option<Executive> = None;
    let mut finished: Option<PlanState> = None;
    let mut started = false;
    let mut waiting: Option<PrimitiveResult> = None;
    let mut survey_answer: Option<CoarseBolts> = None;
    let mut refused_beliefs = 0u64;
    // Since when a result has waited for the belief about its frame.
    let mut belief_wait: Option<std::time::Instant> = None;
    let mut silent = false;
    // Spans of each decision (plan, publish) and the hops of the beliefs, kept until exit.
    let mut trace = ctx.trace.thread("executive");

    let result: std::result::Result<(), BodyError> = loop {
        let mut heard = false;
        let pass_start = trace.now();
        // The newest belief taken on this pass, for the span of its taking.
        let mut took: Option<u64> = None;
        while let Some(b) = belief_rx.try_recv()? {
            let now = services::clock::monotonic_ns();
            hop.record_ns(now.saturating_sub(b.header.stamp_ns));
            trace.hop(
                services::trace::Hop::BeliefToPlanner,
                b.header.tick,
                b.header.stamp_ns,
                now,
            );
            took = Some(b.header.tick);
            heard = true;
            if let Err(why) = b.check() {
                refused_beliefs += 1;
                if refused_beliefs == 1 {
                    tracing::warn!("belief about tick {} refused: {why}", b.header.tick);
                }
                continue;
            }
            log.push(b);
        }
        let drained = trace.now();
        if exec.is_none()
            && let Some(task) = task_rx.try_recv()?
        {
            exec = Some(Executive::with_method(domain.clone(), task, method));
        }
        // Kept until the executive asks: the answer can come before the hold's result.
        while let Some(a) = bolts_rx.try_recv()? {
            heard = true;
            survey_answer = Some(a);
        }
        let mut decision = None;
        // When the decision began and the tick it answers, for its span.
        let mut deciding: Option<(u64, u64, u64)> = None;
        if let (Some(e), Some(belief)) = (exec.as_mut(), log.latest) {
            let t0 = services::clock::monotonic_ns();
            if !started {
                started = true;
                decision = Some(e.start(&belief)?);
            } else if e.awaiting_survey().is_some() {
                // The sim holds time until we answer: the belief is that of the hold's end.
                if let Some(a) = survey_answer.take() {
                    decision = e.on_survey(&a, &belief)?;
                } else {
                    std::thread::sleep(POLL);
                }
            } else if waiting.is_none()
                && let Some(r) = result_rx.recv_timeout(POLL)?
            {
                heard = true;
                if inject.is_some_and(|i| i.active(InjectKind::PlannerSilent, r.header.tick)) {
                    if !silent {
                        tracing::warn!(
                            "injected planner-silent: the result of tick {} is not answered, nor any after it",
                            r.header.tick
                        );
                    }
                    silent = true;
                } else {
                    waiting = Some(r);
                }
            }
            // A result is answered once the belief about its frame is in; a belief that
            // does not come within the peer timeout means perception or the cameras stopped.
            if let Some(r) = waiting
                && belief.header.tick >= e.frame_for(r.header.tick)
            {
                waiting = None;
                belief_wait = None;
                decision = e.on_result(&r, &belief)?;
            } else if let Some(r) = waiting {
                let since = *belief_wait.get_or_insert_with(std::time::Instant::now);
                if since.elapsed() > peer_timeout {
                    break Err(format!(
                        "no belief about the frame of tick {} (the result of goal {}) within {} ms; the newest is about tick {}: perception or the cameras stopped",
                        e.frame_for(r.header.tick),
                        r.goal_id,
                        peer_timeout.as_millis(),
                        belief.header.tick
                    )
                    .into());
                }
                std::thread::sleep(POLL);
            }
            if decision.is_some() {
                let decided = services::clock::monotonic_ns();
                think.record_ns(decided.saturating_sub(t0));
                // Named for the belief it decided on: the planner's ticks go forward with
                // the beliefs.
                deciding = Some((t0, decided, belief.header.tick));
            }
        } else {
            std::thread::sleep(POLL);
        }
        match decision {
            Some(Decision::Dispatch(goal)) => goal_tx.send(&goal)?,
            // The request goes first: perception reads it before any frame of the hold.
            Some(Decision::Survey(request, goal)) => {
                survey_tx.send(&request)?;
                goal_tx.send(&goal)?;
            }
            Some(Decision::AwaitSurvey(id)) => tracing::debug!(survey = id, "awaiting the survey"),
            Some(Decision::Finish(state)) => {
                let steps = exec.as_ref().map_or(0, |e| e.steps().len() as u32);
                status_tx.send(&PlannerStatus {
                    header: Header::default(),
                    steps,
                    state: state.to_raw(),
                })?;
                tracing::info!(?state, steps, "plan finished");
                finished = Some(state);
            }
            None => {}
        }
        // A pass that took beliefs or decided is a tick of the planner's track.
        if took.is_some() || deciding.is_some() {
            use services::trace::Phase;
            // A pass that only took beliefs ends with their taking, not with its waits.
            let end = if deciding.is_some() {
                trace.now()
            } else {
                drained
            };
            let tick = deciding.map_or(took.unwrap_or(0), |d| d.2);
            if took.is_some() {
                trace.span(Phase::TakeBeliefs, tick, pass_start, drained);
            }
            if let Some((t0, decided, _)) = deciding {
                trace.span(Phase::Plan, tick, t0, decided);
                trace.span(Phase::PublishDecision, tick, decided, end);
            }
            trace.span(Phase::Tick, tick, pass_start, end);
        }
        if heard {
            follower.heard();
        } else {
            match follower.keep_waiting() {
                Ok(true) => {}
                Ok(false) => {
                    // The episode is over: what perception sent before its end still counts.
                    while let Some(b) = belief_rx.try_recv()? {
                        log.push(b);
                    }
                    break Ok(());
                }
                Err(e) => break Err(e.into()),
            }
        }
    };
    ctx.trace.keep(trace);
    let r = &mut ctx.report;
    r.count("refused_beliefs", refused_beliefs);
    r.count("beliefs", log.seq.received);
    r.count("beliefs_out_of_order", log.out_of_order);
    r.count("beliefs_missed", log.seq.missed);
    if let Some(e) = &exec {
        r.count("steps", e.steps().len() as u64);
        let removed = e.bolts_done().iter().filter(|b| b.removed).count() as u64;
        r.count("bolts_removed", removed);
        r.count("bolts_given_up", e.bolts_done().len() as u64 - removed);
        if let Some(u) = e.survey_used() {
            r.count("survey_bolts_refined", u.refined.len() as u64);
            r.count("survey_bolts_obstructed", u.obstructed.len() as u64);
            r.count("survey_bolts_unseen", u.unseen.len() as u64);
            r.count("survey_heads_unmatched", u.unmatched_heads as u64);
        }
        r.records = e
            .steps()
            .iter()
            .filter_map(|s| serde_json::to_value(s).ok())
            .collect();
    }
    r.count("done", u64::from(finished == Some(PlanState::Done)));
    r.count("failed", u64::from(finished == Some(PlanState::Failed)));
    r.latency = vec![hop.summary(), think.summary()];
    result
}
