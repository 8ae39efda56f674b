//! Turning the reachable instances into the compact [`Task`]: fact numbering, DNF per
//! precondition, conditional effects, the goal and the initial state.

use super::*;

impl<'a> Grounder<'a> {
    /// Builds the task; also returns the fact ids of `uncertain`.
    pub(super) fn build(mut self, uncertain: &[GroundAtom]) -> Result<(Task, Vec<FactId>)> {
        // Facts: reachable atoms of changing predicates, in (predicate, arguments) order.
        let mut fluent_atoms: Vec<GroundAtom> = self
            .reach
            .iter()
            .filter(|a| self.fluent[a.pred])
            .cloned()
            .collect();
        fluent_atoms.sort();
        let facts: FxHashMap<GroundAtom, FactId> = fluent_atoms
            .iter()
            .enumerate()
            .map(|(i, a)| (a.clone(), i as FactId))
            .collect();
        let fact_names: Vec<String> = fluent_atoms.iter().map(|a| self.atom_name(a)).collect();
        let ids = |atoms: &[GroundAtom]| -> Vec<FactId> {
            let mut v: Vec<FactId> = atoms.iter().filter_map(|a| facts.get(a).copied()).collect();
            v.sort_unstable();
            v.dedup();
            v
        };

        let mut order: Vec<usize> = (0..self.instances.len()).collect();
        order.sort_by(|&a, &b| {
            let (x, y) = (&self.instances[a], &self.instances[b]);
            (x.action, &x.binding).cmp(&(y.action, &y.binding))
        });
        let mut actions = Vec::new();
        let groups = std::mem::take(&mut self.groups);
        // Scratch bindings, reused for every instance and effect group.
        let mut b: Vec<ObjId> = Vec::new();
        let mut gb: Vec<ObjId> = Vec::new();
        for &ii in &order {
            let inst = &self.instances[ii];
            let action = &self.domain.actions[inst.action];
            b.clear();
            b.extend_from_slice(&inst.binding);
            b.resize(action.num_slots, UNBOUND);
            let pre = self.ground_formula(&action.pre, true, &mut b, &facts);
            let Some(disjuncts) = dnf(&pre) else {
                return Err(Error::Unsupported {
                    loc: Source::new(&self.domain.file).loc(action.pos),
                    what: format!(
                        "precondition of `{}` expands to more than {MAX_DISJUNCTS} disjuncts",
                        action.name
                    ),
                });
            };
            if disjuncts.is_empty() {
                continue;
            }
            let mut add = Vec::new();
            let mut del = Vec::new();
            let mut cond = Vec::new();
            for g in &groups[ii] {
                gb.clear();
                gb.extend_from_slice(&g.binding);
                let c = gf_and(
                    g.conds
                        .iter()
                        .map(|f| self.ground_formula(f, true, &mut gb, &facts))
                        .collect(),
                );
                let (gadd, gdel) = (ids(&g.add), ids(&g.del));
                match c {
                    GF::False => {}
                    GF::True => {
                        add.extend(gadd);
                        del.extend(gdel);
                    }
                    other => {
                        let Some(cd) = dnf(&other) else {
                            return Err(Error::Unsupported {
                                loc: Source::new(&self.domain.file).loc(action.pos),
                                what: format!("effect condition of `{}` is too large", action.name),
                            });
                        };
                        for conj in cd {
                            let (p, n) = split_lits(&conj);
                            cond.push(CondEffect {
                                pre: p,
                                pre_neg: n,
                                add: gadd.clone(),
                                del: gdel.clone(),
                            });
                        }
                    }
                }
            }
            add.sort_unstable();
            add.dedup();
            del.sort_unstable();
            del.dedup();
            del.retain(|f| add.binary_search(f).is_err());
            // Effects that cannot change anything (adding a fact the action requires, or
            // deleting one it requires false) are dropped; they would only mislead relevance
            // analysis and heuristics. Done per disjunct below, as preconditions differ.
            let mut name = format!("({}", action.name);
            for &o in &inst.binding {
                name.push(' ');
                name.push_str(&self.problem.objects[o as usize].0);
            }
            name.push(')');
            // One action per disjunct; the last one takes the shared parts instead of copies.
            let n = disjuncts.len();
            for (k, conj) in disjuncts.into_iter().enumerate() {
                let (pre, pre_neg) = split_lits(&conj);
                let (mut add, mut del, cond, name) = if k + 1 == n {
                    (
                        std::mem::take(&mut add),
                        std::mem::take(&mut del),
                        std::mem::take(&mut cond),
                        std::mem::take(&mut name),
                    )
                } else {
                    (add.clone(), del.clone(), cond.clone(), name.clone())
                };
                add.retain(|f| !pre.contains(f));
                del.retain(|f| !pre_neg.contains(f));
                actions.push(GroundAction {
                    name,
                    pre,
                    pre_neg,
                    add,
                    del,
                    cond,
                    cost: inst.cost,
                    log_prob: 0.0,
                });
            }
        }

        let mut gb = vec![UNBOUND; self.problem.goal_slots];
        let goal = self.ground_formula(&self.problem.goal, true, &mut gb, &facts);
        let goal_dnf = dnf(&goal).unwrap_or_default();
        let (goal_pos, goal_neg) = match goal_dnf.as_slice() {
            [] => {
                return Err(Error::Unsolvable {
                    reason: "the goal is unreachable even when delete effects are ignored".into(),
                });
            }
            [one] => split_lits(one),
            _ => {
                return Err(Error::Unsupported {
                    loc: self.src.loc(self.problem.goal_pos),
                    what: "disjunctive goals".into(),
                });
            }
        };
        let mut init = State::empty(fact_names.len());
        for a in &self.problem.init {
            if let Some(&id) = facts.get(a) {
                init.insert(id);
            }
        }
        let uncertain_ids = uncertain
            .iter()
            .filter_map(|a| facts.get(a).copied())
            .collect();
        let task = Task {
            facts: fact_names,
            init,
            goal: goal_pos,
            goal_neg,
            actions,
            cost_scale: 1.0,
            uses_action_costs: self.problem.minimize_cost,
        };
        Ok((task, uncertain_ids))
    }
}
