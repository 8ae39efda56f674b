//! Rendering off the 1 kHz thread: a robot side's cameras render on a thread of their own,
//! from a snapshot of the scene that the 1 kHz thread hands over at each camera tick.
//!
//! A frame pair takes a large part of a tick to render, or more: on the 1 kHz thread it made
//! camera ticks overrun. So at a camera tick the 1 kHz thread only copies what the cameras
//! need ([`crate::RobotHardware::snapshot`]: for the simulator the poses of the moving bodies
//! and the ground truth, for the model driver the wrist camera's pose) into the free buffer of
//! a triple buffer (`triple_buffer`) and publishes it: a swap of indices, wait-free, no lock,
//! no allocation. The render thread takes the newest snapshot, renders both cameras
//! ([`CameraRenderer::render`]), stamps both frames with the snapshot's tick (the tick whose
//! scene they show), and publishes them and whatever goes with them
//! ([`CameraRenderer::frames_sent`]: the simulator's ground truth) on an iceoryx2 node of its
//! own, since the `ipc` service's ports cannot move between threads.
//!
//! Nothing waits for the render thread: a snapshot it has not taken when the next camera tick
//! publishes is overwritten (the newest wins) and counted as a dropped frame pair, so every
//! snapshot handed over is either published or counted. At the end of the episode the loop
//! stops the thread, which renders the snapshot still pending, before the end is announced.
//!
//! A render thread that fails (an error or a panic) raises a flag that the 1 kHz loop reads
//! on every tick ([`RenderThread::failure`]); the loop then ends the episode with the thread's
//! error. The thread runs under normal scheduling (it would otherwise inherit the 1 kHz
//! thread's SCHED_FIFO and compete with it), on the CPUs `--render-cpus` gives, if any.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock, mpsc};
use std::thread::{self, JoinHandle, Thread};
use std::time::{Duration, Instant};

use services::clock::monotonic_ns;
use services::process::BodyError;
use services::realtime::normal_thread;
use services::{Instance, LatencyHistogram, OpenError, Participant, ProcessReport, ShutdownFlag};
use shared_types::DepthFrame;
use triple_buffer::{Input, Output};

use crate::episode::EpisodeConfig;
use crate::ports::{CameraPorts, frame_buffers};

/// A robot side's two cameras as its render thread drives them: what a hardware driver
/// author implements besides [`crate::RobotHardware`].
///
/// [`crate::RobotHardware::cameras`] makes one before tick 0; the loop moves it onto the
/// render thread, which calls [`open_ports`](Self::open_ports) once, then for each snapshot
/// taken [`render`](Self::render) and, after both frames went out,
/// [`frames_sent`](Self::frames_sent); [`report`](Self::report) at the end. None of these
/// runs on the 1 kHz thread, and none delays it.
pub trait CameraRenderer: Send + 'static {
    /// What the cameras need of the scene at a camera tick, filled in place by
    /// [`crate::RobotHardware::snapshot`] on the 1 kHz thread (so it must not need to
    /// allocate: buffers of a fixed size, made by [`scene_buffer`](Self::scene_buffer)).
    type Scene: Clone + Send + 'static;

    /// What the render thread publishes besides the frames (`()` for nothing), opened on
    /// its own node.
    type Ports;

    /// An empty scene with its buffers allocated; the hand-off keeps three clones of it.
    fn scene_buffer(&self) -> Self::Scene;

    /// Opens [`Ports`](Self::Ports) on the render thread's node, once before the first frame.
    fn open_ports(&mut self, participant: &Participant) -> Result<Self::Ports, OpenError>;

    /// Renders both cameras as `scene` shows the world into `wrist` and `global`: depth,
    /// geometry, the camera pose at the exposure, the arm. The loop stamps the tick.
    fn render(
        &mut self,
        scene: &Self::Scene,
        wrist: &mut DepthFrame,
        global: &mut DepthFrame,
    ) -> Result<(), BodyError>;

    /// Both frames of `scene` went out: the place for anything published with them (the
    /// simulator's ground truth).
    fn frames_sent(
        &mut self,
        scene: &Self::Scene,
        ports: &mut Self::Ports,
    ) -> Result<(), BodyError> {
        let _ = (scene, ports);
        Ok(())
    }

    /// Adds the renderer's own counters to the process report at the end of the episode.
    fn report(&self, report: &mut ProcessReport) {
        let _ = report;
    }
}

