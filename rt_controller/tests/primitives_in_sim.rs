//! Each primitive in the simulator's world: it succeeds from the situation it is for and fails
//! with a reason, never a hang, where it cannot. Insert never sends more than 5 Nm.
//! (Disassemble, Mate and Push in the world are not covered yet.)

mod common;

use common::sim_episode::SimEpisode;
use shared_types::primitive_params::{ApproachParams, InsertParams};
use shared_types::{Pose, PrimitiveKind, PrimitiveOutcome};

fn approach(ep: &mut SimEpisode, target: Pose) -> PrimitiveOutcome {
    let p = ApproachParams::default().encode();
    ep.primitive(PrimitiveKind::Approach, target, p).0
}

fn insert(ep: &mut SimEpisode, target: Pose) -> PrimitiveOutcome {
    let p = InsertParams::default().encode();
    ep.primitive(PrimitiveKind::Insert, target, p).0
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
    assert_eq!(ep.safety.fault(), None);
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
    assert_eq!(ep.runner.running(), None);
}
