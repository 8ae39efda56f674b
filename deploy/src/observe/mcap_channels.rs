//! The episode's channels for Foxglove, and what each bus message becomes on them.
//!
//! One [`EpisodeChannels`] lives on a `foxglove::Context`: the same code feeds an MCAP file
//! (`disasm export`, `disasm run --mcap`) and the live WebSocket view (`disasm run
//! --foxglove`). Every message is stamped in robot time (tick k at k ms), its log time and
//! the time stamp inside it alike. The channels (docs/observing.md has the table):
//!
//! | topic | schema | when |
//! | --- | --- | --- |
//! | `/robot_description` | `std_msgs/String` (JSON) | once, the URDF with the tool |
//! | `/tf` | `foxglove.FrameTransforms` | every state: every link from its URDF parent |
//! | `/camera/tf` | `foxglove.FrameTransforms` | every frame: the camera's optical frame |
//! | `/joint_states` | `foxglove.JointStates` | every state: position, velocity, measured torque |
//! | `/joint_commands` | `foxglove.JointStates` | every command: commanded torque as effort |
//! | `/camera/wrist/image`, `/camera/global/image` | `foxglove.RawImage` (`32FC1`, m) | every frame |
//! | `/camera/wrist/calibration`, `/camera/global/calibration` | `foxglove.CameraCalibration` | every frame |
//! | `/scene` | `foxglove.SceneUpdate` | the pack, bolts (coarse, survey, truth), obstacles |
//! | `/perception/obstacles` | `foxglove.SceneUpdate` | every belief: perception's obstacle boxes |
//! | `/belief`, `/robot/spindle`, `/robot/wrench`, `/robot/safety`, `/truth` | JSON | series to plot |
//! | `/log` | `foxglove.Log` | the task, every goal, result, plan, survey and status |

use std::sync::Arc;

use anyhow::{Context as _, Result};
use foxglove::messages::{
    CameraCalibration, FrameTransform, FrameTransforms, JointState, JointStates, Log, RawImage,
    SceneUpdate, log::Level,
};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};
use shared_types::{
    CameraId, CoarseBolts, DepthFrame, GroundTruthSample, JointCommand, PlanState, PlannerStatus,
    PredicateBelief, PrimitiveGoal, PrimitiveKind, PrimitiveOutcome, PrimitiveResult, RobotState,
    SimControl, SimControlKind, SurveyRequest, TaskSpec, robot_status,
};

use crate::observe::arm_frames::ArmFrames;
use crate::observe::foxglove_convert::{isometry, quaternion_wxyz, stamp, tick_ns, vector};
use crate::observe::scene_entities::Scene;

/// The optical frame of a camera, as its images name it.
pub fn camera_frame(camera: CameraId) -> &'static str {
    match camera {
        CameraId::Wrist => "wrist_camera_optical",
        CameraId::Global => "global_camera_optical",
    }
}

/// Nanoseconds since the epoch of a Foxglove time stamp.
fn ns_of(s: &foxglove::messages::Timestamp) -> u64 {
    u64::from(s.sec()) * 1_000_000_000 + u64::from(s.nsec())
}

/// A JSON channel with a JSON schema, for the series Foxglove plots.
struct JsonChannel(Arc<RawChannel>);

impl JsonChannel {
    fn new(
        ctx: &Arc<Context>,
        topic: &str,
        schema_name: &str,
        schema: serde_json::Value,
    ) -> Result<Self> {
        let schema = Schema::new(schema_name, "jsonschema", serde_json::to_vec(&schema)?);
        let channel = ctx
            .channel_builder(topic)
            .message_encoding("json")
            .schema(schema)
            .build_raw()
            .with_context(|| format!("opening channel {topic}"))?;
        Ok(Self(channel))
    }

    fn log(&self, tick: u64, value: &serde_json::Value) {
        // Serialising a Value built here cannot fail.
        if let Ok(bytes) = serde_json::to_vec(value) {
            self.0
                .log_with_meta(&bytes, PartialMetadata::with_log_time(tick_ns(tick)));
        }
    }
}