/// One camera tick's hand-off: the tick, when it was taken, and the scene.
#[derive(Debug, Clone)]
pub struct Snapshot<S> {
    /// The tick whose scene this is; both frames are stamped with it.
    pub tick: u64,
    /// `CLOCK_MONOTONIC` when the 1 kHz thread handed it over, ns.
    pub taken_ns: u64,
    /// What the cameras need.
    pub scene: S,
}

/// The render thread failed to start, failed, or did not finish.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RenderError {
    /// The operating system refused to create the thread.
    #[error("cannot create the render thread: {0}")]
    Spawn(String),
    /// It failed before its first frame: its node, its ports, or the wait for perception's
    /// subscription to the wrist camera.
    #[error("the render thread could not start: {0}")]
    Start(String),
    /// It did not say it was ready within the bound.
    #[error("the render thread was not ready after {waited_ms} ms")]
    NotReady {
        /// How long we waited.
        waited_ms: u64,
    },
    /// It failed (an error, or a panic) during the episode.
    #[error("the render thread failed: {0}")]
    Failed(String),
    /// It did not finish within the bound after it was told to stop.
    #[error("the render thread did not finish within {waited_ms} ms of being told to stop")]
    Hung {
        /// How long we waited.
        waited_ms: u64,
    },
}

/// What the render thread shares with the 1 kHz loop besides the triple buffer: flags only.
#[derive(Debug, Default)]
struct Shared {
    /// Set by the loop: render what is pending, then end.
    stop: AtomicBool,
    /// Set by the thread when it failed, after `error`.
    failed: AtomicBool,
    /// Set by the thread when it is about to end.
    done: AtomicBool,
    /// Why it failed, set once before `failed`.
    error: OnceLock<String>,
}

/// What the render thread measured.
pub struct RenderStats {
    /// Frame pairs rendered and published.
    pub frames: u64,
    /// Time to render one pair.
    pub render: LatencyHistogram,
    /// From the hand-over at the camera tick to the pair (and what goes with it) published.
    pub delivery: LatencyHistogram,
    /// The scheduling the thread got, one line per setting.
    pub realtime: Vec<String>,
}

impl RenderStats {
    fn new() -> Self {
        Self {
            frames: 0,
            render: LatencyHistogram::new("camera render"),
            delivery: LatencyHistogram::new("camera tick->frames"),
            realtime: Vec::new(),
        }
    }

    /// Adds the frames, the two histograms and the thread's scheduling to `r`.
    pub fn report(&self, r: &mut ProcessReport) {
        r.count("frames", self.frames);
        r.latency.push(self.render.summary());
        r.latency.push(self.delivery.summary());
        r.realtime.extend(self.realtime.iter().cloned());
    }
}

/// What the render thread left when it ended.
pub struct RenderOutcome<R> {
    /// The renderer, for its report (`None` when the thread did not finish).
    pub renderer: Option<R>,
    /// Its measurements (`None` when the thread did not finish).
    pub stats: Option<RenderStats>,
    /// Why it ended early, if it did.
    pub error: Option<RenderError>,
}

/// What the thread returns.
struct Finished<R> {
    renderer: R,
    stats: RenderStats,
}

/// Where the render thread joins the set and whom it waits for.
struct Start {
    instance: Instance,
    node: String,
    cfg: EpisodeConfig,
    wait_for_peers: bool,
    stop: ShutdownFlag,
}

