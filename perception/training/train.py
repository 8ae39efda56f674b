"""Trains the neural predicates `target_aim` and `target_clear` on the simulator's wrist
depth images, calibrates them and exports them as ONNX for tract.

Each predicate is its own small CNN on the wrist depth image re-projected around the tool
axis: the pillar grid `f32[1, 10, 32, 32]` (see perception/src/pillars.rs: seven planes of
point features and three of the geometry's head estimate; `--channels 7` takes the first
seven only), which `perception pillars --data DIR` writes for a data set exactly as the
process builds it per frame. With `--shared` both predicates' nets are trained as one (a
shared trunk, a head each, the sum of their losses: half the time); each exported file is
still a whole net, the trunk and its head. The graph's one output is `[p_true, p_false]`, a softmax of the logits divided by the
temperature fitted on the validation split (temperature scaling: the planner reads the
probabilities as likelihoods, so they must be calibrated, not just ranked).

Besides the two logits each net has an auxiliary regression head trained alongside, on the
quantity its label thresholds (`target_aim`: the bolt head's lateral offset in the tool
frame; `target_clear`: the nearest obstacle's gap to the clearance zone). It is not
exported; it makes the trunk learn the geometry instead of shortcuts.

Usage (see train.sh, which makes the data sets and calls this):
    python train.py --train DIR[,DIR...] --val DIR[,DIR...] --test DIR[,DIR...] --out MODELS_DIR
        [--epochs N] [--lr LR] [--seed S] [--channels 7|10] [--shared] [--flip]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import nnx

import model_card

C, G = 7, 32  # C: input channels, set from --channels (7: point features; 10: with the head estimate)
PREDICATES = ("target_aim", "target_clear")
ECE_BINS = 15


def load_split(paths: str):
    """`load_dir` of each of the comma-separated directories `paths`, concatenated (a split
    may mix data sets, e.g. boundary and uniform sampling); the meta of each."""
    parts = [load_dir(pathlib.Path(p)) for p in paths.split(",")]
    grids = np.concatenate([q[0] for q in parts]) if len(parts) > 1 else parts[0][0]
    labels = [lab for q in parts for lab in q[1]]
    keep = np.concatenate([q[3] for q in parts])
    return grids, labels, [q[2] for q in parts], keep


def load_dir(path: pathlib.Path):
    """Pillar grids (N, 7, 32, 32), per-sample label dicts and the samples the nets cannot
    judge (no pack top in view) of a `sim dataset` directory after `perception pillars`."""
    labels = [json.loads(line) for line in (path / "labels.jsonl").read_text().splitlines()]
    meta = json.loads((path / "meta.json").read_text())
    grids = np.load(path / "pillars.npy", mmap_mode="r")
    # `perception pillars` writes every channel; a net takes the first C.
    if grids.ndim != 4 or grids.shape[0] != len(labels) or grids.shape[1] < C or grids.shape[2:] != (G, G):
        raise SystemExit(f"{path}/pillars.npy: shape {grids.shape}, expected {(len(labels), f'>={C}', G, G)}")
    grids = np.ascontiguousarray(grids[:, :C])
    skip = set(json.loads((path / "pillars.json").read_text())["no_pack_top"])
    keep = np.array([i not in skip for i in range(len(labels))])
    return grids, labels, meta, keep


def targets(labels, predicate: str):
    """Class index (0 = predicate true) and the auxiliary regression target per sample."""
    if predicate == "target_aim":
        y = np.array([0 if lab["target_aim"] else 1 for lab in labels], np.int32)
        aux = np.array([lab["bolt_in_tool_mm"][:2] for lab in labels], np.float32) / 5.0
    else:
        y = np.array([0 if lab["target_clear"] else 1 for lab in labels], np.int32)
        gaps = [min([o["gap_mm"] for o in lab["obstacles"]], default=10.0) for lab in labels]
        aux = (np.clip(np.array(gaps, np.float32), -10.0, 10.0) / 5.0)[:, None]
    return y, aux


class Head(nnx.Module):
    """A predicate's head on the trunk's features: a 64-unit dense layer, two logits and the
    auxiliary regression (training only)."""

    def __init__(self, features: int, aux_dim: int, rngs: nnx.Rngs):
        self.hidden = nnx.Linear(features, 64, rngs=rngs)
        self.logits = nnx.Linear(64, 2, rngs=rngs)
        self.aux = nnx.Linear(64, aux_dim, rngs=rngs)

    def __call__(self, f):
        h = jax.nn.relu(self.hidden(f))
        return self.logits(h), self.aux(h)


class PredicateNet(nnx.Module):
    """Four 3x3 conv + batch-norm blocks (by default 16-16-32-32 channels, max-pooled after
    the second, third and fourth) on the 32 x 32 pillar grid, then one head per predicate
    (`Head`). With several heads the trunk is shared in training (`--shared`); each exported
    ONNX file holds the trunk and its predicate's head only."""

    def __init__(self, heads: dict, rngs: nnx.Rngs, chans=(16, 16, 32, 32)):
        chans = (C, *chans)
        self.convs = nnx.List([nnx.Conv(chans[i], chans[i + 1], (3, 3), padding="SAME", rngs=rngs) for i in range(4)])
        self.norms = nnx.List([nnx.BatchNorm(chans[i + 1], rngs=rngs) for i in range(4)])
        features = (G // 8) * (G // 8) * chans[-1]
        self.names = tuple(heads)
        self.heads = nnx.List([Head(features, heads[n], rngs) for n in self.names])

    def features(self, grid):
        x = grid.transpose(0, 2, 3, 1)
        for i, (conv, norm) in enumerate(zip(self.convs, self.norms)):
            x = jax.nn.relu(norm(conv(x)))
            if i > 0:
                x = nnx.max_pool(x, window_shape=(2, 2), strides=(2, 2))
        return x.reshape(x.shape[0], -1)

    def __call__(self, grid, predicate=None):
        """grid: (N, 7, 32, 32) -> logits (N, 2), auxiliary (N, aux_dim) of `predicate`
        (default: the first head)."""
        f = self.features(grid)
        return self.heads[self.names.index(predicate) if predicate else 0](f)

    def all_heads(self, grid):
        f = self.features(grid)
        return [h(f) for h in self.heads]


def mirror(x: np.ndarray, aux: dict, rng: np.random.Generator):
    """Mirrors a random half of the batch across the tool's x-z plane (the camera sits on the
    tool's x axis, so the scene mirrored in y is as likely as the scene): rows reversed, the
    mean y offset negated, the cell-position channels kept (the head-distance map is
    mirrored like the points, the head offset and flag are constant); the labels stay, the aim
    auxiliary's y is negated."""
    m = rng.random(len(x)) < 0.5
    if not m.any():
        return x, aux
    x = x.copy()
    f = x[m][:, :, ::-1, :].copy()
    f[:, 4] *= -1.0
    f[:, 5:7] = x[m][:, 5:7]
    x[m] = f
    out = {}
    for k, a in aux.items():
        a = a.copy()
        if k == "target_aim":
            a[m, 1] *= -1.0
        out[k] = a
    return x, out


def batches(n: int, size: int, rng: np.random.Generator):
    order = rng.permutation(n)
    for i in range(0, n - size + 1, size):
        yield order[i : i + size]


def predict_logits(model: PredicateNet, images: np.ndarray, predicate=None, size: int = 500) -> np.ndarray:
    fn = nnx.jit(lambda m, x: m(x, predicate)[0])
    out = [np.asarray(fn(model, jnp.asarray(images[i : i + size]))) for i in range(0, len(images), size)]
    return np.concatenate(out)


def softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def fit_temperature(logits: np.ndarray, y: np.ndarray) -> float:
    """The temperature minimising the validation negative log-likelihood (golden section)."""

    def nll(t: float) -> float:
        p = softmax(logits / t)
        return float(-np.mean(np.log(np.clip(p[np.arange(len(y)), y], 1e-12, 1.0))))

    lo, hi = 0.05, 20.0
    g = (np.sqrt(5) - 1) / 2
    for _ in range(80):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if nll(a) < nll(b):
            hi = b
        else:
            lo = a
    return (lo + hi) / 2


def near_boundary(labels, predicate: str) -> np.ndarray:
    """Samples whose label is decided by a fraction of a pixel (as `perception eval` bands)."""
    if predicate == "target_aim":
        return np.array([abs(lab["offset_mm"] - 1.5) < 0.25 for lab in labels])
    gaps = [min([o["gap_mm"] for o in lab["obstacles"]], default=None) for lab in labels]
    return np.array([g is not None and abs(g) < 1.0 for g in gaps])


def metrics(p_true: np.ndarray, truth: np.ndarray, near: np.ndarray) -> dict:
    """Accuracy, expected calibration error and confusion matrix, as `perception eval` prints."""
    pred = p_true >= 0.5
    conf = np.where(pred, p_true, 1 - p_true)
    correct = pred == truth
    ece = 0.0
    for i in range(ECE_BINS):
        lo, hi = 0.5 + 0.5 * i / ECE_BINS, 0.5 + 0.5 * (i + 1) / ECE_BINS
        m = (conf >= lo) & ((conf < hi) if i < ECE_BINS - 1 else (conf <= hi))
        if m.any():
            ece += m.mean() * abs(correct[m].mean() - conf[m].mean())
    return {
        "n": int(len(truth)),
        "accuracy": float(correct.mean()),
        "ece": float(ece),
        "confusion": {
            "true_positive": int((pred & truth).sum()),
            "false_negative": int((~pred & truth).sum()),
            "false_positive": int((pred & ~truth).sum()),
            "true_negative": int((~pred & ~truth).sum()),
        },
        "near_boundary": {"n": int(near.sum()), "accuracy": float(correct[near].mean()) if near.any() else 1.0},
        "away_from_boundary": {"n": int((~near).sum()), "accuracy": float(correct[~near].mean())},
        "confident_errors": int((~correct & (conf >= 0.9)).sum()),
    }


def train_one(predicates, train, val, epochs, seed, batch, lr=1e-3, flip=False, chans=(16, 16, 32, 32)):
    """One net with a head per predicate in `predicates` (one: a net of its own; several: a
    shared trunk), trained on the sum of the heads' losses."""
    (xtr, ltr, _, ktr), (xva, lva, _, _) = train, val
    ys, auxs = {}, {}
    for p in predicates:
        ys[p], auxs[p] = targets(ltr, p)
        ys[p], auxs[p] = ys[p][ktr], auxs[p][ktr]
    yva = {p: targets(lva, p)[0] for p in predicates}
    xtr = np.asarray(xtr[ktr])
    model = PredicateNet({p: auxs[p].shape[1] for p in predicates}, nnx.Rngs(seed), chans)
    steps = epochs * (len(xtr) // batch)
    schedule = optax.warmup_cosine_decay_schedule(0.0, lr, min(500, steps // 10), steps, 3e-5)
    opt = nnx.Optimizer(model, optax.adamw(schedule, weight_decay=1e-4), wrt=nnx.Param)

    @nnx.jit
    def step(model, opt, x, y, aux):
        def loss_fn(m):
            total = 0.0
            for (logits, a), yy, aa in zip(m.all_heads(x), y, aux):
                ce = optax.softmax_cross_entropy_with_integer_labels(logits, yy).mean()
                total = total + ce + 0.5 * jnp.mean((a - aa) ** 2)
            return total

        loss, grads = nnx.value_and_grad(loss_fn)(model)
        opt.update(model, grads)
        return loss

    rng = np.random.default_rng(seed)
    for epoch in range(epochs):
        t0, losses = time.time(), []
        model.train()
        for idx in batches(len(xtr), batch, rng):
            x, aux = xtr[idx], {p: auxs[p][idx] for p in predicates}
            if flip:
                x, aux = mirror(x, aux, rng)
            losses.append(float(step(model, opt, jnp.asarray(x), [ys[p][idx] for p in predicates],
                                     [aux[p] for p in predicates])))
        model.eval()
        accs = ", ".join(f"{p} {float((predict_logits(model, xva, p).argmax(1) == yva[p]).mean()):.4f}" for p in predicates)
        print(f"{'+'.join(predicates)} epoch {epoch + 1}/{epochs}: loss {np.mean(losses):.4f}, "
              f"val accuracy {accs} ({time.time() - t0:.0f} s)", flush=True)
    return model


def export(model: PredicateNet, predicate: str, temperature: float, path: pathlib.Path, opset: int):
    """The calibrated net as ONNX: input `pillars` (1, 7, 32, 32) f32, output `probs` (1, 2)."""
    from jax2onnx import to_onnx

    inv_t = jnp.float32(1.0 / temperature)

    def calibrated(grid):
        return jax.nn.softmax(model(grid, predicate)[0] * inv_t, axis=-1)

    to_onnx(calibrated, [jax.ShapeDtypeStruct((1, C, G, G), jnp.float32)], opset=opset,
            model_name=path.stem, input_names=["pillars"], output_names=["probs"],
            return_mode="file", output_path=str(path))
    # jax2onnx annotates intermediate values with the JAX (NHWC) shapes of NCHW tensors;
    # drop the annotations, every runtime infers them.
    import onnx

    m = onnx.load(str(path))
    del m.graph.value_info[:]
    onnx.checker.check_model(m)
    onnx.save(m, str(path))


def onnx_probs(path: pathlib.Path, images: np.ndarray) -> np.ndarray:
    import onnxruntime as ort

    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return np.concatenate([sess.run(None, {"pillars": g[None]})[0] for g in images])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--train", required=True, help="data set directory, or several, comma-separated")
    ap.add_argument("--val", required=True, help="as --train")
    ap.add_argument("--test", required=True, help="as --train")
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=1e-3, help="peak learning rate")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--opset", type=int, default=17)
    ap.add_argument("--channels", type=int, default=10, choices=(7, 10),
                    help="input planes of the pillar grid: 7 (points only) or 10 (with the geometry's head estimate)")
    ap.add_argument("--chans", default="16,16,32,32", help="channels of the four conv blocks")
    ap.add_argument("--flip", action="store_true", help="mirror augmentation across the tool's x-z plane")
    ap.add_argument("--shared", action="store_true",
                    help="train one trunk with both predicates' heads (half the time); each ONNX file "
                    "still holds a whole net of its own")
    ap.add_argument("--only", choices=PREDICATES, help="train one predicate only")
    args = ap.parse_args()
    chans = tuple(int(c) for c in args.chans.split(","))
    global C
    C = args.channels

    splits = {name: load_split(getattr(args, name)) for name in ("train", "val", "test")}
    args.out.mkdir(parents=True, exist_ok=True)
    record = args.out / "training.json"
    # A run of one predicate (--only) keeps the other's record.
    old = json.loads(record.read_text()) if record.exists() else {}
    card = {"framework": f"jax {jax.__version__}, flax, optax, jax2onnx", "opset": args.opset,
            "seed": args.seed, "epochs": args.epochs, "batch": args.batch, "lr": args.lr,
            "channels": C, "chans": list(chans), "flip": args.flip, "shared": args.shared, "splits": {},
            "predicates": old.get("predicates", {})}
    for name, (x, _, metas, _) in splits.items():
        card["splits"][name] = {
            "seed": "+".join(str(m["seed"]) for m in metas),
            "sampling": "+".join(m.get("sampling", "boundary") for m in metas),
            "n": int(len(x)),
            "scenario": pathlib.Path(metas[0]["scenario"]).name,
        }

    predicates = (args.only,) if args.only else PREDICATES
    groups = [predicates] if args.shared else [(p,) for p in predicates]
    for group in groups:
        t0 = time.time()
        model = train_one(group, splits["train"], splits["val"], args.epochs, args.seed, args.batch,
                          args.lr, args.flip, chans)
        train_s = time.time() - t0
        trunk = sum(v.size for m in (model.convs, model.norms) for v in jax.tree.leaves(nnx.state(m, nnx.Param)))
        for k, predicate in enumerate(group):
            yva, _ = targets(splits["val"][1], predicate)
            temperature = fit_temperature(predict_logits(model, splits["val"][0], predicate), yva)
            path = args.out / f"{predicate}.onnx"
            export(model, predicate, temperature, path, args.opset)
            xte, lte, _, _ = splits["test"]
            yte, _ = targets(lte, predicate)
            p = onnx_probs(path, xte)
            jax_p = softmax(predict_logits(model, xte, predicate) / temperature)
            head = sum(v.size for v in jax.tree.leaves(nnx.state(model.heads[k], nnx.Param)))
            card["predicates"][predicate] = {
                "temperature": temperature,
                "parameters": int(trunk + head),
                "train_s": round(train_s),
                "onnx_bytes": path.stat().st_size,
                "onnxruntime_vs_jax_max_abs": float(np.abs(p - jax_p).max()),
                "test": metrics(p[:, 0], yte == 0, near_boundary(lte, predicate)),
            }
            print(json.dumps({predicate: card["predicates"][predicate]}, indent=1), flush=True)
    record.write_text(json.dumps(card, indent=1) + "\n")
    model_card.write(record, args.out / "MODEL_CARD.md")


if __name__ == "__main__":
    main()
