//! The process set as users run it: `disasm run` starting the four real processes.

use std::time::Duration;

use system_tests::*;

const WATCHDOG: Duration = Duration::from_secs(60);

#[test]
fn the_set_runs_the_obstacle_episode_to_its_end_in_lock_step_and_stops_cleanly() {
    let dir = scratch("complete");
    let instance = unique_instance("complete");
    let reports = dir.join("reports");
    let profile = dir.join("profile.json");
    let run = start(
        &bin("disasm"),
        &[
            "run",
            "--instance",
            &instance,
            "--reports",
            reports.to_str().unwrap(),
            "--profile",
            profile.to_str().unwrap(),
        ],
        &dir,
        "disasm",
    );
    let out = run.finish(WATCHDOG);
    assert!(
        out.status.success(),
        "disasm run failed:\n{}\n{}",
        out.stdout,
        out.stderr
    );

    let pids = started_pids(&out.stderr);
    let names: Vec<&str> = pids.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["sim", "rt_controller", "perception", "planner"]);
    let mut distinct: Vec<i32> = pids.iter().map(|(_, p)| *p).collect();
    distinct.dedup();
    assert_eq!(distinct.len(), 4, "four processes, four PIDs");
    assert!(wait_all_gone(&distinct, Duration::from_secs(2)).is_empty());

    // The obstacle episode, run until the planner has finished it: the bolt is out after
    // five primitives. At 1 kHz with a frame every 33 ticks, every frame answered.
    let sim = report(&reports, "sim");
    let ticks = counter(&sim, "ticks");
    let frames = ticks.div_ceil(33);
    assert!(ticks > 1000 && ticks < 40_000, "{ticks} ticks");
    assert_eq!(
        counter(&sim, "planner_done"),
        1,
        "the planner finished the episode"
    );
    assert_eq!(counter(&sim, "bolts_out"), 1);
    assert_eq!(counter(&sim, "frames"), frames);
    assert_eq!(counter(&sim, "beliefs_awaited"), frames);
    let ctl = report(&reports, "rt_controller");
    assert_eq!(counter(&ctl, "ticks"), ticks, "one command per tick");
    assert_eq!(counter(&ctl, "out_of_order_states"), 0);
    let per = report(&reports, "perception");
    assert_eq!(counter(&per, "beliefs"), frames, "one belief per frame");
    assert_eq!(
        counter(&per, "refused_frames"),
        0,
        "every wrist frame is usable"
    );
    assert_eq!(
        counter(&per, "global_frames") + counter(&per, "global_frames_missed"),
        frames
    );
    // The planner is not part of the per-frame barrier: on a loaded machine it may be
    // descheduled long enough for its buffer to overwrite, and then it knows exactly how many
    // it missed.
    let pla = report(&reports, "planner");
    assert_eq!(
        counter(&pla, "beliefs") + counter(&pla, "beliefs_missed"),
        frames
    );
    assert_eq!(counter(&pla, "beliefs_out_of_order"), 0);
    assert_eq!(counter(&pla, "done"), 1);
    assert_eq!(counter(&pla, "steps"), 5, "{pla}");

    for hop in [
        "state->controller",
        "command->sim",
        "tick round trip",
        "frame->perception",
        "belief->planner",
    ] {
        assert!(
            out.stdout.contains(hop),
            "latency table lacks {hop}:\n{}",
            out.stdout
        );
    }
    assert!(out.stdout.contains("nothing left behind"), "{}", out.stdout);
    let profile: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&profile).unwrap()).unwrap();
    let hop = |name: &str| {
        profile["latency"]
            .as_array()
            .unwrap()
            .iter()
            .find(|h| h["name"] == name)
            .unwrap_or_else(|| panic!("{name} in the profile"))
            .clone()
    };
    let (plain, camera) = (hop("tick round trip"), hop("camera tick round trip"));
    assert_eq!(
        plain["count"].as_u64().unwrap() + camera["count"].as_u64().unwrap(),
        ticks
    );
    assert_eq!(camera["count"], frames);
    for key in ["p50_us", "p99_us", "p999_us", "max_us"] {
        assert!(plain[key].as_f64().unwrap() > 0.0, "{key}");
    }
    // The arm itself never touched the pack (only the tool works on it).
    assert_eq!(counter(&sim, "arm_pack_contacts"), 0);
    assert!(
        leftovers(&instance).is_empty(),
        "{:?}",
        leftovers(&instance)
    );
}

