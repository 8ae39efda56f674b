//! The model driver: the cell's arm, spindle and cameras behind [`RobotHardware`]; its
//! cameras ([`PlaneCameras`]) render on the loop's render thread from the wrist camera's pose
//! at each camera tick, the one thing of the scene that moves.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robot_model::{FrameId, ModelError, RobotModel};
use robot_side::{CameraRenderer, RobotHardware};
use services::process::BodyError;
use services::{OpenError, Participant, ProcessReport};
use shared_types::{
    CameraId, DepthFrame, JointCommand, NUM_JOINTS, Pose, RobotState, SpindleMode, TaskSpec,
};

use crate::arm::{DT, ModelArm};
use crate::cell::{CameraSpec, Cell};
use crate::depth::PlaneCamera;
use crate::spindle::{Spindle, SpindleModel};

/// The driver could not be built from its cell file.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    /// The URDF is unusable as a 7-DOF arm.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The arm and tool could not be composed.
    #[error(transparent)]
    Arm(#[from] robot_model::ArmError),
    /// A link the cell file names is not in the URDF.
    #[error("{cell}: the {what} link '{link}' is not in {urdf}")]
    NoLink {
        /// The cell file.
        cell: String,
        /// What the link is for.
        what: &'static str,
        /// The missing link.
        link: String,
        /// The URDF.
        urdf: String,
    },
}

/// The arm, spindle and cameras of the cell, integrated on the driver's own clock.
pub struct ModelDriver {
    cell: Cell,
    arm: ModelArm,
    spindle: Spindle,
    flange: FrameId,
    wrist_link: FrameId,
    wrist: PlaneCamera,
    global: PlaneCamera,
    global_pose: Isometry3<f64>,
    tick: u64,
    /// The arm every state and frame names.
    arm_id: shared_types::ArmId,
    /// The spindle's physics.
    spindle_model: SpindleModel,
    /// What the flange sensor carries: the tool's mass, kg, and its centre in the flange
    /// frame, m (the nutrunner's body and the camera, as the tool file gives them).
    tool_load: (f64, Vector3<f64>),
}

/// The mass and centre of mass, flange frame, of the tool's body and camera.
fn tool_load(tool: &robot_model::Tool) -> (f64, Vector3<f64>) {
    let pose = |p: &robot_model::tool::ToolPose| {
        let [x, y, z] = p.xyz_m;
        let [r, pi, ya] = p.rpy_rad;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, pi, ya),
        )
    };
    let mount = pose(&tool.mount);
    let body = (
        tool.inertial.mass_kg,
        mount * nalgebra::Point3::from(tool.inertial.com_m),
    );
    let camera = (
        tool.camera.inertial.mass_kg,
        mount * pose(&tool.camera.mount) * nalgebra::Point3::from(tool.camera.inertial.com_m),
    );
    let mass = body.0 + camera.0;
    let com = (body.1.coords * body.0 + camera.1.coords * camera.0) / mass;
    (mass, com)
}

