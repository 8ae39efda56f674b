//! The `disasm` launcher: starts the process set from a launch file, supervises it, stops it
//! cleanly, and reports what each process did and how long every hop took.

pub mod bench_ipc;
pub mod figure6;
pub mod launch_file;
pub mod plot;
pub mod replay;
pub mod summary;
pub mod supervisor;
pub mod trials;
pub mod trials_journal;
