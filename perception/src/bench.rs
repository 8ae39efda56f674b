//! `perception bench`: what a wrist frame costs, single-threaded, on real images.
//!
//! Times both nets together, their input (the pillar grid) and the geometric outputs (bolt
//! offset and obstacles) on the images of a data set, cycling through them, after a warm-up
//! of one pass over the first images. `perception/bench/compare.py` runs this and the same
//! models in onnxruntime in one go.

use serde::Serialize;
use services::LatencySummary;
use services::clock::monotonic_ns;

use crate::dataset::{Dataset, DatasetError};
use crate::eval::EvalError;
use crate::geometry::WristGeometry;
use crate::neural::NeuralPredicates;

/// Frames run before timing starts.
const WARM_UP: usize = 50;
/// Images held in memory and cycled through.
const MAX_IMAGES: usize = 200;

/// What `perception bench` prints.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Frames timed.
    pub frames: usize,
    /// Both nets on one frame's pillar grid: what onnxruntime is compared with.
    pub nets: LatencySummary,
    /// The pillar grid, the nets' input, from the geometry's points.
    pub grid: LatencySummary,
    /// The geometric outputs on one frame.
    pub geometry: LatencySummary,
    /// Both together: a frame's perception compute.
    pub frame: LatencySummary,
}

/// Times `frames` frames of `data`.
pub fn run(
    data: &Dataset,
    nets: &mut NeuralPredicates,
    geometry: &mut WristGeometry,
    frames: usize,
) -> Result<BenchReport, EvalError> {
    let images = (0..data.labels.len().min(MAX_IMAGES))
        .map(|i| data.frame(i))
        .collect::<Result<Vec<_>, DatasetError>>()?;
    if images.is_empty() {
        return Err(EvalError::Dataset(DatasetError::Json {
            path: data.dir.join("labels.jsonl"),
            line: 0,
            reason: "no samples to time".into(),
        }));
    }
    let mut h_nets = services::LatencyHistogram::new("both nets");
    let mut h_grid = services::LatencyHistogram::new("pillar grid");
    let mut h_geometry = services::LatencyHistogram::new("geometry");
    let mut h_frame = services::LatencyHistogram::new("frame");
    for k in 0..WARM_UP + frames {
        let frame = &images[k % images.len()];
        let t0 = monotonic_ns();
        // A frame without a head is a result too: its cost counts.
        let _ = geometry.estimate(frame);
        let t1 = monotonic_ns();
        let grid = nets.build_grid(geometry);
        let t2 = monotonic_ns();
        if grid && let Err(source) = nets.run_nets(frame.header.tick) {
            return Err(EvalError::Model {
                index: k % images.len(),
                source,
            });
        }
        let t3 = monotonic_ns();
        if k >= WARM_UP {
            h_geometry.record_ns(t1 - t0);
            h_grid.record_ns(t2 - t1);
            if grid {
                h_nets.record_ns(t3 - t2);
            }
            h_frame.record_ns(t3 - t0);
        }
    }
    Ok(BenchReport {
        frames,
        nets: h_nets.summary(),
        grid: h_grid.summary(),
        geometry: h_geometry.summary(),
        frame: h_frame.summary(),
    })
}

impl std::fmt::Display for BenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{} frames, one thread (tract)", self.frames)?;
        writeln!(
            f,
            "{:<10} {:>10} {:>10} {:>10}",
            "stage", "p50 us", "p99 us", "max us"
        )?;
        for (name, s) in [
            ("both nets", &self.nets),
            ("grid", &self.grid),
            ("geometry", &self.geometry),
            ("frame", &self.frame),
        ] {
            writeln!(
                f,
                "{:<10} {:>10.1} {:>10.1} {:>10.1}",
                name, s.p50_us, s.p99_us, s.max_us
            )?;
        }
        Ok(())
    }
}
