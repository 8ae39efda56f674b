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