/// A JSON schema of an object whose named properties are all numbers.
fn numbers(names: &[&str]) -> serde_json::Value {
    let props: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .map(|n| ((*n).to_owned(), serde_json::json!({"type": "number"})))
        .collect();
    serde_json::json!({"type": "object", "properties": props})
}

/// Running counts of the robot side's safety bits over the episode.
#[derive(Debug, Default, Clone, Copy)]
struct SafetyCounts {
    held: u64,
    saturated: u64,
    refused: u64,
}

/// Every channel of an episode, and what the messages seen so far imply (the scene, the
/// safety counts, the log lines held for a file).
pub struct EpisodeChannels {
    frames: ArmFrames,
    scene: Scene,
    description: JsonChannel,
    tf: Channel<FrameTransforms>,
    camera_tf: Channel<FrameTransforms>,
    joint_states: Channel<JointStates>,
    joint_commands: Channel<JointStates>,
    wrist_image: Channel<RawImage>,
    wrist_calibration: Channel<CameraCalibration>,
    global_image: Channel<RawImage>,
    global_calibration: Channel<CameraCalibration>,
    scene_channel: Channel<SceneUpdate>,
    perceived: Channel<SceneUpdate>,
    belief: JsonChannel,
    spindle: JsonChannel,
    wrench: JsonChannel,
    safety: JsonChannel,
    truth: JsonChannel,
    log: Channel<Log>,
    counts: SafetyCounts,
    /// For a file: the log lines, held until the end, when the planner's plans are known
    /// (each goal's line marked); `None` live, where lines go out at once.
    held: Option<Vec<(Log, bool)>>,
    goals: u64,
    /// The newest tick seen: log lines never go back before it.
    now: u64,
}

impl EpisodeChannels {
    /// Opens every channel on `ctx` for the arm of `frames` in the world of `scene`. For a
    /// file (`hold_log`) the log lines are held until [`EpisodeChannels::finish_log`] puts
    /// the plans beside their goals; live, they go out as they come.
    pub fn open(
        ctx: &Arc<Context>,
        frames: ArmFrames,
        scene: Scene,
        hold_log: bool,
    ) -> Result<Self> {
        let string_schema = serde_json::json!({
            "type": "object",
            "properties": {"data": {"type": "string"}}
        });
        Ok(Self {
            description: JsonChannel::new(
                ctx,
                "/robot_description",
                "std_msgs/String",
                string_schema,
            )?,
            tf: ctx.channel_builder("/tf").build(),
            camera_tf: ctx.channel_builder("/camera/tf").build(),
            joint_states: ctx.channel_builder("/joint_states").build(),
            joint_commands: ctx.channel_builder("/joint_commands").build(),
            wrist_image: ctx.channel_builder("/camera/wrist/image").build(),
            wrist_calibration: ctx.channel_builder("/camera/wrist/calibration").build(),
            global_image: ctx.channel_builder("/camera/global/image").build(),
            global_calibration: ctx.channel_builder("/camera/global/calibration").build(),
            scene_channel: ctx.channel_builder("/scene").build(),
            perceived: ctx.channel_builder("/perception/obstacles").build(),
            belief: JsonChannel::new(
                ctx,
                "/belief",
                "disasm.Belief",
                numbers(&[
                    "target_aim",
                    "target_clear",
                    "valid_fraction",
                    "obstacles",
                    "bolt_offset_x",
                    "bolt_offset_y",
                    "bolt_offset_z",
                ]),
            )?,
            spindle: JsonChannel::new(
                ctx,
                "/robot/spindle",
                "disasm.Spindle",
                numbers(&["torque_nm", "angle_rad", "velocity_rad_s"]),
            )?,
            wrench: JsonChannel::new(
                ctx,
                "/robot/wrench",
                "disasm.FlangeWrench",
                numbers(&["fx", "fy", "fz", "tx", "ty", "tz"]),
            )?,
            safety: JsonChannel::new(
                ctx,
                "/robot/safety",
                "disasm.Safety",
                numbers(&[
                    "braked",
                    "missed_commands",
                    "held_ticks",
                    "saturated_ticks",
                    "refused_commands",
                ]),
            )?,
            truth: JsonChannel::new(
                ctx,
                "/truth",
                "disasm.GroundTruth",
                numbers(&[
                    "tip_x",
                    "tip_y",
                    "tip_z",
                    "target_rise_m",
                    "target_turns",
                    "bolts_out",
                    "arm_pack_contact",
                ]),
            )?,
            log: ctx.channel_builder("/log").build(),
            frames,
            scene,
            counts: SafetyCounts::default(),
            held: hold_log.then(Vec::new),
            goals: 0,
            now: 0,
        })
    }

