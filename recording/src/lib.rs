//! Recordings of the bus: every message of a lock-step episode, byte for byte, in one file,
//! and what replaying one needs to check the set against it.
//!
//! The robot side records (it is the one participant every lock-step message passes
//! through: it sends the state, the frames and the task, and it receives the commands, the
//! beliefs, the results, the feedback, the goals and the statuses). A replay feeds the
//! recorded robot side back to the real controller, perception and planner and compares what
//! they send with what they sent when it was recorded.
//!
//! # Format (version 1, little-endian)
//!
//! ```text
//! magic    b"DISASM-REC\n" (11 bytes)
//! u32      H, the header's length; H bytes of JSON: RecordingHeader
//! records  until the end of the file: u8 topic id, u32 payload length L, L payload bytes
//! ```
//!
//! A payload is the message as it crossed the bus (`bytemuck::bytes_of`), header included,
//! except that a depth frame stops after its last valid pixel: the unused rest of its buffer
//! is zero by construction and is read back as zeros. Records are in the order the robot side
//! handled them; each topic's records are in the order of that topic's stream. The header's
//! topic table names each topic's type and size, so a recording made by a build with other
//! message layouts is refused by name instead of being read as garbage.

use std::io::{BufWriter, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use bytemuck::Pod;
use serde::{Deserialize, Serialize};
use shared_types::{
    CoarseBolts, DEPTH_MAX_PIXELS, DepthFrame, GroundTruthSample, JointCommand, PlannerStatus,
    PredicateBelief, PrimitiveFeedback, PrimitiveGoal, PrimitiveResult, RobotState, SimControl,
    SurveyRequest, TaskSpec,
};

use services::bus::TypeInfo;
use services::topics;

/// The file's first bytes.
pub const MAGIC: &[u8; 11] = b"DISASM-REC\n";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Byte range of `Header::stamp_ns` in every message: wall time, the one field two runs of
/// one seed never share, so comparisons skip it.
const STAMP_BYTES: Range<usize> = 16..24;

macro_rules! recorded_topics {
    ($($(#[$doc:meta])* $variant:ident = $id:literal, $topic:expr, $ty:ty, $from_set:literal;)+) => {
        /// A topic of the bus as a recording names it.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum RecordedTopic {
            $($(#[$doc])* $variant = $id,)+
        }

        impl RecordedTopic {
            /// How many topics there are.
            pub const COUNT: usize = [$(RecordedTopic::$variant,)+].len();

            /// Every topic, in id order.
            pub const ALL: [RecordedTopic; Self::COUNT] = [$(RecordedTopic::$variant,)+];

            /// The id a record carries.
            pub const fn id(self) -> u8 {
                self as u8
            }

            /// The topic of a record's id.
            pub fn from_id(id: u8) -> Option<Self> {
                Self::ALL.into_iter().find(|t| t.id() == id)
            }

            /// The service name below the instance root, e.g. `robot/command`.
            pub fn name(self) -> &'static str {
                match self {
                    $(RecordedTopic::$variant => $topic.name,)+
                }
            }

            /// The payload's versioned type name (what iceoryx2 compares at open time).
            pub fn type_name(self) -> String {
                match self {
                    $(RecordedTopic::$variant => TypeInfo::of::<$ty>().name,)+
                }
            }

            /// The payload type's size in bytes.
            pub const fn size(self) -> usize {
                match self {
                    $(RecordedTopic::$variant => core::mem::size_of::<$ty>(),)+
                }
            }

            /// Whether the set (controller, perception, planner) sends it, rather than the
            /// robot side: these are what a replay compares.
            pub const fn from_set(self) -> bool {
                match self {
                    $(RecordedTopic::$variant => $from_set,)+
                }
            }
        }
    };
}

recorded_topics! {
    /// `robot/state`.
    State = 0, topics::ROBOT_STATE, RobotState, false;
    /// `robot/command`.
    Command = 1, topics::ROBOT_COMMAND, JointCommand, true;
    /// `camera/wrist`.
    Wrist = 2, topics::CAMERA_WRIST, DepthFrame, false;
    /// `camera/global`.
    Global = 3, topics::CAMERA_GLOBAL, DepthFrame, false;
    /// `perception/belief`.
    Belief = 4, topics::BELIEF, PredicateBelief, true;
    /// `primitive/goal`.
    Goal = 5, topics::PRIMITIVE_GOAL, PrimitiveGoal, true;
    /// `primitive/feedback`.
    Feedback = 6, topics::PRIMITIVE_FEEDBACK, PrimitiveFeedback, true;
    /// `primitive/result`.
    Result = 7, topics::PRIMITIVE_RESULT, PrimitiveResult, true;
    /// `task/spec`.
    Task = 8, topics::TASK, TaskSpec, false;
    /// `planner/status`.
    Status = 9, topics::PLANNER_STATUS, PlannerStatus, true;
    /// `sim/control`.
    Control = 10, topics::SIM_CONTROL, SimControl, false;
    /// `truth/state`.
    Truth = 11, topics::TRUTH_STATE, GroundTruthSample, false;
    /// `perception/survey`.
    Survey = 12, topics::SURVEY_REQUEST, SurveyRequest, true;
    /// `perception/bolts`.
    Bolts = 13, topics::COARSE_BOLTS, CoarseBolts, true;
}

/// One topic of the header's table.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicEntry {
    /// The record id.
    pub id: u8,
    /// The service name.
    pub name: String,
    /// The payload's type name.
    pub type_name: String,
    /// The payload's size, bytes.
    pub size: usize,
}

/// The episode as the robot side ran it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedEpisode {
    /// The episode's length bound, ticks.
    pub ticks: u64,
    /// A camera frame every this many ticks.
    pub camera_period_ticks: u64,
    /// The episode's seed.
    pub seed: u64,
    /// The peers the robot side waited for.
    pub peers: Vec<String>,
}

/// A process of the set as it was started, so a replay can start it the same way.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedProcess {
    /// Its name in the set.
    pub name: String,
    /// Its executable.
    pub binary: String,
    /// Its arguments.
    pub args: Vec<String>,
}

