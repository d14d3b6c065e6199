#!/usr/bin/env bash
# The helplab wheel's CI: a fresh virtual environment with pinned packages, the wheel installed
# with the README's command (`pip install ./crates/py`), then its pytest suite (each test with a
# time limit, pyproject.toml). The parity tests compare against the `helplab` binary, built here
# (a no-op after `cargo test --release`). Then a wheel is built for each pinned Python version and
# checked to install and import in a fresh environment of that version.
set -euo pipefail
cd "$(dirname "$0")/../.."
# The Python versions the wheel is built and tested for (requires-python in pyproject.toml);
# each must be installed here. This machine and CI have 3.11 only.
PINNED_PYTHONS=(3.11)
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

for version in "${PINNED_PYTHONS[@]}"; do
  python="$(command -v "python$version" || true)"
  if [ -z "$python" ]; then
    echo "python$version is pinned in crates/py/ci.sh but not installed" >&2
    exit 1
  fi
  tag="cp${version/./}"
  out="target/wheels/ci-$tag"
  rm -rf "$out" "target/py-venv-$tag"
  "$python" -m venv "target/py-venv-$tag"
  "target/py-venv-$tag/bin/pip" install -q "maturin==$(sed -n 's/^maturin==//p' crates/py/requirements-ci.txt)"
  "target/py-venv-$tag/bin/maturin" build -q --release -m crates/py/Cargo.toml -i "$python" -o "$out"
  wheel="$(ls "$out"/helplab-*-"$tag"-"$tag"-*.whl)"
  "target/py-venv-$tag/bin/pip" install -q "$wheel"
  "target/py-venv-$tag/bin/python" -c "import helplab, gymnasium; env = gymnasium.make('helplab/Taxi-v4'); env.reset(seed=0); print('$tag wheel:', '$(basename "$wheel")', 'imports helplab', helplab.__version__)"
done
