//! `sim dataset`: reproducible, labelled as its geometry says, balanced, readable.
#![allow(clippy::unwrap_used)] // Tests: a failed unwrap is a failed test.

use std::path::{Path, PathBuf};
use std::process::Command;

use sim::Scenario;
use sim::dataset::{DatasetOptions, generate};

fn scenario_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sim-dataset-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn make(name: &str, n: usize, seed: u64, jobs: usize) -> PathBuf {
    make_with(name, n, seed, jobs, sim::dataset::Sampling::Boundary)
}

fn make_with(
    name: &str,
    n: usize,
    seed: u64,
    jobs: usize,
    sampling: sim::dataset::Sampling,
) -> PathBuf {
    let path = scenario_file("obstacle");
    let s = Scenario::from_file(&path).unwrap();
    let out = temp_dir(name);
    let options = DatasetOptions {
        n,
        seed,
        out: out.clone(),
        hover_m: (0.03, 0.08),
        jobs,
        sampling,
    };
    generate(&s, &path, &options, |_| {}).unwrap();
    out
}

fn labels(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("labels.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Reads a `.npy` file: (shape, data), checking the header is NumPy 1.0 `<f4`, C order.
fn read_npy(path: &Path) -> ((usize, usize), Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "header padded to 64 bytes");
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(header.ends_with('\n'));
    assert!(header.contains("'descr': '<f4'") && header.contains("'fortran_order': False"));
    let shape = header.split("'shape': (").nth(1).unwrap();
    let dims: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .map(|d| d.trim().parse().unwrap())
        .collect();
    let data: Vec<f32> = bytes[10 + len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1]);
    ((dims[0], dims[1]), data)
}

