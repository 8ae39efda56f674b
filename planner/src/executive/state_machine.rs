//! The executive's state and its transitions: the first decision, and the next one after
//! every result. The facts known for certain about the bolt being worked on move on with the
//! results; the plan is searched anew from them under the newest belief; retries are counted
//! per primitive and bounded, and a bolt that cannot be taken out is given up so the
//! executive goes on with the next.

use std::collections::VecDeque;

use shared_types::{
    PlanState, PredicateBelief, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome, PrimitiveResult,
    SurveyRequest, TaskSpec,
};

use super::Method;
use super::evidence::{p_true, with_misses};
use super::goals::GoalIssuer;
use super::problem_text::{PROBLEM_LABEL, kind_of, problem_text, uncertain_facts};
use super::survey_phase::SurveyPhase;
use super::tour;
use crate::ast::Domain;
use crate::belief::{self, BeliefConfig};
use crate::error::Result;
use crate::parse_problem;
use crate::search::{self, HeuristicKind, SearchConfig, SearchKind};

/// Failures of one primitive kind after which the executive gives up.
pub const MAX_FAILURES_PER_PRIMITIVE: u32 = 3;

/// What the executive knows for certain about the bolt it works on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Facts {
    /// The tool hovers above the bolt, the wrist camera on it.
    pub above: bool,
    /// A Mate could not see the head; a Push must clear the view before the next Mate.
    pub view_blocked: bool,
    /// The socket is seated on the head.
    pub cramped: bool,
    /// Inserts that did not engage since the last Mate: evidence against `target_aim` at
    /// the present pose, which the next plans weigh with the belief.
    pub missed_inserts: u32,
    /// The bolt is out.
    pub disassembled: bool,
}

/// One executed primitive, with the belief behind the decision.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Step {
    /// The bolt it worked on (index into the task's bolts); none for the survey's moves.
    pub bolt: Option<u32>,
    /// The primitive.
    pub primitive: PrimitiveKind,
    /// How it ended.
    pub outcome: PrimitiveOutcome,
    /// Tick of the belief the decision used.
    pub belief_tick: u64,
    /// `p(target_aim)` the plan used: the belief's, weighed with the Inserts that missed at
    /// this pose since the last Mate.
    pub p_aim: f64,
    /// `p(target_clear)` of that belief.
    pub p_clear: f64,
    /// The whole plan that was chosen, in IPC form.
    pub plan: String,
    /// Its success probability under the belief.
    pub plan_probability: f64,
    /// Ticks the primitive took.
    pub ticks: u64,
    /// Largest spindle torque it measured, Nm.
    pub max_spindle_torque_nm: f64,
}

/// What the executive does next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// Send this goal.
    Dispatch(PrimitiveGoal),
    /// Send this survey request, then this goal (which holds the arm still for it).
    Survey(SurveyRequest, PrimitiveGoal),
    /// Send nothing yet: the answer to survey `.0` comes first
    /// ([`Executive::on_survey`]).
    AwaitSurvey(u64),
    /// Nothing more: done or failed.
    Finish(PlanState),
}

/// How the work on one bolt ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct BoltOutcome {
    /// The bolt (index into the task's bolts).
    pub bolt: u32,
    /// It is out.
    pub removed: bool,
    /// Why not: the outcome of the primitive that made the executive give the bolt up
    /// (`None` when it is out, or when no plan was found).
    pub reason: Option<PrimitiveOutcome>,
}

/// The executive's state.
#[derive(Debug, Clone)]
pub struct Executive {
    pub(super) domain: Domain,
    pub(super) task: TaskSpec,
    /// The bolts still to do, the one being worked on first.
    pub(super) todo: VecDeque<u32>,
    pub(super) done: Vec<BoltOutcome>,
    pub(super) facts: Facts,
    pub(super) goals: GoalIssuer,
    pub(super) failures: [u32; 5],
    pub(super) pending: Option<(PrimitiveGoal, Step)>,
    pub(super) steps: Vec<Step>,
    pub(super) search: SearchConfig,
    pub(super) method: Method,
    pub(super) survey: SurveyPhase,
    pub(super) survey_used: Option<crate::survey::SurveyUse>,
}

impl Executive {
    /// An executive for `task` planning in `domain` (the bolt domain of `domains/bolt.pddl`).
    pub fn new(domain: Domain, task: TaskSpec) -> Self {
        Self::with_method(domain, task, Method::Neurosymbolic)
    }

