//! Rigid-body dynamics: gravity, RNEA, the mass matrix and the Coriolis terms checked against
//! each other and against finite differences of the energies.

mod common;

use common::{SeededJoints, max_abs, ros_path, sample_configurations, unit, xmate};
use nalgebra::{Cholesky, Vector3};
use robot_model::{JointVector, MassMatrix, RobotModel};

const H: f64 = 1e-6;

fn models() -> Vec<RobotModel> {
    let mut out = vec![xmate(None), xmate(Some("tool_tip"))];
    out.push(RobotModel::load(ros_path(), Some("tool_tip")).expect("ROS variant loads"));
    // A tilted gravity (a wall-mounted base) exercises every axis.
    let mut tilted = xmate(Some("tool_tip"));
    tilted.set_gravity(Vector3::new(3.0, -2.0, -8.5));
    out.push(tilted);
    out
}

fn mass_matrix_at(model: &RobotModel, q: &JointVector) -> MassMatrix {
    model.mass_matrix(&model.link_poses(q))
}

/// g(q) is the gradient of the potential energy.
#[test]
fn gravity_is_gradient_of_potential_energy() {
    for model in models() {
        for q in sample_configurations(&model, 25) {
            let g = model.gravity_torques(&model.link_poses(&q));
            for i in 0..7 {
                let vp = model.potential_energy(&model.link_poses(&(q + unit(i) * H)));
                let vm = model.potential_energy(&model.link_poses(&(q - unit(i) * H)));
                let fd = (vp - vm) / (2.0 * H);
                assert!(
                    (fd - g[i]).abs() < 1e-6,
                    "q {q:?} joint {i}: fd {fd} vs g {}",
                    g[i]
                );
            }
        }
    }
}

/// RNEA at rest is exactly gravity (two independent implementations).
#[test]
fn rnea_at_rest_equals_gravity() {
    for model in models() {
        for q in sample_configurations(&model, 25) {
            let poses = model.link_poses(&q);
            let zero = JointVector::zeros();
            let tau = model.inverse_dynamics(&poses, &zero, &zero);
            let g = model.gravity_torques(&poses);
            assert!((tau - g).abs().max() < 1e-10, "q {q:?}: {tau:?} vs {g:?}");
        }
    }
}

/// M(q) is symmetric positive definite and its columns are RNEA(q, 0, e_i) - g(q).
#[test]
fn mass_matrix_is_spd_and_matches_rnea_columns() {
    for model in models() {
        for q in sample_configurations(&model, 25) {
            let poses = model.link_poses(&q);
            let m = model.mass_matrix(&poses);
            assert!((m - m.transpose()).abs().max() < 1e-14);
            assert!(
                Cholesky::new(m).is_some(),
                "M not positive definite at {q:?}"
            );
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0);
            let g = model.gravity_torques(&poses);
            let zero = JointVector::zeros();
            for i in 0..7 {
                let col = model.inverse_dynamics(&poses, &zero, &unit(i)) - g;
                let err = (col - m.column(i)).abs().max();
                assert!(err < 1e-10, "q {q:?} column {i}: error {err:e}");
            }
        }
    }
}

/// RNEA is linear in qdd with slope M: tau(q, qd, qdd) = tau(q, qd, 0) + M qdd.
#[test]
fn rnea_is_affine_in_acceleration() {
    let mut rng = SeededJoints::new(7);
    for model in models() {
        for q in sample_configurations(&model, 10) {
            let poses = model.link_poses(&q);
            let (qd, qdd) = (rng.joints(2.0), rng.joints(5.0));
            let full = model.inverse_dynamics(&poses, &qd, &qdd);
            let bias = model.inverse_dynamics(&poses, &qd, &JointVector::zeros());
            let m = model.mass_matrix(&poses);
            assert!((full - bias - m * qdd).abs().max() < 1e-10);
        }
    }
}

/// The velocity terms c(q, qd) = RNEA(q, qd, 0) - g(q) are those of the Lagrangian
/// T = qd^T M qd / 2: c = Mdot qd - dT/dq, with Mdot and dT/dq by central differences. As a
/// consequence qd^T c = qd^T Mdot qd / 2 (Mdot - 2C is skew-symmetric), checked too.
#[test]
fn coriolis_terms_match_kinetic_energy() {
    let mut rng = SeededJoints::new(11);
    for model in models() {
        for q in sample_configurations(&model, 15) {
            let qd = rng.joints(2.0);
            let poses = model.link_poses(&q);
            let zero = JointVector::zeros();
            let c = model.inverse_dynamics(&poses, &qd, &zero) - model.gravity_torques(&poses);
            let m_dot = (mass_matrix_at(&model, &(q + qd * H))
                - mass_matrix_at(&model, &(q - qd * H)))
                / (2.0 * H);
            let dt_dq = JointVector::from_fn(|i, _| {
                let tp = model.kinetic_energy(&model.link_poses(&(q + unit(i) * H)), &qd);
                let tm = model.kinetic_energy(&model.link_poses(&(q - unit(i) * H)), &qd);
                (tp - tm) / (2.0 * H)
            });
            let expected = m_dot * qd - dt_dq;
            let err = max_abs((c - expected).iter().copied());
            assert!(err < 1e-6, "q {q:?} qd {qd:?}: error {err:e}");
            let power = qd.dot(&c) - 0.5 * qd.dot(&(m_dot * qd));
            assert!(power.abs() < 1e-6, "qd^T (Mdot/2 - C) qd = {power:e}");
        }
    }
}

