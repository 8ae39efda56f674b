//! The world an episode starts in, as the simulator reports it (`sim scene -- ARGS`, JSON):
//! what a viewer needs to draw the scene beside the bus messages, without linking the
//! simulator or parsing its options again.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::Pose;

/// The scene at the start of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneStart {
    /// The pack's box centre, world, m.
    pub pack_centre: [f64; 3],
    /// The pack's full size, m.
    pub pack_size: [f64; 3],
    /// A bolt head's width across flats and height, m.
    pub head: [f64; 2],
    /// Every bolt's head top, world, m.
    pub bolts: Vec<[f64; 3]>,
    /// The target bolt's index.
    pub target_bolt: usize,
    /// Every obstacle: its pose and the box it fills.
    pub obstacles: Vec<ObstacleStart>,
    /// Where the arm comes from.
    pub arm: ArmFiles,
}

/// One obstacle at the start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleStart {
    /// Its pose, world.
    pub pose: Pose,
    /// The box it fills (a block's size; a nut's or a lying bolt's bounds), m.
    pub size: [f64; 3],
}

/// The arm's sources as the options every process takes (`--urdf`, `--flange`, `--tool`,
/// `--package-path`): none for the built-in ones. Another process composes the same arm
/// from them.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmFiles {
    /// The URDF file; none for the built-in arm.
    pub urdf: Option<PathBuf>,
    /// The tool's flange link; none for the end of the chain.
    pub flange: Option<String>,
    /// The tool file; none for the built-in tool.
    pub tool: Option<PathBuf>,
    /// Mesh package folders.
    pub package_paths: Vec<PathBuf>,
}
