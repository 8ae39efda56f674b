//! Connected components (8-neighbourhood) of a pixel mask, in buffers allocated once.
//!
//! Each component's pixels are also kept in the order the fill reached them, so a caller
//! that sums over a component (the global camera's blob scores and centroids) gets the same
//! sums in every run without a second pass over the image.

/// Most components one labelling keeps with [`Components::with_capacity`]; pixels of later
/// components get no label.
pub const MAX_COMPONENTS: usize = 255;

/// Labels of the pixels of a mask: `0` outside it (or beyond the limit of components),
/// `1..=n` for its components in raster order of their first pixel.
#[derive(Debug, Clone)]
pub struct Components {
    labels: Vec<u32>,
    stack: Vec<u32>,
    /// The labelled pixels, component after component, each in the order the fill reached
    /// them.
    members: Vec<u32>,
    /// Where each component's pixels start in `members`, and where the last one ends.
    starts: Vec<u32>,
    limit: usize,
    count: usize,
}

impl Components {
    /// Buffers for images of up to `pixels` pixels, keeping up to [`MAX_COMPONENTS`]
    /// components.
    pub fn with_capacity(pixels: usize) -> Self {
        Self::with_limit(pixels, MAX_COMPONENTS)
    }

    /// Buffers for images of up to `pixels` pixels, keeping up to `limit` components
    /// (`pixels` keeps every one).
    pub fn with_limit(pixels: usize, limit: usize) -> Self {
        let limit = limit.min(pixels).min(u32::MAX as usize);
        Self {
            labels: vec![0; pixels],
            stack: Vec::with_capacity(pixels),
            members: Vec::with_capacity(pixels),
            starts: Vec::with_capacity(limit + 1),
            limit,
            count: 0,
        }
    }

    /// Labels the pixels of the `width` x `height` image for which `inside(i)` holds
    /// (`i` row-major). Returns the number of components.
    pub fn label(&mut self, width: usize, height: usize, inside: impl Fn(usize) -> bool) -> usize {
        let n = (width * height).min(self.labels.len());
        let labels = &mut self.labels[..n];
        labels.fill(0);
        self.members.clear();
        self.starts.clear();
        self.count = 0;
        for start in 0..n {
            if labels[start] != 0 || !inside(start) {
                continue;
            }
            if self.count == self.limit {
                break;
            }
            self.count += 1;
            let id = self.count as u32;
            self.starts.push(self.members.len() as u32);
            labels[start] = id;
            self.stack.clear();
            self.stack.push(start as u32);
            while let Some(i) = self.stack.pop() {
                self.members.push(i);
                let (u, v) = (i as usize % width, i as usize / width);
                for dv in -1i64..=1 {
                    for du in -1i64..=1 {
                        let (nu, nv) = (u as i64 + du, v as i64 + dv);
                        if nu < 0 || nv < 0 || nu >= width as i64 || nv >= height as i64 {
                            continue;
                        }
                        let j = nv as usize * width + nu as usize;
                        if j < n && labels[j] == 0 && inside(j) {
                            labels[j] = id;
                            self.stack.push(j as u32);
                        }
                    }
                }
            }
        }
        self.starts.push(self.members.len() as u32);
        self.count
    }

    /// The label of pixel `i` (0: none).
    pub fn of(&self, i: usize) -> usize {
        self.labels.get(i).copied().unwrap_or(0) as usize
    }

    /// Components found by the last [`Components::label`].
    pub fn count(&self) -> usize {
        self.count
    }

    /// The pixels of component `label` (`1..=count`) in the order the fill reached them
    /// (depth first from its first pixel in raster order); empty for any other label.
    pub fn pixels(&self, label: usize) -> &[u32] {
        match (
            self.starts.get(label.wrapping_sub(1)),
            self.starts.get(label),
        ) {
            (Some(&a), Some(&b)) => &self.members[a as usize..b as usize],
            _ => &[],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_neighbours_join_and_separate_blobs_do_not() {
        #[rustfmt::skip]
        let mask = [
            1, 0, 0, 0, 1,
            0, 1, 0, 0, 1,
            0, 0, 0, 0, 0,
            1, 1, 0, 1, 0,
        ];
        let mut c = Components::with_capacity(20);
        assert_eq!(c.label(5, 4, |i| mask[i] == 1), 4);
        assert_eq!((c.of(0), c.of(6)), (1, 1));
        assert_eq!((c.of(4), c.of(9)), (2, 2));
        assert_eq!((c.of(15), c.of(16), c.of(18)), (3, 3, 4));
        assert_eq!(c.of(2), 0);
        assert_eq!(c.pixels(1), &[0, 6]);
        assert_eq!(c.pixels(3), &[15, 16]);
        assert_eq!(c.pixels(4), &[18]);
        assert!(c.pixels(0).is_empty() && c.pixels(5).is_empty());
        // A stripe does not wrap around the row end.
        assert_eq!(c.label(5, 4, |i| i % 5 == 0 || i % 5 == 4), 2);
        assert_eq!(c.pixels(1), &[0, 5, 10, 15]);
    }

    #[test]
    fn the_limit_of_components_leaves_later_ones_unlabelled() {
        // Ten isolated pixels on a 20 x 1 row.
        let mut few = Components::with_limit(20, 3);
        assert_eq!(few.label(20, 1, |i| i % 2 == 0), 3);
        assert_eq!((few.of(4), few.of(6)), (3, 0));
        assert!(few.pixels(4).is_empty());
        let mut all = Components::with_limit(20, 20);
        assert_eq!(all.label(20, 1, |i| i % 2 == 0), 10);
        assert_eq!(all.pixels(10), &[18]);
    }
}
