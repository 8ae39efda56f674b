//! Greedy best-first search: always expand the open state with the lowest heuristic value.
//!
//! This is the eager GBFS of pyperplan (`pyperplan -s gbf`), step for step, so that the two
//! planners explore comparable search spaces:
//!
//! * states are evaluated when generated, and an entry enters the open list with a counter
//!   that grows with every push; ties on h are broken by that counter, i.e. first in, first
//!   out (pyperplan's heap entries are `(h, h, counter, node)`);
//! * successors are generated in action order, so the earlier action's successor wins a tie;
//! * the goal test is done when a state is expanded, not when it is generated, and the goal
//!   state counts as an expansion, as pyperplan counts it;
//! * a state reached again with a lower g is pushed again (with a new, later counter) and its
//!   older entries go stale; this also re-opens states that were already expanded. A state
//!   reached again without improving g is dropped without being evaluated again: its h would
//!   be the same, since the heuristic is a function of the state.
//!
//! With preferred operators on, states reached by FF's helpful actions also enter a second
//! queue; the search alternates between the queues and favours the preferred one for a while
//! after each heuristic improvement (the "boost" of Fast Downward's LAMA).

use super::{Outcome, SearchConfig, SearchStart, check_limit, exhausted};
use crate::error::{Error, Result};
use crate::heuristic::{self, Heuristic};
use crate::task::Task;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Open list entries `(h, counter, state id)`, smallest first.
type Queue = BinaryHeap<Reverse<(u64, u64, u32)>>;

const BOOST: i64 = 1000;

/// Marks a state with no live open-list entry: never pushed (a dead end) or already expanded
/// since its last push.
const NOT_OPEN: u64 = u64::MAX;

/// h of a dead end in the per-state cache.
const DEAD: u64 = u64::MAX;

/// Runs GBFS with the heuristic chosen in `cfg`.
pub fn search(task: &Task, cfg: &SearchConfig) -> Result<Outcome> {
    search_with(task, cfg, heuristic::make(cfg.heuristic, task).as_mut())
}

