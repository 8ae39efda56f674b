//! `disasm rt-check`: the robot side's 1 kHz wake-up lateness against `cyclictest`'s, on the
//! same CPU at the same SCHED_FIFO priority for the same time, in the same minutes, with the
//! loop's overruns, its overruns on camera ticks and the frames its render thread dropped.
//!
//! Both numbers measure the same thing: how late a thread sleeping until an absolute 1 ms
//! deadline (`clock_nanosleep(TIMER_ABSTIME)`) wakes up. cyclictest is the floor this machine
//! gives such a thread; the set's `robot clock lateness` is what the robot side's loop gets in
//! the real set, with its render thread, the controller, perception and the planner running.
//!
//! The two run one after the other (cyclictest first), never together: at the same priority
//! on the same CPU each would be the other's load (SCHED_FIFO threads of equal priority do not
//! preempt each other, so every wake-up of one that falls within a tick of the other waits for
//! it), and neither would show what it gets alone. Sequential runs a minute apart see the same
//! machine, up to what its neighbours do meanwhile, which is why the command prints both from
//! one invocation and the docs never quote one without the other. cyclictest runs with
//! `--laptop`, so it leaves `/dev/cpu_dma_latency` alone as the set does.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use services::machine::Machine;
use services::realtime::RtArgs;
use services::{LatencySummary, ProcessReport};

use crate::launch::launch_file::{LaunchFile, add_args};
use crate::launch::run_command::run_once;
use crate::launch::summary::{self, RunProfile};
use crate::launch::supervisor::RunOutcome;

/// The shipped set `rt-check` runs by default.
pub const DEFAULT_SET: &str = "sim-realtime-rt";

/// Histogram buckets asked of cyclictest, us: one per microsecond up to 20 ms.
const HISTOGRAM_US: u64 = 20_000;

/// The goal the README states: the loop's lateness p99 within this factor of cyclictest's.
pub const P99_GOAL_RATIO: f64 = 1.5;

/// The options of `disasm rt-check`.
#[derive(Debug, clap::Args)]
pub struct RtCheckArgs {
    /// Launch file of the set (default: the shipped deploy/launch/sim-realtime-rt.toml).
    /// Its `ends_with` process is the robot side measured; cyclictest takes that process's
    /// `cpus` and `rt_priority`.
    #[arg(long)]
    launch: Option<PathBuf>,
    /// Seconds of each run, cyclictest's and the set's (default: the robot side's own
    /// `--duration-s` in the launch file); a few seconds for a smoke test.
    #[arg(long)]
    duration_s: Option<f64>,
    /// The cyclictest program (Debian's rt-tests package).
    #[arg(long, default_value = "cyclictest")]
    cyclictest: PathBuf,
    /// Also write the set's run profile (as `disasm run --profile`) here.
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Print the figures as one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Percentiles of a wake-up lateness, us.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lateness {
    /// Wake-ups measured.
    pub count: u64,
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Largest.
    pub max_us: f64,
}

impl From<&LatencySummary> for Lateness {
    fn from(s: &LatencySummary) -> Self {
        Self {
            count: s.count,
            p50_us: s.p50_us,
            p99_us: s.p99_us,
            max_us: s.max_us,
        }
    }
}

/// cyclictest's figures: its lateness, and how many wake-ups were more than a period late,
/// what the robot side counts as `overruns`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reference {
    /// Percentiles.
    pub lateness: Lateness,
    /// Wake-ups later than 1000 us.
    pub over_period: u64,
}

/// What the robot side's report says about its loop and its render thread.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopFigures {
    /// The process measured.
    pub process: String,
    /// Its `robot clock lateness`.
    pub lateness: Lateness,
    /// Wake-ups more than a tick late.
    pub overruns: u64,
    /// Of those, the ones right after a camera tick (`None`: not reported, a robot side
    /// that renders on its 1 kHz thread).
    pub camera_tick_overruns: Option<u64>,
    /// Camera ticks (snapshots handed to the render thread).
    pub camera_ticks: Option<u64>,
    /// Snapshots the render thread never took (overwritten by the next one).
    pub dropped_frames: Option<u64>,
    /// Frame pairs published.
    pub frames: u64,
    /// Time to render a frame pair, if reported.
    pub render: Option<Lateness>,
    /// The real-time settings the robot side was granted, as it reported them.
    pub realtime: Vec<String>,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct RtCheck {
    /// The machine, as `services::machine` reads it.
    pub machine: Machine,
    /// The launch file.
    pub launch: String,
    /// Seconds of each run.
    pub duration_s: f64,
    /// The cyclictest command line.
    pub cyclictest_command: String,
    /// cyclictest's wake-up lateness.
    pub cyclictest: Reference,
    /// The set's run: `completed`, or how it failed.
    pub outcome: String,
    /// The robot side's loop.
    pub robot_side: LoopFigures,
    /// The loop's p99 over cyclictest's.
    pub p99_ratio: f64,
}

