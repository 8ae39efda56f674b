//! `disasm chaos`: a fault campaign. Real episodes of the whole set, lock-step and real time,
//! each with one fault at a tick drawn from the seed: a process killed (SIGKILL) or paused
//! (SIGSTOP for 50 or 500 ms), or a bad message made by its own publisher (a NaN or
//! out-of-range command, a NaN state, a NaN or improbable belief, a burst of stale commands,
//! cameras that stop, a planner that stops answering).
//!
//! Each fault's expected outcome is written down ([`verdict::expected`]) and checked, and
//! every trial is judged unsafe if a limit was passed, the arm was left unbraked, the trial
//! hung or the instance left shared memory behind ([`verdict::unsafe_outcome`]). Each trial's
//! row is appended to `DIR/chaos.csv` as it finishes; `DIR/report.md` is the table of kinds,
//! counts and outcomes. The command exits non-zero if anything was unsafe or unexpected, and
//! keeps the logs of those trials in `DIR/failed/trial-N/`.

pub mod injector;
pub mod plan;
pub mod verdict;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use services::{Instance, ProcessReport, ShutdownFlag};

use crate::launch::launch_file::{LaunchFile, add_args};
use crate::launch::launch_option::LaunchArgs;
use crate::launch::supervisor::{ChildOutput, run_set_observed};
use plan::{ChaosTrial, Fault, Mode};

/// The options of `disasm chaos`.
#[derive(Debug, clap::Args)]
pub struct ChaosArgs {
    /// Trials: the faults go round in order, every round in the other mode.
    #[arg(long, default_value_t = 200)]
    trials: usize,
    /// Seed of the campaign: the ticks of the faults and the episodes' seeds.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Length of a real-time episode, s of the robot's clock.
    #[arg(long, default_value_t = 6.0)]
    realtime_s: f64,
    #[command(flatten)]
    launch: LaunchArgs,
}

/// One finished trial, as `chaos.csv` has it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ChaosRow {
    /// Its place in the campaign.
    pub index: usize,
    /// The episode's seed.
    pub seed: u64,
    /// `lock-step` or `real time`.
    pub mode: String,
    /// The fault.
    pub fault: String,
    /// The tick it was to come at.
    pub tick: u64,
    /// It came before the episode ended.
    pub reached: bool,
    /// How the set ended.
    pub outcome: String,
    /// The expected outcome.
    pub expected: String,
    /// The outcome was the expected one.
    pub as_expected: bool,
    /// What was unsafe (empty: nothing).
    pub unsafe_reason: String,
    /// Wall time, s.
    pub wall_s: f64,
}

/// The scenario every trial runs: the inaccurate pose, so Mate, Insert and Disassemble all
/// run and a fault meets each of them.
const SCENARIO: [&str; 4] = ["--scenario", "inaccurate", "--sigma-mm", "2"];

/// The bound of a lock-step trial, s (its episodes take 2-5 s of wall time; a fault's
/// timeouts add the peer timeout and the planner timeout below).
const LOCKSTEP_BOUND_S: f64 = 60.0;

/// How long the lock-step simulator waits for the planner's answer, ms (shorter than the
/// default, so a silent planner is named within seconds).
const PLANNER_TIMEOUT_MS: &str = "5000";

fn launch_for(base: &LaunchFile, t: &ChaosTrial, realtime_s: f64) -> Result<LaunchFile> {
    let mut launch = base.clone();
    let robot = launch.run.ends_with.clone();
    let mut sim: Vec<String> = SCENARIO.iter().map(|s| (*s).to_owned()).collect();
    sim.extend(["--seed".to_owned(), t.seed.to_string()]);
    sim.extend([
        "--planner-timeout-ms".to_owned(),
        PLANNER_TIMEOUT_MS.to_owned(),
    ]);
    if t.mode == Mode::RealTime {
        sim.extend([
            "--realtime".to_owned(),
            "--duration-s".to_owned(),
            realtime_s.to_string(),
        ]);
    }
    add_args(&mut launch, &robot, &sim)?;
    if let Fault::Inject(kind) = t.fault {
        let process = match t.fault.process() {
            "sim" => robot.as_str(),
            p => p,
        };
        add_args(
            &mut launch,
            process,
            &["--inject".to_owned(), format!("{}@{}", kind.name(), t.tick)],
        )?;
    }
    Ok(launch)
}

fn bound_s(mode: Mode, realtime_s: f64) -> f64 {
    match mode {
        Mode::LockStep => LOCKSTEP_BOUND_S,
        Mode::RealTime => realtime_s + 30.0,
    }
}

