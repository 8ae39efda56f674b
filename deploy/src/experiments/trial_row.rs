//! What a run of trials is and what each trial gives: the configuration ([`TrialsConfig`],
//! [`Sweep`]), a trial's row of `trials.csv` ([`TrialRow`]) and why a trial failed
//! ([`FailureReason`]). Keeping the trials on disk ([`crate::experiments::trials_journal`])
//! and reporting them ([`crate::experiments::trials_report`]) need these types and nothing
//! of running them ([`crate::experiments::trials`]), which uses all three.

use std::path::PathBuf;

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use shared_types::PrimitiveOutcome;

use crate::experiments::shard::Shard;

/// What to run.
#[derive(Debug, Clone)]
pub struct TrialsConfig {
    /// `neurosymbolic` or `classic`.
    pub method: String,
    /// The points, mm.
    pub sigmas_mm: Vec<f64>,
    /// With obstacles (the `obstacles` column and the report's title).
    pub obstacles: bool,
    /// What sigma is.
    pub sweep: Sweep,
    /// The simulator's scenario: `inaccurate`, `obstacle` (with `--obstacles`), or any
    /// other (`pack`, a file).
    pub scenario: String,
    /// Trials per point.
    pub trials: usize,
    /// Seed of trial 0.
    pub seed: u64,
    /// Trials at a time.
    pub jobs: usize,
    /// Where `trials.csv`, `summary.json` and `report.md` go.
    pub out: PathBuf,
    /// Go on with the trials an earlier run of the same experiment left in `out`
    /// ([`crate::experiments::trials_journal`]).
    pub resume: bool,
    /// The part of the sweep to run ([`Shard::WHOLE`] for all of it).
    pub shard: Shard,
}

/// What a point's sigma is the standard deviation of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sweep {
    /// The coarse pose's error, N(0, sigma^2) on the bolt's position (the paper's runs
    /// without obstacles; any scenario).
    Pose,
    /// The obstacle's placement, N(0, sigma^2) around the bolt, with the coarse pose's error
    /// held at `pose_sigma_mm` (the paper's runs with obstacles: 0).
    Obstacle {
        /// The coarse pose's error at every point, mm.
        pose_sigma_mm: f64,
    },
}

impl Sweep {
    /// The simulator's arguments for a point.
    pub fn sim_args(self, sigma_mm: f64) -> Vec<String> {
        match self {
            Sweep::Pose => vec!["--sigma-mm".into(), sigma_mm.to_string()],
            Sweep::Obstacle { pose_sigma_mm } => vec![
                "--sigma-mm".into(),
                pose_sigma_mm.to_string(),
                "--obstacle-sigma-mm".into(),
                sigma_mm.to_string(),
            ],
        }
    }

    /// The charts' x axis.
    pub fn axis_label(self) -> &'static str {
        match self {
            Sweep::Pose => "sigma of the coarse pose's error (mm)",
            Sweep::Obstacle { .. } => "sigma of the obstacle's placement around the bolt (mm)",
        }
    }

    /// What sigma is, in words.
    pub fn describe(self) -> String {
        match self {
            Sweep::Pose => "sigma: the coarse pose's error".into(),
            Sweep::Obstacle { pose_sigma_mm } => format!(
                "sigma: the obstacle's placement around the bolt; the coarse pose's error {pose_sigma_mm} mm"
            ),
        }
    }
}

/// Why a trial did not take the bolt out. Its serde name is its name in `trials.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureReason {
    /// Insert never engaged the hex.
    NoEngagement,
    /// The socket cammed out while unscrewing.
    CamOut,
    /// Unscrewing was stopped before a cam-out: the tool's feed left the thread's pitch.
    FeedMismatch,
    /// Push left something in the clearance zone.
    ObstacleNotCleared,
    /// A primitive ran out of time.
    PrimitiveTimeout,
    /// The bolt did not break loose.
    SeizedBolt,
    /// Perception misled the primitive (Mate left a residual, or lost the head).
    PerceptionWrong,
    /// The controller's safety layer stopped the arm.
    SafetyStop,
    /// The episode's sim-time budget ran out with the planner still at work.
    Budget,
    /// A process of the set failed.
    ProcessFailed,
}

impl FailureReason {
    /// Every reason.
    pub const ALL: [FailureReason; 10] = [
        FailureReason::NoEngagement,
        FailureReason::CamOut,
        FailureReason::FeedMismatch,
        FailureReason::ObstacleNotCleared,
        FailureReason::PrimitiveTimeout,
        FailureReason::SeizedBolt,
        FailureReason::PerceptionWrong,
        FailureReason::SafetyStop,
        FailureReason::Budget,
        FailureReason::ProcessFailed,
    ];

