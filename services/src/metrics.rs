//! Latency histograms and the report each process writes when it exits.

use std::collections::BTreeMap;
use std::path::Path;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// A latency histogram in nanoseconds, allocated once; recording never allocates.
pub struct LatencyHistogram {
    name: &'static str,
    hist: Histogram<u64>,
}

impl LatencyHistogram {
    /// Highest value tracked exactly: 60 s. Larger values are clamped to it.
    pub const MAX_NS: u64 = 60_000_000_000;

    /// A histogram named `name` (for example `state->controller`), 1 ns to 60 s at three
    /// significant digits.
    pub fn new(name: &'static str) -> Self {
        let hist = Histogram::new_with_bounds(1, Self::MAX_NS, 3)
            .expect("1 ns .. 60 s at 3 significant digits is a valid histogram range");
        Self { name, hist }
    }

    /// Records one latency. Values beyond the range are clamped; zero counts as 1 ns.
    pub fn record_ns(&mut self, ns: u64) {
        self.hist.saturating_record(ns.max(1));
    }

    /// The histogram's name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Number of recorded values.
    pub fn count(&self) -> u64 {
        self.hist.len()
    }

    /// Percentiles and extremes, in microseconds.
    pub fn summary(&self) -> LatencySummary {
        let us = |ns: u64| ns as f64 / 1000.0;
        let empty = self.hist.is_empty();
        LatencySummary {
            name: self.name.to_owned(),
            count: self.hist.len(),
            mean_us: if empty {
                0.0
            } else {
                self.hist.mean() / 1000.0
            },
            p50_us: us(self.hist.value_at_quantile(0.50)),
            p99_us: us(self.hist.value_at_quantile(0.99)),
            p999_us: us(self.hist.value_at_quantile(0.999)),
            max_us: us(self.hist.max()),
        }
    }
}

/// Counts a stream's samples and, from gaps in the sender's sequence numbers, the ones that
/// never arrived (overwritten or lost). `received + missed` is what the sender sent, up to the
/// last sample received.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct SequenceCount {
    /// Samples received.
    pub received: u64,
    /// Samples the sender published that we never saw.
    pub missed: u64,
    /// Sequence number of the last sample received.
    pub last: Option<u64>,
    /// Samples whose sequence number was not after the previous one's.
    pub out_of_order: u64,
}

impl SequenceCount {
    /// Takes one sample's sequence number (senders start at 0).
    pub fn push(&mut self, seq: u64) {
        match self.last {
            Some(last) if seq <= last => self.out_of_order += 1,
            Some(last) => self.missed += seq - last - 1,
            None => self.missed += seq,
        }
        self.received += 1;
        self.last = Some(self.last.map_or(seq, |l| l.max(seq)));
    }
}

/// A running FNV-1a hash of the exact bits of a stream of numbers: two runs that produce the
/// same hash produced the same stream, bit for bit. Allocation-free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamHash(u64);

impl Default for StreamHash {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl StreamHash {
    /// Folds in the bits of `values`.
    pub fn add_f64s(&mut self, values: &[f64]) {
        for v in values {
            self.add_u64(v.to_bits());
        }
    }

    /// Folds in one word.
    pub fn add_u64(&mut self, word: u64) {
        for byte in word.to_le_bytes() {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far.
    pub fn value(&self) -> u64 {
        self.0
    }
}

/// Percentiles of one latency histogram, microseconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencySummary {
    /// What was measured, e.g. `state->controller`.
    pub name: String,
    /// Number of samples.
    pub count: u64,
    /// Mean.
    pub mean_us: f64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// 99.9th percentile.
    pub p999_us: f64,
    /// Largest value.
    pub max_us: f64,
}

/// What one process did, written as JSON when it exits so the launcher can summarise the run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ProcessReport {
    /// Process name in the set.
    pub process: String,
    /// OS process id.
    pub pid: u32,
    /// Instance the process belonged to.
    pub instance: String,
    /// Counters such as `ticks`, `frames`, `beliefs`.
    pub counters: BTreeMap<String, u64>,
    /// Latency histograms this process measured.
    pub latency: Vec<LatencySummary>,
    /// Real-time settings that were granted (or why not).
    pub realtime: Vec<String>,
    /// `ok`, or the error that ended the process.
    pub outcome: String,
    /// Process-specific records, in order (the planner's executed steps).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub records: Vec<serde_json::Value>,
}

impl ProcessReport {
    /// A report for this process with no counters yet.
    pub fn new(process: &str, instance: &str) -> Self {
        Self {
            process: process.to_owned(),
            pid: std::process::id(),
            instance: instance.to_owned(),
            outcome: "ok".to_owned(),
            ..Self::default()
        }
    }

    /// Sets counter `name`.
    pub fn count(&mut self, name: &str, value: u64) {
        self.counters.insert(name.to_owned(), value);
    }

    /// Writes the report as pretty JSON, atomically (temporary file, then rename), so a reader
    /// never sees half a report.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, json)?;
        std::fs::rename(&tmp, path)
    }

    /// Reads a report written by [`ProcessReport::write`].
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_come_from_the_recorded_values() {
        let mut h = LatencyHistogram::new("hop");
        for ns in 1..=1000u64 {
            h.record_ns(ns * 1000);
        }
        let s = h.summary();
        assert_eq!(s.count, 1000);
        assert!((s.p50_us - 500.0).abs() < 1.0, "{s:?}");
        assert!((s.p99_us - 990.0).abs() < 1.5, "{s:?}");
        assert!((s.max_us - 1000.0).abs() < 1.0, "{s:?}");
    }

    #[test]
    fn sequence_gaps_count_as_missed_including_before_the_first() {
        let mut c = SequenceCount::default();
        for seq in [2, 3, 5, 4, 9] {
            c.push(seq);
        }
        assert_eq!(
            (c.received, c.missed, c.out_of_order, c.last),
            (5, 2 + 1 + 3, 1, Some(9))
        );
    }

    #[test]
    fn stream_hashes_tell_bit_differences_apart() {
        let (mut a, mut b) = (StreamHash::default(), StreamHash::default());
        a.add_f64s(&[1.0, 2.0]);
        b.add_f64s(&[1.0, 2.0]);
        assert_eq!(a, b);
        b.add_f64s(&[0.0]);
        a.add_f64s(&[-0.0]);
        assert_ne!(a, b, "0.0 and -0.0 differ in their bits");
    }

    #[test]
    fn out_of_range_values_are_clamped_not_lost() {
        let mut h = LatencyHistogram::new("hop");
        h.record_ns(0);
        h.record_ns(u64::MAX);
        assert_eq!(h.count(), 2);
    }
}
