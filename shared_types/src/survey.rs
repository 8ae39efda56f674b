//! The global camera's survey of the cover: the planner asks for one, perception answers
//! with the bolt heads it found.
//!
//! One global frame cannot show an M8 head from 1 m (its depth noise is twice the head's
//! height), so the survey averages a few hundred frames of the still scene. Only the planner
//! knows when the scene is still (it parked the arm off the cover), so it asks: a
//! [`SurveyRequest`] names the first global frame to use and how many; perception averages
//! exactly those frames and publishes one [`CoarseBolts`] after the last of them. Both
//! sides count frames by their ticks, so the survey is the same in every run of a seed.

use iceoryx2::prelude::ZeroCopySend;

use crate::header::impl_message;
use crate::{Header, InvalidDiscriminant, wire_enum};

/// Bolt heads a [`CoarseBolts`] can carry.
pub const SURVEY_MAX_BOLTS: usize = 32;
/// Unknown objects a [`CoarseBolts`] can carry.
pub const SURVEY_MAX_UNKNOWN: usize = 16;

/// Average the global frames from tick `header.tick` on, `frames` of them, and report the
/// bolt heads they show.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/SurveyRequest/v1")]
pub struct SurveyRequest {
    /// `header.tick`: the first global frame to use is the first at or after it.
    pub header: Header,
    /// Identifies the survey; the answer carries it.
    pub survey_id: u64,
    /// Global frames to average.
    pub frames: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// One bolt head the survey found, base frame.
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
#[type_name("disasm/SurveyBolt/v1")]
pub struct SurveyBolt {
    /// Centre of the head's top face, m.
    pub position: [f64; 3],
    /// Covariance of `position`, m^2, row-major.
    pub covariance: [[f64; 3]; 3],
}

/// Something on the cover that is not a seated bolt head (debris, a block, the arm), as the
/// box it fills, base frame.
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
#[type_name("disasm/SurveyObject/v1")]
pub struct SurveyObject {
    /// Smallest corner, m (z: the cover).
    pub min: [f64; 3],
    /// Largest corner, m (z: its highest point).
    pub max: [f64; 3],
}

wire_enum! {
    /// How a survey ended.
    SurveyStatus {
        /// The frames were averaged and the estimate made; the lists hold what it found.
        Done = 0,
        /// None of the frames asked for had valid pixels.
        NoFrames = 1,
        /// No cover plane was found in the mean image.
        NoCover = 2,
        /// A frame did not fit the others (another size or camera pose): nothing is
        /// reported rather than a mean of two views.
        InconsistentFrames = 3,
    }
}

/// The survey's answer: the bolt heads and other objects on the cover.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("disasm/CoarseBolts/v1")]
pub struct CoarseBolts {
    /// `header.tick`: the last global frame averaged.
    pub header: Header,
    /// The request answered.
    pub survey_id: u64,
    /// Tick of the first frame averaged.
    pub first_tick: u64,
    /// Frames averaged.
    pub frames: u32,
    /// A [`SurveyStatus`] as `u32`.
    pub status: u32,
    /// Valid entries of `bolts`.
    pub bolt_count: u32,
    /// Valid entries of `objects`.
    pub object_count: u32,
    /// The cover plane's unit normal, towards the camera.
    pub cover_normal: [f64; 3],
    /// A point of the cover plane, m.
    pub cover_point: [f64; 3],
    /// The heads found; the first `bolt_count` are valid.
    pub bolts: [SurveyBolt; SURVEY_MAX_BOLTS],
    /// The other objects; the first `object_count` are valid.
    pub objects: [SurveyObject; SURVEY_MAX_UNKNOWN],
}

impl CoarseBolts {
    /// The answer to survey `survey_id` before anything was found.
    pub fn empty(survey_id: u64) -> Self {
        Self {
            header: Header::default(),
            survey_id,
            first_tick: 0,
            frames: 0,
            status: SurveyStatus::NoFrames.to_raw(),
            bolt_count: 0,
            object_count: 0,
            cover_normal: [0.0; 3],
            cover_point: [0.0; 3],
            bolts: [SurveyBolt::default(); SURVEY_MAX_BOLTS],
            objects: [SurveyObject::default(); SURVEY_MAX_UNKNOWN],
        }
    }

    /// The status, checked.
    pub fn status(&self) -> Result<SurveyStatus, InvalidDiscriminant> {
        SurveyStatus::from_raw(self.status)
    }

    /// The valid bolt heads (clamped to the capacity if the count is corrupt).
    pub fn bolts(&self) -> &[SurveyBolt] {
        &self.bolts[..(self.bolt_count as usize).min(SURVEY_MAX_BOLTS)]
    }

    /// The valid objects (clamped to the capacity if the count is corrupt).
    pub fn objects(&self) -> &[SurveyObject] {
        &self.objects[..(self.object_count as usize).min(SURVEY_MAX_UNKNOWN)]
    }
}

impl_message!(SurveyRequest, CoarseBolts);

const _: () = assert!(core::mem::size_of::<SurveyRequest>() == 24 + 16);
const _: () = assert!(core::mem::size_of::<SurveyBolt>() == 96);
const _: () = assert!(core::mem::size_of::<SurveyObject>() == 48);
const _: () = assert!(
    core::mem::size_of::<CoarseBolts>()
        == 24 + 16 + 16 + 48 + 96 * SURVEY_MAX_BOLTS + 48 * SURVEY_MAX_UNKNOWN
);
