//! Coarse bolt positions from the global depth camera, each with a 1-sigma uncertainty.
//!
//! The global camera looks down at the pack from about 1 m; a pixel spans about 9 mm there
//! and a single frame's depth noise (about 10 mm) hides an M8 head (13 mm across flats,
//! 5.3 mm tall). The scene is static while the arm is parked, so [`GlobalAccumulator`]
//! averages frames per pixel (running mean and count of valid returns, buffers allocated
//! once) and [`GlobalAccumulator::estimate`] works on the mean image:
//!
//! 1. **Back-projection.** Every pixel with a return becomes a world point
//!    `t + R (x_n, y_n, 1) d` (camera pose `R, t`, normalised pixel `x_n, y_n`, mean depth
//!    `d`). Its depth sigma is the sensor model `sigma(d) = a + b d^2` over `sqrt(n)` for its
//!    `n` returns.
//! 2. **Cover plane.** Sequential RANSAC (deterministic) finds up to three planes holding at
//!    least 10 % of the points; the one nearest the camera is the cover (the floor around the
//!    pack often has more pixels). It is refined by weighted total least squares on its
//!    inliers (within 3 sigma), three times; the spread of the inliers' normalised residuals
//!    gives a noise scale (at least 1) that multiplies every sigma, so a sensor noisier than
//!    its model does not make the estimate over-confident.
//! 3. **Height image.** Signed height above the plane `h` and its sigma per pixel, and the
//!    score `z = h / sigma`. Pixels with `z > 2.5` are raised; 8-connected raised pixels form
//!    blobs. A blob that is not significant (its matched-filter score is below
//!    [`GlobalBoltsConfig::detection_sigma`]) is noise and stays data. A significant blob
//!    with more pixels or a wider extent than a head can cover, or any pixel well above the
//!    tallest head, is an [`UnknownObject`] (obstacle, debris, the arm).
//! 4. **Head fit.** A compact blob is fitted with the head model: a hex prism (across flats
//!    from the config, unknown turn) standing on the plane, as the camera sees it (each
//!    pixel's ray crosses the prism's top face, or its side at four sampled levels), of
//!    unknown height with a flat prior over [`GlobalBoltsConfig::head_height_m`]. The
//!    likelihood of the heights of the pixels around the blob is evaluated on a grid of head
//!    centres (0.75 mm apart, +-13.5 mm) and six turns, the height marginalised in closed form.
//!    The posterior mean and covariance of the centre are the position and its uncertainty:
//!    they hold the depth noise of the mean, the quantisation of a head that lights only one
//!    to four pixels (its centre may be anywhere that lights the same pixels) and the blob's
//!    pixel count, without a separate error model. The head-top height is the height's
//!    posterior mean; its sigma is that of the fit plus the plane's.
//! 5. **Checks.** A head fit that is not significant is dropped. One whose best height lies
//!    more than 2 (above) or 3 (below) sigma outside the head range, whose chi-square does
//!    not fit (Wilson-Hilferty score above 3.5, over the window or over the heights of the
//!    pixels it lights fully, which all read the head's height), or which leaves a pixel
//!    more than 4.5 sigma off, is an unknown object. A head with another raised blob
//!    within [`GlobalBoltsConfig::min_bolt_spacing_m`] (one scoring at least 3.5, or half
//!    what a mid-range head would score there), or within half that of an unknown object,
//!    cannot be told from debris (a loose nut is a head-sized hex prism 6.5 mm tall):
//!    it becomes [`UnknownReason::Ambiguous`], never a bolt.
//! 6. **Gate.** Where one pixel of a mid-range head would score less than
//!    [`GlobalBoltsConfig::min_head_snr`], a head next to debris may still be lost in the
//!    noise while the debris shows as a head-like blob, so head-like blobs are reported as
//!    [`UnknownReason::Unconfirmed`], not as bolts. With the pack camera that takes about
//!    190 frames; below that the estimate has no bolts (fewer detections, never a nut
//!    posing as a bolt).
//!
//! Each step has its file: `accumulation` (the mean image, [`GlobalAccumulator`]),
//! `back_projection` (1), `cover_plane` (2), `segmentation` (3: the height image and its
//! blobs), `head_fit` (4), `classification` (3, 5 and 6: which blob is what) and `tails`
//! (the normal and chi-square tails the fit scores with); `view` holds the camera geometry
//! the first frame fixes, this file the results and the order of the steps.
//!
//! Bolts hidden by the arm or next to debris are not reported; [`GlobalEstimate::visibility`]
//! tells whether the cover was seen clearly at a given point, so a caller holding coarse
//! bolt poses from elsewhere can tell "no bolt there" from "could not see".
//!
//! Detection power: a head lighting one pixel (27 % of placements; two: 65 %) scores
//! `h / sigma_pixel`, about 5 after 90 frames and 8 after 240. On the pack scenario
//! (`perception/examples/global_accuracy.rs`, 60 seeds, arm parked) 240 frames find 597 of
//! 598 clear bolts, 1.5 mm mean and 3.8 mm largest error, 98 % of the x/y and 96 % of the z
//! errors within 2 sigma, no false bolt. Limit: a nut touching a head merges with it into
//! one blob that a head could light; the fit then lies up to a pixel off (8 mm seen) with
//! a sigma of about 0.5 mm; at 9 mm per pixel and 0.6 mm noise the 1.2 mm taller nut cannot
//! be told from the head. Most such blobs fail the checks above; 15 of 156 bolts next to
//! debris were reported, within 8.1 mm (the rest are unknown objects). Without the gate,
//! 90 frames give 441 of 598 clear bolts but 11 false bolts (nuts) over the 60 seeds.

