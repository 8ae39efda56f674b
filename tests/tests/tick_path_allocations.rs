//! The 1 kHz path allocates nothing of its own: a tick's worth of bus traffic and the
//! controller's tick (robot model, primitive runner with a goal starting part-way, control
//! law, safety layer) with its trace spans recorded into a wrapping ring, repeated 10,000
//! times, under a counting allocator; and what a camera
//! tick adds to the robot side's real-time loop, the snapshot of the scene (the simulator's
//! and the model driver's) handed to the render thread, which renders on a thread of its own
//! (allocations are counted per thread).
//!
//! iceoryx2 0.10 itself makes exactly one small heap allocation per loaned sample (an `Rc`
//! around the sample's shared state, in `SampleMutUninit::new`); there is no public API that
//! avoids it. The first test pins that upstream behaviour, so the day it goes away the second
//! test's allowance must drop to zero. Same-size allocate/free pairs on one thread are served
//! from glibc's per-thread cache: no lock, no system call.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;

use iceoryx2::prelude::*;
use robot_model::RobotModel;
use robot_side::{EpisodeConfig, RenderThread, RobotHardware};
use rt_controller::controller::Controller;
use services::trace::{Hop, Phase, ThreadTrace};
use services::{Instance, LatencyHistogram, Participant, ShutdownFlag, topics};
use shared_types::primitive_params::ApproachParams;
use shared_types::{Header, NUM_JOINTS, Pose, PrimitiveGoal, PrimitiveKind, RobotState};
use system_tests::unique_instance;

struct Counting;

thread_local! {
    /// Allocations made by this thread. Per thread, so tests that run side by side in one
    /// process (`cargo test`) do not count each other's allocations.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn iceoryx2_allocates_exactly_once_per_loaned_sample_and_nowhere_else() {
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let name = ServiceName::new(&format!("{}/probe", unique_instance("alloc-probe"))).unwrap();
    let pubsub = node
        .service_builder(&name)
        .publish_subscribe::<RobotState>()
        .open_or_create()
        .unwrap();
    let event = node
        .service_builder(&name)
        .event()
        .open_or_create()
        .unwrap();
    let publisher = pubsub.publisher_builder().create().unwrap();
    let subscriber = pubsub.subscriber_builder().create().unwrap();
    let notifier = event.notifier_builder().create().unwrap();
    let listener = event.listener_builder().create().unwrap();
    let (mut loan, mut rest) = (0, 0);
    for tick in 0..1100u64 {
        let mut sample = None;
        let a = allocations_during(|| sample = Some(publisher.loan_uninit().unwrap()));
        let b = allocations_during(|| {
            let s = sample
                .take()
                .unwrap()
                .write_payload(RobotState::at_rest(tick, [0.0; NUM_JOINTS]));
            s.send().unwrap();
            notifier.notify().unwrap();
            assert!(subscriber.receive().unwrap().is_some());
            listener.try_wait(|_| {}).unwrap();
        });
        if tick >= 100 {
            loan += a;
            rest += b;
        }
    }
    assert_eq!(
        loan, 1000,
        "one allocation per loan (upstream); if this drops to 0, tighten the next test"
    );
    assert_eq!(rest, 0, "send, notify, receive and wait allocate nothing");
}

