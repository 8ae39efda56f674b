//! The neural predicates `target_aim` and `target_clear`: two small CNNs on the wrist depth
//! image, re-projected around the tool axis ([`crate::pillars`]), run with tract.
//!
//! Each model is an ONNX file (`target_aim.onnx`, `target_clear.onnx` in a models directory;
//! `perception/models/` ships trained ones, compiled into the binary as the default, and
//! `perception/training/` makes them) that takes
//! the pillar grid `f32[1, 7, 32, 32]` (the point features) or `f32[1, 10, 32, 32]` (with the
//! geometry's head estimate, see [`crate::pillars`]) and gives `f32[1, 2]`, the calibrated softmax
//! `[p_true, p_false]`. Loading reads, checks, optimises and plans each model once; a frame
//! then costs one `run` per net, in a state kept from frame to frame.
//!
//! Nothing here panics on a file or a frame: a missing or corrupt file, a model of another
//! input or output shape, or a frame without the pack top in view gives a [`ModelError`]
//! naming the file or the frame; the frame loop then publishes the low-confidence prior.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use shared_types::PredicateBelief;
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

use crate::geometry::WristGeometry;
use crate::pillars::PillarGrid;

/// The input shape every model must declare (a symbolic batch dimension is fixed to 1).
pub const INPUT_SHAPE: [usize; 4] = crate::pillars::SHAPE;
/// The channel counts a net may take: the grid's first [`crate::pillars::BASE_CHANNELS`] or
/// all [`crate::pillars::CHANNELS`] planes.
pub const INPUT_CHANNELS: [usize; 2] = [crate::pillars::BASE_CHANNELS, crate::pillars::CHANNELS];
/// Probabilities are kept this far from 0 and 1: the planner takes their logarithm.
const P_FLOOR: f32 = 1e-4;

/// The two predicates, in the order of the files.
pub const PREDICATES: [&str; 2] = ["target_aim", "target_clear"];

/// Why a model could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file is not there.
    #[error(
        "{path}: no such model file (train one with perception/training/train.sh, or pass --models DIR)"
    )]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// tract could not read, type or optimise the file.
    #[error("{path}: not a usable ONNX model: {reason}")]
    Load {
        /// The file.
        path: PathBuf,
        /// tract's error chain.
        reason: String,
    },
    /// The model takes another input.
    #[error(
        "{path}: the model's input is {found}, the wrist nets take the pillar grid, f32 {expected:?}"
    )]
    InputShape {
        /// The file.
        path: PathBuf,
        /// The input fact the file declares.
        found: String,
        /// What it must be.
        expected: [usize; 4],
    },
    /// The model gives another output.
    #[error(
        "{path}: the model's output is {found}, a predicate gives f32 [1, 2] ([p_true, p_false])"
    )]
    OutputShape {
        /// The file.
        path: PathBuf,
        /// The output fact the file declares.
        found: String,
    },
    /// The frame shows no pack top to measure heights from.
    #[error("frame of tick {tick}: no pack top found, so no pillar grid for the nets")]
    NoPackTop {
        /// The frame's tick.
        tick: u64,
    },
    /// A net failed on a frame, or gave something that is not a probability.
    #[error("{predicate} on the frame of tick {tick}: {reason}")]
    Run {
        /// The predicate (or "the pillar grid", the input both share).
        predicate: &'static str,
        /// The frame's tick.
        tick: u64,
        /// What went wrong.
        reason: String,
    },
}

/// One predicate's net, planned and with its run state.
struct PredicateNet {
    name: &'static str,
    state: TypedSimpleState,
    /// Planes of the pillar grid it takes.
    channels: usize,
}

