//! The real-time loop with its render thread, in-process, without peers: every camera tick's
//! snapshot is published or counted dropped, and a render thread that fails ends the episode
//! with its error.

#![allow(clippy::unwrap_used)] // helpers of tests, outside #[test] functions

use std::time::Duration;

use robot_side::{CameraRenderer, EpisodeConfig, Faults, RobotHardware};
use services::process::{BodyError, ProcessContext};
use services::{Instance, OpenError, Participant, ProcessReport, ShutdownFlag};
use shared_types::{DepthFrame, JointCommand, NUM_JOINTS, RobotState, TaskSpec};

/// An arm that stands still; its cameras fail at their `fail_at`-th frame.
struct StillArm {
    tick: u64,
    fail_at: Option<u64>,
}

struct Cameras {
    fail_at: Option<u64>,
    rendered: u64,
}

impl CameraRenderer for Cameras {
    type Scene = u64;
    type Ports = ();

    fn scene_buffer(&self) -> u64 {
        0
    }

    fn open_ports(&mut self, _: &Participant) -> Result<(), OpenError> {
        Ok(())
    }

    fn render(
        &mut self,
        tick: &u64,
        wrist: &mut DepthFrame,
        global: &mut DepthFrame,
    ) -> Result<(), BodyError> {
        self.rendered += 1;
        if self.fail_at == Some(self.rendered) {
            return Err(format!("no image for tick {tick}").into());
        }
        wrist.depth[0] = *tick as f32;
        global.depth[0] = *tick as f32;
        Ok(())
    }

    fn report(&self, report: &mut ProcessReport) {
        report.count("test_rendered", self.rendered);
    }
}

impl RobotHardware for StillArm {
    type Cameras = Cameras;

    fn torque_limits(&self) -> [f64; NUM_JOINTS] {
        [100.0; NUM_JOINTS]
    }

    fn task_spec(&self) -> Option<TaskSpec> {
        None
    }

    fn apply(&mut self, _: &JointCommand) {}

    fn brake(&mut self) {}

    fn step(&mut self) -> Result<(), BodyError> {
        self.tick += 1;
        Ok(())
    }

    fn measure(&mut self, tick: u64) -> RobotState {
        RobotState::at_rest(tick, [0.0; NUM_JOINTS])
    }

    fn cameras(&mut self) -> Result<Cameras, BodyError> {
        Ok(Cameras {
            fail_at: self.fail_at,
            rendered: 0,
        })
    }

    fn snapshot(&mut self, scene: &mut u64) {
        *scene = self.tick;
    }
}

fn run(test: &str, ticks: u64, fail_at: Option<u64>) -> (Result<(), BodyError>, ProcessReport) {
    let instance = Instance::new(&format!("rt-render-{test}-{}", std::process::id())).unwrap();
    let mut ctx = ProcessContext {
        participant: Participant::new(&instance, services::ROBOT_SIDE_NODE).unwrap(),
        stop: ShutdownFlag::never(),
        report: ProcessReport::new("robot", instance.as_str()),
        trace: services::trace::TraceSink::off(),
    };
    let cfg = EpisodeConfig {
        ticks,
        camera_period_ticks: 33,
        seed: 0,
        peers: Vec::new(),
        peer_timeout: Duration::from_secs(2),
        planner_timeout: Duration::from_secs(2),
        startup_timeout: Duration::from_secs(5),
        fail_at_tick: None,
        inject: None,
        render_cpus: None,
    };
    let mut arm = StillArm { tick: 0, fail_at };
    let result = robot_side::realtime::run(&mut ctx, &cfg, Faults::NONE, &mut arm);
    (result, ctx.report)
}

fn count(r: &ProcessReport, name: &str) -> u64 {
    *r.counters
        .get(name)
        .unwrap_or_else(|| panic!("no counter '{name}' in {:?}", r.counters))
}

#[test]
fn every_camera_tick_is_published_or_counted_as_dropped() {
    let (result, r) = run("all", 700, None);
    result.unwrap();
    assert_eq!(count(&r, "ticks"), 700);
    // Ticks 0, 33, ..., 693.
    assert_eq!(count(&r, "camera_ticks"), 22);
    assert_eq!(count(&r, "frames") + count(&r, "dropped_frames"), 22);
    assert_eq!(count(&r, "test_rendered"), count(&r, "frames"));
    // Present whatever their values (a loaded machine may overrun).
    count(&r, "camera_tick_overruns");
    let names: Vec<&str> = r.latency.iter().map(|h| h.name.as_str()).collect();
    assert!(
        names.contains(&"camera render") && names.contains(&"camera tick->frames"),
        "{names:?}"
    );
    assert!(
        r.realtime.iter().any(|l| l.starts_with("render thread")),
        "{:?}",
        r.realtime
    );
}

#[test]
fn a_failing_render_thread_ends_the_episode_with_its_error() {
    let (result, r) = run("fail", 60_000, Some(3));
    let e = result
        .expect_err("the episode went on without its cameras")
        .to_string();
    assert!(
        e.contains("render thread failed") && e.contains("no image for tick"),
        "{e}"
    );
    // Noticed within a few ticks of the third camera tick (66), not at the end (a
    // watchdog, not a bound on how soon).
    assert!(count(&r, "ticks") < 30_000, "{:?}", r.counters);
    assert_eq!(count(&r, "frames"), 2);
}
