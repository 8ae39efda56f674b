//! Spans of every tick's phases and the timestamps of every hop, kept in rings allocated
//! before the loop starts and written to a file only when the process exits.
//!
//! A loop on the 1 kHz path may record here: a [`ThreadTrace`] is two fixed-capacity rings
//! of plain records, so recording is a store and an index step, with no allocation, lock or
//! system call. When a ring is full the oldest records are overwritten and counted as
//! dropped, so a long run keeps its newest ticks. Timestamps are `CLOCK_MONOTONIC`
//! ([`crate::clock::monotonic_ns`]), which every process on the host shares, so the tracks
//! of the processes line up when `disasm` merges their files into one trace.
//!
//! Without `--trace` a process gets a [`TraceSink::off`] sink whose rings have no capacity:
//! recording is then a single branch and nothing is written.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::clock::monotonic_ns;

/// Spans (and hops) a thread keeps by default: a 40 s episode's ticks at six phases each.
pub const DEFAULT_CAPACITY: usize = 1 << 18;

/// What part of a tick a span covers. The name is what a trace viewer shows; the category
/// groups the names into the phases wait, compute, publish, render, plan (and the tick that
/// holds them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Phase {
    /// A whole tick of one process: the phases below lie inside it.
    #[default]
    Tick,
    /// Measuring the robot and publishing its state.
    PublishState,
    /// Rendering the camera frames and publishing them.
    Render,
    /// The robot side waiting for the controller's command.
    WaitCommand,
    /// The robot side waiting for perception's belief about the tick's frame.
    WaitBelief,
    /// The robot side holding its clock for the planner's answer.
    WaitPlanner,
    /// Applying the command and stepping the world (or the hardware) one tick.
    Step,
    /// A follower waiting for the robot state of its next tick.
    WaitState,
    /// The controller computing its command.
    Control,
    /// Publishing results, feedback and the command.
    PublishCommand,
    /// Perception waiting for the next wrist frame.
    WaitFrame,
    /// Perception reading a wrist frame into a belief.
    Perceive,
    /// Publishing the belief (after the global frames a survey needs).
    PublishBelief,
    /// The planner taking the beliefs that arrived.
    TakeBeliefs,
    /// The planner's executive deciding on a result or a belief.
    Plan,
    /// Publishing the planner's goal, survey request or status.
    PublishDecision,
}

impl Phase {
    /// Every phase, in declaration order.
    pub const ALL: [Phase; 16] = [
        Phase::Tick,
        Phase::PublishState,
        Phase::Render,
        Phase::WaitCommand,
        Phase::WaitBelief,
        Phase::WaitPlanner,
        Phase::Step,
        Phase::WaitState,
        Phase::Control,
        Phase::PublishCommand,
        Phase::WaitFrame,
        Phase::Perceive,
        Phase::PublishBelief,
        Phase::TakeBeliefs,
        Phase::Plan,
        Phase::PublishDecision,
    ];

    /// The name a viewer shows.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Tick => "tick",
            Phase::PublishState => "publish state",
            Phase::Render => "render",
            Phase::WaitCommand => "wait command",
            Phase::WaitBelief => "wait belief",
            Phase::WaitPlanner => "wait planner",
            Phase::Step => "step",
            Phase::WaitState => "wait state",
            Phase::Control => "control",
            Phase::PublishCommand => "publish command",
            Phase::WaitFrame => "wait frame",
            Phase::Perceive => "perceive",
            Phase::PublishBelief => "publish belief",
            Phase::TakeBeliefs => "take beliefs",
            Phase::Plan => "plan",
            Phase::PublishDecision => "publish decision",
        }
    }

    /// The phase kind: `tick`, `wait`, `compute`, `publish`, `render`, `receive` or `plan`.
    pub fn category(self) -> &'static str {
        match self {
            Phase::Tick => "tick",
            Phase::WaitCommand
            | Phase::WaitBelief
            | Phase::WaitPlanner
            | Phase::WaitState
            | Phase::WaitFrame => "wait",
            Phase::Step | Phase::Control | Phase::Perceive => "compute",
            Phase::PublishState
            | Phase::PublishCommand
            | Phase::PublishBelief
            | Phase::PublishDecision => "publish",
            Phase::Render => "render",
            Phase::TakeBeliefs => "receive",
            Phase::Plan => "plan",
        }
    }

    /// The phase called `name` (see [`Phase::name`]).
    pub fn from_name(name: &str) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// A message's way from one process to another, timed from the sender's stamp in the
