//! The perception process: a `PredicateBelief` for every wrist depth frame.
//!
//! [`geometry`] turns the wrist depth image into the bolt head's offset from the tool axis
//! and the obstacles around it, by plain image processing; [`frame_loop`] puts them into the
//! belief of every frame. The neural predicates (`target_aim`, `target_clear`) plug in there
//! too; until a model is loaded they are [`geometric_predicates`]: probabilities from that
//! geometry and its uncertainty, flagged as such.

pub mod depth_stats;
pub mod frame_loop;
pub mod geometric_predicates;
pub mod geometry;
