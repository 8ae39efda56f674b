//! `perception`: the perception process of the set.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use perception::geometry::{CameraMount, GeometryConfig, WristGeometry};
use services::ProcessArgs;

/// Answers every wrist depth frame with a belief about the same tick.
#[derive(Debug, Parser)]
#[command(name = "perception", version)]
struct Cli {
    #[command(flatten)]
    common: ProcessArgs,
    /// Longest wait for the robot side to appear at start-up, ms.
    #[arg(long, default_value_t = 10_000)]
    startup_timeout_ms: u64,
    /// The arm's URDF: where the wrist camera sits on the tool (the robot side must
    /// simulate or be this arm).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../sim/assets/xmate7.urdf"))]
    urdf: PathBuf,
    /// The URDF link that is the wrist camera's optical frame.
    #[arg(long, default_value = "wrist_camera")]
    camera_link: String,
    /// The URDF link that is the tool frame (socket tip, z along the tool axis).
    #[arg(long, default_value = "tool_tip")]
    tool_link: String,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let startup = Duration::from_millis(cli.startup_timeout_ms);
    services::process::run("perception", &cli.common, |ctx| {
        let mount = CameraMount::from_urdf(&cli.urdf, &cli.camera_link, &cli.tool_link)?;
        let mut geometry = WristGeometry::new(mount, GeometryConfig::default());
        perception::frame_loop::run(ctx, &mut geometry, cli.common.peer_timeout(), startup)
    })
}