/// Runs one trial and judges it.
fn run_trial(
    launch: &LaunchFile,
    t: &ChaosTrial,
    realtime_s: f64,
    out: &Path,
    stop: &ShutdownFlag,
) -> Result<ChaosRow> {
    let name = format!("chaos-{}-{}", std::process::id(), t.index);
    let instance = Instance::new(&name)?;
    let dir = std::env::temp_dir().join(format!("disasm-{name}"));
    let bound = bound_s(t.mode, realtime_s);
    let trial_stop = ShutdownFlag::never();
    let (pids_tx, pids_rx) = std::sync::mpsc::channel();
    let done = Arc::new(AtomicBool::new(false));
    let strike = injector::Strike {
        instance: instance.clone(),
        fault: t.fault,
        tick: t.tick,
        bound: Duration::from_secs_f64(bound),
    };
    let t0 = Instant::now();
    let (result, struck) = std::thread::scope(|scope| {
        let done_in = Arc::clone(&done);
        let stop_in = trial_stop.clone();
        let hand = scope.spawn(move || injector::run(strike, pids_rx, done_in, stop_in));
        // The campaign's own stop stops the trial too.
        let mirror = scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                if stop.is_requested() {
                    trial_stop.request();
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        let result = run_set_observed(
            launch,
            &instance,
            &dir,
            &trial_stop,
            ChildOutput::Files,
            |pids| {
                let _ = pids_tx.send(pids.to_vec());
            },
        );
        done.store(true, Ordering::Relaxed);
        let struck = hand.join().unwrap_or_default();
        let _ = mirror.join();
        (result, struck)
    });
    let wall_s = t0.elapsed().as_secs_f64();
    let result = result?;
    // Recounted once the injector has left the bus: what is left is the set's.
    let left = services::peers::instance_resources(&instance);
    let leftovers = if left.is_empty() {
        String::new()
    } else {
        format!("nodes {:?}, services {:?}", left.nodes, left.services)
    };
    let reports: BTreeMap<String, ProcessReport> = result
        .reports
        .iter()
        .map(|r| (r.process.clone(), r.clone()))
        .collect();
    let logs: BTreeMap<String, String> = launch
        .processes
        .iter()
        .map(|p| {
            let text =
                std::fs::read_to_string(dir.join(format!("{}.log", p.name))).unwrap_or_default();
            (p.name.clone(), text)
        })
        .collect();
    let robot_ticks = reports
        .get(&launch.run.ends_with)
        .and_then(|r| r.counters.get("ticks").copied());
    let reached = match t.fault {
        Fault::Kill(_) | Fault::Pause(_, _) => struck.at_tick.is_some(),
        // The state of tick K goes out once K ticks are stepped. A killed robot side writes
        // no report: then the tick was reached if it was seen.
        Fault::Inject(_) => robot_ticks
            .or(struck.last_tick)
            .is_some_and(|ticks| ticks >= t.tick),
    };
    let braked_before = reports
        .get(&launch.run.ends_with)
        .and_then(|r| r.counters.get("braked_at_tick").copied())
        .is_some_and(|at| at < t.tick);
    let seen = verdict::Observed {
        outcome: result.outcome.clone(),
        braked_before,
        reports,
        logs,
        reached,
        hung: struck.hung,
        wall_s,
        leftovers,
    };
    let expect = verdict::expected(t.fault, t.mode);
    let checked = verdict::as_expected(expect, &seen);
    let unsafe_reason = verdict::unsafe_outcome(t.fault, t.mode, &seen, bound).unwrap_or_default();
    let row = ChaosRow {
        index: t.index,
        seed: t.seed,
        mode: t.mode.to_string(),
        fault: t.fault.to_string(),
        tick: t.tick,
        reached,
        outcome: seen.outcome_text(),
        expected: expect.to_string(),
        as_expected: checked.is_ok(),
        unsafe_reason,
        wall_s,
    };
    if (!row.as_expected || !row.unsafe_reason.is_empty()) && !stop.is_requested() {
        crate::experiments::trials::keep_logs(
            &dir,
            &out.join("failed").join(format!("trial-{}", t.index)),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(row)
}

/// The rows, appended one by one as trials finish, flushed each time: a campaign that is
/// killed keeps every trial it finished.
struct Journal {
    writer: csv::Writer<std::fs::File>,
    path: PathBuf,
}

impl Journal {
    fn create(path: PathBuf) -> Result<Self> {
        let file =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            writer: csv::Writer::from_writer(file),
            path,
        })
    }

    fn append(&mut self, row: &ChaosRow) -> Result<()> {
        self.writer
            .serialize(row)
            .and_then(|()| self.writer.flush().map_err(csv::Error::from))
            .with_context(|| format!("writing {}", self.path.display()))
    }
}

/// The report: one line per fault and mode, with counts, then every trial that was not as
/// expected or was unsafe.
pub fn report(rows: &[ChaosRow], seed: u64, wall_s: f64) -> String {
    let mut by_kind: BTreeMap<(String, String), Vec<&ChaosRow>> = BTreeMap::new();
    for r in rows {
        by_kind
            .entry((r.fault.clone(), r.mode.clone()))
            .or_default()
            .push(r);
    }
    let unsafe_n = rows.iter().filter(|r| !r.unsafe_reason.is_empty()).count();
    let unexpected = rows.iter().filter(|r| !r.as_expected).count();
    let mut text = format!(
        "# Fault campaign\n\n{} trials from seed {seed} in {wall_s:.0} s: {} as expected, {unexpected} not, {unsafe_n} unsafe.\n\n\
         | fault | mode | trials | reached | as expected | unsafe | expected outcome |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
        rows.len(),
        rows.len() - unexpected,
    );
    for ((fault, mode), rs) in &by_kind {
        let count = |f: fn(&ChaosRow) -> bool| rs.iter().filter(|r| f(r)).count();
        text.push_str(&format!(
            "| {fault} | {mode} | {} | {} | {} | {} | {} |\n",
            rs.len(),
            count(|r| r.reached),
            count(|r| r.as_expected),
            count(|r| !r.unsafe_reason.is_empty()),
            rs[0].expected,
        ));
    }
    let odd: Vec<&ChaosRow> = rows
        .iter()
        .filter(|r| !r.as_expected || !r.unsafe_reason.is_empty())
        .collect();
    if !odd.is_empty() {
        text.push_str("\n## Trials to look at (logs in failed/trial-N/)\n\n");
        for r in odd {
            text.push_str(&format!(
                "- trial {} ({}, {} at tick {}, seed {}): {}{}\n",
                r.index,
                r.mode,
                r.fault,
                r.tick,
                r.seed,
                r.outcome,
                if r.unsafe_reason.is_empty() {
                    String::new()
                } else {
                    format!("; UNSAFE: {}", r.unsafe_reason)
                }
            ));
        }
    }
    text
}

/// `disasm chaos`.
pub fn chaos(args: &ChaosArgs) -> Result<bool> {
    anyhow::ensure!(args.trials > 0, "--trials must be at least 1");
    anyhow::ensure!(
        args.realtime_s.is_finite() && args.realtime_s >= 3.0,
        "--realtime-s must be at least 3 s (a fault comes after the first 300 ticks), got {}",
        args.realtime_s
    );
    let base = args.launch.load()?;
    let realtime_ticks = (args.realtime_s * 1000.0).round() as u64;
    let trials = plan::plan(args.trials, args.seed, realtime_ticks);
    let launches = trials
        .iter()
        .map(|t| launch_for(&base, t, args.realtime_s))
        .collect::<Result<Vec<_>>>()?;
    // One set of each shape would run, or nothing starts.
    let mut shapes: Vec<&LaunchFile> = Vec::new();
    for (t, l) in trials.iter().zip(&launches) {
        if t.index < 2 * Fault::all().len() {
            shapes.push(l);
        }
    }
    crate::launch::preflight::check_sets(shapes)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut journal = Journal::create(args.out.join("chaos.csv"))?;
    let stop = ShutdownFlag::install()?;
    eprintln!(
        "chaos: {} trials from seed {} (one at a time: a real-time set needs the cores)",
        trials.len(),
        args.seed
    );
    let t0 = Instant::now();
    let mut rows = Vec::new();
    for (t, launch) in trials.iter().zip(&launches) {
        if stop.is_requested() {
            break;
        }
        let row = run_trial(launch, t, args.realtime_s, &args.out, &stop)?;
        if stop.is_requested() {
            break;
        }
        journal.append(&row)?;
        eprintln!(
            "chaos {:>4}/{}: {:<28} {:<9} tick {:>5}: {}{}{}",
            t.index + 1,
            trials.len(),
            row.fault,
            row.mode,
            row.tick,
            row.outcome,
            if row.as_expected {
                ""
            } else {
                "  [NOT AS EXPECTED]"
            },
            if row.unsafe_reason.is_empty() {
                String::new()
            } else {
                format!("  [UNSAFE: {}]", row.unsafe_reason)
            }
        );
        rows.push(row);
    }
    let text = report(&rows, args.seed, t0.elapsed().as_secs_f64());
    let path = args.out.join("report.md");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    println!("{text}");
    anyhow::ensure!(
        rows.len() == trials.len(),
        "stopped after {} of {} trials; they are in {}",
        rows.len(),
        trials.len(),
        args.out.join("chaos.csv").display()
    );
    Ok(rows
        .iter()
        .all(|r| r.as_expected && r.unsafe_reason.is_empty()))
}