    /// The URDF on `/robot_description` and the scene as it starts, at `tick`.
    pub fn start(&mut self, tick: u64) {
        self.description
            .log(tick, &serde_json::json!({"data": self.frames.urdf}));
        self.scene_channel
            .log_with_time(&self.scene.full(tick), tick_ns(tick));
    }

    /// A log line at `tick`, or at the newest tick seen when that is later (the planner's
    /// status names no tick of its own), so the log runs forward in robot time.
    fn line(&mut self, tick: u64, level: Level, name: &str, message: String) {
        let log = self.log_line(tick, level, name, message);
        self.emit(log, false);
    }

    /// A log line at `tick` or the newest tick seen, whichever is later.
    fn log_line(&mut self, tick: u64, level: Level, name: &str, message: String) -> Log {
        let tick = tick.max(self.now);
        self.now = tick;
        Log {
            timestamp: Some(stamp(tick)),
            level: level as i32,
            message,
            name: name.to_owned(),
            file: String::new(),
            line: 0,
        }
    }

    /// Sends a log line, or holds it for [`EpisodeChannels::finish_log`] (`goal`: it is a
    /// goal's, which its plan goes before).
    fn emit(&mut self, log: Log, goal: bool) {
        match &mut self.held {
            Some(lines) => lines.push((log, goal)),
            None => {
                let t = log.timestamp.map_or(0, |s| ns_of(&s));
                self.log.log_with_time(&log, t);
            }
        }
    }

    /// Writes the held log lines, each goal's after the plan it was chosen from: `plans`
    /// are the planner's, one per executed step in order (from its report; empty when not
    /// known).
    pub fn finish_log(&mut self, plans: Vec<String>) {
        let mut plans = plans.into_iter();
        for (log, goal) in self.held.take().unwrap_or_default() {
            let t = log.timestamp.map_or(0, |s| ns_of(&s));
            if goal && let Some(plan) = plans.next() {
                let line = Log {
                    message: format!("plan: {plan}"),
                    ..log.clone()
                };
                self.log.log_with_time(&line, t);
            }
            self.log.log_with_time(&log, t);
        }
    }

    /// A robot state: the arm's transforms, its joint states and the plotted signals.
    pub fn state(&mut self, s: &RobotState) {
        let tick = s.header.tick;
        self.now = self.now.max(tick);
        let t = tick_ns(tick);
        let transforms = self
            .frames
            .transforms(&s.q)
            .into_iter()
            .map(|l| {
                let (translation, rotation) = isometry(&l.pose);
                FrameTransform {
                    timestamp: Some(stamp(tick)),
                    parent_frame_id: l.parent.to_owned(),
                    child_frame_id: l.child.to_owned(),
                    translation: Some(translation),
                    rotation: Some(rotation),
                }
            })
            .collect();
        self.tf.log_with_time(&FrameTransforms { transforms }, t);
        let joints = self.joints(tick, |i| {
            (Some(s.q[i]), Some(s.qd[i]), Some(s.tau_measured[i]))
        });
        self.joint_states.log_with_time(&joints, t);
        self.spindle.log(
            tick,
            &serde_json::json!({
                "torque_nm": s.spindle_torque,
                "angle_rad": s.spindle_angle,
                "velocity_rad_s": s.spindle_velocity,
            }),
        );
        let w = s.flange_wrench;
        self.wrench.log(
            tick,
            &serde_json::json!({"fx": w[0], "fy": w[1], "fz": w[2], "tx": w[3], "ty": w[4], "tz": w[5]}),
        );
        let bit = |b: u32| u64::from(s.status & b != 0);
        self.counts.held += bit(robot_status::HOLDING_LAST_COMMAND);
        self.counts.saturated += bit(robot_status::TORQUE_SATURATED);
        self.counts.refused += bit(robot_status::COMMAND_REFUSED);
        self.safety.log(
            tick,
            &serde_json::json!({
                "braked": bit(robot_status::BRAKED),
                "missed_commands": s.missed_commands,
                "held_ticks": self.counts.held,
                "saturated_ticks": self.counts.saturated,
                "refused_commands": self.counts.refused,
            }),
        );
    }

