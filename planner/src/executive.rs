//! The executive: plan from the task and the beliefs, dispatch the plan's first primitive,
//! read its result and the fresh belief, and plan again (the paper's section 4.3).
//!
//! After every result the symbolic state is updated from what the controller reported
//! (`approach`, `insert` and `disassemble` change where the tool is and what it holds), the
//! neural predicates are taken from the newest belief, and the rest of the plan is searched
//! anew: a Mate whose effect perception does not confirm is followed by another Mate, an
//! Insert that did not engage by a Mate, because the plan follows the probabilities. Retries
//! are bounded per primitive, so the executive always ends. Every step is recorded with the
//! belief it acted on.
//!
//! A task with several bolts (a cover) is taken in the order planned in the pack domain
//! ([`crate::bolt_order`]), one bolt after the other, each with the bolt domain and its own
//! retry bounds. A bolt that cannot be taken out (seized, or a primitive failed too often)
//! is skipped with its reason and the executive goes on with the next; a safety stop ends
//! the task. It ends `Done` when every bolt is out, `Failed` otherwise.
//!
//! A task that asks for a survey (`TaskSpec::survey_frames`) starts with one: Approach to
//! the survey pose, then Approach there again holding still while perception averages the
//! global frames ([`shared_types::SurveyRequest`]); the heads it found replace the bolts'
//! coarse poses ([`crate::survey`]) and the bolt order is planned from there.

use shared_types::primitive_params::{
    ApproachParams, DisassembleParams, InsertParams, MateParams, PushParams,
};
use shared_types::{
    CoarseBolts, Header, PlanState, Pose, PredicateBelief, PrimitiveGoal, PrimitiveKind,
    PrimitiveOutcome, PrimitiveResult, SurveyRequest, TaskSpec,
};

use crate::ast::Domain;
use crate::belief::{self, Belief, BeliefConfig};
use crate::error::Result;
use crate::parse_problem;
use crate::search::{self, HeuristicKind, SearchConfig, SearchKind};

/// Failures of one primitive kind after which the executive gives up.
pub const MAX_FAILURES_PER_PRIMITIVE: u32 = 3;
/// Sim-time budget of one goal, ms.
pub const GOAL_TIMEOUT_MS: u64 = 20_000;

/// `P(NoEngagement | aimed) / P(NoEngagement | not aimed)`: how much an Insert that did not
/// engage says against `target_aim`. An aimed socket that misses (the flats never met in
/// the search turn) is rare, an unaimed one that engages never happens.
pub const INSERT_MISS_LIKELIHOOD_RATIO: f64 = 0.02;

/// How decisions are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Method {
    /// The paper's: the neural predicates' probabilities choose the primitives.
    #[default]
    Neurosymbolic,
    /// The paper's baseline: perception then control, trusting the coarse pose; the
    /// predicates are taken as true, so no Mate and no Push (same controller, same world).
    Classic,
}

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

/// Where the executive stands with the survey.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SurveyPhase {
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

/// A survey's id is its hold's goal id shifted by this, so the two never mix up in a log.
const SURVEY_ID_BASE: u64 = 1 << 32;
/// Hover of the tool above the survey pose, m.
const SURVEY_HOVER_M: f64 = 0.04;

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
    domain: Domain,
    task: TaskSpec,
    /// The bolts still to do, the one being worked on first.
    todo: std::collections::VecDeque<u32>,
    done: Vec<BoltOutcome>,
    facts: Facts,
    next_goal: u64,
    failures: [u32; 5],
    pending: Option<(PrimitiveGoal, Step)>,
    steps: Vec<Step>,
    search: SearchConfig,
    method: Method,
    survey: SurveyPhase,
    survey_used: Option<crate::survey::SurveyUse>,
}

fn p_true(softmax: [f32; 2]) -> f64 {
    let (t, f) = (f64::from(softmax[0]), f64::from(softmax[1]));
    if t + f > 0.0 && t.is_finite() && f.is_finite() {
        t / (t + f)
    } else {
        0.5
    }
}

