//! The executive without the bus: the beliefs choose the primitives, results move the state
//! on, failures lead to replanning, and retries are bounded.

#![allow(clippy::unwrap_used)] // helpers of tests, outside #[test] functions

mod common;

use common::domains;
use planner::executive::{Decision, Executive, MAX_FAILURES_PER_PRIMITIVE};
use planner::parse_domain_file;
use shared_types::{
    Header, PlanState, Pose, PredicateBelief, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome,
    PrimitiveResult, TaskSpec,
};

fn task() -> TaskSpec {
    TaskSpec {
        coarse_sigma_m: [0.005, 0.005, 0.0],
        ..TaskSpec::new([[0.5, 0.0, 0.1]], 1.25e-3, 0.01, 33)
    }
}

fn executive() -> Executive {
    let domain = parse_domain_file(&domains().join("bolt.pddl").to_string_lossy()).unwrap();
    Executive::new(domain, task())
}

fn belief(tick: u64, p_aim: f32, p_clear: f32) -> PredicateBelief {
    let mut b = PredicateBelief::uninformed(tick);
    b.target_aim = [p_aim, 1.0 - p_aim];
    b.target_clear = [p_clear, 1.0 - p_clear];
    b
}

fn goal(d: Decision) -> PrimitiveGoal {
    match d {
        Decision::Dispatch(g) => g,
        other => panic!("expected a goal, got {other:?}"),
    }
}

fn result(g: &PrimitiveGoal, outcome: PrimitiveOutcome) -> PrimitiveResult {
    PrimitiveResult {
        header: Header::default(),
        goal_id: g.goal_id,
        ticks_taken: 100,
        max_spindle_torque: 0.0,
        kind: g.kind,
        outcome: outcome.to_raw(),
    }
}

/// Runs the executive with every primitive succeeding and the beliefs `after(kind)` after
/// each; returns the primitives executed.
fn run_all_succeeding(
    first: PredicateBelief,
    after: impl Fn(PrimitiveKind) -> PredicateBelief,
) -> Vec<PrimitiveKind> {
    let mut e = executive();
    let mut d = e.start(&first).unwrap();
    let mut done = Vec::new();
    for _ in 0..20 {
        let g = match d {
            Decision::Dispatch(g) => g,
            Decision::Finish(state) => {
                assert_eq!(state, PlanState::Done);
                return done;
            }
            other => panic!("no survey was asked for: {other:?}"),
        };
        let kind = g.kind().unwrap();
        done.push(kind);
        d = e
            .on_result(&result(&g, PrimitiveOutcome::Succeeded), &after(kind))
            .unwrap()
            .expect("a decision");
    }
    panic!("no end after 20 steps: {done:?}");
}

#[test]
fn the_three_situations_of_the_paper_take_3_4_and_5_steps() {
    use PrimitiveKind::*;
    // Accurate: aimed and clear from the start.
    let steps = run_all_succeeding(belief(0, 0.95, 0.97), |_| belief(1, 0.95, 0.97));
    assert_eq!(steps, [Approach, Insert, Disassemble]);
    // Inaccurate: not aimed until Mate.
    let steps = run_all_succeeding(belief(0, 0.2, 0.97), |k| match k {
        Approach => belief(1, 0.2, 0.97),
        _ => belief(2, 0.96, 0.97),
    });
    assert_eq!(steps, [Approach, Mate, Insert, Disassemble]);
    // Inaccurate with an obstacle: neither until Mate and Push.
    let steps = run_all_succeeding(belief(0, 0.15, 0.2), |k| match k {
        Approach => belief(1, 0.15, 0.2),
        Mate => belief(2, 0.96, 0.2),
        _ => belief(3, 0.96, 0.97),
    });
    assert_eq!(steps, [Approach, Mate, Push, Insert, Disassemble]);
}

