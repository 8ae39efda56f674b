//! The whole set as separate processes: goals sent on `primitive/goal` are executed by the
//! controller in the simulator, and their results come back on `primitive/result`. Approach,
//! Insert and Disassemble on the accurate scenario take the bolt out. (The set runs without
//! its planner: the test stands in for it.)

use std::path::Path;
use std::time::Duration;

use services::{Instance, Participant, ShutdownFlag, topics};
use shared_types::primitive_params::{ApproachParams, DisassembleParams, InsertParams};
use shared_types::{
    BoltState, Header, Pose, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome, PrimitiveResult,
};
use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(90);
const SEED: u64 = 7;

/// The coarse pose the simulator hands out for this scenario and seed.
fn coarse_pose() -> Pose {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenarios/accurate.toml");
    let scenario = sim::Scenario::from_file(&path).expect("scenario");
    sim::World::from_scenario(&scenario, SEED)
        .expect("world")
        .coarse_target_pose()
}

#[test]
fn approach_insert_disassemble_sent_over_the_bus_take_the_bolt_out() {
    let dir = scratch("primitives_bus");
    let instance = unique_instance("primitives_bus");
    let seed = SEED.to_string();
    // No planner in the set: this test is the one sending goals.
    let launch = dir.join("set.toml");
    std::fs::write(
        &launch,
        format!(
            "[run]\nends_with = \"sim\"\nstop_grace_ms = 1000\n\n\
             [[process]]\nname = \"sim\"\n\
             args = [\"--duration-s\", \"100000\", \"--scenario\", \"accurate\", \"--seed\", \"{seed}\", \"--peers\", \"rt_controller,perception\"]\n\n\
             [[process]]\nname = \"rt_controller\"\n\n[[process]]\nname = \"perception\"\n"
        ),
    )
    .unwrap();
    let run = start(
        &bin("disasm"),
        &[
            "run",
            "--instance",
            &instance,
            "--launch",
            launch.to_str().unwrap(),
        ],
        &dir,
        "disasm",
    );
    run.wait_for_stderr("starting lock-step", WATCHDOG);

    let target = coarse_pose();
    let outcomes: Vec<(PrimitiveKind, PrimitiveResult)> = {
        let me = Participant::new(&Instance::new(&instance).unwrap(), "executive").unwrap();
        let results = me.receiver(&topics::PRIMITIVE_RESULT).unwrap();
        let stop = ShutdownFlag::never();
        results.connect(WATCHDOG, &stop).unwrap();
        let mut goals = me.sender(&topics::PRIMITIVE_GOAL).unwrap();
        let plan = [
            (PrimitiveKind::Approach, ApproachParams::default().encode()),
            (PrimitiveKind::Insert, InsertParams::default().encode()),
            (
                PrimitiveKind::Disassemble,
                DisassembleParams::default().encode(),
            ),
        ];
        let mut got = Vec::new();
        for (id, (kind, params)) in plan.into_iter().enumerate() {
            let goal_id = id as u64 + 1;
            goals
                .send(&PrimitiveGoal {
                    header: Header::default(),
                    goal_id,
                    target,
                    params,
                    timeout_ms: 30_000,
                    kind: kind.to_raw(),
                    bolt_index: 0,
                })
                .unwrap();
            let result = loop {
                match results.recv_timeout(WATCHDOG).unwrap() {
                    Some(r) if r.goal_id == goal_id => break r,
                    Some(_) => {}
                    None => panic!("no result for {kind:?} within {WATCHDOG:?}"),
                }
            };
            let ok = result.outcome() == Ok(PrimitiveOutcome::Succeeded);
            got.push((kind, result));
            if !ok {
                break;
            }
        }
        got
    };
    // The bolt is out in the simulator's ground truth.
    let truth = {
        let recorder = Participant::new(&Instance::new(&instance).unwrap(), "recorder").unwrap();
        let rx = recorder.receiver(&topics::TRUTH_STATE).unwrap();
        rx.connect(WATCHDOG, &ShutdownFlag::never()).unwrap();
        rx.recv_timeout(WATCHDOG).unwrap().expect("a truth sample")
    };
    signal(run.child.id() as i32, libc::SIGTERM);
    let out = run.finish(WATCHDOG);
    assert_eq!(out.status.code(), Some(130), "{}", out.stderr);

    for (kind, r) in &outcomes {
        assert_eq!(
            r.outcome(),
            Ok(PrimitiveOutcome::Succeeded),
            "{kind:?} after {} ticks",
            r.ticks_taken
        );
        assert_eq!(r.kind, kind.to_raw());
    }
    assert_eq!(outcomes.len(), 3);
    assert!(
        outcomes[1].1.max_spindle_torque <= 5.0 + 1e-9,
        "Insert felt {} Nm",
        outcomes[1].1.max_spindle_torque
    );
    assert_eq!(truth.target_state(), Ok(BoltState::Out), "{truth:?}");
    assert!(
        leftovers(&instance).is_empty(),
        "{:?}",
        leftovers(&instance)
    );
}