#[test]
fn sigterm_and_sigint_stop_everything_cleanly() {
    for (tag, sig) in [("sigterm", libc::SIGTERM), ("sigint", libc::SIGINT)] {
        let set = start_set(tag, &["--duration-s", "100000"], WATCHDOG);
        signal(set.launcher.child.id() as i32, sig);
        let pids = set.all_pids();
        let out = set.launcher.finish(WATCHDOG);
        assert_eq!(
            out.status.code(),
            Some(130),
            "stopped run exits 130:\n{}",
            out.stderr
        );
        for name in ["sim", "rt_controller", "perception", "planner"] {
            assert!(
                out.stdout
                    .lines()
                    .any(|l| l.starts_with(name) && l.contains("exit status 0")),
                "{name} did not exit cleanly:\n{}",
                out.stdout
            );
        }
        assert!(
            wait_all_gone(&pids, Duration::from_secs(2)).is_empty(),
            "orphans after {tag}"
        );
        assert!(
            leftovers(&set.instance).is_empty(),
            "{tag}: {:?}",
            leftovers(&set.instance)
        );
    }
}

#[test]
fn a_child_killed_with_sigkill_is_named_and_the_rest_is_stopped() {
    for victim in ["sim", "rt_controller", "perception", "planner"] {
        let set = start_set(
            &format!("kill-{victim}"),
            &["--duration-s", "100000"],
            WATCHDOG,
        );
        let victim_pid = set.pid(victim);
        signal(victim_pid, libc::SIGKILL);
        let pids = set.all_pids();
        let out = set.launcher.finish(WATCHDOG);
        assert_eq!(
            out.status.code(),
            Some(1),
            "{victim}: launcher must fail:\n{}",
            out.stderr
        );
        let expected = format!("{victim} (pid {victim_pid}) died: killed by signal 9 (SIGKILL)");
        assert!(
            out.stderr.contains(&expected),
            "{victim}: '{expected}' not reported:\n{}",
            out.stderr
        );
        assert!(
            out.stdout
                .contains(&format!("failed: {victim} killed by signal 9")),
            "{}",
            out.stdout
        );
        assert!(
            wait_all_gone(&pids, Duration::from_secs(2)).is_empty(),
            "{victim}: orphans left"
        );
        assert!(
            leftovers(&set.instance).is_empty(),
            "{victim}: {:?}",
            leftovers(&set.instance)
        );
    }
}

#[test]
fn killing_the_launcher_takes_the_set_down_and_the_next_run_works() {
    let set = start_set("kill-launcher", &["--duration-s", "100000"], WATCHDOG);
    signal(set.launcher.child.id() as i32, libc::SIGKILL);
    let pids = set.all_pids();
    let (instance, dir) = (set.instance.clone(), set.dir.clone());
    let _ = set.launcher.finish(WATCHDOG);
    assert!(
        wait_all_gone(&pids, Duration::from_secs(10)).is_empty(),
        "children outlived the launcher"
    );

    // The same instance again, at once: must start, complete and leave nothing.
    let short = launch_file(&dir, &["--duration-s", "1"]);
    let again = start(
        &bin("disasm"),
        &[
            "run",
            "--instance",
            &instance,
            "--launch",
            short.to_str().unwrap(),
        ],
        &dir,
        "second",
    )
    .finish(WATCHDOG);
    assert!(
        again.status.success(),
        "second run failed:\n{}",
        again.stderr
    );
    assert!(
        leftovers(&instance).is_empty(),
        "{:?}",
        leftovers(&instance)
    );
}

