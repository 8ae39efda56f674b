//! `sim`: the simulator process of the set, `sim bench`, the world's real-time factor, and
//! `sim dataset`, labelled wrist images for the neural predicates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use recording::{
    RecordWriter, RecordedEpisode, RecordedProcess, RecordedTopic, Recording, RecordingHeader,
};
use robot_side::EpisodeArgs;
use services::ProcessArgs;
use sim::playback::{Playback, ReplayCheck};
use sim::{Scenario, World};

/// The simulator: publishes robot state every tick and depth frames at the scenario's camera
/// rate. In lock-step (the default) it waits, with a bound, for the controller's command and
/// perception's belief before stepping; with `--realtime` it paces itself to the wall clock
/// and never waits.
#[derive(Debug, Parser)]
#[command(
    name = "sim",
    version,
    args_conflicts_with_subcommands = true,
    args_override_self = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Real-time factor of the `accurate` and `pack` scenes (10 s of sim time, cameras on,
    /// a fixed-torque controller stub) and depth render times, in-process without the bus.
    Bench {
        /// Also the `obstacle` scene and the scenes without cameras.
        #[arg(long)]
        extended: bool,
    },
    /// Write wrist depth images (.npy) with ground-truth `target_aim` / `target_clear`
    /// labels (labels.jsonl) and the set's description (meta.json) into a directory; see
    /// `sim::dataset` for the sampling and the formats.
    Dataset(DatasetArgs),
    /// Print, as JSON, the world the simulator started with these options begins in: the
    /// pack, the bolt head's size, every bolt's and obstacle's pose, the target, the arm's
    /// files (see `sim::scene`). For viewers: `sim scene -- --scenario obstacle --seed 3`.
    Scene {
        /// The simulator's options, as they would start it (`--scenario`, `--seed`,
        /// `--sigma-mm`, the arm, ...).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Step a recorded episode (`--record FILE`) through the physics alone: the world its
    /// simulator built, every recorded command on its tick, both cameras on the camera
    /// ticks, no bus and no peers; prints the wall time and whether every state was the
    /// recorded one.
    Drive {
        /// The recording.
        recording: std::path::PathBuf,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, clap::Args)]
struct DatasetArgs {
    /// Samples to write.
    #[arg(long)]
    n: usize,
    /// Seed of the set: with the scenario and the count it fixes every byte.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory (created if missing; existing files of the same names are replaced).
    #[arg(long)]
    out: std::path::PathBuf,
    /// Scenario: a shipped one (accurate, inaccurate, obstacle, pack) or a TOML file. Its
    /// pack, bolts, camera and noise are used; its obstacles are replaced by the sampled ones.
    #[arg(long, default_value = "obstacle")]
    scenario: String,
    /// The arm and tool, over the scenario's `[arm]` (the camera is the tool's).
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// Hover height range of the socket tip above the head top, mm: MIN,MAX.
    #[arg(long, value_delimiter = ',', default_values_t = [30.0, 80.0])]
    hover_mm: Vec<f64>,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// How offsets and obstacle gaps are drawn: `boundary` (the training mixture, half of
    /// the samples within a fraction of a millimetre of a label's boundary) or `uniform`
    /// (offsets uniform in [0, 10] mm, gaps uniform from the axis to 15 mm outside the zone).
    #[arg(long, default_value = "boundary")]
    sampling: sim::dataset::Sampling,
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    #[command(flatten)]
    common: ProcessArgs,
    /// Scenario: a shipped one (accurate, inaccurate, obstacle, pack) or a TOML file.
    #[arg(long, default_value = "obstacle")]
    scenario: String,
    /// The arm and tool, over the scenario's `[arm]`; every process of the set must be given
    /// the same.
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// Seed of the episode: with the scenario it fixes everything.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Standard deviation of the coarse pose's error, mm, instead of the scenario's
    /// `[coarse_pose] sigma_m` (the paper's sigma; `disasm trials` sweeps it).
    #[arg(long)]
    sigma_mm: Option<f64>,
    /// Standard deviation of every obstacle's placement around its bolt, mm, instead of the
    /// scenario's `[[obstacles]] sigma_m` (the paper's sigma of the runs with obstacles).
    #[arg(long)]
    obstacle_sigma_mm: Option<f64>,
    /// Length (default: the scenario's), peers, start-up bound.
    #[command(flatten)]
    episode: EpisodeArgs,
    /// Pace the robot side to the wall clock at 1 kHz and never wait for peers: a late
    /// command is missed (the last one held), and 20 missed ticks in a row brake the arm.
    #[arg(long)]
    realtime: bool,
    /// Record every message of the lock-step episode into this file (see
    /// `recording`); `disasm replay FILE` plays it back to the set.
    #[arg(long, conflicts_with_all = ["realtime", "replay"])]
    record: Option<std::path::PathBuf>,
    /// The other processes of the set as JSON (`[{"name", "binary", "args"}]`), written
    /// into the recording so that a replay starts them the same way; the launcher gives it.
    #[arg(long, requires = "record")]
    record_set: Option<String>,
    /// Play a recording back instead of simulating: the recorded states and frames go to the
    /// set tick by tick, and what the set sends is compared with what it sent then. The
    /// episode (length, camera rate, seed, peers) is the recording's.
    #[arg(long, conflicts_with = "realtime")]
    replay: Option<std::path::PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Bench { extended }) => match sim::bench::run(extended) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("sim bench: {e}");
                ExitCode::FAILURE
            }
        },
        Some(Command::Dataset(args)) => run_dataset(&args),
        Some(Command::Drive { recording, json }) => run_drive(&recording, json),
        Some(Command::Scene { args }) => run_scene(&args),
        None => run_process(cli.run),
    }
}

