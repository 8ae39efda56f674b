//! Scenario files: a TOML file plus a seed gives the whole episode.
//!
//! The file fixes everything that is a choice (arm, tool, pack, bolt layout, obstacles,
//! cameras, noise); the seed draws everything that is chance (true bolt poses, break-loose
//! torques, hex orientations, the coarse pose handed to the planner, obstacle placement,
//! sensor noise), each from its own [`crate::rng::Stream`]. Unknown keys are errors, so a typo
//! is never silently a default. Errors name the file (or the shipped scenario), the line
//! and the field.
//!
//! The shipped scenarios are compiled in (see `shipped.rs`): [`Scenario::load`] takes a
//! shipped name or a file's path, so a copied or installed binary needs no source tree for
//! them.

mod draw;
mod shipped;

pub use draw::{BoltDraw, EpisodeDraw, ObstacleDraw};
pub use shipped::SHIPPED;

use std::path::{Path, PathBuf};

use crate::bolt::BoltSpec;
use crate::camera::CameraSpec;
use crate::noise::NoiseSpec;
use crate::nutrunner::NutrunnerSpec;
use crate::obstacles::ObstacleSpec;
use crate::pack::PackSpec;
use robot_model::{ArmSource, Tool, ToolError, ToolSource};

/// Why a scenario file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Neither a shipped scenario nor a file.
    #[error("unknown scenario '{name}': not a shipped one ({known}) and no such file")]
    Unknown {
        /// What `--scenario` said.
        name: String,
        /// The shipped scenarios' names.
        known: String,
    },
    /// Not TOML, or a key of the wrong type, or an unknown key.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's reason.
        message: String,
    },
    /// The tool file `[arm] tool` (or `--tool`) names was refused.
    #[error(transparent)]
    Tool(#[from] ToolError),
    /// A table that moved to the tool file.
    #[error(
        "{path}:{line}: [{table}] is the tool's now: its keys go in the tool file (`[arm] tool = \"FILE\"`, see sim/assets/nutrunner.toml)"
    )]
    MovedToTool {
        /// The file.
        path: PathBuf,
        /// 1-based line of the table.
        line: usize,
        /// The table.
        table: &'static str,
    },
    /// A value that parses but makes no sense.
    #[error("{path}:{}: {field}: {reason}", line.map_or_else(|| "?".to_string(), |l| l.to_string()))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the field, if it could be located.
        line: Option<usize>,
        /// Dotted field name, e.g. `bolts.pitch_m`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// `[episode]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeSpec {
    /// Name for reports.
    pub name: String,
    /// Length of the episode, s of sim time.
    pub duration_s: f64,
    /// Camera frame rate, Hz (frames every `round(1000 / rate)` ticks).
    pub camera_rate_hz: f64,
}

impl Default for EpisodeSpec {
    fn default() -> Self {
        Self {
            name: "unnamed".into(),
            duration_s: 30.0,
            camera_rate_hz: 30.0,
        }
    }
}

/// `[arm]`. The arm's base frame is the world frame of the scenario: the pack, the cameras and
/// the start pose are all given relative to the base.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// URDF file, relative to the scenario file; none: the built-in arm
    /// (`sim/assets/xmate7.urdf`, compiled in).
    #[serde(default)]
    pub urdf: Option<PathBuf>,
    /// The link the tool mounts on; none: the end of the arm's chain (see
    /// [`robot_model::arm`]).
    #[serde(default)]
    pub flange: Option<String>,
    /// Tool file, relative to the scenario file; none: the built-in nutrunner
    /// (`sim/assets/nutrunner.toml`, compiled in).
    #[serde(default)]
    pub tool: Option<PathBuf>,
    /// Folders where the URDF's `package://` meshes are found, relative to the scenario
    /// file (before `--package-path` folders and ROS_PACKAGE_PATH).
    #[serde(default)]
    pub package_paths: Vec<PathBuf>,
    /// The socket tip at tick 0 in the base frame, m; the posture comes from inverse
    /// kinematics ([`robot_model::RobotModel::start_posture`]).
    pub start_tip_xyz_m: [f64; 3],
    /// Its orientation, URDF roll-pitch-yaw in the base frame, deg; `[180, 0, 180]` points the
    /// tool straight down with its x axis along the base's -x.
    #[serde(default = "tool_down")]
    pub start_tip_rpy_deg: [f64; 3],
    /// Postures the inverse kinematics starts from, by the robot's name in its URDF: one
    /// value per actuated joint, rad. An arm not named here starts from the best of a fixed
    /// set of seeds. A preferred posture that already puts the tip within 0.1 mm and 1 mrad of
    /// the start pose is taken as it is.
    #[serde(default)]
    pub preferred_q: std::collections::BTreeMap<String, Vec<f64>>,
    /// Rapier solver iterations per step (1-2 track as well as 4 and cost less).
    #[serde(default = "default_iterations")]
    pub solver_iterations: usize,
    /// Reflected rotor inertia of each joint's drive (motor rotor times the gear ratio
    /// squared), kg m^2. URDF has no field for it, yet in a geared arm it dominates the
    /// distal joints: without it the last joint carries only the tool's roll inertia (about
    /// 0.002 kg m^2), and a nutrunner's reaction torque would snap it. Default 0.1 per joint,
    /// the usual figure for a 7 kg-payload arm's harmonic drives.
    #[serde(default = "default_armature")]
    pub armature_kgm2: [f64; 7],
}

