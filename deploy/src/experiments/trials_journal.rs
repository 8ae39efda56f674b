//! The trials of a run as they finish, on disk: `DIR/trials.csv` grows by a line per trial,
//! so a run that is stopped, killed or loses its machine keeps every trial it finished, and
//! `--resume` goes on from there with the trials still missing.
//!
//! A run is only resumed by the same experiment: `DIR/run.json` holds what the trials'
//! results depend on ([`RunIdentity`](crate::experiments::run_identity::RunIdentity), in a [`RunRecord`] with the sweep's points), and a
//! run that differs in any of it is refused with the field named. The rows are read and written by [`crate::experiments::trials_csv`].

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::experiments::run_identity::RunRecord;
use crate::experiments::trial_row::TrialRow;
use crate::experiments::trials_csv;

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
    /// Opens `dir`'s journal for the run `record` describes: a new one, or with `resume` the
    /// earlier run's, whose finished rows it returns (keyed by [`key`]). Without `resume` an
    /// earlier run's trials are not overwritten: that is an error saying how to go on.
    pub fn open(dir: &Path, record: &RunRecord, resume: bool) -> Result<(Self, Finished)> {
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
            let then: RunRecord = serde_json::from_str(&text)
                .with_context(|| format!("reading {}", id_path.display()))?;
            if let Some(diff) = then.identity.difference(&record.identity) {
                bail!(
                    "{}: the earlier trials are another experiment ({diff}): give another --out",
                    id_path.display()
                );
            }
        }
        std::fs::write(&id_path, serde_json::to_string_pretty(record)? + "\n")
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
    fn a_run_written_before_resumes_with_its_rows_as_they_were() {
        let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/trials-classic");
        let dir = std::env::temp_dir().join(format!("deploy-journal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ["trials.csv", "run.json"] {
            std::fs::copy(fixture.join(f), dir.join(f)).unwrap();
        }
        let before = std::fs::read_to_string(fixture.join("trials.csv")).unwrap();
        // A run.json from before runs kept their points: resumed all the same.
        let identity: RunRecord =
            serde_json::from_str(&std::fs::read_to_string(fixture.join("run.json")).unwrap())
                .unwrap();
        assert_eq!(identity.points, None);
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
        let mut other = identity.clone();
        other.identity.method = "neurosymbolic".into();
        let refused = Journal::open(&dir, &other, true).unwrap_err().to_string();
        assert!(refused.contains("another experiment (method"), "{refused}");
        let mut part = identity.clone();
        part.identity.shard = "2/4".parse().unwrap();
        let refused = Journal::open(&dir, &part, true).unwrap_err().to_string();
        assert!(
            refused.contains("another experiment (shard: '1/1' then, '2/4' now)"),
            "{refused}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
