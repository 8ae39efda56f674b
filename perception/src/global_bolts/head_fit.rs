//! The head fit: a hex prism of the configured size standing on the cover, as the camera
//! sees it, fitted to a compact blob and the pixels around it on a grid of centres and
//! turns, its unknown height marginalised in closed form; the posterior mean and covariance
//! of the centre are the bolt's position and uncertainty.

use super::GlobalBoltsConfig;
use super::back_projection::BackProjection;
use super::cover_plane::{Plane, PlaneFrame, ray_at};
use super::segmentation::{BELOW, Blobs, HeightImage, OBJECT, WEAK, extent};
use super::tails::{ln_phi_diff, wilson_hilferty};

/// Fitting window around a blob, pixels each side.
const WINDOW_MARGIN: usize = 2;
/// Grid of head centres: step and half-width, m; number of head turns over 60 degrees.
const GRID_STEP_M: f64 = 0.00075;
const GRID_HALF: i32 = 18;
const TURNS: usize = 6;
/// Levels (fractions of the head height) at which a ray is tested against the prism; the
/// first is the top face.
const LEVELS: [f64; 5] = [1.0, 0.75, 0.5, 0.25, 0.0];

/// One fitting pixel of a head window.
struct FitPixel {
    /// Height above the plane, m, and its inverse variance.
    h: f64,
    w: f64,
    /// The ray's points at the [`LEVELS`], plane coordinates, m.
    at: [[f64; 2]; LEVELS.len()],
    /// Middle of those points and the squared distance from it beyond which no head
    /// centre lights the pixel.
    mid: [f64; 2],
    reach2: f64,
}

/// What the head fit found: the centre and height with their uncertainty, and the scores
/// the classification checks.
pub(super) struct HeadFit {
    /// Posterior mean of the centre, plane coordinates, and its covariance.
    pub(super) centre: [f64; 2],
    pub(super) cov: [[f64; 2]; 2],
    /// Posterior height and its variance.
    pub(super) height: f64,
    pub(super) height_var: f64,
    /// Unconstrained best height and its sigma.
    pub(super) best_height: f64,
    pub(super) best_height_sigma: f64,
    pub(super) significance: f64,
    /// Height sigma of the blob's top pixel.
    pub(super) pixel_sigma: f64,
    /// Wilson-Hilferty score of the constrained best fit's chi-square, or of the spread of
    /// the fully lit pixels' heights if larger.
    pub(super) fit_z: f64,
    /// Largest |residual| / sigma of a window pixel under the most likely head.
    pub(super) worst_residual: f64,
}

/// The pixels a head fit weighs: a blob's window with the pixels of other blobs, objects and
/// off-cover points left out.
struct Window {
    data: Vec<FitPixel>,
    /// Sum of the squared heights over their variances: the chi-square of "no head".
    s_hh: f64,
    /// The blob's score-weighted centroid at the head top, plane coordinates, m.
    start: [f64; 2],
    /// Height sigma of the blob's top pixel.
    pixel_sigma: f64,
}