#[test]
fn a_mate_that_perception_does_not_confirm_is_tried_again() {
    let mut e = executive();
    let approach = goal(e.start(&belief(0, 0.2, 0.97)).unwrap());
    let d = e
        .on_result(
            &result(&approach, PrimitiveOutcome::Succeeded),
            &belief(1, 0.2, 0.97),
        )
        .unwrap()
        .unwrap();
    let mate = goal(d);
    assert_eq!(mate.kind(), Ok(PrimitiveKind::Mate));
    // Mate reports success but the fresh belief still doubts the aim: mate again.
    let again = goal(
        e.on_result(
            &result(&mate, PrimitiveOutcome::Succeeded),
            &belief(2, 0.3, 0.97),
        )
        .unwrap()
        .unwrap(),
    );
    assert_eq!(again.kind(), Ok(PrimitiveKind::Mate));
    assert!(again.goal_id > mate.goal_id);
    // Each step is recorded with the belief it acted on.
    let steps = e.steps();
    assert_eq!(steps.len(), 2);
    assert_eq!(steps[1].belief_tick, 1);
    assert!((steps[1].p_aim - 0.2).abs() < 1e-6);
}

#[test]
fn a_failing_insert_is_replanned_then_given_up_after_the_retry_bound() {
    let mut e = executive();
    let mut g = goal(e.start(&belief(0, 0.95, 0.97)).unwrap());
    g = goal(
        e.on_result(
            &result(&g, PrimitiveOutcome::Succeeded),
            &belief(1, 0.95, 0.97),
        )
        .unwrap()
        .unwrap(),
    );
    assert_eq!(g.kind(), Ok(PrimitiveKind::Insert));
    let mut failures = 0;
    loop {
        let d = e
            .on_result(
                &result(&g, PrimitiveOutcome::NoEngagement),
                &belief(2, 0.95, 0.97),
            )
            .unwrap()
            .unwrap();
        failures += 1;
        match d {
            Decision::Dispatch(back) => {
                // Back above the bolt first; the miss outweighs the belief, so a Mate; then
                // the Insert again.
                assert_eq!(back.kind(), Ok(PrimitiveKind::Approach));
                let mate = goal(
                    e.on_result(
                        &result(&back, PrimitiveOutcome::Succeeded),
                        &belief(2, 0.95, 0.97),
                    )
                    .unwrap()
                    .unwrap(),
                );
                assert_eq!(mate.kind(), Ok(PrimitiveKind::Mate));
                g = goal(
                    e.on_result(
                        &result(&mate, PrimitiveOutcome::Succeeded),
                        &belief(2, 0.95, 0.97),
                    )
                    .unwrap()
                    .unwrap(),
                );
                assert_eq!(g.kind(), Ok(PrimitiveKind::Insert));
            }
            Decision::Finish(state) => {
                assert_eq!(state, PlanState::Failed);
                break;
            }
            other => panic!("no survey was asked for: {other:?}"),
        }
    }
    assert_eq!(failures, MAX_FAILURES_PER_PRIMITIVE);
}

#[test]
fn a_seized_bolt_ends_the_run_at_once_and_stale_results_are_ignored() {
    let mut e = executive();
    let mut g = goal(e.start(&belief(0, 0.95, 0.97)).unwrap());
    for _ in 0..2 {
        g = goal(
            e.on_result(
                &result(&g, PrimitiveOutcome::Succeeded),
                &belief(1, 0.95, 0.97),
            )
            .unwrap()
            .unwrap(),
        );
    }
    assert_eq!(g.kind(), Ok(PrimitiveKind::Disassemble));
    let mut stale = result(&g, PrimitiveOutcome::Succeeded);
    stale.goal_id = g.goal_id - 1;
    assert_eq!(e.on_result(&stale, &belief(2, 0.95, 0.97)).unwrap(), None);
    let d = e
        .on_result(
            &result(&g, PrimitiveOutcome::Seized),
            &belief(2, 0.95, 0.97),
        )
        .unwrap();
    assert_eq!(d, Some(Decision::Finish(PlanState::Failed)));
}

