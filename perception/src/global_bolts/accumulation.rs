//! Accumulation: the per-pixel running mean of the global camera's depth while the scene
//! stands still, so the estimate works on an image whose noise shrinks with the frames.

use shared_types::{CameraId, DEPTH_MAX_PIXELS, DepthFrame};

use super::view::{View, same_pose};
use super::{GlobalBoltsConfig, GlobalBoltsError, GlobalEstimate, estimate};

/// Per-pixel running mean of the global camera's depth over the frames given to it.
///
/// The buffers (one `f64` mean and one `u32` count per pixel, at the largest frame size)
/// are allocated by [`GlobalAccumulator::new`]; [`GlobalAccumulator::add`] allocates
/// nothing. The first frame fixes the size, intrinsics and camera pose; later frames must
/// match them.
#[derive(Debug, Clone)]
pub struct GlobalAccumulator {
    pub(super) view: Option<View>,
    /// Mean depth of each pixel, m (0 where `count` is 0).
    pub(super) mean: Vec<f64>,
    /// Valid returns of each pixel.
    pub(super) count: Vec<u32>,
    pub(super) frames: u32,
}

impl Default for GlobalAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl GlobalAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self {
            view: None,
            mean: vec![0.0; DEPTH_MAX_PIXELS],
            count: vec![0; DEPTH_MAX_PIXELS],
            frames: 0,
        }
    }

    /// Frames added since construction or [`GlobalAccumulator::reset`].
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Forgets all frames and the camera geometry (after the camera moved).
    pub fn reset(&mut self) {
        self.view = None;
        self.mean.fill(0.0);
        self.count.fill(0);
        self.frames = 0;
    }

    /// Mean depth (m) and number of valid returns of pixel `(u, v)`; `None` outside the
    /// image or before the first frame. The mean is 0 where the count is 0.
    pub fn pixel(&self, u: usize, v: usize) -> Option<(f64, u32)> {
        let view = self.view.as_ref()?;
        if u >= view.width || v >= view.height {
            return None;
        }
        let i = v * view.width + u;
        Some((*self.mean.get(i)?, *self.count.get(i)?))
    }

    /// Adds a global frame; returns its number of valid pixels (finite, positive depth).
    /// Refuses a frame of another camera, size, intrinsics or pose than the first, and a
    /// malformed one; a refused frame leaves the mean unchanged.
    pub fn add(&mut self, frame: &DepthFrame) -> Result<usize, GlobalBoltsError> {
        match frame.camera() {
            Ok(CameraId::Global) => {}
            _ => return Err(GlobalBoltsError::WrongCamera(frame.camera_id)),
        }
        let pixels = frame
            .pixels()
            .ok_or(GlobalBoltsError::BadFrame("size beyond capacity"))?;
        let (w, h) = (frame.width as usize, frame.height as usize);
        if w == 0 || h == 0 {
            return Err(GlobalBoltsError::BadFrame("zero size"));
        }
        let view = match &self.view {
            Some(view) => {
                if view.width != w || view.height != h {
                    return Err(GlobalBoltsError::SizeMismatch {
                        want: [view.width as u32, view.height as u32],
                        got: [frame.width, frame.height],
                    });
                }
                if view.k != frame.intrinsics {
                    return Err(GlobalBoltsError::IntrinsicsMismatch);
                }
                if !same_pose(&view.pose, &frame.camera_pose) {
                    return Err(GlobalBoltsError::PoseMismatch);
                }
                *view
            }
            None => View::of_frame(frame, w, h)?,
        };
        let mut valid = 0;
        for ((d, m), n) in pixels.iter().zip(&mut self.mean).zip(&mut self.count) {
            if d.is_finite() && *d > 0.0 {
                *n = n.saturating_add(1);
                *m += (*d as f64 - *m) / *n as f64;
                valid += 1;
            }
        }
        self.view = Some(view);
        self.frames = self.frames.saturating_add(1);
        Ok(valid)
    }

    /// Bolt heads, unknown objects and the cover plane from the mean image (see the module
    /// documentation). Allocates its working images; takes a few milliseconds.
    pub fn estimate(&self, config: &GlobalBoltsConfig) -> Result<GlobalEstimate, GlobalBoltsError> {
        config.validate()?;
        let view = self.view.ok_or(GlobalBoltsError::Empty)?;
        estimate(self, view, config)
    }
}
