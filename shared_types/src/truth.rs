//! Simulator ground truth, for evaluation only.
//!
//! The evaluation recorder compares what the set believed and did with what really happened;
//! no process of the set may subscribe to it (a controller or planner reading it would be
//! cheating the experiment). Fixed-size like every message.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::impl_message;
use crate::{Header, InvalidDiscriminant, Pose, wire_enum};

/// Bolts whose out flag [`GroundTruthSample`] carries.
pub const TRUTH_MAX_BOLTS: usize = 16;
/// Obstacles whose position [`GroundTruthSample`] carries.
pub const TRUTH_MAX_OBSTACLES: usize = 8;

wire_enum! {
    /// The thread state of a bolt.
    BoltState {
        /// Tight in its thread.
        Seated = 0,
        /// Broken loose, turning in its thread.
        Loose = 1,
        /// The thread is out: the bolt is free.
        Out = 2,
    }
}

/// What was true in the simulated world at tick `header.tick`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/GroundTruthSample/v1")]
pub struct GroundTruthSample {
    /// Sequence number, tick, publish time.
    pub header: Header,
    /// Tool tip (socket) pose in the world.
    pub tool_tip: Pose,
    /// Obstacle positions, world, m; the first `obstacle_count` are valid.
    pub obstacles: [[f64; 3]; TRUTH_MAX_OBSTACLES],
    /// Lift of the target bolt out of its seat, m.
    pub target_rise: f64,
    /// Turns of the target bolt since the start (positive: loosening), revolutions.
    pub target_turns: f64,
    /// Index of the target bolt.
    pub target_bolt: u32,
    /// A [`BoltState`] as `u32`; read it with [`GroundTruthSample::target_state`].
    pub target_state: u32,
    /// Bolts in the world (the flags cover at most [`TRUTH_MAX_BOLTS`]).
    pub bolt_count: u32,
    /// Bit i set: bolt i is out of its thread.
    pub bolts_out: u32,
    /// Obstacles in the world (positions cover at most [`TRUTH_MAX_OBSTACLES`]).
    pub obstacle_count: u32,
    /// 1 while an arm link touches the pack, else 0.
    pub arm_pack_contact: u32,
}

impl GroundTruthSample {
    /// The target bolt's thread state, checked.
    pub fn target_state(&self) -> Result<BoltState, InvalidDiscriminant> {
        BoltState::from_raw(self.target_state)
    }

    /// True when bolt `i` is out of its thread (false beyond [`TRUTH_MAX_BOLTS`]).
    pub fn bolt_out(&self, i: usize) -> bool {
        i < TRUTH_MAX_BOLTS && self.bolts_out & (1 << i) != 0
    }
}

impl Default for GroundTruthSample {
    fn default() -> Self {
        Self {
            header: Header::default(),
            tool_tip: Pose::IDENTITY,
            obstacles: [[0.0; 3]; TRUTH_MAX_OBSTACLES],
            target_rise: 0.0,
            target_turns: 0.0,
            target_bolt: 0,
            target_state: BoltState::Seated.to_raw(),
            bolt_count: 0,
            bolts_out: 0,
            obstacle_count: 0,
            arm_pack_contact: 0,
        }
    }
}

impl_message!(GroundTruthSample);

const _: () = assert!(TRUTH_MAX_BOLTS <= 32, "bolts_out is a u32 bit set");
const _: () = assert!(
    core::mem::size_of::<GroundTruthSample>() == 24 + 56 + 8 * 3 * TRUTH_MAX_OBSTACLES + 16 + 4 * 6
);
const _: () = assert!(core::mem::align_of::<GroundTruthSample>() == 8);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_flags_and_state_read_back() {
        let s = GroundTruthSample {
            bolts_out: 0b101,
            target_state: 2,
            ..GroundTruthSample::default()
        };
        assert!(s.bolt_out(0) && !s.bolt_out(1) && s.bolt_out(2) && !s.bolt_out(40));
        assert_eq!(s.target_state(), Ok(BoltState::Out));
        assert!(
            GroundTruthSample {
                target_state: 9,
                ..s
            }
            .target_state()
            .is_err()
        );
    }
}
