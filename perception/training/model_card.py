"""Writes MODEL_CARD.md from the record train.py leaves (training.json).

    python model_card.py MODELS_DIR
"""

from __future__ import annotations

import json
import pathlib
import sys

DEFINITIONS = {
    "target_aim": "the tool axis meets the head-top plane within the engagement tolerance "
    "(1.5 mm: socket clearance plus compliance) of the head's centre",
    "target_clear": "no obstacle's footprint reaches into the clearance zone, the disc of "
    "13.5 mm (socket outer radius plus the tolerance) around the bolt axis",
}
BANDS = {
    "target_aim": "lateral offset within 0.25 mm of the 1.5 mm tolerance",
    "target_clear": "nearest obstacle's gap within 1 mm of the zone's edge",
}


def pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def write(record_path: pathlib.Path, out: pathlib.Path) -> None:
    r = json.loads(record_path.read_text())
    s = r["splits"]
    channels = r.get("channels", 7)
    chans = r.get("chans", [16, 16, 32, 32])
    lines = [
        "# Model card: the neural predicates `target_aim` and `target_clear`",
        "",
        "Two small CNNs, one per predicate, on the wrist camera's depth image. The planner reads",
        "their outputs as the probabilities of the predicates (section 4.1 of the paper), so they",
        "are calibrated by temperature scaling, not only trained to rank.",
        "",
        "| predicate | true when |",
        "| --- | --- |",
    ]
    lines += [f"| `{p}` | {d} |" for p, d in DEFINITIONS.items()]
    lines += [
        "",
        "## Model",
        "",
        f"- Input `pillars`: `f32[1, {channels}, 32, 32]`, the wrist depth image re-projected around the",
        "  tool axis (`perception/src/pillars.rs`): 1.5 mm cells over 48 x 48 mm in the tool",
        "  frame, each with occupancy, mean and largest height above the fitted pack top, the",
        "  points' mean offset within the cell, and the cell's position"
        + (
            "; then three planes from the\n  geometry's hexagon fit of the head (each cell's distance to the estimated head centre,\n"
            "  the estimated lateral offset, a found flag; zero without a head), which the net learns\n"
            "  when to trust (the fit is exact on a clear view, fooled by an obstacle on the head)."
            if channels > 7
            else "."
        ),
        "  The process builds it per frame; `perception pillars` writes it for a data set with the",
        "  same code.",
        f"- Four 3x3 convolution + batch-norm + ReLU blocks ({', '.join(map(str, chans))} channels; 2x2",
        "  max-pool after the last three), a 64-unit dense layer, two logits divided by the",
        "  fitted temperature, softmax."
        + (
            " Both nets were trained as one (a shared trunk with a head\n  per predicate); each file holds the trunk and its own head."
            if r.get("shared")
            else ""
        ),
        "- Output `probs`: `f32[1, 2]` = `[p_true, p_false]`.",
        "- During training only, an auxiliary regression head predicts the quantity the label",
        "  thresholds (`target_aim`: the head's lateral offset in the tool frame; `target_clear`:",
        "  the nearest obstacle's gap to the zone); it is not exported.",
        f"- ONNX opset {r['opset']}, exported with jax2onnx; run in the process by tract.",
        "",
        "| predicate | parameters | file size | temperature | onnxruntime vs JAX (max abs) | training time |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for p, m in r["predicates"].items():
        lines.append(
            f"| `{p}` | {m['parameters']:,} | {m['onnx_bytes'] / 1024:.0f} KiB | {m['temperature']:.3f} "
            f"| {m['onnxruntime_vs_jax_max_abs']:.1e} | {m['train_s'] / 60:.0f} min on 2 CPU cores |"
        )
    lines += [
        "",
        "## Data",
        "",
        "All images come from the simulator's dataset mode (`sim dataset`, scenario "
        f"`{s['train']['scenario']}`, its camera and depth noise model: 0.1 mm + 0.01 /m z^2, 1 % dropped",
        "pixels), labelled from the simulated scene. `boundary` sampling puts half the samples",
        "within 0.5 mm of the aim tolerance and 40 % of the obstacles within 3 mm of the zone's",
        "edge; `uniform` draws offsets uniformly in 0-10 mm and gaps uniformly from the axis to",
        "15 mm outside the zone (see `sim/src/dataset.rs`); obstacles are wooden blocks, nuts and",
        "loose bolts, some settled on the head by physics.",
        "",
        "| split | dataset seeds | sampling | images |",
        "| --- | --- | --- | --- |",
    ]
    lines += [f"| {k} | {v['seed']} | {v.get('sampling', 'boundary')} | {v['n']} |" for k, v in s.items()]
    lines += [
        "",
        f"Training: AdamW, warm-up and cosine decay from {r.get('lr', 1e-3):g}, batch {r['batch']}, {r['epochs']} epochs,",
        f"seed {r['seed']}, {r['framework']} on CPU"
        + (", half of each batch mirrored across the tool's x-z plane" if r.get("flip") else "")
        + ". The temperature",
        "minimises the validation negative log-likelihood.",
        "",
        "## Results on the test split",
        "",
        "Accuracy decides at p = 0.5. ECE: 15 equal bins of the predicted class's confidence.",
        "",
        "| predicate | accuracy | ECE | TP | FN | FP | TN | near the boundary | away from it | wrong with p >= 0.9 |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for p, m in r["predicates"].items():
        t, c = m["test"], m["test"]["confusion"]
        lines.append(
            f"| `{p}` | {pct(t['accuracy'])} | {t['ece']:.4f} | {c['true_positive']} | {c['false_negative']} "
            f"| {c['false_positive']} | {c['true_negative']} | {pct(t['near_boundary']['accuracy'])} "
            f"({t['near_boundary']['n']}) | {pct(t['away_from_boundary']['accuracy'])} "
            f"({t['away_from_boundary']['n']}) | {t['confident_errors']} |"
        )
    lines += [
        "",
        "Near the boundary: " + "; ".join(f"`{p}`: {b}" for p, b in BANDS.items()) + ".",
        "",
        "## Limits",
        "",
        "- A wrist pixel spans 1.2-2 mm at the head, so `target_aim` is decided to a fraction",
        "  of a pixel near its tolerance: that band holds nearly all its errors, and the data",
        "  sets put half the samples within 0.5 mm of it on purpose.",
        "- The grid needs the pack top in view (the plane fit of the geometry); without it the",
        "  process publishes the uninformed prior with `LOW_CONFIDENCE`.",
        "- Trained and tested on simulated depth only; a real camera needs its own data set",
        "  (same layout) and a run of `train.sh` on it.",
        "- Frames with fewer than half their pixels valid are not shown to the nets: the",
        "  process publishes the uninformed prior with `LOW_CONFIDENCE` for them.",
        "",
        "## Reproduce",
        "",
        "```sh",
        "perception/training/train.sh                                    # data, training, export, this card",
        "target/release/sim dataset --n 2000 --seed 100 --out /tmp/fresh # a fresh set",
        "target/release/perception eval --data /tmp/fresh                # accuracy, ECE, confusion",
        "```",
        "",
    ]
    out.write_text("\n".join(lines))


if __name__ == "__main__":
    d = pathlib.Path(sys.argv[1])
    write(d / "training.json", d / "MODEL_CARD.md")
