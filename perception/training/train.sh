#!/usr/bin/env bash
# Trains the neural predicates from scratch and writes perception/models/:
#   1. builds the simulator and makes the data sets with its dataset mode, each split half
#      boundary-heavy, half uniform sampling (train seeds 1 and 4, validation 2 and 5, test 3
#      and 6; other seeds stay fresh for evaluation),
#   2. writes each set's pillar grids (the nets' input) with `perception pillars`,
#   3. trains target_aim and target_clear on CPU (one shared trunk, a head each, mirror
#      augmentation, the grid with the geometry's head estimate), fits each one's temperature on the
#      validation split, exports ONNX (opset 17) and checks onnxruntime against JAX,
#   4. writes perception/models/training.json and MODEL_CARD.md with the test numbers.
# Everything it downloads is in requirements.txt; the data sets go to target/perception-data.
# Environment: TRAIN_N (default 32000 per sampling), EPOCHS (default 12), SEED (default 0), JOBS (default 2).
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
# Boundary-heavy sets teach the decision near the thresholds; uniform ones the situations
# as they come (offsets to 10 mm, obstacles anywhere, heads hidden under blocks).
"$sim" dataset --n "${TRAIN_N:-32000}" --seed 1 --out "$data/train" --jobs "${JOBS:-2}"
"$sim" dataset --n "${TRAIN_N:-32000}" --seed 4 --out "$data/train_u" --sampling uniform --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 2 --out "$data/val" --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 5 --out "$data/val_u" --sampling uniform --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 3 --out "$data/test" --jobs "${JOBS:-2}"
"$sim" dataset --n 2000 --seed 6 --out "$data/test_u" --sampling uniform --jobs "${JOBS:-2}"
# The nets' input, built by the same code the process runs per frame.
for split in train train_u val val_u test test_u; do
    "$root/target/release/perception" pillars --data "$data/$split"
done

"$venv/bin/python" "$here/train.py" --train "$data/train,$data/train_u" --val "$data/val,$data/val_u" \
    --test "$data/test_u" --out "$root/perception/models" --epochs "${EPOCHS:-12}" --lr 2e-3 \
    --shared --flip --channels 10 --seed "${SEED:-0}"
