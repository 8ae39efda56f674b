//! `disasm run --plots DIR`: charts of one episode for a person, from its recording: the
//! measured joint torques, the spindle torque against the 5 Nm Insert limit, the force at
//! the flange, and the two neural predicates' probabilities, each against the robot's
//! clock, with a dashed line where each primitive started.
//!
//! The run records the episode (the simulator's `--record`, [`crate::launch::record`]) into
//! a file of the run (or the user's `--record FILE`), and the charts are drawn from it, so
//! they show exactly the messages the set exchanged. Text uses the font of
//! [`crate::experiments::plot`].

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use plotters::prelude::*;
use recording::{RecordedTopic, Recording};
use shared_types::{NUM_JOINTS, PredicateBelief, PrimitiveGoal, RobotState};

/// The spindle torque Insert must stay below, Nm (the paper's limit).
pub const INSERT_LIMIT_NM: f64 = 5.0;

/// Robot seconds per tick.
const TICK_S: f64 = 1e-3;

/// What the charts are drawn from, read out of a recording.
#[derive(Debug, Clone, Default)]
pub struct EpisodeSeries {
    /// Robot time of each state, s.
    pub t: Vec<f64>,
    /// Measured torque of each joint at each state, Nm.
    pub joint_torque: [Vec<f64>; NUM_JOINTS],
    /// Spindle torque at each state, Nm.
    pub spindle_torque: Vec<f64>,
    /// Flange force x, y, z at each state, N (flange frame).
    pub flange_force: [Vec<f64>; 3],
    /// Robot time of each belief, s, with p(target_aim) and p(target_clear).
    pub beliefs: Vec<(f64, f64, f64)>,
    /// Robot time each primitive started, s, and its name.
    pub primitives: Vec<(f64, String)>,
}

impl EpisodeSeries {
    /// The series of the recording in `path`; the error names the file.
    pub fn read(path: &Path) -> Result<Self> {
        let rec = Recording::open(path).with_context(|| format!("reading {}", path.display()))?;
        let mut s = Self::default();
        let bad = |what: &str, i: usize| anyhow!("{}: {what} {i} is malformed", path.display());
        for i in 0..rec.count(RecordedTopic::State) {
            let st: RobotState = rec
                .message(RecordedTopic::State, i)
                .ok_or_else(|| bad("state", i))?;
            s.t.push(st.header.tick as f64 * TICK_S);
            for (j, tau) in st.tau_measured.iter().enumerate() {
                s.joint_torque[j].push(*tau);
            }
            s.spindle_torque.push(st.spindle_torque);
            for (k, f) in st.flange_wrench[..3].iter().enumerate() {
                s.flange_force[k].push(*f);
            }
        }
        for i in 0..rec.count(RecordedTopic::Belief) {
            let b: PredicateBelief = rec
                .message(RecordedTopic::Belief, i)
                .ok_or_else(|| bad("belief", i))?;
            s.beliefs.push((
                b.header.tick as f64 * TICK_S,
                f64::from(b.target_aim[0]),
                f64::from(b.target_clear[0]),
            ));
        }
        let mut last_goal = 0;
        for i in 0..rec.count(RecordedTopic::Goal) {
            let g: PrimitiveGoal = rec
                .message(RecordedTopic::Goal, i)
                .ok_or_else(|| bad("goal", i))?;
            // A goal can be recorded more than once (seen in two waits): each started once.
            if g.goal_id <= last_goal {
                continue;
            }
            last_goal = g.goal_id;
            let name = g
                .kind()
                .map_or_else(|_| format!("kind {}", g.kind), |k| format!("{k:?}"));
            s.primitives.push((g.header.tick as f64 * TICK_S, name));
        }
        if s.t.is_empty() {
            bail!(
                "{}: no robot state recorded: nothing to chart",
                path.display()
            );
        }
        Ok(s)
    }
}

/// One line of a chart, and whether it is dashed.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    dashed: bool,
}

impl Line {
    fn new(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            colour,
            dashed: false,
        }
    }
}

const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// The smallest range holding every point of `lines` (and `extra`), with a margin below and
/// room above for the legend and the primitives' names.
fn y_range(lines: &[Line], extra: &[f64]) -> Range<f64> {
    let values = lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .chain(extra.iter().copied())
        .filter(|v| v.is_finite());
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad)..(hi + 7.0 * pad)
}