mod accumulation;
mod back_projection;
mod classification;
mod config;
mod cover_plane;
mod head_fit;
mod segmentation;
mod tails;
mod view;

use nalgebra::Vector3;

pub use accumulation::GlobalAccumulator;
use back_projection::BackProjection;
use classification::Classifier;
pub use config::{DepthNoise, GlobalBoltsConfig};
use cover_plane::PlaneFrame;
use segmentation::{BELOW, Blobs, HeightImage, NO_DATA, OBJECT, SURFACE};
use view::View;

/// Why a frame was refused or an estimate could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GlobalBoltsError {
    /// The frame's size differs from the first frame's.
    #[error("frame is {got:?} px, the accumulator holds {want:?} px")]
    SizeMismatch {
        /// Width, height of the accumulator.
        want: [u32; 2],
        /// Width, height of the frame.
        got: [u32; 2],
    },
    /// The camera moved (or another camera): its mean would mix two views.
    #[error("frame camera pose differs from the first frame's")]
    PoseMismatch,
    /// The intrinsics differ from the first frame's.
    #[error("frame intrinsics differ from the first frame's")]
    IntrinsicsMismatch,
    /// A frame from a camera other than the global one.
    #[error("frame is from camera {0}, not the global camera")]
    WrongCamera(u32),
    /// The frame is malformed (size beyond capacity, zero size, non-finite pose or
    /// intrinsics).
    #[error("malformed frame: {0}")]
    BadFrame(&'static str),
    /// No frame with any valid pixel was added.
    #[error("no valid pixels accumulated")]
    Empty,
    /// No plane holds enough of the points.
    #[error("no cover plane found")]
    NoPlane,
    /// A configuration value is out of range.
    #[error("invalid config: {0}")]
    BadConfig(&'static str),
}

/// One seated bolt head seen by the global camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoltEstimate {
    /// Centre of the head's top face, world (robot base) frame, m.
    pub position: [f64; 3],
    /// 1-sigma uncertainty of `position` along world x, y, z, m.
    pub sigma: [f64; 3],
    /// Covariance of `position`, world frame, m^2.
    pub covariance: [[f64; 3]; 3],
    /// Head height above the cover, m.
    pub height_m: f64,
    /// Raised pixels of its blob.
    pub pixels: usize,
    /// Matched-filter score of the head, sigmas.
    pub significance: f64,
}

/// Why a significant blob is not a bolt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnknownReason {
    /// More pixels or a wider extent than a head covers (a block, a loose bolt, the arm).
    TooLarge,
    /// Taller than the tallest head.
    TooTall,
    /// Head-sized, but lower than the lowest head.
    TooLow,
    /// Head-sized, but its heights do not fit a head.
    PoorFit,
    /// Head-like, but too close to another head-like blob or to an object to tell a bolt
    /// from debris.
    Ambiguous,
    /// Head-like, but the mean is too noisy there to rule out debris next to an unseen
    /// head ([`GlobalBoltsConfig::min_head_snr`]): most likely a bolt, not yet confirmed.
    Unconfirmed,
}

/// Something on (or above) the cover that is not a seated bolt head.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnknownObject {
    /// Centroid of its pixels' points, world, m.
    pub centroid: [f64; 3],
    /// Smallest world x, y of its pixels' points, m.
    pub min_xy: [f64; 2],
    /// Largest world x, y of its pixels' points, m.
    pub max_xy: [f64; 2],
    /// Largest height above the cover, m.
    pub max_height_m: f64,
    /// Its pixels.
    pub pixels: usize,
    /// Why it is not a bolt.
    pub reason: UnknownReason,
}

/// The fitted cover plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverPlane {
    /// Unit normal, world, pointing towards the camera.
    pub normal: [f64; 3],
    /// The plane's point below the camera centre, world, m.
    pub point: [f64; 3],
    /// Pixels used in the final fit.
    pub inliers: usize,
}