#[test]
fn ten_thousand_ticks_of_send_receive_and_control_allocate_nothing_of_their_own() {
    let instance = Instance::new(&unique_instance("alloc")).unwrap();
    let robot = Participant::new(&instance, services::ROBOT_SIDE_NODE).unwrap();
    let controller = Participant::new(&instance, "rt_controller").unwrap();
    let mut state_tx = robot.sender(&topics::ROBOT_STATE).unwrap();
    let cmd_rx = robot.receiver(&topics::ROBOT_COMMAND).unwrap();
    let state_rx = controller.receiver(&topics::ROBOT_STATE).unwrap();
    let mut cmd_tx = controller.sender(&topics::ROBOT_COMMAND).unwrap();
    let model =
        RobotModel::from_arm(&robot_model::ArmSource::builtin().compose().unwrap(), None).unwrap();
    let mut controller = Controller::new(model);
    let q0 = [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0];
    // A goal arrives half-way through the measured ticks: starting it allocates nothing.
    let approach = PrimitiveGoal {
        header: Header::default(),
        goal_id: 1,
        target: Pose {
            position: [0.5, 0.02, 0.12],
            rotation: [1.0, 0.0, 0.0, 0.0],
        },
        params: ApproachParams::default().encode(),
        timeout_ms: 100_000,
        kind: PrimitiveKind::Approach.to_raw(),
        bolt_index: 0,
    };
    let mut hop = LatencyHistogram::new("hop");
    // Traced as `--trace` traces the control loop, into a ring small enough to wrap.
    let mut trace = ThreadTrace::for_this_thread("control loop", 4096);
    let mut wait_start = trace.now();

    let mut tick_once = |tick: u64| {
        let mut state = RobotState::at_rest(tick, q0);
        state.q[2] += tick as f64 * 1e-6;
        state_tx.send(&state).unwrap();
        let got = state_rx
            .recv_timeout(Duration::from_secs(1))
            .unwrap()
            .unwrap();
        let woke = services::clock::monotonic_ns();
        hop.record_ns(woke.saturating_sub(got.header.stamp_ns));
        trace.hop(Hop::StateToController, tick, got.header.stamp_ns, woke);
        trace.span(Phase::WaitState, tick, wait_start, woke);
        let goal = (tick == 5_000).then_some(&approach);
        let out = controller.tick(&got, goal);
        let computed = trace.now();
        trace.span(Phase::Control, tick, woke, computed);
        cmd_tx.send(&out.command).unwrap();
        let published = trace.now();
        trace.span(Phase::PublishCommand, tick, computed, published);
        trace.span(Phase::Tick, tick, wait_start, published);
        wait_start = published;
        let back = cmd_rx
            .recv_timeout(Duration::from_secs(1))
            .unwrap()
            .unwrap();
        assert_eq!(back.header.tick, tick);
    };
    // Warm up: connections are set up on the first sends.
    for tick in 0..100 {
        tick_once(tick);
    }
    let ticks = 10_000u64;
    let allocated = allocations_during(|| (100..100 + ticks).for_each(&mut tick_once));
    let upstream = 2 * ticks; // two sends per tick, one iceoryx2 loan each
    assert_eq!(
        allocated,
        upstream,
        "{} allocations beyond iceoryx2's loans",
        allocated as i64 - upstream as i64
    );
    assert_eq!(hop.count(), 100 + ticks);
    // Four spans a tick, the ring keeping the newest 4,096 of them.
    assert_eq!(
        (trace.spans().len() as u64, trace.spans().dropped()),
        (4096, 4 * (100 + ticks) - 4096)
    );
    assert_eq!(
        controller.runner().running().map(|(_, id)| id),
        Some(1),
        "the goal was not running"
    );
}

/// Measures, snapshots and hands over 2,000 camera ticks of `hw` (most are dropped: the
/// render thread takes far longer than this loop) and returns the allocations made on this
/// thread meanwhile.
#[allow(clippy::unwrap_used)] // a helper of tests: a failed unwrap is a failed test
fn camera_ticks_allocations<H: RobotHardware>(hw: &mut H, test: &str) -> u64 {
    let instance = Instance::new(&unique_instance(test)).unwrap();
    let cfg = EpisodeConfig {
        ticks: 0,
        camera_period_ticks: 1,
        seed: 0,
        peers: Vec::new(),
        peer_timeout: Duration::from_secs(2),
        planner_timeout: Duration::from_secs(2),
        startup_timeout: Duration::from_secs(10),
        fail_at_tick: None,
        inject: None,
        render_cpus: None,
    };
    let cameras = hw.cameras().unwrap();
    let stop = ShutdownFlag::never();
    let mut render =
        RenderThread::start(cameras, &instance, "robot-cameras", &cfg, false, &stop).unwrap();
    render.wait_ready(Duration::from_secs(10)).unwrap();
    let mut tick_once = |k: u64| {
        let state = hw.measure(k);
        assert_eq!(state.header.tick, k);
        render.hand_over(k, |scene| hw.snapshot(scene));
        assert!(render.failure().is_none());
    };
    // Warm up, as the loop's first camera ticks do.
    (0..10).for_each(&mut tick_once);
    let allocated = allocations_during(|| (10..2_010).for_each(&mut tick_once));
    let outcome = render.finish(Duration::from_secs(30));
    assert_eq!(outcome.error, None);
    assert!(
        outcome.stats.is_some_and(|s| s.frames > 0),
        "no frame rendered"
    );
    allocated
}

#[test]
fn the_simulators_camera_tick_hand_over_allocates_nothing() {
    let scenario = sim::Scenario::load("obstacle").unwrap();
    let mut world = sim::World::from_scenario(&scenario, 0).unwrap();
    let mut hw = sim::realtime::RealtimeWorld::new(&mut world);
    assert_eq!(camera_ticks_allocations(&mut hw, "alloc-sim-cams"), 0);
}

#[test]
fn the_model_drivers_camera_tick_hand_over_allocates_nothing() {
    let mut driver =
        robot_driver::ModelDriver::new(robot_driver::Cell::builtin().unwrap()).unwrap();
    assert_eq!(
        camera_ticks_allocations(&mut driver, "alloc-driver-cams"),
        0
    );
}
