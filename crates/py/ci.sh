#!/usr/bin/env bash
# The helplab wheel's CI: a fresh virtual environment with pinned packages, the wheel installed
# with the README's command (`pip install ./crates/py`), then its pytest suite. The parity tests
# compare against the `helplab` binary, built here (a no-op after `cargo test --release`).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="target/py-venv"
rm -rf "$venv"
python3 -m venv "$venv"
export PIP_DISABLE_PIP_VERSION_CHECK=1
# The constraints also pin maturin inside pip's isolated build environment.
export PIP_CONSTRAINT="$PWD/crates/py/requirements-ci.txt"
"$venv/bin/pip" install -q -r crates/py/requirements-ci.txt
cargo build --release -q -p helplab
"$venv/bin/pip" install -q ./crates/py
HELPLAB_BIN="$PWD/target/release/helplab" "$venv/bin/python" -m pytest -q -p no:cacheprovider crates/py/tests