/// Draws one chart of lines against robot time into the PNG `path`, with the primitives'
/// starts as dashed grey lines named at the top.
fn draw(
    path: &Path,
    title: &str,
    y_label: &str,
    y: Range<f64>,
    t_end: f64,
    lines: &[Line],
    primitives: &[(f64, String)],
) -> Result<()> {
    crate::experiments::plot::font().map_err(anyhow::Error::msg)?;
    let fail = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut cc = ChartBuilder::on(&root)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .caption(title, ("sans-serif", 20))
        .build_cartesian_2d(0.0..t_end.max(TICK_S), y.clone())
        .map_err(|e| fail(&e))?;
    cc.configure_mesh()
        .x_desc("robot time (s)")
        .y_desc(y_label)
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| fail(&e))?;
    let grey = RGBColor(150, 150, 150);
    for (i, (t, name)) in primitives.iter().enumerate() {
        cc.draw_series(DashedLineSeries::new(
            [(*t, y.start), (*t, y.end)],
            4,
            4,
            grey.stroke_width(1),
        ))
        .map_err(|e| fail(&e))?;
        // Every other name a line lower, so names of primitives close in time stay apart.
        let top = y.end - (y.end - y.start) * (0.02 + 0.06 * (i % 2) as f64);
        cc.draw_series(std::iter::once(Text::new(
            name.clone(),
            (*t, top),
            ("sans-serif", 12).into_font().color(&grey),
        )))
        .map_err(|e| fail(&e))?;
    }
    for line in lines {
        let colour = line.colour;
        let style = colour.stroke_width(if line.dashed { 2 } else { 1 });
        let drawn = if line.dashed {
            cc.draw_series(DashedLineSeries::new(
                line.points.iter().copied(),
                8,
                6,
                style,
            ))
        } else {
            cc.draw_series(LineSeries::new(line.points.iter().copied(), style))
        }
        .map_err(|e| fail(&e))?;
        drawn.label(&line.label).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
        });
    }
    cc.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// Draws the four charts of `s` into `dir` (created if missing); returns the files.
pub fn write(s: &EpisodeSeries, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t_end = s.t.last().copied().unwrap_or(0.0);
    let series =
        |v: &[f64]| -> Vec<(f64, f64)> { s.t.iter().copied().zip(v.iter().copied()).collect() };
    let mut files = Vec::new();

    let joints: Vec<Line> = s
        .joint_torque
        .iter()
        .enumerate()
        .map(|(j, v)| {
            Line::new(
                format!("joint {}", j + 1),
                series(v),
                PALETTE[j % PALETTE.len()],
            )
        })
        .collect();
    let f = dir.join("joint_torques.png");
    draw(
        &f,
        "Measured joint torques",
        "torque (Nm)",
        y_range(&joints, &[]),
        t_end,
        &joints,
        &s.primitives,
    )?;
    files.push(f);

    let mut spindle = vec![Line::new(
        "spindle torque",
        series(&s.spindle_torque),
        PALETTE[0],
    )];
    let mut limit = Line::new(
        format!("Insert limit {INSERT_LIMIT_NM} Nm"),
        vec![(0.0, INSERT_LIMIT_NM), (t_end, INSERT_LIMIT_NM)],
        PALETTE[3],
    );
    limit.dashed = true;
    spindle.push(limit);
    let f = dir.join("spindle_torque.png");
    draw(
        &f,
        "Spindle torque against the 5 Nm Insert limit",
        "torque (Nm)",
        y_range(&spindle, &[0.0]),
        t_end,
        &spindle,
        &s.primitives,
    )?;
    files.push(f);

    let forces: Vec<Line> = ["x", "y", "z"]
        .iter()
        .zip(&s.flange_force)
        .enumerate()
        .map(|(k, (axis, v))| Line::new(format!("force {axis}"), series(v), PALETTE[k]))
        .collect();
    let f = dir.join("flange_force.png");
    draw(
        &f,
        "Force at the flange (flange frame)",
        "force (N)",
        y_range(&forces, &[]),
        t_end,
        &forces,
        &s.primitives,
    )?;
    files.push(f);

    let beliefs = vec![
        Line::new(
            "p(target_aim)",
            s.beliefs.iter().map(|b| (b.0, b.1)).collect(),
            PALETTE[0],
        ),
        Line::new(
            "p(target_clear)",
            s.beliefs.iter().map(|b| (b.0, b.2)).collect(),
            PALETTE[2],
        ),
    ];
    let f = dir.join("beliefs.png");
    draw(
        &f,
        "Neural predicates on the wrist frames",
        "probability",
        -0.05..1.45,
        t_end,
        &beliefs,
        &s.primitives,
    )?;
    files.push(f);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_every_value_and_the_extra_ones() {
        let l = [Line::new("a", vec![(0.0, -2.0), (1.0, 3.0)], PALETTE[0])];
        let r = y_range(&l, &[5.0]);
        assert!(r.start < -2.0 && r.end > 5.0, "{r:?}");
        assert_eq!(y_range(&[], &[]), 0.0..1.0);
    }
}
