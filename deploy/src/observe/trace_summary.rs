//! `disasm trace-summary FILE`: the slowest ticks of a trace with their phases, and every
//! hop's latency from its flows, for a person who wants the answer before opening a viewer.
//!
//! Reads the Chrome trace-event JSON that `disasm run --trace` writes (complete events
//! `ph: "X"` with a `tick` argument, `process_name`/`thread_name` metadata, flows `s`/`f`).
//! A tick is a span named `tick`; its phases are the spans of the same thread and tick that
//! lie inside it. Ticks are ranked by their busy time: the whole tick less a follower's
//! wait for its input (`wait state`, `wait frame`), which is idle time between ticks rather
//! than lateness; the robot side's waits for its peers do count, since they hold its clock.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// The options of `disasm trace-summary`.
#[derive(Debug, clap::Args)]
pub struct TraceSummaryArgs {
    /// The trace, as written by `disasm run --trace FILE`.
    pub file: PathBuf,
    /// How many of the slowest ticks to list.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Only the ticks of this process (sim, rt_controller, perception, planner).
    #[arg(long)]
    pub process: Option<String>,
}

/// One span read back from a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceSpan {
    /// Its phase's name.
    pub name: String,
    /// The tick it belongs to.
    pub tick: u64,
    /// Start, microseconds.
    pub ts_us: f64,
    /// Duration, microseconds.
    pub dur_us: f64,
}

/// One thread's spans.
#[derive(Debug, Clone, Default)]
pub struct TraceThread {
    /// The process's name.
    pub process: String,
    /// The thread's name.
    pub thread: String,
    /// Its spans, by start (the longer first at equal starts).
    pub spans: Vec<TraceSpan>,
}

/// One hop's flow: its name, tick and latency.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceFlow {
    /// The hop's name, e.g. `state->controller`.
    pub name: String,
    /// The tick of the message (from the flow's end).
    pub tick: u64,
    /// From the sender's stamp to the receiver's take, microseconds.
    pub latency_us: f64,
}

/// A trace read back: its threads and flows.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Every thread with spans, keyed by (pid, tid).
    pub threads: BTreeMap<(u64, u64), TraceThread>,
    /// Every flow with both ends.
    pub flows: Vec<TraceFlow>,
    /// Records the processes dropped (rings full), from the trace's `disasm` object.
    pub dropped: u64,
}

fn field<'a>(e: &'a Value, key: &str, at: usize) -> Result<&'a Value> {
    e.get(key)
        .with_context(|| format!("traceEvents[{at}] has no '{key}'"))
}

fn number(e: &Value, key: &str, at: usize) -> Result<f64> {
    field(e, key, at)?
        .as_f64()
        .with_context(|| format!("traceEvents[{at}].{key} is not a number"))
}

fn id(e: &Value, key: &str, at: usize) -> Result<u64> {
    field(e, key, at)?
        .as_u64()
        .with_context(|| format!("traceEvents[{at}].{key} is not a whole number"))
}

impl Trace {
    /// Reads the trace in `path`; the error names the file and the event.
    pub fn read(path: &Path) -> Result<Self> {
        let f = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let v: Value = serde_json::from_reader(std::io::BufReader::new(f))
            .with_context(|| format!("{}: not JSON", path.display()))?;
        Self::from_json(&v).with_context(|| format!("{}", path.display()))
    }