fn default_armature() -> [f64; 7] {
    [0.1; 7]
}

fn tool_down() -> [f64; 3] {
    [180.0, 0.0, 180.0]
}

fn default_iterations() -> usize {
    1
}

/// `[bolts]`: thread and geometry ([`BoltSpec`] fields) plus the break-loose distribution.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoltsSpec {
    /// Geometry and thread.
    #[serde(flatten)]
    pub bolt: BoltSpec,
    /// Mean break-loose torque, Nm.
    pub break_loose_mean_nm: f64,
    /// Its standard deviation, Nm.
    pub break_loose_std_nm: f64,
    /// Draws are clamped to at least this, Nm (well above the 5 Nm insert limit).
    pub break_loose_min_nm: f64,
    /// Indices of bolts that are seized: break-loose above the tool's maximum.
    pub seized: Vec<usize>,
    /// Standard deviation of the true bolt positions around the layout, m.
    pub position_sigma_m: f64,
}

impl Default for BoltsSpec {
    fn default() -> Self {
        Self {
            bolt: BoltSpec::default(),
            break_loose_mean_nm: 20.0,
            break_loose_std_nm: 2.0,
            break_loose_min_nm: 12.0,
            seized: Vec::new(),
            position_sigma_m: 0.0,
        }
    }
}

/// `[coarse_pose]`: what the planner is told about the target bolt.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoarsePoseSpec {
    /// Standard deviation of the error added to the true x and y, m (the paper's sigma).
    pub sigma_m: f64,
}

/// `[survey]`: before the first bolt, the planner parks the tool out of the global camera's
/// view of the cover and has perception average `frames` global frames to find the bolts.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurveySpec {
    /// Global frames to average (0: no survey; the coarse poses are used as given).
    pub frames: u32,
    /// The point the tool hovers above, pointing down, while the frames are taken, world, m.
    pub tool_position_m: [f64; 3],
}

/// `[cameras]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CamerasSpec {
    /// Render cameras at all (off for pure control runs).
    pub enabled: bool,
    /// The wrist camera: the tool's (its `[camera]`), mounted at its `wrist_camera` frame.
    #[serde(skip)]
    pub wrist: CameraSpec,
    /// The global camera.
    pub global: CameraSpec,
}

impl Default for CamerasSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            wrist: CameraSpec::wrist_default(),
            global: CameraSpec::global_default(),
        }
    }
}

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name, length, camera rate.
    #[serde(default)]
    pub episode: EpisodeSpec,
    /// The arm.
    pub arm: ArmSpec,
    /// The nutrunner: the tool's (its `[nutrunner]`).
    #[serde(skip)]
    pub nutrunner: NutrunnerSpec,
    /// The pack and its bolt layout.
    #[serde(default)]
    pub pack: PackSpec,
    /// The bolts.
    #[serde(default)]
    pub bolts: BoltsSpec,
    /// The coarse pose handed to the planner.
    #[serde(default)]
    pub coarse_pose: CoarsePoseSpec,
    /// The global camera's survey of the cover.
    #[serde(default)]
    pub survey: SurveySpec,
    /// Obstacles around the target bolt.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Cameras.
    #[serde(default)]
    pub cameras: CamerasSpec,
    /// Sensor noise.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Directory the file was read from (relative paths resolve against it); for a shipped
    /// scenario, which names no file, empty (the working directory).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The file it was read from, or `<name> (built in)` for a shipped scenario: what errors
    /// name.
    #[serde(skip)]
    pub source: PathBuf,
    /// The arm, flange and tool: `[arm]`'s files resolved against [`Self::base_dir`], or what
    /// [`Self::set_arm`] was given.
    #[serde(skip)]
    arm_source: ArmSource,
}

