//! The data-set files `sim dataset` writes and `perception eval` / `perception pillars`
//! read: not a message of the bus, but a format two processes' crates share, so it is
//! defined once, here.

use crate::CameraIntrinsics;

/// `meta.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DatasetMeta {
    /// Version of the layout and label definitions (`sim::dataset::FORMAT_VERSION`).
    pub format_version: u32,
    /// The scenario file.
    pub scenario: String,
    /// Seed of the set.
    pub seed: u64,
    /// Samples.
    pub n: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Pinhole intrinsics of the images, pixels.
    pub intrinsics: CameraIntrinsics,
    /// `target_aim` threshold: the engagement tolerance, mm.
    pub engagement_tolerance_mm: f64,
    /// `target_clear` zone radius around the bolt axis, mm.
    pub clearance_zone_radius_mm: f64,
    /// Hover height range, mm.
    pub hover_mm: [f64; 2],
    /// Depth noise of the images (the scenario's).
    pub depth_std_m: f64,
    /// See `depth_std_m`.
    pub depth_std_per_m2: f64,
    /// See `depth_std_m`.
    pub dropout: f64,
    /// Samples with `target_aim` true.
    pub aim_true: usize,
    /// Samples with `target_clear` true.
    pub clear_true: usize,
}