    /// The same, deciding by `method`.
    pub fn with_method(domain: Domain, task: TaskSpec, method: Method) -> Self {
        let survey = if task.survey_frames > 0 && task.bolt_count > 0 {
            SurveyPhase::Parking
        } else {
            SurveyPhase::Off
        };
        // Without a survey the arm starts above the cover's middle and the planned tour
        // starts there. With one the tour starts at the survey pose and is planned when the
        // survey is over, on the poses it gave (an optimal tour of 14 bolts is a search of
        // a second or two: once per episode is enough).
        let todo = if survey == SurveyPhase::Off {
            tour::bolt_order(&task, tour::cover_middle(&task))
        } else {
            (0..task.bolts().len() as u32).collect()
        };
        Self {
            domain,
            task,
            todo,
            done: Vec::new(),
            facts: Facts::default(),
            goals: GoalIssuer::new(),
            failures: [0; 5],
            pending: None,
            steps: Vec::new(),
            search: SearchConfig {
                search: SearchKind::Astar,
                heuristic: HeuristicKind::Blind,
                ..SearchConfig::default()
            },
            method,
            survey,
            survey_used: None,
        }
    }

    /// What the survey changed, once its answer came.
    pub fn survey_used(&self) -> Option<&crate::survey::SurveyUse> {
        self.survey_used.as_ref()
    }

    /// The tick of the frame a result at `tick` must be judged on: the last camera tick at or
    /// before it. Deciding on an older belief because the newest had not arrived yet would
    /// make the episode depend on the machine's timing.
    pub fn frame_for(&self, tick: u64) -> u64 {
        let period = u64::from(self.task.camera_period_ticks.max(1));
        tick - tick % period
    }

    /// The steps executed so far.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// What is known for certain now about the bolt being worked on.
    pub fn facts(&self) -> Facts {
        self.facts
    }

    /// The bolts finished so far, removed or given up, in the order they were done.
    pub fn bolts_done(&self) -> &[BoltOutcome] {
        &self.done
    }