    /// A joint command: the commanded torques as the joints' effort.
    pub fn command(&mut self, c: &JointCommand) {
        let tick = c.header.tick;
        let joints = self.joints(tick, |i| (None, None, Some(c.tau[i])));
        self.joint_commands.log_with_time(&joints, tick_ns(tick));
    }

    /// The arm's joints at `tick`, each named, with what `value` gives for joint `i`:
    /// (position, velocity, effort).
    fn joints(
        &self,
        tick: u64,
        value: impl Fn(usize) -> (Option<f64>, Option<f64>, Option<f64>),
    ) -> JointStates {
        let joints = self
            .frames
            .joint_names()
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let (position, velocity, effort) = value(i);
                JointState {
                    name: name.clone(),
                    position,
                    velocity,
                    acceleration: None,
                    effort,
                }
            })
            .collect();
        JointStates {
            timestamp: Some(stamp(tick)),
            joints,
        }
    }

    /// A depth frame: the image (depth in m, 0 without a return), its calibration and the
    /// camera's pose. A frame naming an unknown camera is logged and skipped.
    pub fn frame(&mut self, f: &DepthFrame) {
        let tick = f.header.tick;
        let t = tick_ns(tick);
        let Ok(camera) = f.camera() else {
            self.line(
                tick,
                Level::Warning,
                "sim",
                format!("a frame of unknown camera {}", f.camera_id),
            );
            return;
        };
        let id = camera_frame(camera);
        self.camera_tf.log_with_time(
            &FrameTransforms {
                transforms: vec![FrameTransform {
                    timestamp: Some(stamp(tick)),
                    parent_frame_id: self.frames.root().to_owned(),
                    child_frame_id: id.to_owned(),
                    translation: Some(vector(f.camera_pose.position)),
                    rotation: Some(quaternion_wxyz(f.camera_pose.rotation)),
                }],
            },
            t,
        );
        let (w, h) = (f.width, f.height);
        let n = (w as usize * h as usize).min(f.depth.len());
        // `32FC1` is little-endian f32, the bus's own layout on every target we build for.
        let data: Vec<u8> = if cfg!(target_endian = "little") {
            bytemuck::cast_slice(&f.depth[..n]).to_vec()
        } else {
            f.depth[..n].iter().flat_map(|d| d.to_le_bytes()).collect()
        };
        let image = RawImage {
            timestamp: Some(stamp(tick)),
            frame_id: id.to_owned(),
            width: w,
            height: h,
            encoding: "32FC1".to_owned(),
            step: w * 4,
            data: data.into(),
        };
        let k = &f.intrinsics;
        let calibration = CameraCalibration {
            timestamp: Some(stamp(tick)),
            frame_id: id.to_owned(),
            width: w,
            height: h,
            distortion_model: "plumb_bob".to_owned(),
            d: vec![0.0; 5],
            k: vec![k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
            r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: vec![
                k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
        };
        let (image_channel, calibration_channel) = match camera {
            CameraId::Wrist => (&self.wrist_image, &self.wrist_calibration),
            CameraId::Global => (&self.global_image, &self.global_calibration),
        };
        image_channel.log_with_time(&image, t);
        calibration_channel.log_with_time(&calibration, t);
    }

    /// A belief: the predicates as series, the obstacle boxes in the scene.
    pub fn belief(&mut self, b: &PredicateBelief) {
        let tick = b.header.tick;
        let o = b.bolt_offset;
        self.belief.log(
            tick,
            &serde_json::json!({
                "target_aim": b.target_aim[0],
                "target_clear": b.target_clear[0],
                "valid_fraction": b.valid_fraction,
                "obstacles": b.num_obstacles,
                "bolt_offset_x": o[0],
                "bolt_offset_y": o[1],
                "bolt_offset_z": o[2],
                "flags": b.flags,
            }),
        );
        self.perceived
            .log_with_time(&self.scene.perceived(tick, b), tick_ns(tick));
    }

    /// The task: its bolts' coarse poses join the scene.
    pub fn task(&mut self, t: &TaskSpec) {
        let tick = t.header.tick;
        self.scene.set_task(t);
        self.line(
            tick,
            Level::Info,
            "sim",
            format!(
                "task: {} bolt(s), target bolt {}, survey of {} frame(s)",
                t.bolt_count, t.target_bolt, t.survey_frames
            ),
        );
        self.scene_channel
            .log_with_time(&self.scene.full(tick), tick_ns(tick));
    }

    /// A goal, with the plan it was chosen from when known.
    pub fn goal(&mut self, g: &PrimitiveGoal) {
        let tick = g.header.tick;
        self.goals += 1;
        let kind = PrimitiveKind::from_raw(g.kind)
            .map_or_else(|_| format!("kind {}", g.kind), |k| format!("{k:?}"));
        let p = g.target.position;
        let line = self.log_line(
            tick,
            Level::Info,
            "planner",
            format!(
                "goal {}: {kind} bolt {} at ({:.4}, {:.4}, {:.4}) m, timeout {} ms",
                g.goal_id, g.bolt_index, p[0], p[1], p[2], g.timeout_ms
            ),
        );
        self.emit(line, true);
    }

    /// A primitive's result.
    pub fn result(&mut self, r: &PrimitiveResult) {
        let tick = r.header.tick;
        let kind = PrimitiveKind::from_raw(r.kind)
            .map_or_else(|_| format!("kind {}", r.kind), |k| format!("{k:?}"));
        let (level, outcome) = match PrimitiveOutcome::from_raw(r.outcome) {
            Ok(PrimitiveOutcome::Succeeded) => (Level::Info, "Succeeded".to_owned()),
            Ok(o) => (Level::Warning, format!("{o:?}")),
            Err(_) => (Level::Error, format!("outcome {}", r.outcome)),
        };
        self.line(
            tick,
            level,
            "rt_controller",
            format!(
                "result {}: {kind} {outcome} after {} ticks, max spindle torque {:.2} Nm",
                r.goal_id, r.ticks_taken, r.max_spindle_torque
            ),
        );
    }

    /// The planner's status.
    pub fn status(&mut self, s: &PlannerStatus) {
        let (level, state) = match PlanState::from_raw(s.state) {
            Ok(PlanState::Failed) => (Level::Error, "failed".to_owned()),
            Ok(st) => (Level::Info, format!("{st:?}").to_lowercase()),
            Err(_) => (Level::Error, format!("state {}", s.state)),
        };
        self.line(
            s.header.tick,
            level,
            "planner",
            format!("planner {state} after {} step(s)", s.steps),
        );
    }

    /// A survey request.
    pub fn survey_request(&mut self, s: &SurveyRequest) {
        self.line(
            s.header.tick,
            Level::Info,
            "planner",
            format!(
                "survey {}: average {} global frame(s)",
                s.survey_id, s.frames
            ),
        );
    }

    /// A survey's answer: its bolt heads join the scene.
    pub fn survey(&mut self, c: &CoarseBolts) {
        let tick = c.header.tick;
        self.scene.set_survey(c);
        self.line(
            tick,
            Level::Info,
            "perception",
            format!(
                "survey {}: {} head(s), {} other object(s) from {} frame(s)",
                c.survey_id, c.bolt_count, c.object_count, c.frames
            ),
        );
        self.scene_channel
            .log_with_time(&self.scene.full(tick), tick_ns(tick));
    }

    /// Ground truth: the tip and the target bolt as series, the true obstacles and bolts in
    /// the scene.
    pub fn truth(&mut self, g: &GroundTruthSample) {
        let tick = g.header.tick;
        let p = g.tool_tip.position;
        let r = g.tool_tip.rotation;
        self.truth.log(
            tick,
            &serde_json::json!({
                "tip_x": p[0], "tip_y": p[1], "tip_z": p[2],
                "tip_qw": r[0], "tip_qx": r[1], "tip_qy": r[2], "tip_qz": r[3],
                "target_rise_m": g.target_rise,
                "target_turns": g.target_turns,
                "target_state": g.target_state,
                "bolts_out": g.bolts_out,
                "arm_pack_contact": g.arm_pack_contact,
            }),
        );
        if self.scene.set_truth(g) {
            self.scene_channel
                .log_with_time(&self.scene.truth_update(tick), tick_ns(tick));
        }
    }

    /// The robot side's announcement (the episode's end).
    pub fn control(&mut self, c: &SimControl) {
        let what = match SimControlKind::from_raw(c.kind) {
            Ok(SimControlKind::EpisodeEnd) => "episode end".to_owned(),
            Ok(SimControlKind::Shutdown) => "shutdown".to_owned(),
            Err(_) => format!("announcement {}", c.kind),
        };
        self.line(
            c.header.tick,
            Level::Info,
            "sim",
            format!("{what} after {} tick(s), seed {}", c.ticks, c.seed),
        );
    }

    /// Goals seen so far.
    pub fn goals(&self) -> u64 {
        self.goals
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::episode_setup::EpisodeSetup;

    /// Every topic `value` names (a path's topic is what comes before its first `.`).
    fn topics_in(value: &serde_json::Value, out: &mut Vec<String>) {
        match value {
            serde_json::Value::String(s) if s.starts_with('/') => {
                out.push(s.split('.').next().unwrap_or(s).to_owned());
            }
            serde_json::Value::Array(a) => a.iter().for_each(|v| topics_in(v, out)),
            serde_json::Value::Object(o) => {
                for (k, v) in o {
                    if k.starts_with('/') {
                        out.push(k.clone());
                    }
                    topics_in(v, out);
                }
            }
            _ => {}
        }
    }

    #[test]
    fn the_shipped_layout_names_only_channels_an_episode_has() {
        let layout: serde_json::Value =
            serde_json::from_str(include_str!("../../foxglove/episode-layout.json")).unwrap();
        let mut named = Vec::new();
        topics_in(&layout["configById"], &mut named);
        // The 3D panel's publish settings name topics a viewer would send on, not ours.
        named.retain(|t| {
            !["/move_base_simple/goal", "/clicked_point", "/initialpose"].contains(&t.as_str())
        });
        assert!(named.len() > 10, "{named:?}");
        let setup = EpisodeSetup::of(crate::observe::episode_setup::tests::scene()).unwrap();
        let frames = ArmFrames::new(&setup.arm).unwrap();
        let scene = Scene::new(&setup, frames.root());
        let ctx = Context::new();
        let _channels = EpisodeChannels::open(&ctx, frames, scene, true).unwrap();
        for topic in &named {
            assert!(
                ctx.get_channel_by_topic(topic).is_some(),
                "the layout names {topic}, no channel has it"
            );
        }
        for panel in [
            "3D!arm",
            "Image!wrist",
            "Image!global",
            "Plot!torque",
            "Plot!wrench",
            "Plot!beliefs",
            "RosOut!log",
        ] {
            assert!(
                layout["configById"].get(panel).is_some(),
                "no panel {panel}"
            );
        }
    }
}