impl ModelDriver {
    /// The driver of `cell`, at rest at the cell's initial joint positions.
    pub fn new(cell: Cell) -> Result<Self, DriverError> {
        let arm = cell.arm_source().compose()?;
        let urdf = arm.path().display().to_string();
        let model = RobotModel::from_robot(&arm.robot, arm.path(), None)?;
        let link = |what: &'static str, name: &str| {
            model.frame_id(name).ok_or_else(|| DriverError::NoLink {
                cell: cell.source.display().to_string(),
                what,
                link: name.to_owned(),
                urdf: urdf.to_string(),
            })
        };
        let flange = link("flange", &arm.flange)?;
        let wrist_link = link("wrist camera", robot_model::tool::WRIST_CAMERA_LINK)?;
        let tool = &arm.tool;
        let c = &tool.camera;
        let wrist_spec = CameraSpec {
            width: c.width,
            height: c.height,
            fov_deg: c.fov_deg,
            min_range_m: c.min_range_m,
            max_range_m: c.max_range_m,
            frame: Some(robot_model::tool::WRIST_CAMERA_LINK.to_owned()),
            position_m: None,
        };
        let spindle_model = SpindleModel {
            inertia_kgm2: tool.nutrunner.rotor_inertia_kgm2,
            damping_nm_s: cell.spindle.damping_nm_s,
            max_torque_nm: tool.nutrunner.max_torque_nm,
            velocity_gain_nm_s: cell.spindle.velocity_gain_nm_s,
        };
        let tool_load = tool_load(tool);
        let [x, y, z] = cell.cameras.global.position_m.unwrap_or([0.0, 0.0, 1.0]);
        let global_pose = Isometry3::from_parts(
            Translation3::new(x, y, z),
            // Looking straight down: camera z = base -z, x = base x, y = base -y.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        Ok(Self {
            wrist: PlaneCamera::new(CameraId::Wrist, &wrist_spec),
            global: PlaneCamera::new(CameraId::Global, &cell.cameras.global),
            arm: ModelArm::new(model, cell.arm.initial_q, cell.arm.armature_kgm2),
            spindle: Spindle::default(),
            flange,
            wrist_link,
            global_pose,
            tick: 0,
            arm_id: shared_types::ArmId::new(arm.digest, arm.dof as u32, &arm.robot.name),
            spindle_model,
            tool_load,
            cell,
        })
    }

    /// The arm's model state.
    pub fn arm(&self) -> &ModelArm {
        &self.arm
    }

    /// The wrist camera's pose now (camera to base).
    fn wrist_camera_pose(&self) -> Isometry3<f64> {
        let poses = self.arm.model().link_poses(self.arm.q());
        self.arm
            .model()
            .frame_pose(&poses, self.wrist_link)
            .unwrap_or(poses.tip)
    }

    /// What the flange sensor reads with nothing touching the tool: its weight, flange frame.
    fn flange_wrench(&self, poses: &robot_model::LinkPoses) -> [f64; 6] {
        let model = self.arm.model();
        let Some(flange) = model.frame_pose(poses, self.flange) else {
            return [0.0; 6];
        };
        let (mass, com) = self.tool_load;
        let weight = flange.rotation.inverse() * (model.gravity() * mass);
        let torque = com.cross(&weight);
        [weight.x, weight.y, weight.z, torque.x, torque.y, torque.z]
    }
}

impl RobotHardware for ModelDriver {
    type Cameras = PlaneCameras;

    fn torque_limits(&self) -> [f64; NUM_JOINTS] {
        self.arm.torque_limits()
    }

    fn task_spec(&self) -> Option<TaskSpec> {
        let t = &self.cell.task;
        Some(TaskSpec {
            survey_pose: Pose {
                position: t.survey_position_m,
                ..Pose::IDENTITY
            },
            coarse_sigma_m: t.coarse_sigma_m,
            target_bolt: t.target_bolt,
            survey_frames: t.survey_frames,
            ..TaskSpec::new(
                t.bolts.iter().copied(),
                t.pitch_m,
                t.thread_length_m,
                self.cell.camera_period_ticks() as u32,
            )
        })
    }

    fn apply(&mut self, cmd: &JointCommand) {
        self.arm.set_torques(&cmd.tau);
        // The loop passes valid modes only; Off is the safe reading of anything else.
        self.spindle
            .command(cmd.mode().unwrap_or(SpindleMode::Off), cmd.spindle_setpoint);
    }

    fn brake(&mut self) {
        self.arm.brake();
        self.spindle.off();
    }

    fn step(&mut self) -> Result<(), BodyError> {
        self.arm.step()?;
        self.spindle.step(&self.spindle_model, DT);
        self.tick += 1;
        Ok(())
    }

    fn measure(&mut self, tick: u64) -> RobotState {
        let poses = self.arm.model().link_poses(self.arm.q());
        let mut s = RobotState::at_rest(tick, (*self.arm.q()).into());
        s.arm = self.arm_id;
        s.qd = (*self.arm.qd()).into();
        s.tau_measured = (*self.arm.tau()).into();
        s.flange_wrench = self.flange_wrench(&poses);
        s.spindle_angle = self.spindle.angle;
        s.spindle_velocity = self.spindle.velocity;
        s.spindle_torque = self.spindle.torque;
        s
    }

