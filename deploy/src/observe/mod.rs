//! Looking at a run. In Foxglove: the episode as an MCAP file (`disasm export REC --mcap
//! FILE`, `disasm run --mcap FILE`) and, live, over Foxglove's WebSocket protocol (`disasm
//! run --foxglove`), both writing the same channels from the same code ([`mcap_channels`];
//! docs/observing.md). In Perfetto: the processes' span rings merged into one trace
//! (`disasm run --trace`, [`chrome_trace`], `disasm trace-summary`; docs/tracing.md). And
//! the episode's charts (`disasm run --plots`, [`episode_plots`]).
//!
//! Observing is a sink: nothing here is on a 1 kHz path, and no process of the set ever
//! waits for it.

pub mod arm_frames;
pub mod chrome_trace;
pub mod episode_plots;
pub mod episode_setup;
pub mod foxglove_convert;
pub mod live_view;
pub mod mcap_channels;
pub mod mcap_export;
pub mod mcap_run;
pub mod scene_entities;
pub mod trace_run;
pub mod trace_summary;

/// The nice value of the threads that observe (the live view and its server, the MCAP
/// writer of `run --mcap`; Linux threads inherit it): on a machine the set shares, the
/// set's processes come first.
const OBSERVER_NICE: libc::c_int = 10;

/// Lowers the calling thread's scheduling priority to [`OBSERVER_NICE`]; a refusal only
/// means `who` competes at normal priority, so it is logged, not fatal.
pub(crate) fn lower_priority(who: &str) {
    // SAFETY: gettid and setpriority take no pointers; PRIO_PROCESS with a thread id sets
    // that thread's nice value on Linux.
    let r = unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, OBSERVER_NICE)
    };
    if r != 0 {
        tracing::warn!(
            "{who} runs at normal priority: setpriority: {}",
            std::io::Error::last_os_error()
        );
    }
}
