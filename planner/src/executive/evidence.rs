//! How the executive reads a belief: a neural predicate's softmax becomes the probability
//! that the predicate holds, and the Inserts that did not engage at the present pose weigh
//! against `target_aim` (Bayes' rule), so a net that keeps saying "aimed" where the socket
//! keeps missing is outweighed and the next plan mates.

/// `P(NoEngagement | aimed) / P(NoEngagement | not aimed)`: how much an Insert that did not
/// engage says against `target_aim`. An aimed socket that misses (the flats never met in
/// the search turn) is rare, an unaimed one that engages never happens.
pub const INSERT_MISS_LIKELIHOOD_RATIO: f64 = 0.02;

/// The probability that a predicate holds from its softmax `[true, false]`; an unusable
/// softmax (not finite, negative, or all zero) says nothing: 0.5.
pub(super) fn p_true(softmax: [f32; 2]) -> f64 {
    let (t, f) = (f64::from(softmax[0]), f64::from(softmax[1]));
    if t + f > 0.0 && t >= 0.0 && f >= 0.0 && t.is_finite() && f.is_finite() {
        t / (t + f)
    } else {
        0.5
    }
}

/// `p(target_aim)` after `misses` Inserts that did not engage at this pose (Bayes' rule with
/// [`INSERT_MISS_LIKELIHOOD_RATIO`] per miss): a net that keeps saying "aimed" where the
/// socket keeps missing is outweighed after a miss or two, and the plan mates.
pub(super) fn with_misses(p: f64, misses: u32) -> f64 {
    let l = INSERT_MISS_LIKELIHOOD_RATIO.powi(misses.min(16) as i32);
    let num = p * l;
    if num + (1.0 - p) > 0.0 {
        num / (num + (1.0 - p))
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_softmax_is_normalised_and_an_unusable_one_says_nothing() {
        assert_eq!(p_true([0.25, 0.75]), 0.25);
        assert_eq!(p_true([1.0, 3.0]), 0.25);
        assert_eq!(p_true([0.0, 0.0]), 0.5);
        assert_eq!(p_true([f32::NAN, 0.5]), 0.5);
        assert_eq!(
            p_true([1.5, -0.5]),
            0.5,
            "a negative entry is no probability"
        );
    }

    #[test]
    fn one_miss_outweighs_a_confident_aim() {
        assert_eq!(with_misses(0.9, 0), 0.9);
        let after_one = with_misses(0.9, 1);
        assert!((after_one - 0.018 / 0.118).abs() < 1e-12, "{after_one}");
        assert!(with_misses(0.9, 2) < 0.01);
        // Certainty stays certainty: no miss turns "surely aimed" into a division by zero.
        assert_eq!(with_misses(1.0, 3), 1.0);
    }
}