#[test]
fn a_disassemble_stopped_on_a_feed_mismatch_is_failed_like_a_cam_out() {
    // Approach, Insert, then a Disassemble that fails with `outcome`, to the bound: what
    // the executive decides after each failure.
    let run = |outcome: PrimitiveOutcome| {
        let mut e = executive();
        let b = belief(1, 0.95, 0.97);
        let mut g = goal(e.start(&b).unwrap());
        let mut after = Vec::new();
        for _ in 0..10 {
            let failed = g.kind() == Ok(PrimitiveKind::Disassemble);
            let d = e
                .on_result(
                    &result(
                        &g,
                        if failed {
                            outcome
                        } else {
                            PrimitiveOutcome::Succeeded
                        },
                    ),
                    &b,
                )
                .unwrap()
                .unwrap();
            if failed {
                after.push((d, e.facts().above, e.facts().cramped));
            }
            match d {
                Decision::Dispatch(next) => g = next,
                _ => break,
            }
        }
        (after, e.bolts_done().to_vec())
    };
    let (cam_out, cam_out_bolts) = run(PrimitiveOutcome::CamOut);
    let (mismatch, mismatch_bolts) = run(PrimitiveOutcome::FeedMismatch);
    assert_eq!(mismatch.len(), MAX_FAILURES_PER_PRIMITIVE as usize);
    // Back above the bolt after each, the socket no longer counted as seated, and given up
    // after as many tries; the reason recorded is the one reported.
    assert_eq!(
        mismatch
            .iter()
            .map(|(d, above, cramped)| (goal_kind(d), *above, *cramped))
            .collect::<Vec<_>>(),
        cam_out
            .iter()
            .map(|(d, above, cramped)| (goal_kind(d), *above, *cramped))
            .collect::<Vec<_>>(),
    );
    assert_eq!(goal_kind(&mismatch[0].0), Some(PrimitiveKind::Approach));
    assert_eq!(mismatch_bolts.len(), cam_out_bolts.len());
    assert_eq!(
        mismatch_bolts.last().and_then(|b| b.reason),
        Some(PrimitiveOutcome::FeedMismatch)
    );
}

/// The kind of the goal a decision dispatches, if it dispatches one.
fn goal_kind(d: &Decision) -> Option<PrimitiveKind> {
    match d {
        Decision::Dispatch(g) => g.kind().ok(),
        _ => None,
    }
}

#[test]
fn the_classic_baseline_trusts_the_coarse_pose_whatever_perception_says() {
    use planner::executive::Method;
    let domain = parse_domain_file(&domains().join("bolt.pddl").to_string_lossy()).unwrap();
    let mut e = Executive::with_method(domain, task(), Method::Classic);
    let doubtful = belief(0, 0.05, 0.05);
    let mut g = goal(e.start(&doubtful).unwrap());
    let mut kinds = vec![g.kind().unwrap()];
    while let Decision::Dispatch(next) = e
        .on_result(&result(&g, PrimitiveOutcome::Succeeded), &doubtful)
        .unwrap()
        .unwrap()
    {
        kinds.push(next.kind().unwrap());
        g = next;
    }
    use PrimitiveKind::*;
    assert_eq!(kinds, [Approach, Insert, Disassemble], "no Mate, no Push");
}

#[test]
fn an_insert_that_did_not_engage_or_a_mate_that_lost_the_head_starts_over_from_above() {
    let next = |e: &mut Executive, g: &PrimitiveGoal, outcome, b: PredicateBelief| {
        goal(e.on_result(&result(g, outcome), &b).unwrap().unwrap())
    };
    let mut e = executive();
    let approach = goal(e.start(&belief(0, 0.9, 0.97)).unwrap());
    let insert = next(
        &mut e,
        &approach,
        PrimitiveOutcome::Succeeded,
        belief(1, 0.9, 0.97),
    );
    assert_eq!(insert.kind(), Ok(PrimitiveKind::Insert));
    // The socket sits low beside the head: back to the hover pose before anything else.
    let back = next(
        &mut e,
        &insert,
        PrimitiveOutcome::NoEngagement,
        belief(2, 0.2, 0.97),
    );
    assert_eq!(back.kind(), Ok(PrimitiveKind::Approach));
    let mate = next(
        &mut e,
        &back,
        PrimitiveOutcome::Succeeded,
        belief(3, 0.2, 0.97),
    );
    assert_eq!(mate.kind(), Ok(PrimitiveKind::Mate));
    let again = next(
        &mut e,
        &mate,
        PrimitiveOutcome::TargetNotSeen,
        belief(4, 0.2, 0.97),
    );
    assert_eq!(again.kind(), Ok(PrimitiveKind::Approach));
    assert!(e.facts().view_blocked);
}

