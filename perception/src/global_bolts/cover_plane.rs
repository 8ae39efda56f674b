//! The cover plane: sequential RANSAC finds the large planes of the mean image, the one
//! nearest the camera is the cover (the floor around the pack often has more pixels), and
//! weighted total least squares on its inliers refines it, with a noise scale from the
//! spread of their residuals so a sensor noisier than its model does not make the estimate
//! over-confident.

use nalgebra::{Matrix3, Vector3};

use super::GlobalBoltsError;
use super::back_projection::BackProjection;

/// A plane `normal . p = offset`, normal towards the camera.
#[derive(Debug, Clone, Copy)]
pub(super) struct Plane {
    pub(super) normal: Vector3<f64>,
    offset: f64,
}

impl Plane {
    fn through(
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        c: &Vector3<f64>,
        eye: &Vector3<f64>,
    ) -> Option<Self> {
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len.is_nan() || len <= 1e-12 {
            return None;
        }
        Self::oriented(n / len, a, eye)
    }

    fn oriented(n: Vector3<f64>, p: &Vector3<f64>, eye: &Vector3<f64>) -> Option<Self> {
        let mut plane = Plane {
            normal: n,
            offset: n.dot(p),
        };
        if plane.distance(eye) < 0.0 {
            plane.normal = -plane.normal;
            plane.offset = -plane.offset;
        }
        plane.offset.is_finite().then_some(plane)
    }

    /// Signed distance of `p` from the plane, positive on the camera's side, m.
    pub(super) fn distance(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.offset
    }
}

/// Deterministic xorshift for RANSAC.
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n.max(1) as u64) as usize
    }
}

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
        let p0 = origin - n * plane.distance(origin);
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
        (h - plane.distance(origin)) / denom
    } else {
        0.0
    };
    origin + ray * t
}

/// The cover plane of the points, its inlier count, the noise scale and the variance of its
/// offset; [`GlobalBoltsError::NoPlane`] when no plane holds a tenth of the points.
pub(super) fn fit(pts: &BackProjection) -> Result<Cover, GlobalBoltsError> {
    let all: Vec<usize> = (0..pts.n).filter(|&i| pts.valid[i]).collect();
    if all.len() < 3 {
        return Err(GlobalBoltsError::NoPlane);
    }
    let min_inliers = (all.len() / 10).max(3);
    let eye = pts.view.origin;
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut remaining = all.clone();
    let mut planes: Vec<(Plane, usize)> = Vec::new();
    let gate = |plane: &Plane, i: usize| {
        plane.distance(&pts.points[i]).abs() <= 3.0 * pts.normal_sigma(plane, i) + 1e-3
    };
    for _ in 0..3 {
        if remaining.len() < min_inliers {
            break;
        }
        let stride = (remaining.len() / 2000).max(1);
        let mut best: Option<(Plane, usize)> = None;
        for _ in 0..128 {
            let a = remaining[rng.below(remaining.len())];
            let b = remaining[rng.below(remaining.len())];
            let c = remaining[rng.below(remaining.len())];
            let Some(plane) = Plane::through(&pts.points[a], &pts.points[b], &pts.points[c], &eye)
            else {
                continue;
            };
            let score = remaining
                .iter()
                .step_by(stride)
                .filter(|&&i| gate(&plane, i))
                .count();
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((plane, score));
            }
        }
        let Some((plane, _)) = best else { break };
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
            a.0.distance(&eye)
                .partial_cmp(&b.0.distance(&eye))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .ok_or(GlobalBoltsError::NoPlane)?;

    // Weighted total least squares on the inliers, noise scale from their residuals.
    let mut scale = 1.0;
    let mut inliers = 0;
    let mut wsum = 0.0;
    let mut residuals = Vec::with_capacity(all.len());
    for _ in 0..4 {
        let mut mean = Vector3::zeros();
        wsum = 0.0;
        inliers = 0;
        for &i in &all {
            let s = scale * pts.normal_sigma(&plane, i);
            if plane.distance(&pts.points[i]).abs() <= 3.0 * s {
                let wt = 1.0 / (s * s);
                mean += pts.points[i] * wt;
                wsum += wt;
                inliers += 1;
            }
        }
        if inliers < 3 || wsum.is_nan() || wsum <= 0.0 {
            return Err(GlobalBoltsError::NoPlane);
        }
        mean /= wsum;
        let mut cov = Matrix3::zeros();
        for &i in &all {
            let s = scale * pts.normal_sigma(&plane, i);
            if plane.distance(&pts.points[i]).abs() <= 3.0 * s {
                let d = pts.points[i] - mean;
                cov += d * d.transpose() / (s * s);
            }
        }
        let eig = cov.symmetric_eigen();
        let k = eig.eigenvalues.imin();
        let normal = eig.eigenvectors.column(k).into_owned();
        plane = Plane::oriented(normal, &mean, &eye).ok_or(GlobalBoltsError::NoPlane)?;
        // Robust spread of the normalised residuals (1.4826 times their median
        // magnitude; the 3-sigma truncation of the inliers lowers it by about 1 %).
        residuals.clear();
        for &i in &all {
            let s = scale * pts.normal_sigma(&plane, i);
            let r = plane.distance(&pts.points[i]);
            if r.abs() <= 3.0 * s {
                residuals.push((r / pts.normal_sigma(&plane, i)).abs());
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
