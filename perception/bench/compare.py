"""Per-frame latency of the neural predicates in tract (our process) and in onnxruntime,
measured in one run on the same images and models, both single-threaded.

    python perception/bench/compare.py --data DIR [--models DIR] [--frames N]

`DIR` is a data set written by `sim dataset`. Runs `target/release/perception bench`
(build it first: it times the geometry, the pillar grid and both nets, per frame),
writes the grids with `perception pillars`, times the same two models on them in
onnxruntime (`pip install onnxruntime`), and prints p50/p99 of both nets per frame for each,
and their ratio. Goals: both nets under 2 ms per frame in tract, within 1.5x of
onnxruntime.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
WARM_UP = 50


def ort_latency(models: pathlib.Path, grids: np.ndarray, frames: int) -> dict:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    sessions = [
        ort.InferenceSession(str(models / f"{p}.onnx"), opts, providers=["CPUExecutionProvider"])
        for p in ("target_aim", "target_clear")
    ]
    # `perception pillars` writes every plane of the grid; each net takes its first C.
    planes = [s.get_inputs()[0].shape[1] for s in sessions]
    times = []
    for k in range(WARM_UP + frames):
        x = grids[k % len(grids)][None]
        t0 = time.perf_counter_ns()
        for s, c in zip(sessions, planes):
            s.run(None, {"pillars": x[:, :c]})
        if k >= WARM_UP:
            times.append(time.perf_counter_ns() - t0)
    us = np.array(times) / 1000.0
    return {"p50_us": float(np.percentile(us, 50)), "p99_us": float(np.percentile(us, 99)), "version": ort.__version__}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=pathlib.Path, required=True)
    ap.add_argument("--models", type=pathlib.Path, default=ROOT / "perception" / "models")
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    exe = ROOT / "target" / "release" / "perception"
    out = subprocess.run(
        [str(exe), "bench", "--data", str(args.data), "--models", str(args.models), "--frames", str(args.frames), "--json"],
        check=True, capture_output=True, text=True,
    )
    tract = json.loads(out.stdout)
    subprocess.run([str(exe), "pillars", "--data", str(args.data)], check=True, capture_output=True)
    grids = np.load(args.data / "pillars.npy")[:200]
    ort_r = ort_latency(args.models, grids, args.frames)
    result = {
        "frames": args.frames,
        "tract_nets": {"p50_us": tract["nets"]["p50_us"], "p99_us": tract["nets"]["p99_us"]},
        "tract_grid": {"p50_us": tract["grid"]["p50_us"], "p99_us": tract["grid"]["p99_us"]},
        "tract_geometry": {"p50_us": tract["geometry"]["p50_us"], "p99_us": tract["geometry"]["p99_us"]},
        "tract_frame": {"p50_us": tract["frame"]["p50_us"], "p99_us": tract["frame"]["p99_us"]},
        "onnxruntime_nets": ort_r,
        "ratio_p50": tract["nets"]["p50_us"] / ort_r["p50_us"],
    }
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(f"{args.frames} frames, one thread, both nets per frame (onnxruntime {ort_r['version']})")
    print(f"{'':<28} {'p50 us':>9} {'p99 us':>9}")
    rows = [
        ("tract: both nets", result["tract_nets"]),
        ("onnxruntime: both nets", result["onnxruntime_nets"]),
        ("tract: pillar grid (input)", result["tract_grid"]),
        ("tract: geometric outputs", result["tract_geometry"]),
        ("tract: whole frame", result["tract_frame"]),
    ]
    for name, r in rows:
        print(f"{name:<28} {r['p50_us']:>9.1f} {r['p99_us']:>9.1f}")
    print(f"tract / onnxruntime (p50): {result['ratio_p50']:.2f}x (goal <= 1.5x); "
          f"both nets p99 {result['tract_nets']['p99_us'] / 1000:.2f} ms (goal < 2 ms)")


if __name__ == "__main__":
    main()
