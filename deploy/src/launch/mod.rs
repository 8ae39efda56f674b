//! The launcher: which processes make up a set (launch files, the shipped ones built in),
//! where their binaries are, starting and supervising them, recording an episode, and what
//! a run did. Nothing here knows about experiments; `crate::experiments` builds on it.

pub mod binaries;
pub mod launch_file;
pub mod launch_option;
pub mod preflight;
pub mod record;
pub mod run_command;
pub mod shipped;
pub mod summary;
pub mod supervisor;