fn run_dataset(args: &DatasetArgs) -> ExitCode {
    let mut scenario = match Scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("sim dataset: {e}");
            return ExitCode::from(2);
        }
    };
    if !args.arm.is_empty() {
        let arm = args.arm.over(scenario.arm_source());
        if let Err(e) = scenario.set_arm(arm) {
            eprintln!("sim dataset: {e}");
            return ExitCode::from(2);
        }
    }
    let &[hover_min, hover_max] = args.hover_mm.as_slice() else {
        eprintln!(
            "sim dataset: --hover-mm takes MIN,MAX, got {} values",
            args.hover_mm.len()
        );
        return ExitCode::from(2);
    };
    let options = sim::dataset::DatasetOptions {
        n: args.n,
        seed: args.seed,
        out: args.out.clone(),
        hover_m: (hover_min * 1e-3, hover_max * 1e-3),
        jobs: args.jobs,
        sampling: args.sampling,
    };
    let progress = |done: usize| eprintln!("sim dataset: {done} of {}", args.n);
    match sim::dataset::generate(&scenario, &scenario.source, &options, progress) {
        Ok(summary) => {
            let m = &summary.meta;
            println!(
                "{} samples ({}x{}) in {}: target_aim true {} ({:.0} %), target_clear true {} ({:.0} %), {} settled by physics; {:.1} s wall ({:.1} ms per sample)",
                m.n,
                m.width,
                m.height,
                args.out.display(),
                m.aim_true,
                100.0 * m.aim_true as f64 / m.n as f64,
                m.clear_true,
                100.0 * m.clear_true as f64 / m.n as f64,
                summary.settled,
                summary.wall_s,
                1e3 * summary.wall_s / m.n as f64,
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("sim dataset: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_process(cli: RunArgs) -> ExitCode {
    if let Some(path) = &cli.replay {
        return run_replay(&cli, path);
    }
    let scenario = match scenario_of(&cli) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("sim: {e}");
            return ExitCode::from(2);
        }
    };
    let cfg = match cli.episode.config_for(
        &cli.common,
        scenario.episode.duration_s,
        scenario.camera_period_ticks(),
        cli.seed,
    ) {
        Ok(cfg) => cfg,
        Err(e) => {
            eprintln!("sim: {e}");
            return ExitCode::from(2);
        }
    };
    let recorder = match &cli.record {
        Some(path) => match open_recording(path, cli.record_set.as_deref(), &cfg) {
            Ok(w) => Some(w),
            Err(e) => {
                eprintln!("sim: {e}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let realtime = cli.realtime;
    let load = || -> Result<_, services::process::BodyError> {
        Ok(World::from_scenario(&scenario, cfg.seed)?)
    };
    services::process::serve(
        "sim",
        services::ROBOT_SIDE_NODE,
        &cli.common,
        load,
        |ctx, world| {
            tracing::info!(scenario = %cli.scenario, seed = cfg.seed, realtime, "episode");
            let mut world = world;
            if realtime {
                sim::realtime::run_episode(ctx, &cfg, &mut world)
            } else if let Some(recorder) = recorder {
                sim::server::run_recorded_episode(ctx, &cfg, &mut world, recorder)
            } else {
                sim::server::run_episode(ctx, &cfg, &mut world)
            }
        },
    )
}

/// The scenario `cli` asks for: the file or shipped one, with its sigma overrides and arm.
fn scenario_of(cli: &RunArgs) -> Result<Scenario, String> {
    let mut scenario = Scenario::load(&cli.scenario).map_err(|e| e.to_string())?;
    if let Some(sigma) = cli.sigma_mm {
        if !(sigma.is_finite() && sigma >= 0.0) {
            return Err(format!(
                "--sigma-mm must be a finite number >= 0, got {sigma}"
            ));
        }
        scenario.coarse_pose.sigma_m = sigma * 1e-3;
    }
    if let Some(sigma) = cli.obstacle_sigma_mm {
        if !(sigma.is_finite() && sigma >= 0.0) {
            return Err(format!(
                "--obstacle-sigma-mm must be a finite number >= 0, got {sigma}"
            ));
        }
        if scenario.obstacles.is_empty() {
            return Err(format!(
                "--obstacle-sigma-mm: scenario '{}' has no obstacles",
                cli.scenario
            ));
        }
        for o in &mut scenario.obstacles {
            o.sigma_m = sigma * 1e-3;
        }
    }
    if !cli.arm.is_empty() {
        let arm = cli.arm.over(scenario.arm_source());
        scenario.set_arm(arm).map_err(|e| e.to_string())?;
    }
    Ok(scenario)
}

/// `sim scene -- ARGS`: the start of the episode the simulator given `args` would run, as
/// JSON on stdout (see `sim::scene`).
fn run_scene(args: &[String]) -> ExitCode {
    let fail = |e: String| {
        eprintln!("sim scene: {e}");
        ExitCode::from(2)
    };
    let cli =
        match Cli::try_parse_from(std::iter::once("sim".to_owned()).chain(args.iter().cloned())) {
            Ok(c) => c.run,
            Err(e) => return fail(e.to_string()),
        };
    let scenario = match scenario_of(&cli) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let world = match World::from_scenario(&scenario, cli.seed) {
        Ok(w) => w,
        Err(e) => return fail(e.to_string()),
    };
    match serde_json::to_string(&sim::scene::scene_start(&scenario, &world)) {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => fail(e.to_string()),
    }
}

/// `sim drive REC`: the recording's commands through the world its simulator built, timed
/// (see `sim::drive`); prints the report as JSON with `json`.
fn run_drive(path: &std::path::Path, json: bool) -> ExitCode {
    let fail = |e: String| {
        eprintln!("sim drive: {}: {e}", path.display());
        ExitCode::FAILURE
    };
    let rec = match Recording::open(path) {
        Ok(r) => r,
        Err(e) => return fail(e.to_string()),
    };
    let args = std::iter::once("sim".to_owned()).chain(rec.header.robot_side_args.clone());
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c.run,
        Err(e) => return fail(format!("the simulator's recorded arguments: {e}")),
    };
    let scenario = match scenario_of(&cli) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let mut world = match World::from_scenario(&scenario, rec.header.episode.seed) {
        Ok(w) => w,
        Err(e) => return fail(e.to_string()),
    };
    let report = match sim::drive::drive(&rec, &mut world) {
        Ok(r) => r,
        Err(e) => return fail(e.to_string()),
    };
    if json {
        match serde_json::to_string(&report) {
            Ok(text) => println!("{text}"),
            Err(e) => return fail(e.to_string()),
        }
    } else {
        println!(
            "{} ticks ({:.1} s of robot time), {} camera ticks: {:.3} s wall ({:.3} s rendering), {:.1}x real time; states {}",
            report.ticks,
            report.robot_s,
            report.frames,
            report.wall_s,
            report.render_s,
            report.robot_s / report.wall_s.max(1e-9),
            match report.first_state_difference {
                None => "as recorded".to_owned(),
                Some(t) => format!("differ from the recording from tick {t}"),
            }
        );
    }
    ExitCode::SUCCESS
}

/// Creates the recording file with its header: the episode, our arguments, the set.
fn open_recording(
    path: &std::path::Path,
    set: Option<&str>,
    cfg: &robot_side::EpisodeConfig,
) -> Result<RecordWriter, String> {
    let set: Vec<RecordedProcess> = match set {
        Some(json) => serde_json::from_str(json).map_err(|e| format!("--record-set: {e}"))?,
        None => Vec::new(),
    };
    let episode = RecordedEpisode {
        ticks: cfg.ticks,
        camera_period_ticks: cfg.camera_period_ticks,
        seed: cfg.seed,
        peers: cfg.peers.iter().map(|p| (*p).to_owned()).collect(),
    };
    let args = std::env::args().skip(1).collect();
    RecordWriter::create(path, &RecordingHeader::new(episode, args, set)).map_err(|e| e.to_string())
}

/// `sim --replay FILE`: the recording's episode played back to the set and checked.
fn run_replay(cli: &RunArgs, path: &std::path::Path) -> ExitCode {
    let rec = match Recording::open(path) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("sim: {e}");
            return ExitCode::from(2);
        }
    };
    let e = &rec.header.episode;
    let mut peers = Vec::new();
    for name in &e.peers {
        match robot_side::episode::known_peer(name) {
            Some(k) => peers.push(k),
            None => {
                eprintln!(
                    "sim: {}: unknown peer '{name}' in the recording",
                    path.display()
                );
                return ExitCode::from(2);
            }
        }
    }
    let cfg = robot_side::EpisodeConfig {
        ticks: e.ticks,
        camera_period_ticks: e.camera_period_ticks.max(1),
        seed: e.seed,
        peers,
        peer_timeout: cli.common.peer_timeout(),
        startup_timeout: std::time::Duration::from_millis(cli.episode.startup_timeout_ms),
        planner_timeout: std::time::Duration::from_millis(cli.episode.planner_timeout_ms),
        fail_at_tick: cli.episode.fail_at_tick,
        inject: None,
        render_cpus: None,
    };
    services::process::run_as("sim", services::ROBOT_SIDE_NODE, &cli.common, |ctx| {
        tracing::info!(recording = %path.display(), seed = cfg.seed, "replay");
        let mut playback = Playback::new(&rec);
        let mut check = ReplayCheck::new(&rec);
        let result = sim::server::run_lockstep(ctx, &cfg, &mut playback, &mut check);
        let topics = check.topics();
        let diverged = topics.iter().filter(|t| t.divergence.is_some()).count();
        let r = &mut ctx.report;
        r.count(
            "replay_ticks_recorded",
            rec.count(RecordedTopic::State) as u64,
        );
        r.count("replay_ticks_played", playback.ticks_played() as u64);
        r.count("replay_topics_diverged", diverged as u64);
        if let Some(truth) = playback.last_truth() {
            // A bit per bolt: the count is the bits set.
            r.count("bolts_out", u64::from(truth.bolts_out.count_ones()));
        }
        r.count("sim_time_ms", playback.ticks_played() as u64);
        r.records = topics
            .iter()
            .filter_map(|t| serde_json::to_value(t).ok())
            .collect();
        result
    })
}
