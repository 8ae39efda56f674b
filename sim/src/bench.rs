//! `sim bench`: the world's real-time factor and the cost of a depth render, in-process and
//! without the bus, so the number says what the physics and the cameras cost on this
//! machine, apart from transport and peers.
//!
//! Each scene runs 10 s of sim time with a fixed-torque controller stub (the gravity torques
//! at the start posture, computed once: the controller costs nothing) and both cameras at
//! the scenario's rate. Render times are the median and the max of 200 renders of each
//! camera. Numbers only; nothing is asserted (shared machines are noisy).

use std::fmt;
use std::time::Instant;

use shared_types::{CameraId, DepthFrame, JointCommand};

use crate::scenario::{Scenario, ScenarioError};
use crate::world::{World, WorldBuildError};

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A shipped scenario did not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Its world could not be built.
    #[error("scenario '{scene}': {source}")]
    World {
        /// The scenario.
        scene: String,
        /// Why (boxed: it is large and rare).
        source: Box<WorldBuildError>,
    },
    /// No frame buffer could be made.
    #[error("cannot allocate a depth frame")]
    Frame,
}

/// Real-time factor of one scene.
#[derive(Debug, Clone)]
pub struct SceneResult {
    /// Scenario name.
    pub scene: String,
    /// Bolts and obstacles in it.
    pub bolts: usize,
    /// Obstacles in it.
    pub obstacles: usize,
    /// Ticks stepped.
    pub ticks: u64,
    /// Whether both cameras rendered at the scenario rate.
    pub cameras: bool,
    /// Wall time, s.
    pub wall_s: f64,
    /// How far the tool tip drifted under the stub, mm (a sanity check of the stub).
    pub drift_mm: f64,
}

impl SceneResult {
    /// Sim time over wall time.
    pub fn real_time_factor(&self) -> f64 {
        self.ticks as f64 / 1000.0 / self.wall_s
    }
}

impl fmt::Display for SceneResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}{}: {} bolts, {} obstacles, {} ticks in {:.3} s wall, {:.1} us/tick, tool drift {:.1} mm",
            self.scene,
            if self.cameras {
                ", cameras at the scenario rate"
            } else {
                ", no cameras"
            },
            self.bolts,
            self.obstacles,
            self.ticks,
            self.wall_s,
            self.wall_s * 1e6 / self.ticks.max(1) as f64,
            self.drift_mm
        )?;
        write!(f, "real-time factor: {:.1}", self.real_time_factor())
    }
}

/// Median and max of one camera's renders.
#[derive(Debug, Clone)]
pub struct RenderResult {
    /// Which camera, e.g. `64x64 wrist`.
    pub label: String,
    /// Median, ms.
    pub median_ms: f64,
    /// Max, ms.
    pub max_ms: f64,
}

impl fmt::Display for RenderResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "depth render {}: median {:.3} ms, max {:.3} ms",
            self.label, self.median_ms, self.max_ms
        )
    }
}

fn world(name: &str) -> Result<(Scenario, World), BenchError> {
    let s = Scenario::load(name)?;
    let w = World::from_scenario(&s, 1).map_err(|source| BenchError::World {
        scene: name.to_owned(),
        source: Box::new(source),
    })?;
    Ok((s, w))
}

/// Steps scene `name` for `seconds` of sim time under the gravity stub, with or without
/// the cameras.
pub fn real_time_factor(
    name: &str,
    seconds: u64,
    cameras: bool,
) -> Result<SceneResult, BenchError> {
    let (s, mut w) = world(name)?;
    let mut cmd = JointCommand::zero(0);
    cmd.tau = w.gravity_torques();
    let period = s.camera_period_ticks().max(1);
    let mut frame = Box::new(DepthFrame::empty(CameraId::Wrist, 1, 1).ok_or(BenchError::Frame)?);
    let ticks = seconds * 1000;
    let start_tip = w.socket_tip_pose().translation;
    let start = Instant::now();
    for t in 0..ticks {
        let _state = w.measure(t);
        if cameras && t % period == 0 {
            w.render(CameraId::Wrist, &mut frame);
            w.render(CameraId::Global, &mut frame);
        }
        cmd.header.tick = t;
        w.apply(&cmd);
        w.step();
    }
    let wall_s = start.elapsed().as_secs_f64();
    Ok(SceneResult {
        scene: name.to_owned(),
        bolts: w.bolts().len(),
        obstacles: s.obstacles.len(),
        ticks,
        cameras,
        wall_s,
        drift_mm: (w.socket_tip_pose().translation - start_tip).length() * 1e3,
    })
}

/// Median and max of `n` renders of each camera of the `obstacle` scene.
pub fn render_times(n: usize) -> Result<Vec<RenderResult>, BenchError> {
    let (_, mut w) = world("obstacle")?;
    let mut frame = Box::new(DepthFrame::empty(CameraId::Wrist, 1, 1).ok_or(BenchError::Frame)?);
    let n = n.max(1);
    let mut out = Vec::new();
    for camera in [CameraId::Wrist, CameraId::Global] {
        let mut times: Vec<f64> = (0..n)
            .map(|_| {
                let t = Instant::now();
                w.render(camera, &mut frame);
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let label = format!(
            "{}x{} {}",
            frame.width,
            frame.height,
            match camera {
                CameraId::Wrist => "wrist",
                CameraId::Global => "global",
            }
        );
        out.push(RenderResult {
            label,
            median_ms: times[n / 2],
            max_ms: times[n - 1],
        });
    }
    Ok(out)
}

/// Runs the benchmark and prints it: `accurate` and `pack` with the cameras, then (with
/// `extended`) `obstacle` and the scenes without cameras, then the render times and the
/// machine.
pub fn run(extended: bool) -> Result<(), BenchError> {
    println!("machine: {}", services::machine::Machine::detect());
    let mut scenes = vec![("accurate", true), ("pack", true)];
    if extended {
        scenes.extend([("obstacle", true), ("accurate", false), ("pack", false)]);
    }
    for (name, cameras) in scenes {
        println!("{}", real_time_factor(name, 10, cameras)?);
    }
    for r in render_times(200)? {
        println!("{r}");
    }
    Ok(())
}
