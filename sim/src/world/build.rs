//! Assembly: the world of a scenario and a seed, built once before the first tick.
//!
//! Floor and pack, the arm and its tool's colliders, the bolts (kinematic bodies, asleep until
//! a socket turns them), the drawn obstacles resting on the pack top, and the cameras with the
//! global camera's backdrop. The seed's draws come from [`Scenario::draw`]; the noise streams
//! are seeded here.

use std::path::PathBuf;

use glamx::{DPose3, DQuat, DVec3};
use rapier3d::prelude::*;
use shared_types::{CameraId, NUM_JOINTS, RobotState};

use super::{DT, World};
use crate::arm::{Arm, ArmBuildError};
use crate::bolt::Bolt;
use crate::camera::{CameraRig, DepthCamera, RayCaster};
use crate::nutrunner::Spindle;
use crate::nutrunner::ToolGeometry as _;
use crate::obstacles;
use crate::parts::Part;
use crate::rng::{Rng, Stream};
use crate::scenario::Scenario;
use crate::truth::Verdict;
use crate::urdf_load::{ArmModel, UrdfLoadError};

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
    /// The arm cannot start the scenario: the start pose or a bolt is out of its reach.
    #[error("{path}: {source}")]
    Start {
        /// The scenario file.
        path: PathBuf,
        /// Why (boxed: it carries the inverse kinematics' last word).
        source: Box<super::StartError>,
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

/// Camera looking straight down: camera z = world -z, x = world x, y = world -y.
fn looking_down(position: DVec3) -> DPose3 {
    DPose3::from_parts(position, DQuat::from_rotation_x(std::f64::consts::PI))
}

impl World {
    /// Builds the world of `scenario` for `seed`.
    pub fn from_scenario(scenario: &Scenario, seed: u64) -> Result<Self, WorldBuildError> {
        let model = ArmModel::from_source(scenario.arm_source())?;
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
        // The world frame is the arm's base frame (see `ArmSpec`).
        let base = DPose3::IDENTITY;
        let start_error = |source| WorldBuildError::Start {
            path: scenario.source.clone(),
            source: Box::new(source),
        };
        let q0 = super::start_posture(scenario, model).map_err(start_error)?;
        let arm = Arm::build(
            model,
            base,
            &q0,
            &tool.payload(),
            &scenario.arm.armature_kgm2,
            &mut phys,
        )
        .map_err(|source| WorldBuildError::Arm {
            path: scenario.source.clone(),
            source,
        })?;
        let kinematics = model.kinematics.clone();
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
        let seated: Vec<Bolt> = draw
            .bolts
            .iter()
            .map(|d| Bolt::seated(spec, d.seat, DVec3::Z, d.angle, d.break_loose_nm))
            .collect();
        super::check_reach(
            scenario,
            model,
            base,
            &q0,
            seated.iter().map(Bolt::head_top),
        )
        .map_err(start_error)?;
        for (i, bolt) in seated.into_iter().enumerate() {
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

        let tool_body = arm.tool_body();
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
            cameras: CameraRig {
                wrist: DepthCamera::new(CameraId::Wrist, wspec),
                global,
                wrist_mount,
                global_pose,
                global_backdrop,
                caster,
                rng_wrist: Rng::new(seed, Stream::WristNoise),
                rng_global: Rng::new(seed, Stream::GlobalNoise),
                noise: scenario.noise,
                tool_body,
                arm_id: model.id,
            },
            rng_sensor: Rng::new(seed, Stream::SensorNoise),
            coarse_target: draw.coarse_target,
            coarse_bolts: draw.coarse_bolts.clone(),
            tick: 0,
            start_q: q0,
            arm_id: model.id,
            tau_cmd: [0.0; NUM_JOINTS],
            tau_applied: [0.0; NUM_JOINTS],
            saturated: false,
            refused: false,
            braked: false,
            arm_touching_pack: false,
            target_angle0: 0.0,
            tool_com_velocity: DVec3::ZERO,
            socket_force: (DVec3::ZERO, DVec3::ZERO),
            measured: RobotState::at_rest(0, q0),
            verdict: Verdict::default(),
        };
        world.target_angle0 = world
            .bolts
            .get(world.scenario.pack.target_bolt)
            .map_or(0.0, |b| b.angle);
        world.update_measurement();
        Ok(world)
    }
}
