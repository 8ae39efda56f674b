pub mod chrome_trace;
pub mod episode_plots;
pub mod trace_run;
pub mod trace_summary;
