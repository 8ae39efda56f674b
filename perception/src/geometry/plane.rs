//! The pack surface: a plane found among the points of a depth image by RANSAC and refined by
//! least squares over its inliers.
//!
//! Deterministic (a fixed-seed generator picks the samples), so the same frame gives the same
//! plane, and allocation-free: it reads the points in place. [`fit_plane`] is the wrist
//! camera's fit; its two steps, [`search_plane`] (RANSAC with a per-point inlier band) and
//! [`refine_plane`] (weighted least squares), are public so the global camera's cover fit
//! composes them with its own noise model.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use rand_core::Rng;
use rand_xoshiro::SplitMix64;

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

/// Points a plane is fitted to, addressed by index, read in place: the wrist camera keeps
/// them as `f32`, the global camera's mean image as `f64`.
pub trait PointSet {
    /// Point `i`, m.
    fn point(&self, i: u32) -> Vector3<f64>;
}

impl PointSet for [[f32; 3]] {
    fn point(&self, i: u32) -> Vector3<f64> {
        let p = self[i as usize];
        Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    }
}

impl PointSet for [Vector3<f64>] {
    fn point(&self, i: u32) -> Vector3<f64> {
        self[i as usize]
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

/// How [`search_plane`] looks for a plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSearch {
    /// Samples of three points tried.
    pub iterations: usize,
    /// At most about this many points score each candidate (a stride through the rest).
    pub score_points: usize,
    /// Candidate normals are turned towards this point (the camera centre), m.
    pub viewpoint: Vector3<f64>,
    /// A unit "up" and the cosine of the largest tilt from it a candidate's normal may have;
    /// `None` takes any.
    pub tilt: Option<(Vector3<f64>, f64)>,
}

/// A fitted plane and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The plane.
    pub plane: Plane,
    /// Points within the final inlier band.
    pub inliers: usize,
    /// Root-mean-square distance of the inliers from the plane, m (weighted, for a weighted
    /// fit).
    pub rms_m: f64,
}

/// The result of [`refine_plane`]: the fit and the sum of its inliers' weights, which a
/// weighted fit's offset variance needs (the number of inliers when every weight is 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedPlaneFit {
    /// The plane and its inliers.
    pub fit: PlaneFit,
    /// Sum of the inliers' weights.
    pub weight: f64,
}

/// Where [`search_plane`] draws its sample indices from.
pub trait IndexSampler {
    /// An index below `n` (n >= 1).
    fn below(&mut self, n: usize) -> usize;
}

/// The workspace's generator: a uniform index from the high bits of the next draw
/// (multiply-shift: no modulo of the low bits). Ours because rand_core has no ranges; `rand`
/// would be a dependency for this one line.
impl IndexSampler for SplitMix64 {
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The wrist camera's sample sequence (a 64-bit LCG, upper bits).
///
/// Kept, measured: drawing the wrist samples from SplitMix64 instead moves 10 of 80 test
/// frames' planes by one inlier (normals by up to 4.6e-6) and with them the belief stream of
/// every episode (`disasm run --scenario inaccurate --seed 11 --sigma-mm 3`: another belief
/// hash; the 14-bolt pack, seed 1: a Push of 12,275 ticks instead of 6,335), so every figure
/// the project shows (Figure 6 at 400 trials a point, the pack's 50 seeds) would have to be
/// run again. The global camera's cover fit, whose results do not move, uses SplitMix64.
#[derive(Debug, Clone)]
pub struct WristLcg(u64);

impl WristLcg {
    /// The generator with its fixed seed: the same frame always gives the same samples.
    pub fn new() -> Self {
        Self(0x05ee_d0f9_1a7e)
    }
}

impl Default for WristLcg {
    fn default() -> Self {
        Self::new()
    }
}

impl IndexSampler for WristLcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) as usize) % n.max(1)
    }
}