    /// The bolts still to do, in the planned order, the one being worked on first.
    pub fn bolts_to_do(&self) -> impl Iterator<Item = u32> + '_ {
        self.todo.iter().copied()
    }

    /// Ends the work on the present bolt and goes on with the next: the new bolt's facts
    /// start from nothing (the tool is not above it) and its retries from zero. The decision
    /// when none is left.
    pub(super) fn next_bolt(
        &mut self,
        removed: bool,
        reason: Option<PrimitiveOutcome>,
    ) -> Option<Decision> {
        if let Some(bolt) = self.todo.pop_front() {
            if !removed {
                tracing::warn!(bolt, ?reason, "bolt given up");
            }
            self.done.push(BoltOutcome {
                bolt,
                removed,
                reason,
            });
        }
        self.facts = Facts::default();
        self.failures = [0; 5];
        if self.todo.is_empty() {
            let all = self.done.iter().all(|b| b.removed);
            return Some(Decision::Finish(if all {
                PlanState::Done
            } else {
                PlanState::Failed
            }));
        }
        None
    }

    /// Plans from the present facts under `belief`; the first action becomes a goal that
    /// starts on the tick after `answering` (the tick of the belief or result it answers), so
    /// the controller starts it on the same tick however fast the planner was.
    pub(super) fn plan(&mut self, belief: &PredicateBelief, answering: u64) -> Result<Decision> {
        if self.facts.disassembled
            && let Some(end) = self.next_bolt(true, None)
        {
            return Ok(end);
        }
        let problem = parse_problem(&self.domain, &problem_text(&self.facts), PROBLEM_LABEL)?;
        let (p_aim, p_clear) = match self.method {
            Method::Neurosymbolic => (
                with_misses(p_true(belief.target_aim), self.facts.missed_inserts),
                p_true(belief.target_clear),
            ),
            Method::Classic => (1.0, 1.0),
        };
        let beliefs = uncertain_facts(p_aim, p_clear);
        let planning =
            belief::plan_problem(&self.domain, &problem, &beliefs, &BeliefConfig::default())?;
        let outcome = search::solve(&planning.task, &self.search)?;
        let names = outcome.plan.names(&planning.task);
        let Some(kind) = names.first().and_then(|a| kind_of(a)) else {
            tracing::warn!("no plan from {:?}", self.facts);
            return Ok(match self.next_bolt(false, None) {
                Some(end) => end,
                None => self.plan(belief, answering)?,
            });
        };
        // A Mate right after a Mate that reported success is one perception did not
        // confirm: it counts against the retry bound like a failed one, so a controller and a
        // net that disagree cannot keep the tool mating until the episode's budget runs out.
        if kind == PrimitiveKind::Mate
            && self.steps.last().is_some_and(|s| {
                s.primitive == PrimitiveKind::Mate
                    && s.outcome == PrimitiveOutcome::Succeeded
                    && s.bolt == self.todo.front().copied()
            })
        {
            let n = &mut self.failures[PrimitiveKind::Mate.to_raw() as usize % 5];
            *n += 1;
            if *n >= MAX_FAILURES_PER_PRIMITIVE {
                return Ok(
                    match self.next_bolt(false, Some(PrimitiveOutcome::ResidualTooLarge)) {
                        Some(end) => end,
                        None => self.plan(belief, answering)?,
                    },
                );
            }
        }
        let index = self.todo.front().copied().unwrap_or(self.task.target_bolt);
        let goal = self.goals.for_bolt(&self.task, index, kind, answering + 1);
        let step = Step {
            bolt: Some(goal.bolt_index),
            primitive: kind,
            outcome: PrimitiveOutcome::Timeout,
            belief_tick: belief.header.tick,
            p_aim,
            p_clear,
            plan: names.join(" "),
            plan_probability: planning.success_probability(&outcome.plan),
            ticks: 0,
            max_spindle_torque_nm: 0.0,
        };
        self.pending = Some((goal, step));
        Ok(Decision::Dispatch(goal))
    }

    /// The first decision, from the first belief.
    pub fn start(&mut self, belief: &PredicateBelief) -> Result<Decision> {
        if self.todo.is_empty() {
            return Ok(Decision::Finish(PlanState::Failed));
        }
        if self.survey == SurveyPhase::Parking {
            let park = self.survey_goal(belief, belief.header.tick + 1, 0.0);
            return Ok(Decision::Dispatch(park));
        }
        self.plan(belief, belief.header.tick)
    }

    /// The next decision after `result`, with the newest `belief`. A result for a goal
    /// other than the pending one is ignored (`None`).
    pub fn on_result(
        &mut self,
        result: &PrimitiveResult,
        belief: &PredicateBelief,
    ) -> Result<Option<Decision>> {
        let Some((goal, mut step)) = self.pending.take_if(|(g, _)| g.goal_id == result.goal_id)
        else {
            return Ok(None);
        };
        let outcome = result.outcome().unwrap_or(PrimitiveOutcome::InvalidGoal);
        step.outcome = outcome;
        step.ticks = result.ticks_taken;
        step.max_spindle_torque_nm = result.max_spindle_torque;
        tracing::info!(
            step = self.steps.len() + 1,
            bolt = step.bolt,
            primitive = ?step.primitive,
            ?outcome,
            p_aim = step.p_aim,
            p_clear = step.p_clear,
            plan = %step.plan,
            "step"
        );
        self.steps.push(step);
        if self.survey.is_moving() {
            return self.on_survey_step(outcome, result, belief).map(Some);
        }
        let kind = goal.kind().unwrap_or(PrimitiveKind::Approach);
        let f = &mut self.facts;
        if outcome == PrimitiveOutcome::Succeeded {
            match kind {
                PrimitiveKind::Approach => f.above = true,
                PrimitiveKind::Insert => f.cramped = true,
                PrimitiveKind::Disassemble => {
                    f.cramped = false;
                    f.above = false;
                    f.disassembled = true;
                }
                // Its effect on the view is certain; on `target_clear` it is perception's
                // to confirm, in the next plan.
                PrimitiveKind::Push => f.view_blocked = false,
                // Its effect is perception's to confirm, in the next plan; the socket has
                // moved, so earlier misses say nothing about the new pose.
                PrimitiveKind::Mate => f.missed_inserts = 0,
            }
        } else {
            if outcome == PrimitiveOutcome::SafetyStop {
                self.next_bolt(false, Some(outcome));
                return Ok(Some(Decision::Finish(PlanState::Failed)));
            }
            let n = &mut self.failures[kind.to_raw() as usize % 5];
            *n += 1;
            if *n >= MAX_FAILURES_PER_PRIMITIVE || outcome == PrimitiveOutcome::Seized {
                if let Some(end) = self.next_bolt(false, Some(outcome)) {
                    return Ok(Some(end));
                }
                return self.plan(belief, result.header.tick).map(Some);
            }
            // Start over from above the bolt where the failure left the wrist camera without
            // a view to plan on: a failed Disassemble (cammed out, the socket off the head, or
            // stopped on a feed mismatch, the socket loose on it), an Insert that did not
            // engage (the socket sits low beside the head), a Mate that lost the head.
            if kind == PrimitiveKind::Disassemble
                || kind == PrimitiveKind::Insert
                || outcome == PrimitiveOutcome::TargetNotSeen
            {
                f.cramped = false;
                f.above = false;
            }
            // A Mate that lost the head is a symbolic fact the plan must respect: the domain
            // lets no Mate follow it before a Push.
            if kind == PrimitiveKind::Mate && outcome == PrimitiveOutcome::TargetNotSeen {
                f.view_blocked = true;
            }
            if kind == PrimitiveKind::Insert && outcome == PrimitiveOutcome::NoEngagement {
                f.missed_inserts += 1;
            }
        }
        self.plan(belief, result.header.tick).map(Some)
    }
}
