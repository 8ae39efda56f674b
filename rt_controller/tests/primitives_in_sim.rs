//! Each primitive in the simulator's world: it succeeds from the situation it is for and fails
//! with a reason, never a hang, where it cannot. Insert never sends more than 5 Nm; an unscrew
//! whose feed leaves the thread's pitch is stopped by the controller below the primitive.
//! Perception is the harness's oracle (the true bolt and obstacles): these judge control.

mod common;

use common::sim_episode::SimEpisode;
use rt_controller::safety::{FEED_AHEAD_TOLERANCE_M, FEED_BEHIND_TOLERANCE_M};
use shared_types::primitive_params::{
    ApproachParams, DisassembleParams, InsertParams, MateParams, PushParams,
};
use shared_types::{Pose, PrimitiveKind, PrimitiveOutcome};
use sim::bolt::BoltPhase;

fn approach(ep: &mut SimEpisode, target: Pose) -> PrimitiveOutcome {
    let p = ApproachParams::default().encode();
    ep.primitive(PrimitiveKind::Approach, target, p).0
}

fn insert(ep: &mut SimEpisode, target: Pose) -> PrimitiveOutcome {
    let p = InsertParams::default().encode();
    ep.primitive(PrimitiveKind::Insert, target, p).0
}

fn disassemble(ep: &mut SimEpisode, target: Pose, feed_ratio: f64) -> PrimitiveOutcome {
    let p = DisassembleParams {
        feed_ratio,
        ..DisassembleParams::default()
    }
    .encode();
    ep.primitive(PrimitiveKind::Disassemble, target, p).0
}

/// Approach and Insert on the accurate scenario, checked; the socket is then seated.
fn seated(seed: u64) -> (SimEpisode, Pose) {
    let mut ep = SimEpisode::new("accurate", seed);
    let target = ep.coarse();
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_insert_limit(&ep);
    (ep, target)
}

fn assert_insert_limit(ep: &SimEpisode) {
    assert!(
        ep.max_insert_command <= 5.0 + 1e-12,
        "Insert sent {} Nm",
        ep.max_insert_command
    );
    assert_eq!(ep.insert_velocity_ticks, 0, "Insert sent velocity mode");
    assert!(
        !ep.world.verdict().insert_limit_exceeded,
        "the bolt felt more than 5 Nm in Insert"
    );
}

#[test]
fn accurate_pose_approach_then_insert_seats_the_socket_within_5_nm() {
    let mut ep = SimEpisode::new("accurate", 1);
    let target = ep.coarse();
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    let lateral = ep.lateral_error();
    assert!(
        lateral < 1e-3,
        "approach left the axis {:.2} mm off",
        lateral * 1e3
    );
    let tip = ep.world.socket_tip_pose().translation;
    let above = tip.z - target.position[2];
    let hover = ApproachParams::default().hover_m;
    assert!(
        (above - hover).abs() < 1e-3,
        "hovering {:.1} mm above the head",
        above * 1e3
    );

    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert!(
        ep.world.bolts()[0].is_engaged(),
        "insert succeeded without engaging"
    );
    let depth = target.position[2] - ep.world.socket_tip_pose().translation.z;
    let pocket = InsertParams::default().pocket_depth_m;
    assert!(
        depth > pocket - 1e-3,
        "seated only {:.2} mm deep",
        depth * 1e3
    );
    assert_insert_limit(&ep);
    let v = ep.world.verdict();
    assert!(!v.arm_pack_collision, "the arm touched the pack");
    assert!(!v.joint_limit_exceeded);
    assert_eq!(ep.controller.safety().fault(), None);
}

#[test]
fn insert_off_the_axis_by_more_than_the_tolerance_never_engages_and_says_so() {
    let mut ep = SimEpisode::new("accurate", 1);
    let mut target = ep.coarse();
    // 3 mm off: twice the socket's engagement tolerance (clearance + compliance).
    target.position[0] += 0.003;
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::NoEngagement);
    assert!(!ep.world.bolts()[0].is_engaged());
    assert_insert_limit(&ep);
}

#[test]
fn a_goal_with_a_bad_parameter_is_refused_at_once() {
    let mut ep = SimEpisode::new("accurate", 1);
    let target = ep.coarse();
    let mut p = InsertParams::default().encode();
    p[1] = 12.0; // seat torque above the 5 Nm limit
    let goal = ep.goal(PrimitiveKind::Insert, target, p);
    let r = ep.run(goal, 10);
    assert_eq!(r.outcome(), Ok(PrimitiveOutcome::InvalidGoal));
    assert_eq!(ep.controller.runner().running(), None);
}

