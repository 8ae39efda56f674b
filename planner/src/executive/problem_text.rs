//! The PDDL the executive plans with: the problem of the bolt domain (`domains/bolt.pddl`)
//! built from what is known for certain ([`Facts`]), the two neural predicates as uncertain
//! facts with their probabilities, and the primitive a plan's action stands for.
//!
//! The executive always plans for one bolt, `bolt1`, seen by `wrist_cam`: which bolt of the
//! task it is lives in the goals it sends, not in the problem.

use shared_types::PrimitiveKind;

use super::Facts;
use crate::belief::Belief;

/// The problem's name for the executive's parse errors.
pub(super) const PROBLEM_LABEL: &str = "<executive>";

/// The problem for `facts`, in PDDL.
pub(super) fn problem_text(facts: &Facts) -> String {
    let mut init = String::from("(have_coarse_pose bolt1)");
    if facts.above {
        init.push_str(" (above_bolt bolt1) (observing wrist_cam bolt1)");
    }
    if facts.view_blocked {
        init.push_str(" (view_blocked bolt1)");
    }
    if facts.cramped {
        init.push_str(" (cramped bolt1)");
    }
    if facts.disassembled {
        init.push_str(" (disassembled bolt1)");
    }
    format!(
        "(define (problem now) (:domain bolt-disassembly) \
         (:objects bolt1 - bolt wrist_cam - sensor) (:init {init}) \
         (:goal (disassembled bolt1)))"
    )
}

/// The neural predicates as uncertain facts of the problem: `target_aim` with `p_aim`,
/// `target_clear` with `p_clear`.
pub(super) fn uncertain_facts(p_aim: f64, p_clear: f64) -> [Belief; 2] {
    [
        Belief::from_softmax("(target_aim bolt1)", [p_aim, 1.0 - p_aim]),
        Belief::from_softmax("(target_clear bolt1)", [p_clear, 1.0 - p_clear]),
    ]
}

/// The primitive of a plan's action, from its name (`(mate bolt1 wrist_cam)` is a Mate);
/// `None` for an action that is no primitive.
pub(super) fn kind_of(action: &str) -> Option<PrimitiveKind> {
    let name = action.trim_start_matches('(').split_whitespace().next()?;
    Some(match name {
        "approach" => PrimitiveKind::Approach,
        "mate" => PrimitiveKind::Mate,
        "push" => PrimitiveKind::Push,
        "insert" => PrimitiveKind::Insert,
        "disassemble" => PrimitiveKind::Disassemble,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_name_their_primitive() {
        assert_eq!(
            kind_of("(approach bolt1 wrist_cam)"),
            Some(PrimitiveKind::Approach)
        );
        assert_eq!(kind_of("(mate bolt1 wrist_cam)"), Some(PrimitiveKind::Mate));
        assert_eq!(
            kind_of("disassemble bolt1"),
            Some(PrimitiveKind::Disassemble)
        );
        assert_eq!(kind_of("(unscrew b1 p1)"), None);
        assert_eq!(kind_of(""), None);
    }

    #[test]
    fn every_fact_appears_in_the_problem_and_it_parses() {
        let domain = crate::parse_domain(include_str!("../../domains/bolt.pddl"), "bolt.pddl")
            .expect("the shipped domain parses");
        let facts = Facts {
            above: true,
            view_blocked: true,
            cramped: true,
            missed_inserts: 2,
            disassembled: false,
        };
        let text = problem_text(&facts);
        for atom in [
            "(above_bolt bolt1)",
            "(observing wrist_cam bolt1)",
            "(view_blocked bolt1)",
            "(cramped bolt1)",
        ] {
            assert!(text.contains(atom), "{atom} missing from {text}");
        }
        let init = text.split("(:goal").next().unwrap_or_default();
        assert!(!init.contains("(disassembled"), "not out yet: {init}");
        crate::parse_problem(&domain, &text, PROBLEM_LABEL).expect("the problem parses");
        let plain = problem_text(&Facts::default());
        crate::parse_problem(&domain, &plain, PROBLEM_LABEL).expect("the problem parses");
    }
}