/// `disasm rt-check`: cyclictest, then the set, then both figures. Exit status 0 when both
/// ran (whatever the figures: they are reported, never asserted), 2 when cyclictest is
/// missing, 1 when something failed.
pub fn command(args: &RtCheckArgs) -> Result<ExitCode> {
    let mut launch = match &args.launch {
        Some(path) => LaunchFile::load(path)?,
        None => LaunchFile::shipped(DEFAULT_SET)?,
    };
    let Some(cyclictest) = find_program(&args.cyclictest) else {
        eprintln!(
            "disasm rt-check: cyclictest not found ({} is not {}): it is in Debian's rt-tests \
             package (apt-get install rt-tests); or give its path with --cyclictest",
            args.cyclictest.display(),
            if args.cyclictest.components().count() > 1 {
                "a file".to_owned()
            } else {
                "on PATH".to_owned()
            }
        );
        return Ok(ExitCode::from(2));
    };
    let robot_side = launch.run.ends_with.clone();
    let spec = launch
        .processes
        .iter()
        .find(|p| p.name == robot_side)
        .ok_or_else(|| anyhow!("{}: no process '{robot_side}'", launch.source))?
        .clone();
    let duration_s = match args.duration_s {
        Some(d) => {
            if !(d.is_finite() && d > 0.0) {
                bail!("--duration-s must be a positive number of seconds, got {d}");
            }
            add_args(
                &mut launch,
                &robot_side,
                &["--duration-s".to_owned(), d.to_string()],
            )?;
            d
        }
        None => duration_in(&spec.args).ok_or_else(|| {
            anyhow!(
                "{}: process '{robot_side}' has no --duration-s; give rt-check --duration-s",
                launch.source
            )
        })?,
    };
    let machine = Machine::detect();
    if !args.json {
        println!("machine: {machine}");
        println!(
            "running cyclictest for {duration_s} s, then the set of {} for {duration_s} s \
             (one after the other: at the same priority on the same CPU each would delay the other)",
            launch.source
        );
    }
    let ct_args = cyclictest_args(&spec.rt, duration_s);
    let cyclictest_command = format!("{} {}", cyclictest.display(), ct_args.join(" "));
    let out = Command::new(&cyclictest)
        .args(&ct_args)
        .output()
        .with_context(|| format!("starting {cyclictest_command}"))?;
    if !out.status.success() {
        bail!(
            "{cyclictest_command} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let reference = parse_cyclictest(&text)
        .map_err(|e| anyhow!("reading the output of {cyclictest_command}: {e}"))?;

    let (result, instance) = run_once(&launch, None, None)?;
    let outcome = summary::outcome_text(&result.outcome);
    let report = result
        .reports
        .iter()
        .find(|r| r.process == robot_side)
        .ok_or_else(|| anyhow!("the set ran ({outcome}) but '{robot_side}' wrote no report"))?;
    let figures = loop_figures(report)?;
    if let Some(path) = &args.profile {
        RunProfile::of(instance.as_str(), &launch.source, &result, &machine).write(path)?;
    }
    let check = RtCheck {
        p99_ratio: figures.lateness.p99_us / reference.lateness.p99_us.max(1.0),
        machine,
        launch: launch.source.clone(),
        duration_s,
        cyclictest_command,
        cyclictest: reference,
        outcome,
        robot_side: figures,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&check)?);
    } else {
        print!("{}", render(&check));
        if let Some(path) = &args.profile {
            println!("profile written to {}", path.display());
        }
    }
    Ok(match result.outcome {
        RunOutcome::Failed { .. } => ExitCode::FAILURE,
        RunOutcome::Stopped => ExitCode::from(130),
        RunOutcome::Completed => ExitCode::SUCCESS,
    })
}

/// cyclictest's arguments for `duration_s` of 1 ms wake-ups like the robot side's under
/// `rt`: one thread, its priority, its CPUs, memory locked if it locks its own, quiet, a
/// histogram of 1 us buckets, `/dev/cpu_dma_latency` left alone.
fn cyclictest_args(rt: &RtArgs, duration_s: f64) -> Vec<String> {
    let loops = (duration_s * 1000.0).round().max(1.0) as u64;
    let mut args: Vec<String> = ["--laptop", "-q", "-i", "1000", "-l"]
        .map(String::from)
        .into();
    args.push(loops.to_string());
    args.extend(["-h".to_owned(), HISTOGRAM_US.to_string()]);
    if rt.mlockall {
        args.push("-m".to_owned());
    }
    if let Some(p) = rt.rt_priority {
        args.extend(["-p".to_owned(), p.to_string()]);
    }
    if let Some(cpus) = &rt.cpus {
        args.extend(["-a".to_owned(), cpus.to_string()]);
    }
    args
}