/// The candidate plane through three points of `which` that the most points support, with
/// that support; `None` with fewer than three points or no acceptable candidate. Point `i`
/// supports a candidate when it lies within `band(candidate, i)` of it; a stride through
/// `which` keeps about [`PlaneSearch::score_points`] of them scoring. Samples come from
/// `rng`, so a caller searching several times goes on with the same generator.
pub fn search_plane<P: PointSet + ?Sized>(
    points: &P,
    which: &[u32],
    search: &PlaneSearch,
    rng: &mut impl IndexSampler,
    band: impl Fn(&Plane, u32) -> f64,
) -> Option<(Plane, usize)> {
    if which.len() < 3 {
        return None;
    }
    let stride = which.len().div_ceil(search.score_points.max(1)).max(1);
    let viewpoint = &search.viewpoint;
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..search.iterations {
        let a = points.point(which[rng.below(which.len())]);
        let b = points.point(which[rng.below(which.len())]);
        let c = points.point(which[rng.below(which.len())]);
        let cross = (b - a).cross(&(c - a));
        let norm = cross.norm();
        // Three (nearly) collinear points fix no plane.
        if norm.is_nan() || norm < 1e-9 {
            continue;
        }
        let mut normal = cross / norm;
        if normal.dot(&(viewpoint - a)) < 0.0 {
            normal = -normal;
        }
        if let Some((up, min_cos)) = &search.tilt
            && normal.dot(up).abs() < *min_cos
        {
            continue;
        }
        let plane = Plane {
            normal,
            offset: normal.dot(&a),
        };
        let support = which
            .iter()
            .step_by(stride)
            .filter(|&&i| plane.height(&points.point(i)).abs() <= band(&plane, i))
            .count();
        if best.is_none_or(|(s, _)| support > s) {
            best = Some((support, plane));
        }
    }
    best.map(|(support, plane)| (plane, support))
}

/// Least-squares plane through the points of `which` within `band(i)` of `plane`, each
/// weighted by `weight(i)`, oriented towards `toward`, with the count, weighted RMS and
/// weight sum of those points about it; `None` with fewer than three of them or no positive
/// finite weight. One pass: the mean and the scatter matrix from running sums (in f64,
/// points within metres of the origin lose nothing that matters at sub-micrometre noise).
pub fn refine_plane<P: PointSet + ?Sized>(
    points: &P,
    which: &[u32],
    plane: &Plane,
    toward: &Vector3<f64>,
    band: impl Fn(u32) -> f64,
    weight: impl Fn(u32) -> f64,
) -> Option<WeightedPlaneFit> {
    let mut n = 0usize;
    let mut total = 0.0;
    let mut sum = Vector3::zeros();
    let mut sum_sq = Matrix3::zeros();
    for &i in which {
        let p = points.point(i);
        if plane.height(&p).abs() <= band(i) {
            let w = weight(i);
            n += 1;
            total += w;
            sum += p * w;
            sum_sq += p * p.transpose() * w;
        }
    }
    if n < 3 || !total.is_finite() || total <= 0.0 {
        return None;
    }
    let mean = sum / total;
    let cov = sum_sq / total - mean * mean.transpose();
    let eig = SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let mut normal: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
    if normal.dot(&(toward - mean)) < 0.0 {
        normal = -normal;
    }
    // The mean squared distance from the plane through the mean is n^T C n.
    let ms = normal.dot(&(cov * normal)).max(0.0);
    let offset = normal.dot(&mean);
    offset.is_finite().then_some(WeightedPlaneFit {
        fit: PlaneFit {
            plane: Plane { normal, offset },
            inliers: n,
            rms_m: ms.sqrt(),
        },
        weight: total,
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
    let min_cos = options.max_tilt_rad.cos();
    let search = PlaneSearch {
        iterations: options.iterations,
        score_points: options.score_points,
        viewpoint: *viewpoint,
        tilt: Some((*up, min_cos)),
    };
    let mut rng = WristLcg::new();
    let (plane, _) = search_plane(points, which, &search, &mut rng, |_, _| options.inlier_m)?;
    let refine = |plane: &Plane, band: f64| {
        refine_plane(points, which, plane, viewpoint, |_| band, |_| 1.0).map(|r| r.fit)
    };
    let first = refine(&plane, options.inlier_m)?;
    // A second pass with a band matched to the noise the first one found.
    let band = (4.0 * first.rms_m).clamp(0.5e-3, options.inlier_m);
    let fit = refine(&first.plane, band)?;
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