#[test]
fn after_a_mate_that_could_not_see_the_head_the_plan_pushes_before_mating_again() {
    use PrimitiveKind::*;
    let next = |e: &mut Executive, g: &PrimitiveGoal, outcome, b: PredicateBelief| {
        goal(e.on_result(&result(g, outcome), &b).unwrap().unwrap())
    };
    // Not aimed, clear or not alike: Mate first, and the obstacle hides the head from it.
    let mut e = executive();
    let approach = goal(e.start(&belief(0, 0.01, 0.5)).unwrap());
    let mut g = next(
        &mut e,
        &approach,
        PrimitiveOutcome::Succeeded,
        belief(1, 0.01, 0.5),
    );
    assert_eq!(g.kind(), Ok(Mate));
    g = next(
        &mut e,
        &g,
        PrimitiveOutcome::TargetNotSeen,
        belief(2, 0.01, 0.5),
    );
    assert_eq!(g.kind(), Ok(Approach));
    g = next(
        &mut e,
        &g,
        PrimitiveOutcome::Succeeded,
        belief(3, 0.01, 0.5),
    );
    assert_eq!(g.kind(), Ok(Push), "{:?}", e.steps().last());
    // The push cleared the view: now Mate.
    g = next(
        &mut e,
        &g,
        PrimitiveOutcome::Succeeded,
        belief(4, 0.01, 0.97),
    );
    assert_eq!(g.kind(), Ok(Mate));
    assert!(!e.facts().view_blocked);
}

#[test]
fn a_cover_is_taken_bolt_by_bolt_in_the_planned_order_and_a_seized_bolt_is_skipped() {
    use PrimitiveKind::*;
    // Four bolts on a line, listed out of order; the tour from their middle goes to one end
    // and then along the line, every bolt once.
    let mut t = task();
    for (i, x) in [0.3, 0.0, 0.2, 0.1].into_iter().enumerate() {
        t.bolts[i].position = [x, 0.0, 0.1];
    }
    t.bolt_count = 4;
    let domain = parse_domain_file(&domains().join("bolt.pddl").to_string_lossy()).unwrap();
    let mut e = Executive::new(domain, t);
    let order: Vec<u32> = e.bolts_to_do().collect();
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, [0, 1, 2, 3]);
    let xs: Vec<f64> = order
        .iter()
        .map(|&i| t.bolts[i as usize].position[0])
        .collect();
    assert!(
        xs.windows(2).skip(1).all(|w| w[1] < w[0]) || xs.windows(2).skip(1).all(|w| w[1] > w[0]),
        "{xs:?}"
    );
    // Every primitive succeeds, except that the second bolt is seized.
    let seized = order[1];
    let clear = belief(0, 0.95, 0.97);
    let mut d = e.start(&clear).unwrap();
    let mut worked: Vec<(u32, PrimitiveKind)> = Vec::new();
    let state = loop {
        let g = match d {
            Decision::Dispatch(g) => g,
            Decision::Finish(state) => break state,
            other => panic!("no survey was asked for: {other:?}"),
        };
        let kind = g.kind().unwrap();
        worked.push((g.bolt_index, kind));
        assert_eq!(g.target, t.bolts[g.bolt_index as usize]);
        let outcome = if g.bolt_index == seized && kind == Disassemble {
            PrimitiveOutcome::Seized
        } else {
            PrimitiveOutcome::Succeeded
        };
        d = e.on_result(&result(&g, outcome), &clear).unwrap().unwrap();
        assert!(worked.len() < 40, "{worked:?}");
    };
    assert_eq!(state, PlanState::Failed, "one bolt stayed in");
    // Each bolt: approach, insert, disassemble, in the planned order; the seized one once.
    let expected: Vec<(u32, PrimitiveKind)> = order
        .iter()
        .flat_map(|&b| [(b, Approach), (b, Insert), (b, Disassemble)])
        .collect();
    assert_eq!(worked, expected);
    let done = e.bolts_done();
    assert_eq!(done.len(), 4);
    assert_eq!(done.iter().filter(|b| b.removed).count(), 3);
    let skipped = done.iter().find(|b| !b.removed).unwrap();
    assert_eq!(skipped.bolt, seized);
    assert_eq!(skipped.reason, Some(PrimitiveOutcome::Seized));
    assert!(e.steps().iter().all(|s| s.bolt.is_some_and(|b| b < 4)));
}