impl Window {
    /// The window around blob `id`, pixels at mid-range head height `h0` tested against a
    /// head of corner radius `circumradius`; `None` when it holds no usable pixel or the
    /// blob scores nothing.
    #[allow(clippy::too_many_arguments)]
    fn gather(
        pts: &BackProjection,
        img: &HeightImage,
        blobs: &Blobs,
        id: usize,
        plane: &Plane,
        frame: &PlaneFrame,
        h0: f64,
        circumradius: f64,
    ) -> Option<Self> {
        let pix = blobs.pixels(id);
        let (labels, height, sigma) = (&img.class, &img.height, &img.sigma);
        let w = pts.view.width;
        let (u0, u1, v0, v1) = extent(pix, w);
        let ua = u0.saturating_sub(WINDOW_MARGIN);
        let va = v0.saturating_sub(WINDOW_MARGIN);
        let ub = (u1 + WINDOW_MARGIN).min(w - 1);
        let vb = (v1 + WINDOW_MARGIN).min(pts.view.height - 1);
        let mut data = Vec::with_capacity((ub - ua + 1) * (vb - va + 1));
        let mut s_hh = 0.0;
        let mut start = [0.0, 0.0];
        let mut zsum = 0.0;
        for v in va..=vb {
            for u in ua..=ub {
                let i = v * w + u;
                let blob = blobs.of(i);
                let other = blob.is_some_and(|b| b != id) && labels[i] != WEAK;
                if !pts.valid[i] || other || labels[i] == OBJECT || labels[i] == BELOW {
                    continue;
                }
                let wt = 1.0 / (sigma[i] * sigma[i]);
                let at = LEVELS
                    .map(|f| frame.coords(ray_at(&pts.view.origin, &pts.rays[i], plane, f * h0)));
                if blob == Some(id) {
                    let z = (height[i] / sigma[i]).max(0.0);
                    start[0] += z * at[0][0];
                    start[1] += z * at[0][1];
                    zsum += z;
                }
                s_hh += height[i] * height[i] * wt;
                let (top, bottom) = (at[0], at[LEVELS.len() - 1]);
                let mid = [0.5 * (top[0] + bottom[0]), 0.5 * (top[1] + bottom[1])];
                let spread = 0.5 * (top[0] - bottom[0]).hypot(top[1] - bottom[1]);
                data.push(FitPixel {
                    h: height[i],
                    w: wt,
                    at,
                    mid,
                    reach2: (circumradius + spread + 1e-4).powi(2),
                });
            }
        }
        if zsum.is_nan() || zsum <= 0.0 || data.is_empty() {
            return None;
        }
        let pixel_sigma = pix
            .iter()
            .map(|&i| i as usize)
            .max_by(|&a, &b| {
                (height[a] / sigma[a])
                    .partial_cmp(&(height[b] / sigma[b]))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map_or(f64::INFINITY, |i| sigma[i]);
        Some(Self {
            data,
            s_hh,
            start: [start[0] / zsum, start[1] / zsum],
            pixel_sigma,
        })
    }
}

/// The hex prism in plane coordinates: which part of it a pixel's ray meets.
struct Prism {
    /// Half the across-flats width, m.
    apothem: f64,
    /// Squared corner radius (and a micrometre), m^2.
    reach2: f64,
    /// Unit normals of the three pairs of side faces, per turn.
    turns: [[[f64; 2]; 3]; TURNS],
}

impl Prism {
    fn new(apothem: f64, circumradius: f64) -> Self {
        let turns = std::array::from_fn(|t| {
            let base = std::f64::consts::FRAC_PI_3 * t as f64 / TURNS as f64;
            std::array::from_fn(|k| {
                let a = base + std::f64::consts::FRAC_PI_3 * k as f64;
                [a.cos(), a.sin()]
            })
        });
        Self {
            apothem,
            reach2: (circumradius + 1e-6).powi(2),
            turns,
        }
    }

    /// The fraction of the head height pixel `px` reads with the head centred at `c`, turn
    /// `t`: 1 on the top face, a level's fraction (and an eighth) on a side, 0 off the head.
    fn lit(&self, px: &FitPixel, c: [f64; 2], t: usize) -> f64 {
        let dm = [px.mid[0] - c[0], px.mid[1] - c[1]];
        if dm[0] * dm[0] + dm[1] * dm[1] > px.reach2 {
            return 0.0;
        }
        for (l, p) in px.at.iter().enumerate() {
            let d = [p[0] - c[0], p[1] - c[1]];
            if d[0] * d[0] + d[1] * d[1] <= self.reach2
                && self.turns[t]
                    .iter()
                    .all(|n| (n[0] * d[0] + n[1] * d[1]).abs() <= self.apothem)
            {
                // The top face, or the side between this level and the one above.
                return if l == 0 { 1.0 } else { LEVELS[l] + 0.125 };
            }
        }
        0.0
    }
}

/// The head model fitted to blob `id` of `blobs` and the pixels around it (see the module
/// documentation, step 4); `None` when the window holds no usable pixel or no hypothesis
/// lights one.
pub(super) fn fit_head(
    cfg: &GlobalBoltsConfig,
    pts: &BackProjection,
    img: &HeightImage,
    blobs: &Blobs,
    id: usize,
    plane: &Plane,
    frame: &PlaneFrame,
) -> Option<HeadFit> {
    let [hmin, hmax] = cfg.head_height_m;
    let h0 = 0.5 * (hmin + hmax);
    let apothem = 0.5 * cfg.head_across_flats_m;
    let circumradius = apothem * 2.0 / 3f64.sqrt();
    let Window {
        data,
        s_hh,
        start,
        pixel_sigma,
    } = Window::gather(pts, img, blobs, id, plane, frame, h0, circumradius)?;
    let prism = Prism::new(apothem, circumradius);

    let ln_range = (hmax - hmin).ln();
    // Centre, turn, log likelihood, height and its variance.
    let mut hyps: Vec<([f64; 2], usize, f64, f64, f64)> = Vec::new();
    let mut best_snr = f64::NEG_INFINITY;
    let mut best_height = 0.0;
    let mut best_height_sigma = f64::INFINITY;
    let mut best_chi2 = f64::INFINITY;
    for gy in -GRID_HALF..=GRID_HALF {
        for gx in -GRID_HALF..=GRID_HALF {
            let c = [
                start[0] + gx as f64 * GRID_STEP_M,
                start[1] + gy as f64 * GRID_STEP_M,
            ];
            for t in 0..TURNS {
                let (mut a, mut b) = (0.0, 0.0);
                for px in &data {
                    let m = prism.lit(px, c, t);
                    if m > 0.0 {
                        a += m * m * px.w;
                        b += m * px.h * px.w;
                    }
                }
                if a.is_nan() || a <= 0.0 {
                    continue;
                }
                let hat = b / a;
                let sd = 1.0 / a.sqrt();
                let snr = b / a.sqrt();
                if snr > best_snr {
                    best_snr = snr;
                    best_height = hat;
                    best_height_sigma = sd;
                }
                let hc = hat.clamp(hmin, hmax);
                best_chi2 = best_chi2.min(s_hh - 2.0 * hc * b + hc * hc * a);
                // Height marginalised over its flat prior.
                let ln_l = 0.5 * b * hat - 0.5 * a.ln()
                    + ln_phi_diff((hmin - hat) * a.sqrt(), (hmax - hat) * a.sqrt())
                    - ln_range;
                hyps.push((c, t, ln_l, hc, (sd * sd).min((hmax - hmin).powi(2) / 12.0)));
            }
        }
    }
    let best = hyps
        .iter()
        .max_by(|a, b| a.2.partial_cmp(&b.2).unwrap_or(std::cmp::Ordering::Equal))?;
    let max_ln = best.2;
    if !max_ln.is_finite() {
        return None;
    }
    // Largest normalised residual of the most likely head, and the spread of the
    // heights of the pixels it lights fully (they all read the head's height).
    let mut worst_residual: f64 = 0.0;
    let (mut lw, mut lh, mut lhh, mut lk) = (0.0, 0.0, 0.0, 0usize);
    for px in &data {
        let m = prism.lit(px, best.0, best.1);
        worst_residual = worst_residual.max(((px.h - best.3 * m) * px.w.sqrt()).abs());
        if m == 1.0 {
            lw += px.w;
            lh += px.w * px.h;
            lhh += px.w * px.h * px.h;
            lk += 1;
        }
    }
    let lit_z = if lk >= 2 && lw > 0.0 {
        wilson_hilferty((lhh - lh * lh / lw).max(0.0), (lk - 1) as f64)
    } else {
        0.0
    };
    let (mut sw, mut mx, mut my, mut mh, mut mh2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (c, _, ln_l, hh, var) in &hyps {
        let p = (ln_l - max_ln).exp();
        sw += p;
        mx += p * c[0];
        my += p * c[1];
        sxx += p * c[0] * c[0];
        sxy += p * c[0] * c[1];
        syy += p * c[1] * c[1];
        mh += p * hh;
        mh2 += p * (hh * hh + var);
    }
    let (mx, my, mh) = (mx / sw, my / sw, mh / sw);
    let cov = [
        [sxx / sw - mx * mx, sxy / sw - mx * my],
        [sxy / sw - mx * my, syy / sw - my * my],
    ];
    let dof = (data.len() as f64 - 3.0).max(1.0);
    let fit_z = wilson_hilferty(best_chi2.max(0.0), dof);
    Some(HeadFit {
        centre: [mx, my],
        cov,
        height: mh,
        height_var: (mh2 / sw - mh * mh).max(0.0),
        best_height,
        best_height_sigma,
        significance: best_snr,
        pixel_sigma,
        fit_z: fit_z.max(lit_z),
        worst_residual,
    })
}
