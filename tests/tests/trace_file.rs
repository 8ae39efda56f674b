//! `disasm run --trace FILE` through the whole set: the file is Chrome trace-event JSON with
//! a track for each of the four processes, every phase span nested in its tick's span, the
//! ticks of each thread in order, a flow for every hop, and the flows' latencies agree with
//! the latency histograms of the same run; `disasm trace-summary` reads it back.
//!
//! The trace is read here with serde_json alone, not with `disasm`'s own reader, so the
//! test checks the file a viewer gets.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use std::time::Duration;

use serde_json::Value;
use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(180);

#[derive(Debug, Clone, Copy)]
struct Span {
    ts: f64,
    dur: f64,
    tick: u64,
}

/// A microsecond of slack for comparing the ends of spans written with three decimals
/// (nanoseconds) and read back as doubles: far below a nanosecond's error, far above
/// anything a misplaced span would show.
const EPS_US: f64 = 1e-3;

fn num(e: &Value, key: &str) -> f64 {
    e[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} of {e} is not a number"))
}

fn whole(e: &Value, key: &str) -> u64 {
    e[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} of {e} is not a whole number"))
}

/// The histogram called `name` of the run's profile.
fn histogram<'a>(profile: &'a Value, name: &str) -> &'a Value {
    profile["latency"]
        .as_array()
        .and_then(|l| l.iter().find(|h| h["name"] == name))
        .unwrap_or_else(|| panic!("no histogram {name} in the profile"))
}

/// Nearest-rank percentile `q` of sorted `v`, as hdrhistogram ranks it.
fn rank(v: &[f64], q: f64) -> usize {
    ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1
}

/// The histogram's median and maximum agree with the flows' within the histogram's
/// resolution: hdrhistogram at three significant digits reports the highest value of a
/// bucket at most 0.1 % wide, and the flows are exact to the nanosecond. The median is
/// looked for one rank either side, for `q * n` landing on a whole number.
fn agrees(name: &str, flows: &mut [f64], hist: &Value) {
    flows.sort_by(f64::total_cmp);
    assert_eq!(
        flows.len() as u64,
        whole(hist, "count"),
        "{name}: one flow per histogram sample"
    );
    let close = |trace: f64, hist: f64| (trace - hist).abs() <= 1e-3 * hist.abs() + 2e-3;
    let p50 = num(hist, "p50_us");
    let r = rank(flows, 0.5);
    let near = &flows[r.saturating_sub(1)..(r + 2).min(flows.len())];
    assert!(
        near.iter().any(|v| close(*v, p50)),
        "{name}: histogram median {p50} us, flows' median ranks {near:?}"
    );
    let max = num(hist, "max_us");
    let last = flows[flows.len() - 1];
    assert!(
        close(last, max),
        "{name}: histogram max {max} us, flows' {last}"
    );
}

fn run_traced(dir: &Path) -> (Value, Value, std::path::PathBuf) {
    let trace = dir.join("episode.trace.json");
    let profile = dir.join("profile.json");
    let instance = unique_instance("trace");
    let out = start(
        &bin("disasm"),
        &[
            "run",
            "--seed",
            "11",
            "--scenario",
            "accurate",
            "--instance",
            &instance,
            "--trace",
            &trace.display().to_string(),
            "--profile",
            &profile.display().to_string(),
        ],
        dir,
        "run",
    )
    .finish(WATCHDOG);
    assert!(out.status.success(), "the run failed:\n{}", out.stderr);
    let read = |p: &Path| -> Value {
        let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    };
    (read(&trace), read(&profile), trace)
}

