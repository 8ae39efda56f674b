//! A timing loop for `model --bench`: latency percentiles of the per-tick model queries.
//!
//! Not a test: latency is reported, never asserted (the machines are shared and jittery).
//! Joint positions and velocities change every iteration (a fixed-seed generator, so runs are
//! comparable) and results go through `black_box`, so nothing is hoisted out of the loop.
//! Each sample includes one `Instant::now()` pair (some tens of nanoseconds). The process runs
//! at normal priority here: the maximum shows the machine's preemption, not the model.

use std::hint::black_box;
use std::time::Instant;

use hdrhistogram::Histogram;
use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::SplitMix64;
use serde::Serialize;

use crate::{JointVector, RobotModel};

/// Percentiles of one measured section, microseconds.
#[derive(Clone, Debug, Serialize)]
pub struct LatencySummary {
    /// What was timed.
    pub name: &'static str,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Worst sample.
    pub max_us: f64,
}

/// The whole benchmark result.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// The processor (from /proc/cpuinfo where it exists) and the number of cores seen.
    pub machine: String,
    /// Iterations per section.
    pub iterations: usize,
    /// One entry per section.
    pub sections: Vec<LatencySummary>,
}

/// Joint values in [-scale, scale) from the workspace's seeded generator.
fn random_joints(rng: &mut SplitMix64, scale: f64) -> JointVector {
    JointVector::from_fn(|_, _| {
        let unit = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (unit * 2.0 - 1.0) * scale
    })
}

/// The percentiles of one section's samples, nanoseconds in, microseconds out.
fn summarize(name: &'static str, samples: &Histogram<u64>) -> LatencySummary {
    // Nanosecond resolution is all Instant gives; print no more digits than that.
    let us = |ns: u64| ns as f64 / 1000.0;
    LatencySummary {
        name,
        p50_us: us(samples.value_at_quantile(0.50)),
        p99_us: us(samples.value_at_quantile(0.99)),
        p999_us: us(samples.value_at_quantile(0.999)),
        max_us: us(samples.max()),
    }
}

/// "CPU model name, N cores" as far as the system tells.
fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// Positions, velocities and accelerations for one call.
fn draw(rng: &mut SplitMix64) -> (JointVector, JointVector, JointVector) {
    (
        random_joints(rng, 2.0),
        random_joints(rng, 1.0),
        random_joints(rng, 3.0),
    )
}

/// Times `iterations` calls of each section on `model`.
pub fn run(model: &RobotModel, iterations: usize) -> BenchReport {
    let iterations = iterations.max(1);
    let mut rng = SplitMix64::seed_from_u64(0x5eed);
    // 1 ns to 10 s at 3 significant digits: a sample is off by at most 0.1 %.
    let mut samples = match Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3) {
        Ok(h) => h,
        Err(e) => unreachable!("constant histogram bounds are valid: {e}"),
    };
    let mut sections = Vec::new();

    let mut time =
        |name: &'static str,
         samples: &mut Histogram<u64>,
         f: &mut dyn FnMut(&JointVector, &JointVector, &JointVector)| {
            // Warm-up, then one timed call per iteration.
            for _ in 0..1000 {
                let (q, qd, qdd) = draw(&mut rng);
                f(&q, &qd, &qdd);
            }
            samples.reset();
            for _ in 0..iterations {
                let (q, qd, qdd) = draw(&mut rng);
                let start = Instant::now();
                f(&q, &qd, &qdd);
                let ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
                samples.saturating_record(ns.max(1));
            }
            summarize(name, samples)
        };

    sections.push(time(
        "fk + jacobian + gravity",
        &mut samples,
        &mut |q, _, _| {
            let poses = model.link_poses(black_box(q));
            black_box(model.jacobian(&poses));
            black_box(model.gravity_torques(&poses));
        },
    ));
    sections.push(time("fk + rnea", &mut samples, &mut |q, qd, qdd| {
        let poses = model.link_poses(black_box(q));
        black_box(model.inverse_dynamics(&poses, black_box(qd), black_box(qdd)));
    }));
    sections.push(time(
        "fk + mass matrix (crba)",
        &mut samples,
        &mut |q, _, _| {
            let poses = model.link_poses(black_box(q));
            black_box(model.mass_matrix(&poses));
        },
    ));
    sections.push(time(
        "full tick: fk + J + g + rnea + M + cartesian M",
        &mut samples,
        &mut |q, qd, qdd| {
            let poses = model.link_poses(black_box(q));
            let jac = model.jacobian(&poses);
            black_box(model.gravity_torques(&poses));
            black_box(model.inverse_dynamics(&poses, black_box(qd), black_box(qdd)));
            let m = model.mass_matrix(&poses);
            black_box(model.cartesian_mass_matrix(&m, &jac));
        },
    ));
    BenchReport {
        machine: machine_description(),
        iterations,
        sections,
    }
}
