//! A task of several bolts through the whole set: the global camera's survey finds the
//! bolts first, then the planner takes them one after the other in the order it planned
//! (the pack domain's shortest tour), skips a seized bolt after one attempt, reports it with
//! the reason, and goes on with the rest.

use std::time::Duration;

use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(180);

#[test]
fn every_bolt_is_worked_on_and_the_seized_one_is_skipped_and_reported() {
    let dir = scratch("cover4");
    let instance = unique_instance("cover4");
    let scenario = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cover4.toml");
    let run = start(
        &bin("disasm"),
        &[
            "run",
            "--instance",
            &instance,
            "--scenario",
            scenario.to_str().expect("utf-8 path"),
            "--seed",
            "1",
            "--json",
        ],
        &dir,
        "cover4",
    );
    let out = run.finish(WATCHDOG);
    assert!(out.status.success(), "{}", out.stderr);
    let json: serde_json::Value = serde_json::from_str(&out.stdout)
        .unwrap_or_else(|e| panic!("--json printed no JSON ({e}):\n{}", out.stdout));
    let steps = json["steps"].as_array().cloned().unwrap_or_default();
    // The survey: two Approaches to the survey pose (park, then hold still), no bolt; the
    // global camera found all four heads, nothing hid one.
    assert!(steps.len() > 2, "{steps:?}");
    for s in &steps[..2] {
        assert_eq!(s["primitive"], "Approach", "{s}");
        assert_eq!(s["outcome"], "Succeeded", "{s}");
        assert!(s["bolt"].is_null(), "{s}");
    }
    assert_eq!(
        json["verdict"]["survey"],
        serde_json::json!({"refined": 4, "obstructed": 0, "unseen": 0, "unmatched_heads": 0}),
        "{}",
        json["verdict"]
    );
    let steps = &steps[2..];
    // The bolts in the order first worked on: each of the four once, as one run of steps.
    let mut order: Vec<u64> = Vec::new();
    for s in steps {
        let b = s["bolt"].as_u64().expect("every step names its bolt");
        if order.last() != Some(&b) {
            assert!(!order.contains(&b), "bolt {b} came back: {steps:?}");
            order.push(b);
        }
    }
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, [0, 1, 2, 3], "{order:?}");
    // The bolts lie round a square in index order: the shortest tour goes round it, never
    // across.
    for w in order.windows(2) {
        assert!(matches!((w[1] + 4 - w[0]) % 4, 1 | 3), "{order:?}");
    }
    // The seized bolt: one Disassemble, Seized, then the next bolt.
    let seized: Vec<&serde_json::Value> = steps
        .iter()
        .filter(|s| s["bolt"] == 2 && s["primitive"] == "Disassemble")
        .collect();
    assert_eq!(seized.len(), 1, "{steps:?}");
    assert_eq!(seized[0]["outcome"], "Seized");
    // The simulator's count and the planner's report agree: three out, bolt 2 in, why.
    let verdict = &json["verdict"];
    assert_eq!(verdict["bolts_out"], 3, "{verdict}");
    assert_eq!(verdict["planner"], "failed", "{verdict}");
    assert_eq!(
        verdict["bolts_not_removed"],
        serde_json::json!([{"bolt": 2, "reason": "Seized"}]),
        "{verdict}"
    );
    assert!(leftovers(&instance).is_empty());
}
