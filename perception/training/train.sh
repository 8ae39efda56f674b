#!/usr/bin/env bash
# Trains the neural predicates from scratch and writes perception/models/:
#   1. builds the simulator and makes three data sets with its dataset mode
#      (train seed 1, validation seed 2, test seed 3; other seeds stay fresh for evaluation),
#   2. writes each set's pillar grids (the nets' input) with `perception pillars`,
#   3. trains target_aim and target_clear on CPU, fits each one's temperature on the
#      validation split, exports ONNX (opset 17) and checks onnxruntime against JAX,
#   4. writes perception/models/training.json and MODEL_CARD.md with the test numbers.
# Everything it downloads is in requirements.txt; the data sets go to target/perception-data.
# Environment: TRAIN_N (default 16000), EPOCHS (default 15), SEED (default 0), JOBS (default 2).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
data="$root/target/perception-data"
venv="${VENV:-$here/.venv}"

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet -r "$here/requirements.txt"

cargo build --release -p sim -p perception --manifest-path "$root/Cargo.toml"
sim="$root/target/release/sim"
"$sim" dataset --n "${TRAIN_N:-16000}" --seed 1 --out "$data/train" --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 2 --out "$data/val" --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 3 --out "$data/test" --jobs "${JOBS:-2}"
# The nets' input, built by the same code the process runs per frame.
for split in train val test; do
    "$root/target/release/perception" pillars --data "$data/$split"
done

"$venv/bin/python" "$here/train.py" --train "$data/train" --val "$data/val" --test "$data/test" \
    --out "$root/perception/models" --epochs "${EPOCHS:-15}" --seed "${SEED:-0}"
