//! Runs primitive goals in the 1 kHz loop: starts them, steps the active one, enforces its
//! timeout, reports feedback and the result, and holds the pose between goals.
//!
//! One preallocated instance of each primitive lives here, so starting a goal allocates
//! nothing. A new goal preempts the running one (which ends `Preempted`); a goal with an
//! unknown kind or a bad parameter ends `InvalidGoal` at once and the running one goes on.
//! After a success the last action's target and gains are held (so a seated socket stays
//! pressed on its bolt); after a failure the tool is held where it is.

use shared_types::primitive_params::{
    ApproachParams, DisassembleParams, InsertParams, MateParams, ParamError, PushParams,
};
use shared_types::{
    Header, JointCommand, PrimitiveFeedback, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome,
    PrimitiveResult, SpindleMode,
};

use super::approach::Approach;
use super::disassemble::Disassemble;
use super::insert::Insert;
use super::mate::Mate;
use super::push::Push;
use super::{Action, Progress, Tick, isometry};
use crate::impedance::{CartesianImpedance, ImpedanceGains, TaskTarget};
use crate::safety::Thread;
use robot_model::{JointVector, LinkPoses, RobotModel};

/// Ticks between feedback messages of the running goal.
pub const FEEDBACK_EVERY: u64 = 10;

/// The goal being run.
#[derive(Debug, Clone, Copy)]
struct Active {
    goal_id: u64,
    kind: PrimitiveKind,
    /// The thread of a Disassemble goal, from its parameters.
    thread: Option<Thread>,
    started: u64,
    deadline: u64,
    max_spindle_torque: f64,
}

/// The goal whose primitive made a tick's request, as the runner (not the primitive) knows
/// it: what the safety duty is derived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stepped {
    /// Its kind.
    pub kind: PrimitiveKind,
    /// Its id.
    pub goal_id: u64,
    /// The tick it started on (with the id, what tells one goal from the next).
    pub started: u64,
    /// Its thread, if it is a Disassemble goal.
    pub thread: Option<Thread>,
}

/// What the runner produced this tick.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Output {
    /// The command to pass through the safety layer.
    pub request: JointCommand,
    /// The goal whose primitive made the request (it may have ended on this tick); `None`
    /// between goals, when the runner holds the pose.
    pub goal: Option<Stepped>,
    /// Goals that ended this tick (a preempted or refused one and the running one at most).
    pub results: [Option<PrimitiveResult>; 2],
    /// Progress of the running goal, every [`FEEDBACK_EVERY`] ticks.
    pub feedback: Option<PrimitiveFeedback>,
}

/// Runs primitive goals.
///
/// What the runner asks for has not been through the safety layer, so outside this crate
/// only [`crate::controller::Controller::tick`] turns it into a command:
///
/// ```compile_fail,E0624
/// use robot_model::{JointVector, LinkPoses, RobotModel};
/// use rt_controller::primitives::Tick;
/// use rt_controller::primitives::runner::PrimitiveRunner;
///
/// fn unfiltered(
///     runner: &mut PrimitiveRunner,
///     t: &Tick,
///     model: &RobotModel,
///     poses: &LinkPoses,
///     q: &JointVector,
/// ) {
///     let _ = runner.tick(t, None, model, poses, q, q);
/// }
/// ```
#[derive(Debug, Clone)]
pub struct PrimitiveRunner {
    approach: Approach,
    mate: Mate,
    push: Push,
    insert: Insert,
    disassemble: Disassemble,
    active: Option<Active>,
    law: CartesianImpedance,
    /// The action of the last tick; between goals it is repeated (the pose being held).
    last: Option<Action>,
    /// A deliberately wrong primitive: rewrites what the running one returned, so tests can
    /// show that nothing a primitive says about itself loosens a limit.
    #[cfg(test)]
    pub(crate) forge: Option<fn(PrimitiveKind, &mut Action, &mut Progress)>,
}

fn result(a: &Active, tick: u64, outcome: PrimitiveOutcome) -> PrimitiveResult {
    PrimitiveResult {
        header: Header {
            tick,
            ..Header::default()
        },
        goal_id: a.goal_id,
        ticks_taken: tick.saturating_sub(a.started),
        max_spindle_torque: a.max_spindle_torque,
        kind: a.kind.to_raw(),
        outcome: outcome.to_raw(),
    }
}