/// Runs GBFS guided by `h` (`cfg.heuristic` is not consulted), so tests can pin the order of
/// expansions with a heuristic of their own.
fn search_with(task: &Task, cfg: &SearchConfig, h: &mut dyn Heuristic) -> Result<Outcome> {
    let SearchStart {
        succ,
        mut reg,
        mut tree,
        mut stats,
        root,
    } = SearchStart::new(task);
    if task.is_goal(&task.init.bits) {
        return Ok(Outcome {
            plan: tree.plan(task, root),
            stats,
        });
    }
    stats.evaluated += 1;
    let Some(h0) = h.eval(&task.init.bits) else {
        return Err(Error::Unsolvable {
            reason: "the initial state is a dead end for the heuristic".into(),
        });
    };
    stats.initial_h = h0;
    let use_pref = cfg.preferred_operators;
    let mut queues: [Queue; 2] = [BinaryHeap::new(), BinaryHeap::new()];
    let mut priority = [0i64; 2];
    let mut counter = 0u64;
    queues[0].push(Reverse((h0, counter, root)));
    // Per state id (dense, in registration order): cheapest g found, cached h, and the counter
    // of its one live open-list entry. An entry is live only while its counter is the state's,
    // which is pyperplan's `state_cost[state] == node.g` test without storing g in the queue;
    // it also lets a state sitting in both queues be expanded once.
    let mut g: Vec<u64> = vec![0];
    let mut hval: Vec<u64> = vec![h0];
    let mut live: Vec<u64> = vec![counter];
    let mut best_h = h0;
    let mut cur = vec![0u64; task.words()];
    let mut next = vec![0u64; task.words()];
    let mut applicable = Vec::new();
    let mut preferred: Vec<u32> = Vec::new();
    // Helpful actions of every evaluated state, in one arena: `pref_range[id]` indexes
    // `pref_data`, so recording them costs no allocation per state.
    let mut pref_range: Vec<(u32, u32)> = Vec::new();
    let mut pref_data: Vec<u32> = Vec::new();
    loop {
        let qi = if use_pref
            && !queues[1].is_empty()
            && (queues[0].is_empty() || priority[1] <= priority[0])
        {
            1
        } else {
            0
        };
        let Some(Reverse((_, c, id))) = queues[qi].pop() else {
            break;
        };
        priority[qi] += 1;
        let i = id as usize;
        if live[i] != c {
            continue; // stale: the state was pushed again with a lower g, or already expanded
        }
        live[i] = NOT_OPEN;
        check_limit(cfg, stats.expanded)?;
        stats.expanded += 1;
        cur.copy_from_slice(reg.get(id));
        if task.is_goal(&cur) {
            stats.states = reg.len() as u64;
            return Ok(Outcome {
                plan: tree.plan(task, id),
                stats,
            });
        }
        succ.applicable(task, &cur, &mut applicable);
        if use_pref {
            preferred.clear();
            if let Some(&(s, e)) = pref_range.get(i) {
                preferred.extend_from_slice(&pref_data[s as usize..e as usize]);
            }
            preferred.sort_unstable();
        }
        let g_cur = g[i];
        for &a in &applicable {
            stats.generated += 1;
            task.apply_into(&cur, a as usize, &mut next);
            let ng = g_cur + task.actions[a as usize].cost;
            let (sid, new) = reg.insert(&next);
            let s = sid as usize;
            if new {
                stats.evaluated += 1;
                let hv = h.eval(&next);
                g.push(ng);
                hval.push(hv.unwrap_or(DEAD));
                live.push(NOT_OPEN);
                if use_pref && hv.is_some() {
                    let p = h.preferred();
                    if pref_range.len() <= s {
                        pref_range.resize(s + 1, (0, 0));
                    }
                    let start = pref_data.len() as u32;
                    pref_data.extend_from_slice(p);
                    pref_range[s] = (start, pref_data.len() as u32);
                }
            } else if ng < g[s] {
                g[s] = ng;
            } else {
                continue;
            }
            let hv = hval[s];
            if hv == DEAD {
                continue;
            }
            tree.set(sid, id, a);
            counter += 1;
            live[s] = counter;
            queues[0].push(Reverse((hv, counter, sid)));
            if use_pref && preferred.binary_search(&a).is_ok() {
                queues[1].push(Reverse((hv, counter, sid)));
            }
            if hv < best_h {
                best_h = hv;
                if use_pref {
                    priority[1] -= BOOST;
                }
            }
        }
    }
    Err(exhausted("greedy best-first search"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heuristic::Estimate;
    use crate::search::SearchStats;
    use crate::state::{self, FactId};
    use crate::{ground, parse_domain, parse_problem};

    const GRAPH: &str = "(define (domain graph) (:requirements :strips)
        (:predicates (at ?n) (edge ?a ?b))
        (:action go :parameters (?a ?b)
          :precondition (and (at ?a) (edge ?a ?b))
          :effect (and (at ?b) (not (at ?a)))))";

    /// A walk on a graph with the given `(from to)` edges, from `s` to `g`.
    fn walk(nodes: &str, edges: &[(&str, &str)]) -> Task {
        let edges: String = edges
            .iter()
            .map(|(a, b)| format!("(edge {a} {b}) "))
            .collect();
        let problem = format!(
            "(define (problem walk) (:domain graph) (:objects {nodes})
               (:init (at s) {edges}) (:goal (at g)))"
        );
        let d = parse_domain(GRAPH, "graph.pddl").expect("domain");
        let p = parse_problem(&d, &problem, "walk.pddl").expect("problem");
        ground::ground(&d, &p).expect("grounds")
    }

    /// h(state) = the value given for the node the walker is at.
    struct ByNode(Vec<(FactId, u64)>);

    impl ByNode {
        fn new(task: &Task, values: &[(&str, u64)]) -> Self {
            let fact = |n: &str| task.fact_id(&format!("(at {n})")).expect("fact");
            ByNode(values.iter().map(|&(n, v)| (fact(n), v)).collect())
        }
    }

    impl Heuristic for ByNode {
        fn eval(&mut self, bits: &[u64]) -> Estimate {
            self.0
                .iter()
                .find(|&&(f, _)| state::test(bits, f))
                .map(|&(_, v)| v)
        }
    }

    fn run(task: &Task, h: &[(&str, u64)]) -> (Vec<String>, SearchStats) {
        let out =
            search_with(task, &SearchConfig::default(), &mut ByNode::new(task, h)).expect("solves");
        let names = out.plan.names(task).into_iter().map(String::from).collect();
        (names, out.stats)
    }

    #[test]
    fn ties_on_h_go_to_the_earlier_successor_and_the_goal_is_tested_at_expansion() {
        let task = walk("s l r g", &[("s", "l"), ("s", "r"), ("l", "g"), ("r", "g")]);
        let (plan, stats) = run(&task, &[("s", 2), ("l", 1), ("r", 1), ("g", 0)]);
        let index = |name: &str| task.actions.iter().position(|a| a.name == name);
        let first = if index("(go s l)") < index("(go s r)") {
            "l"
        } else {
            "r"
        };
        assert_eq!(plan, [format!("(go s {first})"), format!("(go {first} g)")]);
        // s, the first of l and r, then the goal state itself, as pyperplan counts.
        assert_eq!(stats.expanded, 3);
    }

    #[test]
    fn a_state_reached_again_with_a_lower_g_is_expanded_again() {
        // The low-h detour s-a-b reaches x at g = 3; p reaches it at g = 2 before x is expanded.
        let task = walk(
            "s a b p x g",
            &[
                ("s", "a"),
                ("s", "p"),
                ("a", "b"),
                ("b", "x"),
                ("p", "x"),
                ("x", "g"),
            ],
        );
        let h = [("s", 3), ("a", 1), ("b", 1), ("p", 2), ("x", 2), ("g", 0)];
        let (plan, stats) = run(&task, &h);
        assert_eq!(plan, ["(go s p)", "(go p x)", "(go x g)"]);
        // s, a, b, p, x (once: its entry from b went stale), g.
        assert_eq!(stats.expanded, 6);
    }
}
