//! What the results of a run of trials depend on, so `--resume` goes on only with the same
//! experiment and `disasm merge` joins only parts of one: the method, the sweep, the
//! scenario, the first seed, the part of the sweep (`--shard`), and a fingerprint of what the
//! processes run. Beside it `run.json` keeps the sweep's points ([`SweepPoints`]), which a
//! merge needs to know which trials a whole run holds.
//!
//! The fingerprint covers the process binaries, the launch file's processes and their
//! arguments, and every file the launch file or an option names: an argument of a process
//! that is a file, and `--scenario FILE`. The defaults a process uses (the shipped
//! scenarios, the URDF, the domains, the models) are its binary's to carry compiled in, and
//! are covered with it; the fingerprint reads nothing of the source tree, so a run away
//! from it is fingerprinted like one beside it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::experiments::shard::Shard;
use crate::experiments::trial_row::{Sweep, TrialsConfig};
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
    /// The part of the sweep the run is (`--shard`); absent in `run.json` for the whole.
    #[serde(default, skip_serializing_if = "is_whole")]
    pub shard: Shard,
    /// CRC-32 of the launch file's process list, of every process binary it starts and of
    /// every file it or the scenario names (see the module's opening), hex.
    pub build: String,
}

impl RunIdentity {
    /// The identity of `cfg` run on `base`, reading the binaries `base` starts and the
    /// files it names.
    pub fn of(base: &LaunchFile, cfg: &TrialsConfig) -> Result<Self> {
        let mut crc = crc32fast::Hasher::new();
        crc.update(format!("{:?}", base.processes).as_bytes());
        for p in &base.processes {
            let path = resolve_binary(&p.binary)
                .with_context(|| format!("{}: process '{}'", base.source, p.name))?;
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            crc.update(&bytes);
        }
        for f in named_files(base, &cfg.scenario) {
            crc.update(f.as_os_str().as_encoded_bytes());
            crc.update(&std::fs::read(&f).with_context(|| format!("reading {}", f.display()))?);
        }
        Ok(Self {
            method: cfg.method.clone(),
            obstacles: cfg.obstacles,
            sweep: cfg.sweep.describe(),
            scenario: cfg.scenario.clone(),
            seed: cfg.seed,
            shard: cfg.shard,
            build: format!("{:08x}", crc.finalize()),
        })
    }

