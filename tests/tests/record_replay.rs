//! `disasm run --record` and `disasm replay` through the whole set: a recorded episode played
//! back to the real controller, perception and planner gives the same commands and decisions,
//! message for message; a recording that the set does not reproduce is reported with the
//! topic, the message and the field where it parts.

use std::path::Path;
use std::time::Duration;

use recording::{BusTap, RecordWriter, RecordedTopic, Recording, message_bytes};
use shared_types::JointCommand;
use system_tests::*;

/// A watchdog against hangs, not a performance bound.
const WATCHDOG: Duration = Duration::from_secs(180);

fn disasm_json(args: &[&str], dir: &Path, tag: &str) -> (bool, serde_json::Value) {
    let out = start(&bin("disasm"), args, dir, tag).finish(WATCHDOG);
    let json = serde_json::from_str(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{tag}: --json printed no JSON ({e}):\n{}\n{}",
            out.stdout, out.stderr
        )
    });
    (out.status.success(), json)
}

/// The set's topics of a replay verdict, by name.
fn topic<'a>(verdict: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    verdict["replay"]["topics"]
        .as_array()
        .and_then(|ts| ts.iter().find(|t| t["topic"] == name))
        .unwrap_or_else(|| panic!("no topic {name} in {verdict}"))
}

/// `rec` written again with one command changed, as a recording the set cannot match.
fn with_command_changed(rec: &Recording, index: usize, to: &Path) {
    let mut w = RecordWriter::create(to, &rec.header).expect("a scratch recording");
    for t in RecordedTopic::ALL {
        for i in 0..rec.count(t) {
            let bytes = rec.payload(t, i).expect("an indexed record");
            if t == RecordedTopic::Command && i == index {
                let mut cmd: JointCommand = rec.message(t, i).expect("a command");
                cmd.tau[2] += 1e-9;
                w.tap(t, message_bytes(&cmd));
            } else {
                w.tap(t, bytes);
            }
        }
    }
    w.finish().expect("the scratch recording written");
}

#[test]
fn a_recorded_episode_replays_exactly_and_a_changed_one_is_caught() {
    let dir = scratch("record_replay");
    let file = dir.join("inaccurate.rec");
    let file_arg = file.display().to_string();
    let instance = unique_instance("record");
    let (ok, run) = disasm_json(
        &[
            "run",
            "--instance",
            &instance,
            "--scenario",
            "inaccurate",
            "--seed",
            "1",
            "--record",
            &file_arg,
            "--json",
        ],
        &dir,
        "record",
    );
    assert!(ok, "{run}");
    assert_eq!(run["verdict"]["bolts_out"], 1, "{run}");
    let steps = run["steps"].as_array().map_or(0, Vec::len);
    assert_eq!(steps, 4, "{run}");

    let rec = Recording::open(&file).unwrap();
    let ticks = rec.count(RecordedTopic::State);
    assert!(ticks > 1000, "{ticks} ticks recorded");
    assert_eq!(rec.count(RecordedTopic::Command), ticks);
    assert_eq!(rec.count(RecordedTopic::Goal), steps);
    assert_eq!(rec.count(RecordedTopic::Status), 1);
    let names: Vec<&str> = rec.header.set.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["rt_controller", "perception", "planner"]);

    let replay_instance = unique_instance("replay");
    let (ok, replay) = disasm_json(
        &[
            "replay",
            &file_arg,
            "--instance",
            &replay_instance,
            "--json",
        ],
        &dir,
        "replay",
    );
    assert!(ok, "{replay}");
    assert_eq!(replay["replay"]["reproduced"], true, "{replay}");
    assert_eq!(replay["replay"]["ticks_played"], ticks, "{replay}");
    for name in [
        "robot/command",
        "perception/belief",
        "primitive/goal",
        "primitive/feedback",
        "primitive/result",
        "planner/status",
    ] {
        let t = topic(&replay, name);
        assert!(t["recorded"].as_u64() > Some(0), "{t}");
        assert_eq!(t["identical"], t["recorded"], "{t}");
        assert_eq!(t["replayed"], t["recorded"], "{t}");
    }
    // The replayed episode is the recorded one: the same primitives and beliefs.
    assert_eq!(replay["steps"], run["steps"]);
    assert!(leftovers(&replay_instance).is_empty());

    let changed = dir.join("changed.rec");
    with_command_changed(&rec, 500, &changed);
    let (ok, replay) = disasm_json(
        &[
            "replay",
            &changed.display().to_string(),
            "--instance",
            &unique_instance("changed"),
            "--json",
        ],
        &dir,
        "changed",
    );
    assert!(!ok, "a changed recording must not pass: {replay}");
    assert_eq!(replay["replay"]["reproduced"], false);
    let cmd = topic(&replay, "robot/command");
    assert_eq!(cmd["identical"], 500, "{cmd}");
    assert_eq!(cmd["divergence"]["index"], 500, "{cmd}");
    assert_eq!(cmd["divergence"]["recorded_tick"], 500, "{cmd}");
    assert!(
        cmd["divergence"]["field"]
            .as_str()
            .is_some_and(|f| f.starts_with("tau")),
        "{cmd}"
    );
    // Only that one message differs: the rest of the set reproduced its recording.
    assert!(topic(&replay, "perception/belief")["divergence"].is_null());
    assert!(topic(&replay, "primitive/goal")["divergence"].is_null());
}

#[test]
fn replay_refuses_what_is_not_a_recording_by_name() {
    let dir = scratch("replay_bad_file");
    let bad = dir.join("not-a-recording.rec");
    std::fs::write(&bad, b"{\"hello\": 1}").unwrap();
    let out = start(
        &bin("disasm"),
        &["replay", &bad.display().to_string()],
        &dir,
        "bad",
    )
    .finish(WATCHDOG);
    assert!(!out.status.success());
    assert!(
        out.stderr.contains("not-a-recording.rec") && out.stderr.contains("not a recording"),
        "{}",
        out.stderr
    );
}
