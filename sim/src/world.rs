//! The world: everything stepped together at 1 kHz.
//!
//! One tick is `apply(command)`, `step()`, `measure(tick)`. Within `step`, in this order: the
//! drives turn commanded torques into delivered ones; the socket-bolt interaction is computed
//! from the socket frame at the start of the tick and the spindle is integrated against it;
//! joint torques, socket forces and the motor reaction are applied; bolts move to their new
//! kinematic poses; rapier steps 1 ms; then the sensors (F/T, spindle, joint torques) are read
//! and the verdict updated. Everything is single-threaded and seeded, and nothing reads a
//! clock, so the same scenario and seed give the same bits.

use std::path::PathBuf;

use glamx::{DPose3, DQuat, DVec3};
use rapier3d::prelude::*;
use shared_types::{
    BoltState, CameraId, DepthFrame, GroundTruthSample, JointCommand, NUM_JOINTS, Pose as WirePose,
    RobotState, SpindleMode, TRUTH_MAX_BOLTS, TRUTH_MAX_OBSTACLES, TaskSpec, robot_status,
};

use crate::arm::{Arm, ArmBuildError};
use crate::bolt::{Bolt, BoltPhase, SocketFrame};
use crate::camera::{Backdrop, DepthCamera, RayCaster};
use crate::kinematics::{ArmKinematics, IkError, IkOptions};
use crate::nutrunner::{NutrunnerSpec, RotorLoad, Spindle};
use crate::obstacles::{self, ObstacleKind};
use crate::parts::Part;
use crate::rng::{Rng, Stream};
use crate::scenario::Scenario;
use crate::truth::{BoltTruth, ContactTruth, GroundTruth, INSERT_LIMIT_NM, ObstacleTruth, Verdict};
use crate::urdf_load::{ArmModel, UrdfLoadError};

/// Length of one tick, s.
pub const DT: f64 = 0.001;

/// Joint damping of the brake, Nm s/rad: stops the arm within a few ticks and lets it sag
/// under gravity at no more than about 0.2 rad/s.
pub const BRAKE_DAMPING: f64 = 300.0;

/// Why a world could not be built from a scenario.
#[derive(Debug, thiserror::Error)]
pub enum WorldBuildError {
    /// The scenario's URDF could not be used.
    #[error(transparent)]
    Urdf(#[from] UrdfLoadError),
    /// The arm could not be built from it.
    #[error("{path}: {source}")]
    Arm {
        /// The scenario file.
        path: PathBuf,
        /// Why.
        source: ArmBuildError,
    },
    /// The wrist camera's `mount_frame` is not a frame fixed to the last link.
    #[error(
        "{path}: cameras.wrist.mount_frame: no frame '{frame}' fixed to the last link (have {have:?})"
    )]
    NoCameraFrame {
        /// The scenario file.
        path: PathBuf,
        /// The requested frame.
        frame: String,
        /// The frames there are.
        have: Vec<String>,
    },
}

/// Joint positions [`World::set_joint_positions`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("joint {joint}: {q} rad is not within its limits [{lower}, {upper}]")]
pub struct JointPositionError {
    /// Index of the joint, 0-based.
    pub joint: usize,
    /// The requested position (possibly not finite).
    pub q: f64,
    /// Its lower limit.
    pub lower: f64,
    /// Its upper limit.
    pub upper: f64,
}

/// The simulated world.
pub struct World {
    phys: PhysicsWorld,
    scenario: Scenario,
    arm: Arm,
    kinematics: ArmKinematics,
    tool: NutrunnerSpec,
    spindle: Spindle,
    bolts: Vec<Bolt>,
    bolt_bodies: Vec<RigidBodyHandle>,
    pack_collider: ColliderHandle,
    tool_colliders: [ColliderHandle; 2],
    obstacles: Vec<(ObstacleKind, RigidBodyHandle)>,
    /// Which obstacles were placed on a bolt head (they settle in the first steps).
    obstacles_on_head: Vec<bool>,
    wrist: DepthCamera,
    global: DepthCamera,
    /// Wrist optical frame in the last link's frame.
    wrist_mount: DPose3,
    global_pose: DPose3,
    /// What the global camera sees of the fixed colliders (floor, pack, arm base): it never
    /// moves, so only the moving colliders are cast at each render.
    global_backdrop: Backdrop,
    caster: RayCaster,
    rng_wrist: Rng,
    rng_global: Rng,
    rng_sensor: Rng,
    coarse_target: DVec3,
    coarse_bolts: Vec<DVec3>,
    tick: u64,
    tau_cmd: [f64; NUM_JOINTS],
    tau_applied: [f64; NUM_JOINTS],
    saturated: bool,
    refused: bool,
    /// Set by [`World::brake`]; never cleared.
    braked: bool,
    /// An arm link touched the pack during the last step.
    arm_touching_pack: bool,
    /// The target bolt's head angle at the start, rad (turns are counted from it).
    target_angle0: f64,
    /// Tool centre-of-mass velocity at the end of the last step, for the F/T inertial term.
    tool_com_velocity: DVec3,
    /// Socket-bolt force on the tool applied during the last step, world, N, and its point.
    socket_force: (DVec3, DVec3),
    measured: RobotState,
    verdict: Verdict,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("scenario", &self.scenario.episode.name)
            .field("tick", &self.tick)
            .finish_non_exhaustive()
    }
}

