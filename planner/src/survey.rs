//! The task's bolt poses corrected by the global camera's survey.
//!
//! The task gives every bolt a coarse pose (from CAD or a fixture) with its 1-sigma error
//! (`TaskSpec::coarse_sigma_m`); the survey ([`shared_types::CoarseBolts`]) gives the heads
//! the global camera found, each with its covariance. A head is a bolt's when it is
//! consistent with the bolt's coarse pose: its Mahalanobis distance under both covariances
//! is within [`GATE_CHI2`] and it lies within [`MAX_GATE_M`] (x-y). Pairs are taken nearest
//! (in that distance) first, each head and each bolt once, so two bolts never share a head.
//! A matched bolt takes the fusion of both (the Kalman update of the coarse pose by the
//! head): a survey of a few millimetres moves a coarse pose off by 5 mm almost onto the head,
//! and barely moves one known to a millimetre. A head the coarse pose rules out (a nut merged
//! with a head can pass for one, up to 8 mm off) moves nothing. A bolt without a head keeps
//! its coarse pose: it may be hidden (debris lies there) or just not seen clearly enough,
//! and the wrist camera will look at it from above either way.

use nalgebra::{Matrix3, Vector3};
use shared_types::{CoarseBolts, SurveyStatus, TaskSpec};

/// Chi-square bound (3 degrees of freedom, 99.9 %) on a head's squared Mahalanobis distance
/// from a bolt's coarse pose.
pub const GATE_CHI2: f64 = 16.27;

/// Farthest a head may lie from a bolt's coarse pose (x-y) to be that bolt, whatever the
/// covariances say, m: under half the bolt spacing of a cover (40 mm at the closest), so a
/// head is never taken for its neighbour's.
pub const MAX_GATE_M: f64 = 0.019;

/// What the survey changed.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SurveyUse {
    /// The survey's status.
    pub status: Option<SurveyStatus>,
    /// Bolts (task indices) moved by a detected head, with how far, m.
    pub refined: Vec<(u32, f64)>,
    /// Bolts whose coarse pose lies in or next to an object the survey saw: hidden.
    pub obstructed: Vec<u32>,
    /// Bolts without a head or an object near them: not seen clearly enough.
    pub unseen: Vec<u32>,
    /// Heads that matched no bolt of the task.
    pub unmatched_heads: usize,
}