impl PrimitiveRunner {
    /// A runner holding the pose of the first state it sees, with the arm's redundancy kept
    /// near `posture`.
    pub(crate) fn new(posture: JointVector) -> Self {
        Self {
            approach: Approach::default(),
            mate: Mate::default(),
            push: Push::default(),
            insert: Insert::default(),
            disassemble: Disassemble::default(),
            active: None,
            law: CartesianImpedance::new(ImpedanceGains::default(), posture),
            last: None,
            #[cfg(test)]
            forge: None,
        }
    }

    /// Keeps the arm's redundancy near `posture` from now on.
    pub(crate) fn set_posture(&mut self, posture: JointVector) {
        self.law.posture = posture;
    }

    /// The kind and id of the running goal.
    pub fn running(&self) -> Option<(PrimitiveKind, u64)> {
        self.active.map(|a| (a.kind, a.goal_id))
    }

    /// Starts `goal`'s primitive: its kind, and its thread if it unscrews one.
    fn begin(
        &mut self,
        goal: &PrimitiveGoal,
        t: &Tick,
    ) -> Result<(PrimitiveKind, Option<Thread>), GoalError> {
        let kind = goal.kind().map_err(|_| GoalError::Kind)?;
        let bolt = isometry(&goal.target);
        // Primitives start from the pose being held, not the measured one: the held target's
        // orientation carries the steady-state error that holds the tool against gravity.
        let from = self.last.map_or(t.tool, |a| a.target.pose);
        if !(bolt.translation.vector.iter().all(|v| v.is_finite())
            && bolt.rotation.coords.iter().all(|v| v.is_finite()))
        {
            return Err(GoalError::Target);
        }
        let mut thread = None;
        match kind {
            PrimitiveKind::Approach => {
                let p = ApproachParams::decode(&goal.params)?;
                self.approach.start(t, &from, &bolt, p);
            }
            PrimitiveKind::Mate => {
                let p = MateParams::decode(&goal.params)?;
                self.mate.start(t, &from, &bolt, p);
            }
            PrimitiveKind::Push => {
                let p = PushParams::decode(&goal.params)?;
                self.push.start(t, &from, &bolt, p);
            }
            PrimitiveKind::Insert => {
                let p = InsertParams::decode(&goal.params)?;
                self.insert.start(t, &from, &bolt, p);
            }
            PrimitiveKind::Disassemble => {
                let p = DisassembleParams::decode(&goal.params)?;
                self.disassemble.start(t, &from, p);
                thread = Some(Thread {
                    pitch_m: p.pitch_m,
                    length_m: p.thread_length_m,
                });
            }
        }
        Ok((kind, thread))
    }

    /// Ends the running Disassemble goal because its feed left the thread's pitch (the
    /// caller has switched the spindle off), holding the tool where it is. The result says
    /// `FeedMismatch`, unless the primitive had already failed and was releasing the
    /// spindle's torque when it happened (a seized bolt, a cam-out it had felt): then that
    /// earlier reason. Only the label can come from the primitive: the stop does not.
    pub(crate) fn stop_feed(&mut self, t: &Tick) -> Option<PrimitiveResult> {
        let earlier = match self.active {
            Some(a) if a.kind == PrimitiveKind::Disassemble => self.disassemble.decided_failure(),
            _ => None,
        };
        self.abort(t, earlier.unwrap_or(PrimitiveOutcome::FeedMismatch))
    }

    /// Ends the running goal with `outcome` (a safety stop, a shutdown) and holds the tool
    /// where it is.
    pub(crate) fn abort(&mut self, t: &Tick, outcome: PrimitiveOutcome) -> Option<PrimitiveResult> {
        let a = self.active.take()?;
        self.last = Some(Action::hold(TaskTarget::hold(t.tool)));
        self.law.reset_integral();
        Some(result(&a, t.tick, outcome))
    }