/// message header to the receiver's reading of the clock when it took the message: the
/// same two readings as the latency histogram of the same name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Hop {
    /// The robot state, robot side to controller.
    #[default]
    StateToController,
    /// The joint command, controller to robot side.
    CommandToSim,
    /// The wrist frame, robot side to perception.
    FrameToPerception,
    /// The belief, perception to the robot side (its lock-step wait).
    BeliefToSim,
    /// The belief, perception to the planner.
    BeliefToPlanner,
}

impl Hop {
    /// Every hop.
    pub const ALL: [Hop; 5] = [
        Hop::StateToController,
        Hop::CommandToSim,
        Hop::FrameToPerception,
        Hop::BeliefToSim,
        Hop::BeliefToPlanner,
    ];

    /// The name, the same as the latency histogram of the hop where there is one.
    pub fn name(self) -> &'static str {
        match self {
            Hop::StateToController => "state->controller",
            Hop::CommandToSim => "command->sim",
            Hop::FrameToPerception => "frame->perception",
            Hop::BeliefToSim => "belief->sim",
            Hop::BeliefToPlanner => "belief->planner",
        }
    }

    /// The process that sends the message. The robot side runs under its own process name
    /// (`sim` or `robot_driver`); `robot side` stands for whichever it is.
    pub fn sender(self) -> &'static str {
        match self {
            Hop::StateToController | Hop::FrameToPerception => ROBOT_SIDE,
            Hop::CommandToSim => "rt_controller",
            Hop::BeliefToSim | Hop::BeliefToPlanner => "perception",
        }
    }

    /// The hop called `name` (see [`Hop::name`]).
    pub fn from_name(name: &str) -> Option<Hop> {
        Hop::ALL.into_iter().find(|h| h.name() == name)
    }
}

/// How [`Hop::sender`] names the robot side, whichever process it is.
pub const ROBOT_SIDE: &str = "robot side";

/// One span: a phase of one tick on one thread, monotonic nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    /// What the span covers.
    pub phase: Phase,
    /// The tick (of the robot's clock) it belongs to.
    pub tick: u64,
    /// Start.
    pub start_ns: u64,
    /// End (not before the start).
    pub end_ns: u64,
}

/// One message's hop: when the sender stamped it and when the receiver took it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HopRecord {
    /// Which hop.
    pub hop: Hop,
    /// The tick the message is about.
    pub tick: u64,
    /// The sender's stamp (`header.stamp_ns`).
    pub sent_ns: u64,
    /// The receiver's clock when it took the message.
    pub received_ns: u64,
}

/// A ring of fixed capacity, filled before use so that recording never touches a fresh
/// page: keeps the newest `capacity` records and counts the ones it overwrote.
#[derive(Debug, Clone)]
pub struct Ring<T> {
    buf: Vec<T>,
    next: usize,
    len: usize,
    dropped: u64,
}

impl<T: Copy + Default> Ring<T> {
    /// A ring of `capacity` records (0: records nothing).
    pub fn new(capacity: usize) -> Self {
        let mut buf = Vec::with_capacity(capacity);
        // Written one by one, so every page is touched now rather than in the loop.
        buf.resize(capacity, T::default());
        Self {
            buf,
            next: 0,
            len: 0,
            dropped: 0,
        }
    }

    /// Keeps `value`, overwriting the oldest when full. Allocation-free.
    #[inline]
    pub fn push(&mut self, value: T) {
        let cap = self.buf.len();
        if cap == 0 {
            return;
        }
        self.buf[self.next] = value;
        self.next = if self.next + 1 == cap {
            0
        } else {
            self.next + 1
        };
        if self.len < cap {
            self.len += 1;
        } else {
            self.dropped += 1;
        }
    }