/// Moves the bolts of `task` by the heads of `answer` (see the module documentation). A
/// survey that did not end `Done` changes nothing.
pub fn refine(task: &mut TaskSpec, answer: &CoarseBolts) -> SurveyUse {
    let mut used = SurveyUse {
        status: answer.status().ok(),
        ..SurveyUse::default()
    };
    let n = task.bolts().len();
    if used.status != Some(SurveyStatus::Done) {
        used.unseen = (0..n as u32).collect();
        return used;
    }
    let prior = Matrix3::from_diagonal(&Vector3::from(
        task.coarse_sigma_m
            .map(|s| if s.is_finite() && s > 0.0 { s * s } else { 0.0 }),
    ));
    let heads = answer.bolts();
    // (squared Mahalanobis distance, bolt, head, fused position) of every consistent pair.
    let mut pairs: Vec<(f64, usize, usize, [f64; 3])> = Vec::new();
    for (i, b) in task.bolts().iter().enumerate() {
        for (j, h) in heads.iter().enumerate() {
            let xy = (h.position[0] - b.position[0]).hypot(h.position[1] - b.position[1]);
            if xy < MAX_GATE_M
                && let Some((d2, fused)) = fuse(&b.position, &prior, &h.position, &h.covariance)
                && d2 < GATE_CHI2
            {
                pairs.push((d2, i, j, fused));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut head_taken = vec![false; heads.len()];
    let mut fused_of_bolt: Vec<Option<[f64; 3]>> = vec![None; n];
    for (_, i, j, fused) in pairs {
        if fused_of_bolt[i].is_none() && !head_taken[j] {
            fused_of_bolt[i] = Some(fused);
            head_taken[j] = true;
        }
    }
    for (i, fused) in fused_of_bolt.into_iter().enumerate() {
        let bolt = &mut task.bolts[i];
        match fused {
            Some(position) => {
                let moved = distance(&bolt.position, &position);
                bolt.position = position;
                used.refined.push((i as u32, moved));
            }
            None if near_an_object(&bolt.position, answer) => used.obstructed.push(i as u32),
            None => used.unseen.push(i as u32),
        }
    }
    used.unmatched_heads = head_taken.iter().filter(|&&t| !t).count();
    used
}

/// The squared Mahalanobis distance of head `h` (covariance `hc`) from coarse position `c`
/// (covariance `cc`), and the fused position; `None` when the covariances are not usable.
fn fuse(
    c: &[f64; 3],
    cc: &Matrix3<f64>,
    h: &[f64; 3],
    hc: &[[f64; 3]; 3],
) -> Option<(f64, [f64; 3])> {
    // Row-major rows into a matrix (symmetric, so the order does not matter).
    let hc = Matrix3::from_fn(|r, k| hc[r][k]);
    if !hc.iter().all(|v| v.is_finite()) {
        return None;
    }
    let innovation = Vector3::from(*h) - Vector3::from(*c);
    let s = (cc + hc).try_inverse()?;
    let d2 = innovation.dot(&(s * innovation));
    let fused = Vector3::from(*c) + cc * s * innovation;
    (d2.is_finite() && d2 >= 0.0 && fused.iter().all(|v| v.is_finite()))
        .then_some((d2, [fused.x, fused.y, fused.z]))
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Whether `p` (x-y) lies within the gate of an object's box.
fn near_an_object(p: &[f64; 3], answer: &CoarseBolts) -> bool {
    answer.objects().iter().any(|o| {
        p[0] > o.min[0] - MAX_GATE_M
            && p[0] < o.max[0] + MAX_GATE_M
            && p[1] > o.min[1] - MAX_GATE_M
            && p[1] < o.max[1] + MAX_GATE_M
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::{SurveyBolt, SurveyObject};

    /// A task of bolts at `positions` known to `sigma` (m) in x and y, exactly in z.
    fn task(positions: &[[f64; 3]], sigma: f64) -> TaskSpec {
        TaskSpec {
            coarse_sigma_m: [sigma, sigma, 0.0],
            survey_frames: 240,
            ..TaskSpec::new(positions.iter().copied(), 1.25e-3, 0.01, 33)
        }
    }

    /// A survey that found `heads` (each with sigma `sigma` on every axis) and `objects`.
    fn answer(heads: &[[f64; 3]], sigma: f64, objects: &[([f64; 3], [f64; 3])]) -> CoarseBolts {
        let mut a = CoarseBolts::empty(1);
        a.status = SurveyStatus::Done.to_raw();
        let v = sigma * sigma;
        for (slot, h) in a.bolts.iter_mut().zip(heads) {
            *slot = SurveyBolt {
                position: *h,
                covariance: [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]],
            };
            a.bolt_count += 1;
        }
        for (slot, (min, max)) in a.objects.iter_mut().zip(objects) {
            *slot = SurveyObject {
                min: *min,
                max: *max,
            };
            a.object_count += 1;
        }
        a
    }

    fn close(a: &[f64; 3], b: &[f64; 3], tol: f64) -> bool {
        distance(a, b) < tol
    }

    #[test]
    fn bolts_take_the_nearest_head_each_head_once() {
        // Bolts 30 mm apart (closer than on the pack, to share a head within the gate),
        // known to 5 mm; heads to 1 mm.
        let mut t = task(
            &[[0.40, 0.0, 0.1], [0.43, 0.0, 0.1], [0.50, 0.0, 0.1]],
            0.005,
        );
        // Head A is 16 mm from bolt 0 and 14 mm from bolt 1; head B 17 mm from bolt 0 only.
        // Bolt by bolt, bolt 0 would take A and leave bolt 1 without a head; nearest pairs
        // first, bolt 1 takes A and bolt 0 takes B.
        let a = answer(
            &[[0.416, 0.0, 0.1], [0.383, 0.0, 0.1], [0.70, 0.0, 0.1]],
            0.001,
            &[],
        );
        let used = refine(&mut t, &a);
        // The fusion: 25/26 of the way from the coarse pose to the head.
        assert!(close(
            &t.bolts[0].position,
            &[0.40 - 0.017 * 25.0 / 26.0, 0.0, 0.1],
            1e-9
        ));
        assert!(close(
            &t.bolts[1].position,
            &[0.43 - 0.014 * 25.0 / 26.0, 0.0, 0.1],
            1e-9
        ));
        assert_eq!(t.bolts[2].position, [0.50, 0.0, 0.1], "no head near it");
        assert_eq!(used.refined.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1]);
        assert_eq!(used.unseen, [2]);
        assert_eq!(used.unmatched_heads, 1);
    }

    #[test]
    fn a_head_the_coarse_pose_rules_out_moves_nothing() {
        // Known to 1 mm: a head 8 mm off with a 0.5 mm sigma (a nut merged with a head) is
        // another thing; one 1.5 mm off is the bolt and moves it 4/5 of the way.
        let mut t = task(&[[0.40, 0.0, 0.1], [0.50, 0.0, 0.1]], 0.001);
        let a = answer(&[[0.408, 0.0, 0.1], [0.5015, 0.0, 0.1]], 0.0005, &[]);
        let used = refine(&mut t, &a);
        assert_eq!(t.bolts[0].position, [0.40, 0.0, 0.1]);
        assert!(close(&t.bolts[1].position, &[0.5012, 0.0, 0.1], 1e-9));
        assert_eq!(used.unseen, [0]);
        assert_eq!(used.unmatched_heads, 1);
    }

    #[test]
    fn a_bolt_next_to_an_object_is_obstructed_not_unseen() {
        let mut t = task(&[[0.40, 0.0, 0.1], [0.50, 0.1, 0.1]], 0.005);
        let a = answer(&[], 0.001, &[([0.41, -0.02, 0.1], [0.45, 0.02, 0.12])]);
        let used = refine(&mut t, &a);
        assert_eq!(used.obstructed, [0]);
        assert_eq!(used.unseen, [1]);
        assert!(used.refined.is_empty());
    }

    #[test]
    fn a_failed_survey_or_unusable_covariances_change_nothing() {
        let mut t = task(&[[0.40, 0.0, 0.1]], 0.005);
        let before = t;
        let mut a = answer(&[[0.401, 0.0, 0.1]], 0.001, &[]);
        a.status = SurveyStatus::NoCover.to_raw();
        let used = refine(&mut t, &a);
        assert_eq!(t, before);
        assert_eq!(used.status, Some(SurveyStatus::NoCover));
        assert_eq!(used.unseen, [0]);
        let mut a = answer(&[[0.401, 0.0, 0.1]], 0.001, &[]);
        a.bolts[0].covariance[0][0] = f64::NAN;
        refine(&mut t, &a);
        assert_eq!(t, before);
    }
}
