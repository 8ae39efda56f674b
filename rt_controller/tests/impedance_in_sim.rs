//! The impedance law, the trajectory and the safety layer together move the tool in the
//! simulator's rapier world: to a hover pose above the bolt, axis along the bolt axis.

use std::path::Path;

use nalgebra::{Isometry3, Translation3};
use robot_model::{JointVector, RobotModel};
use rt_controller::impedance::{CartesianImpedance, ImpedanceGains};
use rt_controller::safety::{SafetyLayer, SafetyLimits, SpindleDuty};
use rt_controller::trajectory::{CartesianTrajectory, MotionLimits};
use shared_types::{JointCommand, NUM_JOINTS};
use sim::{Scenario, World};

#[test]
fn the_tool_reaches_a_hover_pose_above_the_bolt_and_holds_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario =
        Scenario::from_file(&root.join("sim/scenarios/accurate.toml")).expect("scenario");
    let mut world = World::from_scenario(&scenario, 1).expect("world");
    let model = RobotModel::from_arm(
        &robot_model::ArmSource::builtin().compose().expect("arm"),
        None,
    )
    .expect("model");
    let limits = model.limits();
    let mut safety = SafetyLayer::new(SafetyLimits::from_drives(
        limits.effort.into(),
        limits.velocity.into(),
    ));

    let s0 = world.measure(0);
    let q0 = JointVector::from(s0.q);
    let start = model.link_poses(&q0).tip;
    let head = world.truth().bolts[0].head_top;
    // 60 mm above the head, orientation kept (the scenario starts with the tool pointing down).
    let hover = Isometry3::from_parts(
        Translation3::new(head[0], head[1], head[2] + 0.06),
        start.rotation,
    );
    // First about 130 mm aside and up, then down to the hover pose: two timed straight lines.
    let aside = Isometry3::from_parts(
        Translation3::new(head[0] - 0.05, head[1] + 0.08, head[2] + 0.12),
        start.rotation,
    );
    let mut law = CartesianImpedance::new(ImpedanceGains::default(), q0);
    let mut tick = 0u64;
    let mut from = start;
    for (to, settle_s) in [(aside, 0.2), (hover, 1.5)] {
        let traj = CartesianTrajectory::new(from, to, &MotionLimits::default());
        let end = tick + ((traj.duration() + settle_s) * 1000.0) as u64;
        let t0 = tick;
        while tick < end {
            let state = world.measure(tick);
            let q = JointVector::from(state.q);
            let qd = JointVector::from(state.qd);
            let poses = model.link_poses(&q);
            let target = traj.sample((tick - t0) as f64 * 1e-3);
            let tau = law.torques(&model, &poses, &q, &qd, &target, 1e-3);
            let mut request = JointCommand::zero(tick);
            request.tau = tau.into();
            let gravity: [f64; NUM_JOINTS] = model.gravity_torques(&poses).into();
            let tip: [f64; 3] = poses.tip.translation.vector.into();
            let cmd = safety.filter(&state, &request, &gravity, &tip, SpindleDuty::Off);
            world.apply(&cmd);
            world.step();
            tick += 1;
        }
        from = to;
    }

    let tip = world.socket_tip_pose();
    let err = ((tip.translation.x - hover.translation.x).powi(2)
        + (tip.translation.y - hover.translation.y).powi(2)
        + (tip.translation.z - hover.translation.z).powi(2))
    .sqrt();
    eprintln!(
        "socket {:.3} mm from the hover point ({:.2} {:.2} {:.2} mm), moved {:.1} mm; model tip {:?}",
        err * 1e3,
        (tip.translation.x - hover.translation.x) * 1e3,
        (tip.translation.y - hover.translation.y) * 1e3,
        (tip.translation.z - hover.translation.z) * 1e3,
        (hover.translation.vector - start.translation.vector).norm() * 1e3,
        model
            .link_poses(&JointVector::from(world.measure(0).q))
            .tip
            .translation
            .vector
            - hover.translation.vector
    );
    assert!(
        err < 0.0005,
        "socket {:.2} mm from the hover point",
        err * 1e3
    );
    let axis = tip.rotation * glamx::DVec3::Z;
    assert!(
        axis.z < -0.9995,
        "tool axis {axis:?} not along the bolt axis (down)"
    );
    assert_eq!(safety.fault(), None);
    let verdict = world.verdict();
    assert!(!verdict.arm_pack_collision, "the arm touched the pack");
    assert!(!verdict.joint_limit_exceeded, "a joint limit was exceeded");
}

