//! Back-projection: every pixel of the mean image with a return becomes a world point with
//! its ray and the depth sigma of its mean, the input of every later step.

use nalgebra::Vector3;

use super::cover_plane::{Plane, ray_at};
use super::view::View;
use super::{GlobalAccumulator, GlobalBoltsConfig, GlobalBoltsError};

/// The mean image as world points, one per pixel (row-major).
pub(super) struct BackProjection {
    /// The camera.
    pub(super) view: View,
    /// Pixels of the image.
    pub(super) n: usize,
    /// World point of each pixel (mean depth), valid where `valid`.
    pub(super) points: Vec<Vector3<f64>>,
    /// World ray of each pixel (camera-z component 1).
    pub(super) rays: Vec<Vector3<f64>>,
    /// Depth sigma of each pixel's mean (model, before the noise scale), m.
    depth_sigma: Vec<f64>,
    /// Whether the pixel had a return.
    pub(super) valid: Vec<bool>,
}

impl BackProjection {
    /// The points of `acc`'s mean image seen through `view`, with the depth sigma of the
    /// config's noise model over the square root of each pixel's returns;
    /// [`GlobalBoltsError::Empty`] when no pixel has a return.
    pub(super) fn new(
        acc: &GlobalAccumulator,
        view: View,
        config: &GlobalBoltsConfig,
    ) -> Result<Self, GlobalBoltsError> {
        let n = view.width * view.height;
        let mut points = vec![Vector3::zeros(); n];
        let mut rays = vec![Vector3::zeros(); n];
        let mut depth_sigma = vec![0.0; n];
        let mut valid = vec![false; n];
        let mut any = false;
        for v in 0..view.height {
            for u in 0..view.width {
                let i = v * view.width + u;
                let r = view.ray(u, v);
                rays[i] = r;
                let (Some(&d), Some(&c)) = (acc.mean.get(i), acc.count.get(i)) else {
                    continue;
                };
                if c > 0 && d.is_finite() && d > 0.0 {
                    points[i] = view.origin + r * d;
                    depth_sigma[i] =
                        (config.noise.std_m + config.noise.std_per_m2 * d * d) / (c as f64).sqrt();
                    valid[i] = true;
                    any = true;
                }
            }
        }
        if !any {
            return Err(GlobalBoltsError::Empty);
        }
        Ok(Self {
            view,
            n,
            points,
            rays,
            depth_sigma,
            valid,
        })
    }

    /// Sigma of pixel `i`'s distance from `plane`, m (model, unscaled).
    pub(super) fn normal_sigma(&self, plane: &Plane, i: usize) -> f64 {
        (plane.normal.dot(&self.rays[i])).abs() * self.depth_sigma[i]
    }

    /// Pixel `i`'s ray meeting `plane`, world.
    pub(super) fn on_plane(&self, plane: &Plane, i: usize) -> Vector3<f64> {
        ray_at(&self.view.origin, &self.rays[i], plane, 0.0)
    }
}
