//! The trials of a run as they finish, on disk: `DIR/trials.csv` grows by a line per trial,
//! so a run that is stopped, killed or loses its machine keeps every trial it finished, and
//! `--resume` goes on from there with the trials still missing.
//!
//! A run is only resumed by the same experiment: `DIR/run.json` holds what the trials'
//! results depend on (method, sweep, scenario, first seed, and a fingerprint of the process
//! binaries, the launch file and the scenarios, URDF and domains the processes read; the
//! models are compiled into `perception`), and a run
//! that differs in any of them is refused with the field named.

use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::experiments::trial_row::{FailureReason, TrialRow, TrialsConfig};
use crate::launch::binaries::resolve_binary;
use crate::launch::launch_file::LaunchFile;

/// What the results of a run's trials depend on; two runs with the same identity give the
/// same rows for the same (sigma, seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunIdentity {
    /// `neurosymbolic` or `classic`.
    pub method: String,
    /// The `obstacles` column.
    pub obstacles: bool,
    /// What sigma is ([`crate::experiments::trial_row::Sweep::describe`]).
    pub sweep: String,
    /// The simulator's scenario.
    pub scenario: String,
    /// Seed of trial 0.
    pub seed: u64,
    /// CRC-32 of every process binary of the launch file, of its process list and of the
    /// files the processes read at run time ([`RUN_TIME_FILES`]), hex.
    pub build: String,
}

/// The directories of the source tree whose files the processes read at run time, by
/// default: the shipped scenarios, the robot's URDF, the planner's domain.
const RUN_TIME_FILES: [&str; 3] = ["sim/scenarios", "sim/assets", "planner/domains"];

impl RunIdentity {
    /// The identity of `cfg` run on `base`, reading the binaries `base` starts.
    pub fn of(base: &LaunchFile, cfg: &TrialsConfig) -> Result<Self> {
        let mut crc = crc32fast::Hasher::new();
        crc.update(format!("{:?}", base.processes).as_bytes());
        for p in &base.processes {
            let path = resolve_binary(&p.binary)
                .map_err(|e| anyhow::anyhow!("process '{}': {e}", p.name))?;
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            crc.update(&bytes);
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for dir in RUN_TIME_FILES {
            let dir = root.join(dir);
            let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
                Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).collect(),
                // A binary run away from its source tree reads none of them.
                Err(_) => continue,
            };
            files.sort();
            for f in files.iter().filter(|f| f.is_file()) {
                crc.update(f.file_name().unwrap_or_default().as_encoded_bytes());
                crc.update(&std::fs::read(f).with_context(|| format!("reading {}", f.display()))?);
            }
        }
        Ok(Self {
            method: cfg.method.clone(),
            obstacles: cfg.obstacles,
            sweep: cfg.sweep.describe(),
            scenario: cfg.scenario.clone(),
            seed: cfg.seed,
            build: format!("{:08x}", crc.finalize()),
        })
    }

    /// The first field in which `self` (the earlier run) and `now` differ, with both values.
    fn difference(&self, now: &Self) -> Option<String> {
        let fields = [
            ("method", self.method.clone(), now.method.clone()),
            (
                "obstacles",
                self.obstacles.to_string(),
                now.obstacles.to_string(),
            ),
            ("sweep", self.sweep.clone(), now.sweep.clone()),
            ("scenario", self.scenario.clone(), now.scenario.clone()),
            ("seed", self.seed.to_string(), now.seed.to_string()),
            (
                "build (the process binaries, the launch file, or the scenarios, URDF or domains)",
                self.build.clone(),
                now.build.clone(),
            ),
        ];
        fields
            .into_iter()
            .find(|(_, a, b)| a != b)
            .map(|(name, a, b)| format!("{name}: '{a}' then, '{b}' now"))
    }
}

/// The columns of `trials.csv`, its first line.
pub const HEADER: &str =
    "method,sigma_mm,obstacles,seed,success,steps,failure_reason,max_insert_torque_nm,sim_s,wall_s";

