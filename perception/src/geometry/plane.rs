//! The pack surface: a plane found among the points of a depth image by RANSAC and refined by
//! least squares over its inliers.
//!
//! Deterministic (a fixed-seed generator picks the samples), so the same frame gives the same
//! plane, and allocation-free: it reads the points in place.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// A plane `normal . p = offset`, `normal` a unit vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing to the side the camera is on.
    pub normal: Vector3<f64>,
    /// Signed distance of the plane from the origin along `normal`, m.
    pub offset: f64,
}

impl Plane {
    /// Signed height of `p` above the plane (positive on the camera's side), m.
    pub fn height(&self, p: &Vector3<f64>) -> f64 {
        self.normal.dot(p) - self.offset
    }

    /// The point where the ray `origin + t dir` (t > 0) meets the plane lifted by `lift`,
    /// with its parameter `t`; `None` when the ray runs parallel to it or away from it.
    pub fn intersect(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        lift: f64,
    ) -> Option<(Vector3<f64>, f64)> {
        let denom = self.normal.dot(dir);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = (self.offset + lift - self.normal.dot(origin)) / denom;
        (t > 0.0).then(|| (origin + dir * t, t))
    }
}

/// Settings of [`fit_plane`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFitOptions {
    /// RANSAC samples tried.
    pub iterations: usize,
    /// A point within this distance of a candidate supports it, m.
    pub inlier_m: f64,
    /// Largest angle between the plane normal and `up`, rad.
    pub max_tilt_rad: f64,
    /// At most this many points score each candidate (a stride through the rest).
    pub score_points: usize,
}

impl Default for PlaneFitOptions {
    fn default() -> Self {
        Self {
            // The pack fills most of the image: with 70 % inliers, 32 samples all miss it
            // with a probability of 1e-5.
            iterations: 32,
            inlier_m: 2.0e-3,
            max_tilt_rad: 30f64.to_radians(),
            score_points: 512,
        }
    }
}

/// A fitted plane and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The plane.
    pub plane: Plane,
    /// Points within the final inlier band.
    pub inliers: usize,
    /// Root-mean-square distance of the inliers from the plane, m.
    pub rms_m: f64,
}

/// A small fixed-seed generator (64-bit LCG, upper bits), so the samples never change.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) as usize) % n.max(1)
    }
}

