//! Classification: which blobs are noise, unknown objects or head-like; which head fits
//! pass the checks; which heads cannot be told from debris next to them; and which are
//! reported as bolts once the mean is quiet enough (see the module documentation, steps 3,
//! 5 and 6).

use nalgebra::{Matrix3, Vector3};

use super::back_projection::BackProjection;
use super::cover_plane::{Cover, PlaneFrame};
use super::head_fit::{HeadFit, fit_head};
use super::segmentation::{Blobs, HEAD, HeightImage, OBJECT, WEAK, extent};
use super::{BoltEstimate, GlobalBoltsConfig, UnknownObject, UnknownReason};

/// Largest blob (pixels) and extent (pixels) a head can give.
const MAX_HEAD_PIXELS: usize = 8;
const MAX_HEAD_EXTENT: usize = 4;
/// A raised blob of at least this score near a head makes it ambiguous.
const NEIGHBOUR_Z: f64 = 3.5;
/// Goodness-of-fit limit: Wilson-Hilferty score of the head fit's chi-square.
const FIT_LIMIT_Z: f64 = 3.5;
/// Largest |residual| / sigma of a window pixel the head fit may leave.
const RESIDUAL_LIMIT: f64 = 4.5;

/// A head fit that passed the checks, of blob `id`.
struct Candidate {
    id: usize,
    fit: HeadFit,
}

/// The blobs, the estimate's inputs and what is known of them so far.
pub(super) struct Classifier<'a> {
    cfg: &'a GlobalBoltsConfig,
    pts: &'a BackProjection,
    cover: &'a Cover,
    frame: &'a PlaneFrame,
    blobs: &'a Blobs,
    /// The height image; its classes are updated as blobs are decided.
    pub(super) img: HeightImage,
    /// Unknown objects found so far.
    pub(super) unknown: Vec<UnknownObject>,
}

impl<'a> Classifier<'a> {
    /// A classifier of `blobs` of `img`, nothing decided yet.
    pub(super) fn new(
        cfg: &'a GlobalBoltsConfig,
        pts: &'a BackProjection,
        cover: &'a Cover,
        frame: &'a PlaneFrame,
        blobs: &'a Blobs,
        img: HeightImage,
    ) -> Self {
        Self {
            cfg,
            pts,
            cover,
            frame,
            blobs,
            img,
            unknown: Vec::new(),
        }
    }

