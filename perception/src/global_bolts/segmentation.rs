//! Segmentation: each pixel's height above the cover and its sigma, the pixel classes the
//! later steps assign, and the blobs of raised pixels (8-connected, the geometry module's
//! [`Components`]) they classify.

use super::back_projection::BackProjection;
use super::cover_plane::Cover;
use crate::geometry::Components;

/// No return.
pub(super) const NO_DATA: u8 = 0;
/// On the cover (or not significantly above it).
pub(super) const SURFACE: u8 = 1;
/// Well below the cover (off it).
pub(super) const BELOW: u8 = 2;
/// Raised, but part of a blob that is noise or not a significant head.
pub(super) const WEAK: u8 = 3;
/// Part of a reported head.
pub(super) const HEAD: u8 = 4;
/// Part of an unknown object (or of a head that cannot be told from debris).
pub(super) const OBJECT: u8 = 5;
/// Pixels under consideration as a head (between the two passes).
pub(super) const CANDIDATE: u8 = 6;

/// A pixel is raised above this score.
const RAISED_Z: f64 = 2.5;

/// Height above the cover of every pixel, its sigma and its class.
pub(super) struct HeightImage {
    /// Signed height above the cover, m (0 without a return).
    pub(super) height: Vec<f64>,
    /// 1-sigma of `height`, noise scale and plane offset included, m (infinite without a
    /// return).
    pub(super) sigma: Vec<f64>,
    /// Class of each pixel: [`NO_DATA`], [`SURFACE`], [`BELOW`], [`CANDIDATE`] (raised)
    /// at first; the classification turns candidates into the others.
    pub(super) class: Vec<u8>,
}

impl HeightImage {
    /// Heights of the points above `cover`; pixels scoring above [`RAISED_Z`] are
    /// candidates, those well below it (more than 5 sigma and 10 mm) are [`BELOW`].
    pub(super) fn new(pts: &BackProjection, cover: &Cover) -> Self {
        let mut height = vec![0.0; pts.n];
        let mut sigma = vec![f64::INFINITY; pts.n];
        let mut class = vec![NO_DATA; pts.n];
        for i in 0..pts.n {
            if !pts.valid[i] {
                continue;
            }
            height[i] = cover.plane.height(&pts.points[i]);
            let s = cover.scale * pts.normal_sigma(&cover.plane, i);
            sigma[i] = (s * s + cover.offset_var).sqrt();
            let z = height[i] / sigma[i];
            class[i] = if z > RAISED_Z {
                CANDIDATE
            } else if z < -5.0 && height[i] < -0.01 {
                BELOW
            } else {
                SURFACE
            };
        }
        Self {
            height,
            sigma,
            class,
        }
    }
}

/// The 8-connected blobs of [`CANDIDATE`] pixels, in raster order of their first pixel.
pub(super) struct Blobs {
    components: Components,
}

impl Blobs {
    /// The blobs of the candidates of `class`, a `w` x `h` image; every blob is kept.
    pub(super) fn find(class: &[u8], w: usize, h: usize) -> Self {
        let mut components = Components::with_limit(class.len(), class.len());
        components.label(w, h, |i| class[i] == CANDIDATE);
        Self { components }
    }

    /// Number of blobs.
    pub(super) fn len(&self) -> usize {
        self.components.count()
    }

    /// The blob (`0..len`) of pixel `i`, if any.
    pub(super) fn of(&self, i: usize) -> Option<usize> {
        self.components.of(i).checked_sub(1)
    }

    /// The pixels of blob `id`, in the order the fill reached them.
    pub(super) fn pixels(&self, id: usize) -> &[u32] {
        self.components.pixels(id + 1)
    }
}

/// Column and row ranges of a blob: first and last column, first and last row.
pub(super) fn extent(pix: &[u32], w: usize) -> (usize, usize, usize, usize) {
    let mut e = (usize::MAX, 0, usize::MAX, 0);
    for &i in pix {
        let (u, v) = (i as usize % w, i as usize / w);
        e = (e.0.min(u), e.1.max(u), e.2.min(v), e.3.max(v));
    }
    e
}
