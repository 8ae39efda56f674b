//! Sub-pixel fit of the bolt head's hexagon to the points its side faces show.
//!
//! The centroid of the top-face pixels alone is limited by the pixel grid: the face spans only
//! 20-30 pixels of a 64 x 64 image, and every pixel on its rim that falls in or out moves the
//! centroid by a quarter of a millimetre. A pixel that sees a *side* face of the head (between
//! the pack and the top) sees a point of the hexagon's outline: its measured point, dropped
//! onto the pack plane, lies on the hexagon (the faces are vertical), and where it lies varies
//! continuously with the head's position. The fit finds the centre `c` and turn `phi` of a
//! hexagon of known size that puts those points on its outline, by Gauss-Newton from the
//! centroid over several starting turns, every point with the depth noise as its residual's
//! scale and Huber weights so a stray point does not pull. The centroid enters as a prior, so
//! a frame that shows little of the side faces (a far view, a low resolution) stays near it.
//!
//! Tried and dropped: silhouette constraints (top-face rays inside the hexagon, pack rays
//! outside), exact without depth noise, but with it the pixels at the face edges are labelled
//! by noisy heights and the constraints pulled the fit off more than they helped; and a
//! per-point noise scale from each ray's angle to the face, which made a few points
//! overconfident and the tail worse than one scale for all.

use nalgebra::{Matrix3, Vector2, Vector3};

/// The fitted hexagon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexFit {
    /// Centre, plane coordinates, m.
    pub centre: Vector2<f64>,
    /// Turn of a corner from the first plane axis, rad, in [0, 60 deg).
    pub phi: f64,
    /// One-sigma uncertainty of `centre` along the plane axes, m.
    pub std: Vector2<f64>,
}

/// Settings of [`fit_hex`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexFitOptions {
    /// One-sigma noise of a side point across its face, m (about the depth noise as it shows
    /// in heights above the plane: the plane fit's RMS).
    pub point_std_m: f64,
    /// Turns tried as starting points.
    pub starts: usize,
    /// Gauss-Newton iterations per start, and again for the best.
    pub iterations: usize,
}

/// The outward normal angle of face `k` of a hexagon with a corner at angle `phi`.
fn face_angle(phi: f64, k: usize) -> f64 {
    phi + std::f64::consts::FRAC_PI_6 + k as f64 * std::f64::consts::FRAC_PI_3
}

/// Signed distance (polygon norm) of `q` from the hexagon of flat-to-flat `across` at `c`
/// turned by `phi`, and the face it is nearest to: positive outside.
fn signed_distance(q: &Vector2<f64>, c: &Vector2<f64>, phi: f64, across: f64) -> (f64, usize) {
    let d = q - c;
    let mut best = (f64::NEG_INFINITY, 0);
    for k in 0..6 {
        let (s, co) = face_angle(phi, k).sin_cos();
        let along = d.x * co + d.y * s;
        if along > best.0 {
            best = (along, k);
        }
    }
    (best.0 - 0.5 * across, best.1)
}

/// Gradient in (cx, cy, phi) of the distance of `q` from face `k`.
fn face_gradient(q: &Vector2<f64>, c: &Vector2<f64>, phi: f64, k: usize) -> Vector3<f64> {
    let (s, co) = face_angle(phi, k).sin_cos();
    let d = q - c;
    Vector3::new(-co, -s, -d.x * s + d.y * co)
}

/// Huber weight of a normalised residual.
fn huber(r: f64) -> f64 {
    const K: f64 = 1.5;
    if r.abs() <= K { 1.0 } else { K / r.abs() }
}

