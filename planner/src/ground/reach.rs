//! The relaxed reachability fixpoint: semi-naive join of precondition atoms, pending
//! instances and conditional effects.

use super::*;

impl<'a> Grounder<'a> {
    pub(super) fn new(domain: &'a Domain, problem: &'a Problem, opts: &GroundOptions) -> Self {
        let np = domain.predicates.len();
        let mut fluent = vec![false; np];
        fn mark(effs: &[Effect], fluent: &mut [bool]) {
            for e in effs {
                match e {
                    Effect::Add(a) | Effect::Del(a) => fluent[a.pred] = true,
                    Effect::When(_, inner) | Effect::Forall(_, inner) => mark(inner, fluent),
                    Effect::IncreaseCost(_) => {}
                }
            }
        }
        for a in &domain.actions {
            mark(&a.effects, &mut fluent);
        }
        for u in &opts.uncertain {
            fluent[u.pred] = true;
        }
        let nobj = problem.objects.len();
        let types = &domain.types;
        let type_member: Vec<Vec<bool>> = (0..types.names.len())
            .map(|t| {
                problem
                    .objects
                    .iter()
                    .map(|&(_, ot)| types.is_subtype(ot, t))
                    .collect()
            })
            .collect();
        let by_arg = domain
            .predicates
            .iter()
            .map(|p| vec![vec![Vec::new(); nobj]; p.params.len()])
            .collect();
        let func_values = problem
            .init_values
            .iter()
            .map(|(f, args, v)| ((*f, args.clone()), *v))
            .collect();
        let mut g = Grounder {
            domain,
            problem,
            src: Source::new(&problem.file),
            fluent,
            init: problem.init.iter().cloned().collect(),
            atoms: vec![Vec::new(); np],
            by_arg,
            reach: FxHashSet::default(),
            type_objects: type_member
                .iter()
                .map(|m: &Vec<bool>| (0..m.len() as ObjId).filter(|&o| m[o as usize]).collect())
                .collect(),
            type_member,
            func_values,
            instances: Vec::new(),
            seen: FxHashSet::default(),
            pending: Vec::new(),
            pending_effects: Vec::new(),
            groups: Vec::new(),
            param_objs: Vec::new(),
            simple_pre: domain.actions.iter().map(|a| is_simple(&a.pre)).collect(),
            scratch: std::cell::RefCell::new(GroundAtom {
                pred: 0,
                args: Vec::new(),
            }),
        };
        g.param_objs = domain
            .actions
            .iter()
            .map(|a| {
                a.params
                    .iter()
                    .map(|p| g.objects_of(&p.ty).into_owned())
                    .collect()
            })
            .collect();
        for a in problem.init.iter().chain(&opts.uncertain) {
            g.add_atom(a);
        }
        g
    }

    pub(super) fn add_atom(&mut self, a: &GroundAtom) -> bool {
        if self.reach.contains(a) {
            return false;
        }
        let idx = self.atoms[a.pred].len() as u32;
        for (pos, &o) in a.args.iter().enumerate() {
            if let Some(list) = self.by_arg[a.pred][pos].get_mut(o as usize) {
                list.push(idx);
            }
        }
        self.atoms[a.pred].push(a.args.as_slice().into());
        self.reach.insert(a.clone());
        true
    }

    pub(super) fn member(&self, spec: &TypeSpec, o: ObjId) -> bool {
        spec.iter().any(|&t| {
            self.type_member[t]
                .get(o as usize)
                .copied()
                .unwrap_or(false)
        })
    }