    /// Records kept.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Records overwritten because the ring was full.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// The records kept, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &T> {
        let cap = self.buf.len();
        let start = if self.len < cap { 0 } else { self.next };
        (0..self.len).map(move |i| &self.buf[(start + i) % cap])
    }
}

/// What one thread records: its spans and the hops of the messages it took.
#[derive(Debug, Clone)]
pub struct ThreadTrace {
    name: &'static str,
    tid: u32,
    spans: Ring<Span>,
    hops: Ring<HopRecord>,
}

impl ThreadTrace {
    /// The trace of the calling thread, called `name` in the viewer, with rings of
    /// `capacity` records each (0: records nothing). Allocates: call before the loop.
    pub fn for_this_thread(name: &'static str, capacity: usize) -> Self {
        // SAFETY: gettid has no preconditions and cannot fail.
        let tid = unsafe { libc::gettid() } as u32;
        Self {
            name,
            tid,
            spans: Ring::new(capacity),
            hops: Ring::new(capacity),
        }
    }

    /// True when this trace records anything.
    #[inline]
    pub fn enabled(&self) -> bool {
        !self.spans.buf.is_empty()
    }

    /// The monotonic clock if recording, else 0 (no clock read when not tracing).
    #[inline]
    pub fn now(&self) -> u64 {
        if self.enabled() { monotonic_ns() } else { 0 }
    }

    /// Records a span of `phase` in `tick` from `start_ns` to `end_ns`. Allocation-free.
    #[inline]
    pub fn span(&mut self, phase: Phase, tick: u64, start_ns: u64, end_ns: u64) {
        self.spans.push(Span {
            phase,
            tick,
            start_ns,
            end_ns: end_ns.max(start_ns),
        });
    }

    /// Records that the message of `tick` on `hop`, stamped `sent_ns`, was taken at
    /// `received_ns`. Allocation-free.
    #[inline]
    pub fn hop(&mut self, hop: Hop, tick: u64, sent_ns: u64, received_ns: u64) {
        self.hops.push(HopRecord {
            hop,
            tick,
            sent_ns,
            received_ns,
        });
    }

    /// The spans kept, oldest first.
    pub fn spans(&self) -> &Ring<Span> {
        &self.spans
    }

    /// The hops kept, oldest first.
    pub fn hops(&self) -> &Ring<HopRecord> {
        &self.hops
    }

    fn dump(&self) -> ThreadDump {
        ThreadDump {
            name: self.name.to_owned(),
            tid: self.tid,
            dropped_spans: self.spans.dropped(),
            dropped_hops: self.hops.dropped(),
            spans: self
                .spans
                .iter()
                .map(|s| (s.phase.name().to_owned(), s.tick, s.start_ns, s.end_ns))
                .collect(),
            hops: self
                .hops
                .iter()
                .map(|h| (h.hop.name().to_owned(), h.tick, h.sent_ns, h.received_ns))
                .collect(),
        }
    }
}

/// Where a process's threads hand their traces at the end, and the file they go to.
#[derive(Debug)]
pub struct TraceSink {
    path: Option<PathBuf>,
    capacity: usize,
    threads: Vec<ThreadTrace>,
}

impl TraceSink {
    /// A sink that records nothing.
    pub fn off() -> Self {
        Self {
            path: None,
            capacity: 0,
            threads: Vec::new(),
        }
    }

    /// A sink writing to `path` (if given), each thread's rings `capacity` records.
    pub fn new(path: Option<PathBuf>, capacity: usize) -> Self {
        let capacity = if path.is_some() { capacity } else { 0 };
        Self {
            path,
            capacity,
            threads: Vec::new(),
        }
    }

    /// A trace for the calling thread, called `name` (one that records nothing when the
    /// sink is off). Allocates: call before the loop.
    pub fn thread(&self, name: &'static str) -> ThreadTrace {
        ThreadTrace::for_this_thread(name, self.capacity)
    }

