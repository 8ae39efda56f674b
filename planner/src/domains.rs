//! The shipped domains and the problem `planner bench` times, built into the binary: a
//! `planner` copied or installed away from its source tree plans with the same domains, and
//! the files it reads are only those named on its command line.
//!
//! Errors in built-in text name it as `bolt.pddl (built in)` (and so on) with line and
//! column, as errors in a file name its path.

use std::path::Path;

use crate::ast::Domain;
use crate::error::Result;
use crate::{parse_domain, parse_domain_file};

/// The bolt domain of the paper (`domains/bolt.pddl`): the five primitives the executive
/// plans with.
pub const BOLT: &str = include_str!("../domains/bolt.pddl");
/// How errors name [`BOLT`].
pub const BOLT_LABEL: &str = "bolt.pddl (built in)";

/// The pack domain (`domains/pack.pddl`), in which the executive plans the order of a
/// cover's bolts.
pub const PACK: &str = include_str!("../domains/pack.pddl");
/// How errors name [`PACK`].
pub const PACK_LABEL: &str = "pack.pddl (built in)";

/// The paper's obstacle situation in the bolt domain (`domains/bolt-obstacle.pddl`): what
/// `planner bench` times when no problem is given.
pub const BOLT_OBSTACLE: &str = include_str!("../domains/bolt-obstacle.pddl");
/// How errors name [`BOLT_OBSTACLE`].
pub const BOLT_OBSTACLE_LABEL: &str = "bolt-obstacle.pddl (built in)";

/// The domain the executive plans with: the file at `path` if one is given, else the
/// built-in bolt domain.
pub fn bolt_domain_or_file(path: Option<&Path>) -> Result<Domain> {
    match path {
        Some(p) => parse_domain_file(&p.to_string_lossy()),
        None => parse_domain(BOLT, BOLT_LABEL),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_domains_parse_and_match_the_shipped_files() {
        let d = bolt_domain_or_file(None).expect("built-in bolt domain");
        assert_eq!(d.name, "bolt-disassembly");
        parse_domain(PACK, PACK_LABEL).expect("built-in pack domain");
        crate::parse_problem(&d, BOLT_OBSTACLE, BOLT_OBSTACLE_LABEL).expect("built-in problem");
    }

    #[test]
    fn a_domain_file_is_read_and_its_errors_name_the_path_line_and_column() {
        let dir = std::env::temp_dir().join(format!("planner-domains-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let path = dir.join("broken.pddl");
        std::fs::write(&path, "(define (domain d)\n  (:predicates (p ?x)\n").expect("write");
        let err = bolt_domain_or_file(Some(&path)).expect_err("unbalanced");
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("{}:2:", path.display())),
            "{text}"
        );
        let missing = dir.join("missing.pddl");
        let err = bolt_domain_or_file(Some(&missing)).expect_err("missing");
        assert!(
            err.to_string().starts_with(&missing.display().to_string()),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