#[test]
fn two_instances_run_at_once_without_cross_talk() {
    let dir = scratch("two");
    let launch = launch_file(&dir, &["--duration-s", "5"]);
    let runs: Vec<ReportedRun> = ["two-a", "two-b"]
        .iter()
        .map(|tag| start_reported(&launch, &dir, tag))
        .collect();
    for ReportedRun {
        instance,
        reports,
        launcher,
    } in runs
    {
        let out = launcher.finish(WATCHDOG);
        assert!(out.status.success(), "{instance}:\n{}", out.stderr);
        // Exactly one set's worth of traffic each: any cross-talk would add samples or
        // break the tick order.
        assert_eq!(counter(&report(&reports, "rt_controller"), "ticks"), 5_000);
        assert_eq!(
            counter(&report(&reports, "rt_controller"), "out_of_order_states"),
            0
        );
        let planner = report(&reports, "planner");
        assert_eq!(
            counter(&planner, "beliefs") + counter(&planner, "beliefs_missed"),
            152
        );
        assert_eq!(
            counter(&report(&reports, "planner"), "beliefs_out_of_order"),
            0
        );
        assert!(leftovers(&instance).is_empty());
    }
}

#[test]
fn a_peer_that_stops_answering_is_named_within_the_bounded_wait() {
    for (victim, service) in [
        ("rt_controller", "robot/command"),
        ("perception", "perception/belief"),
    ] {
        let args = ["--duration-s", "100000", "--peer-timeout-ms", "300"];
        let set = start_set(&format!("stall-{victim}"), &args, WATCHDOG);
        signal(set.pid(victim), libc::SIGSTOP);
        let pids = set.all_pids();
        let out = set.launcher.finish(WATCHDOG);
        let expected = format!("{victim} did not answer tick");
        assert!(
            out.stderr.contains(&expected),
            "'{expected}' not reported:\n{}",
            out.stderr
        );
        assert!(
            out.stderr.contains(&format!("{service}' within 300 ms")),
            "{}",
            out.stderr
        );
        assert_eq!(
            out.status.code(),
            Some(1),
            "the simulator's failure fails the run"
        );
        assert!(
            out.stdout.contains("failed: sim exit status 1"),
            "{}",
            out.stdout
        );
        assert!(
            wait_all_gone(&pids, Duration::from_secs(10)).is_empty(),
            "{victim}: processes left"
        );
    }
}

#[test]
fn a_malformed_launch_file_is_refused_with_file_line_and_column() {
    let dir = scratch("bad-launch");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[run]\nends_with = \"sim\"\n\n[[process]]\nname = \"sim\"\nrt_priority = \"high\"\n",
    )
    .unwrap();
    let out = start(
        &bin("disasm"),
        &["run", "--launch", path.to_str().unwrap()],
        &dir,
        "disasm",
    )
    .finish(WATCHDOG);
    assert_eq!(out.status.code(), Some(1));
    let expected = format!("{}:6:15:", path.display());
    assert!(
        out.stderr.contains(&expected),
        "expected '{expected}' in:\n{}",
        out.stderr
    );
    assert!(
        !out.stderr.contains("started "),
        "nothing may start from a bad file"
    );
}

#[test]
fn the_same_seed_gives_bit_identical_streams_even_with_another_set_loading_the_machine() {
    let dir = scratch("determinism");
    let launch = launch_file(&dir, &["--duration-s", "3", "--seed", "5"]);
    // Both sets run at once on two cores, each slowing the other down at random moments.
    let runs: Vec<ReportedRun> = ["det-a", "det-b"]
        .iter()
        .map(|tag| start_reported(&launch, &dir, tag))
        .collect();
    let mut hashes = Vec::new();
    for run in runs {
        let out = run.launcher.finish(WATCHDOG);
        assert!(out.status.success(), "{}", out.stderr);
        let sim = report(&run.reports, "sim");
        let ctl = report(&run.reports, "rt_controller");
        let per = report(&run.reports, "perception");
        assert!(
            counter(&ctl, "goals") >= 2,
            "the planner dispatched primitives"
        );
        hashes.push((
            counter(&sim, "state_hash"),
            counter(&sim, "command_hash"),
            counter(&per, "belief_hash"),
            counter(&ctl, "goal_hash"),
        ));
    }
    assert_eq!(
        hashes[0], hashes[1],
        "same seed, same bits of every state, command and belief, same goals on the same ticks"
    );
}
