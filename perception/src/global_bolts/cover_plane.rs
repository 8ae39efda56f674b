//! The cover plane: sequential RANSAC finds the large planes of the mean image, the one
//! nearest the camera is the cover (the floor around the pack often has more pixels), and
//! weighted total least squares on its inliers refines it, with a noise scale from the
//! spread of their residuals so a sensor noisier than its model does not make the estimate
//! over-confident. Both steps are the geometry module's ([`search_plane`], [`refine_plane`]),
//! given this camera's per-pixel noise as the inlier band and the weights.

use nalgebra::Vector3;
use rand_core::SeedableRng;
use rand_xoshiro::SplitMix64;

use super::GlobalBoltsError;
use super::back_projection::BackProjection;
pub(super) use crate::geometry::Plane;
use crate::geometry::{PlaneSearch, refine_plane, search_plane};

/// RANSAC samples per plane.
const SEARCH_ITERATIONS: usize = 128;
/// Points scoring each candidate, about (a stride through the rest: every 8th of a 128 x 128
/// image).
const SCORE_POINTS: usize = 2048;
/// Planes looked for, at most (the floor, the cover and one more).
const MAX_PLANES: usize = 3;
/// Rounds of the weighted refinement, each with the inliers and noise scale of the last.
const REFINE_ROUNDS: usize = 4;

/// The fitted cover.
pub(super) struct Cover {
    /// The plane, normal towards the camera.
    pub(super) plane: Plane,
    /// Pixels of the final fit.
    pub(super) inliers: usize,
    /// Noise scale (>= 1) every model sigma is multiplied with.
    pub(super) scale: f64,
    /// Variance of the plane's offset, m^2.
    pub(super) offset_var: f64,
}

/// Coordinates on the cover: `e1` along world x projected on it (world y if the cover is
/// nearly upright), `e2 = normal x e1`, the origin `p0` below the camera centre.
pub(super) struct PlaneFrame {
    /// The cover's point below the camera centre, world, m.
    pub(super) p0: Vector3<f64>,
    /// First in-plane axis, world.
    pub(super) e1: Vector3<f64>,
    /// Second in-plane axis, world.
    pub(super) e2: Vector3<f64>,
}

impl PlaneFrame {
    /// The frame of `plane` for a camera at `origin`.
    pub(super) fn new(plane: &Plane, origin: &Vector3<f64>) -> Self {
        let n = plane.normal;
        let mut e1 = Vector3::x() - n * n.x;
        if e1.norm() < 1e-3 {
            e1 = Vector3::y() - n * n.y;
        }
        let e1 = e1.normalize();
        let e2 = n.cross(&e1);
        let p0 = origin - n * plane.height(origin);
        Self { p0, e1, e2 }
    }

    /// Plane coordinates of the world point `p`, m.
    pub(super) fn coords(&self, p: Vector3<f64>) -> [f64; 2] {
        let d = p - self.p0;
        [d.dot(&self.e1), d.dot(&self.e2)]
    }

    /// The world point of plane coordinates `c`, m.
    pub(super) fn world(&self, c: [f64; 2]) -> Vector3<f64> {
        self.p0 + self.e1 * c[0] + self.e2 * c[1]
    }
}

/// Where a ray from `origin` along `ray` meets `plane` offset by `h`, world.
pub(super) fn ray_at(
    origin: &Vector3<f64>,
    ray: &Vector3<f64>,
    plane: &Plane,
    h: f64,
) -> Vector3<f64> {
    let denom = plane.normal.dot(ray);
    let t = if denom.abs() > 1e-12 {
        (h - plane.height(origin)) / denom
    } else {
        0.0
    };
    origin + ray * t
}

/// The cover plane of the points, its inlier count, the noise scale and the variance of its
/// offset; [`GlobalBoltsError::NoPlane`] when no plane holds a tenth of the points.
pub(super) fn fit(pts: &BackProjection) -> Result<Cover, GlobalBoltsError> {
    let all: Vec<u32> = (0..pts.n as u32)
        .filter(|&i| pts.valid[i as usize])
        .collect();
    if all.len() < 3 {
        return Err(GlobalBoltsError::NoPlane);
    }
    let points = &pts.points[..];
    let min_inliers = (all.len() / 10).max(3);
    let eye = pts.view.origin;
    let search = PlaneSearch {
        iterations: SEARCH_ITERATIONS,
        score_points: SCORE_POINTS,
        viewpoint: eye,
        tilt: None,
    };
    // A fixed seed: the same mean image always gives the same samples.
    let mut rng = SplitMix64::seed_from_u64(0x9E37_79B9_7F4A_7C15);
    // A pixel is on a candidate within 3 sigma of its depth noise and a millimetre.
    let band = |plane: &Plane, i: u32| 3.0 * pts.normal_sigma(plane, i as usize) + 1e-3;
    let gate = |plane: &Plane, i: u32| plane.height(&points[i as usize]).abs() <= band(plane, i);
    let mut remaining = all.clone();
    let mut planes: Vec<(Plane, usize)> = Vec::new();
    for _ in 0..MAX_PLANES {
        if remaining.len() < min_inliers {
            break;
        }
        let Some((plane, _)) = search_plane(points, &remaining, &search, &mut rng, band) else {
            break;
        };
        let count = remaining.iter().filter(|&&i| gate(&plane, i)).count();
        if count < min_inliers {
            break;
        }
        planes.push((plane, count));
        remaining.retain(|&i| !gate(&plane, i));
    }
    // The nearest large plane is the cover.
    let (mut plane, _) = planes
        .into_iter()
        .min_by(|a, b| {
            a.0.height(&eye)
                .partial_cmp(&b.0.height(&eye))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .ok_or(GlobalBoltsError::NoPlane)?;

    // Weighted total least squares on the inliers (within 3 sigma, weights 1 / sigma^2),
    // noise scale from their residuals.
    let mut scale = 1.0;
    let mut inliers = 0;
    let mut wsum = 0.0;
    let mut residuals = Vec::with_capacity(all.len());
    for _ in 0..REFINE_ROUNDS {
        let sigma = |i: u32| scale * pts.normal_sigma(&plane, i as usize);
        let refined = refine_plane(
            points,
            &all,
            &plane,
            &eye,
            |i| 3.0 * sigma(i),
            |i| 1.0 / (sigma(i) * sigma(i)),
        )
        .ok_or(GlobalBoltsError::NoPlane)?;
        plane = refined.fit.plane;
        inliers = refined.fit.inliers;
        wsum = refined.weight;
        // Robust spread of the normalised residuals (1.4826 times their median
        // magnitude; the 3-sigma truncation of the inliers lowers it by about 1 %).
        residuals.clear();
        for &i in &all {
            let s = pts.normal_sigma(&plane, i as usize);
            let r = plane.height(&points[i as usize]);
            if r.abs() <= 3.0 * (scale * s) {
                residuals.push((r / s).abs());
            }
        }
        residuals.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        let mad = residuals.get(residuals.len() / 2).copied().unwrap_or(1.0);
        scale = (1.4826 * mad).max(1.0);
    }
    let offset_var = if wsum > 0.0 {
        scale * scale / wsum
    } else {
        0.0
    };
    Ok(Cover {
        plane,
        inliers,
        scale,
        offset_var,
    })
}
