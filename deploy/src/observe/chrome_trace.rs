//! One trace of the whole set from the processes' own trace files, in the Chrome
//! trace-event JSON that ui.perfetto.dev (and chrome://tracing) open.
//!
//! Every process is a track (`process_name` metadata, in the order of the set) and every
//! thread that recorded a track below it (`thread_name`). A span is a complete event
//! (`ph: "X"`) named for its phase, its category the phase kind (`tick`, `wait`, `compute`,
//! `publish`, `render`, `plan`), with the tick in its arguments; a tick's phases lie inside
//! its `tick` span, which the viewer draws as nesting. A hop is a flow: `ph: "s"` on the
//! sender's thread at the message's stamp, `ph: "f"` (`bp: "e"`, bound to the enclosing
//! span) on the receiver's thread when it took the message, so the arrow's length is the
//! hop's latency, from the same two readings as the latency histogram of its name.
//!
//! Timestamps are microseconds (three decimals: nanoseconds) from the earliest record, so
//! they stay exact in a double; the monotonic clock's origin is kept as `disasm.base_ns`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use services::trace::{Hop, Phase, ProcessTrace, ROBOT_SIDE, ThreadDump};

/// The processes that can be the robot side, i.e. [`Hop::sender`]'s `robot side`.
const ROBOT_SIDES: [&str; 2] = ["sim", "robot_driver"];

/// Order of the tracks in the viewer: the robot side, controller, perception, planner.
const TRACK_ORDER: [&str; 5] = [
    "sim",
    "robot_driver",
    "rt_controller",
    "perception",
    "planner",
];

/// What a merge wrote.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeStats {
    /// Processes in the trace.
    pub processes: usize,
    /// Spans written.
    pub spans: u64,
    /// Flows written (one per hop whose sender is in the trace).
    pub flows: u64,
    /// Hops left out because their sender process was not traced.
    pub flows_without_sender: u64,
    /// Spans and hops the processes' rings dropped when full.
    pub dropped: u64,
}

/// Reads every process trace file in `dir` (`*.trace.json`), in the order of the set.
pub fn read_parts(dir: &Path) -> Result<Vec<ProcessTrace>> {
    let mut parts = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    for entry in entries {
        let path = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        if path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".trace.json"))
        {
            // Read whole, then parsed: several times faster than parsing from a reader.
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let part: ProcessTrace = serde_json::from_slice(&bytes)
                .with_context(|| format!("{}: not a process trace", path.display()))?;
            parts.push(part);
        }
    }
    parts.sort_by_key(|p| track_rank(&p.process));
    Ok(parts)
}

fn track_rank(process: &str) -> (usize, String) {
    let rank = TRACK_ORDER
        .iter()
        .position(|p| *p == process)
        .unwrap_or(TRACK_ORDER.len());
    (rank, process.to_owned())
}

/// The start and end of every `tick` span of a thread, sorted: where a hop's stamp is
/// looked up to find the thread that sent it.
struct TickIndex {
    ticks: Vec<(u64, u64)>,
}

impl TickIndex {
    fn of(thread: &ThreadDump) -> Self {
        let mut ticks: Vec<(u64, u64)> = thread
            .spans
            .iter()
            .filter(|s| s.0 == Phase::Tick.name())
            .map(|s| (s.2, s.3))
            .collect();
        ticks.sort_unstable();
        Self { ticks }
    }

    fn contains(&self, ns: u64) -> bool {
        let i = self.ticks.partition_point(|t| t.0 <= ns);
        i > 0 && self.ticks[i - 1].1 >= ns
    }
}

/// Microseconds since `base` with three decimals, as JSON text.
fn us(ns: u64, base: u64) -> String {
    let d = ns.saturating_sub(base);
    format!("{}.{:03}", d / 1000, d % 1000)
}

/// Writes the merged trace of `parts` to `out`.
pub fn write(parts: &[ProcessTrace], out: &Path) -> Result<MergeStats> {
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let stats = write_to(parts, &mut w).with_context(|| format!("writing {}", out.display()))?;
    w.flush()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(stats)
}