impl Scenario {
    /// A shipped scenario by name (see [`SHIPPED`]), from the text compiled in; anything
    /// else is taken as the path of a scenario file, so users can pass their own TOML
    /// without copying it in.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        match shipped::text(name_or_path) {
            Some(text) => Self::from_text(text, shipped::source(name_or_path), shipped::base_dir()),
            None if !Path::new(name_or_path).exists() && !name_or_path.contains(['/', '.']) => {
                Err(ScenarioError::Unknown {
                    name: name_or_path.to_owned(),
                    known: shipped::SHIPPED.map(|(n, _)| n).join(", "),
                })
            }
            None => Self::from_file(Path::new(name_or_path)),
        }
    }

    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str_at(&text, path)
    }

    /// Parses and checks scenario text; `path` names it in errors and anchors relative paths.
    pub fn from_str_at(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text(text, path.to_path_buf(), base_dir)
    }

    /// Parses and checks scenario text named `source` in errors, its relative paths
    /// resolved against `base_dir`.
    fn from_text(text: &str, source: PathBuf, base_dir: PathBuf) -> Result<Self, ScenarioError> {
        for table in ["nutrunner", "cameras.wrist"] {
            let header = format!("[{table}]");
            if let Some(i) = text.lines().position(|l| l.trim() == header) {
                return Err(ScenarioError::MovedToTool {
                    path: source,
                    line: i + 1,
                    table,
                });
            }
        }
        let mut s: Scenario = toml::from_str(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map_or((0, 0), |span| line_column(text, span.start));
            ScenarioError::Parse {
                path: source.clone(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        s.base_dir = base_dir;
        s.source = source;
        let arm = robot_model::arm::ArmArgs {
            urdf: s.arm.urdf.clone(),
            flange: s.arm.flange.clone(),
            tool: s.arm.tool.clone(),
            package_paths: s.arm.package_paths.clone(),
        }
        .resolved_in(&s.base_dir)
        .source();
        let tool = arm.tool.load()?;
        s.mount_tool(&tool, &arm.tool)?;
        s.arm_source = arm;
        s.validate(text)?;
        s.check_tool(Some(text))?;
        Ok(s)
    }

    /// The arm, flange and tool of this scenario.
    pub fn arm_source(&self) -> &ArmSource {
        &self.arm_source
    }

    /// Puts another arm or tool in the cell (see [`robot_model::arm::ArmArgs::over`] for the
    /// options of a command line): reads the tool, whose nutrunner and wrist camera the
    /// scenario then has.
    ///
    /// # Errors
    /// [`ScenarioError::Tool`] when the tool file is refused.
    pub fn set_arm(&mut self, arm: ArmSource) -> Result<(), ScenarioError> {
        let tool = arm.tool.load()?;
        let before = (self.nutrunner, self.cameras.wrist.clone());
        if let Err(e) = self
            .mount_tool(&tool, &arm.tool)
            .and_then(|()| self.check_tool(None))
        {
            (self.nutrunner, self.cameras.wrist) = before;
            return Err(e);
        }
        self.arm_source = arm;
        Ok(())
    }

    /// Checks the mounted tool against the bolts: it must loosen them, and its socket pocket
    /// must be shallower than their heads. `text`, when given, locates the keys.
    fn check_tool(&self, text: Option<&str>) -> Result<(), ScenarioError> {
        let bad = |section: &str, key: &str, reason: String| ScenarioError::Invalid {
            path: self.source.clone(),
            line: text.and_then(|t| locate(t, section, key)),
            field: format!("{section}.{key}"),
            reason: format!("{reason} (tool: {})", self.arm_source.tool),
        };
        let b = &self.bolts;
        let n = &self.nutrunner;
        if b.break_loose_mean_nm < b.break_loose_min_nm || b.break_loose_mean_nm >= n.max_torque_nm
        {
            return Err(bad(
                "bolts",
                "break_loose_mean_nm",
                format!(
                    "must lie between break_loose_min_nm ({}) and the tool maximum ({} Nm); use `seized` for bolts the tool cannot loosen",
                    b.break_loose_min_nm, n.max_torque_nm
                ),
            ));
        }
        if n.pocket_depth_m >= b.bolt.head_height_m {
            return Err(bad(
                "bolts",
                "head_height_m",
                format!(
                    "must be above the tool's socket pocket depth, nutrunner.pocket_depth_m = {} m",
                    n.pocket_depth_m
                ),
            ));
        }
        Ok(())
    }

    /// Takes the nutrunner and the wrist camera of `tool` (from `source`), refusing a camera
    /// the wire cannot carry.
    fn mount_tool(&mut self, tool: &Tool, source: &ToolSource) -> Result<(), ScenarioError> {
        self.nutrunner = tool.nutrunner;
        let c = &tool.camera;
        self.cameras.wrist = CameraSpec {
            width: c.width,
            height: c.height,
            fov_deg: c.fov_deg,
            min_range_m: c.min_range_m,
            max_range_m: c.max_range_m,
            mount_frame: Some(robot_model::tool::WRIST_CAMERA_LINK.to_string()),
            ..CameraSpec::wrist_default()
        };
        self.cameras
            .wrist
            .validate()
            .map_err(|(key, reason)| ScenarioError::Invalid {
                path: source.name().to_path_buf(),
                line: None,
                field: format!("camera.{key}"),
                reason,
            })
    }

    /// The socket tip's pose at tick 0 in the base frame.
    pub fn start_tip_pose(&self) -> glamx::DPose3 {
        let [r, p, y] = self.arm.start_tip_rpy_deg.map(f64::to_radians);
        glamx::DPose3::from_parts(
            glamx::DVec3::from_array(self.arm.start_tip_xyz_m),
            glamx::DQuat::from_euler(glamx::EulerRot::ZYX, y, p, r),
        )
    }

    /// Ticks per camera frame.
    pub fn camera_period_ticks(&self) -> u64 {
        (1000.0 / self.episode.camera_rate_hz).round().max(1.0) as u64
    }

    fn validate(&self, text: &str) -> Result<(), ScenarioError> {
        let bad = |section: &str, key: &str, reason: String| ScenarioError::Invalid {
            path: self.source.clone(),
            line: locate(text, section, key),
            field: if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            },
            reason,
        };
        let positive = |section: &str, key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(
                    section,
                    key,
                    format!("must be a positive number, got {v}"),
                ))
            }
        };
        let non_negative = |section: &str, key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(section, key, format!("must be >= 0, got {v}")))
            }
        };
        positive("episode", "duration_s", self.episode.duration_s)?;
        positive("episode", "camera_rate_hz", self.episode.camera_rate_hz)?;
        for a in self.arm.armature_kgm2 {
            non_negative("arm", "armature_kgm2", a)?;
        }
        if !(1..=16).contains(&self.arm.solver_iterations) {
            return Err(bad(
                "arm",
                "solver_iterations",
                format!("must be 1 to 16, got {}", self.arm.solver_iterations),
            ));
        }
        if let Some(v) = self
            .arm
            .start_tip_xyz_m
            .iter()
            .chain(&self.arm.start_tip_rpy_deg)
            .find(|v| !v.is_finite())
        {
            return Err(bad(
                "arm",
                "start_tip_xyz_m",
                format!("{v} is not a number"),
            ));
        }
        for (robot, q) in &self.arm.preferred_q {
            if !robot_model::arm::JOINT_COUNTS.contains(&q.len())
                || q.iter().any(|v| !v.is_finite())
            {
                return Err(bad(
                    "arm.preferred_q",
                    robot,
                    format!("needs 6 or 7 finite joint positions, got {q:?}"),
                ));
            }
        }
        self.pack
            .validate()
            .map_err(|(key, reason)| bad("pack", key, reason))?;
        let b = &self.bolts;
        for (k, v) in [
            ("pitch_m", b.bolt.pitch_m),
            ("across_flats_m", b.bolt.across_flats_m),
            ("head_height_m", b.bolt.head_height_m),
            ("thread_length_m", b.bolt.thread_length_m),
            ("shank_diameter_m", b.bolt.shank_diameter_m),
            ("break_loose_mean_nm", b.break_loose_mean_nm),
        ] {
            positive("bolts", k, v)?;
        }
        non_negative("bolts", "running_torque_nm", b.bolt.running_torque_nm)?;
        non_negative("bolts", "break_loose_std_nm", b.break_loose_std_nm)?;
        non_negative("bolts", "position_sigma_m", b.position_sigma_m)?;
        if b.break_loose_min_nm <= 5.0 {
            return Err(bad(
                "bolts",
                "break_loose_min_nm",
                format!(
                    "must be above the 5 Nm insert limit (a seated bolt must not turn while the socket seats), got {}",
                    b.break_loose_min_nm
                ),
            ));
        }
        let count = self.pack.bolt_positions().len();
        if let Some(i) = b.seized.iter().find(|&&i| i >= count) {
            return Err(bad(
                "bolts",
                "seized",
                format!("bolt {i} does not exist: the layout has {count} bolts"),
            ));
        }
        if self.pack.target_bolt >= count {
            return Err(bad(
                "pack",
                "target_bolt",
                format!(
                    "bolt {} does not exist: the layout has {count} bolts",
                    self.pack.target_bolt
                ),
            ));
        }
        non_negative("coarse_pose", "sigma_m", self.coarse_pose.sigma_m)?;
        if self.survey.frames > 0 {
            if !self.cameras.enabled {
                return Err(bad(
                    "survey",
                    "frames",
                    "a survey needs the cameras ([cameras] enabled = true)".into(),
                ));
            }
            if let Some(v) = self.survey.tool_position_m.iter().find(|v| !v.is_finite()) {
                return Err(bad(
                    "survey",
                    "tool_position_m",
                    format!("{v} is not a position"),
                ));
            }
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate()
                .and_then(|()| match o.near_bolt {
                    Some(b) if b >= count => Err((
                        "near_bolt",
                        format!("bolt {b} does not exist: the layout has {count} bolts"),
                    )),
                    _ => Ok(()),
                })
                .map_err(|(key, reason)| ScenarioError::Invalid {
                    path: self.source.clone(),
                    line: locate_nth_array_table(text, "obstacles", i)
                        .and_then(|start| locate_from(text, start, key)),
                    field: format!("obstacles[{i}].{key}"),
                    reason,
                })?;
        }
        self.cameras
            .global
            .validate()
            .map_err(|(key, reason)| bad("cameras.global", key, reason))?;
        self.noise
            .validate()
            .map_err(|(key, reason)| bad("noise", key, reason))?;
        Ok(())
    }
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, column)
}

