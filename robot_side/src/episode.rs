//! One episode of a robot side: how long, how often the cameras fire, whom to wait for.

use std::time::Duration;

use services::realtime::CpuList;

/// The peers a robot side can wait for before tick 0.
pub const KNOWN_PEERS: [&str; 3] = ["rt_controller", "perception", "planner"];

/// The peer of [`KNOWN_PEERS`] called `name`, if it is one.
pub fn known_peer(name: &str) -> Option<&'static str> {
    KNOWN_PEERS.iter().find(|k| **k == name).copied()
}

/// What one episode is: its length, its camera rate, whom to wait for.
#[derive(Debug, Clone)]
pub struct EpisodeConfig {
    /// Ticks to step (1 tick = 1 ms of the robot's clock).
    pub ticks: u64,
    /// A camera frame every this many ticks (33 = 30 Hz).
    pub camera_period_ticks: u64,
    /// Seed of the episode, announced with `EpisodeEnd` (0 where nothing is random).
    pub seed: u64,
    /// Peers that must be up before tick 0 (a subset of [`KNOWN_PEERS`]).
    pub peers: Vec<&'static str>,
    /// Bound on each wait for a peer (lock-step answers, followers leaving at the end).
    pub peer_timeout: Duration,
    /// Bound on the wait for the planner's answer to a result in lock-step: planning can
    /// take seconds (a cover's bolt order, a loaded machine), and a planner that died is
    /// noticed at once by the supervisor, so this only bounds a planner that hangs.
    pub planner_timeout: Duration,
    /// Bound on the wait for peers before tick 0.
    pub startup_timeout: Duration,
    /// The tick after whose step the hardware is taken to have failed (`--fail-at-tick`):
    /// how the error path (brake, `Shutdown`, exit 1) is exercised without broken hardware.
    pub fail_at_tick: Option<u64>,
    /// A fault to act out on purpose (`--inject`: a NaN state, cameras that stop).
    pub inject: Option<services::inject::Injection>,
    /// CPUs of the real-time loop's render thread (`None`: those of the process).
    pub render_cpus: Option<CpuList>,
}

/// The episode flags every robot side takes.
#[derive(Debug, Clone, clap::Args)]
pub struct EpisodeArgs {
    /// Episode length, seconds of the robot's clock (default: the robot side's own).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Peers to wait for before tick 0, comma-separated (rt_controller, perception, planner).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "rt_controller,perception,planner"
    )]
    pub peers: Vec<String>,
    /// Longest wait for all peers before tick 0, ms.
    #[arg(long, default_value_t = 10_000)]
    pub startup_timeout_ms: u64,
    /// Longest wait for the planner's answer to a primitive's result in lock-step, ms (the
    /// simulator's clock stands still meanwhile).
    #[arg(long, default_value_t = 30_000)]
    pub planner_timeout_ms: u64,
    /// Act as if the hardware failed after the step of this tick: the error path of the
    /// contract (brake, announce `Shutdown`, exit 1), for the conformance suite and fault
    /// campaigns.
    #[arg(long, hide = true)]
    pub fail_at_tick: Option<u64>,
    /// Pin the render thread of the real-time mode to these CPUs, e.g. `0` (default: the
    /// process's CPUs). It always runs under normal scheduling, below the 1 kHz thread.
    #[arg(long)]
    pub render_cpus: Option<CpuList>,
}

impl EpisodeArgs {
    /// [`config`](Self::config) with the peer timeout and the robot side's injection (if
    /// any) from the process flags `common`.
    pub fn config_for(
        &self,
        common: &services::ProcessArgs,
        default_duration_s: f64,
        camera_period_ticks: u64,
        seed: u64,
    ) -> Result<EpisodeConfig, String> {
        let mut cfg = self.config(
            default_duration_s,
            camera_period_ticks,
            seed,
            common.peer_timeout(),
        )?;
        cfg.inject = common.injection(services::inject::ROBOT_SIDE)?;
        Ok(cfg)
    }

    /// The episode these flags describe; `default_duration_s` where `--duration-s` is not
    /// given. The error is one line for the user.
    pub fn config(
        &self,
        default_duration_s: f64,
        camera_period_ticks: u64,
        seed: u64,
        peer_timeout: Duration,
    ) -> Result<EpisodeConfig, String> {
        let mut peers = Vec::new();
        for name in &self.peers {
            match known_peer(name) {
                Some(k) => peers.push(k),
                None => {
                    return Err(format!(
                        "unknown peer '{name}' in --peers (known: {})",
                        KNOWN_PEERS.join(", ")
                    ));
                }
            }
        }
        let duration_s = self.duration_s.unwrap_or(default_duration_s);
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(format!(
                "--duration-s must be a positive number of seconds, got {duration_s}"
            ));
        }
        if camera_period_ticks == 0 {
            return Err("the camera period must be at least one tick".to_owned());
        }
        Ok(EpisodeConfig {
            ticks: (duration_s * 1000.0).round() as u64,
            camera_period_ticks,
            seed,
            peers,
            peer_timeout,
            startup_timeout: Duration::from_millis(self.startup_timeout_ms),
            planner_timeout: Duration::from_millis(self.planner_timeout_ms),
            fail_at_tick: self.fail_at_tick,
            inject: None,
            render_cpus: self.render_cpus.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(peers: &[&str], duration_s: Option<f64>) -> EpisodeArgs {
        EpisodeArgs {
            duration_s,
            peers: peers.iter().map(|p| (*p).to_owned()).collect(),
            startup_timeout_ms: 500,
            planner_timeout_ms: 30_000,
            fail_at_tick: None,
            render_cpus: None,
        }
    }

    #[test]
    fn flags_make_the_episode() {
        let cfg = args(&["rt_controller"], Some(2.5))
            .config(40.0, 33, 7, Duration::from_secs(2))
            .unwrap();
        assert_eq!(cfg.ticks, 2_500);
        assert_eq!(cfg.peers, ["rt_controller"]);
        assert_eq!(cfg.startup_timeout, Duration::from_millis(500));
        let cfg = args(&[], None)
            .config(40.0, 33, 7, Duration::from_secs(2))
            .unwrap();
        assert_eq!(cfg.ticks, 40_000);
    }

    #[test]
    fn unknown_peers_and_bad_durations_are_refused_by_name() {
        let e = args(&["controller"], None)
            .config(1.0, 33, 0, Duration::ZERO)
            .unwrap_err();
        assert!(
            e.contains("'controller'") && e.contains("rt_controller"),
            "{e}"
        );
        let e = args(&[], Some(-1.0))
            .config(1.0, 33, 0, Duration::ZERO)
            .unwrap_err();
        assert!(e.contains("--duration-s"), "{e}");
    }
}
