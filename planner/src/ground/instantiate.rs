//! Instantiating lifted formulas and effects under a binding: relaxed truth, simplified ground
//! formulas, quantifier expansion, action costs and effect groups.

use super::*;

impl<'a> Grounder<'a> {
    pub(super) fn ground_atom(atom: &Atom, binding: &[ObjId]) -> GroundAtom {
        GroundAtom {
            pred: atom.pred,
            args: atom
                .args
                .iter()
                .map(|t| match *t {
                    Term::Const(o) => o,
                    Term::Var(v) => binding.get(v).copied().unwrap_or(UNBOUND),
                })
                .collect(),
        }
    }

    pub(super) fn term_value(t: &Term, binding: &[ObjId]) -> ObjId {
        match *t {
            Term::Const(o) => o,
            Term::Var(v) => binding.get(v).copied().unwrap_or(UNBOUND),
        }
    }

    /// Calls `f` with the ground instance of `atom` under `binding`, built in a scratch atom
    /// (no allocation per lookup).
    fn with_ground<R>(
        &self,
        atom: &Atom,
        binding: &[ObjId],
        f: impl FnOnce(&GroundAtom) -> R,
    ) -> R {
        let mut g = self.scratch.borrow_mut();
        g.pred = atom.pred;
        g.args.clear();
        g.args
            .extend(atom.args.iter().map(|t| Self::term_value(t, binding)));
        f(&g)
    }