    /// One tick: starts `goal` if one arrived, steps the running goal or holds, and returns
    /// the joint command request (not yet through the safety layer, hence not public).
    pub(crate) fn tick(
        &mut self,
        t: &Tick,
        goal: Option<&PrimitiveGoal>,
        model: &RobotModel,
        poses: &LinkPoses,
        q: &JointVector,
        qd: &JointVector,
    ) -> Output {
        let mut results = [None, None];
        if let Some(goal) = goal {
            let previous = self.active;
            match self.begin(goal, t) {
                Ok((kind, thread)) => {
                    if let Some(a) = previous {
                        results[0] = Some(result(&a, t.tick, PrimitiveOutcome::Preempted));
                    }
                    let timeout = goal.timeout_ms.max(1);
                    self.active = Some(Active {
                        goal_id: goal.goal_id,
                        kind,
                        thread,
                        started: t.tick,
                        deadline: t.tick.saturating_add(timeout),
                        max_spindle_torque: 0.0,
                    });
                }
                Err(e) => {
                    tracing::warn!("goal {} refused: {e}", goal.goal_id);
                    results[0] = Some(PrimitiveResult {
                        header: Header {
                            tick: t.tick,
                            ..Header::default()
                        },
                        goal_id: goal.goal_id,
                        ticks_taken: 0,
                        max_spindle_torque: 0.0,
                        kind: goal.kind,
                        outcome: PrimitiveOutcome::InvalidGoal.to_raw(),
                    });
                }
            }
        }
        let mut feedback = None;
        let stepped = self.active.map(|a| Stepped {
            kind: a.kind,
            goal_id: a.goal_id,
            started: a.started,
            thread: a.thread,
        });
        let action = match self.active {
            Some(mut a) => {
                let (action, progress) = match a.kind {
                    PrimitiveKind::Approach => self.approach.step(t),
                    PrimitiveKind::Mate => self.mate.step(t),
                    PrimitiveKind::Push => self.push.step(t),
                    PrimitiveKind::Insert => self.insert.step(t),
                    PrimitiveKind::Disassemble => self.disassemble.step(t),
                };
                #[cfg(test)]
                let (action, progress) = {
                    let (mut action, mut progress) = (action, progress);
                    if let Some(forge) = self.forge {
                        forge(a.kind, &mut action, &mut progress);
                    }
                    (action, progress)
                };
                a.max_spindle_torque = a.max_spindle_torque.max(t.state.spindle_torque.abs());
                let progress = if t.tick >= a.deadline {
                    tracing::debug!(
                        kind = ?a.kind,
                        error_mm = ?(action.target.pose.translation.vector - t.position()) * 1e3,
                        speed_m_s = t.speed(),
                        q = ?t.state.q,
                        "goal timed out"
                    );
                    Progress::Done(PrimitiveOutcome::Timeout)
                } else {
                    progress
                };
                match progress {
                    Progress::Done(outcome) => {
                        results[1] = Some(result(&a, t.tick, outcome));
                        self.active = None;
                        if outcome == PrimitiveOutcome::Succeeded {
                            let mut h = action;
                            h.target.velocity = nalgebra::Vector6::zeros();
                            h.spindle_mode = SpindleMode::Off;
                            h.spindle_setpoint = 0.0;
                            h
                        } else {
                            self.law.reset_integral();
                            Action::hold(TaskTarget::hold(t.tool))
                        }
                    }
                    Progress::Running { fraction, phase } => {
                        self.active = Some(a);
                        if t.tick.saturating_sub(a.started) % FEEDBACK_EVERY == 0 {
                            feedback = Some(PrimitiveFeedback {
                                header: Header {
                                    tick: t.tick,
                                    ..Header::default()
                                },
                                goal_id: a.goal_id,
                                progress: fraction,
                                spindle_torque: t.state.spindle_torque,
                                position_error: (action.target.pose.translation.vector
                                    - t.position())
                                .norm(),
                                kind: a.kind.to_raw(),
                                phase,
                            });
                        }
                        action
                    }
                }
            }
            None => self
                .last
                .unwrap_or_else(|| Action::hold(TaskTarget::hold(t.tool))),
        };
        self.law.gains = action.gains;
        let tau = self.law.torques(model, poses, q, qd, &action.target, t.dt);
        let mut request = JointCommand::zero(t.tick);
        request.tau = tau.into();
        request.spindle_mode = action.spindle_mode.to_raw();
        request.spindle_setpoint = action.spindle_setpoint;
        self.last = Some(action);
        Output {
            request,
            goal: stepped,
            results,
            feedback,
        }
    }

    /// The action of the last tick.
    pub fn last_action(&self) -> Option<&Action> {
        self.last.as_ref()
    }
}

/// Why a goal was refused.
#[derive(Debug, thiserror::Error)]
enum GoalError {
    #[error("unknown primitive kind")]
    Kind,
    #[error("target pose is not finite")]
    Target,
    #[error(transparent)]
    Param(#[from] ParamError),
}