/// One row of `trials.csv`, without its newline.
pub fn csv_line(r: &TrialRow) -> String {
    format!(
        "{},{},{},{},{},{},{},{:.3},{:.3},{:.3}",
        r.method,
        r.sigma_mm,
        r.obstacles,
        r.seed,
        r.success,
        r.steps,
        r.failure_reason.map_or("", FailureReason::as_str),
        r.max_insert_torque_nm,
        r.sim_s,
        r.wall_s
    )
}

/// The rows of a `trials.csv` (`path` names it in errors). A last line cut short (the run
/// was killed while writing it) is dropped with a warning; any other bad line is an error
/// naming its line and field.
pub fn parse_csv(path: &Path, text: &str) -> Result<Vec<TrialRow>> {
    let mut lines = text.split_inclusive('\n').enumerate();
    match lines.next() {
        Some((_, h)) if h.trim_end() == HEADER => {}
        Some((_, h)) => bail!(
            "{}:1: not a trials file: the header is '{}', expected '{HEADER}'",
            path.display(),
            h.trim_end()
        ),
        None => return Ok(Vec::new()),
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        if !line.ends_with('\n') {
            eprintln!(
                "{}:{}: the last line is cut short (the run was killed while writing it); that trial runs again",
                path.display(),
                i + 1
            );
            break;
        }
        let row = parse_row(line.trim_end())
            .map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), i + 1))?;
        rows.push(row);
    }
    Ok(rows)
}

fn parse_row(line: &str) -> Result<TrialRow, String> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != 10 {
        return Err(format!("{} fields, expected 10 ({HEADER})", f.len()));
    }
    fn num<T: std::str::FromStr>(name: &str, s: &str) -> Result<T, String> {
        s.parse()
            .map_err(|_| format!("{name}: '{s}' is not a number"))
    }
    let flag = |name: &str, s: &str| match s {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("{name}: '{s}' is neither true nor false")),
    };
    Ok(TrialRow {
        method: f[0].to_string(),
        sigma_mm: num("sigma_mm", f[1])?,
        obstacles: flag("obstacles", f[2])?,
        seed: num("seed", f[3])?,
        success: flag("success", f[4])?,
        steps: num("steps", f[5])?,
        failure_reason: match f[6] {
            "" => None,
            s => Some(
                FailureReason::parse(s)
                    .ok_or_else(|| format!("failure_reason: '{s}' is not a reason"))?,
            ),
        },
        max_insert_torque_nm: num("max_insert_torque_nm", f[7])?,
        sim_s: num("sim_s", f[8])?,
        wall_s: num("wall_s", f[9])?,
    })
}

/// A trial's place in a run: its point and seed (sigma by its bits, as printed and read back
/// exactly).
pub fn key(sigma_mm: f64, seed: u64) -> (u64, u64) {
    (sigma_mm.to_bits(), seed)
}

/// The trials a run finished, by [`key`].
pub type Finished = HashMap<(u64, u64), TrialRow>;

/// `trials.csv` of a run, open for the rows still to come.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: std::fs::File,
}

