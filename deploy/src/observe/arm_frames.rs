//! The arm's transform tree: every link of the composed URDF (arm and tool) as a child of
//! its URDF parent, posed by forward kinematics of the recorded joint positions.
//!
//! The poses come from `robot_model`'s forward kinematics in f64, the controller's own
//! model, so a viewer that draws the URDF on these frames draws the arm where the joint
//! positions put it. The root is the URDF's root link, the base: the simulator's world
//! frame is the arm's base frame.

use anyhow::{Context, Result};
use nalgebra::Isometry3;
use robot_model::{ArmDescription, FrameId, RobotModel};

/// One edge of the tree: a link and the link it hangs from.
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    child: String,
    parent_id: FrameId,
    child_id: FrameId,
}

/// The tree of one arm, built once; [`ArmFrames::transforms`] poses it for a joint vector.
pub struct ArmFrames {
    model: RobotModel,
    edges: Vec<Edge>,
    joint_names: Vec<String>,
    /// The URDF of the arm with its tool, as text.
    pub urdf: String,
}

/// A parent-to-child transform of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkTransform<'a> {
    /// The parent link.
    pub parent: &'a str,
    /// The child link.
    pub child: &'a str,
    /// The child's frame in the parent's.
    pub pose: Isometry3<f64>,
}

impl ArmFrames {
    /// The tree of `arm`: one edge per URDF joint whose links both lie on the tree.
    pub fn new(arm: &ArmDescription) -> Result<Self> {
        let model = RobotModel::from_arm(arm, None)
            .with_context(|| format!("the arm {}", arm.summary()))?;
        let mut edges = Vec::new();
        for joint in &arm.robot.joints {
            let (parent, child) = (&joint.parent.link, &joint.child.link);
            if let (Some(parent_id), Some(child_id)) =
                (model.frame_id(parent), model.frame_id(child))
            {
                edges.push(Edge {
                    parent: parent.clone(),
                    child: child.clone(),
                    parent_id,
                    child_id,
                });
            }
        }
        let urdf = arm
            .to_urdf_string()
            .with_context(|| format!("writing the URDF of {}", arm.summary()))?;
        let joint_names = model.joint_names()[..model.dof()].to_vec();
        Ok(Self {
            model,
            edges,
            joint_names,
            urdf,
        })
    }

    /// The root of the tree (the base link).
    pub fn root(&self) -> &str {
        self.model.base_link()
    }

    /// The actuated joints' names, in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Every link's transform from its parent at joint positions `q`.
    pub fn transforms(&self, q: &[f64; shared_types::NUM_JOINTS]) -> Vec<LinkTransform<'_>> {
        let joints = robot_model::JointVector::from_column_slice(q);
        let poses = self.model.link_poses(&joints);
        let pose_of = |id| {
            self.model
                .frame_pose(&poses, id)
                .unwrap_or_else(Isometry3::identity)
        };
        self.edges
            .iter()
            .map(|e| LinkTransform {
                parent: &e.parent,
                child: &e.child,
                pose: pose_of(e.parent_id).inverse() * pose_of(e.child_id),
            })
            .collect()
    }

    /// The pose of `link` in the base frame at `q` (`None`: no such link).
    pub fn link_in_base(
        &self,
        link: &str,
        q: &[f64; shared_types::NUM_JOINTS],
    ) -> Option<Isometry3<f64>> {
        let id = self.model.frame_id(link)?;
        let poses = self
            .model
            .link_poses(&robot_model::JointVector::from_column_slice(q));
        self.model.frame_pose(&poses, id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tree_is_rooted_at_the_base_and_composes_to_the_tip() {
        let arm = robot_model::ArmSource::builtin().compose().unwrap();
        let frames = ArmFrames::new(&arm).unwrap();
        let q = [0.1, -0.4, 0.2, -1.2, 0.3, 0.9, -0.5];
        let tf = frames.transforms(&q);
        let children: Vec<&str> = tf.iter().map(|t| t.child).collect();
        assert!(!children.contains(&frames.root()));
        assert!(children.contains(&robot_model::tool::TOOL_TIP_LINK));
        // Walk from the tip up to the root, composing.
        let mut link = robot_model::tool::TOOL_TIP_LINK;
        let mut pose = Isometry3::identity();
        while link != frames.root() {
            let t = tf.iter().find(|t| t.child == link).unwrap();
            pose = t.pose * pose;
            link = t.parent;
        }
        let tip = frames
            .link_in_base(robot_model::tool::TOOL_TIP_LINK, &q)
            .unwrap();
        assert!((pose.translation.vector - tip.translation.vector).norm() < 1e-12);
        assert_eq!(frames.joint_names().len(), 7);
        assert!(frames.urdf.contains("<robot"));
    }
}
