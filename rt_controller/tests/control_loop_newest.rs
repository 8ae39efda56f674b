//! The control loop over the bus, in-process: a loop that finds several robot states waiting
//! (it fell behind a robot side on its own clock) answers the newest one only, and the
//! process report counts the others.

use std::time::{Duration, Instant};

use rt_controller::control_loop;
use services::process::ProcessContext;
use services::{Instance, Participant, ProcessReport, ROBOT_SIDE_NODE, ShutdownFlag, topics};
use shared_types::{ArmId, JointCommand, NUM_JOINTS, RobotState};

/// The `accurate` scenario's start posture.
const Q0: [f64; NUM_JOINTS] = [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0];

/// Longest wait for anything in this test.
const WATCHDOG: Duration = Duration::from_secs(20);

#[test]
fn a_loop_that_finds_states_waiting_answers_the_newest_and_counts_the_others() {
    let name = format!(
        "rtc-newest-{}-{}",
        std::process::id(),
        services::clock::monotonic_ns() % 1_000_000_007
    );
    let instance = Instance::new(&name).expect("instance name");
    let arm = robot_model::ArmSource::builtin()
        .compose()
        .expect("the built-in arm");
    let model =
        robot_model::RobotModel::from_arm(&arm, Some("tool_tip")).expect("the built-in model");
    let id = ArmId::new(arm.digest, arm.dof as u32, &arm.robot.name);
    let state = |tick: u64| RobotState {
        arm: id,
        ..RobotState::at_rest(tick, Q0)
    };

    // The robot side's ports first: the controller finds its state publisher at once.
    let robot = Participant::new(&instance, ROBOT_SIDE_NODE).expect("robot side node");
    let mut state_tx = robot.sender(&topics::ROBOT_STATE).expect("state port");
    let cmd_rx = robot
        .receiver(&topics::ROBOT_COMMAND)
        .expect("command port");

    let stop = ShutdownFlag::never();
    let controller = std::thread::spawn({
        let stop = stop.clone();
        let instance = Instance::new(&name).expect("instance name");
        move || {
            let mut ctx = ProcessContext {
                participant: Participant::new(&instance, "rt_controller").expect("node"),
                stop,
                report: ProcessReport::new("rt_controller", instance.as_str()),
                trace: services::trace::TraceSink::off(),
            };
            let ran = control_loop::run(&mut ctx, &model, id, WATCHDOG, WATCHDOG, None);
            (ran.map_err(|e| e.to_string()), ctx.report)
        }
    });

    // Four states as soon as the controller subscribes, while it is still setting up: what
    // a loop that fell behind finds waiting.
    let start = Instant::now();
    while state_tx.subscriber_count() == 0 {
        assert!(
            start.elapsed() < WATCHDOG,
            "the controller never subscribed"
        );
        std::thread::yield_now();
    }
    for tick in 0..4 {
        state_tx.send(&state(tick)).expect("state sent");
    }
    let mut answered: Vec<JointCommand> = Vec::new();
    while answered.last().is_none_or(|c| c.header.tick < 3) {
        assert!(start.elapsed() < WATCHDOG, "answers so far: {answered:?}");
        match cmd_rx.recv_timeout(Duration::from_millis(50)) {
            Ok(Some(c)) => answered.push(c),
            Ok(None) => {}
            Err(e) => panic!("{e}"),
        }
    }
    stop.request();
    let (ran, report) = controller.join().expect("the controller thread");
    assert_eq!(ran, Ok(()));

    let ticks: Vec<u64> = answered.iter().map(|c| c.header.tick).collect();
    let skipped = report.counters.get("skipped_states").copied();
    assert_eq!(ticks.last(), Some(&3), "the newest state is answered");
    assert!(
        ticks.windows(2).all(|w| w[0] < w[1]),
        "never an older state after a newer one: {ticks:?}"
    );
    assert_eq!(
        skipped,
        Some(4 - ticks.len() as u64),
        "every state is answered or counted as skipped: {ticks:?}"
    );
    assert!(
        ticks.len() < 4,
        "the states found waiting were answered one by one: {ticks:?}"
    );
}