/// The 1-based line where `key` is set in `[section]` (or the section header if the key is
/// not written, i.e. a default was wrong; or `None`).
fn locate(text: &str, section: &str, key: &str) -> Option<usize> {
    let header = format!("[{section}]");
    let start = if section.is_empty() {
        Some(0)
    } else {
        text.lines().position(|l| l.trim() == header)
    }?;
    locate_from(text, start, key).or(Some(start + 1))
}

/// The line of `key = ...` after line index `start`, before the next table header.
fn locate_from(text: &str, start: usize, key: &str) -> Option<usize> {
    text.lines()
        .enumerate()
        .skip(start + 1)
        .take_while(|(_, l)| !l.trim_start().starts_with('['))
        .find(|(_, l)| {
            let l = l.trim_start();
            l.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|(i, _)| i + 1)
}

/// The 0-based line index of the `n`-th `[[name]]` header.
fn locate_nth_array_table(text: &str, name: &str, n: usize) -> Option<usize> {
    let header = format!("[[{name}]]");
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == header)
        .nth(n)
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenarios() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }

    #[test]
    fn every_shipped_scenario_loads_on_the_built_in_arm() {
        for (name, _) in SHIPPED {
            let s = Scenario::load(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.arm_source(), &ArmSource::builtin());
        }
        let pack = Scenario::from_file(&scenarios().join("pack.toml")).unwrap();
        assert!(pack.pack.bolt_positions().len() >= 12);
        let obstacle = Scenario::from_file(&scenarios().join("obstacle.toml")).unwrap();
        assert!(!obstacle.obstacles.is_empty());
    }

    /// A shipped name gives its file's scenario, named as built in; a path still reads the
    /// file, and one that is not there is named.
    #[test]
    fn a_shipped_name_is_the_file_compiled_in_and_a_path_is_read() {
        for (name, _) in SHIPPED {
            let path = scenarios().join(format!("{name}.toml"));
            let from_file = Scenario::from_file(&path).unwrap();
            let built_in = Scenario::load(name).unwrap();
            assert_eq!(built_in.source, PathBuf::from(format!("{name} (built in)")));
            assert_eq!(built_in.arm_source(), from_file.arm_source());
            let by_path = Scenario::load(path.to_str().unwrap()).unwrap();
            assert_eq!(by_path, from_file);
            assert_eq!(
                Scenario {
                    source: path,
                    base_dir: scenarios(),
                    ..built_in
                },
                from_file
            );
        }
        let msg = Scenario::load("/nonexistent/scenario.toml")
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("/nonexistent/scenario.toml: cannot read"),
            "{msg}"
        );
    }

    /// Errors in a built-in scenario's text name it `<name> (built in)` with the line and
    /// the field, as a file's name the file.
    #[test]
    fn a_built_in_scenario_is_named_in_errors() {
        let broken = accurate_text().replacen("[bolts]", "[bolts]\npitch_m = -1.25e-3", 1);
        let line = broken
            .lines()
            .position(|l| l.starts_with("pitch_m"))
            .unwrap()
            + 1;
        let msg = Scenario::from_text(&broken, shipped::source("accurate"), shipped::base_dir())
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with(&format!("accurate (built in):{line}: bolts.pitch_m: ")),
            "{msg}"
        );
        let broken = accurate_text().replacen("duration_s = 40.0", "duration_s = \"long\"", 1);
        let msg = Scenario::from_text(&broken, shipped::source("accurate"), shipped::base_dir())
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("accurate (built in):"), "{msg}");
    }

    fn accurate_text() -> String {
        std::fs::read_to_string(scenarios().join("accurate.toml")).unwrap()
    }

    fn load(text: &str) -> ScenarioError {
        Scenario::from_str_at(text, &scenarios().join("broken.toml")).unwrap_err()
    }

    #[test]
    fn a_type_error_names_file_line_and_column() {
        let text = accurate_text().replacen("duration_s = 40.0", "duration_s = \"long\"", 1);
        let line = text.lines().position(|l| l.contains("\"long\"")).unwrap() + 1;
        let msg = load(&text).to_string();
        assert!(msg.contains(&format!("broken.toml:{line}:")), "{msg}");
        assert!(msg.contains("invalid type"), "{msg}");
    }

    #[test]
    fn an_unknown_key_is_an_error_not_a_default() {
        let text = accurate_text().replacen("[pack]", "[pack]\nbolt_pitch = 3", 1);
        let msg = load(&text).to_string();
        assert!(msg.contains("unknown field `bolt_pitch`"), "{msg}");
    }

    #[test]
    fn a_nonsense_value_names_the_field_line_and_reason() {
        let text = accurate_text().replacen("[bolts]", "[bolts]\npitch_m = -1.25e-3", 1);
        let line = text.lines().position(|l| l.starts_with("pitch_m")).unwrap() + 1;
        let err = load(&text);
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("broken.toml:{line}: bolts.pitch_m")),
            "{msg}"
        );
        assert!(msg.contains("positive"), "{msg}");
    }

    #[test]
    fn a_break_loose_torque_at_the_insert_limit_is_refused() {
        let text = accurate_text().replacen("[bolts]", "[bolts]\nbreak_loose_min_nm = 4.0", 1);
        let msg = load(&text).to_string();
        assert!(msg.contains("bolts.break_loose_min_nm"), "{msg}");
    }

    #[test]
    fn a_missing_arm_section_is_reported() {
        let msg = load("[episode]\nname = \"x\"\n").to_string();
        assert!(msg.contains("missing field `arm`"), "{msg}");
    }
}
