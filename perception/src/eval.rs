//! `perception eval`: the neural predicates against a labelled data set, with the
//! image-geometry predicates beside them as the baseline.
//!
//! For each predicate: accuracy (`p_true >= 0.5` decides), the expected calibration error
//! (ECE, [`ECE_BINS`] equal-width bins of the predicted class's confidence over [0.5, 1],
//! weighted by their share of samples), the confusion matrix, and the accuracy inside and
//! outside the band around the label's threshold where the label is decided by a fraction
//! of a pixel (`target_aim`: lateral offset within [`AIM_BAND_MM`] of the engagement
//! tolerance; `target_clear`: nearest obstacle's gap within [`CLEAR_BAND_MM`] of the zone).
//! The training script computes the same numbers the same way.

use serde::Serialize;

use crate::dataset::{Dataset, DatasetError};
use crate::geometric_predicates::{self, PredicateGeometry};
use crate::geometry::WristGeometry;
use crate::neural::{ModelError, NeuralPredicates, PREDICATES};

/// Bins of the expected calibration error.
pub const ECE_BINS: usize = 15;
/// Half-width of `target_aim`'s boundary band, mm (a wrist pixel is 1.2-2 mm at the head).
pub const AIM_BAND_MM: f64 = 0.25;
/// Half-width of `target_clear`'s boundary band, mm.
pub const CLEAR_BAND_MM: f64 = 1.0;

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The data set could not be read.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A net failed on an image.
    #[error("sample {index}: {source}")]
    Model {
        /// The sample.
        index: usize,
        /// The net's error.
        source: ModelError,
    },
}

/// A confusion matrix, the predicate being the positive class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Confusion {
    /// Predicted true, is true.
    pub true_positive: usize,
    /// Predicted false, is true.
    pub false_negative: usize,
    /// Predicted true, is false.
    pub false_positive: usize,
    /// Predicted false, is false.
    pub true_negative: usize,
}

/// Accuracy on a subset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SubsetAccuracy {
    /// Samples in it.
    pub n: usize,
    /// Share classified right (1 for an empty subset).
    pub accuracy: f64,
}

/// One predicate's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredicateScore {
    /// `target_aim` or `target_clear`.
    pub predicate: &'static str,
    /// Samples.
    pub n: usize,
    /// Share classified right.
    pub accuracy: f64,
    /// Expected calibration error.
    pub ece: f64,
    /// The confusion matrix.
    pub confusion: Confusion,
    /// Samples within the boundary band.
    pub near_boundary: SubsetAccuracy,
    /// The others.
    pub away_from_boundary: SubsetAccuracy,
    /// Wrong answers given with a confidence of 0.9 or more.
    pub confident_errors: usize,
}

/// One prediction and what it is scored against.
#[derive(Debug, Clone, Copy)]
pub struct Scored {
    /// The predicted probability that the predicate holds.
    pub p_true: f64,
    /// Whether it holds.
    pub truth: bool,
    /// The sample lies in the boundary band.
    pub near_boundary: bool,
}

fn subset(samples: impl Iterator<Item = bool>) -> SubsetAccuracy {
    let (n, right) = samples.fold((0, 0), |(n, r), ok| (n + 1, r + usize::from(ok)));
    SubsetAccuracy {
        n,
        accuracy: if n == 0 { 1.0 } else { right as f64 / n as f64 },
    }
}

/// Scores `samples` of `predicate`.
pub fn score(predicate: &'static str, samples: &[Scored]) -> PredicateScore {
    let mut confusion = Confusion::default();
    let mut bins = [(0usize, 0usize, 0.0f64); ECE_BINS];
    let mut confident_errors = 0;
    for s in samples {
        let pred = s.p_true >= 0.5;
        match (pred, s.truth) {
            (true, true) => confusion.true_positive += 1,
            (false, true) => confusion.false_negative += 1,
            (true, false) => confusion.false_positive += 1,
            (false, false) => confusion.true_negative += 1,
        }
        let conf = if pred { s.p_true } else { 1.0 - s.p_true };
        let bin = (((conf - 0.5) / 0.5 * ECE_BINS as f64) as usize).min(ECE_BINS - 1);
        bins[bin].0 += 1;
        bins[bin].1 += usize::from(pred == s.truth);
        bins[bin].2 += conf;
        if pred != s.truth && conf >= 0.9 {
            confident_errors += 1;
        }
    }
    let n = samples.len();
    let ece = bins
        .iter()
        .filter(|b| b.0 > 0)
        .map(|&(count, right, conf_sum)| {
            let c = count as f64;
            c / n as f64 * (right as f64 / c - conf_sum / c).abs()
        })
        .sum();
    let right = confusion.true_positive + confusion.true_negative;
    PredicateScore {
        predicate,
        n,
        accuracy: if n == 0 { 1.0 } else { right as f64 / n as f64 },
        ece,
        confusion,
        near_boundary: subset(
            samples
                .iter()
                .filter(|s| s.near_boundary)
                .map(|s| (s.p_true >= 0.5) == s.truth),
        ),
        away_from_boundary: subset(
            samples
                .iter()
                .filter(|s| !s.near_boundary)
                .map(|s| (s.p_true >= 0.5) == s.truth),
        ),
        confident_errors,
    }
}

/// What `perception eval` prints.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// The data set's directory.
    pub data: String,
    /// Its seed.
    pub seed: u64,
    /// The models' directory.
    pub models: String,
    /// The neural predicates, `target_aim` then `target_clear`.
    pub neural: Vec<PredicateScore>,
    /// The image-geometry predicates on the same images, as a baseline.
    pub geometric: Vec<PredicateScore>,
    /// Images the geometry refused.
    pub geometry_refused: usize,
    /// Images without the pack top in view, which the nets cannot judge.
    pub no_pack_top: usize,
}