    fn cameras(&mut self) -> Result<PlaneCameras, BodyError> {
        Ok(PlaneCameras {
            wrist: self.wrist.clone(),
            global: self.global.clone(),
            global_pose: self.global_pose,
            plane_z: self.cell.scene.plane_z_m,
            arm_id: self.arm_id,
        })
    }

    fn snapshot(&mut self, scene: &mut WristPose) {
        scene.tick = self.tick;
        scene.camera = self.wrist_camera_pose();
    }

    fn report(&self, report: &mut ProcessReport) {
        report.count("model_time_ms", self.tick);
    }
}

/// What the cameras need of a camera tick: the wrist camera's pose (the plane and the global
/// camera never move).
#[derive(Debug, Clone, Copy)]
pub struct WristPose {
    /// The driver's tick it was taken at.
    pub tick: u64,
    /// Camera to base.
    pub camera: Isometry3<f64>,
}

/// The driver's two cameras, rendering the flat scene on the loop's render thread.
#[derive(Debug, Clone)]
pub struct PlaneCameras {
    wrist: PlaneCamera,
    global: PlaneCamera,
    global_pose: Isometry3<f64>,
    plane_z: f64,
    arm_id: shared_types::ArmId,
}

impl CameraRenderer for PlaneCameras {
    type Scene = WristPose;
    type Ports = ();

    fn scene_buffer(&self) -> WristPose {
        WristPose {
            tick: 0,
            camera: Isometry3::identity(),
        }
    }

    fn open_ports(&mut self, _: &Participant) -> Result<(), OpenError> {
        Ok(())
    }

    fn render(
        &mut self,
        scene: &WristPose,
        wrist: &mut DepthFrame,
        global: &mut DepthFrame,
    ) -> Result<(), BodyError> {
        wrist.arm = self.arm_id;
        global.arm = self.arm_id;
        self.wrist
            .render(&scene.camera, self.plane_z, scene.tick, wrist);
        self.global
            .render(&self.global_pose, self.plane_z, scene.tick, global);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn driver() -> ModelDriver {
        ModelDriver::new(Cell::builtin().unwrap()).unwrap()
    }

    #[test]
    fn at_rest_the_flange_carries_the_tool_weight() {
        let mut d = driver();
        let s = d.measure(0);
        let f = Vector3::new(s.flange_wrench[0], s.flange_wrench[1], s.flange_wrench[2]);
        // The tool file's nutrunner body and camera.
        let tool = robot_model::ToolSource::Builtin.load().unwrap();
        let mass = tool.inertial.mass_kg + tool.camera.inertial.mass_kg;
        assert!((f.norm() - mass * 9.81).abs() < 1e-9, "{f}");
        assert_eq!(s.q, d.cell.arm.initial_q);
    }

    #[test]
    fn the_task_and_the_frames_come_from_the_cell() {
        let mut d = driver();
        let task = d.task_spec().unwrap();
        assert_eq!(task.bolt_count, 1);
        assert_eq!(task.camera_period_ticks, 33);
        let mut cameras = d.cameras().unwrap();
        let mut scene = cameras.scene_buffer();
        d.snapshot(&mut scene);
        let mut frame = DepthFrame::empty(CameraId::Wrist, 0, 0).unwrap();
        let mut global = DepthFrame::empty(CameraId::Global, 0, 0).unwrap();
        cameras.render(&scene, &mut frame, &mut global).unwrap();
        // The tool points down at the plane from a few centimetres: most pixels see it.
        let px = frame.pixels().unwrap();
        let seen = px.iter().filter(|d| **d > 0.0).count();
        assert!(seen > px.len() / 2, "{seen} of {}", px.len());
        assert_eq!(frame.camera(), Ok(CameraId::Wrist));
        assert_eq!(global.camera(), Ok(CameraId::Global));
        assert_eq!(frame.arm, d.arm_id);
    }

    #[test]
    fn a_step_moves_the_clock_and_the_spindle() {
        let mut d = driver();
        let mut cmd = JointCommand::zero(0);
        cmd.spindle_mode = SpindleMode::Velocity.to_raw();
        cmd.spindle_setpoint = 5.0;
        d.apply(&cmd);
        for _ in 0..100 {
            d.step().unwrap();
        }
        let s = d.measure(100);
        assert!(s.spindle_velocity > 1.0 && s.spindle_angle > 0.0);
    }
}
