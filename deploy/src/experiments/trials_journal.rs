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
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::experiments::trial_row::{TrialRow, TrialsConfig};
use crate::experiments::trials_csv;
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
    file: csv::Writer<std::fs::File>,
}

impl Journal {
    /// Opens `dir`'s journal for `identity`: a new one, or with `resume` the earlier run's,
    /// whose finished rows it returns (keyed by [`key`]). Without `resume` an earlier run's
    /// trials are not overwritten: that is an error saying how to go on.
    pub fn open(dir: &Path, identity: &RunIdentity, resume: bool) -> Result<(Self, Finished)> {
        let path = dir.join("trials.csv");
        let id_path = dir.join("run.json");
        let earlier = match std::fs::read_to_string(&path) {
            Ok(text) => trials_csv::parse(&path, &text)?,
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
        Ok((
            Self {
                path,
                file: trials_csv::row_writer(file),
            },
            done,
        ))
    }

    /// Appends a finished trial and flushes it to the OS.
    pub fn append(&mut self, row: &TrialRow) -> Result<()> {
        let context = || format!("appending to {}", self.path.display());
        self.file.serialize(row).with_context(context)?;
        self.file.flush().with_context(context)
    }
}

/// Writes `rows` as a `trials.csv` to `path` through a temporary file beside it, so `path`
/// is never half written.
pub fn write_csv(path: &Path, rows: &[TrialRow]) -> Result<()> {
    let tmp = path.with_extension("csv.tmp");
    std::fs::File::create(&tmp)
        .map_err(anyhow::Error::from)
        .and_then(|f| trials_csv::write(f, rows))
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn a_run_written_before_resumes_with_its_rows_as_they_were() {
        let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/trials-classic");
        let dir = std::env::temp_dir().join(format!("deploy-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["trials.csv", "run.json"] {
            std::fs::copy(fixture.join(f), dir.join(f)).unwrap();
        }
        let before = std::fs::read_to_string(fixture.join("trials.csv")).unwrap();
        let identity: RunIdentity =
            serde_json::from_str(&std::fs::read_to_string(fixture.join("run.json")).unwrap())
                .unwrap();
        let refused = Journal::open(&dir, &identity, false).unwrap_err();
        assert!(refused.to_string().contains("--resume"), "{refused}");
        let (mut journal, done) = Journal::open(&dir, &identity, true).unwrap();
        assert_eq!(done.len(), 6);
        assert!(done.contains_key(&key(0.5, 11)));
        let after = || std::fs::read_to_string(dir.join("trials.csv")).unwrap();
        assert_eq!(after(), before, "rewritten as it was");
        let mut next = done[&key(5.0, 11)].clone();
        next.seed = 12;
        journal.append(&next).unwrap();
        assert_eq!(
            after(),
            format!("{before}classic,5,false,12,false,6,no_engagement,0.065,22.430,5.966\n")
        );
        let other = RunIdentity {
            method: "neurosymbolic".into(),
            ..identity
        };
        let refused = Journal::open(&dir, &other, true).unwrap_err().to_string();
        assert!(refused.contains("another experiment (method"), "{refused}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
