//! The 3D scene of an episode as Foxglove entities: the pack, each bolt three times (the
//! coarse pose the task gave, the survey's estimate, the truth), the obstacles as they
//! really lie, and the boxes perception saw around the target.
//!
//! Entity ids: `pack`, `bolt/<i>/coarse`, `bolt/<i>/survey`, `bolt/<i>/truth`,
//! `obstacle/<i>/truth` on `/scene`; `perceived/<j>` on `/perception/obstacles` (each
//! belief replaces the boxes of the one before).

use foxglove::messages::{
    CubePrimitive, CylinderPrimitive, SceneEntity, SceneEntityDeletion, SceneUpdate,
    SpherePrimitive, scene_entity_deletion,
};
use shared_types::{CoarseBolts, GroundTruthSample, PredicateBelief, TaskSpec};

use crate::observe::episode_setup::EpisodeSetup;
use crate::observe::foxglove_convert::{at, rgba, stamp, vector, wire_pose};

/// One obstacle as the simulator built it.
#[derive(Debug, Clone)]
struct Obstacle {
    pose: shared_types::Pose,
    size: [f64; 3],
}

/// What is known of the scene so far.
pub struct Scene {
    root: String,
    pack_centre: [f64; 3],
    pack_size: [f64; 3],
    head: [f64; 2],
    bolts_truth: Vec<[f64; 3]>,
    target: usize,
    target_rise: f64,
    bolts_out: u32,
    obstacles: Vec<Obstacle>,
    coarse: Vec<shared_types::Pose>,
    survey: Vec<[f64; 3]>,
}

impl Scene {
    /// The scene at the start of the episode of `setup`, in frame `root` (the base, which
    /// is the simulator's world).
    pub fn new(setup: &EpisodeSetup, root: &str) -> Self {
        let s = &setup.scene;
        Self {
            root: root.to_owned(),
            pack_centre: s.pack_centre,
            pack_size: s.pack_size,
            head: s.head,
            bolts_truth: s.bolts.clone(),
            target: s.target_bolt,
            target_rise: 0.0,
            bolts_out: 0,
            obstacles: s
                .obstacles
                .iter()
                .map(|o| Obstacle {
                    pose: o.pose,
                    size: o.size,
                })
                .collect(),
            coarse: Vec::new(),
            survey: Vec::new(),
        }
    }

    fn entity(&self, tick: u64, id: String) -> SceneEntity {
        SceneEntity {
            timestamp: Some(stamp(tick)),
            frame_id: self.root.clone(),
            id,
            lifetime: None,
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }

    /// A bolt head (a cylinder of the head's size) whose top face is at `top`.
    fn head(
        &self,
        tick: u64,
        id: String,
        top: [f64; 3],
        color: foxglove::messages::Color,
    ) -> SceneEntity {
        let [af, h] = self.head;
        let mut e = self.entity(tick, id);
        e.cylinders.push(CylinderPrimitive {
            pose: Some(at([top[0], top[1], top[2] - 0.5 * h])),
            size: Some(vector([af, af, h])),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(color),
        });
        e
    }

    /// The true bolts and obstacles as they are now.
    fn truth_entities(&self, tick: u64) -> Vec<SceneEntity> {
        let mut out = Vec::new();
        for (i, top) in self.bolts_truth.iter().enumerate() {
            let mut top = *top;
            if i == self.target {
                top[2] += self.target_rise;
            }
            let out_of_thread = i < 32 && self.bolts_out & (1 << i) != 0;
            let color = if out_of_thread {
                rgba(0.2, 0.9, 0.2, 1.0)
            } else {
                rgba(0.75, 0.75, 0.8, 1.0)
            };
            out.push(self.head(tick, format!("bolt/{i}/truth"), top, color));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let mut e = self.entity(tick, format!("obstacle/{i}/truth"));
            e.cubes.push(CubePrimitive {
                pose: Some(wire_pose(&o.pose)),
                size: Some(vector(o.size)),
                color: Some(rgba(0.6, 0.4, 0.2, 1.0)),
            });
            out.push(e);
        }
        out
    }

    /// Every entity known at `tick`.
    pub fn full(&self, tick: u64) -> SceneUpdate {
        let mut pack = self.entity(tick, "pack".to_owned());
        pack.cubes.push(CubePrimitive {
            pose: Some(at(self.pack_centre)),
            size: Some(vector(self.pack_size)),
            color: Some(rgba(0.3, 0.35, 0.4, 1.0)),
        });
        let mut entities = vec![pack];
        for (i, p) in self.coarse.iter().enumerate() {
            entities.push(self.head(
                tick,
                format!("bolt/{i}/coarse"),
                p.position,
                rgba(0.2, 0.4, 1.0, 0.35),
            ));
        }
        for (i, p) in self.survey.iter().enumerate() {
            let mut e = self.entity(tick, format!("bolt/{i}/survey"));
            e.spheres.push(SpherePrimitive {
                pose: Some(at(*p)),
                size: Some(vector([0.004; 3])),
                color: Some(rgba(1.0, 0.6, 0.0, 0.9)),
            });
            entities.push(e);
        }
        entities.extend(self.truth_entities(tick));
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// The true bolts and obstacles at `tick`.
    pub fn truth_update(&self, tick: u64) -> SceneUpdate {
        SceneUpdate {
            deletions: Vec::new(),
            entities: self.truth_entities(tick),
        }
    }

    /// The task's coarse bolt poses.
    pub fn set_task(&mut self, t: &TaskSpec) {
        let n = (t.bolt_count as usize).min(t.bolts.len());
        self.coarse = t.bolts[..n].to_vec();
    }

    /// A survey's bolt heads.
    pub fn set_survey(&mut self, c: &CoarseBolts) {
        let n = (c.bolt_count as usize).min(c.bolts.len());
        self.survey = c.bolts[..n].iter().map(|b| b.position).collect();
    }

    /// A truth sample; true when the scene changed.
    pub fn set_truth(&mut self, g: &GroundTruthSample) -> bool {
        let mut changed = g.target_rise != self.target_rise || g.bolts_out != self.bolts_out;
        self.target_rise = g.target_rise;
        self.bolts_out = g.bolts_out;
        let n = (g.obstacle_count as usize).min(g.obstacles.len());
        for (o, p) in self.obstacles.iter_mut().zip(&g.obstacles[..n]) {
            if o.pose.position != *p {
                o.pose.position = *p;
                changed = true;
            }
        }
        changed
    }

    /// Perception's obstacle boxes of belief `b`, in the socket tip's frame (perception's
    /// tool frame), replacing those of the belief before.
    pub fn perceived(&self, tick: u64, b: &PredicateBelief) -> SceneUpdate {
        let n = (b.num_obstacles as usize).min(b.obstacles.len());
        let entities = b.obstacles[..n]
            .iter()
            .enumerate()
            .map(|(j, o)| {
                let mut e = self.entity(tick, format!("perceived/{j}"));
                e.frame_id = robot_model::tool::TOOL_TIP_LINK.to_owned();
                let h = o.half_extent;
                e.cubes.push(CubePrimitive {
                    pose: Some(at(o.position)),
                    size: Some(vector([2.0 * h[0], 2.0 * h[1], 2.0 * h[2]])),
                    color: Some(rgba(1.0, 0.1, 0.1, 0.5)),
                });
                e
            })
            .collect();
        SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: Some(stamp(tick)),
                r#type: scene_entity_deletion::Type::All as i32,
                id: String::new(),
            }],
            entities,
        }
    }
}
