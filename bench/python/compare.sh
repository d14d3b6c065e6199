#!/usr/bin/env bash
# The helplab wheel against Gymnasium and scikit-learn, measured in one run (a few minutes):
#   * a Taxi step from Python: helplab/Taxi-v4 against Gymnasium's Taxi, and the vectorised form;
#   * a GMM fit on N = 200,000, D = 4, K = 8 against scikit-learn;
#   * the Python call's overhead against the same fit by `helplab gmm fit`.
# Uses the virtualenv of crates/py/ci.sh (made here if missing). Usage: bench/python/compare.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="target/py-venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  PIP_CONSTRAINT="$PWD/crates/py/requirements-ci.txt" "$venv/bin/pip" install -q -r crates/py/requirements-ci.txt
fi
cargo build --release -q -p helplab
bin="${CARGO_TARGET_DIR:-target}/release/helplab"
PIP_CONSTRAINT="$PWD/crates/py/requirements-ci.txt" "$venv/bin/pip" install -q ./crates/py
# OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE work around old OpenBLAS builds on some processors and slow
# a current numpy down: unset them for this run only, so scikit-learn runs at its normal speed.
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$venv/bin/python" bench/python/compare.py --helplab "$bin" "$@"
