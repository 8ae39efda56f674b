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

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use shared_types::{CameraId, CameraIntrinsics, DEPTH_MAX_PIXELS, DepthFrame, Pose};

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

/// Depth noise model of the camera: per-frame sigma `std_m + std_per_m2 * d^2` at depth `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// Sigma at zero range, m.
    pub std_m: f64,
    /// Growth with the square of the range, 1/m.
    pub std_per_m2: f64,
}

/// What the detector expects; [`Default`] is the pack scenario's camera and M8 bolts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalBoltsConfig {
    /// The camera's depth noise (pack.toml `[noise]`: 0.1 mm + 0.01/m * d^2).
    pub noise: DepthNoise,
    /// Head across flats, m (M8: 13 mm).
    pub head_across_flats_m: f64,
    /// Range of head heights above the cover, m (4-7 mm around the M8 head's 5.3 mm: the
    /// camera samples one ray per pixel, so a head reads its full height; a wider range
    /// lets debris leaning on a head pass as a head more easily).
    pub head_height_m: [f64; 2],
    /// Bolts are never closer than this, m; closer head-like blobs are ambiguous.
    pub min_bolt_spacing_m: f64,
    /// Matched-filter score (sigmas above the cover) a head must reach.
    pub detection_sigma: f64,
    /// Score a mid-range head lighting one pixel would have that the mean must reach where
    /// a head is found before it is reported as a bolt (7.5: about 190 frames at 1 m).
    /// Below it a head next to debris may be lost in the noise while the debris (a nut is
    /// a head-sized prism) shows, so head-like blobs are [`UnknownReason::Unconfirmed`].
    /// 0 reports every significant head.
    pub min_head_snr: f64,
}

impl Default for GlobalBoltsConfig {
    fn default() -> Self {
        Self {
            noise: DepthNoise {
                std_m: 1e-4,
                std_per_m2: 0.01,
            },
            head_across_flats_m: 0.013,
            head_height_m: [0.004, 0.007],
            min_bolt_spacing_m: 0.04,
            detection_sigma: 5.5,
            min_head_snr: 7.5,
        }
    }
}

impl GlobalBoltsConfig {
    fn validate(&self) -> Result<(), GlobalBoltsError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(self.noise.std_m.is_finite()
            && self.noise.std_per_m2.is_finite()
            && self.noise.std_m >= 0.0
            && self.noise.std_per_m2 >= 0.0
            && self.noise.std_m + self.noise.std_per_m2 > 0.0)
        {
            return Err(GlobalBoltsError::BadConfig(
                "noise must be >= 0 and not zero",
            ));
        }
        if !ok(self.head_across_flats_m) || self.head_across_flats_m > 0.1 {
            return Err(GlobalBoltsError::BadConfig(
                "head_across_flats_m must be in (0, 0.1]",
            ));
        }
        let [lo, hi] = self.head_height_m;
        if !(ok(lo) && hi.is_finite() && hi > lo && hi < 0.1) {
            return Err(GlobalBoltsError::BadConfig(
                "head_height_m must be 0 < min < max < 0.1",
            ));
        }
        if !(self.min_bolt_spacing_m.is_finite() && self.min_bolt_spacing_m >= 0.0) {
            return Err(GlobalBoltsError::BadConfig(
                "min_bolt_spacing_m must be >= 0",
            ));
        }
        if !ok(self.detection_sigma) {
            return Err(GlobalBoltsError::BadConfig("detection_sigma must be > 0"));
        }
        if !(self.min_head_snr.is_finite() && self.min_head_snr >= 0.0) {
            return Err(GlobalBoltsError::BadConfig("min_head_snr must be >= 0"));
        }
        Ok(())
    }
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
    labels: Vec<u8>,
    height_sigma: Vec<f64>,
}

/// Fixed camera geometry, taken from the first frame.
#[derive(Debug, Clone, Copy)]
struct View {
    width: usize,
    height: usize,
    pose: Pose,
    k: CameraIntrinsics,
    rot: UnitQuaternion<f64>,
    origin: Vector3<f64>,
}