    /// The trace of a parsed Chrome trace-event document.
    pub fn from_json(v: &Value) -> Result<Self> {
        let Some(events) = v.get("traceEvents").and_then(Value::as_array) else {
            bail!("no 'traceEvents' array: not a Chrome trace-event file");
        };
        let mut processes: HashMap<u64, String> = HashMap::new();
        let mut thread_names: HashMap<(u64, u64), String> = HashMap::new();
        let mut spans: BTreeMap<(u64, u64), Vec<TraceSpan>> = BTreeMap::new();
        let mut starts: HashMap<u64, f64> = HashMap::new();
        let mut ends: Vec<(u64, String, u64, f64)> = Vec::new();
        for (at, e) in events.iter().enumerate() {
            let ph = field(e, "ph", at)?.as_str().unwrap_or("");
            let name = || -> Result<String> {
                Ok(field(e, "name", at)?
                    .as_str()
                    .with_context(|| format!("traceEvents[{at}].name is not text"))?
                    .to_owned())
            };
            match ph {
                "M" => {
                    let what = name()?;
                    let label = e
                        .pointer("/args/name")
                        .and_then(Value::as_str)
                        .map(str::to_owned);
                    if let Some(label) = label {
                        let pid = id(e, "pid", at)?;
                        if what == "process_name" {
                            processes.insert(pid, label);
                        } else if what == "thread_name" {
                            thread_names.insert((pid, id(e, "tid", at)?), label);
                        }
                    }
                }
                "X" => {
                    let key = (id(e, "pid", at)?, id(e, "tid", at)?);
                    let tick = e.pointer("/args/tick").and_then(Value::as_u64).unwrap_or(0);
                    spans.entry(key).or_default().push(TraceSpan {
                        name: name()?,
                        tick,
                        ts_us: number(e, "ts", at)?,
                        dur_us: number(e, "dur", at)?,
                    });
                }
                "s" => {
                    starts.insert(id(e, "id", at)?, number(e, "ts", at)?);
                }
                "f" => {
                    let tick = e.pointer("/args/tick").and_then(Value::as_u64).unwrap_or(0);
                    ends.push((id(e, "id", at)?, name()?, tick, number(e, "ts", at)?));
                }
                _ => {}
            }
        }
        let threads = spans
            .into_iter()
            .map(|(key, mut spans)| {
                spans.sort_by(|a, b| {
                    a.ts_us
                        .total_cmp(&b.ts_us)
                        .then(b.dur_us.total_cmp(&a.dur_us))
                });
                let thread = TraceThread {
                    process: processes
                        .get(&key.0)
                        .cloned()
                        .unwrap_or_else(|| format!("pid {}", key.0)),
                    thread: thread_names
                        .get(&key)
                        .cloned()
                        .unwrap_or_else(|| format!("tid {}", key.1)),
                    spans,
                };
                (key, thread)
            })
            .collect();
        let flows = ends
            .into_iter()
            .filter_map(|(fid, name, tick, ts)| {
                starts.get(&fid).map(|s| TraceFlow {
                    name,
                    tick,
                    latency_us: ts - s,
                })
            })
            .collect();
        let dropped = v
            .pointer("/disasm/dropped")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        Ok(Self {
            threads,
            flows,
            dropped,
        })
    }

    /// Every tick span with the phases inside it, of every thread.
    pub fn ticks(&self) -> Vec<TickPhases<'_>> {
        let mut out = Vec::new();
        for t in self.threads.values() {
            let mut open: Option<TickPhases<'_>> = None;
            for s in &t.spans {
                if s.name == "tick" {
                    out.extend(open.take());
                    open = Some(TickPhases {
                        thread: t,
                        tick: s,
                        phases: Vec::new(),
                    });
                } else if let Some(o) = open.as_mut()
                    && o.tick.tick == s.tick
                    && s.ts_us >= o.tick.ts_us
                    && s.ts_us + s.dur_us <= o.tick.ts_us + o.tick.dur_us + 1e-3
                {
                    o.phases.push(s);
                }
            }
            out.extend(open);
        }
        out
    }
}

/// A tick and its phases, on one thread.
#[derive(Debug, Clone)]
pub struct TickPhases<'a> {
    /// The thread it ran on.
    pub thread: &'a TraceThread,
    /// The tick's own span.
    pub tick: &'a TraceSpan,
    /// The spans inside it, by start.
    pub phases: Vec<&'a TraceSpan>,
}

/// Phases in which a follower waits for its next input: idle, not late.
const IDLE_PHASES: [&str; 2] = ["wait state", "wait frame"];

impl TickPhases<'_> {
    /// The tick's time less its idle phases, microseconds.
    pub fn busy_us(&self) -> f64 {
        let idle: f64 = self
            .phases
            .iter()
            .filter(|p| IDLE_PHASES.contains(&p.name.as_str()))
            .map(|p| p.dur_us)
            .sum();
        (self.tick.dur_us - idle).max(0.0)
    }
}

/// Percentile `q` (0..=1) of sorted values, nearest rank.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

/// Latency of each hop from its flows: name, count, p50, p99, max (microseconds).
pub fn hop_latencies(trace: &Trace) -> Vec<(String, usize, f64, f64, f64)> {
    let mut by: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for f in &trace.flows {
        by.entry(&f.name).or_default().push(f.latency_us);
    }
    by.into_iter()
        .map(|(name, mut v)| {
            v.sort_by(f64::total_cmp);
            let max = v.last().copied().unwrap_or(0.0);
            (
                name.to_owned(),
                v.len(),
                percentile(&v, 0.5),
                percentile(&v, 0.99),
                max,
            )
        })
        .collect()
}

