//! The global camera's survey as the process runs it: average exactly the frames a
//! [`SurveyRequest`] names, then answer with one [`CoarseBolts`].
//!
//! The planner asks for a survey once it has parked the arm off the cover, naming the first
//! tick and the number of frames ([`shared_types::SurveyRequest`]); the frames are chosen
//! by their ticks, never by when they arrive, so the answer is the same in every run of a
//! seed. [`crate::global_bolts`] does the estimate.

use nalgebra::Vector3;
use shared_types::{
    CoarseBolts, DepthFrame, Header, SURVEY_MAX_BOLTS, SURVEY_MAX_UNKNOWN, SurveyBolt,
    SurveyObject, SurveyRequest, SurveyStatus,
};

use crate::global_bolts::{
    CoverPlane, GlobalAccumulator, GlobalBoltsConfig, GlobalBoltsError, GlobalEstimate,
};

/// A survey under way, or none.
#[derive(Debug)]
pub struct Survey {
    config: GlobalBoltsConfig,
    accumulator: GlobalAccumulator,
    request: Option<SurveyRequest>,
    /// Frames of the request taken so far (refused ones too).
    taken: u32,
    first_tick: u64,
    /// Why a frame of this survey was refused, if one was.
    refused: Option<GlobalBoltsError>,
}

impl Survey {
    /// No survey under way; estimates with `config`. Allocates the accumulator's buffers.
    pub fn new(config: GlobalBoltsConfig) -> Self {
        Self {
            config,
            accumulator: GlobalAccumulator::new(),
            request: None,
            taken: 0,
            first_tick: 0,
            refused: None,
        }
    }

    /// Whether a survey is under way.
    pub fn active(&self) -> bool {
        self.request.is_some()
    }

    /// Starts the survey `request` asks for; one under way is dropped (the planner asked
    /// anew). A request for no frames is answered at once.
    pub fn start(&mut self, request: &SurveyRequest) -> Option<CoarseBolts> {
        if let Some(old) = self.request {
            tracing::warn!(
                old = old.survey_id,
                new = request.survey_id,
                "survey replaced before it ended"
            );
        }
        self.accumulator.reset();
        self.taken = 0;
        self.first_tick = 0;
        self.refused = None;
        if request.frames == 0 {
            self.request = None;
            let mut answer = CoarseBolts::empty(request.survey_id);
            answer.header.tick = request.header.tick;
            return Some(answer);
        }
        tracing::info!(
            survey = request.survey_id,
            from_tick = request.header.tick,
            frames = request.frames,
            "survey asked for"
        );
        self.request = Some(*request);
        None
    }

    /// Feeds a global frame: frames before the request's tick are not the survey's. Returns
    /// the answer when this frame was the survey's last.
    pub fn frame(&mut self, frame: &DepthFrame) -> Option<CoarseBolts> {
        let request = self.request?;
        let tick = frame.header.tick;
        if tick < request.header.tick {
            return None;
        }
        if self.taken == 0 {
            self.first_tick = tick;
        }
        self.taken += 1;
        tracing::debug!(tick, taken = self.taken, "survey frame");
        if let Err(e) = self.accumulator.add(frame)
            && self.refused.is_none()
        {
            self.refused = Some(e);
        }
        if self.taken < request.frames {
            return None;
        }
        self.request = None;
        let mut answer = CoarseBolts::empty(request.survey_id);
        answer.header = Header {
            tick,
            ..Header::default()
        };
        answer.first_tick = self.first_tick;
        answer.frames = self.taken;
        let status = match (&self.refused, self.accumulator.estimate(&self.config)) {
            (Some(e), _) => {
                tracing::warn!("survey {}: a frame was refused: {e}", request.survey_id);
                SurveyStatus::InconsistentFrames
            }
            (None, Ok(estimate)) => {
                fill(&mut answer, &estimate);
                tracing::info!(
                    survey = request.survey_id,
                    frames = self.taken,
                    bolts = estimate.bolts.len(),
                    unknown = estimate.unknown.len(),
                    "survey done"
                );
                SurveyStatus::Done
            }
            (None, Err(GlobalBoltsError::Empty)) => SurveyStatus::NoFrames,
            (None, Err(e)) => {
                tracing::warn!("survey {}: {e}", request.survey_id);
                SurveyStatus::NoCover
            }
        };
        answer.status = status.to_raw();
        Some(answer)
    }
}

/// The estimate into the message; beyond the message's capacity the rest is dropped (the
/// most significant heads and the largest objects first, so what is kept matters most).
fn fill(answer: &mut CoarseBolts, estimate: &GlobalEstimate) {
    answer.cover_normal = estimate.plane.normal;
    answer.cover_point = estimate.plane.point;
    let mut bolts: Vec<_> = estimate.bolts.iter().collect();
    bolts.sort_by(|a, b| b.significance.total_cmp(&a.significance));
    for (slot, b) in answer
        .bolts
        .iter_mut()
        .zip(bolts.iter().take(SURVEY_MAX_BOLTS))
    {
        *slot = SurveyBolt {
            position: b.position,
            covariance: b.covariance,
        };
        answer.bolt_count += 1;
    }
    let mut objects: Vec<_> = estimate.unknown.iter().collect();
    objects.sort_by_key(|o| std::cmp::Reverse(o.pixels));
    for (slot, o) in answer
        .objects
        .iter_mut()
        .zip(objects.iter().take(SURVEY_MAX_UNKNOWN))
    {
        let cover = cover_height(&estimate.plane, o.centroid);
        *slot = SurveyObject {
            min: [o.min_xy[0], o.min_xy[1], cover],
            max: [o.max_xy[0], o.max_xy[1], cover + o.max_height_m],
        };
        answer.object_count += 1;
    }
}

/// Height of the cover plane below (or above) `point`, along world z.
fn cover_height(plane: &CoverPlane, point: [f64; 3]) -> f64 {
    let n = Vector3::from(plane.normal);
    let p0 = Vector3::from(plane.point);
    if n.z.abs() < 1e-6 {
        return p0.z;
    }
    p0.z - (n.x * (point[0] - p0.x) + n.y * (point[1] - p0.y)) / n.z
}
