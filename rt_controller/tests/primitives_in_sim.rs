//! Each primitive in the simulator's world: it succeeds from the situation it is for and fails
//! with a reason, never a hang, where it cannot. Insert never sends more than 5 Nm.
//! (Disassemble, Mate and Push in the world are not covered yet.)

mod common;

use common::sim_episode::SimEpisode;
use shared_types::primitive_params::{ApproachParams, DisassembleParams, InsertParams};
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
    assert_eq!(ep.safety.fault(), None);
}

#[test]
fn a_feed_20_percent_off_the_pitch_is_caught_as_cam_out() {
    for ratio in [1.2, 0.8] {
        let (mut ep, target) = seated(1);
        assert_eq!(
            disassemble(&mut ep, target, ratio),
            PrimitiveOutcome::CamOut,
            "feed ratio {ratio}"
        );
        let bolt = &ep.world.bolts()[0];
        assert!(
            bolt.camouts >= 1,
            "the world saw no cam-out at ratio {ratio}"
        );
        assert_ne!(bolt.phase, BoltPhase::Out);
    }
}

#[test]
#[ignore]
fn trace_disassemble() {
    use shared_types::primitive_params::DisassembleParams;
    let mut ep = SimEpisode::new("accurate", 1);
    let target = ep.coarse();
    assert_eq!(approach(&mut ep, target), PrimitiveOutcome::Succeeded);
    assert_eq!(insert(&mut ep, target), PrimitiveOutcome::Succeeded);
    let goal = ep.goal(
        PrimitiveKind::Disassemble,
        target,
        DisassembleParams::default().encode(),
    );
    let mut pending = Some(goal);
    for i in 0..9000 {
        let r = ep.step(pending.take().as_ref());
        if i % 50 == 0 || r.iter().any(|r| r.is_some()) {
            let t = ep.world.truth();
            let b = &t.bolts[0];
            let tip = ep.world.socket_tip_pose();
            let axis = tip.rotation * glamx::DVec3::Z;
            let a = ep.runner.last_action().expect("acted");
            let s = ep.world.measure(0);
            let q = rt_controller::model::JointVector::from(s.q);
            let model_tip = ep.model.link_poses(&q).tip;
            let e = a.target.pose.translation.vector - model_tip.translation.vector;
            eprintln!(
                "{i}: lat {:.2} mm rise {:.2} mm {:?} ctrl err [{:.2} {:.2} {:.2}] mm axis [{:.4} {:.4}] model-sim tip [{:.2} {:.2}] mm q7 {:.3}",
                ep.lateral_error() * 1e3,
                b.rise * 1e3,
                b.contact,
                e.x * 1e3,
                e.y * 1e3,
                e.z * 1e3,
                axis.x,
                axis.y,
                (model_tip.translation.x - tip.translation.x) * 1e3,
                (model_tip.translation.y - tip.translation.y) * 1e3,
                s.q[6],
            );
            eprintln!(
                "   contacts {:?} qd {:?}",
                t.contacts,
                s.qd.map(|v| (v * 100.0).round() / 100.0)
            );
        }
        if r.iter().any(|r| r.is_some()) {
            break;
        }
    }
}
