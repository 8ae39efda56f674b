//! Replay: a recorded robot side fed back to the real controller, perception and planner,
//! and what they send checked against what they sent when it was recorded.
//!
//! [`Playback`] is the [`Plant`] of the lock-step loop: it hands out the recorded states,
//! frames and ground truth tick by tick instead of simulating, and ignores the commands
//! (they can change nothing: the states are the recorded ones). [`ReplayCheck`] is the
//! [`BusTap`]: each message the set sends is compared, byte for byte but for the header's
//! wall-clock stamp, with the message at the same place of the same topic's recorded stream.
//! A set that reproduces its recording sends the same commands, beliefs, goals, results,
//! feedback and statuses, in the same order, on the same ticks.

use recording::{BusTap, Divergence, RecordedTopic, Recording, TopicReplay, first_difference};
use services::process::BodyError;
use shared_types::{
    CameraId, CoarseBolts, DepthFrame, GroundTruthSample, JointCommand, PlannerStatus,
    PredicateBelief, PrimitiveFeedback, PrimitiveGoal, PrimitiveResult, RobotState, SurveyRequest,
    TaskSpec,
};

use crate::server::Plant;

/// The recorded robot side, tick by tick.
pub struct Playback<'a> {
    rec: &'a Recording,
    tick: u64,
    states: usize,
    frames: [usize; 2],
    truths: usize,
}

impl<'a> Playback<'a> {
    /// Plays `rec` from its first tick.
    pub fn new(rec: &'a Recording) -> Self {
        Self {
            rec,
            tick: 0,
            states: 0,
            frames: [0; 2],
            truths: 0,
        }
    }

    /// States handed out so far: the ticks replayed.
    pub fn ticks_played(&self) -> usize {
        self.states
    }

    /// The last ground truth played: what the recorded episode had achieved by then.
    pub fn last_truth(&self) -> Option<GroundTruthSample> {
        self.rec
            .message(RecordedTopic::Truth, self.truths.checked_sub(1)?)
    }

    fn next<T: bytemuck::Pod + shared_types::Message>(
        &self,
        topic: RecordedTopic,
        i: usize,
    ) -> Result<T, BodyError> {
        let msg: T = self.rec.message(topic, i).ok_or_else(|| {
            format!(
                "{}: the recording has no {} message for tick {} (it has {}): the set ran on past the recorded episode",
                self.rec.path.display(),
                topic.name(),
                self.tick,
                self.rec.count(topic)
            )
        })?;
        if msg.header().tick != self.tick {
            return Err(format!(
                "{}: the recording's {} message {i} is of tick {}, the replay is at tick {}",
                self.rec.path.display(),
                topic.name(),
                msg.header().tick,
                self.tick
            )
            .into());
        }
        Ok(msg)
    }
}

impl Plant for Playback<'_> {
    fn task_spec(&mut self) -> Result<TaskSpec, BodyError> {
        self.rec
            .message(RecordedTopic::Task, 0)
            .ok_or_else(|| format!("{}: the recording has no task", self.rec.path.display()).into())
    }

    fn measure(&mut self, tick: u64) -> Result<RobotState, BodyError> {
        self.tick = tick;
        let state = self.next(RecordedTopic::State, self.states)?;
        self.states += 1;
        Ok(state)
    }

    fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) -> Result<(), BodyError> {
        let (topic, k) = match camera {
            CameraId::Wrist => (RecordedTopic::Wrist, 0),
            CameraId::Global => (RecordedTopic::Global, 1),
        };
        *frame = self.next(topic, self.frames[k])?;
        self.frames[k] += 1;
        Ok(())
    }

    fn truth_sample(&mut self, out: &mut GroundTruthSample) -> Result<(), BodyError> {
        *out = self.next(RecordedTopic::Truth, self.truths)?;
        self.truths += 1;
        Ok(())
    }

    fn apply(&mut self, _cmd: &JointCommand) {}

    fn step(&mut self) {}
}

/// Compares what the set sends with the recording, topic by topic.
pub struct ReplayCheck<'a> {
    rec: &'a Recording,
    seen: [usize; RecordedTopic::COUNT],
    identical: [usize; RecordedTopic::COUNT],
    divergence: [Option<Divergence>; RecordedTopic::COUNT],
}

impl<'a> ReplayCheck<'a> {
    /// A check against `rec`.
    pub fn new(rec: &'a Recording) -> Self {
        Self {
            rec,
            seen: [0; RecordedTopic::COUNT],
            identical: [0; RecordedTopic::COUNT],
            divergence: Default::default(),
        }
    }

    /// Every topic the set sends, with what the replay gave. A topic whose replay stopped
    /// short, or went on, of its recording has a divergence at the first missing or extra
    /// message.
    pub fn topics(&self) -> Vec<TopicReplay> {
        RecordedTopic::ALL
            .into_iter()
            .filter(|t| t.from_set())
            .map(|t| {
                let k = t as usize;
                let recorded = self.rec.count(t);
                let replayed = self.seen[k];
                let divergence = self.divergence[k].clone().or_else(|| {
                    (replayed < recorded).then(|| Divergence {
                        index: replayed,
                        recorded_tick: tick_of(self.rec.payload(t, replayed)),
                        replayed_tick: None,
                        field: "(the replay sent no more)".to_owned(),
                        recorded: self.rec.payload(t, replayed).map(|b| describe(t, b)),
                        replayed: None,
                    })
                });
                TopicReplay {
                    topic: t.name().to_owned(),
                    recorded,
                    replayed,
                    identical: self.identical[k],
                    divergence,
                }
            })
            .collect()
    }
}

