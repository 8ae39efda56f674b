//! Backward relevance analysis: drop facts and actions that cannot matter for the goal.
//!
//! Forward reachability (in [`crate::ground`]) keeps every action that *can* happen; many of
//! them cannot help (in Rovers, sampling rocks nobody asked about). A literal (a fact being
//! true, or being false) is relevant if the goal or a precondition of a relevant action needs
//! it; an action is relevant if it can make a relevant literal hold (adds a fact needed true,
//! or deletes one needed false). Keeping only relevant actions, and the facts of relevant
//! literals, loses no plan: dropping an irrelevant action from any plan only ever leaves
//! needed literals as they were or makes them hold more often, so the rest stays applicable.
//! Effect conditions of relevant actions count both ways, as triggering or avoiding an effect
//! may matter.

use crate::state::{FactId, State};
use crate::task::{CondEffect, Task};

/// Removes irrelevant facts and actions from `task`, renumbering facts. Facts in `keep` stay
/// (with the actions that change them), e.g. uncertain facts that beliefs will refer to.
pub fn prune_irrelevant(task: &mut Task, keep: &[FactId]) {
    let nf = task.facts.len();
    // Literal (fact, value) is relevant if some relevant condition needs the fact to have that
    // value; literal index: 2 * fact + (1 if needed true).
    let mut needed = vec![false; 2 * nf];
    let mut stack: Vec<usize> = Vec::new();
    let mark = |lit: usize, needed: &mut Vec<bool>, stack: &mut Vec<usize>| {
        if !needed[lit] {
            needed[lit] = true;
            stack.push(lit);
        }
    };
    let pos = |f: FactId| 2 * f as usize + 1;
    let neg = |f: FactId| 2 * f as usize;
    for &f in &task.goal {
        mark(pos(f), &mut needed, &mut stack);
    }
    for &f in &task.goal_neg {
        mark(neg(f), &mut needed, &mut stack);
    }
    for &f in keep {
        mark(pos(f), &mut needed, &mut stack);
        mark(neg(f), &mut needed, &mut stack);
    }
    // achievers[lit]: actions that can make the literal true (add f for pos, delete f for neg),
    // unconditionally or in a conditional effect.
    let mut achievers: Vec<Vec<u32>> = vec![Vec::new(); 2 * nf];
    let mut lits: Vec<usize> = Vec::new();
    for (i, a) in task.actions.iter().enumerate() {
        lits.clear();
        lits.extend(
            a.add
                .iter()
                .map(|&f| pos(f))
                .chain(a.del.iter().map(|&f| neg(f))),
        );
        for c in &a.cond {
            lits.extend(
                c.add
                    .iter()
                    .map(|&f| pos(f))
                    .chain(c.del.iter().map(|&f| neg(f))),
            );
        }
        lits.sort_unstable();
        lits.dedup();
        for &l in &lits {
            achievers[l].push(i as u32);
        }
    }
    let mut action_relevant = vec![false; task.actions.len()];
    while let Some(lit) = stack.pop() {
        for &ai in &achievers[lit] {
            let ai = ai as usize;
            if action_relevant[ai] {
                continue;
            }
            action_relevant[ai] = true;
            let a = &task.actions[ai];
            for &p in &a.pre {
                mark(pos(p), &mut needed, &mut stack);
            }
            for &p in &a.pre_neg {
                mark(neg(p), &mut needed, &mut stack);
            }
            // An effect condition may matter either way (to trigger a useful effect or to
            // avoid a harmful one).
            for c in &a.cond {
                for &p in c.pre.iter().chain(&c.pre_neg) {
                    mark(pos(p), &mut needed, &mut stack);
                    mark(neg(p), &mut needed, &mut stack);
                }
            }
        }
    }
    let relevant: Vec<bool> = (0..nf)
        .map(|f| needed[2 * f] || needed[2 * f + 1])
        .collect();

    let mut new_id = vec![u32::MAX; nf];
    let mut facts = Vec::new();
    for (f, name) in std::mem::take(&mut task.facts).into_iter().enumerate() {
        if relevant[f] {
            new_id[f] = facts.len() as FactId;
            facts.push(name);
        }
    }
    // Drops irrelevant facts and renumbers the rest, keeping the order.
    let remap = |v: &mut Vec<FactId>| {
        v.retain(|&f| relevant[f as usize]);
        for f in v.iter_mut() {
            *f = new_id[*f as usize];
        }
    };
    let mut actions = Vec::new();
    for (mut b, _) in std::mem::take(&mut task.actions)
        .into_iter()
        .zip(&action_relevant)
        .filter(|(_, r)| **r)
    {
        // Preconditions of relevant actions are relevant by construction.
        remap(&mut b.pre);
        remap(&mut b.pre_neg);
        remap(&mut b.add);
        remap(&mut b.del);
        for c in &mut b.cond {
            remap(&mut c.pre);
            remap(&mut c.pre_neg);
            remap(&mut c.add);
            remap(&mut c.del);
        }
        b.cond
            .retain(|c: &CondEffect| !c.add.is_empty() || !c.del.is_empty());
        actions.push(b);
    }
    let mut init = State::empty(facts.len());
    for f in task.init.facts() {
        if relevant[f as usize] {
            init.insert(new_id[f as usize]);
        }
    }
    remap(&mut task.goal);
    remap(&mut task.goal_neg);
    task.facts = facts;
    task.actions = actions;
    task.init = init;
}