    /// Takes a thread's trace for the file.
    pub fn keep(&mut self, thread: ThreadTrace) {
        if thread.enabled() {
            self.threads.push(thread);
        }
    }

    /// Writes the file of `process` (if this sink has one).
    pub fn write(&self, process: &str) -> std::io::Result<()> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let file = ProcessTrace {
            process: process.to_owned(),
            pid: std::process::id(),
            threads: self.threads.iter().map(ThreadTrace::dump).collect(),
        };
        file.write(path)
    }
}

/// One process's trace file, as written at its exit and read by the merge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessTrace {
    /// The process name in the set.
    pub process: String,
    /// Its OS process id.
    pub pid: u32,
    /// Its threads that recorded.
    pub threads: Vec<ThreadDump>,
}

/// One thread's records in a [`ProcessTrace`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThreadDump {
    /// The thread's name in the viewer.
    pub name: String,
    /// Its OS thread id.
    pub tid: u32,
    /// Spans overwritten because the ring was full.
    pub dropped_spans: u64,
    /// Hops overwritten because the ring was full.
    pub dropped_hops: u64,
    /// Spans: phase name, tick, start ns, end ns.
    pub spans: Vec<(String, u64, u64, u64)>,
    /// Hops: hop name, tick, sent ns, received ns.
    pub hops: Vec<(String, u64, u64, u64)>,
}

impl ProcessTrace {
    /// Writes the file atomically (a temporary file, then rename).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("tmp");
        {
            let f = std::fs::File::create(&tmp)?;
            let mut w = std::io::BufWriter::new(f);
            serde_json::to_writer(&mut w, self).map_err(std::io::Error::other)?;
            std::io::Write::flush(&mut w)?;
        }
        std::fs::rename(&tmp, path)
    }

    /// Reads a file written by [`ProcessTrace::write`]; the error names the file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_reader(std::io::BufReader::new(f))
            .map_err(|e| format!("{}: not a process trace: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_ring_keeps_the_newest_and_counts_the_rest() {
        let mut r = Ring::<u64>::new(3);
        for v in 1..=5 {
            r.push(v);
        }
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), [3, 4, 5]);
        assert_eq!((r.len(), r.dropped()), (3, 2));
        let mut short = Ring::<u64>::new(3);
        short.push(7);
        assert_eq!(short.iter().copied().collect::<Vec<_>>(), [7]);
    }

    #[test]
    fn an_empty_ring_records_nothing() {
        let mut t = ThreadTrace::for_this_thread("main", 0);
        assert!(!t.enabled());
        assert_eq!(t.now(), 0);
        t.span(Phase::Tick, 1, 2, 3);
        t.hop(Hop::CommandToSim, 1, 2, 3);
        assert!(t.spans().is_empty() && t.hops().is_empty());
    }

    #[test]
    fn names_read_back_as_their_phase_and_hop() {
        for p in Phase::ALL {
            assert_eq!(Phase::from_name(p.name()), Some(p));
        }
        for h in Hop::ALL {
            assert_eq!(Hop::from_name(h.name()), Some(h));
        }
    }

    #[test]
    fn a_process_trace_round_trips_through_its_file() {
        let mut sink = TraceSink::new(
            Some(std::env::temp_dir().join(format!("trace-rt-{}.json", std::process::id()))),
            8,
        );
        let mut t = sink.thread("main");
        t.span(Phase::Control, 4, 10, 20);
        t.span(Phase::Tick, 4, 5, 3);
        t.hop(Hop::StateToController, 4, 1, 10);
        sink.keep(t);
        sink.write("rt_controller").unwrap();
        let path = sink.path.clone().unwrap();
        let back = ProcessTrace::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back.process, "rt_controller");
        let th = &back.threads[0];
        assert_eq!(th.spans[0], ("control".to_owned(), 4, 10, 20));
        assert_eq!(th.spans[1].3, 5, "an end before the start is clamped to it");
        assert_eq!(th.hops[0], ("state->controller".to_owned(), 4, 1, 10));
    }
}
