//! The paper's first two situations through the whole set: the executive takes 3 and 4 steps
//! (Fig. 4) and the bolt is out. (The third, the default run, is in `process_set`.)

use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(120);

fn primitives(planner: &serde_json::Value) -> Vec<String> {
    planner["records"]
        .as_array()
        .map(|steps| {
            steps
                .iter()
                .map(|s| format!("{}:{}", s["primitive"], s["outcome"]).replace('"', ""))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn accurate_takes_three_steps_and_inaccurate_four() {
    for (scenario, expected) in [
        (
            "accurate",
            vec![
                "Approach:Succeeded",
                "Insert:Succeeded",
                "Disassemble:Succeeded",
            ],
        ),
        (
            "inaccurate",
            vec![
                "Approach:Succeeded",
                "Mate:Succeeded",
                "Insert:Succeeded",
                "Disassemble:Succeeded",
            ],
        ),
    ] {
        let dir = scratch(&format!("paper_{scenario}"));
        let launch = launch_file(&dir, &["--scenario", scenario, "--seed", "1"]);
        let run = start_reported(&launch, &dir, scenario);
        let out = run.launcher.finish(WATCHDOG);
        assert!(out.status.success(), "{scenario}:\n{}", out.stderr);
        let planner = report(&run.reports, "planner");
        assert_eq!(primitives(&planner), expected, "{scenario}");
        assert_eq!(counter(&planner, "done"), 1, "{scenario}");
        let sim = report(&run.reports, "sim");
        assert_eq!(counter(&sim, "bolts_out"), 1, "{scenario}");
        assert_eq!(counter(&sim, "planner_done"), 1, "{scenario}");
        assert!(leftovers(&run.instance).is_empty(), "{scenario}");
    }
}
