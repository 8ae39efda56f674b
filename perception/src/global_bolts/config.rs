//! What the global-camera detector expects: the camera's depth noise and the bolt heads it
//! looks for, with the range check every estimate runs first.

use super::GlobalBoltsError;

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
    /// a head-sized prism) shows, so head-like blobs are
    /// [`UnknownReason::Unconfirmed`](super::UnknownReason::Unconfirmed).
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
    /// Every field in its range, or the first that is not.
    pub(super) fn validate(&self) -> Result<(), GlobalBoltsError> {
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
