//! The goals the executive sends the controller: their ids (in order, from 1, so a result
//! names the goal it answers), the parameters of each primitive on a bolt of the task, and
//! their time budgets.

use shared_types::primitive_params::{
    ApproachParams, DisassembleParams, InsertParams, MateParams, PushParams,
};
use shared_types::{Header, Pose, PrimitiveGoal, PrimitiveKind, TaskSpec};

/// Sim-time budget of one goal, ms.
pub const GOAL_TIMEOUT_MS: u64 = 20_000;

/// Hands out the goals of one episode with ids in order: a result for an id that is not the
/// last one handed out answers a goal the executive no longer waits for.
#[derive(Debug, Clone)]
pub(super) struct GoalIssuer {
    next_id: u64,
}

impl GoalIssuer {
    /// An issuer whose first goal gets id 1.
    pub(super) fn new() -> Self {
        Self { next_id: 1 }
    }

    /// The next goal, with the next id: `kind` toward `target`, starting at `start_tick`.
    pub(super) fn issue(
        &mut self,
        start_tick: u64,
        kind: PrimitiveKind,
        target: Pose,
        params: [f64; 8],
        timeout_ms: u64,
        bolt_index: u32,
    ) -> PrimitiveGoal {
        let id = self.next_id;
        self.next_id += 1;
        PrimitiveGoal {
            header: Header {
                tick: start_tick,
                ..Header::default()
            },
            goal_id: id,
            target,
            params,
            timeout_ms,
            kind: kind.to_raw(),
            bolt_index,
        }
    }

    /// The next goal: primitive `kind` on bolt `index` of `task` (its coarse or surveyed
    /// pose), starting at `start_tick`, with the primitive's parameters.
    pub(super) fn for_bolt(
        &mut self,
        task: &TaskSpec,
        index: u32,
        kind: PrimitiveKind,
        start_tick: u64,
    ) -> PrimitiveGoal {
        let bolts = task.bolts();
        let bolt = bolts[index as usize % bolts.len().max(1)];
        let params = primitive_params(kind, task);
        self.issue(start_tick, kind, bolt, params, GOAL_TIMEOUT_MS, index)
    }
}

/// The parameters of primitive `kind` on a bolt of `task`: the defaults, and for
/// Disassemble the task's thread.
fn primitive_params(kind: PrimitiveKind, task: &TaskSpec) -> [f64; 8] {
    match kind {
        PrimitiveKind::Approach => ApproachParams::default().encode(),
        PrimitiveKind::Mate => MateParams::default().encode(),
        PrimitiveKind::Push => PushParams::default().encode(),
        PrimitiveKind::Insert => InsertParams::default().encode(),
        PrimitiveKind::Disassemble => DisassembleParams {
            pitch_m: task.pitch_m,
            thread_length_m: task.thread_length_m,
            ..DisassembleParams::default()
        }
        .encode(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_count_up_from_one_and_goals_carry_the_bolt() {
        let task = TaskSpec::new([[0.5, 0.0, 0.1], [0.6, 0.0, 0.1]], 1.25e-3, 0.01, 33);
        let mut goals = GoalIssuer::new();
        let a = goals.for_bolt(&task, 1, PrimitiveKind::Approach, 7);
        let b = goals.for_bolt(&task, 0, PrimitiveKind::Disassemble, 9);
        assert_eq!((a.goal_id, b.goal_id), (1, 2));
        assert_eq!((a.header.tick, a.bolt_index), (7, 1));
        assert_eq!(a.target, task.bolts()[1]);
        assert_eq!(a.timeout_ms, GOAL_TIMEOUT_MS);
        assert_eq!(
            b.params,
            DisassembleParams {
                pitch_m: 1.25e-3,
                thread_length_m: 0.01,
                ..DisassembleParams::default()
            }
            .encode()
        );
    }
}