    /// The first field in which `self` (the earlier run) and `now` differ, with both values.
    pub fn difference(&self, now: &Self) -> Option<String> {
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
            ("shard", self.shard.to_string(), now.shard.to_string()),
            (
                "build (the process binaries, the launch file's processes, or a file they or \
                 --scenario name)",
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

fn is_whole(shard: &Shard) -> bool {
    shard.is_whole()
}

/// The points of a sweep and its trials per point: what a whole run of it holds, by which
/// `disasm merge` finds the trials its parts miss or both ran. Not part of the identity: a
/// resumed run may ask for more trials per point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoints {
    /// The points, mm, in the order of the report.
    pub sigmas_mm: Vec<f64>,
    /// Trials per point.
    pub trials: usize,
    /// With obstacles: the coarse pose's error at every point, mm (the sweep is the
    /// obstacle's placement); none for a sweep of the pose's error.
    pub pose_sigma_mm: Option<f64>,
}

impl SweepPoints {
    /// What sigma is in this sweep.
    pub fn sweep(&self) -> Sweep {
        match self.pose_sigma_mm {
            Some(pose_sigma_mm) => Sweep::Obstacle { pose_sigma_mm },
            None => Sweep::Pose,
        }
    }
}

/// What `run.json` holds: the identity, and the sweep's points (missing in a `run.json`
/// written before runs kept them, which can be resumed but not merged).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// What the trials' results depend on.
    #[serde(flatten)]
    pub identity: RunIdentity,
    /// The sweep's points and trials per point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<SweepPoints>,
}

impl RunRecord {
    /// The record of `cfg` run on `base` (see [`RunIdentity::of`]).
    pub fn of(base: &LaunchFile, cfg: &TrialsConfig) -> Result<Self> {
        Ok(Self {
            identity: RunIdentity::of(base, cfg)?,
            points: Some(SweepPoints {
                sigmas_mm: cfg.sigmas_mm.clone(),
                trials: cfg.trials,
                pose_sigma_mm: match cfg.sweep {
                    Sweep::Pose => None,
                    Sweep::Obstacle { pose_sigma_mm } => Some(pose_sigma_mm),
                },
            }),
        })
    }
}

/// The files a run names, in the order named: each argument of a process of `base` (or the
/// value of an `--option=VALUE` argument) that is a file, then `scenario` when it is one. A
/// shipped scenario's name (`inaccurate`, ...) is no file; its text is in the simulator.
fn named_files(base: &LaunchFile, scenario: &str) -> Vec<PathBuf> {
    let args = base.processes.iter().flat_map(|p| p.args.iter());
    args.map(|a| a.split_once('=').map_or(a.as_str(), |(_, value)| value))
        .chain(std::iter::once(scenario))
        .map(Path::new)
        .filter(|p| p.is_file())
        .map(Path::to_path_buf)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(scenario: &str) -> TrialsConfig {
        TrialsConfig {
            method: "classic".into(),
            sigmas_mm: vec![0.0],
            obstacles: false,
            sweep: Sweep::Pose,
            scenario: scenario.into(),
            trials: 1,
            seed: 0,
            jobs: 1,
            out: PathBuf::from("out"),
            resume: false,
            shard: Shard::WHOLE,
        }
    }

    /// A set whose one process is the test executable itself: a binary that exists.
    fn set(args: &[String]) -> LaunchFile {
        let exe = std::env::current_exe().unwrap();
        let args: Vec<String> = args.iter().map(|a| format!("{a:?}")).collect();
        LaunchFile::parse(
            "t.toml",
            &format!(
                "[run]\nends_with = \"p\"\n[[process]]\nname = \"p\"\nbinary = {:?}\nargs = [{}]\n",
                exe.display().to_string(),
                args.join(", ")
            ),
        )
        .unwrap()
    }

    #[test]
    fn an_identity_names_the_field_that_differs() {
        let a = RunIdentity {
            method: "classic".into(),
            obstacles: false,
            sweep: "pose".into(),
            scenario: "inaccurate".into(),
            seed: 0,
            shard: Shard::WHOLE,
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
    fn the_files_named_by_the_launch_file_and_the_scenario_are_fingerprinted() {
        let dir = std::env::temp_dir().join(format!("deploy-identity-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let scenario = dir.join("mine.toml");
        let urdf = dir.join("arm.urdf");
        std::fs::write(&scenario, "a").unwrap();
        std::fs::write(&urdf, "b").unwrap();
        let scenario_s = scenario.display().to_string();
        let base = set(&[
            format!("--urdf={}", urdf.display()),
            "--duration-s".into(),
            "10".into(),
        ]);
        assert_eq!(
            named_files(&base, &scenario_s),
            [urdf.clone(), scenario.clone()]
        );
        assert_eq!(
            named_files(&base, "inaccurate"),
            std::slice::from_ref(&urdf)
        );

        let build = |base: &LaunchFile, scenario: &str| {
            RunIdentity::of(base, &config(scenario)).unwrap().build
        };
        let first = build(&base, &scenario_s);
        assert_eq!(
            build(&base, &scenario_s),
            first,
            "the same files, the same build"
        );
        std::fs::write(&scenario, "a, edited").unwrap();
        let edited = build(&base, &scenario_s);
        assert_ne!(edited, first, "an edited --scenario file");
        std::fs::write(&urdf, "b, edited").unwrap();
        assert_ne!(
            build(&base, &scenario_s),
            edited,
            "an edited file the launch file names"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_missing_binary_is_named_with_its_launch_file_and_process() {
        let base = LaunchFile::parse(
            "t.toml",
            "[run]\nends_with = \"p\"\n[[process]]\nname = \"p\"\nbinary = \"no-such-binary\"\n",
        )
        .unwrap();
        let e = RunIdentity::of(&base, &config("inaccurate")).unwrap_err();
        let text = format!("{e:#}");
        assert!(
            text.starts_with("t.toml: process 'p': binary 'no-such-binary' is neither in"),
            "{text}"
        );
    }
}
