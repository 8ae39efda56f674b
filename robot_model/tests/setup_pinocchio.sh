#!/usr/bin/env bash
# Installs Pinocchio (PyPI package `pin`, about 10 MB plus numpy and its cmeel libraries) into
# .venv-pin/ beside Cargo.toml, for tests/pinocchio.rs. Nothing else needs it.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv-pin
.venv-pin/bin/pip install --quiet pin==4.1.0
.venv-pin/bin/python -c 'import pinocchio; print("pinocchio", pinocchio.__version__)'
echo "now: PINOCCHIO_PYTHON=$PWD/.venv-pin/bin/python cargo test --release -p robot_model --test pinocchio"
