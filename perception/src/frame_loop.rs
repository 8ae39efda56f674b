//! The loop: one `PredicateBelief` for every wrist frame, stamped with the frame's tick,
//! carrying the geometry of that frame; and the global frames a survey asks for, averaged
//! into one `CoarseBolts` ([`crate::survey`]).

use std::time::Duration;

use services::clock::monotonic_ns;
use services::inject::{InjectKind, Injection};
use services::metrics::SequenceCount;
use services::process::{BodyError, ProcessContext};
use services::trace::{Hop, Phase};
use services::{EpisodeFollower, LatencyHistogram, topics};
use shared_types::{CoarseBolts, DepthFrame, PredicateBelief, SurveyRequest};

use crate::depth_stats::{MIN_VALID_FRACTION, belief_without_model};
use crate::geometry::{FrameError, WristGeometry};
use crate::global_bolts::GlobalBoltsConfig;
use crate::neural::{ModelError, NeuralPredicates};
use crate::survey::Survey;

const WAIT_SLICE: Duration = Duration::from_millis(50);

/// What one wrist frame gave.
#[derive(Debug)]
pub struct FrameBelief {
    /// The belief to publish.
    pub belief: PredicateBelief,
    /// Why the frame's geometry could not be read, if it could not (the belief then has
    /// `NO_BOLT` and no obstacles).
    pub geometry_refused: Option<FrameError>,
    /// Why the nets gave no answer, if they did not (the predicates are then the
    /// uninformed prior, with `NO_MODEL` and `LOW_CONFIDENCE`).
    pub nets_refused: Option<ModelError>,
}

/// The belief about one wrist frame: the bolt offset, its uncertainty and the obstacles from
/// `geometry` (`NO_BOLT` cleared when the head is found), the neural predicates from `nets`
/// on the frame's pillar grid, and the frame's valid-pixel fraction. A frame with too few
/// valid pixels, or without the pack top in view, is not shown to the nets: its predicates
/// stay the uninformed prior, with `LOW_CONFIDENCE`.
pub fn belief_for_frame(
    frame: &DepthFrame,
    geometry: &mut WristGeometry,
    nets: &mut NeuralPredicates,
) -> FrameBelief {
    let mut belief = belief_without_model(frame);
    let geometry_refused = match geometry.estimate(frame) {
        Ok(scene) => {
            scene.write_into(&mut belief);
            None
        }
        Err(e) => Some(e),
    };
    let mut nets_refused = None;
    if geometry_refused.is_none()
        && belief.valid_fraction >= MIN_VALID_FRACTION
        && let Err(e) = nets.apply(frame.header.tick, geometry, &mut belief)
    {
        belief.flags |= shared_types::belief_flags::LOW_CONFIDENCE;
        nets_refused = Some(e);
    }
    FrameBelief {
        belief,
        geometry_refused,
        nets_refused,
    }
}

/// The global camera's side of the loop: survey requests and the frames they take.
struct GlobalSide {
    frames: services::Receiver<DepthFrame>,
    requests: services::Receiver<SurveyRequest>,
    answers: services::Sender<CoarseBolts>,
    survey: Survey,
    seq: SequenceCount,
    /// Tick of the newest global frame taken.
    last_tick: Option<u64>,
    surveys: u64,
}

impl GlobalSide {
    /// Takes every global frame that has arrived. Before each frame the requests are read
    /// again: a request sent before a frame was rendered is always seen before that frame.
    fn drain(&mut self) -> Result<(), BodyError> {
        while self.take_one()? {}
        Ok(())
    }

    /// Reads the requests, then takes one global frame if one is there.
    fn take_one(&mut self) -> Result<bool, BodyError> {
        while let Some(r) = self.requests.try_recv()? {
            if let Some(answer) = self.survey.start(&r) {
                self.answers.send(&answer)?;
            }
        }
        let survey = &mut self.survey;
        let Some((seq, tick, answer)) = self
            .frames
            .try_recv_with(|f| (f.header.seq, f.header.tick, survey.frame(f)))?
        else {
            return Ok(false);
        };
        self.seq.push(seq);
        self.last_tick = Some(tick);
        if let Some(answer) = answer {
            self.answers.send(&answer)?;
            self.surveys += 1;
        }
        Ok(true)
    }