/// [`write`] into any writer.
pub fn write_to(parts: &[ProcessTrace], w: &mut impl Write) -> Result<MergeStats> {
    let base = parts
        .iter()
        .flat_map(|p| &p.threads)
        .flat_map(|t| {
            t.spans
                .iter()
                .map(|s| s.2)
                .chain(t.hops.iter().map(|h| h.2.min(h.3)))
        })
        .min()
        .unwrap_or(0);
    let mut stats = MergeStats {
        processes: parts.len(),
        ..MergeStats::default()
    };
    let mut first = true;
    let mut event = |w: &mut dyn Write, text: String| -> std::io::Result<()> {
        if !first {
            w.write_all(b",\n")?;
        }
        first = false;
        w.write_all(text.as_bytes())
    };
    w.write_all(b"{\"traceEvents\":[\n")?;
    for (rank, p) in parts.iter().enumerate() {
        let name = serde_json::to_string(&p.process)?;
        event(
            w,
            format!(
                r#"{{"ph":"M","name":"process_name","pid":{},"tid":0,"args":{{"name":{name}}}}}"#,
                p.pid
            ),
        )?;
        event(
            w,
            format!(
                r#"{{"ph":"M","name":"process_sort_index","pid":{},"tid":0,"args":{{"sort_index":{rank}}}}}"#,
                p.pid
            ),
        )?;
        for t in &p.threads {
            let tname = serde_json::to_string(&t.name)?;
            event(
                w,
                format!(
                    r#"{{"ph":"M","name":"thread_name","pid":{},"tid":{},"args":{{"name":{tname}}}}}"#,
                    p.pid, t.tid
                ),
            )?;
            stats.dropped += t.dropped_spans + t.dropped_hops;
            // Parents before their children: by start, the longer first.
            let mut spans: Vec<&(String, u64, u64, u64)> = t.spans.iter().collect();
            spans.sort_by_key(|s| (s.2, std::cmp::Reverse(s.3)));
            for (phase, tick, start, end) in spans {
                let cat = Phase::from_name(phase).map_or("other", Phase::category);
                event(
                    w,
                    format!(
                        r#"{{"ph":"X","name":{},"cat":"{cat}","pid":{},"tid":{},"ts":{},"dur":{},"args":{{"tick":{tick}}}}}"#,
                        serde_json::to_string(phase)?,
                        p.pid,
                        t.tid,
                        us(*start, base),
                        us(*end, *start),
                    ),
                )?;
                stats.spans += 1;
            }
        }
    }
    // Senders: each process's threads with their tick spans.
    let senders: BTreeMap<&str, Vec<(u32, u32, TickIndex)>> = parts
        .iter()
        .map(|p| {
            let threads = p
                .threads
                .iter()
                .map(|t| (p.pid, t.tid, TickIndex::of(t)))
                .collect();
            (p.process.as_str(), threads)
        })
        .collect();
    let sender_of = |hop: &str, sent: u64| -> Option<(u32, u32)> {
        let process = Hop::from_name(hop)?.sender();
        let threads = if process == ROBOT_SIDE {
            ROBOT_SIDES.iter().find_map(|r| senders.get(r))?
        } else {
            senders.get(process)?
        };
        let found = threads
            .iter()
            .find(|t| t.2.contains(sent))
            .or(threads.first())?;
        Some((found.0, found.1))
    };
    let mut id = 0u64;
    for p in parts {
        for t in &p.threads {
            for (hop, tick, sent, received) in &t.hops {
                let Some((spid, stid)) = sender_of(hop, *sent) else {
                    stats.flows_without_sender += 1;
                    continue;
                };
                id += 1;
                let name = serde_json::to_string(hop)?;
                event(
                    w,
                    format!(
                        r#"{{"ph":"s","name":{name},"cat":"hop","id":{id},"pid":{spid},"tid":{stid},"ts":{}}}"#,
                        us(*sent, base)
                    ),
                )?;
                event(
                    w,
                    format!(
                        r#"{{"ph":"f","bp":"e","name":{name},"cat":"hop","id":{id},"pid":{},"tid":{},"ts":{},"args":{{"tick":{tick}}}}}"#,
                        p.pid,
                        t.tid,
                        us(*received, base)
                    ),
                )?;
                stats.flows += 1;
            }
        }
    }
    write!(
        w,
        "\n],\"displayTimeUnit\":\"ns\",\"disasm\":{{\"base_ns\":{base},\"dropped\":{}}}}}\n",
        stats.dropped
    )?;
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thread(
        name: &str,
        tid: u32,
        spans: &[(&str, u64, u64, u64)],
        hops: &[(&str, u64, u64, u64)],
    ) -> ThreadDump {
        let own = |v: &[(&str, u64, u64, u64)]| {
            v.iter()
                .map(|(n, a, b, c)| ((*n).to_owned(), *a, *b, *c))
                .collect()
        };
        ThreadDump {
            name: name.to_owned(),
            tid,
            dropped_spans: 0,
            dropped_hops: 1,
            spans: own(spans),
            hops: own(hops),
        }
    }

    #[test]
    fn hops_become_flows_from_the_senders_thread_to_the_receivers() {
        let sim = ProcessTrace {
            process: "sim".to_owned(),
            pid: 10,
            threads: vec![thread(
                "lock-step",
                11,
                &[
                    ("tick", 0, 1_000, 9_000),
                    ("publish state", 0, 1_000, 2_000),
                ],
                &[("command->sim", 0, 5_000, 6_500)],
            )],
        };
        let ctl = ProcessTrace {
            process: "rt_controller".to_owned(),
            pid: 20,
            threads: vec![thread(
                "control loop",
                21,
                &[("tick", 0, 500, 5_200), ("control", 0, 2_500, 4_000)],
                &[
                    ("state->controller", 0, 1_500, 2_500),
                    ("belief->planner", 0, 1, 2),
                ],
            )],
        };
        let mut out = Vec::new();
        let stats = write_to(&[sim, ctl], &mut out).unwrap();
        assert_eq!(
            stats,
            MergeStats {
                processes: 2,
                spans: 4,
                flows: 2,
                flows_without_sender: 1,
                dropped: 2,
            }
        );
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        let events = v["traceEvents"].as_array().unwrap();
        let flow = |ph: &str, name: &str| {
            events
                .iter()
                .find(|e| e["ph"] == ph && e["name"] == name)
                .unwrap()
                .clone()
        };
        let (s, f) = (
            flow("s", "state->controller"),
            flow("f", "state->controller"),
        );
        assert_eq!((s["pid"].as_u64(), f["pid"].as_u64()), (Some(10), Some(20)));
        assert_eq!(s["id"], f["id"]);
        // Base 1 ns (the earliest record); 1,500 ns and 2,500 ns after the clock's origin.
        assert_eq!(s["ts"].as_f64(), Some(1.499));
        assert_eq!(f["ts"].as_f64(), Some(2.499));
        let c = flow("s", "command->sim");
        assert_eq!(c["pid"].as_u64(), Some(20));
        let tick = events
            .iter()
            .find(|e| e["ph"] == "X" && e["pid"] == 10 && e["name"] == "tick")
            .unwrap();
        assert_eq!(
            (tick["dur"].as_f64(), tick["cat"].as_str()),
            (Some(8.0), Some("tick"))
        );
    }
}