impl PredicateNet {
    fn load(dir: &Path, name: &'static str) -> Result<Self, ModelError> {
        let path = dir.join(format!("{name}.onnx"));
        if !path.is_file() {
            return Err(ModelError::Missing { path });
        }
        let bytes = std::fs::read(&path).map_err(|e| ModelError::Load {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        Self::from_bytes(&path, &bytes, name)
    }

    /// `path` names the model in errors.
    fn from_bytes(path: &Path, mut bytes: &[u8], name: &'static str) -> Result<Self, ModelError> {
        let load_err = |e: TractError| ModelError::Load {
            path: path.to_path_buf(),
            reason: format!("{e:#}"),
        };
        // Shapes of intermediate values are inferred, not read: exporters get them wrong
        // (jax2onnx writes NHWC shapes for NCHW tensors).
        let model = tract_onnx::onnx()
            .with_ignore_value_info(true)
            .model_for_read(&mut bytes)
            .map_err(load_err)?;
        let channels = check_input(path, &model)?;
        let shape = [1, channels, INPUT_SHAPE[2], INPUT_SHAPE[3]];
        let typed = model
            .with_input_fact(0, f32::fact(shape).into())
            .and_then(|m| m.into_typed())
            .map_err(load_err)?;
        check_output(path, &typed)?;
        let plan: Arc<TypedRunnableModel> = typed
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(load_err)?;
        let state = TypedSimpleState::new(&plan).map_err(load_err)?;
        Ok(Self {
            name,
            state,
            channels,
        })
    }

    /// `p_true` of this predicate on `input` (its `channels` planes of the grid).
    fn run(&mut self, tick: u64, input: &TValue) -> Result<f32, ModelError> {
        let err = |reason: String| ModelError::Run {
            predicate: self.name,
            tick,
            reason,
        };
        let outputs = self
            .state
            .run(tvec!(input.clone()))
            .map_err(|e| err(format!("{e:#}")))?;
        let view = outputs
            .first()
            .ok_or_else(|| err("no output".into()))?
            .to_plain_array_view::<f32>()
            .map_err(|e| err(format!("{e:#}")))?;
        match view.as_slice().unwrap_or_default() {
            [p_true, p_false]
                if p_true.is_finite()
                    && p_false.is_finite()
                    && (p_true + p_false - 1.0).abs() < 1e-3 =>
            {
                Ok(p_true.clamp(P_FLOOR, 1.0 - P_FLOOR))
            }
            other => Err(err(format!("output {other:?} is not [p_true, p_false]"))),
        }
    }
}

/// The input must be a single f32 tensor of `INPUT_SHAPE` or of its first
/// [`crate::pillars::BASE_CHANNELS`] planes, or of such a shape with a symbolic batch
/// dimension. Gives the channels.
fn check_input(path: &Path, model: &InferenceModel) -> Result<usize, ModelError> {
    let found = |m: &InferenceModel| {
        m.input_fact(0)
            .map(|f| format!("{f:?}"))
            .unwrap_or_else(|e| format!("unreadable ({e})"))
    };
    let bad = || ModelError::InputShape {
        path: path.to_path_buf(),
        found: found(model),
        expected: INPUT_SHAPE,
    };
    if model.inputs.len() != 1 {
        return Err(bad());
    }
    let fact = model.input_fact(0).map_err(|_| bad())?;
    if let Some(dt) = fact.datum_type.concretize()
        && dt != f32::datum_type()
    {
        return Err(bad());
    }
    let dims: Vec<Option<TDim>> = fact.shape.dims().map(|d| d.concretize()).collect();
    if fact.shape.is_open() || dims.len() != INPUT_SHAPE.len() {
        return Err(bad());
    }
    let channels = match dims[1].as_ref().map(|d| d.to_i64()) {
        Some(Ok(n)) => INPUT_CHANNELS
            .into_iter()
            .find(|&c| c as i64 == n)
            .ok_or_else(bad)?,
        _ => return Err(bad()),
    };
    for (i, (dim, want)) in dims.iter().zip(INPUT_SHAPE).enumerate() {
        match dim.as_ref().map(|d| d.to_i64()) {
            _ if i == 1 => {}
            Some(Ok(n)) if n == want as i64 => {}
            // A symbolic batch dimension is fixed to 1 by the input fact.
            Some(Err(_)) | None if i == 0 => {}
            _ => return Err(bad()),
        }
    }
    Ok(channels)
}

fn check_output(path: &Path, model: &TypedModel) -> Result<(), ModelError> {
    let fact = model.output_fact(0).map_err(|e| ModelError::OutputShape {
        path: path.to_path_buf(),
        found: format!("unreadable ({e})"),
    })?;
    if model.outputs.len() == 1
        && fact.datum_type == f32::datum_type()
        && fact.shape.as_concrete() == Some(&[1, 2][..])
    {
        Ok(())
    } else {
        Err(ModelError::OutputShape {
            path: path.to_path_buf(),
            found: format!("{fact:?}"),
        })
    }
}

/// Both nets, loaded from one models directory or built in, and their input buffer.
pub struct NeuralPredicates {
    aim: PredicateNet,
    clear: PredicateNet,
    grid: PillarGrid,
    source: String,
}

impl std::fmt::Debug for NeuralPredicates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NeuralPredicates")
            .field("source", &self.source)
            .finish_non_exhaustive()
    }
}

