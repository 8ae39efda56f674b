//! Ground formulas in negation normal form, their disjunctive normal form, and small helpers
//! on lifted formulas.

use crate::ast::Formula;
use crate::state::FactId;

/// Largest number of disjuncts a single precondition may expand into.
pub(super) const MAX_DISJUNCTS: usize = 256;

/// A ground formula after static simplification, in negation normal form.
#[derive(Debug, Clone)]
pub(super) enum GF {
    True,
    False,
    Lit(FactId, bool),
    And(Vec<GF>),
    Or(Vec<GF>),
}

pub(super) fn gf_and(parts: Vec<GF>) -> GF {
    let mut out = Vec::with_capacity(parts.len());
    for p in parts {
        match p {
            GF::True => {}
            GF::False => return GF::False,
            GF::And(v) => out.extend(v),
            other => out.push(other),
        }
    }
    match out.len() {
        0 => GF::True,
        1 => out.pop().unwrap_or(GF::True),
        _ => GF::And(out),
    }
}

pub(super) fn gf_or(parts: Vec<GF>) -> GF {
    let mut out = Vec::with_capacity(parts.len());
    for p in parts {
        match p {
            GF::False => {}
            GF::True => return GF::True,
            GF::Or(v) => out.extend(v),
            other => out.push(other),
        }
    }
    match out.len() {
        0 => GF::False,
        1 => out.pop().unwrap_or(GF::False),
        _ => GF::Or(out),
    }
}

pub(super) type Conj = Vec<(FactId, bool)>;

/// Disjunctive normal form; `None` if it has more than `MAX_DISJUNCTS` disjuncts.
pub(super) fn dnf(f: &GF) -> Option<Vec<Conj>> {
    match f {
        GF::True => Some(vec![Vec::new()]),
        GF::False => Some(Vec::new()),
        GF::Lit(x, pol) => Some(vec![vec![(*x, *pol)]]),
        GF::Or(parts) => {
            let mut out = Vec::new();
            for p in parts {
                out.extend(dnf(p)?);
                if out.len() > MAX_DISJUNCTS {
                    return None;
                }
            }
            Some(out)
        }
        // The common case, a conjunction of literals: the same sorted, deduplicated conjunction
        // the general product below builds one literal at a time, or nothing if it contains a
        // fact and its negation.
        GF::And(parts) if parts.iter().all(|p| matches!(p, GF::Lit(..))) => {
            let mut c: Conj = parts
                .iter()
                .filter_map(|p| match *p {
                    GF::Lit(x, pol) => Some((x, pol)),
                    _ => None,
                })
                .collect();
            c.sort_unstable();
            c.dedup();
            if c.windows(2).any(|w| w[0].0 == w[1].0) {
                Some(Vec::new())
            } else {
                Some(vec![c])
            }
        }
        GF::And(parts) => {
            let mut acc: Vec<Conj> = vec![Vec::new()];
            for p in parts {
                let d = dnf(p)?;
                let mut next = Vec::new();
                for a in &acc {
                    for b in &d {
                        let mut c = a.clone();
                        c.extend_from_slice(b);
                        c.sort_unstable();
                        c.dedup();
                        if !c.windows(2).any(|w| w[0].0 == w[1].0) {
                            next.push(c);
                        }
                    }
                }
                if next.len() > MAX_DISJUNCTS {
                    return None;
                }
                acc = next;
            }
            Some(acc)
        }
    }
}

/// True if `f` is a conjunction of (possibly negated) atoms and equalities.
pub(super) fn is_simple(f: &Formula) -> bool {
    match f {
        Formula::True | Formula::Atom(_) | Formula::Eq(..) => true,
        Formula::Not(g) => matches!(**g, Formula::Atom(_) | Formula::Eq(..)),
        Formula::And(parts) => parts.iter().all(is_simple),
        _ => false,
    }
}

pub(super) fn split_lits(conj: &[(FactId, bool)]) -> (Vec<FactId>, Vec<FactId>) {
    let pos = conj.iter().filter(|l| l.1).map(|l| l.0).collect();
    let neg = conj.iter().filter(|l| !l.1).map(|l| l.0).collect();
    (pos, neg)
}
