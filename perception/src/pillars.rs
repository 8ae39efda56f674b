//! The input of the neural predicates: the wrist depth image re-projected into a height map
//! around the tool axis, with per-cell point features (a "pillar" grid, as in PointPillars).
//!
//! The wrist camera looks at the head obliquely from 80 mm beside the socket, so in the
//! image the head drifts by tens of pixels with the hover height, while the 1.5 mm aim
//! tolerance is about one pixel. Re-projected into the tool frame the question becomes
//! translation-invariant and metric: the grid is centred on the tool axis, a cell is
//! [`CELL_M`] wide, and each cell carries the exact mean position of the points that fall in
//! it, so a small CNN can place the head to a fraction of a cell and see what lies in the
//! clearance zone.
//!
//! Channels, per cell (row = tool y, column = tool x, both increasing): occupancy (1 when
//! any point fell in it), mean and largest height above the fitted pack top (in 10 mm), and
//! the points' mean offset from the cell centre along x and y (in cells, -0.5 to 0.5), then
//! the cell centre's x and y (in units of the grid's half-width). Heights come from
//! [`WristGeometry`]'s plane fit, so the grid can be built only when it found the pack top.
//!
//! Three more channels ([`GEOMETRY_CHANNELS`]) carry the geometry's own estimate of the bolt
//! head (the hexagon fit, a fraction of a tenth of a millimetre on a clear view, but fooled by
//! an obstacle on or beside the head): each cell's distance to the estimated head centre (in
//! units of the grid's half-width), the head's lateral offset from the tool axis (in 5 mm,
//! clipped to 3) in every cell, and 1 in every cell when a head was found (all three 0 when
//! not). A net takes either the first [`BASE_CHANNELS`] planes (the nets trained before these
//! channels existed) or all [`CHANNELS`]; the net learns when to trust the fit.

use crate::geometry::WristGeometry;

/// Cells per side.
pub const GRID: usize = 32;
/// Cell width, m.
pub const CELL_M: f64 = 1.5e-3;
/// Channels per cell from the points.
pub const BASE_CHANNELS: usize = 7;
/// Channels from the geometry's head estimate, after the base ones.
pub const GEOMETRY_CHANNELS: usize = 3;
/// Channels per cell.
pub const CHANNELS: usize = BASE_CHANNELS + GEOMETRY_CHANNELS;
/// The grid's shape: `[1, CHANNELS, GRID, GRID]`; a net's input is its first
/// [`BASE_CHANNELS`] or all [`CHANNELS`] planes.
pub const SHAPE: [usize; 4] = [1, CHANNELS, GRID, GRID];
/// Unit of the head-offset channel, m.
const OFFSET_UNIT_M: f32 = 5.0e-3;
/// Heights are clipped to this range above the pack top, m (the tool and the far floor
/// carry no information for the predicates).
const HEIGHT_RANGE_M: (f32, f32) = (-0.02, 0.04);
/// Height unit, m.
const HEIGHT_UNIT_M: f32 = 0.01;

/// The grid, built in place frame after frame; allocates only in [`PillarGrid::new`].
#[derive(Debug, Clone)]
pub struct PillarGrid {
    /// `SHAPE`, row-major.
    data: Vec<f32>,
    /// Per cell: points, sum of heights, largest height, sum of x and y offsets.
    acc: Vec<(u32, f32, f32, f32, f32)>,
}

impl Default for PillarGrid {
    fn default() -> Self {
        Self::new()
    }
}

impl PillarGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self {
            data: vec![0.0; CHANNELS * GRID * GRID],
            acc: vec![(0, 0.0, 0.0, 0.0, 0.0); GRID * GRID],
        }
    }

    /// The grid of the frame `geometry` last estimated; `false` (and an empty grid) when that
    /// estimate found no pack top.
    pub fn build(&mut self, geometry: &WristGeometry) -> bool {
        self.acc.fill((0, 0.0, 0.0, 0.0, 0.0));
        let half = GRID as f32 / 2.0;
        let cell = CELL_M as f32;
        let mut any = false;
        for (p, h) in geometry.scene_points() {
            any = true;
            let (gx, gy) = (p[0] / cell + half, p[1] / cell + half);
            if !(gx >= 0.0 && gy >= 0.0 && gx < GRID as f32 && gy < GRID as f32) {
                continue;
            }
            let (ix, iy) = (gx as usize, gy as usize);
            let h = h.clamp(HEIGHT_RANGE_M.0, HEIGHT_RANGE_M.1) / HEIGHT_UNIT_M;
            let a = &mut self.acc[iy * GRID + ix];
            a.2 = if a.0 == 0 { h } else { a.2.max(h) };
            a.0 += 1;
            a.1 += h;
            a.3 += gx - ix as f32 - 0.5;
            a.4 += gy - iy as f32 - 0.5;
        }
        let plane = GRID * GRID;
        for (i, a) in self.acc.iter().enumerate() {
            let (ix, iy) = (i % GRID, i / GRID);
            let n = a.0 as f32;
            let mean = |s: f32| if a.0 == 0 { 0.0 } else { s / n };
            let values = [
                if a.0 == 0 { 0.0 } else { 1.0 },
                mean(a.1),
                if a.0 == 0 { 0.0 } else { a.2 },
                mean(a.3),
                mean(a.4),
                (ix as f32 + 0.5 - half) / half,
                (iy as f32 + 0.5 - half) / half,
            ];
            for (c, v) in values.into_iter().enumerate() {
                self.data[c * plane + i] = v;
            }
        }
        let head = geometry
            .last_head()
            .map(|h| [h.centre.x as f32, h.centre.y as f32]);
        for i in 0..plane {
            let (ix, iy) = (i % GRID, i / GRID);
            let values = match head {
                Some([hx, hy]) => {
                    let (cx, cy) = (
                        (ix as f32 + 0.5 - half) * cell,
                        (iy as f32 + 0.5 - half) * cell,
                    );
                    [
                        (hx - cx).hypot(hy - cy) / (half * cell),
                        (hx.hypot(hy) / OFFSET_UNIT_M).min(3.0),
                        1.0,
                    ]
                }
                None => [0.0; GEOMETRY_CHANNELS],
            };
            for (c, v) in values.into_iter().enumerate() {
                self.data[(BASE_CHANNELS + c) * plane + i] = v;
            }
        }
        any
    }

    /// The grid: `SHAPE`, row-major.
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }

    /// Its first `channels` planes: the input of a net of `[1, channels, GRID, GRID]`.
    pub fn planes(&self, channels: usize) -> &[f32] {
        &self.data[..channels.min(CHANNELS) * GRID * GRID]
    }
}
