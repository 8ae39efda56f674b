//! Hashing packed states for the search's duplicate table ([`StateRegistry`]): which hash of
//! the state words is faster, and whether its low bits (the table's index) spread well.
//!
//! `cargo bench -p planner --bench state_hash` collects the states a breadth-first search
//! reaches first (up to 200 000 each) in generated packs of 14 and 56 bolts
//! (`domains/pack.pddl`; 1 and 3 words a state) and, when `PDDL_IPC_DIR` names the IPC suite,
//! in a few of its tasks (up to 12 words). It times three hashes of every state:
//!
//! - `fx1+murmur`: the planner's former copy of FxHash 1 (rotate, xor, multiply per word)
//!   with the MurmurHash3 finaliser, so the low bits depend on every word;
//! - `rustc-hash words`: `rustc_hash::FxHasher`, `write_u64` per word, then `finish`;
//! - `rustc-hash slice`: the same hasher fed the slice through `Hash` (its byte-string
//!   path): what the registry uses ([`planner::search::registry::hash_words`]).
//!
//! Afterwards it prints, per hash, the mean number of slots a lookup probes when every state
//! is in a linear-probing table of the registry's shape (power of two, at most half full):
//! 1.0 is a table without collisions, and a hash whose low bits cluster shows here first.
//! With `--test` (what `cargo test --benches` passes) every part runs briefly.

use std::hash::Hasher;
use std::hint::black_box;

use criterion::{Criterion, Throughput};
use planner::search::registry::StateRegistry;
use planner::search::successors::SuccessorGenerator;
use planner::{Task, ground, pack, parse_domain, parse_domain_file, parse_problem_file};
use rustc_hash::FxHasher;

/// States collected from each task.
const MAX_STATES: usize = 200_000;

/// The planner's former hash of a packed state: FxHash 1's step per word, then the
/// MurmurHash3 64-bit finaliser.
fn fx1_murmur(words: &[u64]) -> u64 {
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;
    let mut h = 0u64;
    for &w in words {
        h = (h.rotate_left(5) ^ w).wrapping_mul(SEED);
    }
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

/// rustc-hash's FxHasher, one `write_u64` per word.
fn rustc_hash_words(words: &[u64]) -> u64 {
    let mut h = FxHasher::default();
    for &w in words {
        h.write_u64(w);
    }
    h.finish()
}

/// rustc-hash's FxHasher fed the slice through `Hash` (length, then the bytes at once): the
/// registry's own.
fn rustc_hash_slice(words: &[u64]) -> u64 {
    planner::search::registry::hash_words(words)
}

/// A hash of a packed state.
type StateHash = fn(&[u64]) -> u64;

/// The hashes compared, named.
const HASHES: [(&str, StateHash); 3] = [
    ("fx1+murmur", fx1_murmur),
    ("rustc-hash words", rustc_hash_words),
    ("rustc-hash slice", rustc_hash_slice),
];

/// The states of `task` in breadth-first order, flattened (`task.words()` words each).
fn reachable_states(task: &Task) -> Vec<u64> {
    let succ = SuccessorGenerator::new(task);
    let mut reg = StateRegistry::new(task.words());
    reg.insert(&task.init.bits);
    let (mut next, mut ops, mut out) = (0u32, Vec::new(), vec![0u64; task.words()]);
    while (next as usize) < reg.len() && reg.len() < MAX_STATES {
        let bits = reg.get(next).to_vec();
        succ.applicable(task, &bits, &mut ops);
        for &a in &ops {
            task.apply_into(&bits, a as usize, &mut out);
            reg.insert(&out);
        }
        next += 1;
    }
    (0..reg.len() as u32)
        .flat_map(|id| reg.get(id).to_vec())
        .collect()
}

/// The tasks to collect states from, named.
fn tasks() -> Vec<(String, Task)> {
    let crate_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let pack_text = std::fs::read_to_string(crate_dir.join("domains/pack.pddl"))
        .expect("domains/pack.pddl is shipped with the crate");
    let pack_domain = parse_domain(&pack_text, "pack.pddl").expect("pack domain parses");
    let mut out = Vec::new();
    for n in [14, 56] {
        let text = pack::pack_problem(n);
        let p = planner::parse_problem(&pack_domain, &text, "pack").expect("pack problem");
        out.push((
            format!("pack{n}"),
            ground::ground(&pack_domain, &p).expect("grounds"),
        ));
    }
    if let Some(dir) = std::env::var_os("PDDL_IPC_DIR").map(std::path::PathBuf::from) {
        for (domain, task) in [
            ("logistics", "task10"),
            ("sokoban", "task05"),
            ("depot", "task05"),
            ("freecell", "task03"),
        ] {
            let d = dir.join(domain);
            let (dp, pp) = (d.join("domain.pddl"), d.join(format!("{task}.pddl")));
            if !pp.is_file() {
                continue;
            }
            let dd = parse_domain_file(&dp.to_string_lossy()).expect("suite domain");
            let p = parse_problem_file(&dd, &pp.to_string_lossy()).expect("suite problem");
            out.push((
                format!("{domain}/{task}"),
                ground::ground(&dd, &p).expect("grounds"),
            ));
        }
    }
    out
}

/// Mean slots probed by a successful lookup of every state in a linear-probing table at most
/// half full, indexed by the low bits of `hash` (the registry's layout).
fn mean_probes(states: &[u64], words: usize, hash: StateHash) -> f64 {
    let n = states.len() / words;
    let cap = (2 * n).next_power_of_two().max(1024);
    let mask = cap - 1;
    let mut used = vec![false; cap];
    let mut total = 0u64;
    for s in states.chunks_exact(words) {
        let mut slot = hash(s) as usize & mask;
        let mut probes = 1;
        while used[slot] {
            slot = (slot + 1) & mask;
            probes += 1;
        }
        used[slot] = true;
        total += probes;
    }
    total as f64 / n.max(1) as f64
}

fn main() {
    let quick = std::env::args().any(|a| a == "--test");
    let mut c = Criterion::default().configure_from_args();
    let collected: Vec<(String, usize, Vec<u64>)> = tasks()
        .into_iter()
        .map(|(name, task)| {
            let states = reachable_states(&task);
            let states = if quick {
                states[..states.len().min(1000 * task.words())].to_vec()
            } else {
                states
            };
            (name, task.words(), states)
        })
        .collect();
    for (name, words, states) in &collected {
        let mut g = c.benchmark_group(format!("hash {name} ({words} words)"));
        g.throughput(Throughput::Elements((states.len() / words) as u64));
        for (label, hash) in HASHES {
            g.bench_function(label, |b| {
                b.iter(|| {
                    let mut acc = 0u64;
                    for s in states.chunks_exact(*words) {
                        acc = acc.wrapping_add(hash(black_box(s)));
                    }
                    acc
                })
            });
        }
        g.finish();
    }
    c.final_summary();
    println!("\nmean slots probed per lookup, table at most half full:");
    for (name, words, states) in &collected {
        let probes: Vec<String> = HASHES
            .iter()
            .map(|(label, hash)| format!("{label} {:.3}", mean_probes(states, *words, *hash)))
            .collect();
        println!(
            "  {name:<18} {:>7} states, {words:>2} words: {}",
            states.len() / words,
            probes.join(", ")
        );
    }
}
