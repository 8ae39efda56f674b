//! The survey a task can ask for before its bolts: park at the survey pose, hold still
//! there while perception averages the global camera's frames, wait for the heads it found,
//! then move the bolts onto them ([`crate::survey::refine`]) and plan the tour from the
//! survey pose. A survey move that fails leaves the coarse poses as they are.

use shared_types::primitive_params::ApproachParams;
use shared_types::{
    CoarseBolts, Header, Pose, PredicateBelief, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome,
    PrimitiveResult, SurveyRequest,
};

use super::evidence::p_true;
use super::goals::GOAL_TIMEOUT_MS;
use super::state_machine::{Decision, Executive, Step};
use super::tour;
use crate::error::Result;

/// Where the executive stands with the survey.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SurveyPhase {
    /// None asked for, or it is over.
    Off,
    /// Moving to the survey pose.
    Parking,
    /// Holding still there while the frames of survey `.0` are taken.
    Surveying(u64),
    /// Waiting for the answer to survey `id`; the hold ended with a result at `answering`.
    Awaiting {
        /// The survey.
        id: u64,
        /// Tick of the hold's result, which the next goal answers.
        answering: u64,
    },
}

impl SurveyPhase {
    /// Whether the pending goal is one of the survey's moves (the park or the hold).
    pub(super) fn is_moving(self) -> bool {
        matches!(self, SurveyPhase::Parking | SurveyPhase::Surveying(_))
    }
}

/// A survey's id is its hold's goal id shifted by this, so the two never mix up in a log.
const SURVEY_ID_BASE: u64 = 1 << 32;
/// Hover of the tool above the survey pose, m.
const SURVEY_HOVER_M: f64 = 0.04;

impl Executive {
    /// A goal of the survey, pending from now: Approach to the survey pose, holding it
    /// `dwell_s`.
    pub(super) fn survey_goal(
        &mut self,
        belief: &PredicateBelief,
        start_tick: u64,
        dwell_s: f64,
    ) -> PrimitiveGoal {
        let target = Pose {
            position: self.task.survey_pose.position,
            ..Pose::IDENTITY
        };
        let params = ApproachParams {
            hover_m: SURVEY_HOVER_M,
            dwell_s,
            ..ApproachParams::default()
        }
        .encode();
        let timeout_ms = GOAL_TIMEOUT_MS + (dwell_s * 1e3).ceil() as u64;
        let goal = self.goals.issue(
            start_tick,
            PrimitiveKind::Approach,
            target,
            params,
            timeout_ms,
            u32::MAX,
        );
        let plan = if dwell_s > 0.0 {
            format!("(survey {} frames)", self.task.survey_frames)
        } else {
            "(park for the survey)".to_owned()
        };
        let step = Step {
            bolt: None,
            primitive: PrimitiveKind::Approach,
            outcome: PrimitiveOutcome::Timeout,
            belief_tick: belief.header.tick,
            p_aim: p_true(belief.target_aim),
            p_clear: p_true(belief.target_clear),
            plan,
            plan_probability: 1.0,
            ticks: 0,
            max_spindle_torque_nm: 0.0,
        };
        self.pending = Some((goal, step));
        goal
    }

    /// The survey's result: park reached (ask for the frames), frames taken (await the
    /// answer), or a failure (go on without the survey).
    pub(super) fn on_survey_step(
        &mut self,
        outcome: PrimitiveOutcome,
        result: &PrimitiveResult,
        belief: &PredicateBelief,
    ) -> Result<Decision> {
        if outcome != PrimitiveOutcome::Succeeded {
            tracing::warn!(
                ?outcome,
                "survey move failed; the coarse poses are used as given"
            );
            self.survey = SurveyPhase::Off;
            self.todo = tour::from_survey_pose(&self.task);
            return self.plan(belief, result.header.tick);
        }
        if self.survey == SurveyPhase::Parking {
            let period = u64::from(self.task.camera_period_ticks.max(1));
            let frames = u64::from(self.task.survey_frames);
            // Every frame asked for is taken before the hold ends: one period spare.
            let dwell_s = ((frames + 1) * period) as f64 * 1e-3;
            let start = result.header.tick + 1;
            let hold = self.survey_goal(belief, start, dwell_s);
            let id = SURVEY_ID_BASE + hold.goal_id;
            self.survey = SurveyPhase::Surveying(id);
            let request = SurveyRequest {
                header: Header {
                    tick: start,
                    ..Header::default()
                },
                survey_id: id,
                frames: self.task.survey_frames,
                reserved: 0,
            };
            return Ok(Decision::Survey(request, hold));
        }
        let SurveyPhase::Surveying(id) = self.survey else {
            return self.plan(belief, result.header.tick);
        };
        self.survey = SurveyPhase::Awaiting {
            id,
            answering: result.header.tick,
        };
        Ok(Decision::AwaitSurvey(id))
    }

    /// Whether the executive waits for the answer to a survey, and which.
    pub fn awaiting_survey(&self) -> Option<u64> {
        match self.survey {
            SurveyPhase::Awaiting { id, .. } => Some(id),
            _ => None,
        }
    }

    /// The survey's answer: the bolts take the heads it found, the bolt order is planned
    /// anew from the survey pose, and the first bolt's plan follows (its goal starts the
    /// tick after the result that ended the hold). An answer to another survey is ignored
    /// (`None`).
    pub fn on_survey(
        &mut self,
        answer: &CoarseBolts,
        belief: &PredicateBelief,
    ) -> Result<Option<Decision>> {
        let SurveyPhase::Awaiting { id, answering } = self.survey else {
            return Ok(None);
        };
        if answer.survey_id != id {
            return Ok(None);
        }
        self.survey = SurveyPhase::Off;
        let used = crate::survey::refine(&mut self.task, answer);
        tracing::info!(
            status = ?used.status,
            frames = answer.frames,
            refined = used.refined.len(),
            obstructed = ?used.obstructed,
            unseen = ?used.unseen,
            unmatched_heads = used.unmatched_heads,
            "survey answered"
        );
        self.todo = tour::from_survey_pose(&self.task);
        self.survey_used = Some(used);
        self.plan(belief, answering).map(Some)
    }
}