/// The tool's tilt off the vertical, deg, after moving from the pack scenario's start to
/// 50 mm above bolt `bolt` and holding there for 3 s with `gains`; with `joint_friction`
/// false the simulated joints have none (the URDF's Coulomb friction set to zero).
fn tilt_after_holding_above(bolt: usize, gains: ImpedanceGains, joint_friction: bool) -> f64 {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = Scenario::from_file(&root.join("sim/scenarios/pack.toml")).expect("scenario");
    let mut arm = sim::urdf_load::ArmModel::from_source(scenario.arm_source()).expect("arm");
    if !joint_friction {
        for j in &mut arm.joints {
            j.friction = 0.0;
        }
    }
    let mut world = World::with_arm(&scenario, &arm, 1).expect("world");
    let model = RobotModel::from_arm(
        &robot_model::ArmSource::builtin().compose().expect("arm"),
        None,
    )
    .expect("model");
    let limits = model.limits();
    let mut safety = SafetyLayer::new(SafetyLimits::from_drives(
        limits.effort.into(),
        limits.velocity.into(),
    ));
    let q0 = JointVector::from(world.measure(0).q);
    let start = model.link_poses(&q0).tip;
    let head = world.truth().bolts[bolt].head_top;
    let hover = Isometry3::from_parts(
        Translation3::new(head[0], head[1], head[2] + 0.05),
        start.rotation,
    );
    let mut law = CartesianImpedance::new(gains, q0);
    let traj = CartesianTrajectory::new(start, hover, &MotionLimits::default());
    let end = ((traj.duration() + 3.0) * 1000.0) as u64;
    for tick in 0..end {
        let state = world.measure(tick);
        let q = JointVector::from(state.q);
        let qd = JointVector::from(state.qd);
        let poses = model.link_poses(&q);
        let target = traj.sample(tick as f64 * 1e-3);
        let tau = law.torques(&model, &poses, &q, &qd, &target, 1e-3);
        let mut request = JointCommand::zero(tick);
        request.tau = tau.into();
        let gravity: [f64; NUM_JOINTS] = model.gravity_torques(&poses).into();
        let tip: [f64; 3] = poses.tip.translation.vector.into();
        let cmd = safety.filter(&state, &request, &gravity, &tip, SpindleDuty::Off);
        world.apply(&cmd);
        world.step();
    }
    let axis = world.socket_tip_pose().rotation * glamx::DVec3::Z;
    axis.angle_between(-glamx::DVec3::Z).to_degrees()
}

#[test]
fn the_tilt_integral_keeps_the_tool_on_the_bolt_axis_where_the_spring_alone_does_not() {
    let spring_alone = ImpedanceGains {
        ki_rot: [0.0; 3],
        ..ImpedanceGains::default()
    };
    for bolt in [3, 5, 7] {
        let with = tilt_after_holding_above(bolt, ImpedanceGains::default(), true);
        let without = tilt_after_holding_above(bolt, spring_alone, true);
        // What the integral removes is the joints' Coulomb friction: without it the
        // spring alone holds the axis, the controller's mass model being right.
        let frictionless = tilt_after_holding_above(bolt, spring_alone, false);
        eprintln!(
            "bolt {bolt}: tilt {with:.2} deg with the integral, {without:.2} without, \
             {frictionless:.2} without it on frictionless joints"
        );
        assert!(
            frictionless < 0.2,
            "bolt {bolt}: {frictionless:.2} deg on frictionless joints"
        );
        // At 50 mm above the head 1 deg of tilt is 0.9 mm of apparent offset to the wrist
        // camera: the aim tolerance is 1.5 mm.
        assert!(with < 0.8, "bolt {bolt}: {with:.2} deg with the integral");
        assert!(
            without > 2.0 * with,
            "bolt {bolt}: {without:.2} deg without, {with:.2} with"
        );
    }
}