    /// The objects of a type spec; a slice of the precomputed list for single types.
    pub(super) fn objects_of(&self, spec: &TypeSpec) -> std::borrow::Cow<'_, [ObjId]> {
        match spec.as_slice() {
            [t] => std::borrow::Cow::Borrowed(&self.type_objects[*t]),
            _ => std::borrow::Cow::Owned(
                (0..self.problem.objects.len() as ObjId)
                    .filter(|&o| self.member(spec, o))
                    .collect(),
            ),
        }
    }

    pub(super) fn join_plan(action: &Action) -> JoinPlan {
        fn collect(f: &Formula, out: &mut Vec<Atom>) {
            match f {
                Formula::Atom(a) => out.push(a.clone()),
                Formula::And(parts) => parts.iter().for_each(|p| collect(p, out)),
                _ => {}
            }
        }
        let mut atoms = Vec::new();
        collect(&action.pre, &mut atoms);
        // Variables of each atom, in argument order (repeats kept), computed once.
        let vars: Vec<Vec<usize>> = atoms
            .iter()
            .map(|a: &Atom| {
                a.args
                    .iter()
                    .filter_map(|t| if let Term::Var(v) = t { Some(*v) } else { None })
                    .collect()
            })
            .collect();
        let mut bound: Vec<usize> = Vec::new();
        let mut rest: Vec<usize> = Vec::new();
        let orders: Vec<Vec<usize>> = (0..atoms.len())
            .map(|first| {
                let mut order = Vec::with_capacity(atoms.len());
                order.push(first);
                bound.clear();
                bound.extend_from_slice(&vars[first]);
                rest.clear();
                rest.extend((0..atoms.len()).filter(|&i| i != first));
                while !rest.is_empty() {
                    let (k, _) = rest
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| {
                            let vs = &vars[i];
                            let shared = vs.iter().filter(|v| bound.contains(v)).count();
                            let consts = atoms[i].args.len() - vs.len();
                            (k, (shared + consts) * 16 + 15 - vs.len().min(15))
                        })
                        .max_by_key(|&(k, score)| (score, usize::MAX - k))
                        .unwrap_or((0, 0));
                    let i = rest.remove(k);
                    bound.extend_from_slice(&vars[i]);
                    order.push(i);
                }
                order
            })
            .collect();
        let mut seen: Vec<usize> = Vec::new();
        let fresh = orders
            .iter()
            .map(|order: &Vec<usize>| {
                seen.clear();
                order
                    .iter()
                    .map(|&i| {
                        let mut f = Vec::new();
                        for &v in &vars[i] {
                            if !seen.contains(&v) {
                                seen.push(v);
                                f.push(v);
                            }
                        }
                        f
                    })
                    .collect()
            })
            .collect();
        JoinPlan {
            atoms,
            orders,
            fresh,
        }
    }

    pub(super) fn reachability(&mut self) -> Result<()> {
        let domain = self.domain;
        let plans: Vec<JoinPlan> = domain.actions.iter().map(Self::join_plan).collect();
        let np = domain.predicates.len();
        let mut old_len = vec![0usize; np];
        let mut round = 0usize;
        loop {
            let cur_len: Vec<usize> = self.atoms.iter().map(Vec::len).collect();
            let mut candidates = Vec::new();
            for (ai, action) in domain.actions.iter().enumerate() {
                let plan = &plans[ai];
                let mut binding = vec![UNBOUND; action.num_slots];
                if plan.atoms.is_empty() {
                    if round == 0 {
                        self.enumerate_rest(action, &mut binding, 0, &mut candidates, ai);
                    }
                    continue;
                }
                for (first, order) in plan.orders.iter().enumerate() {
                    let p = plan.atoms[first].pred;
                    if old_len[p] == cur_len[p] {
                        continue;
                    }
                    let ranges: Vec<(usize, usize)> = order
                        .iter()
                        .map(|&i| {
                            let q = plan.atoms[i].pred;
                            if i == first {
                                (old_len[q], cur_len[q])
                            } else if i < first {
                                (0, old_len[q])
                            } else {
                                (0, cur_len[q])
                            }
                        })
                        .collect();
                    self.join(
                        action,
                        ai,
                        plan,
                        order,
                        &ranges,
                        0,
                        &mut binding,
                        &mut candidates,
                    );
                }
            }
            for (ai, binding) in candidates {
                let key = (ai, binding);
                if self.seen.contains(&key) {
                    continue;
                }
                self.seen.insert(key.clone());
                self.pending.push(key);
            }
            self.process_pending()?;
            old_len = cur_len;
            round += 1;
            let now: Vec<usize> = self.atoms.iter().map(Vec::len).collect();
            if now == old_len {
                return Ok(());
            }
        }
    }

    /// Enables pending instances and conditional effects that now hold in the relaxation,
    /// repeating until nothing changes (atoms added here may enable more of them).
    pub(super) fn process_pending(&mut self) -> Result<()> {
        // Scratch binding, reused for every check.
        let mut b: Vec<ObjId> = Vec::new();
        loop {
            let mut changed = false;
            let pending = std::mem::take(&mut self.pending);
            let domain = self.domain;
            for (ai, binding) in pending {
                let action = &domain.actions[ai];
                b.clear();
                b.extend_from_slice(&binding);
                b.resize(action.num_slots, UNBOUND);
                if !self.relaxed_holds(&action.pre, true, &mut b) {
                    if !self.simple_pre[ai] {
                        self.pending.push((ai, binding));
                    }
                    continue;
                }
                let Some(cost) = self.action_cost(action, &binding) else {
                    continue;
                };
                let groups = self.effect_groups(action, &binding);
                let inst = self.instances.len();
                self.instances.push(Instance {
                    action: ai,
                    binding,
                    cost,
                });
                self.groups.push(groups);
                for gi in 0..self.groups[inst].len() {
                    self.pending_effects.push((inst, gi));
                }
                changed = true;
            }
            let effects = std::mem::take(&mut self.pending_effects);
            // Out of `self` while atoms are added (nothing below reads or changes them).
            let groups = std::mem::take(&mut self.groups);
            for (inst, gi) in effects {
                let group = &groups[inst][gi];
                b.clear();
                b.extend_from_slice(&group.binding);
                if group
                    .conds
                    .iter()
                    .all(|c| self.relaxed_holds(c, true, &mut b))
                {
                    for a in &group.add {
                        changed |= self.add_atom(a);
                    }
                } else {
                    self.pending_effects.push((inst, gi));
                }
            }
            self.groups = groups;
            if !changed {
                return Ok(());
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn join(
        &self,
        action: &Action,
        ai: usize,
        plan: &JoinPlan,
        order: &[usize],
        ranges: &[(usize, usize)],
        depth: usize,
        binding: &mut Vec<ObjId>,
        out: &mut Vec<(usize, Vec<ObjId>)>,
    ) {
        if depth == order.len() {
            self.enumerate_rest(action, binding, 0, out, ai);
            return;
        }
        let atom = &plan.atoms[order[depth]];
        let (lo, hi) = ranges[depth];
        if lo >= hi {
            return;
        }
        let pred = atom.pred;
        let value = |t: &Term, binding: &[ObjId]| match *t {
            Term::Const(o) => o,
            Term::Var(v) => binding[v],
        };
        // Use the shortest index list among the bound argument positions, if any.
        let mut best: Option<&[u32]> = None;
        for (pos, t) in atom.args.iter().enumerate() {
            let o = value(t, binding);
            if o != UNBOUND {
                let list = self.by_arg[pred][pos]
                    .get(o as usize)
                    .map(Vec::as_slice)
                    .unwrap_or(&[]);
                if best.is_none_or(|b| list.len() < b.len()) {
                    best = Some(list);
                }
            }
        }
        // Variables of this atom that are still free here: every candidate binds them, and
        // they are freed again after it (the set is the same for all candidates).
        let fresh = &plan.fresh[order[0]][depth];
        let mut try_atom = |idx: usize, binding: &mut Vec<ObjId>| {
            let args = &self.atoms[pred][idx];
            let mut ok = true;
            for (t, &o) in atom.args.iter().zip(args.iter()) {
                ok = match *t {
                    Term::Const(c) => c == o,
                    Term::Var(v) if binding[v] == UNBOUND => {
                        let typed = action.params.get(v).is_none_or(|p| self.member(&p.ty, o));
                        if typed {
                            binding[v] = o;
                        }
                        typed
                    }
                    Term::Var(v) => binding[v] == o,
                };
                if !ok {
                    break;
                }
            }
            if ok {
                self.join(action, ai, plan, order, ranges, depth + 1, binding, out);
            }
            for &v in fresh {
                binding[v] = UNBOUND;
            }
        };
        match best {
            Some(list) => {
                let start = list.partition_point(|&i| (i as usize) < lo);
                for &i in &list[start..] {
                    if i as usize >= hi {
                        break;
                    }
                    try_atom(i as usize, binding);
                }
            }
            None => {
                for i in lo..hi {
                    try_atom(i, binding);
                }
            }
        }
    }

    /// Binds the parameters the join left open to every object of their type.
    pub(super) fn enumerate_rest(
        &self,
        action: &Action,
        binding: &mut Vec<ObjId>,
        from: usize,
        out: &mut Vec<(usize, Vec<ObjId>)>,
        ai: usize,
    ) {
        let Some(p) = (from..action.params.len()).find(|&i| binding[i] == UNBOUND) else {
            out.push((ai, binding[..action.params.len()].to_vec()));
            return;
        };
        for &o in &self.param_objs[ai][p] {
            binding[p] = o;
            self.enumerate_rest(action, binding, p + 1, out, ai);
        }
        binding[p] = UNBOUND;
    }
}