impl BusTap for ReplayCheck<'_> {
    fn tap(&mut self, topic: RecordedTopic, payload: &[u8]) {
        if !topic.from_set() {
            return;
        }
        let k = topic as usize;
        let i = self.seen[k];
        self.seen[k] += 1;
        if self.divergence[k].is_some() {
            return;
        }
        let recorded = self.rec.payload(topic, i);
        let at = match recorded {
            Some(r) => first_difference(r, payload),
            None => Some(0),
        };
        match at {
            None => self.identical[k] += 1,
            Some(byte) => {
                let d = Divergence {
                    index: i,
                    recorded_tick: tick_of(recorded),
                    replayed_tick: tick_of(Some(payload)),
                    field: match recorded {
                        Some(_) => field_at(topic, byte),
                        None => "(the recording has no more)".to_owned(),
                    },
                    recorded: recorded.map(|b| describe(topic, b)),
                    replayed: Some(describe(topic, payload)),
                };
                tracing::warn!(
                    topic = topic.name(),
                    index = i,
                    field = %d.field,
                    "the replay left the recording"
                );
                self.divergence[k] = Some(d);
            }
        }
    }
}

/// The tick of a payload: every message starts with its `Header`.
fn tick_of(payload: Option<&[u8]>) -> Option<u64> {
    let head = payload?.get(..std::mem::size_of::<shared_types::Header>())?;
    bytemuck::try_pod_read_unaligned::<shared_types::Header>(head)
        .ok()
        .map(|h| h.tick)
}

/// A message of the set as Rust prints it.
fn describe(topic: RecordedTopic, payload: &[u8]) -> String {
    fn read<T: bytemuck::Pod + core::fmt::Debug>(payload: &[u8]) -> String {
        match bytemuck::try_pod_read_unaligned::<T>(payload) {
            Ok(m) => format!("{m:?}"),
            Err(_) => format!("({} bytes)", payload.len()),
        }
    }
    match topic {
        RecordedTopic::Command => read::<JointCommand>(payload),
        RecordedTopic::Belief => read::<PredicateBelief>(payload),
        RecordedTopic::Goal => read::<PrimitiveGoal>(payload),
        RecordedTopic::Feedback => read::<PrimitiveFeedback>(payload),
        RecordedTopic::Result => read::<PrimitiveResult>(payload),
        RecordedTopic::Status => read::<PlannerStatus>(payload),
        RecordedTopic::Survey => read::<SurveyRequest>(payload),
        RecordedTopic::Bolts => read::<CoarseBolts>(payload),
        _ => format!("({} bytes)", payload.len()),
    }
}

/// The name of the field of a message of `topic` that holds byte `byte`.
fn field_at(topic: RecordedTopic, byte: usize) -> String {
    use core::mem::offset_of;
    macro_rules! fields {
        ($ty:ty: $($f:ident),+) => {{
            let mut starts = vec![$((stringify!($f), offset_of!($ty, $f))),+];
            starts.sort_by_key(|s| s.1);
            starts
        }};
    }
    let starts = match topic {
        RecordedTopic::Command => {
            fields!(JointCommand: header, tau, spindle_setpoint, spindle_mode, reserved)
        }
        RecordedTopic::Belief => fields!(PredicateBelief: header, target_aim, target_clear,
            bolt_offset, bolt_offset_std, obstacles, num_obstacles, flags, valid_fraction,
            reserved),
        RecordedTopic::Goal => {
            fields!(PrimitiveGoal: header, goal_id, target, params, timeout_ms, kind, bolt_index)
        }
        RecordedTopic::Feedback => fields!(PrimitiveFeedback: header, goal_id, progress,
            spindle_torque, position_error, kind, phase),
        RecordedTopic::Result => fields!(PrimitiveResult: header, goal_id, ticks_taken,
            max_spindle_torque, kind, outcome),
        RecordedTopic::Status => fields!(PlannerStatus: header, steps, state),
        RecordedTopic::Survey => fields!(SurveyRequest: header, survey_id, frames, reserved),
        RecordedTopic::Bolts => fields!(CoarseBolts: header, survey_id, first_tick, frames,
            status, bolt_count, object_count, cover_normal, cover_point, bolts, objects),
        _ => vec![("header", 0)],
    };
    if byte < 24 {
        return if byte < 8 {
            "header.seq"
        } else {
            "header.tick"
        }
        .to_owned();
    }
    let (name, start) = starts
        .iter()
        .rev()
        .find(|(_, start)| *start <= byte)
        .copied()
        .unwrap_or(("header", 0));
    format!("{name} (byte {} of it)", byte - start)
}