    /// The seated bolt heads, sorted by world x then y; the unknown objects are left in
    /// [`Classifier::unknown`], the final pixel classes in [`Classifier::img`].
    pub(super) fn bolts(&mut self) -> Vec<BoltEstimate> {
        let (head_like, blob_score) = self.first_pass();
        let candidates = self.second_pass(&head_like);
        let ambiguous = self.ambiguous(&candidates, &blob_score);
        let mut bolts = self.report(&candidates, &ambiguous);
        bolts.sort_by(|a, b| {
            (a.position[0], a.position[1])
                .partial_cmp(&(b.position[0], b.position[1]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        bolts
    }

    /// Sets the class of blob `id`'s pixels.
    fn mark(&mut self, id: usize, class: u8) {
        for &i in self.blobs.pixels(id) {
            self.img.class[i as usize] = class;
        }
    }

    /// Records blob `id` as an unknown object and marks its pixels `class`.
    fn unknown_object(&mut self, id: usize, reason: UnknownReason, class: u8) {
        let object = self.object(self.blobs.pixels(id), reason);
        self.unknown.push(object);
        self.mark(id, class);
    }

    /// First pass: noise, objects, head-like blobs. Returns the head-like blobs and each
    /// blob's score (the larger of its matched-filter sum and its top pixel) with the
    /// centroid of its rays on the plane.
    fn first_pass(&mut self) -> (Vec<usize>, Vec<(f64, Vector3<f64>)>) {
        let [_, hmax] = self.cfg.head_height_m;
        let w = self.pts.view.width;
        let mut head_like = Vec::new();
        let blobs = self.blobs;
        let mut blob_score = Vec::with_capacity(blobs.len());
        for id in 0..blobs.len() {
            let pix = blobs.pixels(id);
            let (height, sigma) = (&self.img.height, &self.img.sigma);
            let k = pix.len();
            let z = |i: u32| height[i as usize] / sigma[i as usize];
            let zsum: f64 = pix.iter().map(|&i| z(i)).sum();
            let zmax = pix.iter().map(|&i| z(i)).fold(f64::NEG_INFINITY, f64::max);
            let score = zsum / (k as f64).sqrt();
            let centroid = pix
                .iter()
                .map(|&i| self.pts.on_plane(&self.cover.plane, i as usize))
                .sum::<Vector3<f64>>()
                / k as f64;
            blob_score.push((score.max(zmax), centroid));
            if score < self.cfg.detection_sigma && zmax < self.cfg.detection_sigma {
                self.mark(id, WEAK);
                continue;
            }
            let (u0, u1, v0, v1) = extent(pix, w);
            let too_large = k > MAX_HEAD_PIXELS
                || u1 - u0 + 1 > MAX_HEAD_EXTENT
                || v1 - v0 + 1 > MAX_HEAD_EXTENT;
            let too_tall = pix
                .iter()
                .map(|&i| i as usize)
                .any(|i| height[i] > hmax && height[i] - hmax > 3.0 * sigma[i]);
            if too_large || too_tall {
                let reason = if too_large {
                    UnknownReason::TooLarge
                } else {
                    UnknownReason::TooTall
                };
                self.unknown_object(id, reason, OBJECT);
            } else {
                head_like.push(id);
            }
        }
        (head_like, blob_score)
    }

    /// Second pass: head fits of the head-like blobs (other blobs' pixels are not data of a
    /// window), and the checks of each fit.
    fn second_pass(&mut self, head_like: &[usize]) -> Vec<Candidate> {
        let [hmin, hmax] = self.cfg.head_height_m;
        let mut candidates = Vec::new();
        for &id in head_like {
            let fit = fit_head(
                self.cfg,
                self.pts,
                &self.img,
                self.blobs,
                id,
                &self.cover.plane,
                self.frame,
            );
            let Some(fit) = fit else {
                self.mark(id, WEAK);
                continue;
            };
            if fit.significance < self.cfg.detection_sigma {
                self.mark(id, WEAK);
                continue;
            }
            let reason = if fit.best_height > hmax + 2.0 * fit.best_height_sigma {
                Some(UnknownReason::TooTall)
            } else if fit.best_height < hmin - 3.0 * fit.best_height_sigma {
                Some(UnknownReason::TooLow)
            } else if fit.fit_z > FIT_LIMIT_Z || fit.worst_residual > RESIDUAL_LIMIT {
                Some(UnknownReason::PoorFit)
            } else {
                None
            };
            if let Some(reason) = reason {
                self.unknown_object(id, reason, OBJECT);
                continue;
            }
            candidates.push(Candidate { id, fit });
        }
        candidates
    }

    /// Spacing: whether each candidate is too close to another raised blob or to an object
    /// to tell a head from debris.
    fn ambiguous(&self, candidates: &[Candidate], blob_score: &[(f64, Vector3<f64>)]) -> Vec<bool> {
        let cfg = self.cfg;
        let [hmin, hmax] = cfg.head_height_m;
        let object_points: Vec<Vector3<f64>> = (0..self.pts.n)
            .filter(|&i| self.img.class[i] == OBJECT)
            .map(|i| self.pts.on_plane(&self.cover.plane, i))
            .collect();
        let mut ambiguous = vec![false; candidates.len()];
        for (a, cand) in candidates.iter().enumerate() {
            let ca = self.frame.world(cand.fit.centre);
            // A raised blob nearby that may be a head (or the debris next to one): weak ones
            // count from NEIGHBOUR_Z, or half the score a mid-range head would have here.
            let limit = NEIGHBOUR_Z.max(0.5 * 0.5 * (hmin + hmax) / cand.fit.pixel_sigma);
            let crowded = blob_score.iter().enumerate().any(|(b, (score, centroid))| {
                b != cand.id && *score >= limit && (centroid - ca).norm() < cfg.min_bolt_spacing_m
            });
            let near = 0.5 * cfg.min_bolt_spacing_m;
            ambiguous[a] = crowded || object_points.iter().any(|p| (p - ca).norm() < near);
        }
        ambiguous
    }

    /// The gate and the report: ambiguous candidates are unknown objects, those where the
    /// mean is too noisy are unconfirmed, the rest are bolts.
    fn report(&mut self, candidates: &[Candidate], ambiguous: &[bool]) -> Vec<BoltEstimate> {
        let [hmin, hmax] = self.cfg.head_height_m;
        let h_mid = 0.5 * (hmin + hmax);
        let n = self.cover.plane.normal;
        let mut bolts = Vec::new();
        for (c, &amb) in candidates.iter().zip(ambiguous) {
            if amb {
                self.unknown_object(c.id, UnknownReason::Ambiguous, OBJECT);
                continue;
            }
            if h_mid / c.fit.pixel_sigma < self.cfg.min_head_snr {
                self.unknown_object(c.id, UnknownReason::Unconfirmed, WEAK);
                continue;
            }
            self.mark(c.id, HEAD);
            let f = &c.fit;
            let (p0, e1, e2) = (self.frame.p0, self.frame.e1, self.frame.e2);
            let pos = p0 + e1 * f.centre[0] + e2 * f.centre[1] + n * f.height;
            // Covariance: centre in the plane, height along the normal.
            let basis = [e1, e2];
            let mut cov = Matrix3::zeros();
            for a in 0..2 {
                for b in 0..2 {
                    cov += basis[a] * basis[b].transpose() * f.cov[a][b];
                }
            }
            cov += n * n.transpose() * (f.height_var + self.cover.offset_var);
            let covariance: [[f64; 3]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|s| cov[(r, s)]));
            bolts.push(BoltEstimate {
                position: [pos.x, pos.y, pos.z],
                sigma: std::array::from_fn(|a| cov[(a, a)].max(0.0).sqrt()),
                covariance,
                height_m: f.height,
                pixels: self.blobs.pixels(c.id).len(),
                significance: f.significance,
            });
        }
        bolts
    }

    /// The unknown object of pixels `pix`: centroid, extent and top of their points.
    fn object(&self, pix: &[u32], reason: UnknownReason) -> UnknownObject {
        let mut sum = Vector3::zeros();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut top = f64::NEG_INFINITY;
        for i in pix.iter().map(|&i| i as usize) {
            let p = self.pts.points[i];
            sum += p;
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            top = top.max(self.img.height[i]);
        }
        let c = sum / pix.len().max(1) as f64;
        UnknownObject {
            centroid: [c.x, c.y, c.z],
            min_xy: lo,
            max_xy: hi,
            max_height_m: top,
            pixels: pix.len(),
            reason,
        }
    }
}