#[test]
fn a_pitch_matched_disassemble_removes_the_bolt() {
    let (mut ep, target) = seated(1);
    let break_loose = ep.world.bolts()[0].break_loose_nm;
    let goal = ep.goal(
        PrimitiveKind::Disassemble,
        target,
        DisassembleParams::default().encode(),
    );
    let r = ep.run(goal, 30_000);
    assert_eq!(r.outcome(), Ok(PrimitiveOutcome::Succeeded));
    let bolt = &ep.world.bolts()[0];
    assert_eq!(bolt.phase, BoltPhase::Out, "rise {:.2} mm", bolt.rise * 1e3);
    assert_eq!(bolt.camouts, 0);
    // The state is measured before the step in which the bolt lets go: within 5%.
    assert!(
        r.max_spindle_torque > 0.95 * break_loose,
        "broke loose at {:.1} Nm, below its {:.1} Nm",
        r.max_spindle_torque,
        break_loose
    );
    // Lifted off: the socket mouth is above the bolt's head now.
    let tip = ep.world.socket_tip_pose().translation.z;
    assert!(tip > bolt.head_top().z + 0.01, "did not retract");
    assert!(ep.world.verdict().target_out);
    assert!(!ep.world.verdict().arm_pack_collision);
    assert_eq!(ep.controller.safety().fault(), None);
    // The controller's own check of the feed never came near its tolerance.
    let peak = ep.controller.safety().feed_mismatch_peak();
    assert!(
        peak.ahead_m < 0.5 * FEED_AHEAD_TOLERANCE_M
            && peak.behind_m < 0.5 * FEED_BEHIND_TOLERANCE_M,
        "feed off the pitch by {peak:?}"
    );
    assert_eq!(ep.controller.safety().interventions().feed_mismatches, 0);
}

#[test]
fn a_feed_20_percent_off_the_pitch_is_stopped_by_the_controller_before_the_socket_slips() {
    // The task says M8 x 1.25 and the primitive feeds that, but the bolt is an M8 x 1 fine
    // thread: the feed runs 25 % ahead of the head (20 % of the feed). Below the primitive the
    // controller sees the tool's travel part from the pitch times the turns and stops the
    // spindle before the socket's float lets go of the head. (A goal cannot ask for such a
    // feed itself: see the next tests.)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut scenario =
        sim::Scenario::from_file(&root.join("sim/scenarios/accurate.toml")).expect("scenario");
    scenario.bolts.bolt.pitch_m = 1.0e-3;
    for seed in [1, 2] {
        let mut ep = SimEpisode::from_scenario(&scenario, seed);
        let target = ep.coarse();
        assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
        assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
        assert_eq!(
            disassemble(&mut ep, target, 1.0),
            PrimitiveOutcome::FeedMismatch,
            "seed {seed}"
        );
        let bolt = &ep.world.bolts()[0];
        assert_eq!(bolt.camouts, 0, "seed {seed}: the socket slipped first");
        assert_ne!(bolt.phase, BoltPhase::Out);
        assert_eq!(ep.controller.safety().interventions().feed_mismatches, 1);
        // The spindle is off from then on: the bolt turns no further.
        let rise = bolt.rise;
        ep.idle(500);
        let turned_on = ep.world.bolts()[0].rise - rise;
        assert!(
            turned_on.abs() < 0.05e-3,
            "the bolt rose {:.3} mm more",
            turned_on * 1e3
        );
    }
}

#[test]
fn a_feed_ratio_just_inside_what_the_thread_allows_still_unscrews_the_bolt() {
    let thread = DisassembleParams::default().thread_length_m;
    let off = 0.9 * shared_types::primitive_params::FEED_MISMATCH_MAX_M / thread;
    for ratio in [1.0 + off, 1.0 - off] {
        let (mut ep, target) = seated(1);
        assert_eq!(
            disassemble(&mut ep, target, ratio),
            PrimitiveOutcome::Succeeded,
            "feed ratio {ratio}"
        );
        assert_eq!(ep.world.bolts()[0].phase, BoltPhase::Out);
        assert_eq!(ep.controller.safety().interventions().feed_mismatches, 0);
    }
}

#[test]
fn a_feed_ratio_the_thread_cannot_take_pitch_matched_is_refused() {
    let (mut ep, target) = seated(1);
    assert_eq!(
        disassemble(&mut ep, target, 1.2),
        PrimitiveOutcome::InvalidGoal
    );
    assert_eq!(ep.world.bolts()[0].phase, BoltPhase::Seated);
}

#[test]
fn mate_centres_the_tool_on_the_bolt_it_sees_and_insert_then_seats() {
    let mut ep = SimEpisode::new("accurate", 2);
    let mut target = ep.coarse();
    // A coarse pose 4 mm off: Insert from it could never engage.
    target.position[0] += 0.003;
    target.position[1] -= 0.0025;
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert!(ep.lateral_error() > 3e-3);
    let (outcome, r) = ep.primitive(PrimitiveKind::Mate, target, MateParams::default().encode());
    assert_eq!(outcome, PrimitiveOutcome::Succeeded);
    let tolerance = MateParams::default().tolerance_m;
    assert!(
        ep.lateral_error() < tolerance + 2e-4,
        "mated {:.2} mm off the axis",
        ep.lateral_error() * 1e3
    );
    assert!(r.ticks_taken < 5000, "mating took {} ticks", r.ticks_taken);
    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_insert_limit(&ep);
}