/// Fits the hexagon of flat-to-flat `across` to the side-face points `points` (plane
/// coordinates, m), starting from and pulled towards `start` (the top-face centroid, one-sigma
/// `start_std` per axis, m). `None` only when the normal equations are singular.
pub fn fit_hex(
    points: &[Vector2<f64>],
    start: Vector2<f64>,
    start_std: f64,
    across: f64,
    options: &HexFitOptions,
) -> Option<HexFit> {
    let prior = 1.0 / start_std.max(1e-6).powi(2);
    let sigma = options.point_std_m.max(1e-6);
    // One Gauss-Newton run from (c, phi): the parameters, the cost, the information matrix.
    let run = |mut c: Vector2<f64>, mut phi: f64| {
        let mut info = Matrix3::zeros();
        let mut cost = 0.0;
        for it in 0..=options.iterations {
            let d = c - start;
            let mut h = Matrix3::from_diagonal(&Vector3::new(prior, prior, 0.0));
            let mut g = Vector3::new(d.x * prior, d.y * prior, 0.0);
            cost = prior * d.norm_squared();
            for p in points {
                let (r, k) = signed_distance(p, &c, phi, across);
                let w = huber(r / sigma) / (sigma * sigma);
                let grad = face_gradient(p, &c, phi, k);
                h += grad * grad.transpose() * w;
                g += grad * (r * w);
                cost += w * r * r;
            }
            info = h;
            if it == options.iterations {
                break;
            }
            // A touch of damping on the turn, which only the side faces determine.
            let damped = h + Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 1e-3 * prior * 1e-4));
            let Some(step) = damped.cholesky().map(|ch| ch.solve(&g)) else {
                break;
            };
            c -= Vector2::new(step.x, step.y);
            phi -= step.z.clamp(-0.2, 0.2);
        }
        (c, phi, cost, info)
    };
    let starts = options.starts.max(1);
    let mut best: Option<(Vector2<f64>, f64, f64)> = None;
    for i in 0..starts {
        let phi0 = i as f64 * std::f64::consts::FRAC_PI_3 / starts as f64;
        let (c, phi, cost, _) = run(start, phi0);
        if best.is_none_or(|(_, _, b)| cost < b) {
            best = Some((c, phi, cost));
        }
    }
    let (c, phi, _) = best?;
    let (c, phi, _, info) = run(c, phi);
    // The turn is free when no side face is seen: invert the centre block alone then.
    let cov = info.try_inverse().map_or_else(
        || {
            let block = info.fixed_view::<2, 2>(0, 0).into_owned();
            block
                .try_inverse()
                .map(|b| Vector2::new(b[(0, 0)], b[(1, 1)]))
        },
        |m| Some(Vector2::new(m[(0, 0)], m[(1, 1)])),
    )?;
    Some(HexFit {
        centre: c,
        phi: phi.rem_euclid(std::f64::consts::FRAC_PI_3),
        std: cov.map(|v| v.max(0.0).sqrt()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_is_zero_on_the_flats_and_corners() {
        let c = Vector2::new(0.01, -0.02);
        let af = 0.013;
        let r = af / 3f64.sqrt();
        for phi in [0.0f64, 0.3] {
            let corner = c + Vector2::new(phi.cos(), phi.sin()) * r;
            assert!(signed_distance(&corner, &c, phi, af).0.abs() < 1e-12);
            let a = face_angle(phi, 0);
            let flat = c + Vector2::new(a.cos(), a.sin()) * (0.5 * af);
            assert!(signed_distance(&flat, &c, phi, af).0.abs() < 1e-12);
            assert!(signed_distance(&c, &c, phi, af).0 < 0.0);
        }
    }

    #[test]
    fn points_on_two_faces_give_the_centre_and_turn() {
        let (c, phi, af) = (Vector2::new(0.002, -0.001), 0.4, 0.013);
        let mut points = Vec::new();
        for k in [0, 1] {
            let a = face_angle(phi, k);
            let (n, t) = (
                Vector2::new(a.cos(), a.sin()),
                Vector2::new(-a.sin(), a.cos()),
            );
            for j in -3..=3 {
                points.push(c + n * (0.5 * af) + t * (j as f64 * 1e-3));
            }
        }
        let options = HexFitOptions {
            point_std_m: 0.2e-3,
            starts: 6,
            iterations: 12,
        };
        // From a centroid a millimetre off, with a loose prior.
        let fit = fit_hex(&points, c + Vector2::new(1e-3, 0.0), 1e-2, af, &options).unwrap();
        assert!((fit.centre - c).norm() < 1e-6, "{}", fit.centre);
        assert!((fit.phi - phi).abs() < 1e-4, "{}", fit.phi);
        // Without side faces the prior alone: the start, with its spread.
        let fit = fit_hex(&[], c, 3e-4, af, &options).unwrap();
        assert!((fit.centre - c).norm() < 1e-12);
        assert!((fit.std - Vector2::repeat(3e-4)).norm() < 1e-9);
    }
}
