//! The perception process: a `PredicateBelief` for every wrist depth frame.
//!
//! [`geometry`] turns the wrist depth image into the bolt head's offset from the tool axis
//! and the obstacles around it, by plain image processing, for the primitives. [`neural`]
//! runs the neural predicates `target_aim` and `target_clear`, two small CNNs (tract-onnx;
//! trained by `perception/training/`) on the same image re-projected around the tool axis
//! ([`pillars`]). [`frame_loop`] puts both into the
//! belief of every frame, and answers the planner's surveys ([`survey`]) with the bolts the
//! global camera shows ([`global_bolts`]). [`geometric_predicates`] gives the predicates from that geometry
//! instead, the baseline `perception eval` ([`eval`]) scores the nets against.

pub mod bench;
pub mod dataset;
pub mod depth_stats;
pub mod eval;
pub mod frame_loop;
pub mod geometric_predicates;
pub mod geometry;
pub mod global_bolts;
pub mod neural;
pub mod pillars;
pub mod survey;