/// What the camera saw at a point of the cover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Visibility {
    /// The bare cover or a clean head: a seated head there is reported once it is
    /// significant. `height_sigma_m` is the 1-sigma of the mean height there: a head of
    /// height `h` is found reliably when `h / height_sigma_m` exceeds the detection sigma
    /// by about 2.5.
    Seen {
        /// Height sigma of the mean at that pixel, m.
        height_sigma_m: f64,
    },
    /// Something else (an unknown object, the arm, debris next to a head) is there: a bolt
    /// may be hidden.
    Obstructed,
    /// No return there.
    NoData,
    /// The surface there is well below the cover plane (off the cover).
    OffPlane,
    /// Outside the image.
    OutOfView,
}

/// The result of [`GlobalAccumulator::estimate`].
#[derive(Debug, Clone)]
pub struct GlobalEstimate {
    /// Frames averaged.
    pub frames: u32,
    /// The cover plane.
    pub plane: CoverPlane,
    /// Noise scale the sigmas were multiplied with (>= 1; about 1 when the model holds).
    pub noise_scale: f64,
    /// Score of a mid-range head lighting one pixel at the median height sigma of the
    /// cover: heads are reported where it reaches [`GlobalBoltsConfig::min_head_snr`].
    pub head_snr: f64,
    /// Seated bolt heads.
    pub bolts: Vec<BoltEstimate>,
    /// Significant things that are not bolts.
    pub unknown: Vec<UnknownObject>,
    view: View,
    /// Class of each pixel ([`segmentation`]'s constants).
    class: Vec<u8>,
    /// Height sigma of each pixel, m.
    height_sigma: Vec<f64>,
}

/// The estimate of the mean image of `acc` seen through `view`: the steps of the module
/// documentation in order.
fn estimate(
    acc: &GlobalAccumulator,
    view: View,
    config: &GlobalBoltsConfig,
) -> Result<GlobalEstimate, GlobalBoltsError> {
    let pts = BackProjection::new(acc, view, config)?;
    let cover = cover_plane::fit(&pts)?;
    let img = HeightImage::new(&pts, &cover);
    let frame = PlaneFrame::new(&cover.plane, &view.origin);
    let blobs = Blobs::find(&img.class, view.width, view.height);
    let mut classifier = Classifier::new(config, &pts, &cover, &frame, &blobs, img);
    let bolts = classifier.bolts();
    let Classifier { img, unknown, .. } = classifier;

    let [hmin, hmax] = config.head_height_m;
    let h_mid = 0.5 * (hmin + hmax);
    let mut surface: Vec<f64> = (0..pts.n)
        .filter(|&i| img.class[i] == SURFACE)
        .map(|i| img.sigma[i])
        .collect();
    surface.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let head_snr = surface.get(surface.len() / 2).map_or(0.0, |s| h_mid / s);
    let n = cover.plane.normal;
    let p0 = frame.p0;
    Ok(GlobalEstimate {
        frames: acc.frames,
        head_snr,
        plane: CoverPlane {
            normal: [n.x, n.y, n.z],
            point: [p0.x, p0.y, p0.z],
            inliers: cover.inliers,
        },
        noise_scale: cover.scale,
        bolts,
        unknown,
        view,
        class: img.class,
        height_sigma: img.sigma,
    })
}

impl GlobalEstimate {
    /// What the camera saw at the cover point under `point` (world, m): the point is moved
    /// along the plane normal onto the cover and looked up in the image (its pixel and the
    /// eight around it).
    pub fn visibility(&self, point: [f64; 3]) -> Visibility {
        let n = Vector3::from(self.plane.normal);
        let p = Vector3::from(point);
        let foot = p - n * n.dot(&(p - Vector3::from(self.plane.point)));
        let Some((u, v)) = self.view.project(&foot) else {
            return Visibility::OutOfView;
        };
        let (u, v) = (u.round(), v.round());
        if !(u >= 0.0 && v >= 0.0 && u < self.view.width as f64 && v < self.view.height as f64) {
            return Visibility::OutOfView;
        }
        let (u, v) = (u as usize, v as usize);
        let w = self.view.width;
        for vv in v.saturating_sub(1)..=(v + 1).min(self.view.height - 1) {
            for uu in u.saturating_sub(1)..=(u + 1).min(w - 1) {
                if self.class.get(vv * w + uu) == Some(&OBJECT) {
                    return Visibility::Obstructed;
                }
            }
        }
        let i = v * w + u;
        match self.class.get(i) {
            None | Some(&NO_DATA) => Visibility::NoData,
            Some(&BELOW) => Visibility::OffPlane,
            _ => Visibility::Seen {
                height_sigma_m: self.height_sigma.get(i).copied().unwrap_or(f64::INFINITY),
            },
        }
    }
}
