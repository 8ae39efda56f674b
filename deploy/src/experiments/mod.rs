//! The experiments built on the launcher: the paper's Figure 6 (`disasm trials`, `disasm
//! figure6`: many episodes per point, kept on disk as they finish, summed up in a report and
//! charts, cut into parts for a cluster and merged again), replaying a recorded episode (`disasm replay`), the IPC benchmark
//! (`disasm bench ipc`), the real-time check against cyclictest (`disasm rt-check`), and the
//! fault campaign (`disasm chaos`).

pub mod bench_episode;
pub mod bench_ipc;
pub mod chaos;
pub mod figure6;
pub mod merge;
pub mod plot;
pub mod replay;
pub mod rt_check;
pub mod run_identity;
pub mod shard;
pub mod trial_row;
pub mod trials;
pub mod trials_command;
pub mod trials_csv;
pub mod trials_journal;
pub mod trials_report;
