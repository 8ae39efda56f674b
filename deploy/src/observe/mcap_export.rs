//! `disasm export REC --mcap FILE`: a recording (`disasm run --record`) as an MCAP file for
//! Foxglove, written with the `foxglove` crate's writer and its well-known schemas.
//!
//! The recording holds every message the robot side sent and received, in the order it
//! handled them; each becomes its channels' messages (see [`crate::observe::mcap_channels`])
//! in that order, stamped in robot time. The arm and the world come from the simulator's
//! arguments in the recording's header (see [`EpisodeSetup`]), the plans from the
//! planner's report when one is given. Nothing depends on the wall clock, so one recording
//! always gives the same file.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use bytemuck::Pod;
use foxglove::Context;
use recording::{RecordedTopic, Recording};
use services::metrics::ProcessReport;
use shared_types::{
    CoarseBolts, DepthFrame, GroundTruthSample, JointCommand, PlannerStatus, PredicateBelief,
    PrimitiveGoal, PrimitiveResult, RobotState, SimControl, SurveyRequest, TaskSpec,
};

use crate::observe::arm_frames::ArmFrames;
use crate::observe::episode_setup::EpisodeSetup;
use crate::observe::mcap_channels::EpisodeChannels;
use crate::observe::scene_entities::Scene;

/// The options of `disasm export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The recording (`disasm run --record FILE`).
    recording: PathBuf,
    /// Write the episode as an MCAP file here (replaced if it exists).
    #[arg(long)]
    mcap: PathBuf,
    /// The run's report directory (`disasm run --record FILE --reports DIR`): the planner's
    /// report there gives the plans to log beside the goals.
    #[arg(long)]
    reports: Option<PathBuf>,
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportSummary {
    /// Records of the recording read, by topic name.
    pub records: BTreeMap<&'static str, usize>,
    /// The MCAP file's size, bytes.
    pub bytes: u64,
}

/// The plans the planner chose, one per executed step, from its report's records.
pub fn plans_of(planner: &ProcessReport) -> Vec<String> {
    planner
        .records
        .iter()
        .map(|r| {
            r.get("plan")
                .and_then(|p| p.as_str())
                .unwrap_or("")
                .to_owned()
        })
        .collect()
}

fn message<T: Pod>(rec: &Recording, topic: RecordedTopic, i: usize) -> Result<T> {
    rec.message::<T>(topic, i).with_context(|| {
        format!(
            "{}: record {i} of {} cannot be read as its type",
            rec.path.display(),
            topic.name()
        )
    })
}

/// Writes the episode of the recording `rec` to the MCAP file `out`, the planner's `plans`
/// logged with the goals.
pub fn export(rec: &Path, out: &Path, plans: Vec<String>) -> Result<ExportSummary> {
    let rec = Recording::open(rec)?;
    let header = &rec.header;
    let sim = crate::launch::binaries::resolve_binary(crate::launch::record::SIMULATOR)?;
    let setup = EpisodeSetup::from_simulator(&sim, &header.robot_side_args)
        .with_context(|| format!("{}: the episode's world", rec.path.display()))?;
    let frames = ArmFrames::new(&setup.arm)?;
    let scene = Scene::new(&setup, frames.root());
    let ctx = Context::new();
    let mut channels = EpisodeChannels::open(&ctx, frames, scene, plans)?;
    let file =
        std::fs::File::create(out).with_context(|| format!("cannot create {}", out.display()))?;
    let writer = ctx
        .mcap_writer()
        .create(BufWriter::with_capacity(1 << 20, file))
        .with_context(|| format!("starting the MCAP file {}", out.display()))?;
    channels.start(0);
    let mut records = BTreeMap::new();
    for (topic, i) in rec.in_order() {
        *records.entry(topic.name()).or_insert(0) += 1;
        match topic {
            RecordedTopic::State => channels.state(&message::<RobotState>(&rec, topic, i)?),
            RecordedTopic::Command => channels.command(&message::<JointCommand>(&rec, topic, i)?),
            RecordedTopic::Wrist | RecordedTopic::Global => {
                channels.frame(&message::<DepthFrame>(&rec, topic, i)?)
            }
            RecordedTopic::Belief => channels.belief(&message::<PredicateBelief>(&rec, topic, i)?),
            RecordedTopic::Goal => channels.goal(&message::<PrimitiveGoal>(&rec, topic, i)?),
            RecordedTopic::Feedback => {}
            RecordedTopic::Result => channels.result(&message::<PrimitiveResult>(&rec, topic, i)?),
            RecordedTopic::Task => channels.task(&message::<TaskSpec>(&rec, topic, i)?),
            RecordedTopic::Status => channels.status(&message::<PlannerStatus>(&rec, topic, i)?),
            RecordedTopic::Control => channels.control(&message::<SimControl>(&rec, topic, i)?),
            RecordedTopic::Truth => channels.truth(&message::<GroundTruthSample>(&rec, topic, i)?),
            RecordedTopic::Survey => {
                channels.survey_request(&message::<SurveyRequest>(&rec, topic, i)?)
            }
            RecordedTopic::Bolts => channels.survey(&message::<CoarseBolts>(&rec, topic, i)?),
        }
    }
    let mut file = writer
        .close()
        .with_context(|| format!("finishing the MCAP file {}", out.display()))?;
    std::io::Write::flush(&mut file).with_context(|| format!("writing {}", out.display()))?;
    drop(file);
    let bytes = std::fs::metadata(out)
        .with_context(|| format!("reading back {}", out.display()))?
        .len();
    Ok(ExportSummary { records, bytes })
}

/// `disasm export`: converts the recording, prints what it wrote.
pub fn command(args: &ExportArgs) -> Result<ExitCode> {
    let plans = match &args.reports {
        Some(dir) => {
            let path = dir.join("planner.json");
            let report = ProcessReport::read(&path)
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("reading the planner's report {}", path.display()))?;
            plans_of(&report)
        }
        None => Vec::new(),
    };
    let summary = export(&args.recording, &args.mcap, plans)?;
    let total: usize = summary.records.values().sum();
    println!(
        "{}: {total} records of {} exported to {} ({:.1} MB)",
        args.recording.display(),
        summary.records.len(),
        args.mcap.display(),
        summary.bytes as f64 / 1e6
    );
    Ok(ExitCode::SUCCESS)
}