fn wire_pose(p: DPose3) -> WirePose {
    let q = p.rotation;
    WirePose {
        position: p.translation.to_array(),
        rotation: [q.w, q.x, q.y, q.z],
    }
}

/// Camera looking straight down: camera z = world -z, x = world x, y = world -y.
fn looking_down(position: DVec3) -> DPose3 {
    DPose3::from_parts(position, DQuat::from_rotation_x(std::f64::consts::PI))
}

impl World {
    /// Builds the world of `scenario` for `seed`.
    pub fn from_scenario(scenario: &Scenario, seed: u64) -> Result<Self, WorldBuildError> {
        let model = ArmModel::from_file(&scenario.urdf_path(), &scenario.load_options())?;
        Self::with_arm(scenario, &model, seed)
    }

    /// Builds the world of `scenario` for `seed` with an already loaded arm.
    pub fn with_arm(
        scenario: &Scenario,
        model: &ArmModel,
        seed: u64,
    ) -> Result<Self, WorldBuildError> {
        let draw = scenario.draw(seed);
        let tool = scenario.nutrunner;
        let mut phys = PhysicsWorld::new();
        phys.gravity = Vec3::new(0.0, 0.0, -9.81);
        phys.integration_parameters.dt = DT as f32;
        phys.integration_parameters.num_solver_iterations = scenario.arm.solver_iterations;

        // Floor and pack.
        let fixed = phys.insert_body(RigidBodyBuilder::fixed());
        phys.insert_collider(
            ColliderBuilder::cuboid(2.0, 2.0, 0.05)
                .translation(Vec3::new(0.0, 0.0, -0.05))
                .collision_groups(Part::Floor.groups())
                .user_data(Part::Floor.to_user_data()),
            Some(fixed),
        );
        let p = &scenario.pack;
        let pack_collider = phys.insert_collider(
            ColliderBuilder::cuboid(
                (0.5 * p.size_m[0]) as f32,
                (0.5 * p.size_m[1]) as f32,
                (0.5 * p.size_m[2]) as f32,
            )
            .translation(p.box_centre().as_vec3())
            .collision_groups(Part::Pack.groups())
            .user_data(Part::Pack.to_user_data())
            .friction(0.6),
            Some(fixed),
        );

        // Arm and tool.
        let base = DPose3::from_translation(DVec3::from_array(scenario.arm.base_position_m));
        let arm = Arm::build(
            model,
            base,
            &scenario.arm.initial_q,
            &tool.payload(),
            &scenario.arm.armature_kgm2,
            &mut phys,
        )
        .map_err(|source| WorldBuildError::Arm {
            path: scenario.source.clone(),
            source,
        })?;
        let kinematics = ArmKinematics::new(model, base);
        let flange = arm.flange_in_link7();
        let housing_len = tool.length_m - tool.socket_length_m;
        let y_to_z = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
        let mut tool_collider = |part: Part, z0: f64, len: f64, radius: f64| {
            let local = flange * DPose3::from_parts(DVec3::new(0.0, 0.0, z0 + 0.5 * len), y_to_z);
            phys.insert_collider(
                ColliderBuilder::cylinder((0.5 * len) as f32, radius as f32)
                    .position(local.into())
                    .density(0.0)
                    .friction(0.4)
                    .collision_groups(part.groups())
                    .user_data(part.to_user_data()),
                Some(arm.tool_body()),
            )
        };
        let housing = tool_collider(Part::ToolHousing, 0.0, housing_len, tool.housing_radius_m);
        let socket = tool_collider(
            Part::Socket,
            housing_len,
            tool.socket_length_m,
            tool.socket_outer_radius_m,
        );

        // Bolts.
        let spec = scenario.bolts.bolt;
        let mut bolts = Vec::with_capacity(draw.bolts.len());
        let mut bolt_bodies = Vec::with_capacity(draw.bolts.len());
        let head_points = obstacles::hex_prism_points(spec.across_flats_m, spec.head_height_m);
        for (i, d) in draw.bolts.iter().enumerate() {
            let bolt = Bolt::seated(spec, d.seat, DVec3::Z, d.angle, d.break_loose_nm);
            let (c, q) = bolt.body_pose();
            let body = phys.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(Pose::from_parts(c.as_vec3(), q.as_quat())),
            );
            let part = Part::Bolt(i as u16);
            if let Some(head) = ColliderBuilder::convex_hull(&head_points) {
                phys.insert_collider(
                    head.collision_groups(part.groups())
                        .user_data(part.to_user_data()),
                    Some(body),
                );
            }
            // The shank below the head: hidden in the pack while seated, visible as it rises.
            let shank_half = 0.5 * spec.thread_length_m;
            phys.insert_collider(
                ColliderBuilder::cylinder(shank_half as f32, (0.5 * spec.shank_diameter_m) as f32)
                    .position(
                        DPose3::from_parts(
                            DVec3::new(0.0, 0.0, -0.5 * spec.head_height_m - shank_half),
                            y_to_z,
                        )
                        .into(),
                    )
                    .collision_groups(part.groups())
                    .user_data(part.to_user_data()),
                Some(body),
            );
            // Still until the socket turns it, which wakes it (`set_next_kinematic_position`
            // of a new pose): asleep, rapier skips its AABBs and island bookkeeping.
            if let Some(rb) = phys.bodies.get_mut(body) {
                rb.sleep();
            }
            bolts.push(bolt);
            bolt_bodies.push(body);
        }

