//! The data-set files `sim dataset` writes and `perception eval` / `perception pillars`
//! read (and the `.npy` arrays both write): not a message of the bus, but a format two
//! processes' crates share, so it is defined once, here.

use std::path::Path;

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
    /// How offsets and gaps were drawn: `boundary` (the training mixture) or `uniform`.
    #[serde(default = "boundary")]
    pub sampling: String,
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

/// Writes `data` as a NumPy 1.0 `.npy` file of little-endian `float32` of `shape` (C order).
pub fn write_npy_f32(path: &Path, shape: &[usize], data: &[f32]) -> std::io::Result<()> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let dims = if dims.len() == 1 {
        format!("{},", dims[0])
    } else {
        dims.join(", ")
    };
    let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({dims}), }}");
    // Magic, version and length take 10 bytes; the header ends in '\n' at a multiple of 64.
    let pad = (10 + dict.len() + 1).next_multiple_of(64) - (10 + dict.len() + 1);
    let header = format!("{dict}{}\n", " ".repeat(pad));
    let mut out = Vec::with_capacity(10 + header.len() + 4 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(
        &u16::try_from(header.len())
            .unwrap_or(u16::MAX)
            .to_le_bytes(),
    );
    out.extend_from_slice(header.as_bytes());
    out.extend(data.iter().flat_map(|v| v.to_le_bytes()));
    std::fs::write(path, out)
}

fn boundary() -> String {
    "boundary".to_owned()
}