/// Runs the nets and the geometric predicates on every sample of `data`.
pub fn evaluate(
    data: &Dataset,
    nets: &mut NeuralPredicates,
    geometry: &mut WristGeometry,
) -> Result<EvalReport, EvalError> {
    let tol = data.meta.engagement_tolerance_mm;
    let mut neural: [Vec<Scored>; 2] = Default::default();
    let mut geometric: [Vec<Scored>; 2] = Default::default();
    let mut geometry_refused = 0;
    let mut no_pack_top = 0;
    for (i, label) in data.labels.iter().enumerate() {
        let frame = data.frame(i)?;
        let near = [
            (label.offset_mm - tol).abs() < AIM_BAND_MM,
            label.min_gap_mm().is_some_and(|g| g.abs() < CLEAR_BAND_MM),
        ];
        let truth = [label.target_aim, label.target_clear];
        let mut belief = crate::depth_stats::belief_without_model(&frame);
        match geometry.estimate(&frame) {
            Ok(scene) => scene.write_into(&mut belief),
            Err(_) => geometry_refused += 1,
        }
        // A frame the nets cannot judge counts as their uninformed prior.
        let p = match nets.infer(frame.header.tick, geometry) {
            Ok(p) => p,
            Err(ModelError::NoPackTop { .. }) => {
                no_pack_top += 1;
                crate::neural::PredicateProbabilities {
                    aim: 0.5,
                    clear: 0.5,
                }
            }
            Err(source) => return Err(EvalError::Model { index: i, source }),
        };
        geometric_predicates::apply(&mut belief, &PredicateGeometry::default());
        let g = [belief.target_aim[0], belief.target_clear[0]];
        for k in 0..2 {
            let p_net = if k == 0 { p.aim } else { p.clear };
            neural[k].push(Scored {
                p_true: f64::from(p_net),
                truth: truth[k],
                near_boundary: near[k],
            });
            geometric[k].push(Scored {
                p_true: f64::from(g[k]),
                truth: truth[k],
                near_boundary: near[k],
            });
        }
    }
    Ok(EvalReport {
        data: data.dir.display().to_string(),
        seed: data.meta.seed,
        models: nets.source().to_string(),
        neural: (0..2).map(|k| score(PREDICATES[k], &neural[k])).collect(),
        geometric: (0..2)
            .map(|k| score(PREDICATES[k], &geometric[k]))
            .collect(),
        geometry_refused,
        no_pack_top,
    })
}

impl std::fmt::Display for EvalReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "data {} (seed {}), models {}",
            self.data, self.seed, self.models
        )?;
        writeln!(
            f,
            "{:<10} {:<13} {:>5} {:>9} {:>7} {:>5} {:>5} {:>5} {:>5} {:>13} {:>13} {:>9}",
            "method",
            "predicate",
            "n",
            "accuracy",
            "ECE",
            "TP",
            "FN",
            "FP",
            "TN",
            "near boundary",
            "away",
            "conf.err"
        )?;
        for (method, scores) in [("neural", &self.neural), ("geometric", &self.geometric)] {
            for s in scores {
                let c = s.confusion;
                writeln!(
                    f,
                    "{:<10} {:<13} {:>5} {:>8.2}% {:>7.4} {:>5} {:>5} {:>5} {:>5} {:>6.2}% ({:>4}) {:>6.2}% ({:>4}) {:>9}",
                    method,
                    s.predicate,
                    s.n,
                    100.0 * s.accuracy,
                    s.ece,
                    c.true_positive,
                    c.false_negative,
                    c.false_positive,
                    c.true_negative,
                    100.0 * s.near_boundary.accuracy,
                    s.near_boundary.n,
                    100.0 * s.away_from_boundary.accuracy,
                    s.away_from_boundary.n,
                    s.confident_errors
                )?;
            }
        }
        write!(
            f,
            "near boundary: target_aim offset within {AIM_BAND_MM} mm of the tolerance, \
             target_clear gap within {CLEAR_BAND_MM} mm of the zone; {} images refused by the \
             geometry, {} without the pack top",
            self.geometry_refused, self.no_pack_top
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(p_true: f64, truth: bool) -> Scored {
        Scored {
            p_true,
            truth,
            near_boundary: false,
        }
    }

    #[test]
    fn a_calibrated_predictor_has_a_small_ece_and_an_overconfident_one_a_large() {
        // 80 % right at confidence 0.8: calibrated.
        let mut calibrated: Vec<Scored> = (0..80).map(|_| s(0.8, true)).collect();
        calibrated.extend((0..20).map(|_| s(0.8, false)));
        let c = score("target_aim", &calibrated);
        assert!((c.accuracy - 0.8).abs() < 1e-12);
        assert!(c.ece < 1e-9, "{}", c.ece);
        assert_eq!(c.confusion.true_positive, 80);
        assert_eq!(c.confusion.false_positive, 20);
        // 80 % right at confidence 0.99: ECE 0.19.
        let mut over: Vec<Scored> = (0..80).map(|_| s(0.01, false)).collect();
        over.extend((0..20).map(|_| s(0.01, true)));
        let o = score("target_aim", &over);
        assert!((o.ece - 0.19).abs() < 1e-9, "{}", o.ece);
        assert_eq!(o.confident_errors, 20);
        assert_eq!(o.confusion.true_negative, 80);
        assert_eq!(o.confusion.false_negative, 20);
    }
}
