//! The `[cameras.wrist]` / `[cameras.global]` table of a scenario: image size, field of view,
//! range, mount; its checks and its pinhole intrinsics.

use shared_types::{CameraIntrinsics, DEPTH_MAX_HEIGHT, DEPTH_MAX_WIDTH};

/// `[cameras.wrist]` / `[cameras.global]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Image width, pixels (at most 128).
    pub width: u32,
    /// Image height, pixels (at most 128).
    pub height: u32,
    /// Horizontal field of view, deg.
    pub fov_deg: f64,
    /// Nearest return, m (closer surfaces give no return, as with a real depth sensor).
    pub min_range_m: f64,
    /// Farthest return, m.
    pub max_range_m: f64,
    /// Wrist camera: URDF frame (fixed to the last link) that is the optical frame.
    pub mount_frame: Option<String>,
    /// Wrist camera without `mount_frame`: optical frame origin in the flange frame, m, axes
    /// parallel to the flange (looking along the tool axis).
    pub offset_m: [f64; 3],
    /// Wrist camera without `mount_frame`: rotation of the optical frame from the flange
    /// axes, URDF roll-pitch-yaw, deg.
    pub offset_rpy_deg: [f64; 3],
    /// Global camera: height of the optical centre above the pack top, m, looking down at
    /// the pack centre.
    pub height_above_pack_m: f64,
}

impl Default for CameraSpec {
    /// The wrist default; a partly written `[cameras.global]` table takes its missing keys
    /// from here too (only `height_above_pack_m` matters to the global camera and is 1 m).
    fn default() -> Self {
        Self {
            height_above_pack_m: 1.0,
            ..Self::wrist_default()
        }
    }
}

impl CameraSpec {
    /// 64 x 64 wrist camera, 60 degrees.
    pub fn wrist_default() -> Self {
        Self {
            width: 64,
            height: 64,
            fov_deg: 60.0,
            min_range_m: 0.05,
            max_range_m: 2.0,
            mount_frame: None,
            offset_m: [0.0, 0.0, 0.0],
            offset_rpy_deg: [0.0; 3],
            height_above_pack_m: 0.0,
        }
    }

    /// 128 x 128 global camera, 60 degrees, 1 m above the pack.
    pub fn global_default() -> Self {
        Self {
            width: 128,
            height: 128,
            fov_deg: 60.0,
            min_range_m: 0.1,
            max_range_m: 3.0,
            mount_frame: None,
            offset_m: [0.0; 3],
            offset_rpy_deg: [0.0; 3],
            height_above_pack_m: 1.0,
        }
    }

    /// Checks the spec; on error the key and the reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if self.width == 0 || self.width as usize > DEPTH_MAX_WIDTH {
            return Err((
                "width",
                format!("must be 1 to {DEPTH_MAX_WIDTH}, got {}", self.width),
            ));
        }
        if self.height == 0 || self.height as usize > DEPTH_MAX_HEIGHT {
            return Err((
                "height",
                format!("must be 1 to {DEPTH_MAX_HEIGHT}, got {}", self.height),
            ));
        }
        if !(self.fov_deg > 1.0 && self.fov_deg < 170.0) {
            return Err((
                "fov_deg",
                format!("must be between 1 and 170, got {}", self.fov_deg),
            ));
        }
        if !(self.min_range_m >= 0.0 && self.max_range_m > self.min_range_m) {
            return Err((
                "max_range_m",
                format!(
                    "needs 0 <= min_range_m < max_range_m, got {} and {}",
                    self.min_range_m, self.max_range_m
                ),
            ));
        }
        Ok(())
    }

    /// Pinhole intrinsics: square pixels, principal point at the image centre.
    pub fn intrinsics(&self) -> CameraIntrinsics {
        let f = (self.width as f64 / 2.0) / (self.fov_deg.to_radians() / 2.0).tan();
        CameraIntrinsics {
            fx: f,
            fy: f,
            cx: (self.width as f64 - 1.0) / 2.0,
            cy: (self.height as f64 - 1.0) / 2.0,
        }
    }
}
