//! What perception tells the planner: neural predicates and the geometry the primitives need.

use iceoryx2::prelude::ZeroCopySend;

use crate::Header;
use crate::header::impl_message;

/// Capacity of [`PredicateBelief::obstacles`].
pub const MAX_OBSTACLES: usize = 8;

/// Bits of [`PredicateBelief::flags`].
pub mod belief_flags {
    /// No neural predicate model is loaded; `target_aim`/`target_clear` are the uninformative
    /// prior `[0.5, 0.5]`, or geometric estimates when `GEOMETRIC_PREDICATES` is set.
    pub const NO_MODEL: u32 = 1 << 0;
    /// The wrist frame had too few valid pixels to judge; probabilities are low-confidence.
    pub const LOW_CONFIDENCE: u32 = 1 << 1;
    /// No bolt head was found in the wrist frame; `bolt_offset` is meaningless.
    pub const NO_BOLT: u32 = 1 << 2;
    /// The obstacle list was truncated to [`super::MAX_OBSTACLES`].
    pub const OBSTACLES_TRUNCATED: u32 = 1 << 3;
    /// `target_aim` and `target_clear` are probabilities from the image's geometry (bolt
    /// offset and obstacles with their uncertainties), not from a trained classifier.
    pub const GEOMETRIC_PREDICATES: u32 = 1 << 4;
}

/// One obstacle seen near the target, in the tool frame.
#[repr(C)]
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    ZeroCopySend,
    bytemuck::Pod,
    bytemuck::Zeroable,
    serde::Serialize,
)]
#[type_name("disasm/ObstacleEstimate/v1")]
pub struct ObstacleEstimate {
    /// Centre, m, tool frame.
    pub position: [f64; 3],
    /// Half extents of an axis-aligned box around it, m, tool frame.
    pub half_extent: [f64; 3],
    /// One-sigma uncertainty of `position`, m.
    pub position_std: [f64; 3],
}

/// The belief computed from the camera frames of tick `header.tick`.
///
/// Predicates are softmax outputs `[p_true, p_false]`, summing to one; the planner reasons
/// with these probabilities, not with a threshold.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/PredicateBelief/v1")]
pub struct PredicateBelief {
    /// `header.tick` is the tick of the frames this belief is about.
    pub header: Header,
    /// `target_aim`: the tool axis is aligned with the bolt within the engagement tolerance.
    pub target_aim: [f32; 2],
    /// `target_clear`: nothing is inside the socket's clearance zone.
    pub target_clear: [f32; 2],
    /// Bolt head centre relative to the tool axis, m, tool frame.
    pub bolt_offset: [f64; 3],
    /// One-sigma uncertainty of `bolt_offset`, m.
    pub bolt_offset_std: [f64; 3],
    /// Obstacles; the first `num_obstacles` are valid.
    pub obstacles: [ObstacleEstimate; MAX_OBSTACLES],
    /// Number of valid entries in `obstacles`.
    pub num_obstacles: u32,
    /// [`belief_flags`] bits.
    pub flags: u32,
    /// Fraction of wrist-frame pixels with a valid depth, 0..1.
    pub valid_fraction: f32,
    /// Reserved, zero.
    pub reserved: u32,
}

impl PredicateBelief {
    /// The uninformative belief about tick `tick`.
    pub fn uninformed(tick: u64) -> Self {
        Self {
            header: Header {
                tick,
                ..Header::default()
            },
            target_aim: [0.5, 0.5],
            target_clear: [0.5, 0.5],
            bolt_offset: [0.0; 3],
            bolt_offset_std: [f64::INFINITY; 3],
            obstacles: [ObstacleEstimate::default(); MAX_OBSTACLES],
            num_obstacles: 0,
            flags: belief_flags::NO_MODEL | belief_flags::NO_BOLT,
            valid_fraction: 0.0,
            reserved: 0,
        }
    }

    /// Why this belief cannot be used, if it cannot: a predicate that is not a probability
    /// pair (each in [0, 1]), a bolt offset or obstacle that is not finite, an uncertainty
    /// that is NaN or negative (infinite is "unknown"), more obstacles than the capacity. The
    /// planner and the controller drop such a belief and count it, so a corrupt or
    /// deliberately bad perception output never steers a primitive.
    pub fn check(&self) -> Result<(), &'static str> {
        let probability = |p: &[f32; 2]| p.iter().all(|v| (0.0..=1.0).contains(v));
        if !probability(&self.target_aim) {
            return Err("target_aim is not a pair of probabilities in [0, 1]");
        }
        if !probability(&self.target_clear) {
            return Err("target_clear is not a pair of probabilities in [0, 1]");
        }
        if !self.bolt_offset.iter().all(|v| v.is_finite()) {
            return Err("bolt_offset is not finite");
        }
        let sigma = |s: &[f64; 3]| s.iter().all(|v| *v >= 0.0);
        if !sigma(&self.bolt_offset_std) {
            return Err("bolt_offset_std is NaN or negative");
        }
        if self.num_obstacles as usize > MAX_OBSTACLES {
            return Err("num_obstacles is above the capacity");
        }
        for o in self.obstacles() {
            let finite = o
                .position
                .iter()
                .chain(&o.half_extent)
                .all(|v| v.is_finite());
            if !finite || !sigma(&o.position_std) {
                return Err("an obstacle estimate is not finite");
            }
        }
        if !(0.0..=1.0).contains(&self.valid_fraction) {
            return Err("valid_fraction is not in [0, 1]");
        }
        Ok(())
    }

    /// The valid obstacle estimates (clamped to the capacity if the count is corrupt).
    pub fn obstacles(&self) -> &[ObstacleEstimate] {
        let n = (self.num_obstacles as usize).min(MAX_OBSTACLES);
        &self.obstacles[..n]
    }
}

impl_message!(PredicateBelief);

const _: () = assert!(core::mem::size_of::<ObstacleEstimate>() == 72);
const _: () =
    assert!(core::mem::size_of::<PredicateBelief>() == 24 + 16 + 48 + 72 * MAX_OBSTACLES + 16);
const _: () = assert!(core::mem::align_of::<PredicateBelief>() == 8);

#[cfg(test)]
mod check_tests {
    use super::*;

    #[test]
    fn a_belief_with_a_bad_field_is_refused_naming_it() {
        let good = PredicateBelief::uninformed(3);
        assert_eq!(good.check(), Ok(()));
        let mut b = good;
        b.target_aim = [1.5, -0.5];
        assert!(b.check().unwrap_err().contains("target_aim"));
        let mut b = good;
        b.target_clear[1] = f32::NAN;
        assert!(b.check().unwrap_err().contains("target_clear"));
        let mut b = good;
        b.bolt_offset[2] = f64::NAN;
        assert!(b.check().unwrap_err().contains("bolt_offset"));
        let mut b = good;
        b.num_obstacles = 1;
        b.obstacles[0].position[0] = f64::INFINITY;
        assert!(b.check().unwrap_err().contains("obstacle"));
        let mut b = good;
        b.num_obstacles = 99;
        assert!(b.check().unwrap_err().contains("capacity"));
    }
}
