//! A URDF written the ROS way (meshes, <transmission>, <gazebo>, <ros2_control>, extra fixed
//! frames, rotated joint frames, a link split by a fixed joint, elements in another order)
//! loads without any change and is the same robot as assets/xmate7.urdf.

mod common;

use common::{SeededJoints, ros_path, sample_configurations, xmate};
use robot_model::RobotModel;

fn ros(tip: Option<&str>) -> RobotModel {
    RobotModel::load(ros_path(), tip).expect("tests/data/xmate7_ros.urdf loads")
}

#[test]
fn ros_variant_loads_with_its_extra_elements() {
    let text = std::fs::read_to_string(ros_path()).expect("test file readable");
    for tag in [
        "<mesh ",
        "<transmission",
        "<gazebo",
        "<ros2_control",
        "<safety_controller",
        "xacro:",
    ] {
        assert!(text.contains(tag), "test file should contain {tag}");
    }
    let model = ros(None);
    assert_eq!(model.base_link(), "world");
    assert_eq!(model.tip_link(), "link7");
    assert_eq!(model.joint_names(), xmate(None).joint_names());
    assert!(model.locked_joints().is_empty());
    assert_eq!(model.limits(), xmate(None).limits());
}

/// Same tip, flange and camera poses, Jacobians, gravity, RNEA and mass matrix for every tip
/// choice, although the files express them in different frames.
#[test]
fn ros_variant_is_the_same_robot() {
    let mut rng = SeededJoints::new(3);
    for tip in [None, Some("flange"), Some("tool_tip"), Some("wrist_camera")] {
        let clean = xmate(tip);
        let foreign = ros(tip);
        assert!((clean.moving_mass() - foreign.moving_mass()).abs() < 1e-12);
        for q in sample_configurations(&clean, 20) {
            let (pc, pf) = (clean.link_poses(&q), foreign.link_poses(&q));
            let pose_err = (pc.tip.to_homogeneous() - pf.tip.to_homogeneous())
                .abs()
                .max();
            assert!(
                pose_err < 1e-12,
                "tip {tip:?} q {q:?}: pose error {pose_err:e}"
            );
            let jac_err = (clean.jacobian(&pc) - foreign.jacobian(&pf)).abs().max();
            assert!(jac_err < 1e-12, "tip {tip:?}: Jacobian error {jac_err:e}");
            let g_err = (clean.gravity_torques(&pc) - foreign.gravity_torques(&pf))
                .abs()
                .max();
            assert!(g_err < 1e-9, "tip {tip:?}: gravity error {g_err:e}");
            let (qd, qdd) = (rng.joints(2.0), rng.joints(4.0));
            let tau_err = (clean.inverse_dynamics(&pc, &qd, &qdd)
                - foreign.inverse_dynamics(&pf, &qd, &qdd))
            .abs()
            .max();
            assert!(tau_err < 1e-9, "tip {tip:?}: RNEA error {tau_err:e}");
            let m_err = (clean.mass_matrix(&pc) - foreign.mass_matrix(&pf))
                .abs()
                .max();
            assert!(m_err < 1e-9, "tip {tip:?}: mass matrix error {m_err:e}");
        }
    }
}

/// Extra frames of the ROS file resolve to the right places.
#[test]
fn ros_frames_resolve() {
    let model = ros(Some("flange"));
    let q = sample_configurations(&model, 3)[2];
    let poses = model.link_poses(&q);
    let at = |name: &str| {
        let id = model
            .frame_id(name)
            .unwrap_or_else(|| panic!("{name} is a frame"));
        model.frame_pose(&poses, id).expect("own frame id")
    };
    // tool0 coincides with the flange; the ROS `base` frame is the base turned by pi about z.
    assert!(
        (at("tool0").to_homogeneous() - poses.tip.to_homogeneous())
            .abs()
            .max()
            < 1e-15
    );
    let base = at("base");
    assert!((base.rotation.angle() - std::f64::consts::PI).abs() < 1e-12);
    // The optical frame of the camera is the flange's axes pitched 38 degrees about flange y
    // (towards the tool axis), 80 mm off the axis and 210 mm down it.
    let cam = at("wrist_camera");
    let pitched = poses.tip.rotation
        * nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::y_axis(),
            -38f64.to_radians(),
        );
    assert!(
        (cam.rotation.to_rotation_matrix().matrix() - pitched.to_rotation_matrix().matrix())
            .abs()
            .max()
            < 1e-12
    );
    let lens = poses
        .tip
        .inverse_transform_point(&cam.translation.vector.into());
    assert!((lens.coords - nalgebra::Vector3::new(0.08, 0.0, 0.21)).norm() < 1e-12);
    assert!(model.frame_id("no_such_link").is_none());
}