#[test]
fn a_traced_run_has_nested_ordered_spans_of_all_four_processes_and_flows_matching_the_histograms() {
    let dir = scratch("trace_file");
    let (trace, profile, file) = run_traced(&dir);
    let events = trace["traceEvents"]
        .as_array()
        .expect("a traceEvents array");

    let mut process: HashMap<u64, String> = HashMap::new();
    let mut threads: BTreeMap<(u64, u64), Vec<(String, Span)>> = BTreeMap::new();
    let mut flow_start: HashMap<u64, (u64, u64, f64, String)> = HashMap::new();
    let mut flow_end: Vec<(u64, u64, u64, f64, String, u64)> = Vec::new();
    for e in events {
        match e["ph"].as_str().expect("every event has a phase") {
            "M" if e["name"] == "process_name" => {
                process.insert(
                    whole(e, "pid"),
                    e["args"]["name"].as_str().unwrap().to_owned(),
                );
            }
            "X" => threads
                .entry((whole(e, "pid"), whole(e, "tid")))
                .or_default()
                .push((
                    e["name"].as_str().unwrap().to_owned(),
                    Span {
                        ts: num(e, "ts"),
                        dur: num(e, "dur"),
                        tick: whole(&e["args"], "tick"),
                    },
                )),
            "s" => {
                flow_start.insert(
                    whole(e, "id"),
                    (
                        whole(e, "pid"),
                        whole(e, "tid"),
                        num(e, "ts"),
                        e["name"].as_str().unwrap().to_owned(),
                    ),
                );
            }
            "f" => {
                assert_eq!(e["bp"], "e", "flow ends bind to the enclosing span");
                flow_end.push((
                    whole(e, "id"),
                    whole(e, "pid"),
                    whole(e, "tid"),
                    num(e, "ts"),
                    e["name"].as_str().unwrap().to_owned(),
                    whole(&e["args"], "tick"),
                ));
            }
            _ => {}
        }
    }

    // A track for each process, each with spans.
    let traced: BTreeSet<&str> = threads.keys().map(|k| process[&k.0].as_str()).collect();
    assert_eq!(
        traced,
        BTreeSet::from(["sim", "rt_controller", "perception", "planner"])
    );

    // Per thread: ticks in order, never overlapping; every phase inside its tick, and the
    // phases of a tick one after the other.
    let mut ticks_of: BTreeMap<(u64, u64), Vec<Span>> = BTreeMap::new();
    for (key, spans) in &threads {
        let name = &process[&key.0];
        let mut ticks: Vec<Span> = spans
            .iter()
            .filter(|s| s.0 == "tick")
            .map(|s| s.1)
            .collect();
        assert!(!ticks.is_empty(), "{name}: no tick spans");
        ticks.sort_by(|a, b| a.ts.total_cmp(&b.ts));
        for w in ticks.windows(2) {
            assert!(
                w[1].ts + EPS_US >= w[0].ts + w[0].dur,
                "{name}: tick {} overlaps tick {}",
                w[0].tick,
                w[1].tick
            );
            assert!(w[1].tick >= w[0].tick, "{name}: ticks out of order: {w:?}");
        }
        let mut last_end: HashMap<u64, f64> = HashMap::new();
        let mut phases: Vec<&(String, Span)> = spans.iter().filter(|s| s.0 != "tick").collect();
        assert!(!phases.is_empty(), "{name}: ticks without phases");
        phases.sort_by(|a, b| a.1.ts.total_cmp(&b.1.ts));
        for (phase, s) in phases {
            let i = ticks.partition_point(|t| t.ts <= s.ts + EPS_US);
            let parent = ticks[..i]
                .iter()
                .rev()
                .find(|t| t.tick == s.tick)
                .unwrap_or_else(|| panic!("{name}: {phase} of tick {} has no tick", s.tick));
            assert!(
                s.ts + EPS_US >= parent.ts && s.ts + s.dur <= parent.ts + parent.dur + EPS_US,
                "{name}: {phase} of tick {} lies outside its tick",
                s.tick
            );
            let end = last_end.entry(s.tick).or_insert(parent.ts);
            assert!(
                s.ts + EPS_US >= *end,
                "{name}: {phase} of tick {} overlaps the phase before it",
                s.tick
            );
            *end = s.ts + s.dur;
        }
        ticks_of.insert(*key, ticks);
    }
    // The lock-step simulator's every tick was traced, with its phases.
    let sim_thread = threads
        .keys()
        .find(|k| process[&k.0] == "sim")
        .copied()
        .unwrap();
    let sim_report = &profile["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["process"] == "sim")
        .unwrap()["counters"];
    assert_eq!(
        ticks_of[&sim_thread].len() as u64,
        whole(sim_report, "ticks")
    );
    for phase in [
        "publish state",
        "render",
        "wait command",
        "wait belief",
        "wait planner",
        "step",
    ] {
        assert!(
            threads[&sim_thread].iter().any(|s| s.0 == phase),
            "the simulator has no {phase} span"
        );
    }

    // Flows: each starts inside a span of the sender's thread and ends on the receiver's.
    let senders = BTreeMap::from([
        ("state->controller", ("sim", "rt_controller")),
        ("command->sim", ("rt_controller", "sim")),
        ("frame->perception", ("sim", "perception")),
        ("belief->sim", ("perception", "sim")),
        ("belief->planner", ("perception", "planner")),
    ]);
    let mut latencies: BTreeMap<String, Vec<(u64, f64)>> = BTreeMap::new();
    for (id, pid, tid, ts, name, tick) in &flow_end {
        let (spid, stid, sts, sname) = flow_start
            .get(id)
            .unwrap_or_else(|| panic!("flow {id} ({name}) has no start"));
        assert_eq!(sname, name);
        let (from, to) = senders[name.as_str()];
        assert_eq!(
            (process[spid].as_str(), process[pid].as_str()),
            (from, to),
            "{name}"
        );
        let inside = |key: (u64, u64), at: f64| {
            ticks_of.get(&key).is_some_and(|t| {
                t.iter()
                    .any(|s| s.ts <= at + EPS_US && at <= s.ts + s.dur + EPS_US)
            })
        };
        assert!(
            inside((*spid, *stid), *sts),
            "{name} of tick {tick} starts outside a tick"
        );
        assert!(
            inside((*pid, *tid), *ts),
            "{name} of tick {tick} ends outside a tick"
        );
        assert!(ts >= sts, "{name} of tick {tick} ends before it starts");
        latencies
            .entry(name.clone())
            .or_default()
            .push((*tick, ts - sts));
    }

    // The hops' latencies agree with the histograms of the same run.
    let camera_ticks: BTreeSet<u64> = latencies["frame->perception"].iter().map(|f| f.0).collect();
    for name in ["state->controller", "frame->perception", "belief->planner"] {
        let mut v: Vec<f64> = latencies[name].iter().map(|f| f.1).collect();
        agrees(name, &mut v, histogram(&profile, name));
    }
    // The simulator's command histogram leaves out camera ticks (their round trip includes
    // the render); so does this comparison.
    let mut commands: Vec<f64> = latencies["command->sim"]
        .iter()
        .filter(|f| !camera_ticks.contains(&f.0))
        .map(|f| f.1)
        .collect();
    agrees(
        "command->sim",
        &mut commands,
        histogram(&profile, "command->sim"),
    );
    assert_eq!(
        latencies["belief->sim"].len() as u64,
        whole(sim_report, "beliefs_awaited")
    );

    // The summary reads it back: the slowest ticks first, the hops with their counts.
    let out = start(
        &bin("disasm"),
        &["trace-summary", &file.display().to_string(), "--top", "3"],
        &dir,
        "summary",
    )
    .finish(WATCHDOG);
    assert!(
        out.status.success(),
        "trace-summary failed:\n{}",
        out.stderr
    );
    let lines: Vec<&str> = out.stdout.lines().collect();
    assert!(lines[0].starts_with("slowest 3 of "), "{}", out.stdout);
    let ms: Vec<f64> = lines[2..5]
        .iter()
        // Thread names may hold spaces: the busy time is the first number with a point.
        .map(|l| {
            l.split_whitespace()
                .find(|w| w.contains('.'))
                .and_then(|w| w.parse().ok())
                .unwrap_or_else(|| panic!("no busy time in {l:?}"))
        })
        .collect();
    assert!(ms[0] >= ms[1] && ms[1] >= ms[2], "{}", out.stdout);
    let state_hops = lines
        .iter()
        .find(|l| l.starts_with("state->controller"))
        .unwrap_or_else(|| panic!("no state->controller hop:\n{}", out.stdout));
    assert_eq!(
        state_hops.split_whitespace().nth(1),
        Some(
            whole(histogram(&profile, "state->controller"), "count")
                .to_string()
                .as_str()
        )
    );
}

#[test]
fn a_file_that_is_not_a_trace_is_refused_by_name() {
    let dir = scratch("trace_summary_bad");
    let bad = dir.join("not-a-trace.json");
    std::fs::write(&bad, "{\"events\": []}").unwrap();
    let out = start(
        &bin("disasm"),
        &["trace-summary", &bad.display().to_string()],
        &dir,
        "bad",
    )
    .finish(WATCHDOG);
    assert!(!out.status.success());
    assert!(
        out.stderr.contains("not-a-trace.json") && out.stderr.contains("traceEvents"),
        "{}",
        out.stderr
    );
}

#[test]
fn plots_of_an_episode_are_four_png_charts_of_the_chart_size() {
    let dir = scratch("episode_plots");
    let plots = dir.join("plots");
    let instance = unique_instance("plots");
    let out = start(
        &bin("disasm"),
        &[
            "run",
            "--seed",
            "3",
            "--scenario",
            "accurate",
            "--instance",
            &instance,
            "--plots",
            &plots.display().to_string(),
        ],
        &dir,
        "run",
    )
    .finish(WATCHDOG);
    assert!(out.status.success(), "the run failed:\n{}", out.stderr);
    for chart in ["joint_torques", "spindle_torque", "flange_force", "beliefs"] {
        let png = std::fs::read(plots.join(format!("{chart}.png")))
            .unwrap_or_else(|e| panic!("{chart}.png: {e}"));
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{chart}.png is not a PNG");
        // The IHDR chunk follows the signature: width and height, big-endian.
        let size = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
        assert_eq!((size(16), size(20)), (900, 420), "{chart}.png");
        assert!(
            png.len() > 10_000,
            "{chart}.png is nearly empty: {} bytes",
            png.len()
        );
    }
    // The temporary recording the charts were drawn from is gone.
    let left: Vec<_> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".rec"))
        .filter(|e| e.file_name().to_string_lossy().starts_with("disasm-plots-"))
        .collect();
    assert!(left.is_empty(), "recordings left behind: {left:?}");
}