impl Journal {
    /// Opens `dir`'s journal for `identity`: a new one, or with `resume` the earlier run's,
    /// whose finished rows it returns (keyed by [`key`]). Without `resume` an earlier run's
    /// trials are not overwritten: that is an error saying how to go on.
    pub fn open(dir: &Path, identity: &RunIdentity, resume: bool) -> Result<(Self, Finished)> {
        let path = dir.join("trials.csv");
        let id_path = dir.join("run.json");
        let earlier = match std::fs::read_to_string(&path) {
            Ok(text) => parse_csv(&path, &text)?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        if !earlier.is_empty() && !resume {
            bail!(
                "{} holds {} trials of an earlier run: --resume goes on with them, or give another --out",
                path.display(),
                earlier.len()
            );
        }
        if !earlier.is_empty() {
            let text = std::fs::read_to_string(&id_path).with_context(|| {
                format!(
                    "reading {} (what the earlier trials ran; without it they cannot be resumed)",
                    id_path.display()
                )
            })?;
            let then: RunIdentity = serde_json::from_str(&text)
                .with_context(|| format!("reading {}", id_path.display()))?;
            if let Some(diff) = then.difference(identity) {
                bail!(
                    "{}: the earlier trials are another experiment ({diff}): give another --out",
                    id_path.display()
                );
            }
        }
        std::fs::write(&id_path, serde_json::to_string_pretty(identity)? + "\n")
            .with_context(|| format!("writing {}", id_path.display()))?;
        // The journal starts as the earlier rows, whole lines only.
        write_csv(&path, &earlier)?;
        let done = earlier
            .into_iter()
            .map(|row| (key(row.sigma_mm, row.seed), row))
            .collect();
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok((Self { path, file }, done))
    }

    /// Appends a finished trial and flushes it to the OS.
    pub fn append(&mut self, row: &TrialRow) -> Result<()> {
        writeln!(self.file, "{}", csv_line(row))
            .with_context(|| format!("appending to {}", self.path.display()))
    }
}

/// Writes `rows` as a `trials.csv` to `path` through a temporary file beside it, so `path`
/// is never half written.
pub fn write_csv(path: &Path, rows: &[TrialRow]) -> Result<()> {
    let mut text = String::from(HEADER);
    text.push('\n');
    for r in rows {
        text.push_str(&csv_line(r));
        text.push('\n');
    }
    let tmp = path.with_extension("csv.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(sigma_mm: f64, seed: u64, reason: Option<FailureReason>) -> TrialRow {
        TrialRow {
            method: "classic".into(),
            sigma_mm,
            obstacles: true,
            seed,
            success: reason.is_none(),
            steps: 4,
            failure_reason: reason,
            max_insert_torque_nm: 4.8,
            sim_s: 17.25,
            wall_s: 3.5,
        }
    }

    #[test]
    fn rows_read_back_as_written_and_a_cut_last_line_is_dropped() {
        let rows = [
            row(0.5, 3, None),
            row(2.0, 4, Some(FailureReason::NoEngagement)),
        ];
        let mut text = format!("{HEADER}\n");
        for r in &rows {
            text.push_str(&csv_line(r));
            text.push('\n');
        }
        let path = Path::new("trials.csv");
        let back = parse_csv(path, &text).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in back.iter().zip(&rows) {
            assert_eq!(csv_line(a), csv_line(b));
        }
        // Killed mid-line: the line is not a trial.
        let cut = format!("{text}classic,1,true,9,fal");
        assert_eq!(parse_csv(path, &cut).unwrap().len(), 2);
        // A bad line inside is an error naming its line and field.
        let bad = text.replacen("true,3,true", "true,3,maybe", 1);
        let err = parse_csv(path, &bad).unwrap_err().to_string();
        assert!(
            err.contains("trials.csv:") && err.contains("success"),
            "{err}"
        );
        let err = parse_csv(path, "a,b\n").unwrap_err().to_string();
        assert!(err.contains("trials.csv:1: not a trials file"), "{err}");
    }

    #[test]
    fn an_identity_names_the_field_that_differs() {
        let a = RunIdentity {
            method: "classic".into(),
            obstacles: false,
            sweep: "pose".into(),
            scenario: "inaccurate".into(),
            seed: 0,
            build: "0badf00d".into(),
        };
        assert_eq!(a.difference(&a.clone()), None);
        let b = RunIdentity {
            method: "neurosymbolic".into(),
            ..a.clone()
        };
        assert!(a.difference(&b).unwrap().starts_with("method"));
        let c = RunIdentity {
            build: "12345678".into(),
            ..a.clone()
        };
        assert!(a.difference(&c).unwrap().starts_with("build"));
    }
}
