//! Forward kinematics and the Jacobian against central finite differences and known poses.

mod common;

use common::{max_abs, sample_configurations, unit, xmate};
use nalgebra::{Matrix3, Vector3};
use robot_model::JointVector;

const H: f64 = 1e-6;

/// Each Jacobian column equals the central difference of the tip motion: the position for the
/// linear rows, `vee(dR R^T)` for the angular rows.
#[test]
fn jacobian_matches_finite_differences_of_fk() {
    for tip in [None, Some("flange"), Some("tool_tip"), Some("wrist_camera")] {
        let model = xmate(tip);
        for q in sample_configurations(&model, 25) {
            let poses = model.link_poses(&q);
            let jac = model.jacobian(&poses);
            for i in 0..7 {
                let plus = model.tip_pose(&(q + unit(i) * H));
                let minus = model.tip_pose(&(q - unit(i) * H));
                let dp = (plus.translation.vector - minus.translation.vector) / (2.0 * H);
                let r_dot = (plus.rotation.to_rotation_matrix().into_inner()
                    - minus.rotation.to_rotation_matrix().into_inner())
                    / (2.0 * H);
                let w: Matrix3<f64> =
                    r_dot * poses.tip.rotation.to_rotation_matrix().matrix().transpose();
                let omega = Vector3::new(
                    w[(2, 1)] - w[(1, 2)],
                    w[(0, 2)] - w[(2, 0)],
                    w[(1, 0)] - w[(0, 1)],
                ) * 0.5;
                let err = max_abs((dp - jac.fixed_view::<3, 1>(0, i)).iter().copied()).max(
                    max_abs((omega - jac.fixed_view::<3, 1>(3, i)).iter().copied()),
                );
                assert!(err < 1e-6, "tip {tip:?} q {q:?} column {i}: error {err:e}");
            }
        }
    }
}

/// The frame Jacobian of the wrist camera equals the tip Jacobian of a model whose tip is the
/// camera.
#[test]
fn frame_jacobian_matches_tip_jacobian() {
    let flange_model = xmate(Some("flange"));
    let camera_model = xmate(Some("wrist_camera"));
    let camera = flange_model
        .frame_id("wrist_camera")
        .expect("camera frame exists");
    for q in sample_configurations(&flange_model, 10) {
        let poses = flange_model.link_poses(&q);
        let a = flange_model
            .frame_jacobian(&poses, camera)
            .expect("own frame id");
        let b = camera_model.jacobian(&camera_model.link_poses(&q));
        assert!((a - b).abs().max() < 1e-14);
        let pa = flange_model
            .frame_pose(&poses, camera)
            .expect("own frame id");
        let pb = camera_model.tip_pose(&q);
        assert!((pa.to_homogeneous() - pb.to_homogeneous()).abs().max() < 1e-14);
    }
}

/// Known poses of the hand-written arm: straight up at zero, horizontal with J2 at 90 deg.
#[test]
fn known_poses_of_the_xmate_layout() {
    let model = xmate(Some("tool_tip"));
    let up = model.tip_pose(&JointVector::zeros());
    // 0.2 base + 0.14 + 0.38 + 0.35 + 0.12 to the flange + 0.25 tool.
    assert!((up.translation.vector - Vector3::new(0.0, 0.0, 1.44)).norm() < 1e-12);
    assert!(up.rotation.angle() < 1e-12);

    let mut q = JointVector::zeros();
    q[1] = std::f64::consts::FRAC_PI_2;
    let horizontal = model.tip_pose(&q);
    assert!((horizontal.translation.vector - Vector3::new(1.1, 0.0, 0.34)).norm() < 1e-12);
    // The tool axis points along base +x.
    let tool_axis = horizontal.rotation * Vector3::z();
    assert!((tool_axis - Vector3::x()).norm() < 1e-12);

    // Camera: 80 mm beside the tool axis, 210 mm beyond the flange (40 mm short of the socket
    // tip), its optical axis pitched 38 degrees towards the tool axis.
    let cam_model = xmate(Some("wrist_camera"));
    let cam = cam_model.tip_pose(&JointVector::zeros());
    assert!((cam.translation.vector - Vector3::new(0.08, 0.0, 1.19 + 0.21)).norm() < 1e-12);
    let pitch = 38f64.to_radians();
    let optical = Vector3::new(-pitch.sin(), 0.0, pitch.cos());
    assert!((cam.rotation * Vector3::z() - optical).norm() < 1e-12);
}

/// The default tip is the child of the last movable joint; the bodies' frames are the joint
/// frames, and the last body frame equals the default tip frame.
#[test]
fn default_tip_and_link_frames() {
    let model = xmate(None);
    assert_eq!(model.tip_link(), "link7");
    assert_eq!(model.base_link(), "base_link");
    let names: Vec<&str> = model.joint_names().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"
        ]
    );
    for q in sample_configurations(&model, 5) {
        let poses = model.link_poses(&q);
        assert_eq!(poses.bodies[6], poses.tip);
        for (i, link) in [
            "link1", "link2", "link3", "link4", "link5", "link6", "link7",
        ]
        .iter()
        .enumerate()
        {
            let id = model.frame_id(link).expect("link is a frame");
            let pose = model.frame_pose(&poses, id).expect("own frame id");
            assert!(
                (pose.to_homogeneous() - poses.bodies[i].to_homogeneous())
                    .abs()
                    .max()
                    < 1e-15
            );
        }
        let base = model.frame_id("base_link").expect("base is a frame");
        assert_eq!(
            model.frame_pose(&poses, base),
            Some(nalgebra::Isometry3::identity())
        );
    }
}