/// The summary as text: the slowest `top` ticks (of `process`, if given) and the hops.
pub fn render(trace: &Trace, top: usize, process: Option<&str>) -> String {
    let mut ticks: Vec<TickPhases<'_>> = trace
        .ticks()
        .into_iter()
        .filter(|t| process.is_none_or(|p| t.thread.process == p))
        .collect();
    let total = ticks.len();
    ticks.sort_by(|a, b| b.busy_us().total_cmp(&a.busy_us()));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "slowest {} of {total} ticks{}, by busy time",
        top.min(total),
        process.map_or(String::new(), |p| format!(" of {p}"))
    );
    let _ = writeln!(
        out,
        "{:<14} {:<13} {:>7} {:>9} {:>9}  phases (ms)",
        "process", "thread", "tick", "busy ms", "all ms"
    );
    for t in ticks.iter().take(top) {
        let phases: Vec<String> = t
            .phases
            .iter()
            .map(|p| format!("{} {:.3}", p.name, p.dur_us / 1000.0))
            .collect();
        let _ = writeln!(
            out,
            "{:<14} {:<13} {:>7} {:>9.3} {:>9.3}  {}",
            t.thread.process,
            t.thread.thread,
            t.tick.tick,
            t.busy_us() / 1000.0,
            t.tick.dur_us / 1000.0,
            phases.join(", ")
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<20} {:>7} {:>10} {:>10} {:>10}",
        "hop (us)", "count", "p50", "p99", "max"
    );
    for (name, n, p50, p99, max) in hop_latencies(trace) {
        let _ = writeln!(out, "{name:<20} {n:>7} {p50:>10.1} {p99:>10.1} {max:>10.1}");
    }
    if trace.dropped > 0 {
        let _ = writeln!(
            out,
            "\n{} spans or hops were dropped by full rings (raise --trace-capacity)",
            trace.dropped
        );
    }
    out
}

/// `disasm trace-summary`.
pub fn command(args: &TraceSummaryArgs) -> Result<()> {
    let trace = Trace::read(&args.file)?;
    print!("{}", render(&trace, args.top, args.process.as_deref()));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Value {
        serde_json::json!({"traceEvents": [
            {"ph":"M","name":"process_name","pid":1,"tid":0,"args":{"name":"sim"}},
            {"ph":"M","name":"thread_name","pid":1,"tid":2,"args":{"name":"lock-step"}},
            {"ph":"X","name":"tick","pid":1,"tid":2,"ts":0.0,"dur":10.0,"args":{"tick":0}},
            {"ph":"X","name":"wait command","pid":1,"tid":2,"ts":1.0,"dur":8.0,"args":{"tick":0}},
            {"ph":"X","name":"tick","pid":1,"tid":2,"ts":10.0,"dur":3000.0,"args":{"tick":1}},
            {"ph":"X","name":"wait planner","pid":1,"tid":2,"ts":11.0,"dur":2900.0,"args":{"tick":1}},
            {"ph":"s","name":"command->sim","id":7,"pid":1,"tid":2,"ts":2.0},
            {"ph":"f","bp":"e","name":"command->sim","id":7,"pid":1,"tid":2,"ts":9.0,"args":{"tick":0}}
        ]})
    }

    #[test]
    fn the_slowest_tick_comes_first_with_its_phases() {
        let trace = Trace::from_json(&doc()).unwrap();
        let text = render(&trace, 1, None);
        let line = text.lines().nth(2).unwrap();
        assert!(line.starts_with("sim"), "{text}");
        assert!(line.contains("wait planner 2.900"), "{text}");
        assert!(
            !text.contains("wait command 0.008"),
            "only the slowest: {text}"
        );
        assert_eq!(hop_latencies(&trace)[0].1, 1);
        assert!((trace.flows[0].latency_us - 7.0).abs() < 1e-9);
    }

    #[test]
    fn a_file_that_is_not_a_trace_is_refused_by_what_is_missing() {
        let e = Trace::from_json(&serde_json::json!({"events": []})).unwrap_err();
        assert!(e.to_string().contains("traceEvents"), "{e}");
        let e = Trace::from_json(&serde_json::json!({"traceEvents": [{"ph":"X","name":"tick"}]}))
            .unwrap_err();
        assert!(e.to_string().contains("traceEvents[0]"), "{e}");
    }
}
