//! The task handed to the planner, and the planner's word on how it stands.
//!
//! The robot side (the simulator from its scenario, or a cell controller from a vision system
//! or CAD data) publishes a [`TaskSpec`] once at the start: which bolts to remove, where they
//! roughly are, and their thread. The planner answers every primitive result with the next
//! goal or a [`PlannerStatus`] saying it is done or gave up; in lock-step the simulator holds
//! the next tick until one of the two arrives.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::impl_message;
use crate::{Header, InvalidDiscriminant, Pose, wire_enum};

/// Bolts a [`TaskSpec`] can carry.
pub const TASK_MAX_BOLTS: usize = 16;

/// The disassembly task.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/TaskSpec/v2")]
pub struct TaskSpec {
    /// Sequence number, tick at which the task holds, publish time.
    pub header: Header,
    /// Coarse bolt poses (head-top centre, z along the bolt axis out of the hole), base
    /// frame; the first `bolt_count` are valid. Coarse: off by the scenario's error.
    pub bolts: [Pose; TASK_MAX_BOLTS],
    /// Where the tool waits during a survey, base frame (head-top convention: the tool
    /// hovers above it along its z): a pose from which neither the arm nor the tool hides
    /// the cover from the global camera. Meaningless when `survey_frames` is 0.
    pub survey_pose: Pose,
    /// Thread pitch, m per revolution.
    pub pitch_m: f64,
    /// Engaged thread length, m.
    pub thread_length_m: f64,
    /// 1-sigma error of every coarse bolt position along base x, y and z, m: how far the
    /// survey's heads may be trusted over the coarse poses (0 on an axis: exact there).
    pub coarse_sigma_m: [f64; 3],
    /// Bolts in the task.
    pub bolt_count: u32,
    /// The bolt of the paper's single-bolt experiments (the first to remove).
    pub target_bolt: u32,
    /// Ticks between camera frames (33 at 30 Hz): a result at tick k is judged on the belief
    /// about the last frame at or before k.
    pub camera_period_ticks: u32,
    /// Global frames the planner has perception average, the arm parked at `survey_pose`,
    /// to find the bolts before the first one is taken out (0: no survey; the coarse poses
    /// are used as given).
    pub survey_frames: u32,
}

impl TaskSpec {
    /// A task of the bolts whose head tops are at `positions` (base frame, each bolt's axis
    /// along base z), all of one thread, the first the target, no survey and the coarse poses
    /// taken as exact: what every robot side starts from before setting the fields its
    /// source knows. Positions beyond [`TASK_MAX_BOLTS`] are dropped; a robot side checks
    /// its count against the capacity where it reads it, so it can name the file.
    pub fn new(
        positions: impl IntoIterator<Item = [f64; 3]>,
        pitch_m: f64,
        thread_length_m: f64,
        camera_period_ticks: u32,
    ) -> Self {
        let mut task = Self {
            header: Header::default(),
            bolts: [Pose::IDENTITY; TASK_MAX_BOLTS],
            survey_pose: Pose::IDENTITY,
            pitch_m,
            thread_length_m,
            coarse_sigma_m: [0.0; 3],
            bolt_count: 0,
            target_bolt: 0,
            camera_period_ticks,
            survey_frames: 0,
        };
        for (slot, position) in task.bolts.iter_mut().zip(positions) {
            slot.position = position;
            task.bolt_count += 1;
        }
        task
    }

    /// The valid bolt poses (clamped to the capacity if the count is corrupt).
    pub fn bolts(&self) -> &[Pose] {
        &self.bolts[..(self.bolt_count as usize).min(TASK_MAX_BOLTS)]
    }
}

wire_enum! {
    /// How the planner's work stands.
    PlanState {
        /// Still working: more goals will come.
        Running = 0,
        /// Every bolt it could remove is out; nothing more will come.
        Done = 1,
        /// It gave up (no plan, or retries used up); nothing more will come.
        Failed = 2,
    }
}

/// The planner's status, published when it finishes (and whenever it changes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/PlannerStatus/v1")]
pub struct PlannerStatus {
    /// Sequence number, tick of the result it answers, publish time.
    pub header: Header,
    /// Primitives dispatched so far.
    pub steps: u32,
    /// A [`PlanState`] as `u32`.
    pub state: u32,
}

impl PlannerStatus {
    /// The state, checked.
    pub fn state(&self) -> Result<PlanState, InvalidDiscriminant> {
        PlanState::from_raw(self.state)
    }
}

impl_message!(TaskSpec, PlannerStatus);

const _: () =
    assert!(core::mem::size_of::<TaskSpec>() == 24 + 56 * TASK_MAX_BOLTS + 56 + 16 + 24 + 16);
const _: () = assert!(core::mem::size_of::<PlannerStatus>() == 24 + 8);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_task_holds_its_bolts_in_order_and_drops_those_beyond_the_capacity() {
        let positions = (0..TASK_MAX_BOLTS + 3).map(|i| [i as f64, 0.5, 0.1]);
        let task = TaskSpec::new(positions, 1.25e-3, 0.01, 33);
        assert_eq!(task.bolt_count as usize, TASK_MAX_BOLTS);
        for (i, b) in task.bolts().iter().enumerate() {
            assert_eq!(b.position, [i as f64, 0.5, 0.1]);
            assert_eq!(b.rotation, Pose::IDENTITY.rotation);
        }
        assert_eq!(task.survey_frames, 0);
        assert_eq!(task.target_bolt, 0);

        let two = TaskSpec::new([[0.4, 0.1, 0.1], [0.6, 0.0, 0.1]], 1.25e-3, 0.01, 33);
        assert_eq!(two.bolts().len(), 2);
        assert_eq!(two.bolts()[1].position, [0.6, 0.0, 0.1]);
    }
}