/// Energy balance along a short simulated motion: with tau = 0 and no gravity the kinetic
/// energy stays constant (checks RNEA and M together, through the forward dynamics they imply).
#[test]
fn free_motion_conserves_kinetic_energy() {
    let mut model = xmate(Some("tool_tip"));
    model.set_gravity(Vector3::zeros());
    let accel = |q: &JointVector, qd: &JointVector| {
        let poses = model.link_poses(q);
        let bias = model.inverse_dynamics(&poses, qd, &JointVector::zeros());
        let m = model.mass_matrix(&poses);
        Cholesky::new(m).expect("M is SPD").solve(&(-bias))
    };
    let mut q = JointVector::from([0.3, 0.8, -0.4, -1.2, 0.5, 0.9, 0.1]);
    let mut qd = JointVector::from([0.6, -0.4, 0.8, 0.5, -0.7, 0.9, 1.0]);
    let e0 = model.kinetic_energy(&model.link_poses(&q), &qd);
    let dt = 1e-4;
    for _ in 0..2000 {
        // Classic RK4 on (q, qd).
        let k1 = (qd, accel(&q, &qd));
        let k2 = (
            qd + k1.1 * (dt / 2.0),
            accel(&(q + k1.0 * (dt / 2.0)), &(qd + k1.1 * (dt / 2.0))),
        );
        let k3 = (
            qd + k2.1 * (dt / 2.0),
            accel(&(q + k2.0 * (dt / 2.0)), &(qd + k2.1 * (dt / 2.0))),
        );
        let k4 = (qd + k3.1 * dt, accel(&(q + k3.0 * dt), &(qd + k3.1 * dt)));
        q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (dt / 6.0);
        qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (dt / 6.0);
    }
    let e1 = model.kinetic_energy(&model.link_poses(&q), &qd);
    assert!(((e1 - e0) / e0).abs() < 1e-8, "kinetic energy {e0} -> {e1}");
}

/// Gravity scales with the gravity vector and vanishes without it; the default is -9.81 z.
#[test]
fn gravity_vector_is_configurable() {
    let mut model = xmate(Some("tool_tip"));
    assert_eq!(model.gravity(), Vector3::new(0.0, 0.0, -9.81));
    let q = JointVector::from([0.2, 1.0, 0.1, -0.8, 0.3, 0.6, 0.0]);
    let g1 = model.gravity_torques(&model.link_poses(&q));
    model.set_gravity(Vector3::new(0.0, 0.0, -19.62));
    let g2 = model.gravity_torques(&model.link_poses(&q));
    assert!((g2 - g1 * 2.0).abs().max() < 1e-12);
    model.set_gravity(Vector3::zeros());
    assert_eq!(
        model.gravity_torques(&model.link_poses(&q)),
        JointVector::zeros()
    );
}

/// Holding torque on J2 with the arm stretched out horizontally equals the static moment of
/// everything outboard about the J2 axis (a hand calculation from the URDF numbers).
#[test]
fn shoulder_torque_of_the_stretched_arm() {
    let model = xmate(Some("tool_tip"));
    let mut q = JointVector::zeros();
    q[1] = std::f64::consts::FRAC_PI_2;
    let g = model.gravity_torques(&model.link_poses(&q));
    // (mass, distance of its centre of mass from the J2 axis along the arm), from the URDF.
    let parts = [
        (3.5, 0.0597633),
        (3.0, 0.2 + 0.09),
        (2.7, 0.38 + 0.05241877256317689),
        (2.0, 0.56 + 0.085),
        (1.2, 0.73),
        (0.6, 0.79 + 0.03),
        (0.15, 0.85 + 0.005),
        (1.5, 0.85 + 0.0942271),
        // The camera body's centre, 12.5 mm behind the lens along its optical axis, which is
        // pitched 38 degrees from the tool axis.
        (0.072, 0.85 + 0.21 - 0.0125 * 38f64.to_radians().cos()),
    ];
    let moment: f64 = parts.iter().map(|(m, d)| m * d).sum::<f64>() * 9.81;
    // The camera sits about 88 mm off the axis, which turns into a vertical offset here: it adds
    // no moment about J2 in this pose. Positive q2 tips the arm towards +x, so gravity pulls
    // back.
    assert!(
        (g[1] + moment).abs() < 1e-9,
        "g2 = {} vs moment {moment}",
        g[1]
    );
    assert!(
        g[1].abs() < model.limits().effort[1],
        "J2 can hold the stretched arm"
    );
}

/// The Cartesian mass matrix inverts J M^-1 J^T and is symmetric positive definite away from
/// singularities.
#[test]
fn cartesian_mass_matrix_inverts_operational_inertia() {
    let model = xmate(Some("tool_tip"));
    for q in sample_configurations(&model, 10).into_iter().skip(1) {
        let poses = model.link_poses(&q);
        let m = model.mass_matrix(&poses);
        let j = model.jacobian(&poses);
        let lambda = model.cartesian_mass_matrix(&m, &j).expect("not singular");
        let inv = j * m.try_inverse().expect("M invertible") * j.transpose();
        assert!((lambda * inv - nalgebra::Matrix6::identity()).abs().max() < 1e-8);
        assert!((lambda - lambda.transpose()).abs().max() < 1e-8 * lambda.abs().max());
    }
}