/// Longest sleep of an idle render thread, so it sees a stop without a wake-up.
const IDLE_SLICE: Duration = Duration::from_millis(20);

/// The render thread of an episode and the 1 kHz thread's end of the hand-off.
pub struct RenderThread<R: CameraRenderer> {
    input: Input<Snapshot<R::Scene>>,
    shared: Arc<Shared>,
    ready: mpsc::Receiver<Result<(), String>>,
    thread: Thread,
    handle: Option<JoinHandle<Finished<R>>>,
}

impl<R: CameraRenderer> RenderThread<R> {
    /// Starts the render thread of `renderer`: it leaves SCHED_FIFO (and goes to
    /// `cfg.render_cpus`), creates node `node` of `instance`, opens the camera ports and the
    /// renderer's, and with `wait_for_peers` waits (bounded by `cfg.startup_timeout`) for
    /// perception to subscribe to the wrist camera when it is a peer. [`Self::wait_ready`]
    /// tells how that went. Allocates (start-up only).
    pub fn start(
        renderer: R,
        instance: &Instance,
        node: &str,
        cfg: &EpisodeConfig,
        wait_for_peers: bool,
        stop: &ShutdownFlag,
    ) -> Result<Self, RenderError> {
        let first = Snapshot {
            tick: 0,
            taken_ns: 0,
            scene: renderer.scene_buffer(),
        };
        let (input, output) = triple_buffer::triple_buffer(&first);
        let shared = Arc::new(Shared::default());
        let (ready_tx, ready) = mpsc::sync_channel(1);
        let start = Start {
            instance: instance.clone(),
            node: node.to_owned(),
            cfg: cfg.clone(),
            wait_for_peers,
            stop: stop.clone(),
        };
        let theirs = Arc::clone(&shared);
        let handle = thread::Builder::new()
            .name("render".to_owned())
            .spawn(move || thread_main(renderer, output, &theirs, start, ready_tx))
            .map_err(|e| RenderError::Spawn(e.to_string()))?;
        Ok(Self {
            input,
            shared,
            ready,
            thread: handle.thread().clone(),
            handle: Some(handle),
        })
    }

