//! Every message the bus carries, in one place.
//!
//! Each type is `#[repr(C)]`, has only fixed-size fields, derives iceoryx2's `ZeroCopySend`
//! and carries a stable, versioned type name (`disasm/<Type>/v<N>`). The type name is what
//! iceoryx2 compares when a process opens a service, so two binaries built from different
//! crate paths still agree, and a changed layout that bumps the version is refused at open
//! time instead of being read as a garbled sample. Sizes and alignments are asserted at
//! compile time below: changing a field without updating the assertion (and the version) is a
//! compile error.
//!
//! Enumerations travel as plain `u32` discriminants with a typed accessor (`mode()`,
//! `kind()`, ...). Another process writes these bytes, and reading an out-of-range value as a
//! Rust `enum` would be undefined behaviour; reading a `u32` and converting it is not.
//!
//! Units are SI throughout (metres, radians, seconds, newtons, newton-metres) unless a field
//! name says otherwise (`_ns`, `_mm`).

mod belief;
mod camera;
mod control;
pub mod dataset;
mod header;
mod primitive;
pub mod primitive_params;
mod robot;
pub mod scene;
mod survey;
mod task;
mod truth;

pub use belief::{MAX_OBSTACLES, ObstacleEstimate, PredicateBelief, belief_flags};
pub use camera::{
    CameraId, CameraIntrinsics, DEPTH_MAX_HEIGHT, DEPTH_MAX_PIXELS, DEPTH_MAX_WIDTH, DepthFrame,
    Pose,
};
pub use control::{SimControl, SimControlKind};
pub use header::{Header, Message};
pub use primitive::{
    PrimitiveFeedback, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome, PrimitiveResult,
};
pub use robot::{
    ARM_NAME_LEN, ArmId, ArmMismatch, JointCommand, NUM_JOINTS, RobotState, SpindleMode,
    robot_status,
};
pub use survey::{
    CoarseBolts, SURVEY_MAX_BOLTS, SURVEY_MAX_UNKNOWN, SurveyBolt, SurveyObject, SurveyRequest,
    SurveyStatus,
};
pub use task::{PlanState, PlannerStatus, TASK_MAX_BOLTS, TaskSpec};
pub use truth::{BoltState, GroundTruthSample, TRUTH_MAX_BOLTS, TRUTH_MAX_OBSTACLES};

/// A `u32` on the bus that does not name a variant of the enum it encodes.
///
/// Returned by the typed accessors (`JointCommand::mode()` and friends) instead of a panic,
/// because the value was written by another process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InvalidDiscriminant {
    /// Name of the enum that was expected, e.g. `"SpindleMode"`.
    pub enum_name: &'static str,
    /// The raw value found in the message.
    pub value: u32,
}

impl core::fmt::Display for InvalidDiscriminant {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} has no variant {}", self.enum_name, self.value)
    }
}

impl std::error::Error for InvalidDiscriminant {}

/// Declares a `#[repr(u32)]` enum plus its checked conversion from the raw bus value.
macro_rules! wire_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident = $value:expr),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        #[repr(u32)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $value),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The raw value written on the bus.
            pub const fn to_raw(self) -> u32 {
                self as u32
            }

            /// Checked conversion from the raw value read off the bus.
            pub const fn from_raw(value: u32) -> Result<Self, $crate::InvalidDiscriminant> {
                match value {
                    $(v if v == $value => Ok($name::$variant),)+
                    _ => Err($crate::InvalidDiscriminant { enum_name: stringify!($name), value }),
                }
            }
        }
    };
}
pub(crate) use wire_enum;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_enums_round_trip_and_reject_unknown_values() {
        for mode in SpindleMode::ALL {
            assert_eq!(SpindleMode::from_raw(mode.to_raw()), Ok(*mode));
        }
        let err = SpindleMode::from_raw(77).unwrap_err();
        assert_eq!(err.enum_name, "SpindleMode");
        assert_eq!(err.to_string(), "SpindleMode has no variant 77");
        assert!(PrimitiveKind::from_raw(u32::MAX).is_err());
    }
}
