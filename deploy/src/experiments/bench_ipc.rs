//! `disasm bench ipc`: a bare iceoryx2 ping-pong between two processes, with the payloads and
//! the wake-up mechanism of the lock-step tick, measured in the same run as the real set, so
//! the set's overhead over the transport is a ratio rather than a guess.
//!
//! The ping is a `RobotState`, the pong a `JointCommand`, exactly as in a tick. `event` mode
//! sleeps on an iceoryx2 event between messages, as the set does; `spin` mode busy-polls the
//! subscriber, the floor of what the transport can do.

use std::path::PathBuf;
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use services::LatencyHistogram;
use services::clock::monotonic_ns;
use services::machine::Machine;
use shared_types::{JointCommand, NUM_JOINTS, RobotState};

use crate::launch::launch_option::LaunchArgs;
use crate::launch::run_command::run_once;
use crate::launch::summary;
use crate::launch::supervisor::RunOutcome;

/// The benchmarks of `disasm bench`.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCmd {
    /// Bare iceoryx2 ping-pong (event and spin wake-up) against the set's tick round trip,
    /// measured in the same run.
    Ipc {
        /// Round trips per ping-pong mode.
        #[arg(long, default_value_t = 20_000)]
        samples: u64,
        /// The set to compare with.
        #[command(flatten)]
        launch: LaunchArgs,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// An episode of the whole set against the simulator alone stepping the same episode
    /// (`sim drive` of its recording), medians of a few runs and their ratio.
    Episode(crate::experiments::bench_episode::EpisodeBenchArgs),
    /// The echo side of the ping-pong (started by `bench ipc`).
    #[command(hide = true)]
    IpcEcho {
        /// The services' root name the benchmark chose.
        #[arg(long)]
        root: String,
        /// How to wait for the ping.
        #[arg(long, value_enum)]
        wakeup: Wakeup,
    },
}

/// `disasm bench`: runs the benchmark asked for.
pub fn command(bench: &BenchCmd) -> Result<ExitCode> {
    match bench {
        BenchCmd::Ipc {
            samples,
            launch,
            json,
        } => compare_with_the_set(*samples, launch, json.as_ref()),
        BenchCmd::IpcEcho { root, wakeup } => echo(root, *wakeup).map(|()| ExitCode::SUCCESS),
        BenchCmd::Episode(args) => crate::experiments::bench_episode::command(args),
    }
}

/// `disasm bench ipc`: both ping-pongs, then one run of the set; prints the latency table
/// and the ratio of the set's tick round trip to the bare event ping-pong.
fn compare_with_the_set(
    samples: u64,
    launch: &LaunchArgs,
    json: Option<&PathBuf>,
) -> Result<ExitCode> {
    let machine = Machine::detect();
    println!("machine: {machine}");
    let event = ping_pong(samples, Wakeup::Event)?.summary();
    let spin = ping_pong(samples, Wakeup::Spin)?.summary();
    let (result, _) = run_once(&launch.load()?, None, None)?;
    if result.outcome != RunOutcome::Completed {
        bail!(
            "the set did not complete: {}",
            summary::outcome_text(&result.outcome)
        );
    }
    let hops = summary::hops(&result.reports);
    let tick = hops
        .iter()
        .find(|h| h.name == "tick round trip")
        .cloned()
        .context("the simulator reported no tick round trip")?;
    let mut table = vec![event.clone(), spin.clone()];
    table.extend(hops.iter().cloned());
    println!("{}", summary::latency_table(&table));
    let ratio = tick.p50_us / event.p50_us;
    println!(
        "tick round trip p50 / bare event ping-pong p50 = {:.1} us / {:.1} us = {ratio:.2}x (goal: at most 3x)",
        tick.p50_us, event.p50_us
    );
    if let Some(path) = json {
        let out = serde_json::json!({
            "machine": machine,
            "bare_event": event,
            "bare_spin": spin,
            "hops": hops,
            "ratio_tick_p50_over_bare_event_p50": ratio,
        });
        std::fs::write(path, serde_json::to_string_pretty(&out)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// How a side waits for the other's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Wakeup {
    /// Sleep on an iceoryx2 event (what the set does).
    Event,
    /// Busy-poll the subscriber.
    Spin,
}

/// Tick value that tells the echo side to exit.
const STOP_TICK: u64 = u64::MAX;
/// Longest wait for the other side before the benchmark gives up.
const TIMEOUT: Duration = Duration::from_secs(5);

struct Ends<
    Tx: ZeroCopySend + core::fmt::Debug + 'static,
    Rx: ZeroCopySend + core::fmt::Debug + 'static,
> {
    publisher: Publisher<ipc::Service, Tx, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, Rx, ()>,
    listener: Listener<ipc::Service>,
    rx_factory:
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Rx, ()>,
}

fn open<Tx, Rx>(node: &Node<ipc::Service>, tx_name: &str, rx_name: &str) -> Result<Ends<Tx, Rx>>
where
    Tx: ZeroCopySend + core::fmt::Debug + Copy + 'static,
    Rx: ZeroCopySend + core::fmt::Debug + Copy + 'static,
{
    let name = |n: &str| ServiceName::new(n).map_err(|e| anyhow!("service name {n}: {e:?}"));
    let tx = node
        .service_builder(&name(tx_name)?)
        .publish_subscribe::<Tx>()
        .open_or_create()
        .map_err(|e| anyhow!("{tx_name}: {e:?}"))?;
    let rx = node
        .service_builder(&name(rx_name)?)
        .publish_subscribe::<Rx>()
        .open_or_create()
        .map_err(|e| anyhow!("{rx_name}: {e:?}"))?;
    let tx_ev = node
        .service_builder(&name(tx_name)?)
        .event()
        .open_or_create()
        .map_err(|e| anyhow!("{e:?}"))?;
    let rx_ev = node
        .service_builder(&name(rx_name)?)
        .event()
        .open_or_create()
        .map_err(|e| anyhow!("{e:?}"))?;
    Ok(Ends {
        publisher: tx
            .publisher_builder()
            .create()
            .map_err(|e| anyhow!("{e:?}"))?,
        notifier: tx_ev
            .notifier_builder()
            .create()
            .map_err(|e| anyhow!("{e:?}"))?,
        subscriber: rx
            .subscriber_builder()
            .create()
            .map_err(|e| anyhow!("{e:?}"))?,
        listener: rx_ev
            .listener_builder()
            .create()
            .map_err(|e| anyhow!("{e:?}"))?,
        rx_factory: rx,
    })
}

impl<Tx, Rx> Ends<Tx, Rx>
where
    Tx: ZeroCopySend + core::fmt::Debug + Copy + 'static,
    Rx: ZeroCopySend + core::fmt::Debug + Copy + 'static,
{
    fn send(&self, msg: Tx, wakeup: Wakeup) -> Result<()> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| anyhow!("loan: {e:?}"))?;
        sample
            .write_payload(msg)
            .send()
            .map_err(|e| anyhow!("send: {e:?}"))?;
        if wakeup == Wakeup::Event {
            self.notifier
                .notify()
                .map_err(|e| anyhow!("notify: {e:?}"))?;
        }
        Ok(())
    }

    fn recv(&self, wakeup: Wakeup) -> Result<Rx> {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            if let Some(s) = self
                .subscriber
                .receive()
                .map_err(|e| anyhow!("receive: {e:?}"))?
            {
                return Ok(*s.payload());
            }
            let now = Instant::now();
            if now >= deadline {
                bail!("the other side did not answer within {TIMEOUT:?}");
            }
            if wakeup == Wakeup::Event {
                self.listener
                    .timed_wait(|_| {}, deadline - now)
                    .map_err(|e| anyhow!("wait: {e:?}"))?;
            } else {
                core::hint::spin_loop();
            }
        }
    }
}