/// `p(target_aim)` after `misses` Inserts that did not engage at this pose (Bayes' rule with
/// [`INSERT_MISS_LIKELIHOOD_RATIO`] per miss): a net that keeps saying "aimed" where the
/// socket keeps missing is outweighed after a miss or two, and the plan mates.
fn with_misses(p: f64, misses: u32) -> f64 {
    let l = INSERT_MISS_LIKELIHOOD_RATIO.powi(misses.min(16) as i32);
    let num = p * l;
    if num + (1.0 - p) > 0.0 {
        num / (num + (1.0 - p))
    } else {
        p
    }
}

fn kind_of(action: &str) -> Option<PrimitiveKind> {
    let name = action.trim_start_matches('(').split_whitespace().next()?;
    Some(match name {
        "approach" => PrimitiveKind::Approach,
        "mate" => PrimitiveKind::Mate,
        "push" => PrimitiveKind::Push,
        "insert" => PrimitiveKind::Insert,
        "disassemble" => PrimitiveKind::Disassemble,
        _ => return None,
    })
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
        let bolts = task.bolts();
        let todo = if survey == SurveyPhase::Off {
            let n = bolts.len().max(1) as f64;
            let home = bolts.iter().fold([0.0, 0.0], |a, b| {
                [a[0] + b.position[0] / n, a[1] + b.position[1] / n]
            });
            bolt_order(&task, home)
        } else {
            (0..bolts.len() as u32).collect()
        };
        Self {
            domain,
            task,
            todo,
            done: Vec::new(),
            facts: Facts::default(),
            next_goal: 1,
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
    fn next_bolt(&mut self, removed: bool, reason: Option<PrimitiveOutcome>) -> Option<Decision> {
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

    /// The problem for the present facts, in PDDL.
    fn problem_text(&self) -> String {
        let mut init = String::from("(have_coarse_pose bolt1)");
        let f = self.facts;
        if f.above {
            init.push_str(" (above_bolt bolt1) (observing wrist_cam bolt1)");
        }
        if f.view_blocked {
            init.push_str(" (view_blocked bolt1)");
        }
        if f.cramped {
            init.push_str(" (cramped bolt1)");
        }
        if f.disassembled {
            init.push_str(" (disassembled bolt1)");
        }
        format!(
            "(define (problem now) (:domain bolt-disassembly) \
             (:objects bolt1 - bolt wrist_cam - sensor) (:init {init}) \
             (:goal (disassembled bolt1)))"
        )
    }

    /// Plans from the present facts under `belief`; the first action becomes a goal that
    /// starts on the tick after `answering` (the tick of the belief or result it answers), so
    /// the controller starts it on the same tick however fast the planner was.
    fn plan(&mut self, belief: &PredicateBelief, answering: u64) -> Result<Decision> {
        if self.facts.disassembled
            && let Some(end) = self.next_bolt(true, None)
        {
            return Ok(end);
        }
        let problem = parse_problem(&self.domain, &self.problem_text(), "<executive>")?;
        let (p_aim, p_clear) = match self.method {
            Method::Neurosymbolic => (
                with_misses(p_true(belief.target_aim), self.facts.missed_inserts),
                p_true(belief.target_clear),
            ),
            Method::Classic => (1.0, 1.0),
        };
        let beliefs = [
            Belief::from_softmax("(target_aim bolt1)", [p_aim, 1.0 - p_aim]),
            Belief::from_softmax("(target_clear bolt1)", [p_clear, 1.0 - p_clear]),
        ];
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
        let goal = self.goal(kind, answering + 1);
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

    fn goal(&mut self, kind: PrimitiveKind, start_tick: u64) -> PrimitiveGoal {
        let index = self.todo.front().copied().unwrap_or(self.task.target_bolt);
        let bolts = self.task.bolts();
        let bolt = bolts[index as usize % bolts.len().max(1)];
        let params = match kind {
            PrimitiveKind::Approach => ApproachParams::default().encode(),
            PrimitiveKind::Mate => MateParams::default().encode(),
            PrimitiveKind::Push => PushParams::default().encode(),
            PrimitiveKind::Insert => InsertParams::default().encode(),
            PrimitiveKind::Disassemble => DisassembleParams {
                pitch_m: self.task.pitch_m,
                thread_length_m: self.task.thread_length_m,
                ..DisassembleParams::default()
            }
            .encode(),
        };
        self.new_goal(start_tick, kind, bolt, params, GOAL_TIMEOUT_MS, index)
    }

    /// The next goal, with the next id: `kind` toward `target`, starting at `start_tick`.
    fn new_goal(
        &mut self,
        start_tick: u64,
        kind: PrimitiveKind,
        target: Pose,
        params: [f64; 8],
        timeout_ms: u64,
        bolt_index: u32,
    ) -> PrimitiveGoal {
        let id = self.next_goal;
        self.next_goal += 1;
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

    /// A goal of the survey, pending from now: Approach to the survey pose, holding it
    /// `dwell_s`.
    fn survey_goal(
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
        let goal = self.new_goal(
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

    /// The survey's result: park reached (ask for the frames), frames taken (await the
    /// answer), or a failure (go on without the survey).
    fn on_survey_step(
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
            self.todo = self.tour_from_survey_pose();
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

    /// The bolts in the order of the shortest tour from the survey pose.
    fn tour_from_survey_pose(&self) -> std::collections::VecDeque<u32> {
        let p = self.task.survey_pose.position;
        bolt_order(&self.task, [p[0], p[1]])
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
        self.todo = self.tour_from_survey_pose();
        self.survey_used = Some(used);
        self.plan(belief, answering).map(Some)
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
        if matches!(
            self.survey,
            SurveyPhase::Parking | SurveyPhase::Surveying(_)
        ) {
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
            // a view to plan on: cammed out (the socket is off the head), an Insert that did
            // not engage (the socket sits low beside the head), a Mate that lost the head.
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

/// The order in which to take the bolts of `task`, a tour from `home` (x-y, m).
fn bolt_order(task: &TaskSpec, home: [f64; 2]) -> std::collections::VecDeque<u32> {
    let positions: Vec<[f64; 2]> = task
        .bolts()
        .iter()
        .map(|b| [b.position[0], b.position[1]])
        .collect();
    match crate::bolt_order::cover_bolt_order(&positions, home) {
        Ok(order) => order.into_iter().map(|i| i as u32).collect(),
        Err(e) => {
            tracing::warn!("no bolt order planned ({e}); taking the bolts as listed");
            (0..positions.len() as u32).collect()
        }
    }
}

/// How long the executive waits for a result between checks for beliefs and the episode's
/// end: short, because in lock-step the simulator holds time until the answer.
const POLL: std::time::Duration = std::time::Duration::from_millis(1);

/// The planner process: follows the beliefs, waits for the task, and runs the executive until
/// it finishes, then follows the episode to its end.
pub fn run(
    ctx: &mut services::process::ProcessContext,
    domain: Domain,
    method: Method,
    peer_timeout: std::time::Duration,
    startup: std::time::Duration,
) -> std::result::Result<(), services::process::BodyError> {
    use services::clock::since_ns;
    use services::{EpisodeFollower, LatencyHistogram, topics};

    let p = &ctx.participant;
    let belief_rx = p.receiver(&topics::BELIEF)?;
    let task_rx = p.receiver(&topics::TASK)?;
    let result_rx = p.receiver(&topics::PRIMITIVE_RESULT)?;
    let bolts_rx = p.receiver(&topics::COARSE_BOLTS)?;
    let mut survey_tx = p.sender(&topics::SURVEY_REQUEST)?;
    // Inputs connected before outputs exist: the robot side starts when it sees our outputs.
    belief_rx.connect(startup, &ctx.stop)?;
    let mut status_tx = p.sender(&topics::PLANNER_STATUS)?;
    // Its existence tells the simulator we are up.
    let mut goal_tx = p.sender(&topics::PRIMITIVE_GOAL)?;
    let mut follower = EpisodeFollower::new(p, &ctx.stop, peer_timeout, startup)?;
    let mut hop = LatencyHistogram::new("belief->planner");
    let mut think = LatencyHistogram::new("planner decision");
    let mut log = crate::belief_log::BeliefLog::default();
    let mut exec: Option<Executive> = None;
    let mut finished: Option<PlanState> = None;
    let mut started = false;
    let mut waiting: Option<PrimitiveResult> = None;
    let mut survey_answer: Option<shared_types::CoarseBolts> = None;

    let result: std::result::Result<(), services::process::BodyError> = loop {
        let mut heard = false;
        while let Some(b) = belief_rx.try_recv()? {
            hop.record_ns(since_ns(b.header.stamp_ns));
            log.push(b);
            heard = true;
        }
        if exec.is_none()
            && let Some(task) = task_rx.try_recv()?
        {
            exec = Some(Executive::with_method(domain.clone(), task, method));
        }
        // Kept until the executive asks: the answer can come before the hold's result.
        while let Some(a) = bolts_rx.try_recv()? {
            heard = true;
            survey_answer = Some(a);
        }
        let mut decision = None;
        if let (Some(e), Some(belief)) = (exec.as_mut(), log.latest) {
            let t0 = services::clock::monotonic_ns();
            if !started {
                started = true;
                decision = Some(e.start(&belief)?);
            } else if e.awaiting_survey().is_some() {
                // The sim holds time until we answer: the belief is that of the hold's end.
                if let Some(a) = survey_answer.take() {
                    decision = e.on_survey(&a, &belief)?;
                } else {
                    std::thread::sleep(POLL);
                }
            } else if waiting.is_none()
                && let Some(r) = result_rx.recv_timeout(POLL)?
            {
                heard = true;
                waiting = Some(r);
            }
            // A result is answered once the belief about its frame is in.
            if let Some(r) = waiting
                && belief.header.tick >= e.frame_for(r.header.tick)
            {
                waiting = None;
                decision = e.on_result(&r, &belief)?;
            } else if waiting.is_some() {
                std::thread::sleep(POLL);
            }
            if decision.is_some() {
                think.record_ns(since_ns(t0));
            }
        } else {
            std::thread::sleep(POLL);
        }
        match decision {
            Some(Decision::Dispatch(goal)) => goal_tx.send(&goal)?,
            // The request goes first: perception reads it before any frame of the hold.
            Some(Decision::Survey(request, goal)) => {
                survey_tx.send(&request)?;
                goal_tx.send(&goal)?;
            }
            Some(Decision::AwaitSurvey(id)) => tracing::debug!(survey = id, "awaiting the survey"),
            Some(Decision::Finish(state)) => {
                let steps = exec.as_ref().map_or(0, |e| e.steps().len() as u32);
                status_tx.send(&shared_types::PlannerStatus {
                    header: Header::default(),
                    steps,
                    state: state.to_raw(),
                })?;
                tracing::info!(?state, steps, "plan finished");
                finished = Some(state);
            }
            None => {}
        }
        if heard {
            follower.heard();
        } else {
            match follower.keep_waiting() {
                Ok(true) => {}
                Ok(false) => {
                    // The episode is over: what perception sent before its end still counts.
                    while let Some(b) = belief_rx.try_recv()? {
                        log.push(b);
                    }
                    break Ok(());
                }
                Err(e) => break Err(e.into()),
            }
        }
    };
    let r = &mut ctx.report;
    r.count("beliefs", log.seq.received);
    r.count("beliefs_out_of_order", log.out_of_order);
    r.count("beliefs_missed", log.seq.missed);
    if let Some(e) = &exec {
        r.count("steps", e.steps().len() as u64);
        let removed = e.bolts_done().iter().filter(|b| b.removed).count() as u64;
        r.count("bolts_removed", removed);
        r.count("bolts_given_up", e.bolts_done().len() as u64 - removed);
        if let Some(u) = e.survey_used() {
            r.count("survey_bolts_refined", u.refined.len() as u64);
            r.count("survey_bolts_obstructed", u.obstructed.len() as u64);
            r.count("survey_bolts_unseen", u.unseen.len() as u64);
            r.count("survey_heads_unmatched", u.unmatched_heads as u64);
        }
        r.records = e
            .steps()
            .iter()
            .filter_map(|s| serde_json::to_value(s).ok())
            .collect();
    }
    r.count("done", u64::from(finished == Some(PlanState::Done)));
    r.count("failed", u64::from(finished == Some(PlanState::Failed)));
    r.latency = vec![hop.summary(), think.summary()];
    result
}
