//! The IPC suite: every domain parses and grounds, and the searches find valid plans on the
//! first tasks. The suite is the folder PDDL_IPC_DIR names; without it the tests fail in CI
//! (`CI` set) and are skipped with a note elsewhere.

mod common;

use common::{check_fails_in_ci_and_skips_elsewhere, ipc_domains, ipc_suite, names, solve_files};
use planner::search::{HeuristicKind, SearchConfig, SearchKind};

const FIRST_TASKS: usize = 4;

fn tasks(domain_dir: &std::path::Path, n: usize) -> Vec<std::path::PathBuf> {
    (1..=n)
        .map(|i| domain_dir.join(format!("task{i:02}.pddl")))
        .filter(|p| p.is_file())
        .collect()
}

#[test]
fn gbfs_ff_solves_the_first_tasks_of_every_domain() {
    let Some(dir) = ipc_suite() else {
        return;
    };
    let domains = ipc_domains(&dir);
    assert!(
        domains.len() >= 10,
        "expected the IPC domains in {}",
        dir.display()
    );
    let cfg = SearchConfig {
        max_expansions: Some(200_000),
        ..SearchConfig::default()
    };
    for d in &domains {
        for t in tasks(d, FIRST_TASKS) {
            let (task, plan) = solve_files(&d.join("domain.pddl"), &t, &cfg);
            let cost = task
                .validate(&plan.steps)
                .unwrap_or_else(|e| panic!("{}: {e}", t.display()));
            assert_eq!(cost, plan.cost);
        }
    }
}

#[test]
fn other_searches_solve_task01_and_blind_astar_is_no_worse() {
    let Some(dir) = ipc_suite() else {
        return;
    };
    for d in ipc_domains(&dir) {
        let t = d.join("task01.pddl");
        let mut costs = Vec::new();
        for (search, heuristic) in [
            (SearchKind::Gbfs, HeuristicKind::Ff),
            (SearchKind::Gbfs, HeuristicKind::Add),
            (SearchKind::Astar, HeuristicKind::Ff),
            (SearchKind::Astar, HeuristicKind::Blind),
        ] {
            let cfg = SearchConfig {
                search,
                heuristic,
                max_expansions: Some(500_000),
                ..SearchConfig::default()
            };
            let (task, plan) = solve_files(&d.join("domain.pddl"), &t, &cfg);
            task.validate(&plan.steps)
                .unwrap_or_else(|e| panic!("{} {search:?}: {e}", t.display()));
            costs.push(plan.cost);
        }
        let optimal = costs[3];
        assert!(
            costs.iter().all(|&c| c >= optimal),
            "{}: {costs:?}",
            d.display()
        );
    }
}

#[test]
fn plans_are_identical_across_runs() {
    let Some(dir) = ipc_suite() else {
        return;
    };
    for name in ["logistics", "elevators", "sokoban"] {
        let d = dir.join(name);
        if !d.is_dir() {
            continue;
        }
        let t = d.join("task03.pddl");
        let cfg = SearchConfig::default();
        let (t1, p1) = solve_files(&d.join("domain.pddl"), &t, &cfg);
        let (t2, p2) = solve_files(&d.join("domain.pddl"), &t, &cfg);
        assert_eq!(names(&t1, &p1), names(&t2, &p2), "{name}");
    }
}

#[test]
fn without_the_suite_ci_fails_and_a_developer_skips() {
    check_fails_in_ci_and_skips_elsewhere(
        "plans_are_identical_across_runs",
        &[("PDDL_IPC_DIR", Some("/nonexistent/pddl-ipc"))],
        "IPC suite",
    );
}
