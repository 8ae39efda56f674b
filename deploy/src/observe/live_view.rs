//! `disasm run --foxglove [ADDR]`: the episode live over Foxglove's WebSocket protocol, on
//! the channels an MCAP file has (see [`crate::observe::mcap_channels`]).
//!
//! A thread of the launcher, under normal scheduling, subscribes to the set's topics like
//! any other reader of the bus and serves what it reads. The publishers keep iceoryx2's
//! safe overflow: when the viewer falls behind, its oldest unread samples are overwritten,
//! so no process of the set ever waits for it, in lock-step or in real time. The thread
//! wakes at most [`VIEW_RATE_HZ`] times a second (on the wall clock) and serves the newest
//! state, command, frames, belief and truth it finds, and every goal, result, status, task
//! and survey: a lock-step episode runs as fast as it runs, and the viewer sees it at a
//! rate it can draw. It ends with the episode (`sim/control`) or when the run ends. The
//! thread and the server's threads run at nice 10, below the set.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result, anyhow};
use foxglove::Context;
use services::bus::Receiver;
use services::participant::Participant;
use services::{Instance, topics};
use shared_types::{Message, SimControlKind};

use crate::launch::launch_file::LaunchFile;
use crate::launch::supervisor::RunResult;
use crate::observe::arm_frames::ArmFrames;
use crate::observe::episode_setup::EpisodeSetup;
use crate::observe::mcap_channels::EpisodeChannels;
use crate::observe::scene_entities::Scene;

/// The address `--foxglove` serves on without one given.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// How often the viewer is sent the newest of what arrived, per second of wall time.
pub const VIEW_RATE_HZ: u32 = 30;

/// What the live view served.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveSummary {
    /// Wake-ups that served something.
    pub updates: u64,
    /// Robot states read from the bus (most are skipped by the throttle).
    pub states_read: u64,
    /// Robot states served.
    pub states_served: u64,
}

/// The running live view.
pub struct LiveView {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Result<LiveSummary>>,
}

/// The newest message of a topic since the last wake-up.
fn newest<T: Message>(rx: &Receiver<T>, read: &mut u64) -> Result<Option<T>> {
    let mut last = None;
    while let Some(m) = rx.try_recv().map_err(|e| anyhow!("{e}"))? {
        *read += 1;
        last = Some(m);
    }
    Ok(last)
}

/// Every message of a topic since the last wake-up.
fn each<T: Message>(rx: &Receiver<T>, mut f: impl FnMut(&T)) -> Result<()> {
    while let Some(m) = rx.try_recv().map_err(|e| anyhow!("{e}"))? {
        f(&m);
    }
    Ok(())
}

impl LiveView {
    /// Starts serving the episode of `launch` (run as `instance`) on `addr`; returns once
    /// the server listens, or with the reason it cannot.
    pub fn start(launch: &LaunchFile, instance: &Instance, addr: SocketAddr) -> Result<Self> {
        let sim = launch
            .processes
            .iter()
            .find(|p| p.name == crate::launch::record::SIMULATOR)
            .with_context(|| {
                format!("--foxglove: {} has no 'sim' process to show", launch.source)
            })?;
        let binary = crate::launch::binaries::resolve_binary(&sim.binary)?;
        let setup = EpisodeSetup::from_simulator(&binary, &sim.args)
            .context("--foxglove: the episode's world")?;
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<()>>();
        let instance = instance.clone();
        let thread = std::thread::Builder::new()
            .name("foxglove-live".into())
            .spawn({
                let stop = stop.clone();
                move || serve(setup, &instance, addr, &stop, ready_tx)
            })
            .context("starting the live view's thread")?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self { stop, thread }),
            Ok(Err(e)) => {
                let _ = thread.join();
                Err(e)
            }
            Err(_) => Err(match thread.join() {
                Ok(Err(e)) => e,
                _ => anyhow!("the live view's thread ended before it served"),
            }),
        }
    }

    /// Stops the view (it has usually stopped with the episode) and, as its node has gone
    /// now, counts the instance's leftovers in shared memory again.
    pub fn finish(self, instance: &Instance, result: &mut RunResult) -> Result<LiveSummary> {
        self.stop.store(true, Ordering::Relaxed);
        let summary = self
            .thread
            .join()
            .map_err(|_| anyhow!("the live view's thread panicked"))?;
        if !result.leftovers.is_empty() {
            result.leftovers = services::peers::instance_resources(instance);
        }
        summary
    }
}