fn point(points: &[[f32; 3]], i: u32) -> Vector3<f64> {
    let p = points[i as usize];
    Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Least-squares plane through the points of `which` within `band` of `plane`, oriented
/// towards `toward`, with the count and RMS of those points about it. One pass: the mean and
/// the scatter matrix from running sums (in f64, points within metres of the origin lose
/// nothing that matters at sub-micrometre noise).
fn refine(
    points: &[[f32; 3]],
    which: &[u32],
    plane: &Plane,
    band: f64,
    toward: &Vector3<f64>,
) -> Option<PlaneFit> {
    let mut n = 0usize;
    let mut sum = Vector3::zeros();
    let mut sum_sq = Matrix3::zeros();
    for &i in which {
        let p = point(points, i);
        if plane.height(&p).abs() <= band {
            n += 1;
            sum += p;
            sum_sq += p * p.transpose();
        }
    }
    if n < 3 {
        return None;
    }
    let mean = sum / n as f64;
    let cov = sum_sq / n as f64 - mean * mean.transpose();
    let eig = SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let mut normal: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
    if normal.dot(&(toward - mean)) < 0.0 {
        normal = -normal;
    }
    // The mean squared distance from the plane through the mean is n^T C n.
    let ms = normal.dot(&(cov * normal)).max(0.0);
    Some(PlaneFit {
        plane: Plane {
            normal,
            offset: normal.dot(&mean),
        },
        inliers: n,
        rms_m: ms.sqrt(),
    })
}

/// The dominant plane among `points[which]` whose normal is within the tilt limit of `up`,
/// its normal turned towards `viewpoint` (the camera centre). `None` with fewer than three
/// points or no acceptable candidate.
pub fn fit_plane(
    points: &[[f32; 3]],
    which: &[u32],
    up: &Vector3<f64>,
    viewpoint: &Vector3<f64>,
    options: &PlaneFitOptions,
) -> Option<PlaneFit> {
    if which.len() < 3 {
        return None;
    }
    let min_cos = options.max_tilt_rad.cos();
    let stride = which.len().div_ceil(options.score_points.max(1)).max(1);
    let mut rng = Lcg(0x05ee_d0f9_1a7e);
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..options.iterations {
        let a = point(points, which[rng.below(which.len())]);
        let b = point(points, which[rng.below(which.len())]);
        let c = point(points, which[rng.below(which.len())]);
        let cross = (b - a).cross(&(c - a));
        let norm = cross.norm();
        if norm < 1e-9 {
            continue;
        }
        let mut normal = cross / norm;
        if normal.dot(&(viewpoint - a)) < 0.0 {
            normal = -normal;
        }
        if normal.dot(up).abs() < min_cos {
            continue;
        }
        let plane = Plane {
            normal,
            offset: normal.dot(&a),
        };
        let support = which
            .iter()
            .step_by(stride)
            .filter(|&&i| plane.height(&point(points, i)).abs() <= options.inlier_m)
            .count();
        if best.is_none_or(|(s, _)| support > s) {
            best = Some((support, plane));
        }
    }
    let (_, plane) = best?;
    let first = refine(points, which, &plane, options.inlier_m, viewpoint)?;
    // A second pass with a band matched to the noise the first one found.
    let band = (4.0 * first.rms_m).clamp(0.5e-3, options.inlier_m);
    let fit = refine(points, which, &first.plane, band, viewpoint)?;
    (fit.plane.normal.dot(up) >= min_cos).then_some(fit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_under_bumps_and_outliers_is_found_and_its_tilt_limited() {
        // A plane tilted 10 degrees about x at z = 0.1, with a block and a tall post on it.
        let tilt = 10f64.to_radians();
        let normal = Vector3::new(0.0, -tilt.sin(), -tilt.cos());
        let mut points = Vec::new();
        for i in 0..60 {
            for j in 0..60 {
                let (x, y) = (i as f64 * 0.002 - 0.06, j as f64 * 0.002 - 0.06);
                // z on the plane: normal . p = normal . (0, 0, 0.1).
                let z = (normal.dot(&Vector3::new(0.0, 0.0, 0.1)) - normal.y * y) / normal.z;
                let bump = if x > 0.0 && y > 0.0 {
                    0.01
                } else if x < -0.04 {
                    0.05
                } else {
                    0.0
                };
                let p = Vector3::new(x, y, z) + normal * bump;
                points.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        let which: Vec<u32> = (0..points.len() as u32).collect();
        let camera = Vector3::zeros();
        let up = Vector3::new(0.0, 0.0, -1.0);
        let fit = fit_plane(&points, &which, &up, &camera, &PlaneFitOptions::default()).unwrap();
        assert!(
            (fit.plane.normal - normal).norm() < 1e-5,
            "{}",
            fit.plane.normal
        );
        assert!((fit.plane.height(&Vector3::new(0.0, 0.0, 0.1))).abs() < 1e-6);
        assert!(fit.rms_m < 1e-6 && fit.inliers > 1800, "{fit:?}");
        // The camera is on the positive side.
        assert!(fit.plane.height(&camera) > 0.0);
        let strict = PlaneFitOptions {
            max_tilt_rad: 5f64.to_radians(),
            ..PlaneFitOptions::default()
        };
        assert!(fit_plane(&points, &which, &up, &camera, &strict).is_none());
        assert!(fit_plane(&points, &which[..2], &up, &camera, &strict).is_none());
    }
}
