//! The order in which the executive takes the bolts of a task: the shortest tour planned in
//! the pack domain ([`crate::bolt_order`]), from the cover's middle when there is no survey
//! (the arm starts above it) and from the survey pose after one. When no order can be
//! planned the bolts are taken as listed: an order is an optimisation, never a reason to
//! stop.

use std::collections::VecDeque;

use shared_types::TaskSpec;

/// The middle of the bolts of `task` (x-y, m): where the arm starts when there is no survey.
pub(super) fn cover_middle(task: &TaskSpec) -> [f64; 2] {
    let bolts = task.bolts();
    let n = bolts.len().max(1) as f64;
    bolts.iter().fold([0.0, 0.0], |a, b| {
        [a[0] + b.position[0] / n, a[1] + b.position[1] / n]
    })
}

/// The bolts of `task` in the order of the shortest tour from its survey pose.
pub(super) fn from_survey_pose(task: &TaskSpec) -> VecDeque<u32> {
    let p = task.survey_pose.position;
    bolt_order(task, [p[0], p[1]])
}

/// The order in which to take the bolts of `task`, a tour from `home` (x-y, m).
pub(super) fn bolt_order(task: &TaskSpec, home: [f64; 2]) -> VecDeque<u32> {
    let positions: Vec<[f64; 2]> = task
        .bolts()
        .iter()
        .map(|b| [b.position[0], b.position[1]])
        .collect();
    match crate::bolt_order::cover_bolt_order(&positions, home) {
        Ok(order) => order.into_iter().map(|i| i as u32).collect(),
        Err(e) => {
            tracing::warn!("no bolt order planned ({e}); taking the bolts as listed");
            (0..positions.len() as u32).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tour_starts_at_the_bolt_nearest_home() {
        let task = TaskSpec::new(
            [[0.3, 0.0, 0.1], [0.5, 0.0, 0.1], [0.4, 0.0, 0.1]],
            1.25e-3,
            0.01,
            33,
        );
        let middle = cover_middle(&task);
        assert!(
            (middle[0] - 0.4).abs() < 1e-12 && middle[1] == 0.0,
            "{middle:?}"
        );
        let order: Vec<u32> = bolt_order(&task, [0.6, 0.0]).into_iter().collect();
        assert_eq!(order, [1, 2, 0]);
    }
}