/// `program` itself when it is a path, else the first file of that name on `PATH`.
fn find_program(program: &Path) -> Option<PathBuf> {
    if program.components().count() > 1 {
        return program.is_file().then(|| program.to_path_buf());
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

/// The value of the last `--duration-s` in `args` (the last one wins, as in clap).
fn duration_in(args: &[String]) -> Option<f64> {
    args.windows(2)
        .filter(|w| w[0] == "--duration-s")
        .filter_map(|w| w[1].parse().ok())
        .next_back()
}

/// The loop's figures from the robot side's report.
fn loop_figures(r: &ProcessReport) -> Result<LoopFigures> {
    let hist = |name: &str| r.latency.iter().find(|h| h.name == name);
    let lateness = hist("robot clock lateness").ok_or_else(|| {
        anyhow!(
            "'{}' reported no 'robot clock lateness': is it a robot side in real time \
             (sim --realtime, robot_driver)?",
            r.process
        )
    })?;
    let count = |k: &str| r.counters.get(k).copied().unwrap_or(0);
    let reported = |k: &str| r.counters.get(k).copied();
    Ok(LoopFigures {
        process: r.process.clone(),
        lateness: lateness.into(),
        overruns: count("overruns"),
        camera_tick_overruns: reported("camera_tick_overruns"),
        camera_ticks: reported("camera_ticks"),
        dropped_frames: reported("dropped_frames"),
        frames: count("frames"),
        render: hist("camera render").map(Lateness::from),
        realtime: r.realtime.clone(),
    })
}

/// Percentiles from cyclictest's `-h` output: one `NNNNNN CCCCCC` line per microsecond of
/// latency (the first thread's column), then `# Total`, `# Max Latencies` and
/// `# Histogram Overflows` (wake-ups beyond the last bucket, counted as that late for the
/// percentiles; the maximum is cyclictest's own).
pub fn parse_cyclictest(text: &str) -> Result<Reference, String> {
    let mut buckets: Vec<(u64, u64)> = Vec::new();
    let mut overflows = 0u64;
    let mut max = None;
    let field = |line: &str| -> Option<u64> {
        line.split_once(':')?
            .1
            .split_whitespace()
            .next()?
            .parse()
            .ok()
    };
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix('#') {
            let rest = rest.trim();
            if rest.starts_with("Max Latencies") {
                max = field(rest);
            } else if rest.starts_with("Histogram Overflows") {
                overflows = field(rest).unwrap_or(0);
            }
            continue;
        }
        let mut cols = line.split_whitespace();
        let (Some(us), Some(n)) = (cols.next(), cols.next()) else {
            continue;
        };
        if let (Ok(us), Ok(n)) = (us.parse::<u64>(), n.parse::<u64>()) {
            buckets.push((us, n));
        }
    }
    let total: u64 = buckets.iter().map(|(_, n)| n).sum::<u64>() + overflows;
    if total == 0 {
        return Err("no histogram in it (was it run with -h?)".to_owned());
    }
    let quantile = |q: f64| -> f64 {
        let rank = ((q * total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for &(us, n) in &buckets {
            seen += n;
            if seen >= rank {
                return us as f64;
            }
        }
        HISTOGRAM_US as f64
    };
    let max_us = match max {
        Some(m) => m as f64,
        None => buckets
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(us, _)| *us as f64)
            .fold(0.0, f64::max),
    };
    let over_period = buckets
        .iter()
        .filter(|(us, _)| *us > 1000)
        .map(|(_, n)| n)
        .sum::<u64>()
        + overflows;
    Ok(Reference {
        lateness: Lateness {
            count: total,
            p50_us: quantile(0.50),
            p99_us: quantile(0.99),
            max_us,
        },
        over_period,
    })
}

/// The comparison as text.
pub fn render(c: &RtCheck) -> String {
    let mut out = String::new();
    let f = &c.robot_side;
    let _ = writeln!(out, "set: {} ({})", c.launch, c.outcome);
    for line in &f.realtime {
        let _ = writeln!(out, "  {}: {line}", f.process);
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<36} {:>9} {:>9} {:>9} {:>9}",
        "1 kHz wake-up lateness (us)", "count", "p50", "p99", "max"
    );
    let row = |out: &mut String, name: &str, l: &Lateness| {
        let _ = writeln!(
            out,
            "{:<36} {:>9} {:>9.1} {:>9.1} {:>9.1}",
            name, l.count, l.p50_us, l.p99_us, l.max_us
        );
    };
    row(&mut out, "cyclictest", &c.cyclictest.lateness);
    row(
        &mut out,
        &format!("{} (robot clock lateness)", f.process),
        &f.lateness,
    );
    let _ = writeln!(
        out,
        "p99 ratio ({} / cyclictest): {:.2} (goal: at most {P99_GOAL_RATIO})",
        f.process, c.p99_ratio
    );
    let shown = |v: Option<u64>| v.map_or_else(|| "n/a".to_owned(), |v| v.to_string());
    // Overruns that struck ticks at random would fall on the ticks after camera ticks in
    // the camera ticks' share.
    let by_chance = match (f.camera_ticks, f.lateness.count) {
        (Some(cam), n) if n > 0 => format!(
            ", {:.0} if they fell at random",
            f.overruns as f64 * cam as f64 / n as f64
        ),
        _ => String::new(),
    };
    let _ = writeln!(
        out,
        "overruns (wake-ups over 1 ms late): {} ({} right after a camera tick{by_chance}); \
         cyclictest's: {}",
        f.overruns,
        shown(f.camera_tick_overruns),
        c.cyclictest.over_period
    );
    let _ = writeln!(
        out,
        "camera ticks {}, frame pairs published {}, dropped {}",
        shown(f.camera_ticks),
        f.frames,
        shown(f.dropped_frames)
    );
    if let Some(r) = &f.render {
        let _ = writeln!(
            out,
            "render thread: a frame pair in {:.0} us p50, {:.0} us p99, {:.0} us max",
            r.p50_us, r.p99_us, r.max_us
        );
    }
    let _ = writeln!(out, "cyclictest: {}", c.cyclictest_command);
    let _ = writeln!(out, "cpu: {} ({} CPUs)", c.machine.cpu, c.machine.cpus);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What cyclictest 2.4 printed here with `-q -h 20000` for 3000 loops, shortened.
    const OUTPUT: &str = "# /dev/cpu_dma_latency set to 0us
# Histogram
000000 000000
000018 000002
000020 000995
000030 001000
000040 000970
000100 000020
000900 000010
019999 000000
# Total: 000003000
# Min Latencies: 00018
# Avg Latencies: 00039
# Max Latencies: 01385
# Histogram Overflows: 00003
# Histogram Overflow at cycle number:
# Thread 0: 00012 00500 02999
";

    #[test]
    fn cyclictest_histograms_give_percentiles_and_its_maximum() {
        let r = parse_cyclictest(OUTPUT).unwrap();
        // The 3 overflows (beyond 20 ms); the 900 us ones are within a period.
        assert_eq!(r.over_period, 3);
        let l = r.lateness;
        assert_eq!(l.count, 3000);
        assert_eq!(l.p50_us, 30.0);
        // Rank 2970 falls in the 100 us bucket (ranks 2968-2987).
        assert_eq!(l.p99_us, 100.0);
        assert_eq!(l.max_us, 1385.0);
        assert!(parse_cyclictest("# Histogram\n").is_err());
    }

    #[test]
    fn overflows_count_as_the_histogram_end() {
        let text = "000010 000001\n# Histogram Overflows: 00099\n";
        let r = parse_cyclictest(text).unwrap();
        assert_eq!(
            (r.lateness.count, r.lateness.p50_us),
            (100, HISTOGRAM_US as f64)
        );
        assert_eq!(r.over_period, 99);
    }

    #[test]
    fn the_last_duration_wins_and_programs_are_found_on_path() {
        let args = ["--duration-s", "60", "--realtime", "--duration-s", "2"].map(String::from);
        assert_eq!(duration_in(&args), Some(2.0));
        assert_eq!(duration_in(&[]), None);
        assert!(find_program(Path::new("sh")).is_some());
        assert_eq!(find_program(Path::new("/no/such/cyclictest")), None);
        assert_eq!(find_program(Path::new("no-such-program-anywhere")), None);
    }

    #[test]
    fn the_default_set_is_shipped_and_names_its_robot_sides_cpu_and_priority() {
        let launch = LaunchFile::shipped(DEFAULT_SET).unwrap();
        let sim = launch
            .processes
            .iter()
            .find(|p| p.name == launch.run.ends_with)
            .unwrap();
        assert!(sim.rt.rt_priority.is_some() && sim.rt.cpus.is_some());
        assert!(sim.args.iter().any(|a| a == "--realtime"));
        assert_eq!(duration_in(&sim.args), Some(60.0));
        let args = cyclictest_args(&sim.rt, 2.5).join(" ");
        let (p, cpus) = (sim.rt.rt_priority.unwrap(), sim.rt.cpus.clone().unwrap());
        assert_eq!(
            args,
            format!("--laptop -q -i 1000 -l 2500 -h 20000 -m -p {p} -a {cpus}")
        );
        assert_eq!(
            cyclictest_args(&RtArgs::default(), 1.0).join(" "),
            "--laptop -q -i 1000 -l 1000 -h 20000"
        );
    }
}