    /// During a survey, takes the global frames up to the one of `tick` (the robot side
    /// sends it with the wrist frame of that tick) before the wrist frame is answered. The
    /// robot side sends the next frames only after the answer, so no frame of the survey
    /// can be overwritten in the receiver's buffer, however late this process runs: the
    /// survey averages the same frames in every run. Waits at most `timeout` (a robot side
    /// without a global camera), then goes on without it.
    fn catch_up(&mut self, tick: u64, timeout: Duration) -> Result<(), BodyError> {
        self.drain()?;
        if !self.survey.active() {
            return Ok(());
        }
        let deadline = std::time::Instant::now() + timeout;
        while self.last_tick.is_none_or(|t| t < tick) {
            if self.take_one()? {
                continue;
            }
            if !self.frames.wait_for_wakeup(deadline)? {
                tracing::warn!("no global frame of tick {tick}: the survey goes on without it");
                return Ok(());
            }
        }
        Ok(())
    }
}

/// Runs until the episode ends, a stop is requested, or the robot side is lost.
pub fn run(
    ctx: &mut ProcessContext,
    arm: shared_types::ArmId,
    geometry: &mut WristGeometry,
    nets: &mut NeuralPredicates,
    peer_timeout: Duration,
    startup: Duration,
    inject: Option<Injection>,
) -> Result<(), BodyError> {
    let p = &ctx.participant;
    let mut injected = false;
    let wrist_rx = p.receiver(&topics::CAMERA_WRIST)?;
    let global_rx = p.receiver(&topics::CAMERA_GLOBAL)?;
    // Inputs connected before outputs exist: the robot side starts when it sees our outputs.
    wrist_rx.connect(startup, &ctx.stop)?;
    global_rx.connect(startup, &ctx.stop)?;
    let mut belief_tx = p.sender(&topics::BELIEF)?;
    let mut global = GlobalSide {
        frames: global_rx,
        requests: p.receiver(&topics::SURVEY_REQUEST)?,
        answers: p.sender(&topics::COARSE_BOLTS)?,
        survey: Survey::new(GlobalBoltsConfig::default()),
        seq: SequenceCount::default(),
        last_tick: None,
        surveys: 0,
    };
    let mut follower = EpisodeFollower::new(p, &ctx.stop, peer_timeout, startup)?;

    let mut frame_hop = LatencyHistogram::new("frame->perception");
    let mut compute = LatencyHistogram::new("perception compute");
    let mut wrist_frames = 0u64;
    let mut low_confidence = 0u64;
    let mut bolt_frames = 0u64;
    let mut obstacle_frames = 0u64;
    let mut refused_frames = 0u64;
    let mut nets_refused = 0u64;
    // The exact bits of every belief: equal hashes, equal perception of equal runs.
    let mut belief_hash = services::metrics::StreamHash::default();
    // Spans of each frame (wait, perceive, publish), kept until the exit.
    let mut trace = ctx.trace.thread("frame loop");
    let mut wait_start = trace.now();

    let result: Result<(), BodyError> = loop {
        // Drained on every pass, also while idle: iceoryx2 completes a subscriber's connection
        // when it polls, so an input that is never polled can miss its first frames.
        if let Err(e) = global.drain() {
            break Err(e);
        }
        // Analysed in place: a frame is 64 KiB and need not be copied out of shared memory.
        let got = wrist_rx.recv_timeout_with(WAIT_SLICE, |frame| {
            // A camera on another arm or tool than the mount this process was given: its
            // geometry would be wrong, so no belief at all.
            arm.check(&frame.arm)?;
            let took = monotonic_ns();
            let out = belief_for_frame(frame, geometry, nets);
            let perceived = monotonic_ns();
            let stamp = frame.header.stamp_ns;
            Ok::<_, Box<shared_types::ArmMismatch>>((stamp, took, perceived, out))
        });
        match got {
            Ok(Some(Err(e))) => break Err(e.into()),
            Ok(Some(Ok((stamp, took, perceived, out)))) => {
                frame_hop.record_ns(took.saturating_sub(stamp));
                compute.record_ns(perceived.saturating_sub(took));
                let tick = out.belief.header.tick;
                trace.hop(Hop::FrameToPerception, tick, stamp, took);
                trace.span(Phase::WaitFrame, tick, wait_start, took);
                trace.span(Phase::Perceive, tick, took, perceived);
                follower.heard();
                wrist_frames += 1;
                let belief = out.belief;
                if belief.valid_fraction < MIN_VALID_FRACTION {
                    low_confidence += 1;
                }
                if belief.flags & shared_types::belief_flags::NO_BOLT == 0 {
                    bolt_frames += 1;
                }
                if belief.num_obstacles > 0 {
                    obstacle_frames += 1;
                }
                if let Some(e) = out.geometry_refused {
                    refused_frames += 1;
                    if refused_frames == 1 {
                        tracing::warn!("wrist frame of tick {} refused: {e}", belief.header.tick);
                    }
                }
                if let Some(e) = out.nets_refused {
                    nets_refused += 1;
                    if nets_refused == 1 {
                        tracing::warn!("neural predicates refused a frame: {e}");
                    }
                }
                belief_hash.add_u64(belief.header.tick);
                belief_hash.add_f64s(&belief.bolt_offset);
                belief_hash.add_f64s(&[
                    f64::from(belief.target_aim[0]),
                    f64::from(belief.target_clear[0]),
                ]);
                for o in belief.obstacles() {
                    belief_hash.add_f64s(&o.position);
                    belief_hash.add_f64s(&o.half_extent);
                }
                if let Err(e) = global.catch_up(belief.header.tick, peer_timeout) {
                    break Err(e);
                }
                let mut belief = belief;
                if let Some(i) = inject
                    && !injected
                    && belief.header.tick >= i.tick
                {
                    injected = corrupt(&mut belief, i);
                }
                if let Err(e) = belief_tx.send(&belief) {
                    break Err(e.into());
                }
                let published = trace.now();
                trace.span(Phase::PublishBelief, tick, perceived, published);
                trace.span(Phase::Tick, tick, wait_start, published);
                wait_start = published;
            }
            Ok(None) => match follower.keep_waiting() {
                Ok(true) => {}
                Ok(false) => break Ok(()),
                Err(e) => break Err(e.into()),
            },
            Err(e) => break Err(e.into()),
        }
    };

    // The last global frame may have arrived after the last wrist frame was answered.
    while let Ok(Some(seq)) = global.frames.try_recv_with(|f| f.header.seq) {
        global.seq.push(seq);
    }
    ctx.trace.keep(trace);
    let r = &mut ctx.report;
    r.count("wrist_frames", wrist_frames);
    r.count("global_frames", global.seq.received);
    r.count("global_frames_missed", global.seq.missed);
    r.count("surveys", global.surveys);
    r.count("beliefs", wrist_frames);
    r.count("low_confidence_frames", low_confidence);
    r.count("bolt_frames", bolt_frames);
    r.count("obstacle_frames", obstacle_frames);
    r.count("refused_frames", refused_frames);
    r.count("nets_refused_frames", nets_refused);
    r.count("belief_hash", belief_hash.value());
    r.latency = vec![frame_hop.summary(), compute.summary()];
    result
}

/// Acts out an injected fault on the first belief at or after its tick: true once done.
fn corrupt(belief: &mut PredicateBelief, inject: Injection) -> bool {
    match inject.kind {
        InjectKind::NanBelief => belief.bolt_offset[0] = f64::NAN,
        InjectKind::BadProbability => belief.target_aim = [1.5, -0.5],
        _ => return false,
    }
    tracing::warn!(
        "injected {}: the belief about tick {} is corrupt on purpose",
        inject.kind.name(),
        belief.header.tick
    );
    true
}
