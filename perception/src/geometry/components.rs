//! Connected components (8-neighbourhood) of a pixel mask, in buffers allocated once.

/// Most components one labelling keeps; pixels of later components get no label.
pub const MAX_COMPONENTS: usize = 255;

/// Labels of the pixels of a mask: `0` outside it (or beyond [`MAX_COMPONENTS`]), `1..=n`
/// for its components in raster order of their first pixel.
#[derive(Debug, Clone)]
pub struct Components {
    labels: Vec<u8>,
    stack: Vec<u32>,
    count: usize,
}

impl Components {
    /// Buffers for images of up to `pixels` pixels.
    pub fn with_capacity(pixels: usize) -> Self {
        Self {
            labels: vec![0; pixels],
            stack: Vec::with_capacity(pixels),
            count: 0,
        }
    }

    /// Labels the pixels of the `width` x `height` image for which `inside(i)` holds
    /// (`i` row-major). Returns the number of components.
    pub fn label(&mut self, width: usize, height: usize, inside: impl Fn(usize) -> bool) -> usize {
        let n = (width * height).min(self.labels.len());
        let labels = &mut self.labels[..n];
        labels.fill(0);
        self.count = 0;
        for start in 0..n {
            if labels[start] != 0 || !inside(start) {
                continue;
            }
            if self.count == MAX_COMPONENTS {
                break;
            }
            self.count += 1;
            let id = self.count as u8;
            labels[start] = id;
            self.stack.clear();
            self.stack.push(start as u32);
            while let Some(i) = self.stack.pop() {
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
        // A stripe does not wrap around the row end.
        assert_eq!(c.label(5, 4, |i| i % 5 == 0 || i % 5 == 4), 2);
    }
}