#[test]
fn mate_without_a_bolt_in_view_fails_with_target_not_seen() {
    let mut ep = SimEpisode::new("accurate", 2);
    let target = ep.coarse();
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    ep.see_bolt = false;
    let (outcome, _) = ep.primitive(PrimitiveKind::Mate, target, MateParams::default().encode());
    assert_eq!(outcome, PrimitiveOutcome::TargetNotSeen);
}

#[test]
fn push_clears_the_zone_around_the_bolt_without_touching_it() {
    // Seeds of the obstacle scenario whose block lands inside the clearance zone.
    let clearance = PushParams::default().clearance_radius_m;
    let mut cleared = 0;
    for seed in 1..=6 {
        let mut ep = SimEpisode::new("obstacle", seed);
        let truth = ep.world.truth();
        let head = truth.bolts[truth.target_bolt].head_top;
        let radius = ep.world.scenario().obstacles[0].footprint_radius();
        let gap = |ep: &SimEpisode| {
            let o = ep.world.truth().obstacles[0].pose.position;
            (o[0] - head[0]).hypot(o[1] - head[1]) - radius
        };
        if gap(&ep) >= clearance {
            continue;
        }
        let target = ep.true_bolt();
        assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
        let touched = ep.bolt_touched_ticks;
        let (outcome, _) =
            ep.primitive(PrimitiveKind::Push, target, PushParams::default().encode());
        assert_eq!(outcome, PrimitiveOutcome::Succeeded, "seed {seed}");
        assert!(
            gap(&ep) >= clearance,
            "seed {seed}: block {:.1} mm into the zone",
            (clearance - gap(&ep)) * 1e3
        );
        assert_eq!(
            ep.bolt_touched_ticks, touched,
            "seed {seed}: the socket touched the bolt"
        );
        assert!(!ep.world.verdict().arm_pack_collision, "seed {seed}");
        cleared += 1;
    }
    assert!(
        cleared >= 2,
        "only {cleared} seeds put the block in the zone"
    );
}

#[test]
fn push_gives_up_on_an_obstacle_that_does_not_move() {
    let mut ep = SimEpisode::new("accurate", 1);
    let target = ep.true_bolt();
    // Perception keeps reporting a block 12 mm from the bolt that no sweep can move.
    let p = target.position;
    ep.phantom_obstacle = Some([p[0] + 0.012, p[1], p[2] + 0.005]);
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    let params = PushParams::default();
    let (outcome, _) = ep.primitive(PrimitiveKind::Push, target, params.encode());
    assert_eq!(outcome, PrimitiveOutcome::ObstacleNotCleared);
    assert_eq!(ep.bolt_touched_ticks, 0, "the sweeps touched the bolt");
}

#[test]
fn between_goals_the_hold_keeps_the_tool_within_a_millimetre_for_ten_seconds() {
    let mut ep = SimEpisode::new("accurate", 1);
    ep.idle(1);
    let start = ep.world.socket_tip_pose().translation;
    let mut worst = 0.0f64;
    for _ in 0..10 {
        ep.idle(1000);
        worst = worst.max((ep.world.socket_tip_pose().translation - start).length());
    }
    assert!(worst < 1e-3, "tool drifted {:.2} mm", worst * 1e3);
    assert_eq!(ep.controller.safety().fault(), None);
}

#[test]
fn a_seized_bolt_is_reported_seized_not_turned_forever() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut scenario =
        sim::Scenario::from_file(&root.join("sim/scenarios/accurate.toml")).expect("scenario");
    scenario.bolts.seized = vec![0];
    let mut ep = SimEpisode::from_scenario(&scenario, 1);
    let target = ep.coarse();
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
    let (outcome, r) = ep.primitive(
        PrimitiveKind::Disassemble,
        target,
        DisassembleParams::default().encode(),
    );
    assert_eq!(outcome, PrimitiveOutcome::Seized);
    assert!(
        r.max_spindle_torque > 25.0,
        "stalled at {:.1} Nm",
        r.max_spindle_torque
    );
    assert_eq!(ep.world.bolts()[0].phase, BoltPhase::Seated);
}

#[test]
fn an_approach_out_of_reach_ends_with_a_reason_within_its_timeout() {
    let mut ep = SimEpisode::new("accurate", 1);
    let mut target = ep.coarse();
    target.position[0] += 1.5; // far beyond the arm's 0.8 m reach
    let mut goal = ep.goal(
        PrimitiveKind::Approach,
        target,
        ApproachParams::default().encode(),
    );
    goal.timeout_ms = 4000;
    let r = ep.run(goal, 5000);
    let outcome = r.outcome().unwrap();
    assert!(
        matches!(
            outcome,
            PrimitiveOutcome::Timeout | PrimitiveOutcome::SafetyStop
        ),
        "{outcome:?}"
    );
    assert!(r.ticks_taken <= 4000);
}