    /// Waits (bounded by `timeout`) until the thread has opened its ports and its peers are
    /// there, or says why not.
    pub fn wait_ready(&mut self, timeout: Duration) -> Result<(), RenderError> {
        match self.ready.recv_timeout(timeout) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(RenderError::Start(e)),
            Err(mpsc::RecvTimeoutError::Timeout) => Err(RenderError::NotReady {
                waited_ms: timeout.as_millis() as u64,
            }),
            // It ended without a word: it panicked before it was ready.
            Err(mpsc::RecvTimeoutError::Disconnected) => Err(RenderError::Start(
                self.error_text()
                    .unwrap_or("it ended before it was ready")
                    .to_owned(),
            )),
        }
    }

    /// Hands the scene of camera tick `tick` over: `fill` writes it in place (every field:
    /// the buffer holds an older scene), then it is published and the thread woken. Returns
    /// true when the previous snapshot was never taken (it is dropped). Wait-free, no lock,
    /// no allocation: for the 1 kHz thread.
    pub fn hand_over(&mut self, tick: u64, fill: impl FnOnce(&mut R::Scene)) -> bool {
        let snapshot = self.input.input_buffer_mut();
        snapshot.tick = tick;
        fill(&mut snapshot.scene);
        snapshot.taken_ns = monotonic_ns();
        let dropped = self.input.publish();
        // A futex wake at most, no lock (std's thread parker).
        self.thread.unpark();
        dropped
    }

    /// The thread's failure, once it has failed: one atomic load while it has not (for the
    /// 1 kHz thread, every tick).
    pub fn failure(&self) -> Option<RenderError> {
        if !self.shared.failed.load(Ordering::Acquire) {
            return None;
        }
        Some(RenderError::Failed(
            self.error_text().unwrap_or("no reason given").to_owned(),
        ))
    }

    fn error_text(&self) -> Option<&str> {
        self.shared.error.get().map(String::as_str)
    }

    /// Tells the thread to render what is pending and end, and waits for it (bounded by
    /// `timeout`; a thread that does not end is left behind and reported as hung).
    pub fn finish(mut self, timeout: Duration) -> RenderOutcome<R> {
        match self.stop_and_join(timeout) {
            Some(Ok(Finished { renderer, stats })) => RenderOutcome {
                error: self.failure(),
                renderer: Some(renderer),
                stats: Some(stats),
            },
            Some(Err(())) => RenderOutcome {
                renderer: None,
                stats: None,
                error: Some(RenderError::Failed(
                    self.error_text().unwrap_or("it panicked").to_owned(),
                )),
            },
            None => RenderOutcome {
                renderer: None,
                stats: None,
                error: Some(RenderError::Hung {
                    waited_ms: timeout.as_millis() as u64,
                }),
            },
        }
    }

    /// Stops the thread and joins it if it ends within `timeout`: `None` if it did not
    /// (or was joined before), `Some(Err)` if it died in a way that escaped its own guard.
    fn stop_and_join(&mut self, timeout: Duration) -> Option<Result<Finished<R>, ()>> {
        let handle = self.handle.take()?;
        self.shared.stop.store(true, Ordering::Release);
        self.thread.unpark();
        let start = Instant::now();
        while !self.shared.done.load(Ordering::Acquire) {
            if start.elapsed() >= timeout {
                tracing::warn!(
                    "the render thread did not end within {} ms; leaving it behind",
                    timeout.as_millis()
                );
                return None;
            }
            thread::sleep(Duration::from_millis(1));
        }
        Some(handle.join().map_err(|_| ()))
    }
}

impl<R: CameraRenderer> Drop for RenderThread<R> {
    /// An episode that ended before [`RenderThread::finish`] (a start-up error) still stops
    /// its render thread, so its node and ports close.
    fn drop(&mut self) {
        let _ = self.stop_and_join(Duration::from_secs(2));
    }
}

/// The thread: runs the render loop, turns an error or a panic into the shared flag.
fn thread_main<R: CameraRenderer>(
    mut renderer: R,
    mut output: Output<Snapshot<R::Scene>>,
    shared: &Shared,
    start: Start,
    ready: mpsc::SyncSender<Result<(), String>>,
) -> Finished<R> {
    let mut stats = RenderStats::new();
    let result = catch_unwind(AssertUnwindSafe(|| {
        render_loop(
            &mut renderer,
            &mut output,
            shared,
            &start,
            &ready,
            &mut stats,
        )
    }));
    let error = match result {
        Ok(Ok(())) => None,
        Ok(Err(e)) => Some(e.to_string()),
        Err(panic) => Some(format!("it panicked: {}", panic_text(panic.as_ref()))),
    };
    if let Some(e) = error {
        tracing::error!("render thread: {e}");
        let _ = shared.error.set(e);
        shared.failed.store(true, Ordering::Release);
    }
    shared.done.store(true, Ordering::Release);
    Finished { renderer, stats }
}

/// The message of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