/// What a recording says about itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordingHeader {
    /// [`FORMAT_VERSION`] of the writer.
    pub format: u32,
    /// Every topic's id, name, type and size in the writer's build.
    pub topics: Vec<TopicEntry>,
    /// The episode.
    pub episode: RecordedEpisode,
    /// The robot side's own arguments (for the record; a replay does not simulate).
    pub robot_side_args: Vec<String>,
    /// The other processes of the set, as the launcher started them; empty when the robot
    /// side was started on its own.
    #[serde(default)]
    pub set: Vec<RecordedProcess>,
}

impl RecordingHeader {
    /// A header for this build's topics.
    pub fn new(
        episode: RecordedEpisode,
        robot_side_args: Vec<String>,
        set: Vec<RecordedProcess>,
    ) -> Self {
        Self {
            format: FORMAT_VERSION,
            topics: RecordedTopic::ALL.iter().map(|t| entry(*t)).collect(),
            episode,
            robot_side_args,
            set,
        }
    }
}

fn entry(t: RecordedTopic) -> TopicEntry {
    TopicEntry {
        id: t.id(),
        name: t.name().to_owned(),
        type_name: t.type_name(),
        size: t.size(),
    }
}

/// A recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// An I/O error on the file.
    #[error("{file}: {cause}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The error.
        cause: std::io::Error,
    },
    /// Not a recording, or a broken one.
    #[error("{file}: {what} (at byte {offset})")]
    Malformed {
        /// The file.
        file: PathBuf,
        /// Where it went wrong.
        offset: usize,
        /// What was expected.
        what: String,
    },
    /// Written by a build whose messages differ from this one's.
    #[error(
        "{file}: topic {topic} was recorded as {recorded}, this build has {expected}: replay it with the build that recorded it"
    )]
    Incompatible {
        /// The file.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// Its type and size in the recording.
        recorded: String,
        /// Its type and size here.
        expected: String,
    },
}

/// Hooks into every message the robot side sends or receives.
pub trait BusTap {
    /// `payload` went out or came in on `topic`.
    fn tap(&mut self, topic: RecordedTopic, payload: &[u8]);
}

/// The tap that does nothing: an episode that is not recorded or replayed.
impl BusTap for () {
    fn tap(&mut self, _: RecordedTopic, _: &[u8]) {}
}

/// The bytes of a message as a recording stores them.
pub fn message_bytes<T: Pod>(msg: &T) -> &[u8] {
    bytemuck::bytes_of(msg)
}

/// The bytes of a depth frame as a recording stores them: up to its last valid pixel.
pub fn frame_bytes(frame: &DepthFrame) -> &[u8] {
    let pixels = (frame.width as usize * frame.height as usize).min(DEPTH_MAX_PIXELS);
    let end = core::mem::offset_of!(DepthFrame, depth) + pixels * core::mem::size_of::<f32>();
    &bytemuck::bytes_of(frame)[..end]
}

