//! The sensors: what the robot measures after each step (joints, flange F/T, spindle, status
//! bits, with the scenario's noise) and what the cameras see.

use glamx::DVec3;
use rapier3d::prelude::*;
use shared_types::{CameraId, DepthFrame, RobotState, robot_status};

use super::{DT, World};
use crate::nutrunner::ToolGeometry as _;

impl World {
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

    /// Reads the sensors into the measurement [`World::measure`] returns, with the
    /// scenario's noise.
    pub(super) fn update_measurement(&mut self) {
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
        s.arm = self.arm_id;
        s
    }

    /// Renders `camera` as it sees the world now into `frame` (no allocation), with the
    /// scenario's noise. Frame tick is the world's tick.
    pub fn render(&mut self, camera: CameraId, frame: &mut DepthFrame) {
        self.cameras.render(
            camera,
            &self.phys.colliders,
            &self.phys.bodies,
            self.tick,
            frame,
        );
    }
}