#[test]
fn an_insert_that_missed_outweighs_a_confident_aim_and_the_next_plan_mates() {
    use PrimitiveKind::*;
    let next = |e: &mut Executive, g: &PrimitiveGoal, outcome| {
        goal(
            e.on_result(&result(g, outcome), &belief(1, 0.95, 0.97))
                .unwrap()
                .unwrap(),
        )
    };
    // The aim net says "aimed" throughout, but the socket misses.
    let mut e = executive();
    let approach = goal(e.start(&belief(0, 0.95, 0.97)).unwrap());
    let insert = next(&mut e, &approach, PrimitiveOutcome::Succeeded);
    assert_eq!(insert.kind(), Ok(Insert));
    let back = next(&mut e, &insert, PrimitiveOutcome::NoEngagement);
    assert_eq!(back.kind(), Ok(Approach));
    assert_eq!(e.facts().missed_inserts, 1);
    let mate = next(&mut e, &back, PrimitiveOutcome::Succeeded);
    assert_eq!(mate.kind(), Ok(Mate), "p(aim) used: {}", e.steps()[2].p_aim);
    assert!(e.steps()[2].p_aim < 0.5);
    // After the Mate the belief counts alone again.
    let insert = next(&mut e, &mate, PrimitiveOutcome::Succeeded);
    assert_eq!(insert.kind(), Ok(Insert));
    assert_eq!(e.facts().missed_inserts, 0);
}

#[test]
fn mates_that_perception_never_confirms_are_bounded_too() {
    let mut e = executive();
    let mut g = goal(e.start(&belief(0, 0.05, 0.97)).unwrap());
    let mut mates = 0;
    let state = loop {
        let d = e
            .on_result(
                &result(&g, PrimitiveOutcome::Succeeded),
                &belief(1, 0.05, 0.97),
            )
            .unwrap()
            .unwrap();
        match d {
            Decision::Dispatch(next) => {
                assert_eq!(next.kind(), Ok(PrimitiveKind::Mate));
                mates += 1;
                assert!(mates <= 10, "unbounded");
                g = next;
            }
            Decision::Finish(state) => break state,
            other => panic!("no survey was asked for: {other:?}"),
        }
    };
    assert_eq!(state, PlanState::Failed);
    assert_eq!(mates, MAX_FAILURES_PER_PRIMITIVE as usize);
    assert_eq!(
        e.bolts_done()[0].reason,
        Some(PrimitiveOutcome::ResidualTooLarge)
    );
}

/// A task of three bolts that asks for a survey from a pose off the cover.
fn surveyed_task() -> TaskSpec {
    TaskSpec {
        survey_pose: Pose {
            position: [0.22, 0.35, 0.1],
            ..Pose::IDENTITY
        },
        survey_frames: 240,
        coarse_sigma_m: [0.005, 0.005, 0.0],
        ..TaskSpec::new(
            [[0.40, 0.10, 0.1], [0.40, -0.10, 0.1], [0.60, 0.0, 0.1]],
            1.25e-3,
            0.01,
            33,
        )
    }
}

fn at_tick(g: &PrimitiveGoal, outcome: PrimitiveOutcome, tick: u64) -> PrimitiveResult {
    let mut r = result(g, outcome);
    r.header.tick = tick;
    r
}