        // Obstacles, resting on the pack top (on a bolt head where they overlap one).
        let top = scenario.pack.top_z();
        let mut obstacle_bodies = Vec::with_capacity(draw.obstacles.len());
        let mut obstacles_on_head = Vec::with_capacity(draw.obstacles.len());
        for (i, o) in draw.obstacles.iter().enumerate() {
            let ospec = &scenario.obstacles[o.spec];
            let on_head = draw.bolts.iter().any(|b| {
                ospec.footprint_reaches(o.xy, o.yaw, [b.seat.x, b.seat.y], spec.corner_radius())
            });
            let z =
                top + ospec.half_height() + if on_head { spec.head_height_m } else { 0.0 } + 1e-4;
            let body = obstacles::build(
                ospec,
                i as u16,
                DVec3::new(o.xy[0], o.xy[1], z),
                DQuat::from_rotation_z(o.yaw),
                &mut phys,
            );
            obstacle_bodies.push((ospec.kind, body));
            obstacles_on_head.push(on_head);
        }

        // Cameras.
        let wspec = scenario.cameras.wrist.clone();
        let wrist_mount = match &wspec.mount_frame {
            Some(frame) => model
                .frames
                .iter()
                .find(|(n, _)| n == frame)
                .map(|(_, p)| *p)
                .ok_or_else(|| WorldBuildError::NoCameraFrame {
                    path: scenario.source.clone(),
                    frame: frame.clone(),
                    have: model.frames.iter().map(|(n, _)| n.clone()).collect(),
                })?,
            None => {
                let [r, p, y] = wspec.offset_rpy_deg.map(f64::to_radians);
                flange
                    * DPose3::from_parts(
                        DVec3::from_array(wspec.offset_m),
                        DQuat::from_euler(glamx::EulerRot::ZYX, y, p, r),
                    )
            }
        };
        let gspec = scenario.cameras.global.clone();
        let global_pose = looking_down(DVec3::new(
            scenario.pack.centre_m[0],
            scenario.pack.centre_m[1],
            top + gspec.height_above_pack_m,
        ));
        let mut caster = RayCaster::with_capacity(phys.colliders.len() + 16);
        let global = DepthCamera::new(CameraId::Global, gspec);
        let global_backdrop =
            caster.backdrop(&global, global_pose, &phys.colliders, &phys.bodies, |_| {
                false
            });