/// Where two payloads of one topic differ, the header's wall-clock stamp aside; `None` when
/// they are the same message.
pub fn first_difference(recorded: &[u8], replayed: &[u8]) -> Option<usize> {
    let n = recorded.len().max(replayed.len());
    (0..n).find(|&i| !STAMP_BYTES.contains(&i) && recorded.get(i) != replayed.get(i))
}

/// The first place where one topic's replayed stream left the recorded one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Divergence {
    /// The message's place in the topic's stream (0 = first).
    pub index: usize,
    /// Its tick in the recording (`None`: the recording has no message there).
    pub recorded_tick: Option<u64>,
    /// Its tick in the replay (`None`: the replay sent no message there).
    pub replayed_tick: Option<u64>,
    /// The first field that differs.
    pub field: String,
    /// The recorded message, as Rust prints it.
    pub recorded: Option<String>,
    /// The replayed message.
    pub replayed: Option<String>,
}

/// One topic the set sends, recorded against replayed (the replaying robot side's report
/// has one per topic among its records).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicReplay {
    /// The service name.
    pub topic: String,
    /// Messages in the recording.
    pub recorded: usize,
    /// Messages the replay sent.
    pub replayed: usize,
    /// How many from the start are the same.
    pub identical: usize,
    /// Where the streams first part (`None`: they are the same).
    pub divergence: Option<Divergence>,
}

/// Writes a recording as the episode runs.
///
/// An I/O error does not stop the episode: the first one is kept and returned by
/// [`RecordWriter::finish`], and nothing more is written.
pub struct RecordWriter {
    path: PathBuf,
    out: BufWriter<std::fs::File>,
    error: Option<std::io::Error>,
    records: u64,
    bytes: u64,
}

impl RecordWriter {
    /// Creates (or replaces) `path` and writes the header.
    pub fn create(path: &Path, header: &RecordingHeader) -> Result<Self, RecordingError> {
        let io = |cause| RecordingError::Io {
            file: path.to_owned(),
            cause,
        };
        let json = serde_json::to_vec(header).map_err(|e| io(std::io::Error::other(e)))?;
        let len = u32::try_from(json.len()).map_err(|e| io(std::io::Error::other(e)))?;
        let file = std::fs::File::create(path).map_err(io)?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        out.write_all(MAGIC).map_err(io)?;
        out.write_all(&len.to_le_bytes()).map_err(io)?;
        out.write_all(&json).map_err(io)?;
        Ok(Self {
            path: path.to_owned(),
            out,
            error: None,
            records: 0,
            bytes: (MAGIC.len() + 4 + json.len()) as u64,
        })
    }

    /// Flushes the file; the first I/O error of the episode, if any.
    pub fn finish(mut self) -> Result<RecordSummary, RecordingError> {
        let flushed = self.out.flush();
        match self.error.take().map_or(flushed, Err) {
            Ok(()) => Ok(RecordSummary {
                records: self.records,
                bytes: self.bytes,
            }),
            Err(cause) => Err(RecordingError::Io {
                file: self.path,
                cause,
            }),
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordSummary {
    /// Messages recorded.
    pub records: u64,
    /// The file's size, bytes.
    pub bytes: u64,
}

impl BusTap for RecordWriter {
    fn tap(&mut self, topic: RecordedTopic, payload: &[u8]) {
        if self.error.is_some() {
            return;
        }
        // Payloads are at most one message, far below 4 GiB.
        let len = payload.len() as u32;
        let written = self
            .out
            .write_all(&[topic.id()])
            .and_then(|()| self.out.write_all(&len.to_le_bytes()))
            .and_then(|()| self.out.write_all(payload));
        match written {
            Ok(()) => {
                self.records += 1;
                self.bytes += 5 + u64::from(len);
            }
            Err(e) => self.error = Some(e),
        }
    }
}

/// A recording read into memory, indexed by topic.
pub struct Recording {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its header.
    pub header: RecordingHeader,
    data: Vec<u8>,
    index: [Vec<Range<usize>>; RecordedTopic::COUNT],
}

impl Recording {
    /// Reads and checks `path`: the magic, the header, this build's message types, and
    /// every record's topic and length.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let data = std::fs::read(path).map_err(|cause| RecordingError::Io {
            file: path.to_owned(),
            cause,
        })?;
        let header = read_header(path, &data)?;
        let index = index_records(path, &data, header.0)?;
        Ok(Self {
            path: path.to_owned(),
            header: header.1,
            data,
            index,
        })
    }