fn node() -> Result<Node<ipc::Service>> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("iceoryx2 node: {e:?}"))
}

/// The echo side (a child process): answers each `RobotState` with a `JointCommand` of the
/// same tick until the stop tick arrives.
pub fn echo(root: &str, wakeup: Wakeup) -> Result<()> {
    let node = node()?;
    let ends: Ends<JointCommand, RobotState> =
        open(&node, &format!("{root}/pong"), &format!("{root}/ping"))?;
    loop {
        let state = ends.recv(wakeup)?;
        if state.header.tick == STOP_TICK {
            return Ok(());
        }
        let mut cmd = JointCommand::zero(state.header.tick);
        cmd.tau[0] = state.q[0];
        ends.send(cmd, wakeup)?;
    }
}

/// Runs `samples` round trips against an echo child in `wakeup` mode.
pub fn ping_pong(samples: u64, wakeup: Wakeup) -> Result<LatencyHistogram> {
    let root = format!("disasm-bench/{}-{:?}", std::process::id(), wakeup);
    let node = node()?;
    let ends: Ends<RobotState, JointCommand> =
        open(&node, &format!("{root}/ping"), &format!("{root}/pong"))?;
    let exe = std::env::current_exe().context("locating the disasm executable")?;
    let mode = match wakeup {
        Wakeup::Event => "event",
        Wakeup::Spin => "spin",
    };
    let mut child = Command::new(exe)
        .args(["bench", "ipc-echo", "--root", &root, "--wakeup", mode])
        .stdin(Stdio::null())
        .spawn()
        .context("starting the echo process")?;
    let result = (|| {
        let start = Instant::now();
        while ends.rx_factory.dynamic_config().number_of_publishers() == 0 {
            if start.elapsed() > TIMEOUT {
                bail!("the echo process did not connect within {TIMEOUT:?}");
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        // Let the echo's subscriber and listener appear too.
        std::thread::sleep(Duration::from_millis(50));
        let mut hist = LatencyHistogram::new(match wakeup {
            Wakeup::Event => "bare ping-pong (event)",
            Wakeup::Spin => "bare ping-pong (spin)",
        });
        let warmup = 1000;
        for tick in 0..samples + warmup {
            let state = RobotState::at_rest(tick, [0.1; NUM_JOINTS]);
            let t0 = monotonic_ns();
            ends.send(state, wakeup)?;
            let cmd = ends.recv(wakeup)?;
            if cmd.header.tick != tick {
                bail!("echo answered tick {} to tick {tick}", cmd.header.tick);
            }
            if tick >= warmup {
                hist.record_ns(monotonic_ns() - t0);
            }
        }
        Ok(hist)
    })();
    let _ = ends.send(RobotState::at_rest(STOP_TICK, [0.0; NUM_JOINTS]), wakeup);
    let deadline = Instant::now() + TIMEOUT;
    while Instant::now() < deadline {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    result
}
