//! The controller's tick under criterion, then its latency percentiles.
//!
//! `cargo bench -p rt_controller --bench tick` runs two criterion groups on
//! `sim/assets/xmate7.urdf` (tip `tool_tip`) at the `accurate` scenario's start posture (tool
//! pointing down above the bolt):
//! - `model`: `link_poses` + `jacobian` + `gravity_torques`;
//! - `tick`: one full control tick as the impedance test in the simulator runs it: the model,
//!   `CartesianImpedance::torques` toward a `CartesianTrajectory` sample, the gravity torques
//!   and tool tip for the safety layer, and `SafetyLayer::filter`.
//!
//! Criterion reports means and medians; a 1 kHz loop cares about the tail. So afterwards both
//! sections are timed one call at a time, 100 000 calls each, into an HDR histogram, and
//! p50 / p99 / p99.9 / max are printed with the cost of the timer itself (one `Instant::now()`
//! pair, included in every sample). Nothing is asserted: the machines are shared and noisy.
//! With `--test` (what `cargo test --benches` passes) every part runs briefly.
//!
//! The state is `RobotState::at_rest` at the start posture with a new tick number each call,
//! so the safety layer sees a fresh stream and takes its normal path; the trajectory sample
//! walks along a 145 mm move, one millisecond per call, and starts over at its end.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::Criterion;
use hdrhistogram::Histogram;
use nalgebra::{Isometry3, Translation3};
use rt_controller::impedance::{CartesianImpedance, ImpedanceGains};
use rt_controller::model::{JointVector, RobotModel};
use rt_controller::safety::{SafetyLayer, SafetyLimits, SpindleDuty};
use rt_controller::trajectory::{CartesianTrajectory, MotionLimits};
use shared_types::{JointCommand, NUM_JOINTS, RobotState};

/// The `accurate` scenario's `initial_q`: the tool points down 30 mm above the bolt.
const Q0: [f64; NUM_JOINTS] = [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0];

/// Calls timed one by one for the percentiles.
const TIMED_CALLS: usize = 100_000;

/// Everything one tick needs, built once.
struct Controller {
    model: RobotModel,
    law: CartesianImpedance,
    safety: SafetyLayer,
    trajectory: CartesianTrajectory,
    /// Trajectory samples before it starts over, one per millisecond.
    samples: u64,
    state: RobotState,
}

impl Controller {
    fn new() -> Self {
        let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/assets/xmate7.urdf");
        let model = match RobotModel::load(&urdf, Some("tool_tip")) {
            Ok(m) => m,
            Err(e) => panic!("{}: {e}", urdf.display()),
        };
        let limits = model.limits();
        let safety = SafetyLayer::new(SafetyLimits::from_drives(
            limits.effort.into(),
            limits.velocity.into(),
        ));
        let q0 = JointVector::from(Q0);
        let start = model.link_poses(&q0).tip;
        // Aside and up, as the impedance test's first leg.
        let t = start.translation.vector;
        let aside = Isometry3::from_parts(
            Translation3::new(t.x - 0.05, t.y + 0.08, t.z + 0.11),
            start.rotation,
        );
        let trajectory = CartesianTrajectory::new(start, aside, &MotionLimits::default());
        let samples = ((trajectory.duration() * 1000.0).ceil() as u64).max(1);
        Self {
            law: CartesianImpedance::new(ImpedanceGains::default(), q0),
            model,
            safety,
            trajectory,
            samples,
            state: RobotState::at_rest(0, Q0),
        }
    }

    /// The model's per-tick queries at the state's posture.
    fn model_only(&self) {
        let q = JointVector::from(black_box(&self.state).q);
        let poses = self.model.link_poses(&q);
        black_box(self.model.jacobian(&poses));
        black_box(self.model.gravity_torques(&poses));
    }

    /// One control tick: the command that answers the next state.
    fn tick(&mut self) -> JointCommand {
        self.state.header.tick += 1;
        let state = black_box(&self.state);
        let k = state.header.tick;
        let q = JointVector::from(state.q);
        let qd = JointVector::from(state.qd);
        let poses = self.model.link_poses(&q);
        let target = self.trajectory.sample((k % self.samples) as f64 * 1e-3);
        let tau = self
            .law
            .torques(&self.model, &poses, &q, &qd, &target, 1e-3);
        let mut request = JointCommand::zero(k);
        request.tau = tau.into();
        let gravity: [f64; NUM_JOINTS] = self.model.gravity_torques(&poses).into();
        let tip: [f64; 3] = poses.tip.translation.vector.into();
        self.safety
            .filter(state, &request, &gravity, &tip, SpindleDuty::Normal)
    }
}

fn criterion_groups(c: &mut Criterion, ctl: &mut Controller) {
    c.benchmark_group("model")
        .bench_function("link_poses + jacobian + gravity_torques", |b| {
            b.iter(|| ctl.model_only())
        });
    c.benchmark_group("tick").bench_function(
        "model + impedance + trajectory sample + safety filter",
        |b| b.iter(|| black_box(ctl.tick())),
    );
}

/// p50 / p99 / p99.9 / max of `calls` calls of `f`, each timed alone, microseconds.
fn percentiles(name: &str, calls: usize, mut f: impl FnMut()) {
    // 1 ns to 1 s at three significant digits: the bounds are constants that are valid.
    let Ok(mut hist) = Histogram::<u64>::new_with_bounds(1, 1_000_000_000, 3) else {
        panic!("histogram bounds");
    };
    for _ in 0..calls / 10 {
        f();
    }
    for _ in 0..calls {
        let start = Instant::now();
        f();
        let ns = start.elapsed().as_nanos() as u64;
        hist.saturating_record(ns.max(1));
    }
    let us = |ns: u64| ns as f64 / 1000.0;
    println!(
        "{name:<24} p50 {:7.3} us  p99 {:7.3} us  p99.9 {:7.3} us  max {:8.3} us  ({} calls)",
        us(hist.value_at_quantile(0.50)),
        us(hist.value_at_quantile(0.99)),
        us(hist.value_at_quantile(0.999)),
        us(hist.max()),
        hist.len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let listing = args.iter().any(|a| a == "--list");
    let brief = args.iter().any(|a| a == "--test");
    let mut ctl = Controller::new();

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    criterion_groups(&mut c, &mut ctl);
    c.final_summary();
    if listing {
        return;
    }

    let calls = if brief { 1_000 } else { TIMED_CALLS };
    println!("\none call at a time, Instant::now() around each (its cost is in every sample):");
    percentiles("timer alone", calls, || {});
    percentiles("model", calls, || ctl.model_only());
    percentiles("tick", calls, || {
        black_box(ctl.tick());
    });
    match ctl.safety.fault() {
        None => println!("safety layer: no fault, the ticks took the normal path"),
        Some(f) => println!("safety layer latched {f:?}: the ticks above measured a stop"),
    }
}
