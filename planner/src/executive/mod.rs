//! The executive: plan from the task and the beliefs, dispatch the plan's first primitive,
//! read its result and the fresh belief, and plan again (the paper's section 4.3).
//!
//! After every result the symbolic state is updated from what the controller reported
//! (`approach`, `insert` and `disassemble` change where the tool is and what it holds), the
//! neural predicates are taken from the newest belief, and the rest of the plan is searched
//! anew: a Mate whose effect perception does not confirm is followed by another Mate, an
//! Insert that did not engage by a Mate, because the plan follows the probabilities. Retries
//! are bounded per primitive, so the executive always ends. Every step is recorded with the
//! belief it acted on.
//!
//! A task with several bolts (a cover) is taken in the order planned in the pack domain
//! ([`crate::bolt_order`]), one bolt after the other, each with the bolt domain and its own
//! retry bounds. A bolt that cannot be taken out (seized, or a primitive failed too often)
//! is skipped with its reason and the executive goes on with the next; a safety stop ends
//! the task. It ends `Done` when every bolt is out, `Failed` otherwise.
//!
//! A task that asks for a survey (`TaskSpec::survey_frames`) starts with one: Approach to
//! the survey pose, then Approach there again holding still while perception averages the
//! global frames ([`shared_types::SurveyRequest`]); the heads it found replace the bolts'
//! coarse poses ([`crate::survey`]) and the bolt order is planned from there.
//!
//! The files, one concern each: `state_machine.rs` holds the executive's state and its
//! transitions on results; `problem_text.rs` the PDDL it plans with (the problem from the
//! facts, the uncertain facts from the beliefs, the primitive of a plan's action);
//! `evidence.rs` how a belief and the Inserts that missed become probabilities; `goals.rs`
//! the goals sent to the controller (ids, parameters, time budgets); `survey_phase.rs` the
//! survey's moves and its answer; `tour.rs` the order of the bolts; `process.rs` the loop of
//! the planner process on the bus.

mod evidence;
mod goals;
mod problem_text;
mod process;
mod state_machine;
mod survey_phase;
mod tour;

pub use evidence::INSERT_MISS_LIKELIHOOD_RATIO;
pub use goals::GOAL_TIMEOUT_MS;
pub use process::run;
pub use state_machine::{
    BoltOutcome, Decision, Executive, Facts, MAX_FAILURES_PER_PRIMITIVE, Step,
};

/// How decisions are made: the executive is the same for the paper's method and its
/// baseline, so the two differ only in how much they trust perception.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Method {
    /// The paper's: the neural predicates' probabilities choose the primitives.
    #[default]
    Neurosymbolic,
    /// The paper's baseline: perception then control, trusting the coarse pose; the
    /// predicates are taken as true, so no Mate and no Push (same controller, same world).
    Classic,
}
