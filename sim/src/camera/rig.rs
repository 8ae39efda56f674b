//! The world's two cameras as one part: the wrist camera on the tool, the global camera fixed
//! above the pack with its backdrop, the caster and the depth noise with its streams.
//!
//! The world renders through it in lock-step, on its one thread. In real time a copy of it
//! renders on the robot side's render thread over a copy of the colliders and bodies
//! (`crate::realtime`): the same code over the same poses, so the frames are the same bits.

use glamx::DPose3;
use rapier3d::prelude::*;
use shared_types::{ArmId, CameraId, DepthFrame};

use super::{Backdrop, DepthCamera, RayCaster};
use crate::noise::NoiseSpec;
use crate::rng::Rng;

/// Both cameras, their mounts and what a render reuses.
#[derive(Debug, Clone)]
pub struct CameraRig {
    pub(crate) wrist: DepthCamera,
    pub(crate) global: DepthCamera,
    /// Wrist optical frame in the frame of the tool body.
    pub(crate) wrist_mount: DPose3,
    pub(crate) global_pose: DPose3,
    /// What the global camera sees of the fixed colliders (floor, pack, arm base): it never
    /// moves, so only the moving colliders are cast at each render.
    pub(crate) global_backdrop: Backdrop,
    pub(crate) caster: RayCaster,
    pub(crate) rng_wrist: Rng,
    pub(crate) rng_global: Rng,
    pub(crate) noise: NoiseSpec,
    /// The body the wrist camera is mounted on.
    pub(crate) tool_body: RigidBodyHandle,
    /// The arm every frame names.
    pub(crate) arm_id: ArmId,
}

impl CameraRig {
    /// Renders `camera` as it sees `colliders` on `bodies` into `frame` (no allocation), with
    /// the depth noise of its stream, stamped `tick`.
    pub fn render(
        &mut self,
        camera: CameraId,
        colliders: &ColliderSet,
        bodies: &RigidBodySet,
        tick: u64,
        frame: &mut DepthFrame,
    ) {
        frame.arm = self.arm_id;
        let (cam, rng) = match camera {
            CameraId::Wrist => {
                let link = bodies
                    .get(self.tool_body)
                    .map_or(DPose3::IDENTITY, |rb| DPose3::from(*rb.position()));
                self.caster.render(
                    &self.wrist,
                    link * self.wrist_mount,
                    colliders,
                    bodies,
                    |_| false,
                    frame,
                );
                (&self.wrist, &mut self.rng_wrist)
            }
            CameraId::Global => {
                self.caster.render_over(
                    &self.global,
                    self.global_pose,
                    colliders,
                    bodies,
                    |_| false,
                    &self.global_backdrop,
                    frame,
                );
                (&self.global, &mut self.rng_global)
            }
        };
        frame.header.tick = tick;
        let n = (cam.spec.width * cam.spec.height) as usize;
        self.noise.apply_depth(&mut frame.depth[..n], rng);
    }
}
