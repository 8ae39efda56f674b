//! Looking at an episode after it ran: its trace for Perfetto, the trace's summary, and
//! charts of the episode.

pub mod chrome_trace;
pub mod episode_plots;
pub mod trace_run;
pub mod trace_summary;