#[test]
fn a_survey_parks_holds_for_the_frames_and_moves_the_bolts_onto_the_heads_found() {
    use shared_types::primitive_params::ApproachParams;
    use shared_types::{CoarseBolts, SurveyBolt, SurveyStatus};
    let domain = parse_domain_file(&domains().join("bolt.pddl").to_string_lossy()).unwrap();
    let task = surveyed_task();
    let mut e = Executive::new(domain, task);
    let b = belief(0, 0.5, 0.5);
    // Park: an Approach to the survey pose, no bolt, no hold.
    let park = goal(e.start(&b).unwrap());
    assert_eq!(park.kind().unwrap(), PrimitiveKind::Approach);
    assert_eq!(park.target.position, task.survey_pose.position);
    assert_eq!(ApproachParams::decode(&park.params).unwrap().dwell_s, 0.0);
    // Parked at tick 3000: the request names the next tick and the frames, and the hold
    // (sent after it) lasts one camera period longer than the frames take.
    let d = e
        .on_result(&at_tick(&park, PrimitiveOutcome::Succeeded, 3000), &b)
        .unwrap();
    let Some(Decision::Survey(request, hold)) = d else {
        panic!("expected a survey, got {d:?}");
    };
    assert_eq!(request.header.tick, 3001);
    assert_eq!(request.frames, 240);
    assert_eq!(hold.header.tick, 3001);
    assert_eq!(hold.target.position, task.survey_pose.position);
    let dwell = ApproachParams::decode(&hold.params).unwrap().dwell_s;
    assert!((dwell - 241.0 * 33e-3).abs() < 1e-9, "{dwell}");
    assert!(hold.timeout_ms > (dwell * 1e3) as u64);
    // The hold ended: nothing is sent until the answer comes.
    let d = e
        .on_result(&at_tick(&hold, PrimitiveOutcome::Succeeded, 11_000), &b)
        .unwrap();
    assert_eq!(d, Some(Decision::AwaitSurvey(request.survey_id)));
    assert_eq!(e.awaiting_survey(), Some(request.survey_id));
    // An answer to another survey is not this one's.
    let mut answer = CoarseBolts::empty(request.survey_id + 1);
    assert_eq!(e.on_survey(&answer, &b).unwrap(), None);
    // Heads 3 mm off bolts 0 and 2; bolt 1 not seen.
    answer.survey_id = request.survey_id;
    answer.status = SurveyStatus::Done.to_raw();
    answer.frames = 240;
    for (slot, p) in answer
        .bolts
        .iter_mut()
        .zip([[0.403, 0.10, 0.101], [0.60, 0.003, 0.099]])
    {
        *slot = SurveyBolt {
            position: p,
            covariance: [[1e-6, 0.0, 0.0], [0.0, 1e-6, 0.0], [0.0, 0.0, 1e-6]],
        };
        answer.bolt_count += 1;
    }
    let first = goal(e.on_survey(&answer, &b).unwrap().expect("a decision"));
    // The tour starts at the survey pose: bolt 0 is nearest; its goal starts after the hold.
    // Its coarse pose (5 mm in x and y, exact in z) fused with the head (1 mm): 25/26 of the
    // way in x, not at all in z.
    assert_eq!(first.bolt_index, 0);
    let [x, y, z] = first.target.position;
    assert!((x - (0.40 + 0.003 * 25.0 / 26.0)).abs() < 1e-9, "{x}");
    assert!(
        (y - 0.10).abs() < 1e-12 && (z - 0.1).abs() < 1e-12,
        "{y} {z}"
    );
    assert_eq!(first.header.tick, 11_001);
    let used = e.survey_used().expect("the survey was used");
    assert_eq!(used.refined.len(), 2);
    assert_eq!(used.unseen, [1]);
    // The survey's moves are steps without a bolt.
    assert_eq!(e.steps().len(), 2);
    assert!(e.steps().iter().all(|s| s.bolt.is_none()));
    assert_eq!(e.bolts_to_do().collect::<Vec<_>>(), [0, 1, 2]);
}

#[test]
fn a_failed_survey_move_leaves_the_coarse_poses() {
    let domain = parse_domain_file(&domains().join("bolt.pddl").to_string_lossy()).unwrap();
    let task = surveyed_task();
    let mut e = Executive::new(domain, task);
    let b = belief(0, 0.5, 0.5);
    let park = goal(e.start(&b).unwrap());
    let next = goal(
        e.on_result(&at_tick(&park, PrimitiveOutcome::Timeout, 20_000), &b)
            .unwrap()
            .expect("a decision"),
    );
    assert_eq!(e.awaiting_survey(), None);
    assert!(e.survey_used().is_none());
    assert!(next.bolt_index < 3);
    assert_eq!(next.target, task.bolts[next.bolt_index as usize]);
}
