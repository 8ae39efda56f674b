//! Task-space impedance control with gravity compensation and a null-space posture term.
//!
//! `tau = J^T (K e + Ki int(e) - D (v - v_ref) + f_ff) + g(q) + N (Kn (q_n - q) - Dn qd)`: a
//! spring-damper pulls the tool frame to its target pose, bounded integrals of the position
//! and of the tilt error remove what the model does not know (above all the joints' Coulomb
//! friction: without the tilt integral the 80 Nm/rad rotational spring stops up to 2.4 deg
//! off the bolt axis at some poses, where the spring's torque no longer overcomes the
//! joints' stiction, and the wrist camera then sees the head 1.5 mm off the tool axis after
//! every Mate), gravity is compensated from the model, and the one
//! redundant degree of freedom of the 7-DOF arm is kept near a posture through the null-space
//! projector `N = I - J^T (J J^T)^-1 J`, so it never fights the task. Stiffness is what a
//! contact task needs: compliant enough to touch a bolt head without hurting anyone, stiff
//! enough to hold the socket within a millimetre. Fixed-size, allocation-free.
//!
//! The translational gains are per axis of the *target* frame (the tool frame where it should
//! be), so a primitive can be stiff along the tool axis and soft across it (Disassemble's
//! feed) or the other way round (Insert's force-limited descent), and `f_ff` adds a force
//! feed-forward along any direction.

use nalgebra::{Isometry3, SMatrix, UnitQuaternion, Vector3, Vector6};

use robot_model::{JointVector, LinkPoses, RobotModel};

/// Gains of the law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceGains {
    /// Translational stiffness along the target frame's x, y, z axes, N/m.
    pub k_pos: [f64; 3],
    /// Translational damping along the same axes, N s/m.
    pub d_pos: [f64; 3],
    /// Integral gain on the position error along the same axes, N/(m s); zero on an axis
    /// that is force-controlled.
    pub ki_pos: [f64; 3],
    /// Largest force the integral may contribute per axis, N (anti-windup).
    pub integral_force_max: f64,
    /// Rotational stiffness about the target frame's x, y, z axes, Nm/rad.
    pub k_rot: [f64; 3],
    /// Rotational damping about the same axes, Nm s/rad. (At 1 kHz a damper `d` on an
    /// inertia `I` is stable only while `d * dt / I < 2`: about the tool axis only the last
    /// joint moves, its drive's rotor inertia included.)
    pub d_rot: [f64; 3],
    /// Integral gain on the orientation error about the same axes, Nm/(rad s). Zero freezes
    /// that axis' integral torque where it is (in contact it must not wind up, nor let go).
    pub ki_rot: [f64; 3],
    /// Largest torque the orientation integral may contribute per axis, Nm (anti-windup).
    pub integral_torque_max: f64,
    /// Null-space posture stiffness, Nm/rad.
    pub k_null: f64,
    /// Null-space damping, Nm s/rad.
    pub d_null: f64,
}

impl Default for ImpedanceGains {
    fn default() -> Self {
        Self {
            k_pos: [2000.0; 3],
            d_pos: [90.0; 3],
            ki_pos: [8000.0; 3],
            integral_force_max: 10.0,
            k_rot: [80.0; 3],
            d_rot: [6.0; 3],
            // Tilt only: about the tool axis the spindle's reaction torque comes and goes.
            ki_rot: [100.0, 100.0, 0.0],
            integral_torque_max: 8.0,
            k_null: 8.0,
            d_null: 1.5,
        }
    }
}

/// The target of one tick: tool pose and its velocity (linear, angular), base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskTarget {
    /// Where the tool frame should be.
    pub pose: Isometry3<f64>,
    /// How fast it should move there (feed-forward for the damper), m/s and rad/s.
    pub velocity: Vector6<f64>,
    /// Force the tool should exert beyond the spring, N, base frame (zero for pure motion).
    pub force: Vector3<f64>,
}

impl Default for TaskTarget {
    /// Standing still at the base origin.
    fn default() -> Self {
        Self::hold(Isometry3::identity())
    }
}

impl TaskTarget {
    /// Standing still at `pose`.
    pub fn hold(pose: Isometry3<f64>) -> Self {
        Self {
            pose,
            velocity: Vector6::zeros(),
            force: Vector3::zeros(),
        }
    }
}

