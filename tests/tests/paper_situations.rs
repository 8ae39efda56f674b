//! The paper's first two situations through the whole set: the executive takes 3 and 4 steps
//! (Fig. 4) and the bolt is out. (The third, the default run, is in `process_set`.)

use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(120);

fn primitives(run: &serde_json::Value) -> Vec<String> {
    run["steps"]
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
        let instance = unique_instance(scenario);
        let run = start(
            &bin("disasm"),
            &[
                "run",
                "--instance",
                &instance,
                "--scenario",
                scenario,
                "--seed",
                "1",
                "--json",
            ],
            &dir,
            scenario,
        );
        let out = run.finish(WATCHDOG);
        assert!(out.status.success(), "{scenario}:\n{}", out.stderr);
        let json: serde_json::Value = serde_json::from_str(&out.stdout).unwrap_or_else(|e| {
            panic!("{scenario}: --json printed no JSON ({e}):\n{}", out.stdout)
        });
        assert_eq!(primitives(&json), expected, "{scenario}");
        assert_eq!(json["verdict"]["planner"], "done", "{scenario}");
        assert_eq!(json["verdict"]["bolts_out"], 1, "{scenario}");
        assert_eq!(json["outcome"], "completed", "{scenario}");
        for step in json["steps"].as_array().into_iter().flatten() {
            // The belief behind every decision is recorded.
            assert!(
                step["p_aim"].is_number() && step["belief_tick"].is_number(),
                "{step}"
            );
        }
        assert!(leftovers(&instance).is_empty(), "{scenario}");
    }
}
