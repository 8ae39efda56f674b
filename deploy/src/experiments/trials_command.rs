//! `disasm trials` and `disasm figure6`: their options, checked and turned into a
//! [`TrialsConfig`] or a [`FigureConfig`]. The series options are one flattened struct
//! ([`SeriesArgs`]), so the two commands cannot drift apart.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use services::ShutdownFlag;

use crate::experiments::figure6::{self, FigureConfig};
use crate::experiments::shard::Shard;
use crate::experiments::trial_row::{Sweep, TrialsConfig};
use crate::experiments::trials;
use crate::launch::launch_option::LaunchArgs;

/// The options of `disasm trials`.
#[derive(Debug, clap::Args)]
pub struct TrialsArgs {
    /// neurosymbolic (the paper's method) or classic (its baseline).
    #[arg(long, default_value = "neurosymbolic")]
    method: String,
    /// The paper's runs with obstacles: sigma is the obstacle's placement around the bolt
    /// (the obstacle scenario), the coarse pose's error held at --pose-sigma-mm. (Without
    /// it, and with --scenario, sigma is the coarse pose's error.)
    #[arg(long)]
    obstacles: bool,
    /// With --obstacles: the coarse pose's error at every point, mm (the paper: 0).
    #[arg(long, requires = "obstacles", default_value_t = 0.0)]
    pose_sigma_mm: f64,
    /// Another scenario: `pack` (a trial succeeds when every bolt is out) or a TOML file.
    #[arg(long, conflicts_with = "obstacles")]
    scenario: Option<String>,
    #[command(flatten)]
    series: SeriesArgs,
}

/// What a series of trials is, whichever experiment it serves (the options of
/// `disasm figure6`, and those `disasm trials` shares with it).
#[derive(Debug, clap::Args)]
pub struct SeriesArgs {
    /// The points: the standard deviation swept, mm (the coarse pose's error; with
    /// obstacles, the obstacle's placement around the bolt).
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0])]
    sigma_mm: Vec<f64>,
    /// Trials per point.
    #[arg(long, default_value_t = 400)]
    trials: usize,
    /// Seed of the first trial; trial i runs seed + i at every point.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Trials at a time (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    launch: LaunchArgs,
    /// The arm and tool, handed to the simulator, the controller and perception of every
    /// trial (and covered by the fingerprint `--resume` checks).
    #[command(flatten)]
    arm: robot_model::arm::ArmArgs,
    /// Go on with the trials a stopped run of the same experiment left in --out: the
    /// finished ones are kept, only the missing ones run.
    #[arg(long)]
    resume: bool,
    /// Run only part I of N of the sweep (1 <= I <= N): the seeds seed+I-1, seed+I-1+N, ...
    /// of every point, so N machines (a Slurm array) share a campaign; `disasm merge` joins
    /// their --out directories into what one machine would write.
    #[arg(long, value_name = "I/N", default_value = "1/1")]
    shard: Shard,
}

impl SeriesArgs {
    /// The launch file with the arm handed to its processes.
    fn launch_with_arm(&self) -> Result<crate::launch::launch_file::LaunchFile> {
        let mut launch = self.launch.load()?;
        crate::launch::launch_file::give_arm(&mut launch, &self.arm)?;
        Ok(launch)
    }
}

/// The sweep's points, checked; and the jobs, by default one per core.
fn points_and_jobs(sigma_mm: &[f64], jobs: Option<usize>) -> Result<usize> {
    if let Some(bad) = sigma_mm.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
        anyhow::bail!("--sigma-mm: every value must be a finite number >= 0, got {bad}");
    }
    Ok(jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    }))
}

/// `disasm trials`: runs the series of one method and prints its report.
pub fn trials(args: &TrialsArgs) -> Result<ExitCode> {
    let series = &args.series;
    if !matches!(args.method.as_str(), "neurosymbolic" | "classic") {
        anyhow::bail!("--method: neurosymbolic or classic, got '{}'", args.method);
    }
    let cfg = TrialsConfig {
        method: args.method.clone(),
        sigmas_mm: series.sigma_mm.clone(),
        obstacles: args.obstacles || matches!(args.scenario.as_deref(), Some("obstacle" | "pack")),
        sweep: if args.obstacles {
            if !(args.pose_sigma_mm.is_finite() && args.pose_sigma_mm >= 0.0) {
                anyhow::bail!(
                    "--pose-sigma-mm must be a finite number >= 0, got {}",
                    args.pose_sigma_mm
                );
            }
            Sweep::Obstacle {
                pose_sigma_mm: args.pose_sigma_mm,
            }
        } else {
            Sweep::Pose
        },
        scenario: args.scenario.clone().unwrap_or_else(|| {
            if args.obstacles {
                "obstacle"
            } else {
                "inaccurate"
            }
            .into()
        }),
        trials: series.trials,
        seed: series.seed,
        jobs: points_and_jobs(&series.sigma_mm, series.jobs)?,
        out: series.out.clone(),
        resume: series.resume,
        shard: series.shard,
    };
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    let outcome = trials::run(&series.launch_with_arm()?, &cfg, &stop)?;
    println!("{}", outcome.report);
    println!(
        "written: {}/trials.csv, summary.json, report.md",
        series.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `disasm figure6`: runs the four configurations of the paper's Figure 6 and prints the
/// table.
pub fn figure6(series: &SeriesArgs) -> Result<ExitCode> {
    let cfg = FigureConfig {
        sigmas_mm: series.sigma_mm.clone(),
        trials: series.trials,
        seed: series.seed,
        jobs: points_and_jobs(&series.sigma_mm, series.jobs)?,
        out: series.out.clone(),
        resume: series.resume,
        shard: series.shard,
    };
    let stop = ShutdownFlag::install().context("installing signal handlers")?;
    let report = figure6::run(&series.launch_with_arm()?, &cfg, &stop)?;
    println!("{report}");
    println!(
        "written: {}/report.md, trials.csv, summary.json, the charts",
        series.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