    /// Does `f` (with polarity `pol`) hold in the relaxation? Quantified slots are bound in
    /// `binding` as they are expanded, so it must have room for all of the action's slots.
    pub(super) fn relaxed_holds(&self, f: &Formula, pol: bool, binding: &mut Vec<ObjId>) -> bool {
        match f {
            Formula::True => pol,
            Formula::Atom(a) => {
                if self.fluent[a.pred] {
                    !pol || self.with_ground(a, binding, |g| self.reach.contains(g))
                } else {
                    self.with_ground(a, binding, |g| self.init.contains(g)) == pol
                }
            }
            Formula::Eq(a, b) => {
                (Self::term_value(a, binding) == Self::term_value(b, binding)) == pol
            }
            Formula::Not(g) => self.relaxed_holds(g, !pol, binding),
            Formula::And(parts) => {
                if pol {
                    parts.iter().all(|p| self.relaxed_holds(p, true, binding))
                } else {
                    parts.iter().any(|p| self.relaxed_holds(p, false, binding))
                }
            }
            Formula::Or(parts) => {
                if pol {
                    parts.iter().any(|p| self.relaxed_holds(p, true, binding))
                } else {
                    parts.iter().all(|p| self.relaxed_holds(p, false, binding))
                }
            }
            Formula::Imply(a, b) => {
                if pol {
                    self.relaxed_holds(a, false, binding) || self.relaxed_holds(b, true, binding)
                } else {
                    self.relaxed_holds(a, true, binding) && self.relaxed_holds(b, false, binding)
                }
            }
            Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
                let any = matches!(f, Formula::Exists(..)) == pol;
                self.quantify(
                    vars,
                    0,
                    binding,
                    &mut |g: &Self, b: &mut Vec<ObjId>| g.relaxed_holds(body, pol, b),
                    any,
                )
            }
        }
    }

    /// Evaluates `test` over every binding of `vars[i..]`: "any" or "all" semantics.
    pub(super) fn quantify(
        &self,
        vars: &[crate::ast::Param],
        i: usize,
        binding: &mut Vec<ObjId>,
        test: &mut dyn FnMut(&Self, &mut Vec<ObjId>) -> bool,
        any: bool,
    ) -> bool {
        let Some(v) = vars.get(i) else {
            return test(self, binding);
        };
        if binding.len() <= v.slot {
            binding.resize(v.slot + 1, UNBOUND);
        }
        for &o in self.objects_of(&v.ty).iter() {
            binding[v.slot] = o;
            let r = self.quantify(vars, i + 1, binding, test, any);
            if r == any {
                binding[v.slot] = UNBOUND;
                return any;
            }
        }
        binding[v.slot] = UNBOUND;
        !any
    }

    /// Builds the simplified ground formula for `f` with polarity `pol`.
    pub(super) fn ground_formula(
        &self,
        f: &Formula,
        pol: bool,
        binding: &mut Vec<ObjId>,
        facts: &FxHashMap<GroundAtom, FactId>,
    ) -> GF {
        match f {
            Formula::True => {
                if pol {
                    GF::True
                } else {
                    GF::False
                }
            }
            Formula::Atom(a) => {
                if self.fluent[a.pred] {
                    match self.with_ground(a, binding, |g| facts.get(g).copied()) {
                        Some(id) => GF::Lit(id, pol),
                        None => {
                            if pol {
                                GF::False
                            } else {
                                GF::True
                            }
                        }
                    }
                } else if self.with_ground(a, binding, |g| self.init.contains(g)) == pol {
                    GF::True
                } else {
                    GF::False
                }
            }
            Formula::Eq(a, b) => {
                if (Self::term_value(a, binding) == Self::term_value(b, binding)) == pol {
                    GF::True
                } else {
                    GF::False
                }
            }
            Formula::Not(g) => self.ground_formula(g, !pol, binding, facts),
            Formula::And(parts) | Formula::Or(parts) => {
                let v = parts
                    .iter()
                    .map(|p| self.ground_formula(p, pol, binding, facts))
                    .collect();
                if matches!(f, Formula::And(_)) == pol {
                    gf_and(v)
                } else {
                    gf_or(v)
                }
            }
            Formula::Imply(a, b) => {
                let na = self.ground_formula(a, !pol, binding, facts);
                let b = self.ground_formula(b, pol, binding, facts);
                if pol {
                    gf_or(vec![na, b])
                } else {
                    gf_and(vec![na, b])
                }
            }
            Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
                let conj = matches!(f, Formula::Forall(..)) == pol;
                let mut parts = Vec::new();
                self.expand(vars, 0, binding, &mut |g: &Self, b: &mut Vec<ObjId>| {
                    parts.push(g.ground_formula(body, pol, b, facts));
                });
                if conj { gf_and(parts) } else { gf_or(parts) }
            }
        }
    }

    pub(super) fn expand(
        &self,
        vars: &[crate::ast::Param],
        i: usize,
        binding: &mut Vec<ObjId>,
        visit: &mut dyn FnMut(&Self, &mut Vec<ObjId>),
    ) {
        let Some(v) = vars.get(i) else {
            visit(self, binding);
            return;
        };
        if binding.len() <= v.slot {
            binding.resize(v.slot + 1, UNBOUND);
        }
        for &o in self.objects_of(&v.ty).iter() {
            binding[v.slot] = o;
            self.expand(vars, i + 1, binding, visit);
        }
        binding[v.slot] = UNBOUND;
    }

    pub(super) fn action_cost(&self, action: &Action, binding: &[ObjId]) -> Option<u64> {
        if !self.problem.minimize_cost {
            return Some(1);
        }
        let mut total = 0u64;
        let mut any = false;
        for e in &action.effects {
            if let Effect::IncreaseCost(expr) = e {
                any = true;
                total += match expr {
                    CostExpr::Const(c) => *c,
                    CostExpr::Func(f, args) => {
                        let args: Vec<ObjId> =
                            args.iter().map(|t| Self::term_value(t, binding)).collect();
                        *self.func_values.get(&(*f, args))?
                    }
                };
            }
        }
        Some(if any { total } else { 0 })
    }

    pub(super) fn effect_groups(&self, action: &'a Action, binding: &[ObjId]) -> Vec<EffGroup<'a>> {
        let mut out = Vec::new();
        let mut b = binding.to_vec();
        b.resize(action.num_slots.max(binding.len()), UNBOUND);
        self.walk_effects(&action.effects, &mut Vec::new(), &mut b, &mut out);
        out
    }

    pub(super) fn walk_effects(
        &self,
        effs: &'a [Effect],
        conds: &mut Vec<&'a Formula>,
        binding: &mut Vec<ObjId>,
        out: &mut Vec<EffGroup<'a>>,
    ) {
        let mut group = EffGroup {
            conds: conds.clone(),
            binding: binding.clone(),
            add: Vec::new(),
            del: Vec::new(),
        };
        for e in effs {
            match e {
                Effect::Add(a) => group.add.push(Self::ground_atom(a, binding)),
                Effect::Del(a) => group.del.push(Self::ground_atom(a, binding)),
                Effect::When(c, inner) => {
                    conds.push(c);
                    self.walk_effects(inner, conds, binding, out);
                    conds.pop();
                }
                Effect::Forall(vars, inner) => {
                    let mut sub = Vec::new();
                    self.expand(vars, 0, binding, &mut |g: &Self, b: &mut Vec<ObjId>| {
                        let mut c = conds.clone();
                        g.walk_effects(inner, &mut c, b, &mut sub);
                    });
                    out.extend(sub);
                }
                Effect::IncreaseCost(_) => {}
            }
        }
        if !group.add.is_empty() || !group.del.is_empty() {
            out.push(group);
        }
    }

    pub(super) fn atom_name(&self, a: &GroundAtom) -> String {
        let mut s = String::from("(");
        s.push_str(&self.domain.predicates[a.pred].name);
        for &o in &a.args {
            s.push(' ');
            s.push_str(&self.problem.objects[o as usize].0);
        }
        s.push(')');
        s
    }
}
