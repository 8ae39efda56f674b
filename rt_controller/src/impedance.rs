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
//! projector `N = I - J^T (J J^T)^-1 J`, so it never fights the task (near a singularity the
//! inverse is damped, `(J J^T + lambda^2 I)^-1`, with `lambda` zero away from one, so the
//! projector stays bounded where its numerical error would grow). Stiffness is what a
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

/// Where `J J^T` counts as near-singular: below this distance from singular (the reciprocal
/// of its inverse's Frobenius norm, m^2 on the linear rows) the inverse in the null-space
/// projector is damped. Away from it the damping is exactly zero, so the law is the undamped
/// one bit for bit: the reference episodes come no closer than 9.3e-3 (`disasm run
/// --scenario pack --seed 1`, 14 bolts) and 3.2e-2 (`--scenario inaccurate --seed 11`).
pub const SINGULAR_BELOW: f64 = 1e-3;

/// The damping added to `J J^T` at a singularity (`lambda^2`, in the units of `J J^T`: m^2
/// on the linear rows, 1 on the angular ones); it falls linearly to zero at
/// [`SINGULAR_BELOW`].
pub const DAMPING_AT_SINGULARITY: f64 = 1e-3;

/// How far `J J^T` is from singular: the reciprocal of its inverse's Frobenius norm, which
/// lies between its smallest eigenvalue divided by sqrt(6) and that eigenvalue (0 when it has
/// no inverse, or one that is not finite). Cheap: the inverse is needed anyway.
fn distance_from_singular(inverse: Option<&SMatrix<f64, 6, 6>>) -> f64 {
    match inverse.map(|inv| 1.0 / inv.norm()) {
        Some(d) if d.is_finite() => d,
        _ => 0.0,
    }
}

/// The inverse of `J J^T` the null-space projector uses: the plain one away from
/// singularities; near one, that of `J J^T + lambda^2 I` (damped least squares), whose
/// projector stays bounded where the plain inverse's numerical error grows without bound
/// (at a stretched elbow it made the posture term several times the posture spring).
fn task_space_inverse(jac: &SMatrix<f64, 6, 7>) -> Option<SMatrix<f64, 6, 6>> {
    let jjt = jac * jac.transpose();
    let inverse = jjt.try_inverse();
    let distance = distance_from_singular(inverse.as_ref());
    if distance >= SINGULAR_BELOW {
        return inverse;
    }
    let lambda2 = DAMPING_AT_SINGULARITY * (1.0 - distance / SINGULAR_BELOW);
    (jjt + SMatrix::<f64, 6, 6>::identity() * lambda2).try_inverse()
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
        let null = match task_space_inverse(&jac) {
            Some(inv) => {
                let projector = SMatrix::<f64, 7, 7>::identity() - jac.transpose() * inv * jac;
                projector * posture
            }
            // Not even the damped inverse exists (a NaN in the Jacobian): no posture term.
            None => JointVector::zeros(),
        };
        task + model.gravity_torques(poses) + null
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RobotModel {
        let arm = robot_model::ArmSource::builtin()
            .compose()
            .expect("the built-in arm composes");
        RobotModel::from_arm(&arm, Some("tool_tip")).expect("the arm loads")
    }

    /// The posture term the law adds at `q`, at rest on its target (no task wrench).
    fn null_space_torque(
        model: &RobotModel,
        q: &JointVector,
        posture: &JointVector,
    ) -> JointVector {
        let poses = model.link_poses(q);
        let mut law = CartesianImpedance::new(ImpedanceGains::default(), *posture);
        let target = TaskTarget::hold(poses.tip);
        let tau = law.torques(model, &poses, q, &JointVector::zeros(), &target, 1e-3);
        tau - model.gravity_torques(&poses)
    }

    #[test]
    fn at_a_stretched_elbow_the_posture_term_is_no_larger_than_the_posture_spring() {
        let model = model();
        let posture = JointVector::from([0.3, -0.2, 0.1, 0.4, -0.3, 0.2, 0.5]);
        // The elbow all but straight: the arm cannot move its tool along itself.
        for elbow in [0.0, 1e-12, 1e-8, 1e-5] {
            let q = JointVector::from([0.3, 0.5, 0.2, elbow, 0.1, 0.7, 0.0]);
            let spring = (posture - q) * ImpedanceGains::default().k_null;
            let null = null_space_torque(&model, &q, &posture);
            // A projector, damped or not, never lengthens what it projects.
            assert!(
                null.norm() <= spring.norm() * (1.0 + 1e-9),
                "elbow {elbow}: {:.3} Nm from a {:.3} Nm posture spring",
                null.norm(),
                spring.norm()
            );
        }
    }

    #[test]
    fn away_from_singularities_the_projector_uses_the_undamped_inverse_bit_for_bit() {
        let model = model();
        // The start of the `accurate` scenario, and a posture of the pack.
        for q in [
            [0.0, 0.5252, 0.0, 1.5316, 0.0, 1.0848, 0.0],
            [0.4, 0.3, -0.2, 1.1, 0.3, 1.4, -0.6],
        ] {
            let jac = model.jacobian(&model.link_poses(&JointVector::from(q)));
            let plain = (jac * jac.transpose()).try_inverse();
            let bits = |m: Option<SMatrix<f64, 6, 6>>| m.map(|m| m.map(f64::to_bits));
            assert!(plain.is_some(), "{q:?} is singular");
            assert_eq!(bits(task_space_inverse(&jac)), bits(plain), "{q:?}");
        }
    }
}
