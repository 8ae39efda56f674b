//! `perception`: the perception process of the set, and its offline commands.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use perception::dataset::Dataset;
use perception::geometry::WristGeometry;
use perception::neural::{ModelError, NeuralPredicates};
use services::ProcessArgs;

/// Answers every wrist depth frame with a belief about the same tick.
#[derive(Debug, Parser)]
#[command(name = "perception", version)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    common: ProcessArgs,
    #[command(flatten)]
    setup: Setup,
    /// Longest wait for the robot side to appear at start-up, ms.
    #[arg(long, default_value_t = 10_000)]
    startup_timeout_ms: u64,
}

/// What every command loads: the models and where the camera sits.
#[derive(Debug, clap::Args)]
struct Setup {
    /// Directory with `target_aim.onnx` and `target_clear.onnx` (default: the models the
    /// binary was built with, `perception/models/`).
    #[arg(long, global = true)]
    models: Option<PathBuf>,
    /// The arm and tool: where the wrist camera sits on the tool (the robot side must
    /// simulate or be this arm); default: the built-in arm and nutrunner.
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// The URDF link that is the wrist camera's optical frame.
    #[arg(long, global = true, default_value = "wrist_camera")]
    camera_link: String,
    /// The URDF link that is the tool frame (socket tip, z along the tool axis).
    #[arg(long, global = true, default_value = "tool_tip")]
    tool_link: String,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Accuracy, calibration error and confusion matrix of the neural predicates (and of the
    /// image-geometry predicates, as a baseline) on a data set written by `sim dataset`.
    Eval {
        /// The data set's directory.
        #[arg(long)]
        data: PathBuf,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Write the nets' input for every sample of a data set, as the nets see it, to
    /// `DIR/pillars.npy` (float32, samples x 7 x 32 x 32) and the samples without the pack
    /// top in view to `DIR/pillars.json`: what `perception/training/train.py` trains on.
    Pillars {
        /// The data set's directory.
        #[arg(long)]
        data: PathBuf,
    },
    /// Per-frame latency of both nets and of the geometric outputs, on the images of a data
    /// set, single-threaded: p50 and p99 over `--frames` frames after a warm-up.
    Bench {
        /// The data set's directory.
        #[arg(long)]
        data: PathBuf,
        /// Frames to time.
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
    },
}

impl Setup {
    fn geometry(&self) -> Result<WristGeometry, String> {
        self.arm_and_geometry().map(|(_, g)| g)
    }

    /// The arm's identity on the wire and the geometry of its wrist camera.
    fn arm_and_geometry(&self) -> Result<(shared_types::ArmId, WristGeometry), String> {
        let arm = self.arm.source().compose().map_err(|e| e.to_string())?;
        let id = shared_types::ArmId::new(arm.digest, arm.dof as u32, &arm.robot.name);
        let geometry = WristGeometry::from_arm(&arm, &self.camera_link, &self.tool_link)
            .map_err(|e| e.to_string())?;
        Ok((id, geometry))
    }

    fn nets(&self) -> Result<NeuralPredicates, ModelError> {
        match &self.models {
            Some(dir) => NeuralPredicates::load(dir),
            None => NeuralPredicates::built_in(),
        }
    }
}

/// Runs an offline command on the data set `data`; prints what it returns.
fn offline(data: &Path, run: impl FnOnce(&Dataset) -> Result<String, String>) -> ExitCode {
    match Dataset::open(data)
        .map_err(|e| e.to_string())
        .and_then(|d| run(&d))
    {
        Ok(out) => {
            println!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("perception: {e}");
            ExitCode::FAILURE
        }
    }
}

fn write_pillars(data: &Dataset, geometry: &mut WristGeometry) -> Result<String, String> {
    use perception::pillars::{PillarGrid, SHAPE};
    let per = SHAPE.iter().product::<usize>();
    let mut all = Vec::with_capacity(per * data.labels.len());
    let mut grid = PillarGrid::new();
    let mut no_pack_top = Vec::new();
    for i in 0..data.labels.len() {
        let frame = data.frame(i).map_err(|e| e.to_string())?;
        let built = geometry.estimate(&frame).is_ok() && grid.build(geometry);
        if !built {
            no_pack_top.push(i);
        }
        all.extend_from_slice(grid.as_slice());
    }
    let path = data.dir.join("pillars.npy");
    let shape = [data.labels.len(), SHAPE[1], SHAPE[2], SHAPE[3]];
    shared_types::dataset::write_npy_f32(&path, &shape, &all)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let json = data.dir.join("pillars.json");
    std::fs::write(
        &json,
        serde_json::json!({ "no_pack_top": no_pack_top }).to_string(),
    )
    .map_err(|e| format!("{}: {e}", json.display()))?;
    Ok(format!(
        "{} grids {shape:?} in {} ({} without the pack top)",
        data.labels.len(),
        path.display(),
        no_pack_top.len()
    ))
}

fn to_json(value: &impl serde::Serialize) -> Result<String, String> {
    serde_json::to_string_pretty(value).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let setup = &cli.setup;
    match &cli.command {
        Some(Command::Eval { data, json }) => {
            return offline(data, |d| {
                let report = perception::eval::evaluate(
                    d,
                    &mut setup.nets().map_err(|e| e.to_string())?,
                    &mut setup.geometry()?,
                )
                .map_err(|e| e.to_string())?;
                if *json {
                    to_json(&report)
                } else {
                    Ok(report.to_string())
                }
            });
        }
        Some(Command::Bench { data, frames, json }) => {
            return offline(data, |d| {
                let report = perception::bench::run(
                    d,
                    &mut setup.nets().map_err(|e| e.to_string())?,
                    &mut setup.geometry()?,
                    *frames,
                )
                .map_err(|e| e.to_string())?;
                if *json {
                    to_json(&report)
                } else {
                    Ok(report.to_string())
                }
            });
        }
        Some(Command::Pillars { data }) => {
            return offline(data, |d| write_pillars(d, &mut setup.geometry()?));
        }
        None => {}
    }
    let startup = Duration::from_millis(cli.startup_timeout_ms);
    let load = || -> Result<_, services::process::BodyError> {
        let inject = cli.common.injection("perception")?;
        let (arm, geometry) = cli.setup.arm_and_geometry()?;
        let nets = cli.setup.nets()?;
        tracing::info!("neural predicates from {}", nets.source());
        Ok((arm, geometry, nets, inject))
    };
    services::process::serve(
        "perception",
        "perception",
        &cli.common,
        load,
        |ctx, loaded| {
            let (arm, mut geometry, mut nets, inject) = loaded;
            perception::frame_loop::run(
                ctx,
                arm,
                &mut geometry,
                &mut nets,
                cli.common.peer_timeout(),
                startup,
                inject,
            )
        },
    )
}
