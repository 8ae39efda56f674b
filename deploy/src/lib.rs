//! The `disasm` binary's library: the launcher and the experiments run with it.
//!
//! - [`launch`]: launch files (the shipped ones built in), finding the process binaries,
//!   starting, supervising and stopping the set, recording an episode, and what a run did
//!   (`disasm run`, `disasm check`).
//! - [`experiments`]: built on the launcher: the paper's Figure 6 trials with their journal,
//!   report and charts (`disasm trials`, `disasm figure6`), replaying a recording
//!   (`disasm replay`), and the IPC benchmark (`disasm bench ipc`).
//!
//! - [`observe`]: looking at a run: the episode for Foxglove, as an MCAP file or live
//!   (`disasm export`, `disasm run --mcap`, `disasm run --foxglove`), its merged trace
//!   (`disasm run --trace`, `disasm trace-summary`) and its charts (`disasm run --plots`).
//!
//! `launch` uses nothing of `experiments`.

pub mod experiments;
pub mod launch;
pub mod observe;
