//! The task's bolt poses corrected by the global camera's survey.
//!
//! The task gives every bolt a coarse pose (from CAD or a fixture, off by millimetres); the
//! survey ([`shared_types::CoarseBolts`]) gives the heads the global camera found, each with
//! its covariance. Each task bolt takes the nearest head within [`MATCH_GATE_M`], nearest
//! pairs first and each head once, so two bolts never share a head. A bolt without a head
//! keeps its coarse pose: it may be hidden (debris lies there) or just not seen clearly
//! enough, and the wrist camera will look at it from above either way.

use shared_types::{CoarseBolts, SurveyStatus, TaskSpec};

/// Farthest a detected head may lie from a bolt's coarse pose (x-y) to be that bolt, m:
/// under half the smallest spacing of bolts on a cover (40 mm), so a head is never taken
/// for its neighbour, and wide enough for a few millimetres of coarse error.
pub const MATCH_GATE_M: f64 = 0.018;

/// What the survey changed.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SurveyUse {
    /// The survey's status.
    pub status: Option<SurveyStatus>,
    /// Bolts (task indices) moved onto a detected head, with how far, m.
    pub refined: Vec<(u32, f64)>,
    /// Bolts whose coarse pose lies in or next to an object the survey saw: hidden.
    pub obstructed: Vec<u32>,
    /// Bolts without a head or an object near them: not seen clearly enough.
    pub unseen: Vec<u32>,
    /// Heads that matched no bolt of the task.
    pub unmatched_heads: usize,
}

/// Moves the bolts of `task` onto the heads of `answer` (see the module documentation). A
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
    let heads = answer.bolts();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, b) in task.bolts().iter().enumerate() {
        for (j, h) in heads.iter().enumerate() {
            let d = (h.position[0] - b.position[0]).hypot(h.position[1] - b.position[1]);
            if d.is_finite() && d < MATCH_GATE_M {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut bolt_of_head = vec![None; heads.len()];
    let mut head_of_bolt = vec![None; n];
    for (d, i, j) in pairs {
        if head_of_bolt[i].is_none() && bolt_of_head[j].is_none() {
            head_of_bolt[i] = Some((j, d));
            bolt_of_head[j] = Some(i);
        }
    }
    for (i, matched) in head_of_bolt.iter().enumerate() {
        let bolt = &mut task.bolts[i];
        match matched {
            Some((j, _)) => {
                let moved = distance(&bolt.position, &heads[*j].position);
                bolt.position = heads[*j].position;
                used.refined.push((i as u32, moved));
            }
            None if near_an_object(&bolt.position, answer) => used.obstructed.push(i as u32),
            None => used.unseen.push(i as u32),
        }
    }
    used.unmatched_heads = bolt_of_head.iter().filter(|b| b.is_none()).count();
    used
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
        p[0] > o.min[0] - MATCH_GATE_M
            && p[0] < o.max[0] + MATCH_GATE_M
            && p[1] > o.min[1] - MATCH_GATE_M
            && p[1] < o.max[1] + MATCH_GATE_M
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::{Header, Pose, SurveyBolt, SurveyObject, TASK_MAX_BOLTS};

    fn task(positions: &[[f64; 3]]) -> TaskSpec {
        let mut bolts = [Pose::IDENTITY; TASK_MAX_BOLTS];
        for (b, p) in bolts.iter_mut().zip(positions) {
            b.position = *p;
        }
        TaskSpec {
            header: Header::default(),
            bolts,
            survey_pose: Pose::IDENTITY,
            pitch_m: 1.25e-3,
            thread_length_m: 0.01,
            bolt_count: positions.len() as u32,
            target_bolt: 0,
            camera_period_ticks: 33,
            survey_frames: 240,
        }
    }

    fn answer(heads: &[[f64; 3]], objects: &[([f64; 3], [f64; 3])]) -> CoarseBolts {
        let mut a = CoarseBolts::empty(1);
        a.status = SurveyStatus::Done.to_raw();
        for (slot, h) in a.bolts.iter_mut().zip(heads) {
            *slot = SurveyBolt {
                position: *h,
                covariance: [[1e-6, 0.0, 0.0], [0.0, 1e-6, 0.0], [0.0, 0.0, 1e-6]],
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

    #[test]
    fn bolts_take_the_nearest_head_each_head_once() {
        // Bolts 30 mm apart (closer than on the pack, to share a head within the gate).
        let mut t = task(&[[0.40, 0.0, 0.1], [0.43, 0.0, 0.1], [0.50, 0.0, 0.1]]);
        // Head A is 16 mm from bolt 0 and 14 mm from bolt 1; head B 17 mm from bolt 0 only.
        // Bolt by bolt, bolt 0 would take A and leave bolt 1 without a head; nearest pairs
        // first, bolt 1 takes A and bolt 0 takes B.
        let a = answer(
            &[[0.416, 0.0, 0.1], [0.383, 0.0, 0.1], [0.70, 0.0, 0.1]],
            &[],
        );
        let used = refine(&mut t, &a);
        assert_eq!(t.bolts[0].position, [0.383, 0.0, 0.1]);
        assert_eq!(t.bolts[1].position, [0.416, 0.0, 0.1]);
        assert_eq!(t.bolts[2].position, [0.50, 0.0, 0.1], "no head near it");
        assert_eq!(used.refined.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1]);
        assert_eq!(used.unseen, [2]);
        assert_eq!(used.unmatched_heads, 1);
    }

    #[test]
    fn a_bolt_next_to_an_object_is_obstructed_not_unseen() {
        let mut t = task(&[[0.40, 0.0, 0.1], [0.50, 0.1, 0.1]]);
        let a = answer(&[], &[([0.41, -0.02, 0.1], [0.45, 0.02, 0.12])]);
        let used = refine(&mut t, &a);
        assert_eq!(used.obstructed, [0]);
        assert_eq!(used.unseen, [1]);
        assert!(used.refined.is_empty());
    }

    #[test]
    fn a_failed_survey_changes_nothing() {
        let mut t = task(&[[0.40, 0.0, 0.1]]);
        let before = t;
        let mut a = answer(&[[0.401, 0.0, 0.1]], &[]);
        a.status = SurveyStatus::NoCover.to_raw();
        let used = refine(&mut t, &a);
        assert_eq!(t, before);
        assert_eq!(used.status, Some(SurveyStatus::NoCover));
        assert_eq!(used.unseen, [0]);
    }
}