    /// Its name in `trials.csv` (its serde name) and the reports.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureReason::NoEngagement => "no_engagement",
            FailureReason::CamOut => "cam_out",
            FailureReason::FeedMismatch => "feed_mismatch",
            FailureReason::ObstacleNotCleared => "obstacle_not_cleared",
            FailureReason::PrimitiveTimeout => "primitive_timeout",
            FailureReason::SeizedBolt => "seized_bolt",
            FailureReason::PerceptionWrong => "perception_wrong",
            FailureReason::SafetyStop => "safety_stop",
            FailureReason::Budget => "budget",
            FailureReason::ProcessFailed => "process_failed",
        }
    }

    /// The reason a primitive's outcome (as the planner records it, by name) stands for;
    /// `None` for a success, a preempted goal or a name no outcome has.
    pub fn of_outcome(outcome: &str) -> Option<Self> {
        let outcome: PrimitiveOutcome =
            serde_json::from_value(serde_json::Value::String(outcome.to_owned())).ok()?;
        Some(match outcome {
            PrimitiveOutcome::Succeeded | PrimitiveOutcome::Preempted => return None,
            // Insert did not seat on the hex: it searched its turns without dropping, or the
            // spindle jammed short of the depth (the socket on a block's edge).
            PrimitiveOutcome::NoEngagement | PrimitiveOutcome::DepthNotReached => {
                FailureReason::NoEngagement
            }
            PrimitiveOutcome::CamOut => FailureReason::CamOut,
            PrimitiveOutcome::FeedMismatch => FailureReason::FeedMismatch,
            PrimitiveOutcome::ObstacleNotCleared => FailureReason::ObstacleNotCleared,
            PrimitiveOutcome::Timeout => FailureReason::PrimitiveTimeout,
            PrimitiveOutcome::Seized => FailureReason::SeizedBolt,
            PrimitiveOutcome::ResidualTooLarge | PrimitiveOutcome::TargetNotSeen => {
                FailureReason::PerceptionWrong
            }
            PrimitiveOutcome::SafetyStop => FailureReason::SafetyStop,
            // The controller refused a goal of the planner's: a fault of the set.
            PrimitiveOutcome::InvalidGoal => FailureReason::ProcessFailed,
        })
    }
}

/// One row of `trials.csv`. Its fields, in this order, are the file's columns and their
/// names its header: the journal ([`crate::experiments::trials_journal`]) writes and reads
/// the rows through serde and this struct alone.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// `neurosymbolic` or `classic`.
    pub method: String,
    /// The point.
    #[serde(serialize_with = "shortest")]
    pub sigma_mm: f64,
    /// With an obstacle.
    pub obstacles: bool,
    /// The episode's seed.
    pub seed: u64,
    /// The bolt came out and the planner finished.
    pub success: bool,
    /// Primitives executed.
    pub steps: usize,
    /// Why not, for a failed trial.
    #[serde(deserialize_with = "reason_named")]
    pub failure_reason: Option<FailureReason>,
    /// Largest spindle torque of any Insert, Nm (0 without one).
    #[serde(serialize_with = "three_decimals")]
    pub max_insert_torque_nm: f64,
    /// The episode's length on the robot's clock, s.
    #[serde(serialize_with = "three_decimals")]
    pub sim_s: f64,
    /// Its wall time, s.
    #[serde(serialize_with = "three_decimals")]
    pub wall_s: f64,
}

/// Sigma as Rust prints an `f64` (`0`, `0.5`, `5`): the shortest text that reads back as
/// the same bits, which key the trials of a run (`trials_journal::key`), and the form
/// `trials.csv` has always had (csv's own is ryu's, `0.0`, `5.0`).
fn shortest<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// A failure reason by its name, none for an empty field. Read here rather than derived:
/// csv locates only the errors of the values it parses itself (numbers, flags), and a name
/// that is no reason must still name its column.
fn reason_named<'de, D: Deserializer<'de>>(d: D) -> Result<Option<FailureReason>, D::Error> {
    let Some(name) = Option::<String>::deserialize(d)? else {
        return Ok(None);
    };
    match FailureReason::ALL.into_iter().find(|r| r.as_str() == name) {
        Some(r) => Ok(Some(r)),
        None => Err(serde::de::Error::custom(format!(
            "failure_reason: '{name}' is not a reason (one of {})",
            FailureReason::ALL.map(FailureReason::as_str).join(", ")
        ))),
    }
}

/// Three decimals, the form `trials.csv` has always had for torques and times.
fn three_decimals<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{v:.3}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_primitives_name_the_reason_and_unknown_outcomes_do_not() {
        assert_eq!(
            FailureReason::of_outcome("NoEngagement"),
            Some(FailureReason::NoEngagement)
        );
        assert_eq!(
            FailureReason::of_outcome("ResidualTooLarge"),
            Some(FailureReason::PerceptionWrong)
        );
        // Jammed short of the depth: the socket did not seat either.
        assert_eq!(
            FailureReason::of_outcome("DepthNotReached"),
            Some(FailureReason::NoEngagement)
        );
        assert_eq!(FailureReason::of_outcome("Succeeded"), None);
        assert_eq!(FailureReason::of_outcome("Preempted"), None);
        assert_eq!(FailureReason::of_outcome("NoSuchOutcome"), None);
        // Every failure an Insert, Mate, Push or Disassemble can report has a reason.
        for o in PrimitiveOutcome::ALL {
            let name = serde_json::to_value(o).unwrap();
            let reason = FailureReason::of_outcome(name.as_str().unwrap());
            let benign = matches!(o, PrimitiveOutcome::Succeeded | PrimitiveOutcome::Preempted);
            assert_eq!(reason.is_none(), benign, "{o:?}");
        }
    }

    #[test]
    fn a_reason_has_one_name_in_the_csv_and_the_reports() {
        for r in FailureReason::ALL {
            assert_eq!(serde_json::to_value(r).unwrap(), r.as_str(), "{r:?}");
        }
    }
}