/// The law with its gains, posture and integral state.
#[derive(Debug, Clone)]
pub struct CartesianImpedance {
    /// Gains.
    pub gains: ImpedanceGains,
    /// Posture the redundancy is pulled towards.
    pub posture: JointVector,
    /// Integral of the position error along the target frame's axes, m s.
    integral: Vector3<f64>,
    /// Torque of the orientation integral about the target frame's axes, Nm. Kept from goal
    /// to goal, so a new goal does not start by letting go of the torque that held the last
    /// one's tilt against the joints' friction; a safety stop or a failed goal clears it.
    integral_torque: Vector3<f64>,
}

/// Orientation error as a rotation vector: the axis-angle that turns `current` into `target`,
/// in base axes.
pub fn rotation_error(target: &UnitQuaternion<f64>, current: &UnitQuaternion<f64>) -> Vector3<f64> {
    (target * current.inverse()).scaled_axis()
}

impl CartesianImpedance {
    /// A law with `gains` holding the redundancy near `posture`, integral at zero.
    pub fn new(gains: ImpedanceGains, posture: JointVector) -> Self {
        Self {
            gains,
            posture,
            integral: Vector3::zeros(),
            integral_torque: Vector3::zeros(),
        }
    }

    /// Forgets the integrals (a new goal, or contact that must not be pushed against).
    pub fn reset_integral(&mut self) {
        self.integral = Vector3::zeros();
        self.integral_torque = Vector3::zeros();
    }

    /// Joint torques for `target`, given the model, this tick's poses and the joint state;
    /// `dt` is the tick length, s.
    pub fn torques(
        &mut self,
        model: &RobotModel,
        poses: &LinkPoses,
        q: &JointVector,
        qd: &JointVector,
        target: &TaskTarget,
        dt: f64,
    ) -> JointVector {
        let g = self.gains;
        let jac = model.jacobian(poses);
        let twist = jac * qd;
        let frame = target.pose.rotation;
        // Position error and velocity error in the target frame's axes.
        let e_pos = frame.inverse_transform_vector(
            &(target.pose.translation.vector - poses.tip.translation.vector),
        );
        let e_rot = rotation_error(&target.pose.rotation, &poses.tip.rotation);
        let v_err = twist - target.velocity;
        let v_lin = frame.inverse_transform_vector(&v_err.fixed_rows::<3>(0).into_owned());
        let mut f_local = Vector3::zeros();
        for i in 0..3 {
            if g.ki_pos[i] > 0.0 {
                let bound = g.integral_force_max / g.ki_pos[i];
                self.integral[i] = (self.integral[i] + e_pos[i] * dt).clamp(-bound, bound);
            } else {
                self.integral[i] = 0.0;
            }
            f_local[i] =
                g.k_pos[i] * e_pos[i] + g.ki_pos[i] * self.integral[i] - g.d_pos[i] * v_lin[i];
        }
        let force = frame * f_local + target.force;
        let e_rot = frame.inverse_transform_vector(&e_rot);
        let w_err = frame.inverse_transform_vector(&v_err.fixed_rows::<3>(3).into_owned());
        for i in 0..3 {
            self.integral_torque[i] = (self.integral_torque[i] + g.ki_rot[i] * e_rot[i] * dt)
                .clamp(-g.integral_torque_max, g.integral_torque_max);
        }
        let torque = frame
            * Vector3::from_fn(|i, _| {
                g.k_rot[i] * e_rot[i] + self.integral_torque[i] - g.d_rot[i] * w_err[i]
            });
        let mut wrench = Vector6::zeros();
        for i in 0..3 {
            wrench[i] = force[i];
            wrench[i + 3] = torque[i];
        }
        let task = jac.transpose() * wrench;
        let posture = (self.posture - q) * g.k_null - qd * g.d_null;
        let jjt = jac * jac.transpose();
        let null = match jjt.try_inverse() {
            Some(inv) => {
                let projector = SMatrix::<f64, 7, 7>::identity() - jac.transpose() * inv * jac;
                projector * posture
            }
            // At a singularity the projector is undefined: drop the posture term this tick.
            None => JointVector::zeros(),
        };
        task + model.gravity_torques(poses) + null
    }
}
