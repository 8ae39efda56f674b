//! `rt_controller model`: the tip kinematics and gravity of a URDF arm as one JSON object, so
//! the model can be checked against another library (Pinocchio), or the model queries timed.
//!
//! ```text
//! rt_controller model --urdf sim/assets/xmate7.urdf --tip tool_tip --q 0,0.5,0,-1.2,0,0.7,0
//! rt_controller model --urdf sim/assets/xmate7.urdf --bench
//! ```

use std::path::PathBuf;

use crate::report::{ModelReport, parse_joint_list};
use crate::{JointVector, RobotModel, UrdfSource};

/// Kinematics and dynamics of a 7-DOF URDF arm.
#[derive(clap::Args, Debug)]
pub struct ModelArgs {
    /// The URDF file (default: the built-in arm).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Tip link (default: the last link of the 7-joint chain).
    #[arg(long)]
    pub tip: Option<String>,
    /// Seven joint positions, comma-separated (rad; m for prismatic joints).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "bench")]
    pub q: Option<String>,
    /// Seven joint velocities; with --qd or --qdd the output adds `inverse_dynamics` and
    /// `mass_matrix`.
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Seven joint accelerations (see --qd).
    #[arg(long, allow_hyphen_values = true)]
    pub qdd: Option<String>,
    /// Time the model queries and print p50/p99/p99.9/max in microseconds (JSON).
    #[arg(long, conflicts_with_all = ["q", "qd", "qdd"])]
    pub bench: bool,
    /// Iterations per benchmark section.
    #[arg(long, default_value_t = 100_000, requires = "bench")]
    pub iterations: usize,
}

/// Runs the command; the JSON to print, or the error message.
pub fn run(args: &ModelArgs) -> Result<String, String> {
    let source = UrdfSource::from_option(args.urdf.as_deref());
    let model = RobotModel::from_source(&source, args.tip.as_deref()).map_err(|e| e.to_string())?;
    if args.bench {
        let report = crate::bench::run(&model, args.iterations);
        return serde_json::to_string_pretty(&report).map_err(|e| e.to_string());
    }
    let q = match &args.q {
        Some(text) => parse_joint_list("--q", text).map_err(|e| e.to_string())?,
        None => return Err("--q is required".to_string()),
    };
    let parse_opt = |field: &str, text: &Option<String>| -> Result<Option<JointVector>, String> {
        text.as_deref()
            .map(|t| parse_joint_list(field, t).map_err(|e| e.to_string()))
            .transpose()
    };
    let qd = parse_opt("--qd", &args.qd)?;
    let qdd = parse_opt("--qdd", &args.qdd)?;
    let motion = match (qd, qdd) {
        (None, None) => None,
        (qd, qdd) => Some((qd.unwrap_or_default(), qdd.unwrap_or_default())),
    };
    let report = ModelReport::evaluate(&model, &q, motion.as_ref().map(|(a, b)| (a, b)));
    serde_json::to_string(&report).map_err(|e| e.to_string())
}
