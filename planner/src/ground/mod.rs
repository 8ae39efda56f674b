//! Grounding: from a lifted domain + problem to a compact [`Task`].
//!
//! Only actions whose preconditions are reachable in the delete relaxation are instantiated.
//! Reachability is a fixpoint over ground atoms computed with a semi-naive join: each round
//! matches the positive atoms of every action's top-level precondition against the atoms found
//! so far, requiring at least one atom from the previous round's new ones, so every binding is
//! produced once. A binding becomes an action instance when its whole precondition holds in the
//! relaxation (negative literals on changing facts count as true, static facts are exact,
//! quantifiers are expanded over the objects of their type); instances that fail because of
//! parts outside the top-level conjunction wait in a pending list and are re-checked each round.
//!
//! Predicates that no action changes are static: their atoms are looked up in the initial state
//! and folded away, so the task keeps only facts that can change. What remains is compiled to
//! index lists: a precondition is brought to disjunctive normal form after static
//! simplification (one ground action per disjunct), conditional effects likewise.

mod build;
mod formula;
mod instantiate;
mod reach;

use formula::{GF, MAX_DISJUNCTS, dnf, gf_and, gf_or, is_simple, split_lits};

use crate::ast::{
    Action, Atom, CostExpr, Domain, Effect, Formula, GroundAtom, ObjId, Problem, Term, TypeSpec,
};
use crate::error::{Error, Result};
use crate::sexpr::Source;
use crate::state::{FactId, State};
use crate::task::{CondEffect, GroundAction, Task};
use rustc_hash::{FxHashMap, FxHashSet};

const UNBOUND: ObjId = ObjId::MAX;

/// Options for [`ground_with`].
#[derive(Debug, Clone, Default)]
pub struct GroundOptions {
    /// Atoms whose truth is uncertain: their predicates are treated as changing (never folded
    /// away), and the atoms count as reachable even if the initial state does not contain them.
    pub uncertain: Vec<GroundAtom>,
    /// Keep actions and facts that cannot contribute to the goal (see [`crate::relevance`]);
    /// by default they are pruned.
    pub keep_irrelevant: bool,
}

/// Grounds `problem` with default options.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<Task> {
    ground_with(domain, problem, &GroundOptions::default())
}

/// Grounds `problem` for `domain`.
pub fn ground_with(domain: &Domain, problem: &Problem, opts: &GroundOptions) -> Result<Task> {
    let mut g = Grounder::new(domain, problem, opts);
    g.reachability()?;
    let (mut task, uncertain) = g.build(&opts.uncertain)?;
    if !opts.keep_irrelevant {
        crate::relevance::prune_irrelevant(&mut task, &uncertain);
    }
    Ok(task)
}

/// An enabled action instance found by the reachability analysis.
struct Instance {
    action: usize,
    binding: Vec<ObjId>,
    cost: u64,
}

/// A group of effects sharing conditions, for one instance.
struct EffGroup<'d> {
    conds: Vec<&'d Formula>,
    binding: Vec<ObjId>,
    add: Vec<GroundAtom>,
    del: Vec<GroundAtom>,
}

/// Per action: the positive atoms of the top-level conjunction (used for the join) and, for
/// each choice of "delta" atom, the order in which to match the others.
struct JoinPlan {
    atoms: Vec<Atom>,
    orders: Vec<Vec<usize>>,
    /// `fresh[first][depth]`: variables first bound by the atom at `depth` of `orders[first]`.
    fresh: Vec<Vec<Vec<usize>>>,
}

struct Grounder<'a> {
    domain: &'a Domain,
    problem: &'a Problem,
    src: Source,
    fluent: Vec<bool>,
    init: FxHashSet<GroundAtom>,
    /// Per predicate: reachable atoms' arguments in discovery order.
    atoms: Vec<Vec<Box<[ObjId]>>>,
    /// Per predicate, argument position and object: indices into `atoms[pred]`, ascending.
    by_arg: Vec<Vec<Vec<Vec<u32>>>>,
    reach: FxHashSet<GroundAtom>,
    /// Per type: member flags by object.
    type_member: Vec<Vec<bool>>,
    /// Per type: its objects (including those of subtypes), ascending.
    type_objects: Vec<Vec<ObjId>>,
    func_values: FxHashMap<(usize, Vec<ObjId>), u64>,
    instances: Vec<Instance>,
    seen: FxHashSet<(usize, Vec<ObjId>)>,
    pending: Vec<(usize, Vec<ObjId>)>,
    /// Conditional effect groups of enabled instances whose conditions do not hold yet.
    pending_effects: Vec<(usize, usize)>,
    groups: Vec<Vec<EffGroup<'a>>>,
    /// Per action and parameter: the objects of the parameter's type.
    param_objs: Vec<Vec<Vec<ObjId>>>,
    /// Per action: the precondition is a conjunction of literals, so a binding that passes the
    /// join but fails the precondition fails for good (static or equality literal).
    simple_pre: Vec<bool>,
    /// Scratch atom for set lookups (see `with_ground`).
    scratch: std::cell::RefCell<GroundAtom>,
}
