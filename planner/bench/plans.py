#!/usr/bin/env python3
"""Write the plan `planner solve` finds for every problem, one file each, to compare two builds.

Usage:
    python3 planner/bench/plans.py SUITE_DIR OUT_DIR [--planner BIN] [--max-expansions N]
                                   [--timeout S] [--jobs N]

SUITE_DIR holds <domain>/domain.pddl and <domain>/taskNN.pddl (the folder PDDL_IPC_DIR names for
the tests; every task is taken). Besides the suite, the shipped domains are solved:
domains/bolt.pddl with each bolt-*.pddl problem, domains/pack.pddl with packs of 6, 14 and
30 bolts (`planner gen-pack`), and the test fixtures. Each plan goes to
OUT_DIR/<domain>/<problem>.plan as printed on stdout (the IPC plan and its cost line); a call
that fails writes its first stderr line instead, so a diff shows those too. Searches are bounded by expansions (`--max-expansions`, default 500 000),
not by time, so that a loaded machine gives the same files; the timeout only guards against
a hang (`timeout` is written). Timings are not written: they differ on every run. Compare
two builds with `diff -r BEFORE AFTER`.
"""

import argparse
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

# The workspace root: planner/bench/plans.py -> the folder holding target/.
ROOT = Path(__file__).resolve().parent.parent.parent
CRATE = ROOT / "planner"


def solve(planner, domain, problem, out, max_expansions, timeout):
    """Solves one problem and writes what the planner printed (or why it did not)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        p = subprocess.run(
            [str(planner), "solve", str(domain), str(problem), "--max-expansions", str(max_expansions)],
            capture_output=True, text=True, timeout=timeout,
        )
        text = p.stdout if p.returncode == 0 else f"exit {p.returncode}: {p.stderr.splitlines()[:1]}\n"
    except subprocess.TimeoutExpired:
        text = "timeout\n"
    out.write_text(text)
    return out, text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("suite", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--planner", type=Path, default=ROOT / "target" / "release" / "planner")
    ap.add_argument("--max-expansions", type=int, default=500_000, help="search bound per problem (default 500000)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per problem, against hangs (default 1800)")
    ap.add_argument("--jobs", type=int, default=1, help="problems solved at once (default 1)")
    args = ap.parse_args()
    if not args.planner.is_file():
        sys.exit(f"{args.planner} not found: run `cargo build --release -p planner` first")

    work = []
    for ddir in sorted(p for p in args.suite.iterdir() if (p / "domain.pddl").is_file()):
        for prob in sorted(ddir.glob("task*.pddl")):
            work.append((ddir / "domain.pddl", prob, args.out / ddir.name / f"{prob.stem}.plan"))
    domains = CRATE / "domains"
    for prob in sorted(domains.glob("bolt-*.pddl")):
        work.append((domains / "bolt.pddl", prob, args.out / "shipped-bolt" / f"{prob.stem}.plan"))
    packs = args.out / "shipped-pack"
    packs.mkdir(parents=True, exist_ok=True)
    for n in (6, 14, 30):
        prob = packs / f"pack{n}.pddl"
        subprocess.run([str(args.planner), "gen-pack", str(n), "-o", str(prob)], check=True)
        work.append((domains / "pack.pddl", prob, packs / f"pack{n}.plan"))
    fixtures = CRATE / "tests" / "fixtures"
    work.append((fixtures / "briefcase.pddl", fixtures / "briefcase-carry.pddl", args.out / "fixtures" / "briefcase-carry.plan"))

    failed = 0
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for out, text in pool.map(lambda w: solve(args.planner, *w, args.max_expansions, args.timeout), work):
            ok = not (text.startswith("timeout") or text.startswith("exit "))
            failed += not ok
            print(f"{'ok  ' if ok else 'FAIL'} {out.relative_to(args.out)}", flush=True)
    print(f"{len(work)} problems, {len(work) - failed} solved, {failed} not (limit, error or timeout)")


if __name__ == "__main__":
    main()
