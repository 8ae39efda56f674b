//! Looking at an episode in Foxglove: the episode as an MCAP file (`disasm export REC
//! --mcap FILE`, `disasm run --mcap FILE`) and, live, over Foxglove's WebSocket protocol
//! (`disasm run --foxglove`). Both write the same channels from the same code
//! ([`mcap_channels`]); docs/observing.md walks a user through them.
//!
//! Observing is a sink: nothing here is on a 1 kHz path, and no process of the set ever
//! waits for it.

pub mod arm_frames;
pub mod episode_setup;
pub mod foxglove_convert;
pub mod live_view;
pub mod mcap_channels;
pub mod mcap_export;
pub mod mcap_run;
pub mod scene_entities;