#[test]
fn a_set_is_the_same_for_the_same_seed_whatever_the_threads_and_its_labels_follow_its_geometry() {
    let a = make("a", 24, 5, 1);
    let b = make("b", 24, 5, 2);
    let c = make("c", 6, 6, 1);
    let la = std::fs::read(a.join("labels.jsonl")).unwrap();
    assert_eq!(la, std::fs::read(b.join("labels.jsonl")).unwrap());
    assert_ne!(la, std::fs::read(c.join("labels.jsonl")).unwrap());
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("meta.json")).unwrap()).unwrap();
    assert_eq!(meta["format_version"], 1);
    assert_eq!(meta["n"], 24);
    assert_eq!(meta["engagement_tolerance_mm"], 1.5);
    assert_eq!(meta["clearance_zone_radius_mm"], 13.5);
    let tolerance = 1.5;
    for l in labels(&a) {
        let file = l["file"].as_str().unwrap();
        let ((h, w), pixels) = read_npy(&a.join(file));
        assert_eq!((w, h), (96, 96));
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file} differs between runs"
        );
        // Depths in metres: the pack is 0.1-0.3 m from the camera, 1 % dropped.
        let valid = pixels.iter().filter(|d| **d > 0.0).count();
        assert!(valid > 9000, "{file}: {valid} returns");
        assert!(pixels.iter().all(|d| *d == 0.0 || (0.03..0.5).contains(d)));
        // Labels from the geometry.
        let f = |k: &str| l[k].as_f64().unwrap();
        assert!((f("offset_mm") - f("offset_x_mm").hypot(f("offset_y_mm"))).abs() < 1e-9);
        assert_eq!(l["target_aim"], f("offset_mm") <= tolerance);
        let obstacles = l["obstacles"].as_array().unwrap();
        let clear = obstacles
            .iter()
            .all(|o| o["gap_mm"].as_f64().unwrap() > 0.0);
        assert_eq!(l["target_clear"], clear);
        assert!((29.9..=80.1).contains(&f("hover_mm")), "{}", f("hover_mm"));
        assert!(f("tilt_deg") <= 1.0 + 1e-9 && f("offset_mm") <= 10.0 + 1e-6);
        // The head in the tool frame is the hover height ahead, the offset beside.
        let b = l["bolt_in_tool_mm"].as_array().unwrap();
        let lateral = b[0].as_f64().unwrap().hypot(b[1].as_f64().unwrap());
        assert!((lateral - f("offset_mm")).abs() < 0.1 + 0.02 * f("hover_mm"));
        assert!((b[2].as_f64().unwrap() - f("hover_mm")).abs() < 0.1);
    }
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn labels_are_balanced_with_many_samples_at_the_boundaries_and_every_obstacle_kind() {
    let dir = make("balance", 240, 9, 1);
    let all = labels(&dir);
    let n = all.len() as f64;
    let share =
        |p: &dyn Fn(&serde_json::Value) -> bool| all.iter().filter(|l| p(l)).count() as f64 / n;
    let aim = share(&|l| l["target_aim"] == true);
    let clear = share(&|l| l["target_clear"] == true);
    assert!((0.4..0.6).contains(&aim), "target_aim true for {aim}");
    assert!((0.4..0.6).contains(&clear), "target_clear true for {clear}");
    let near_aim = share(&|l| (l["offset_mm"].as_f64().unwrap() - 1.5).abs() < 0.5);
    assert!(near_aim > 0.35, "{near_aim} within 0.5 mm of the tolerance");
    let near_clear = share(&|l| {
        l["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .any(|o| o["gap_mm"].as_f64().unwrap().abs() < 3.0)
    });
    assert!(
        near_clear > 0.25,
        "{near_clear} with an obstacle within 3 mm of the zone"
    );
    // The labels are independent: every combination is common.
    for (a, c) in [(true, true), (true, false), (false, true), (false, false)] {
        let both = share(&|l| l["target_aim"] == a && l["target_clear"] == c);
        assert!(both > 0.15, "aim {a} clear {c}: {both}");
    }
    for kind in ["wooden_block", "nut", "bolt"] {
        let k = share(&|l| {
            l["obstacles"]
                .as_array()
                .unwrap()
                .iter()
                .any(|o| o["kind"] == kind)
        });
        assert!(k > 0.15, "{kind} in {k}");
    }
    assert!(share(&|l| l["obstacles"].as_array().unwrap().is_empty()) > 0.1);
    let settled = share(&|l| {
        l["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .any(|o| o["settled"] == true)
    });
    assert!(settled > 0.05, "{settled} settled");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_uniform_set_spreads_offsets_and_gaps_evenly_and_says_so() {
    let dir = make_with("uniform", 160, 11, 2, sim::dataset::Sampling::Uniform);
    let all = labels(&dir);
    let offsets: Vec<f64> = all.iter().filter_map(|l| l["offset_mm"].as_f64()).collect();
    assert_eq!(offsets.len(), 160);
    assert!(
        offsets.iter().all(|o| (0.0..=10.05).contains(o)),
        "{offsets:?}"
    );
    // Uniform in [0, 10] mm: about a tenth within 0.5 mm of the tolerance, not half.
    let near = offsets.iter().filter(|o| (*o - 1.5).abs() < 0.5).count() as f64 / 160.0;
    assert!(near < 0.2, "{near} near the tolerance");
    let far = offsets.iter().filter(|o| **o > 5.0).count() as f64 / 160.0;
    assert!((0.35..0.65).contains(&far), "{far} beyond 5 mm");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json")).unwrap()).unwrap();
    assert_eq!(meta["sampling"], "uniform");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_command_writes_a_set_and_refuses_nonsense() {
    let out = temp_dir("cli");
    let sim = env!("CARGO_BIN_EXE_sim");
    let run = |args: &[&str]| Command::new(sim).args(args).output().unwrap();
    let ok = run(&[
        "dataset",
        "--n",
        "3",
        "--seed",
        "2",
        "--scenario",
        "accurate",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(stdout.starts_with("3 samples (96x96)"), "{stdout}");
    assert_eq!(labels(&out).len(), 3);
    for i in 0..3 {
        assert!(out.join(format!("images/{i:06}.npy")).exists());
    }
    let bad = run(&["dataset", "--n", "0", "--out", out.to_str().unwrap()]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--n must be at least 1"));
    let bad = run(&[
        "dataset",
        "--n",
        "2",
        "--hover-mm",
        "50,20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("hover range"));
    let bad = run(&["dataset", "--n", "2", "--hover-mm", "50", "--out", "x"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("MIN,MAX"));
    let bad = run(&[
        "dataset",
        "--n",
        "2",
        "--scenario",
        "/nonexistent.toml",
        "--out",
        "x",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    std::fs::remove_dir_all(out).unwrap();
}