    /// Messages recorded on `topic`.
    pub fn count(&self, topic: RecordedTopic) -> usize {
        self.index[topic as usize].len()
    }

    /// The `i`-th payload recorded on `topic`, as stored.
    pub fn payload(&self, topic: RecordedTopic, i: usize) -> Option<&[u8]> {
        let range = self.index[topic as usize].get(i)?;
        self.data.get(range.clone())
    }

    /// Every record as (topic, its place in the topic's stream), in the order the robot
    /// side handled them (the file's order).
    pub fn in_order(&self) -> Vec<(RecordedTopic, usize)> {
        let mut all: Vec<(usize, RecordedTopic, usize)> = RecordedTopic::ALL
            .iter()
            .flat_map(|&t| {
                self.index[t as usize]
                    .iter()
                    .enumerate()
                    .map(move |(i, r)| (r.start, t, i))
            })
            .collect();
        all.sort_unstable_by_key(|&(start, _, _)| start);
        all.into_iter().map(|(_, t, i)| (t, i)).collect()
    }

    /// The `i`-th message of `topic` as a `T`, a shortened frame zero-filled; `None` past
    /// the end or when `T` is not the topic's type (by size).
    pub fn message<T: Pod>(&self, topic: RecordedTopic, i: usize) -> Option<T> {
        if core::mem::size_of::<T>() != topic.size() {
            return None;
        }
        let bytes = self.payload(topic, i)?;
        let mut msg = T::zeroed();
        bytemuck::bytes_of_mut(&mut msg)
            .get_mut(..bytes.len())?
            .copy_from_slice(bytes);
        Some(msg)
    }
}

fn read_header(path: &Path, data: &[u8]) -> Result<(usize, RecordingHeader), RecordingError> {
    let malformed = |offset: usize, what: &str| RecordingError::Malformed {
        file: path.to_owned(),
        offset,
        what: what.to_owned(),
    };
    if data.get(..MAGIC.len()) != Some(MAGIC.as_slice()) {
        return Err(malformed(0, "not a recording: the magic bytes are missing"));
    }
    let at = MAGIC.len();
    let len = data
        .get(at..at + 4)
        .and_then(|b| b.try_into().ok())
        .map(u32::from_le_bytes)
        .ok_or_else(|| malformed(at, "the header's length is cut off"))? as usize;
    let json = data
        .get(at + 4..at + 4 + len)
        .ok_or_else(|| malformed(at + 4, "the header is cut off"))?;
    let header: RecordingHeader = serde_json::from_slice(json)
        .map_err(|e| malformed(at + 4 + e.column(), &format!("bad header: {e}")))?;
    if header.format != FORMAT_VERSION {
        return Err(malformed(
            at + 4,
            &format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                header.format
            ),
        ));
    }
    for t in RecordedTopic::ALL {
        let ours = entry(t);
        let theirs = header.topics.iter().find(|e| e.id == ours.id);
        if theirs != Some(&ours) {
            return Err(RecordingError::Incompatible {
                file: path.to_owned(),
                topic: ours.name.clone(),
                recorded: theirs.map_or_else(
                    || "missing".to_owned(),
                    |e| format!("{} ({} bytes)", e.type_name, e.size),
                ),
                expected: format!("{} ({} bytes)", ours.type_name, ours.size),
            });
        }
    }
    Ok((at + 4 + len, header))
}

/// The topic and payload length of the record whose 5-byte head `head` is at `at`, checked
/// against this build's types.
fn record_head(
    path: &Path,
    at: usize,
    head: &[u8],
) -> Result<(RecordedTopic, usize), RecordingError> {
    let malformed = |what: String| RecordingError::Malformed {
        file: path.to_owned(),
        offset: at,
        what,
    };
    let topic = RecordedTopic::from_id(head[0])
        .ok_or_else(|| malformed(format!("unknown topic id {}", head[0])))?;
    let len = u32::from_le_bytes([head[1], head[2], head[3], head[4]]) as usize;
    let full = len == topic.size();
    let frame = matches!(topic, RecordedTopic::Wrist | RecordedTopic::Global)
        && (core::mem::offset_of!(DepthFrame, depth)..topic.size()).contains(&len);
    if !(full || frame) {
        return Err(malformed(format!(
            "a {} record of {len} bytes (a {} is {} bytes)",
            topic.name(),
            topic.type_name(),
            topic.size()
        )));
    }
    Ok((topic, len))
}