fn serve(
    setup: EpisodeSetup,
    instance: &Instance,
    addr: SocketAddr,
    stop: &AtomicBool,
    ready: std::sync::mpsc::Sender<Result<()>>,
) -> Result<LiveSummary> {
    crate::observe::lower_priority("the live view");
    let opened = (|| -> Result<_> {
        let ctx = Context::new();
        let frames = ArmFrames::new(&setup.arm)?;
        let scene = Scene::new(&setup, frames.root());
        let channels = EpisodeChannels::open(&ctx, frames, scene, false)?;
        let server = ctx
            .websocket_server()
            .name("disasm")
            .bind(addr.ip().to_string(), addr.port())
            .start_blocking()
            .with_context(|| format!("--foxglove: cannot serve on {addr}"))?;
        let me = Participant::new(instance, "viewer")?;
        Ok((ctx, channels, server, me))
    })();
    let (_ctx, mut ch, server, me) = match opened {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(anyhow!("{e:#}")));
            return Err(e);
        }
    };
    tracing::info!(
        "Foxglove live view on ws://{addr} (in Foxglove: Open connection, Foxglove WebSocket)"
    );
    let open = |e: services::bus::OpenError| anyhow!("{e}");
    let state = me.receiver(&topics::ROBOT_STATE).map_err(open)?;
    let command = me.receiver(&topics::ROBOT_COMMAND).map_err(open)?;
    let wrist = me.receiver(&topics::CAMERA_WRIST).map_err(open)?;
    let global = me.receiver(&topics::CAMERA_GLOBAL).map_err(open)?;
    let belief = me.receiver(&topics::BELIEF).map_err(open)?;
    let goal = me.receiver(&topics::PRIMITIVE_GOAL).map_err(open)?;
    let result = me.receiver(&topics::PRIMITIVE_RESULT).map_err(open)?;
    let task = me.receiver(&topics::TASK).map_err(open)?;
    let status = me.receiver(&topics::PLANNER_STATUS).map_err(open)?;
    let control = me.receiver(&topics::SIM_CONTROL).map_err(open)?;
    let truth = me.receiver(&topics::TRUTH_STATE).map_err(open)?;
    let survey = me.receiver(&topics::SURVEY_REQUEST).map_err(open)?;
    let bolts = me.receiver(&topics::COARSE_BOLTS).map_err(open)?;

    ch.start(0);
    let period = Duration::from_secs(1) / VIEW_RATE_HZ;
    let mut summary = LiveSummary::default();
    let mut next = Instant::now() + period;
    let mut ended = false;
    while !ended && !stop.load(Ordering::Relaxed) {
        // Sleep on the episode's announcements: the view leaves as soon as it ends.
        let announced = control.wait_for_wakeup(next).unwrap_or(false);
        if !announced && Instant::now() < next {
            continue;
        }
        next = Instant::now() + period;
        let mut read = 0;
        each(&task, |t| ch.task(t))?;
        each(&survey, |s| ch.survey_request(s))?;
        each(&bolts, |b| ch.survey(b))?;
        each(&goal, |g| ch.goal(g))?;
        each(&result, |r| ch.result(r))?;
        each(&status, |s| ch.status(s))?;
        if let Some(s) = newest(&state, &mut summary.states_read)? {
            ch.state(&s);
            summary.states_served += 1;
        }
        if let Some(c) = newest(&command, &mut read)? {
            ch.command(&c);
        }
        for camera in [&wrist, &global] {
            // Frames are large: copy out only the newest.
            if let Some(f) = newest(camera, &mut read)? {
                ch.frame(&f);
            }
        }
        if let Some(b) = newest(&belief, &mut read)? {
            ch.belief(&b);
        }
        if let Some(t) = newest(&truth, &mut read)? {
            ch.truth(&t);
        }
        each(&control, |c| {
            ch.control(c);
            ended |= matches!(
                SimControlKind::from_raw(c.kind),
                Ok(SimControlKind::EpisodeEnd | SimControlKind::Shutdown)
            );
        })?;
        summary.updates += 1;
    }
    drop(me);
    drop(server.stop());
    Ok(summary)
}