impl View {
    /// World direction of pixel `(u, v)`'s ray, its camera-z component 1.
    fn ray(&self, u: usize, v: usize) -> Vector3<f64> {
        self.rot
            * Vector3::new(
                (u as f64 - self.k.cx) / self.k.fx,
                (v as f64 - self.k.cy) / self.k.fy,
                1.0,
            )
    }

    /// Pixel coordinates of a world point, or `None` behind the camera.
    fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        let c = self.rot.inverse() * (p - self.origin);
        if c.z <= 1e-9 {
            return None;
        }
        Some((
            self.k.fx * c.x / c.z + self.k.cx,
            self.k.fy * c.y / c.z + self.k.cy,
        ))
    }
}

/// Per-pixel running mean of the global camera's depth over the frames given to it.
///
/// The buffers (one `f64` mean and one `u32` count per pixel, at the largest frame size)
/// are allocated by [`GlobalAccumulator::new`]; [`GlobalAccumulator::add`] allocates
/// nothing. The first frame fixes the size, intrinsics and camera pose; later frames must
/// match them.
#[derive(Debug, Clone)]
pub struct GlobalAccumulator {
    view: Option<View>,
    mean: Vec<f64>,
    count: Vec<u32>,
    frames: u32,
}

impl Default for GlobalAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

/// Largest position difference of two camera poses taken as the same pose, m.
const POSE_TOLERANCE_M: f64 = 1e-6;
/// Largest rotation difference of two camera poses taken as the same pose, rad.
const POSE_TOLERANCE_RAD: f64 = 1e-5;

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
            None => make_view(frame, w, h)?,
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
        Estimator::new(self, view, config)?.run()
    }
}

fn make_view(frame: &DepthFrame, w: usize, h: usize) -> Result<View, GlobalBoltsError> {
    let k = frame.intrinsics;
    if ![k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) || k.fx <= 0.0 || k.fy <= 0.0 {
        return Err(GlobalBoltsError::BadFrame(
            "intrinsics not finite and positive",
        ));
    }
    let p = frame.camera_pose;
    if !p.position.iter().chain(&p.rotation).all(|v| v.is_finite()) {
        return Err(GlobalBoltsError::BadFrame("camera pose not finite"));
    }
    let [qw, qx, qy, qz] = p.rotation;
    let q = Quaternion::new(qw, qx, qy, qz);
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(GlobalBoltsError::BadFrame(
            "camera rotation not a unit quaternion",
        ));
    }
    Ok(View {
        width: w,
        height: h,
        pose: p,
        k,
        rot: UnitQuaternion::from_quaternion(q),
        origin: Vector3::from(p.position),
    })
}