/// Reads a recording while the robot side is still writing it: each
/// [`RecordStream::poll`] hands over the records completed since the last one, in the
/// file's order, so a reader can keep up with an episode instead of starting after it.
pub struct RecordStream {
    path: PathBuf,
    file: std::fs::File,
    buf: Vec<u8>,
    /// Bytes of the file dropped from the front of `buf`.
    consumed: usize,
    header: Option<RecordingHeader>,
}

impl RecordStream {
    /// Opens `path`, which may still be empty.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let file = std::fs::File::open(path).map_err(|cause| RecordingError::Io {
            file: path.to_owned(),
            cause,
        })?;
        Ok(Self {
            path: path.to_owned(),
            file,
            buf: Vec::new(),
            consumed: 0,
            header: None,
        })
    }

    /// The header, once it has been written.
    pub fn header(&self) -> Option<&RecordingHeader> {
        self.header.as_ref()
    }

    /// Reads what was appended and calls `f` on every record now complete, in order;
    /// returns how many. The header is read (and checked) first, once it is whole.
    pub fn poll(
        &mut self,
        mut f: impl FnMut(RecordedTopic, &[u8]),
    ) -> Result<usize, RecordingError> {
        use std::io::Read;
        self.file
            .read_to_end(&mut self.buf)
            .map_err(|cause| RecordingError::Io {
                file: self.path.clone(),
                cause,
            })?;
        let mut at = 0;
        if self.header.is_none() {
            let n = MAGIC.len();
            if self.buf.len() >= n && &self.buf[..n] != MAGIC.as_slice() {
                return Err(RecordingError::Malformed {
                    file: self.path.clone(),
                    offset: 0,
                    what: "not a recording: the magic bytes are missing".to_owned(),
                });
            }
            let Some(len) = self
                .buf
                .get(n..n + 4)
                .and_then(|b| b.try_into().ok())
                .map(u32::from_le_bytes)
            else {
                return Ok(0);
            };
            if self.buf.len() < n + 4 + len as usize {
                return Ok(0);
            }
            let (end, header) = read_header(&self.path, &self.buf)?;
            self.header = Some(header);
            at = end;
        }
        let mut records = 0;
        while let Some(head) = self.buf.get(at..at + 5) {
            let (topic, len) = record_head(&self.path, self.consumed + at, head)?;
            let Some(body) = self.buf.get(at + 5..at + 5 + len) else {
                break;
            };
            f(topic, body);
            records += 1;
            at += 5 + len;
        }
        self.buf.drain(..at);
        self.consumed += at;
        Ok(records)
    }

    /// Reads the rest once the writer has finished: an error if a record is cut off.
    pub fn finish(mut self, f: impl FnMut(RecordedTopic, &[u8])) -> Result<usize, RecordingError> {
        let n = self.poll(f)?;
        if self.header.is_none() || !self.buf.is_empty() {
            return Err(RecordingError::Malformed {
                file: self.path,
                offset: self.consumed,
                what: "the recording ends in the middle of a record or of its header".to_owned(),
            });
        }
        Ok(n)
    }
}

