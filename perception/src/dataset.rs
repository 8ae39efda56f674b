//! Reading a data set that `sim dataset` wrote: `meta.json`, `labels.jsonl` and one `.npy`
//! depth image per sample (see `sim::dataset` for the layout).
//!
//! Every error names the file and, for `labels.jsonl`, the line.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use shared_types::dataset::DatasetMeta;
use shared_types::{CameraId, DepthFrame, Pose};

/// Why a data set could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A JSON file or line is not what `sim dataset` writes.
    #[error("{path}:{line}: {reason}")]
    Json {
        /// The file.
        path: PathBuf,
        /// Its line (1 for `meta.json`).
        line: usize,
        /// serde's reason.
        reason: String,
    },
    /// An image is not a little-endian float32 2-D `.npy` of the set's size.
    #[error("{path}: {reason}")]
    Image {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

/// One obstacle of a sample.
#[derive(Debug, Clone, Deserialize)]
pub struct ObstacleLabel {
    /// Its footprint's gap to the clearance zone, mm; negative: it intrudes.
    pub gap_mm: f64,
}

/// One line of `labels.jsonl`: the parts evaluation needs.
#[derive(Debug, Clone, Deserialize)]
pub struct SampleLabel {
    /// Index in the set.
    pub index: usize,
    /// The image, relative to the set's directory.
    pub file: String,
    /// Lateral offset of the tool axis from the head centre, mm.
    pub offset_mm: f64,
    /// `target_aim`.
    pub target_aim: bool,
    /// `target_clear`.
    pub target_clear: bool,
    /// The obstacles.
    pub obstacles: Vec<ObstacleLabel>,
    /// Camera to world at the exposure.
    pub camera_pose: Pose,
}

impl SampleLabel {
    /// The nearest obstacle's gap to the clearance zone, mm (`None` without obstacles).
    pub fn min_gap_mm(&self) -> Option<f64> {
        self.obstacles.iter().map(|o| o.gap_mm).reduce(f64::min)
    }
}

/// A data set's description and labels; images are read one at a time.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The directory.
    pub dir: PathBuf,
    /// `meta.json`.
    pub meta: DatasetMeta,
    /// `labels.jsonl`, in order.
    pub labels: Vec<SampleLabel>,
}

fn read(path: &Path) -> Result<Vec<u8>, DatasetError> {
    std::fs::read(path).map_err(|source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl Dataset {
    /// Reads `meta.json` and `labels.jsonl` of `dir`.
    pub fn open(dir: &Path) -> Result<Self, DatasetError> {
        let meta_path = dir.join("meta.json");
        let meta: DatasetMeta =
            serde_json::from_slice(&read(&meta_path)?).map_err(|e| DatasetError::Json {
                path: meta_path.clone(),
                line: e.line(),
                reason: e.to_string(),
            })?;
        let labels_path = dir.join("labels.jsonl");
        let text = String::from_utf8_lossy(&read(&labels_path)?).into_owned();
        let mut labels = Vec::with_capacity(meta.n);
        for (i, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let label = serde_json::from_str(line).map_err(|e| DatasetError::Json {
                path: labels_path.clone(),
                line: i + 1,
                reason: e.to_string(),
            })?;
            labels.push(label);
        }
        if labels.len() != meta.n {
            return Err(DatasetError::Json {
                path: labels_path,
                line: labels.len(),
                reason: format!("{} samples, meta.json says {}", labels.len(), meta.n),
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            meta,
            labels,
        })
    }

    /// The wrist frame of sample `i`, as the camera would have published it.
    pub fn frame(&self, i: usize) -> Result<DepthFrame, DatasetError> {
        let label = &self.labels[i];
        let path = self.dir.join(&label.file);
        let image = read_npy(&path, self.meta.width, self.meta.height)?;
        let bad = |reason: String| DatasetError::Image {
            path: path.clone(),
            reason,
        };
        let mut frame = DepthFrame::empty(CameraId::Wrist, self.meta.width, self.meta.height)
            .ok_or_else(|| bad("larger than a depth frame holds".into()))?;
        frame.header.tick = label.index as u64;
        frame.intrinsics = self.meta.intrinsics;
        frame.camera_pose = label.camera_pose;
        frame.depth[..image.len()].copy_from_slice(&image);
        Ok(frame)
    }
}

/// Reads a NumPy 1.0/2.0 `.npy` file of little-endian `float32`, C order, shape
/// (`height`, `width`).
pub fn read_npy(path: &Path, width: u32, height: u32) -> Result<Vec<f32>, DatasetError> {
    let bytes = read(path)?;
    let bad = |reason: &str| DatasetError::Image {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not a .npy file (no \\x93NUMPY magic)"));
    }
    let (header_len, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(bad("unknown .npy version")),
    };
    let header = bytes
        .get(start..start + header_len)
        .map(String::from_utf8_lossy)
        .ok_or_else(|| bad("header runs past the end of the file"))?;
    let compact: String = header.chars().filter(|c| !c.is_whitespace()).collect();
    if !compact.contains("'descr':'<f4'") {
        return Err(bad("not little-endian float32 ('descr' must be '<f4')"));
    }
    if !compact.contains("'fortran_order':False") {
        return Err(bad("Fortran order; C order expected"));
    }
    if !compact.contains(&format!("'shape':({height},{width})")) {
        return Err(DatasetError::Image {
            path: path.to_path_buf(),
            reason: format!("shape is not ({height}, {width}): header {}", header.trim()),
        });
    }
    let data = &bytes[start + header_len..];
    if data.len() != 4 * (width as usize) * (height as usize) {
        return Err(bad("data length does not match the shape"));
    }
    Ok(data
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, data: &[f32]) -> Vec<u8> {
        let mut h = header.to_string();
        let total = 10 + h.len() + 1;
        h.push_str(&" ".repeat(total.next_multiple_of(64) - total));
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        for v in data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    #[test]
    fn npy_images_are_read_and_bad_ones_named() {
        let dir = std::env::temp_dir().join(format!("perception-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.npy");
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
        std::fs::write(&good, npy(header, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])).unwrap();
        assert_eq!(
            read_npy(&good, 3, 2).unwrap(),
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
        let err = read_npy(&good, 2, 3).unwrap_err().to_string();
        assert!(err.contains("good.npy") && err.contains("shape"), "{err}");

        let f64s = dir.join("f64.npy");
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
        std::fs::write(&f64s, npy(header, &[0.0; 12])).unwrap();
        let err = read_npy(&f64s, 3, 2).unwrap_err().to_string();
        assert!(err.contains("f64.npy") && err.contains("float32"), "{err}");

        let short = dir.join("short.npy");
        let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
        std::fs::write(&short, npy(header, &[0.0; 5])).unwrap();
        assert!(
            read_npy(&short, 3, 2)
                .unwrap_err()
                .to_string()
                .contains("length")
        );

        let junk = dir.join("junk.npy");
        std::fs::write(&junk, b"hello").unwrap();
        assert!(
            read_npy(&junk, 3, 2)
                .unwrap_err()
                .to_string()
                .contains("magic")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