fn same_pose(a: &Pose, b: &Pose) -> bool {
    let dp = (0..3)
        .map(|i| (a.position[i] - b.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let dot: f64 = (0..4).map(|i| a.rotation[i] * b.rotation[i]).sum();
    // Angle between the rotations; q and -q are the same rotation.
    let angle = 2.0 * dot.abs().min(1.0).acos();
    dp <= POSE_TOLERANCE_M && angle <= POSE_TOLERANCE_RAD && angle.is_finite()
}

// Pixel labels of the estimate.
const NO_DATA: u8 = 0;
const SURFACE: u8 = 1;
const BELOW: u8 = 2;
const WEAK: u8 = 3;
const HEAD: u8 = 4;
const OBJECT: u8 = 5;
/// Pixels under consideration as a head (between the two passes).
const CANDIDATE: u8 = 6;

/// A pixel is raised above this score.
const RAISED_Z: f64 = 2.5;
/// Largest blob (pixels) and extent (pixels) a head can give.
const MAX_HEAD_PIXELS: usize = 8;
const MAX_HEAD_EXTENT: usize = 4;
/// Fitting window around a blob, pixels each side.
const WINDOW_MARGIN: usize = 2;
/// Grid of head centres: step and half-width, m; number of head turns over 60 degrees.
const GRID_STEP_M: f64 = 0.00075;
const GRID_HALF: i32 = 18;
const TURNS: usize = 6;
/// Levels (fractions of the head height) at which a ray is tested against the prism; the
/// first is the top face.
const LEVELS: [f64; 5] = [1.0, 0.75, 0.5, 0.25, 0.0];
/// A raised blob of at least this score near a head makes it ambiguous.
const NEIGHBOUR_Z: f64 = 3.5;
/// Goodness-of-fit limit: Wilson-Hilferty score of the head fit's chi-square.
const FIT_LIMIT_Z: f64 = 3.5;
/// Largest |residual| / sigma of a window pixel the head fit may leave.
const RESIDUAL_LIMIT: f64 = 4.5;

struct Estimator<'a> {
    config: &'a GlobalBoltsConfig,
    view: View,
    frames: u32,
    n: usize,
    /// World point of each pixel (mean depth), valid where `count > 0`.
    points: Vec<Vector3<f64>>,
    /// World ray of each pixel (camera-z component 1).
    rays: Vec<Vector3<f64>>,
    /// Depth sigma of each pixel's mean (model, before the noise scale), m.
    depth_sigma: Vec<f64>,
    valid: Vec<bool>,
}

/// A plane `normal . p = offset`, normal towards the camera.
#[derive(Debug, Clone, Copy)]
struct Plane {
    normal: Vector3<f64>,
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

    fn distance(&self, p: &Vector3<f64>) -> f64 {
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

struct HeadFit {
    /// Posterior mean of the centre, plane coordinates, and its covariance.
    centre: [f64; 2],
    cov: [[f64; 2]; 2],
    /// Posterior height and its variance.
    height: f64,
    height_var: f64,
    /// Unconstrained best height and its sigma.
    best_height: f64,
    best_height_sigma: f64,
    significance: f64,
    /// Height sigma of the blob's top pixel.
    pixel_sigma: f64,
    /// Wilson-Hilferty score of the constrained best fit's chi-square, or of the spread of
    /// the fully lit pixels' heights if larger.
    fit_z: f64,
    /// Largest |residual| / sigma of a window pixel under the most likely head.
    worst_residual: f64,
}

impl<'a> Estimator<'a> {
    fn new(
        acc: &GlobalAccumulator,
        view: View,
        config: &'a GlobalBoltsConfig,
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
            config,
            view,
            frames: acc.frames,
            n,
            points,
            rays,
            depth_sigma,
            valid,
        })
    }

    /// Sigma of pixel `i`'s distance from `plane`, m (model, unscaled).
    fn normal_sigma(&self, plane: &Plane, i: usize) -> f64 {
        (plane.normal.dot(&self.rays[i])).abs() * self.depth_sigma[i]
    }

    fn run(self) -> Result<GlobalEstimate, GlobalBoltsError> {
        let (plane, inliers, scale, offset_var) = self.fit_plane()?;
        let cfg = self.config;
        let [hmin, hmax] = cfg.head_height_m;

        // Height image.
        let mut height = vec![0.0; self.n];
        let mut sigma = vec![f64::INFINITY; self.n];
        let mut labels = vec![NO_DATA; self.n];
        for i in 0..self.n {
            if !self.valid[i] {
                continue;
            }
            height[i] = plane.distance(&self.points[i]);
            let s = scale * self.normal_sigma(&plane, i);
            sigma[i] = (s * s + offset_var).sqrt();
            let z = height[i] / sigma[i];
            labels[i] = if z > RAISED_Z {
                CANDIDATE
            } else if z < -5.0 && height[i] < -0.01 {
                BELOW
            } else {
                SURFACE
            };
        }

        // Plane coordinates: e1 along world x projected on the plane, e2 = n x e1.
        let n = plane.normal;
        let mut e1 = Vector3::x() - n * n.x;
        if e1.norm() < 1e-3 {
            e1 = Vector3::y() - n * n.y;
        }
        let e1 = e1.normalize();
        let e2 = n.cross(&e1);
        let p0 = self.view.origin - n * plane.distance(&self.view.origin);

        // Blobs.
        let (w, hgt) = (self.view.width, self.view.height);
        let mut blob_of = vec![usize::MAX; self.n];
        let mut blobs: Vec<Vec<usize>> = Vec::new();
        let mut stack = Vec::new();
        for seed in 0..self.n {
            if labels[seed] != CANDIDATE || blob_of[seed] != usize::MAX {
                continue;
            }
            let id = blobs.len();
            let mut pix = Vec::new();
            blob_of[seed] = id;
            stack.push(seed);
            while let Some(i) = stack.pop() {
                pix.push(i);
                let (u, v) = (i % w, i / w);
                for dv in -1i64..=1 {
                    for du in -1i64..=1 {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        if uu < 0 || vv < 0 || uu >= w as i64 || vv >= hgt as i64 {
                            continue;
                        }
                        let j = vv as usize * w + uu as usize;
                        if labels[j] == CANDIDATE && blob_of[j] == usize::MAX {
                            blob_of[j] = id;
                            stack.push(j);
                        }
                    }
                }
            }
            blobs.push(pix);
        }

        // First pass: noise, objects, head-like blobs.
        let mut unknown = Vec::new();
        let mut head_like = Vec::new();
        // Each blob's score (the larger of its matched-filter sum and its top pixel) and
        // the centroid of its rays on the plane.
        let mut blob_score = Vec::with_capacity(blobs.len());
        for (id, pix) in blobs.iter().enumerate() {
            let k = pix.len();
            let zsum: f64 = pix.iter().map(|&i| height[i] / sigma[i]).sum();
            let zmax = pix
                .iter()
                .map(|&i| height[i] / sigma[i])
                .fold(f64::NEG_INFINITY, f64::max);
            let score = zsum / (k as f64).sqrt();
            let centroid = pix
                .iter()
                .map(|&i| self.on_plane(&plane, i))
                .sum::<Vector3<f64>>()
                / k as f64;
            blob_score.push((score.max(zmax), centroid));
            if score < cfg.detection_sigma && zmax < cfg.detection_sigma {
                for &i in pix {
                    labels[i] = WEAK;
                }
                continue;
            }
            let (u0, u1, v0, v1) = extent(pix, w);
            let too_large = k > MAX_HEAD_PIXELS
                || u1 - u0 + 1 > MAX_HEAD_EXTENT
                || v1 - v0 + 1 > MAX_HEAD_EXTENT;
            let too_tall = pix
                .iter()
                .any(|&i| height[i] > hmax && height[i] - hmax > 3.0 * sigma[i]);
            if too_large || too_tall {
                let reason = if too_large {
                    UnknownReason::TooLarge
                } else {
                    UnknownReason::TooTall
                };
                unknown.push(self.object(pix, &height, reason));
                for &i in pix {
                    labels[i] = OBJECT;
                }
            } else {
                head_like.push(id);
            }
        }

        // Second pass: head fits; other blobs' pixels are not data of a window.
        struct Candidate {
            id: usize,
            fit: HeadFit,
        }
        let mut candidates = Vec::new();
        for &id in &head_like {
            let pix = &blobs[id];
            let fit = self.fit_head(
                pix, id, &blob_of, &labels, &height, &sigma, &plane, &p0, &e1, &e2,
            );
            let Some(fit) = fit else {
                for &i in pix {
                    labels[i] = WEAK;
                }
                continue;
            };
            if fit.significance < cfg.detection_sigma {
                for &i in pix {
                    labels[i] = WEAK;
                }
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
                unknown.push(self.object(pix, &height, reason));
                for &i in pix {
                    labels[i] = OBJECT;
                }
                continue;
            }
            candidates.push(Candidate { id, fit });
        }

        // Spacing: heads too close to each other or to an object are ambiguous.
        let centre_world = |f: &HeadFit| p0 + e1 * f.centre[0] + e2 * f.centre[1];
        let object_points: Vec<Vector3<f64>> = (0..self.n)
            .filter(|&i| labels[i] == OBJECT)
            .map(|i| self.on_plane(&plane, i))
            .collect();
        let mut ambiguous = vec![false; candidates.len()];
        for (a, cand) in candidates.iter().enumerate() {
            let ca = centre_world(&cand.fit);
            // A raised blob nearby that may be a head (or the debris next to one): weak ones
            // count from NEIGHBOUR_Z, or half the score a mid-range head would have here.
            let limit = NEIGHBOUR_Z.max(0.5 * 0.5 * (hmin + hmax) / cand.fit.pixel_sigma);
            let crowded = blob_score.iter().enumerate().any(|(b, (score, centroid))| {
                b != cand.id && *score >= limit && (centroid - ca).norm() < cfg.min_bolt_spacing_m
            });
            let near = 0.5 * cfg.min_bolt_spacing_m;
            ambiguous[a] = crowded || object_points.iter().any(|p| (p - ca).norm() < near);
        }

        let mut bolts = Vec::new();
        let h_mid = 0.5 * (hmin + hmax);
        for (c, amb) in candidates.iter().zip(ambiguous) {
            let pix = &blobs[c.id];
            if amb {
                unknown.push(self.object(pix, &height, UnknownReason::Ambiguous));
                for &i in pix {
                    labels[i] = OBJECT;
                }
                continue;
            }
            if h_mid / c.fit.pixel_sigma < cfg.min_head_snr {
                unknown.push(self.object(pix, &height, UnknownReason::Unconfirmed));
                for &i in pix {
                    labels[i] = WEAK;
                }
                continue;
            }
            for &i in pix {
                labels[i] = HEAD;
            }
            let f = &c.fit;
            let pos = p0 + e1 * f.centre[0] + e2 * f.centre[1] + n * f.height;
            // Covariance: centre in the plane, height along the normal.
            let basis = [e1, e2];
            let mut cov = Matrix3::zeros();
            for a in 0..2 {
                for b in 0..2 {
                    cov += basis[a] * basis[b].transpose() * f.cov[a][b];
                }
            }
            cov += n * n.transpose() * (f.height_var + offset_var);
            let covariance: [[f64; 3]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|s| cov[(r, s)]));
            bolts.push(BoltEstimate {
                position: [pos.x, pos.y, pos.z],
                sigma: std::array::from_fn(|a| cov[(a, a)].max(0.0).sqrt()),
                covariance,
                height_m: f.height,
                pixels: pix.len(),
                significance: f.significance,
            });
        }
        bolts.sort_by(|a, b| {
            (a.position[0], a.position[1])
                .partial_cmp(&(b.position[0], b.position[1]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });

        let mut surface: Vec<f64> = (0..self.n)
            .filter(|&i| labels[i] == SURFACE)
            .map(|i| sigma[i])
            .collect();
        surface.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        let head_snr = surface.get(surface.len() / 2).map_or(0.0, |s| h_mid / s);
        Ok(GlobalEstimate {
            frames: self.frames,
            head_snr,
            plane: CoverPlane {
                normal: [n.x, n.y, n.z],
                point: [p0.x, p0.y, p0.z],
                inliers,
            },
            noise_scale: scale,
            bolts,
            unknown,
            view: self.view,
            labels,
            height_sigma: sigma,
        })
    }

    /// Pixel `i`'s ray meeting `plane`, world.
    fn on_plane(&self, plane: &Plane, i: usize) -> Vector3<f64> {
        ray_at(&self.view.origin, &self.rays[i], plane, 0.0)
    }

    fn object(&self, pix: &[usize], height: &[f64], reason: UnknownReason) -> UnknownObject {
        let mut sum = Vector3::zeros();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut top = f64::NEG_INFINITY;
        for &i in pix {
            let p = self.points[i];
            sum += p;
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            top = top.max(height[i]);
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

    /// The cover plane, its inlier count, the noise scale and the variance of its offset.
    fn fit_plane(&self) -> Result<(Plane, usize, f64, f64), GlobalBoltsError> {
        let all: Vec<usize> = (0..self.n).filter(|&i| self.valid[i]).collect();
        if all.len() < 3 {
            return Err(GlobalBoltsError::NoPlane);
        }
        let min_inliers = (all.len() / 10).max(3);
        let eye = self.view.origin;
        let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
        let mut remaining = all.clone();
        let mut planes: Vec<(Plane, usize)> = Vec::new();
        let gate = |plane: &Plane, i: usize| {
            plane.distance(&self.points[i]).abs() <= 3.0 * self.normal_sigma(plane, i) + 1e-3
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
                let Some(plane) =
                    Plane::through(&self.points[a], &self.points[b], &self.points[c], &eye)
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
                let s = scale * self.normal_sigma(&plane, i);
                if plane.distance(&self.points[i]).abs() <= 3.0 * s {
                    let wt = 1.0 / (s * s);
                    mean += self.points[i] * wt;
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
                let s = scale * self.normal_sigma(&plane, i);
                if plane.distance(&self.points[i]).abs() <= 3.0 * s {
                    let d = self.points[i] - mean;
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
                let s = scale * self.normal_sigma(&plane, i);
                let r = plane.distance(&self.points[i]);
                if r.abs() <= 3.0 * s {
                    residuals.push((r / self.normal_sigma(&plane, i)).abs());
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
        Ok((plane, inliers, scale, offset_var))
    }

    #[allow(clippy::too_many_arguments)]
    fn fit_head(
        &self,
        pix: &[usize],
        id: usize,
        blob_of: &[usize],
        labels: &[u8],
        height: &[f64],
        sigma: &[f64],
        plane: &Plane,
        p0: &Vector3<f64>,
        e1: &Vector3<f64>,
        e2: &Vector3<f64>,
    ) -> Option<HeadFit> {
        let cfg = self.config;
        let [hmin, hmax] = cfg.head_height_m;
        let h0 = 0.5 * (hmin + hmax);
        let w = self.view.width;
        let (u0, u1, v0, v1) = extent(pix, w);
        let ua = u0.saturating_sub(WINDOW_MARGIN);
        let va = v0.saturating_sub(WINDOW_MARGIN);
        let ub = (u1 + WINDOW_MARGIN).min(w - 1);
        let vb = (v1 + WINDOW_MARGIN).min(self.view.height - 1);
        let plane2d = |p: Vector3<f64>| {
            let d = p - p0;
            [d.dot(e1), d.dot(e2)]
        };
        let apothem = 0.5 * cfg.head_across_flats_m;
        let circumradius = apothem * 2.0 / 3f64.sqrt();
        let mut data = Vec::with_capacity((ub - ua + 1) * (vb - va + 1));
        let mut s_hh = 0.0;
        // Start: the blob's score-weighted centroid at the head top.
        let mut start = [0.0, 0.0];
        let mut zsum = 0.0;
        for v in va..=vb {
            for u in ua..=ub {
                let i = v * w + u;
                let other = blob_of[i] != usize::MAX && blob_of[i] != id && labels[i] != WEAK;
                if !self.valid[i] || other || labels[i] == OBJECT || labels[i] == BELOW {
                    continue;
                }
                let wt = 1.0 / (sigma[i] * sigma[i]);
                let at = LEVELS
                    .map(|f| plane2d(ray_at(&self.view.origin, &self.rays[i], plane, f * h0)));
                if blob_of[i] == id {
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
        start = [start[0] / zsum, start[1] / zsum];
        let pixel_sigma = pix
            .iter()
            .copied()
            .max_by(|&a, &b| {
                (height[a] / sigma[a])
                    .partial_cmp(&(height[b] / sigma[b]))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map_or(f64::INFINITY, |i| sigma[i]);

        let reach2 = (circumradius + 1e-6).powi(2);
        let turns: [[[f64; 2]; 3]; TURNS] = std::array::from_fn(|t| {
            let base = std::f64::consts::FRAC_PI_3 * t as f64 / TURNS as f64;
            std::array::from_fn(|k| {
                let a = base + std::f64::consts::FRAC_PI_3 * k as f64;
                [a.cos(), a.sin()]
            })
        });
        let lit = |px: &FitPixel, c: [f64; 2], normals: &[[f64; 2]; 3]| {
            let dm = [px.mid[0] - c[0], px.mid[1] - c[1]];
            if dm[0] * dm[0] + dm[1] * dm[1] > px.reach2 {
                return 0.0;
            }
            for (l, p) in px.at.iter().enumerate() {
                let d = [p[0] - c[0], p[1] - c[1]];
                if d[0] * d[0] + d[1] * d[1] <= reach2
                    && normals
                        .iter()
                        .all(|n| (n[0] * d[0] + n[1] * d[1]).abs() <= apothem)
                {
                    // The top face, or the side between this level and the one above.
                    return if l == 0 { 1.0 } else { LEVELS[l] + 0.125 };
                }
            }
            0.0
        };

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
                for (t, normals) in turns.iter().enumerate() {
                    let (mut a, mut b) = (0.0, 0.0);
                    for px in &data {
                        let m = lit(px, c, normals);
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
            let m = lit(px, best.0, &turns[best.1]);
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
}

/// Where a ray from `origin` along `ray` meets `plane` offset by `h`, world.
fn ray_at(origin: &Vector3<f64>, ray: &Vector3<f64>, plane: &Plane, h: f64) -> Vector3<f64> {
    let denom = plane.normal.dot(ray);
    let t = if denom.abs() > 1e-12 {
        (h - plane.distance(origin)) / denom
    } else {
        0.0
    };
    origin + ray * t
}

/// Column and row ranges of a blob.
fn extent(pix: &[usize], w: usize) -> (usize, usize, usize, usize) {
    let mut e = (usize::MAX, 0, usize::MAX, 0);
    for &i in pix {
        let (u, v) = (i % w, i / w);
        e = (e.0.min(u), e.1.max(u), e.2.min(v), e.3.max(v));
    }
    e
}

/// Wilson-Hilferty normal score of a chi-square value with `dof` degrees of freedom.
fn wilson_hilferty(chi2: f64, dof: f64) -> f64 {
    let s = 2.0 / (9.0 * dof);
    ((chi2 / dof).cbrt() - (1.0 - s)) / s.sqrt()
}

/// `ln erfc(x)` for `x >= 0` (Numerical Recipes' Chebyshev fit, relative error < 1.2e-7),
/// without underflow.
fn ln_erfc_pos(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x);
    let poly = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    t.ln() - x * x + poly
}

/// `ln Phi(x)`, the standard normal CDF, without underflow.
fn ln_phi(x: f64) -> f64 {
    let y = -x / std::f64::consts::SQRT_2;
    if y >= 0.0 {
        ln_erfc_pos(y) - std::f64::consts::LN_2
    } else {
        // Phi(x) = 1 - 0.5 erfc(x / sqrt 2).
        (1.0 - 0.5 * ln_erfc_pos(-y).exp()).ln()
    }
}

/// `ln (Phi(b) - Phi(a))` for `a < b`, stable in both tails.
fn ln_phi_diff(a: f64, b: f64) -> f64 {
    if a >= 0.0 {
        // Upper tail: Phi(b) - Phi(a) = Phi(-a) - Phi(-b).
        return ln_phi_diff(-b, -a);
    }
    let (la, lb) = (ln_phi(a), ln_phi(b));
    let r = (la - lb).exp();
    if r >= 1.0 {
        return f64::NEG_INFINITY;
    }
    lb + (-r).ln_1p()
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
                if self.labels.get(vv * w + uu) == Some(&OBJECT) {
                    return Visibility::Obstructed;
                }
            }
        }
        let i = v * w + u;
        match self.labels.get(i) {
            None | Some(&NO_DATA) => Visibility::NoData,
            Some(&BELOW) => Visibility::OffPlane,
            _ => Visibility::Seen {
                height_sigma_m: self.height_sigma.get(i).copied().unwrap_or(f64::INFINITY),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_tails_are_finite_and_accurate() {
        // Phi(0) = 0.5, Phi(-1.96) = 0.025, Phi(-10) = 7.62e-24.
        assert!((ln_phi(0.0) - 0.5f64.ln()).abs() < 1e-6);
        assert!((ln_phi(-1.959_964) - 0.025f64.ln()).abs() < 1e-5);
        assert!((ln_phi(-10.0) - 7.619_853e-24f64.ln()).abs() < 1e-4);
        assert!(ln_phi(-40.0).is_finite());
        assert!((ln_phi_diff(-1.0, 1.0) - 0.682_689_5f64.ln()).abs() < 1e-6);
        assert!(ln_phi_diff(30.0, 31.0).is_finite());
        assert!(ln_phi_diff(-31.0, -30.0).is_finite());
        assert!((wilson_hilferty(40.0, 40.0)).abs() < 0.2);
    }
}