/// The trained models of `perception/models/`, compiled into the binary: a process runs on
/// what it was built with wherever its binary is copied, and a model trained while a run is
/// under way changes nothing in it.
const BUILT_IN: [&[u8]; 2] = [
    include_bytes!("../models/target_aim.onnx"),
    include_bytes!("../models/target_clear.onnx"),
];

/// What [`NeuralPredicates::source`] says of the built-in models.
pub const BUILT_IN_SOURCE: &str = "built-in (perception/models)";

/// Both predicates' `p_true` for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredicateProbabilities {
    /// `target_aim` is true.
    pub aim: f32,
    /// `target_clear` is true.
    pub clear: f32,
}

impl NeuralPredicates {
    /// Loads, checks and plans `dir/target_aim.onnx` and `dir/target_clear.onnx`.
    pub fn load(dir: &Path) -> Result<Self, ModelError> {
        Ok(Self {
            aim: PredicateNet::load(dir, PREDICATES[0])?,
            clear: PredicateNet::load(dir, PREDICATES[1])?,
            grid: PillarGrid::new(),
            source: dir.display().to_string(),
        })
    }

    /// Checks and plans the models the binary was built with (`perception/models/`).
    pub fn built_in() -> Result<Self, ModelError> {
        let net = |k: usize| {
            let path = PathBuf::from(format!("{BUILT_IN_SOURCE}/{}.onnx", PREDICATES[k]));
            PredicateNet::from_bytes(&path, BUILT_IN[k], PREDICATES[k])
        };
        Ok(Self {
            aim: net(0)?,
            clear: net(1)?,
            grid: PillarGrid::new(),
            source: BUILT_IN_SOURCE.into(),
        })
    }

    /// Where the models came from: their directory, or [`BUILT_IN_SOURCE`].
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Both nets on the frame of `tick` that `geometry` last estimated.
    pub fn infer(
        &mut self,
        tick: u64,
        geometry: &WristGeometry,
    ) -> Result<PredicateProbabilities, ModelError> {
        if !self.build_grid(geometry) {
            return Err(ModelError::NoPackTop { tick });
        }
        self.run_nets(tick)
    }

    /// Builds the nets' input from the frame `geometry` last estimated; false when it shows
    /// no pack top. [`Self::infer`] is this and [`Self::run_nets`]; apart, they are timed apart.
    pub fn build_grid(&mut self, geometry: &WristGeometry) -> bool {
        self.grid.build(geometry)
    }

    /// Both nets on the grid [`Self::build_grid`] last built, for the frame of `tick`.
    pub fn run_nets(&mut self, tick: u64) -> Result<PredicateProbabilities, ModelError> {
        // Each net's planes of the grid; one tensor for both when they take the same (a
        // `TValue` is shared, not copied).
        let tensor = |channels: usize| -> Result<TValue, ModelError> {
            let shape = [1, channels, INPUT_SHAPE[2], INPUT_SHAPE[3]];
            Ok(Tensor::from_shape(&shape, self.grid.planes(channels))
                .map_err(|e| ModelError::Run {
                    predicate: "the pillar grid",
                    tick,
                    reason: format!("{e:#}"),
                })?
                .into())
        };
        let aim_input = tensor(self.aim.channels)?;
        let clear_input = if self.clear.channels == self.aim.channels {
            aim_input.clone()
        } else {
            tensor(self.clear.channels)?
        };
        Ok(PredicateProbabilities {
            aim: self.aim.run(tick, &aim_input)?,
            clear: self.clear.run(tick, &clear_input)?,
        })
    }

    /// Writes both predicates of the frame of `tick` that `geometry` last estimated into
    /// `belief` and clears `NO_MODEL`.
    pub fn apply(
        &mut self,
        tick: u64,
        geometry: &WristGeometry,
        belief: &mut PredicateBelief,
    ) -> Result<(), ModelError> {
        let p = self.infer(tick, geometry)?;
        belief.target_aim = [p.aim, 1.0 - p.aim];
        belief.target_clear = [p.clear, 1.0 - p.clear];
        belief.flags &= !shared_types::belief_flags::NO_MODEL;
        Ok(())
    }
}