fn index_records(
    path: &Path,
    data: &[u8],
    mut at: usize,
) -> Result<[Vec<Range<usize>>; RecordedTopic::COUNT], RecordingError> {
    let mut index: [Vec<Range<usize>>; RecordedTopic::COUNT] = Default::default();
    let malformed = |offset: usize, what: String| RecordingError::Malformed {
        file: path.to_owned(),
        offset,
        what,
    };
    while at < data.len() {
        let Some(head) = data.get(at..at + 5) else {
            return Err(malformed(at, "a record's head is cut off".to_owned()));
        };
        let (topic, len) = record_head(path, at, head)?;
        let body = at + 5..at + 5 + len;
        if body.end > data.len() {
            return Err(malformed(
                at,
                format!("the last {} record is cut off", topic.name()),
            ));
        }
        index[topic as usize].push(body.clone());
        at = body.end;
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::{CameraId, Header};

    fn episode() -> RecordedEpisode {
        RecordedEpisode {
            ticks: 10,
            camera_period_ticks: 33,
            seed: 7,
            peers: vec!["rt_controller".into()],
        }
    }

    fn command(tick: u64, tau0: f64) -> JointCommand {
        JointCommand {
            header: Header {
                seq: tick,
                tick,
                stamp_ns: 1000 + tick,
            },
            tau: [tau0; shared_types::NUM_JOINTS],
            spindle_setpoint: 0.0,
            spindle_mode: 0,
            reserved: 0,
        }
    }

    #[test]
    fn messages_and_short_frames_read_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("rec-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.rec");
        let mut w =
            RecordWriter::create(&path, &RecordingHeader::new(episode(), vec![], vec![])).unwrap();
        let mut frame = DepthFrame::empty(CameraId::Wrist, 4, 3).unwrap();
        frame.depth[11] = 0.25;
        w.tap(RecordedTopic::Command, message_bytes(&command(0, 1.5)));
        w.tap(RecordedTopic::Wrist, frame_bytes(&frame));
        w.tap(RecordedTopic::Command, message_bytes(&command(1, -2.0)));
        let summary = w.finish().unwrap();
        assert_eq!(summary.records, 3);
        assert_eq!(summary.bytes, std::fs::metadata(&path).unwrap().len());

        let rec = Recording::open(&path).unwrap();
        assert_eq!(rec.header.episode, episode());
        // Read as a stream, a byte at a time as if still being written: the same records.
        let whole = std::fs::read(&path).unwrap();
        let growing = dir.join("growing.rec");
        std::fs::write(&growing, b"").unwrap();
        let mut stream = RecordStream::open(&growing).unwrap();
        let mut seen = Vec::new();
        for i in 0..whole.len() {
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(&growing)
                .unwrap();
            std::io::Write::write_all(&mut f, &whole[i..i + 1]).unwrap();
            stream.poll(|t, b| seen.push((t, b.len()))).unwrap();
        }
        stream.finish(|t, b| seen.push((t, b.len()))).unwrap();
        let sizes: Vec<(RecordedTopic, usize)> = rec
            .in_order()
            .into_iter()
            .map(|(t, i)| (t, rec.payload(t, i).unwrap().len()))
            .collect();
        assert_eq!(seen, sizes);
        assert_eq!(rec.count(RecordedTopic::Command), 2);
        assert_eq!(
            rec.in_order(),
            [
                (RecordedTopic::Command, 0),
                (RecordedTopic::Wrist, 0),
                (RecordedTopic::Command, 1)
            ]
        );
        assert_eq!(
            rec.message::<JointCommand>(RecordedTopic::Command, 1),
            Some(command(1, -2.0))
        );
        assert_eq!(
            rec.message::<DepthFrame>(RecordedTopic::Wrist, 0),
            Some(frame)
        );
        assert_eq!(rec.message::<DepthFrame>(RecordedTopic::Wrist, 1), None);
        assert_eq!(rec.message::<RobotState>(RecordedTopic::Command, 0), None);

        // The stamp is wall time: only other bytes make two messages differ.
        let mut later = command(1, -2.0);
        later.header.stamp_ns += 5;
        let recorded = rec.payload(RecordedTopic::Command, 1).unwrap();
        assert_eq!(first_difference(recorded, message_bytes(&later)), None);
        later.tau[3] = 0.0;
        let tau3 = core::mem::offset_of!(JointCommand, tau) + 3 * 8;
        let at = first_difference(recorded, message_bytes(&later));
        assert!(at.is_some_and(|b| (tau3..tau3 + 8).contains(&b)), "{at:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn broken_and_foreign_files_are_refused_with_the_reason() {
        let dir = std::env::temp_dir().join(format!("rec-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("b.rec");

        std::fs::write(&path, b"hello").unwrap();
        let e = Recording::open(&path).err().unwrap().to_string();
        assert!(e.contains("b.rec") && e.contains("not a recording"), "{e}");

        let mut w =
            RecordWriter::create(&path, &RecordingHeader::new(episode(), vec![], vec![])).unwrap();
        w.tap(RecordedTopic::Command, message_bytes(&command(0, 1.0)));
        w.finish().unwrap();
        let whole = std::fs::read(&path).unwrap();
        std::fs::write(&path, &whole[..whole.len() - 3]).unwrap();
        let e = Recording::open(&path).err().unwrap().to_string();
        assert!(e.contains("robot/command record is cut off"), "{e}");

        let mut header = RecordingHeader::new(episode(), vec![], vec![]);
        header.topics[1].size += 8;
        RecordWriter::create(&path, &header)
            .unwrap()
            .finish()
            .unwrap();
        let e = Recording::open(&path).err().unwrap().to_string();
        assert!(
            e.contains("topic robot/command was recorded as") && e.contains("this build has"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