        let mut world = Self {
            phys,
            scenario: scenario.clone(),
            arm,
            kinematics,
            tool,
            spindle: Spindle::default(),
            bolts,
            bolt_bodies,
            pack_collider,
            tool_colliders: [housing, socket],
            obstacles: obstacle_bodies,
            obstacles_on_head,
            wrist: DepthCamera::new(CameraId::Wrist, wspec),
            global,
            wrist_mount,
            global_pose,
            global_backdrop,
            caster,
            rng_wrist: Rng::new(seed, Stream::WristNoise),
            rng_global: Rng::new(seed, Stream::GlobalNoise),
            rng_sensor: Rng::new(seed, Stream::SensorNoise),
            coarse_target: draw.coarse_target,
            coarse_bolts: draw.coarse_bolts.clone(),
            tick: 0,
            tau_cmd: [0.0; NUM_JOINTS],
            tau_applied: [0.0; NUM_JOINTS],
            saturated: false,
            refused: false,
            braked: false,
            arm_touching_pack: false,
            target_angle0: 0.0,
            tool_com_velocity: DVec3::ZERO,
            socket_force: (DVec3::ZERO, DVec3::ZERO),
            measured: RobotState::at_rest(0, scenario.arm.initial_q),
            verdict: Verdict::default(),
        };
        world.target_angle0 = world
            .bolts
            .get(world.scenario.pack.target_bolt)
            .map_or(0.0, |b| b.angle);
        world.update_measurement();
        Ok(world)
    }

    /// The scenario the world was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Ticks stepped so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The coarse pose of the target bolt handed to the planner: head top centre, bolt axis
    /// up (as a tool pose it points the other way), with the scenario's N(0, sigma^2) error.
    pub fn coarse_target_pose(&self) -> WirePose {
        wire_pose(DPose3::from_translation(self.coarse_target))
    }

    /// The task for the planner: every bolt's coarse pose (the target's is
    /// [`World::coarse_target_pose`]), the thread, and which bolt is the target.
    pub fn task_spec(&self) -> TaskSpec {
        let sigma = self.scenario.coarse_pose.sigma_m;
        TaskSpec {
            survey_pose: wire_pose(DPose3::from_translation(DVec3::from_array(
                self.scenario.survey.tool_position_m,
            ))),
            // The coarse error is drawn in x and y; the pack's height is known.
            coarse_sigma_m: [sigma, sigma, 0.0],
            target_bolt: self.scenario.pack.target_bolt as u32,
            survey_frames: self.scenario.survey.frames,
            ..TaskSpec::new(
                self.coarse_bolts.iter().map(|c| c.to_array()),
                self.scenario.bolts.bolt.pitch_m,
                self.scenario.bolts.bolt.thread_length_m,
                self.scenario.camera_period_ticks() as u32,
            )
        }
    }

    /// The arm's kinematics, from the model the multibody was built from.
    pub fn kinematics(&self) -> &ArmKinematics {
        &self.kinematics
    }

    /// The joint positions now, rad.
    pub fn joint_positions(&self) -> [f64; NUM_JOINTS] {
        self.arm.joint_state(&self.phys).0
    }

    /// Moves the arm to `q` at rest without stepping (a teleport: no tick passes, nothing
    /// else moves), so cameras can be rendered from a chosen pose. Refused outside the joint
    /// limits.
    pub fn set_joint_positions(&mut self, q: &[f64; NUM_JOINTS]) -> Result<(), JointPositionError> {
        for (i, &qi) in q.iter().enumerate() {
            let (lower, upper) = self.arm.limits(i);
            if !(lower..=upper).contains(&qi) {
                return Err(JointPositionError {
                    joint: i,
                    q: qi,
                    lower,
                    upper,
                });
            }
        }
        self.teleport(q);
        Ok(())
    }

    fn teleport(&mut self, q: &[f64; NUM_JOINTS]) {
        self.arm.set_joint_positions(&mut self.phys, q);
        self.tool_com_velocity = DVec3::ZERO;
        self.update_measurement();
    }

    /// The socket tip pose `hover` above the target bolt's head top and `offset` (world x,
    /// y) beside it, the tool oriented as at the scenario's initial joint positions (on the
    /// shipped scenarios: pointing down) turned by `yaw` about the vertical. For
    /// [`World::place_tool_tip`].
    pub fn hover_pose(&self, hover: f64, offset: [f64; 2], yaw: f64) -> DPose3 {
        let head = self
            .bolts
            .get(self.scenario.pack.target_bolt)
            .map_or(DVec3::ZERO, Bolt::head_top);
        let tip = self.arm.flange_in_link7() * self.tool.tip_in_flange();
        let start = self
            .kinematics
            .frame_pose(&self.scenario.arm.initial_q, tip);
        DPose3::from_parts(
            head + DVec3::new(offset[0], offset[1], hover),
            DQuat::from_rotation_z(yaw) * start.rotation,
        )
    }

    /// Puts the socket tip at `target` (world; z along the tool axis, away from the flange)
    /// by inverse kinematics from the present joint positions, and moves the arm there as
    /// [`World::set_joint_positions`] does. Returns the joint positions.
    pub fn place_tool_tip(&mut self, target: DPose3) -> Result<[f64; NUM_JOINTS], IkError> {
        let tip = self.arm.flange_in_link7() * self.tool.tip_in_flange();
        let q =
            self.kinematics
                .solve(target, tip, &self.joint_positions(), &IkOptions::default())?;
        // The solver keeps q within the limits.
        self.teleport(&q);
        Ok(q)
    }

    /// Each joint drive's effort limit, Nm: the drives clip commands to these.
    pub fn torque_limits(&self) -> [f64; NUM_JOINTS] {
        std::array::from_fn(|i| self.arm.drive(i).effort)
    }

    /// Takes the command for the next step. A command with non-finite values or an unknown
    /// spindle mode is refused and the previous one held, as a drive would; once braked every
    /// command is ignored.
    pub fn apply(&mut self, cmd: &JointCommand) {
        let mode = cmd.mode();
        if self.braked {
            return;
        }
        self.refused = !cmd.is_finite() || mode.is_err();
        if self.refused {
            self.verdict.refused_commands += 1;
            return;
        }
        self.tau_cmd = cmd.tau;
        self.spindle
            .command(mode.unwrap_or(SpindleMode::Off), cmd.spindle_setpoint);
    }

    /// Brakes for the next step and every step after it: joint damping torques
    /// `-BRAKE_DAMPING * qd` (on top of the URDF's), no commanded torque, spindle off. The
    /// robot side's safe stop when its controller went silent; it lasts until the end of the
    /// episode.
    pub fn brake(&mut self) {
        if !self.braked {
            self.arm.add_damping(&mut self.phys, BRAKE_DAMPING);
            self.braked = true;
        }
        self.refused = false;
        self.tau_cmd = [0.0; NUM_JOINTS];
        self.spindle.command(SpindleMode::Off, 0.0);
    }

    /// True once [`World::brake`] was called.
    pub fn is_braked(&self) -> bool {
        self.braked
    }

    /// The socket frame (tip, axis, x axis) and the tip velocity.
    fn socket_frame(&self) -> (SocketFrame, DPose3) {
        let flange = self.arm.flange_pose(&self.phys);
        let tip = flange * self.tool.tip_in_flange();
        let velocity = self
            .phys
            .bodies
            .get(self.arm.tool_body())
            .map_or(DVec3::ZERO, |rb| {
                rb.velocity_at_point(tip.translation.as_vec3()).as_dvec3()
            });
        (
            SocketFrame {
                tip: tip.translation,
                axis: tip.rotation * DVec3::Z,
                x_axis: tip.rotation * DVec3::X,
                tip_velocity: velocity,
                spindle_angle: self.spindle.angle,
            },
            flange,
        )
    }

    /// Advances the world by one tick (1 ms).
    pub fn step(&mut self) {
        let (q, qd) = self.arm.joint_state(&self.phys);
        self.saturated = false;
        for i in 0..NUM_JOINTS {
            let (tau, sat) = self.arm.drive(i).deliver(self.tau_cmd[i], qd[i]);
            self.tau_applied[i] = tau;
            self.saturated |= sat;
            if self.tau_cmd[i].abs() > self.arm.drive(i).effort {
                self.verdict.joint_torque_limit_ticks[i] += 1;
            }
        }

        // Socket and bolts.
        let (frame, _) = self.socket_frame();
        let motor = self.spindle.motor(&self.tool, DT);
        self.verdict.peak_fastening_torque_nm = self.verdict.peak_fastening_torque_nm.max(motor);
        let mut force = DVec3::ZERO;
        let mut locked = false;
        let mut friction = 0.0;
        for bolt in &mut self.bolts {
            // Only bolts within reach of the socket can interact.
            if (bolt.head_top() - frame.tip).length_squared() > 0.05 * 0.05 && !bolt.is_engaged() {
                continue;
            }
            let load = bolt.interact(&frame, &self.tool, motor);
            force += load.force;
            match load.rotor {
                RotorLoad::Locked => locked = true,
                RotorLoad::Friction(f) => friction += f,
                RotorLoad::Free => {}
            }
        }
        let rotor = if locked {
            RotorLoad::Locked
        } else if friction > 0.0 {
            RotorLoad::Friction(friction)
        } else {
            RotorLoad::Free
        };
        let turned = self.spindle.integrate(&self.tool, rotor, DT);
        for (bolt, &body) in self.bolts.iter_mut().zip(&self.bolt_bodies) {
            if bolt.is_engaged() {
                bolt.turn(turned);
                let (c, r) = bolt.body_pose();
                if let Some(rb) = self.phys.bodies.get_mut(body) {
                    rb.set_next_kinematic_position(Pose::from_parts(c.as_vec3(), r.as_quat()));
                }
            }
        }

        // Forces on the arm.
        self.arm.reset_forces(&mut self.phys);
        self.arm
            .apply_joint_torques(&mut self.phys, &self.tau_applied);
        if let Some(rb) = self.phys.bodies.get_mut(self.arm.tool_body()) {
            rb.add_force_at_point(force.as_vec3(), frame.tip.as_vec3(), true);
            rb.add_torque((-self.spindle.motor_torque * frame.axis).as_vec3(), true);
        }
        self.socket_force = (force, frame.tip);

        self.phys.step();
        self.tick += 1;

        self.update_verdict(&q, &qd);
        self.update_measurement();
    }

    fn update_verdict(&mut self, q_before: &[f64; NUM_JOINTS], _qd_before: &[f64; NUM_JOINTS]) {
        let (q, qd) = self.arm.joint_state(&self.phys);
        let _ = q_before;
        let v = &mut self.verdict;
        v.ticks = self.tick;
        for i in 0..NUM_JOINTS {
            let (lo, hi) = self.arm.limits(i);
            if q[i] <= lo + 1e-3 || q[i] >= hi - 1e-3 {
                v.joint_position_limit_ticks[i] += 1;
            }
            if qd[i].abs() > self.arm.drive(i).velocity {
                v.joint_velocity_limit_ticks[i] += 1;
            }
        }
        let (mut arm_touch, mut tool_touch) = (false, false);
        for pair in self
            .phys
            .narrow_phase
            .contact_pairs_with(self.pack_collider)
        {
            if !pair.has_any_active_contact() {
                continue;
            }
            let other = if pair.collider1 == self.pack_collider {
                pair.collider2
            } else {
                pair.collider1
            };
            match self
                .phys
                .colliders
                .get(other)
                .and_then(|c| Part::from_user_data(c.user_data))
            {
                Some(Part::ArmLink(_)) => arm_touch = true,
                Some(p) if p.is_tool() => tool_touch = true,
                _ => {}
            }
        }
        v.arm_pack_contact_ticks += arm_touch as u64;
        self.arm_touching_pack = arm_touch;
        v.tool_pack_contact_ticks += tool_touch as u64;
        v.arm_pack_collision |= arm_touch;
        v.insert_limit_exceeded = v.peak_fastening_torque_nm > INSERT_LIMIT_NM;
        v.joint_limit_exceeded = (0..NUM_JOINTS).any(|i| {
            v.joint_position_limit_ticks[i]
                + v.joint_velocity_limit_ticks[i]
                + v.joint_torque_limit_ticks[i]
                > 0
        });
    }

    /// The flange wrench the sensor feels: what the tool exerts on the flange, flange frame.
    /// Sum of the external forces on the tool (rapier contacts on its colliders, normal part;
    /// the socket-bolt force), the motor reaction, and the tool's weight minus its inertial
    /// force. Not gravity-compensated, as a raw sensor is not.
    fn flange_wrench(&mut self) -> [f64; 6] {
        let flange = self.arm.flange_pose(&self.phys);
        let o = flange.translation;
        let mut f = DVec3::ZERO;
        let mut t = DVec3::ZERO;
        let (sf, sp) = self.socket_force;
        f += sf;
        t += (sp - o).cross(sf);
        let axis = flange.rotation * DVec3::Z;
        t += -self.spindle.motor_torque * axis;
        let inv_dt = 1.0 / DT;
        for &tc in &self.tool_colliders {
            for pair in self.phys.narrow_phase.contact_pairs_with(tc) {
                let Some(rigid) = pair.rigid() else { continue };
                let sign = if pair.collider1 == tc { -1.0 } else { 1.0 };
                let Some(c1) = self.phys.colliders.get(pair.collider1) else {
                    continue;
                };
                let pose1 = crate::camera::collider_pose(c1, &self.phys.bodies);
                for m in rigid.solver_manifolds() {
                    let n = m.data.normal.as_dvec3();
                    for pt in &m.points {
                        let imp = pt.data.impulse as f64;
                        if imp == 0.0 {
                            continue;
                        }
                        let fc = sign * imp * inv_dt * n;
                        let at = (pose1 * pt.local_p1).as_dvec3();
                        f += fc;
                        t += (at - o).cross(fc);
                    }
                }
            }
        }
        // Weight and inertia of the housing.
        let payload = self.tool.payload();
        let com = flange.transform_point(payload.com);
        let v = self
            .phys
            .bodies
            .get(self.arm.tool_body())
            .map_or(DVec3::ZERO, |rb| {
                rb.velocity_at_point(com.as_vec3()).as_dvec3()
            });
        let a = (v - self.tool_com_velocity) * inv_dt;
        self.tool_com_velocity = v;
        let g = self.phys.gravity.as_dvec3();
        let fi = payload.mass * (g - a);
        f += fi;
        t += (com - o).cross(fi);
        let inv = flange.rotation.inverse();
        let (fl, tl) = (inv * f, inv * t);
        [fl.x, fl.y, fl.z, tl.x, tl.y, tl.z]
    }

    fn update_measurement(&mut self) {
        let (q, qd) = self.arm.joint_state(&self.phys);
        let mut wrench = self.flange_wrench();
        let noise = self.scenario.noise;
        let mut tau = self.tau_applied;
        let mut spindle_torque = self.spindle.motor_torque;
        if noise.ft_force_std_n > 0.0 || noise.ft_torque_std_nm > 0.0 {
            for (i, w) in wrench.iter_mut().enumerate() {
                let s = if i < 3 {
                    noise.ft_force_std_n
                } else {
                    noise.ft_torque_std_nm
                };
                *w = self.rng_sensor.normal(*w, s);
            }
        }
        if noise.joint_torque_std_nm > 0.0 {
            for t in &mut tau {
                *t = self.rng_sensor.normal(*t, noise.joint_torque_std_nm);
            }
        }
        if noise.spindle_torque_std_nm > 0.0 {
            spindle_torque = self
                .rng_sensor
                .normal(spindle_torque, noise.spindle_torque_std_nm);
        }
        let mut s = RobotState::at_rest(self.tick, q);
        s.qd = qd;
        s.tau_measured = tau;
        s.flange_wrench = wrench;
        s.spindle_angle = self.spindle.angle;
        s.spindle_velocity = self.spindle.velocity;
        s.spindle_torque = spindle_torque;
        if self.saturated {
            s.status |= robot_status::TORQUE_SATURATED;
        }
        if self.refused {
            s.status |= robot_status::COMMAND_REFUSED;
        }
        if self.braked {
            s.status |= robot_status::BRAKED;
        }
        self.measured = s;
    }

    /// What the robot's sensors read now, stamped with `tick`.
    pub fn measure(&self, tick: u64) -> RobotState {
        let mut s = self.measured;
        s.header.tick = tick;
        s
    }

    /// Renders `camera` as it sees the world now into `frame` (no allocation), with the
    /// scenario's noise. Frame tick is the world's tick.
    pub fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) {
        let (cam, rng) = match camera {
            CameraId::Wrist => {
                let link = self
                    .phys
                    .bodies
                    .get(self.arm.tool_body())
                    .map_or(DPose3::IDENTITY, |rb| DPose3::from(*rb.position()));
                self.caster.render(
                    &self.wrist,
                    link * self.wrist_mount,
                    &self.phys.colliders,
                    &self.phys.bodies,
                    |_| false,
                    frame,
                );
                (&self.wrist, &mut self.rng_wrist)
            }
            CameraId::Global => {
                self.caster.render_over(
                    &self.global,
                    self.global_pose,
                    &self.phys.colliders,
                    &self.phys.bodies,
                    |_| false,
                    &self.global_backdrop,
                    frame,
                );
                (&self.global, &mut self.rng_global)
            }
        };
        frame.header.tick = self.tick;
        let n = (cam.spec.width * cam.spec.height) as usize;
        self.scenario.noise.apply_depth(&mut frame.depth[..n], rng);
    }

    /// Ground truth now (allocates: evaluation only).
    pub fn truth(&self) -> GroundTruth {
        let (frame, flange) = self.socket_frame();
        let tip = flange * self.tool.tip_in_flange();
        let _ = frame;
        let mut contacts = Vec::new();
        for pair in self.phys.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let part = |h| {
                self.phys
                    .colliders
                    .get(h)
                    .and_then(|c: &Collider| Part::from_user_data(c.user_data))
            };
            if let (Some(a), Some(b)) = (part(pair.collider1), part(pair.collider2)) {
                contacts.push(ContactTruth {
                    a: a.min(b),
                    b: a.max(b),
                });
            }
        }
        contacts.sort();
        contacts.dedup();
        GroundTruth {
            tick: self.tick,
            bolts: self
                .bolts
                .iter()
                .map(|b| BoltTruth {
                    phase: b.phase,
                    contact: b.contact,
                    head_top: b.head_top().to_array(),
                    angle: b.angle,
                    rise: b.rise,
                    break_loose_nm: b.break_loose_nm,
                    camouts: b.camouts,
                })
                .collect(),
            obstacles: self
                .obstacles
                .iter()
                .map(|(kind, h)| ObstacleTruth {
                    kind: *kind,
                    pose: self
                        .phys
                        .bodies
                        .get(*h)
                        .map_or(WirePose::IDENTITY, |rb| wire_pose((*rb.position()).into())),
                })
                .collect(),
            flange: wire_pose(flange),
            socket_tip: wire_pose(tip),
            target_bolt: self.scenario.pack.target_bolt,
            coarse_target: self.coarse_target.to_array(),
            contacts,
        }
    }

    /// Ground truth now as a fixed-size message, written into `out` without allocating, so
    /// the server can publish it on `truth/state` from its loop (evaluation only).
    pub fn truth_sample(&self, out: &mut GroundTruthSample) {
        out.header.tick = self.tick;
        out.tool_tip = wire_pose(self.socket_tip_pose());
        let target = self.scenario.pack.target_bolt;
        out.target_bolt = target as u32;
        if let Some(b) = self.bolts.get(target) {
            out.target_state = match b.phase {
                BoltPhase::Seated => BoltState::Seated,
                BoltPhase::Loose => BoltState::Loose,
                BoltPhase::Out => BoltState::Out,
            }
            .to_raw();
            out.target_rise = b.rise;
            // The angle grows in the fastening sense; turns count loosening.
            out.target_turns = (self.target_angle0 - b.angle) / std::f64::consts::TAU;
        }
        out.bolt_count = self.bolts.len() as u32;
        out.bolts_out = self
            .bolts
            .iter()
            .take(TRUTH_MAX_BOLTS)
            .enumerate()
            .filter(|(_, b)| b.phase == BoltPhase::Out)
            .fold(0, |bits, (i, _)| bits | (1 << i));
        out.obstacle_count = self.obstacles.len() as u32;
        out.obstacles = [[0.0; 3]; TRUTH_MAX_OBSTACLES];
        for (slot, (_, h)) in out.obstacles.iter_mut().zip(&self.obstacles) {
            if let Some(rb) = self.phys.bodies.get(*h) {
                *slot = DPose3::from(*rb.position()).translation.to_array();
            }
        }
        out.arm_pack_contact = u32::from(self.arm_touching_pack);
    }

    /// The verdict of the episode so far.
    pub fn verdict(&self) -> Verdict {
        let mut v = self.verdict.clone();
        v.bolts_out = self
            .bolts
            .iter()
            .enumerate()
            .filter(|(_, b)| b.phase == BoltPhase::Out)
            .map(|(i, _)| i)
            .collect();
        v.target_out = v.bolts_out.contains(&self.scenario.pack.target_bolt);
        v.camouts = self.bolts.iter().map(|b| b.camouts).sum();
        v
    }

    /// Torques holding the arm against gravity now (see [`Arm::gravity_torques`]): for
    /// controller stubs in tests and benchmarks, not part of the robot interface.
    pub fn gravity_torques(&self) -> [f64; NUM_JOINTS] {
        self.arm.gravity_torques(&self.phys)
    }

    /// Holds the arm at `q` for one step: gravity compensation plus a stiff PD, applied
    /// and stepped. For scenes set up in tests, data sets and examples, not a controller.
    pub fn hold_at(&mut self, q: &[f64; NUM_JOINTS]) {
        let s = self.measure(self.tick());
        let g = self.gravity_torques();
        let mut cmd = JointCommand::zero(self.tick());
        for i in 0..NUM_JOINTS {
            cmd.tau[i] = g[i] + 300.0 * (q[i] - s.q[i]) - 20.0 * s.qd[i];
        }
        self.apply(&cmd);
        self.step();
    }

    /// The bolts (evaluation and tests).
    pub fn bolts(&self) -> &[Bolt] {
        &self.bolts
    }

    /// Mutable bolts, for tests that script a bolt's state.
    pub fn bolts_mut(&mut self) -> &mut [Bolt] {
        &mut self.bolts
    }

    /// The physics world, read-only (evaluation and tests).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.phys
    }

    /// The socket tip pose in the world (evaluation and tests).
    pub fn socket_tip_pose(&self) -> DPose3 {
        self.arm.flange_pose(&self.phys) * self.tool.tip_in_flange()
    }

    /// For each obstacle, whether it was placed on a bolt head: such a one is not at rest
    /// before the first steps (it tilts or slides off); all others are.
    pub fn obstacles_placed_on_heads(&self) -> &[bool] {
        &self.obstacles_on_head
    }

    /// Body handles of the obstacles.
    pub fn obstacle_bodies(&self) -> impl Iterator<Item = RigidBodyHandle> + '_ {
        self.obstacles.iter().map(|(_, h)| *h)
    }
}