/// Joins the set, says it is ready, then renders each snapshot taken until told to stop.
fn render_loop<R: CameraRenderer>(
    renderer: &mut R,
    output: &mut Output<Snapshot<R::Scene>>,
    shared: &Shared,
    start: &Start,
    ready: &mpsc::SyncSender<Result<(), String>>,
    stats: &mut RenderStats,
) -> Result<(), BodyError> {
    stats.realtime = normal_thread("render thread", start.cfg.render_cpus.as_ref());
    let opened = (|| -> Result<_, BodyError> {
        let participant = Participant::new(&start.instance, &start.node)?;
        let cameras = CameraPorts::open(&participant)?;
        let ports = renderer.open_ports(&participant)?;
        if start.wait_for_peers {
            cameras.wait_for_peers(&start.cfg, &start.stop)?;
        }
        Ok((participant, cameras, ports))
    })();
    // Dropped in reverse order: the ports before the node.
    let (_participant, mut cameras, mut ports) = match opened {
        Ok(o) => o,
        Err(e) => {
            let _ = ready.send(Err(e.to_string()));
            return Err(e);
        }
    };
    let (mut wrist, mut global) = frame_buffers()?;
    let _ = ready.send(Ok(()));
    let mut stopping = false;
    loop {
        if output.update() {
            let snapshot = output.output_buffer();
            let t0 = monotonic_ns();
            renderer.render(&snapshot.scene, &mut wrist, &mut global)?;
            wrist.header.tick = snapshot.tick;
            global.header.tick = snapshot.tick;
            stats.render.record_ns(monotonic_ns().saturating_sub(t0));
            cameras.send(&wrist, &global)?;
            renderer.frames_sent(&snapshot.scene, &mut ports)?;
            stats
                .delivery
                .record_ns(monotonic_ns().saturating_sub(snapshot.taken_ns));
            stats.frames += 1;
        } else if stopping {
            return Ok(());
        } else if shared.stop.load(Ordering::Acquire) {
            // Everything published before the stop is visible now: one more look.
            stopping = true;
        } else {
            thread::park_timeout(IDLE_SLICE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use services::topics;
    use shared_types::CameraId;

    /// A renderer that fills the frames with the scene's value, after `delay`, and fails or
    /// panics at its `fail_at`-th frame.
    struct Fake {
        delay: Duration,
        fail_at: Option<u64>,
        panic: bool,
        rendered: u64,
    }

    impl Fake {
        fn new(delay_ms: u64) -> Self {
            Self {
                delay: Duration::from_millis(delay_ms),
                fail_at: None,
                panic: false,
                rendered: 0,
            }
        }
    }

    impl CameraRenderer for Fake {
        type Scene = [f32; 4];
        type Ports = ();

        fn scene_buffer(&self) -> [f32; 4] {
            [0.0; 4]
        }

        fn open_ports(&mut self, _: &Participant) -> Result<(), OpenError> {
            Ok(())
        }

        fn render(
            &mut self,
            scene: &[f32; 4],
            wrist: &mut DepthFrame,
            global: &mut DepthFrame,
        ) -> Result<(), BodyError> {
            self.rendered += 1;
            if self.fail_at == Some(self.rendered) {
                if self.panic {
                    panic!("the camera fell off");
                }
                return Err("the camera stopped answering".into());
            }
            thread::sleep(self.delay);
            wrist.depth[0] = scene[0];
            global.depth[0] = scene[0];
            Ok(())
        }
    }

    fn config() -> EpisodeConfig {
        EpisodeConfig {
            ticks: 0,
            camera_period_ticks: 1,
            seed: 0,
            peers: Vec::new(),
            peer_timeout: Duration::from_secs(2),
            planner_timeout: Duration::from_secs(2),
            startup_timeout: Duration::from_secs(2),
            fail_at_tick: None,
            inject: None,
            render_cpus: None,
        }
    }

    fn instance(test: &str) -> Instance {
        Instance::new(&format!("render-{test}-{}", std::process::id())).unwrap()
    }

    fn started(fake: Fake, instance: &Instance) -> RenderThread<Fake> {
        let stop = ShutdownFlag::never();
        let mut render =
            RenderThread::start(fake, instance, "robot-cameras", &config(), false, &stop).unwrap();
        render.wait_ready(Duration::from_secs(10)).unwrap();
        render
    }

    #[test]
    fn every_snapshot_is_published_or_counted_dropped_and_frames_carry_its_tick() {
        let instance = instance("all");
        let watcher = Participant::new(&instance, "watcher").unwrap();
        let rx = watcher.receiver(&topics::CAMERA_WRIST).unwrap();
        // Rendering takes 5 ms, snapshots come every millisecond: most are overwritten.
        let mut render = started(Fake::new(5), &instance);
        rx.connect(Duration::from_secs(10), &ShutdownFlag::never())
            .unwrap();
        let mut dropped = 0;
        for tick in 0..60u64 {
            dropped += u64::from(render.hand_over(tick, |s| *s = [tick as f32; 4]));
            thread::sleep(Duration::from_millis(1));
        }
        let outcome = render.finish(Duration::from_secs(10));
        assert_eq!(outcome.error, None);
        let stats = outcome.stats.unwrap();
        assert_eq!(stats.frames + dropped, 60, "{} + {dropped}", stats.frames);
        assert!(
            dropped > 0 && stats.frames > 1,
            "{} {dropped}",
            stats.frames
        );
        assert_eq!(stats.render.count(), stats.frames);
        // The frames show the scene of the tick they are stamped with, newest last: the
        // snapshot pending at the stop went out too.
        let mut last = None;
        while let Some(frame) = rx.try_recv().unwrap() {
            assert_eq!(frame.depth[0], frame.header.tick as f32);
            assert_eq!(frame.camera(), Ok(CameraId::Wrist));
            last = Some(frame.header.tick);
        }
        assert_eq!(last, Some(59));
    }

    #[test]
    fn an_idle_thread_takes_each_snapshot_and_drops_none() {
        let instance = instance("idle");
        let mut render = started(Fake::new(0), &instance);
        let mut dropped = 0;
        for tick in 0..20u64 {
            dropped += u64::from(render.hand_over(tick, |s| *s = [1.0; 4]));
            // Far longer than a render: the thread has taken it (a pause, not a bound).
            let start = Instant::now();
            while !render.input.consumed() && start.elapsed().as_secs() < 5 {
                thread::sleep(Duration::from_millis(1));
            }
            thread::sleep(Duration::from_millis(5));
        }
        let stats = render.finish(Duration::from_secs(10)).stats.unwrap();
        assert_eq!((stats.frames, dropped), (20, 0));
    }

    /// Waits (bounded) until the thread reports a failure.
    fn failure_of(render: &RenderThread<Fake>) -> RenderError {
        let start = Instant::now();
        loop {
            if let Some(e) = render.failure() {
                return e;
            }
            assert!(start.elapsed() < Duration::from_secs(10), "no failure seen");
            thread::sleep(Duration::from_millis(1));
        }
    }

    #[test]
    fn a_render_error_raises_the_flag_with_its_reason() {
        let instance = instance("error");
        let mut fake = Fake::new(0);
        fake.fail_at = Some(3);
        let mut render = started(fake, &instance);
        assert_eq!(render.failure(), None);
        for tick in 0..3u64 {
            render.hand_over(tick, |_| ());
            thread::sleep(Duration::from_millis(20));
        }
        let e = failure_of(&render);
        assert_eq!(
            e,
            RenderError::Failed("the camera stopped answering".to_owned())
        );
        assert!(e.to_string().contains("render thread"), "{e}");
        let outcome = render.finish(Duration::from_secs(10));
        assert_eq!(outcome.error, Some(e));
        assert_eq!(outcome.stats.map(|s| s.frames), Some(2));
    }

    #[test]
    fn a_render_panic_raises_the_flag_and_names_the_panic() {
        let instance = instance("panic");
        let mut fake = Fake::new(0);
        fake.fail_at = Some(1);
        fake.panic = true;
        let mut render = started(fake, &instance);
        render.hand_over(0, |_| ());
        let e = failure_of(&render);
        assert!(
            e.to_string().contains("panicked: the camera fell off"),
            "{e}"
        );
        // Its node and ports are gone with it; finishing still reports it.
        assert_eq!(render.finish(Duration::from_secs(10)).error, Some(e));
    }
}
