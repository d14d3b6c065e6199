#!/usr/bin/env bash
# Compare HELP's Taxi with Gymnasium Taxi-v3 and numpy, measured in the same run (DESIGN section 9).
#
# Creates a virtual environment at bench/.venv if missing, installs gymnasium and numpy there,
# builds and runs crates/lab/examples/taxi_speed.rs (our steps/s and value-iteration s/sweep, and
# the Taxi table as JSON), then runs bench/taxi/gym_taxi.py single-threaded on the same table and
# prints the ratios. Works from any directory.
#
# Knobs (environment variables): TAXI_RUST_STEPS (default 10000000), TAXI_GYM_STEPS (300000),
# TAXI_SWEEPS (1000), TAXI_REPS (5 for Rust, 3 for Python: TAXI_PY_REPS), PYTHON (python3).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"

rust_steps="${TAXI_RUST_STEPS:-10000000}"
gym_steps="${TAXI_GYM_STEPS:-300000}"
sweeps="${TAXI_SWEEPS:-1000}"
rust_reps="${TAXI_REPS:-5}"
py_reps="${TAXI_PY_REPS:-3}"
python="${PYTHON:-python3}"
venv="$root/bench/.venv"

say() { printf '== %s\n' "$*" >&2; }
die() { printf 'compare_gymnasium.sh: %s\n' "$*" >&2; exit 1; }

command -v cargo >/dev/null || die "cargo not found; install Rust (rustup) first"
if [[ ! -x "$venv/bin/python" ]]; then
    command -v "$python" >/dev/null || die "$python not found; install Python 3.9+ or set PYTHON=/path/to/python3"
    say "creating the virtual environment $venv"
    "$python" -m venv "$venv" || die "could not create $venv (on Debian: apt-get install python3-venv)"
fi
# Gymnasium 1.3 renamed Taxi-v3 to Taxi-v4 (only its optional rainy/fickle modes changed), so
# pin below 1.3 to time the Taxi-v3 the issue names; gym_taxi.py falls back to Taxi-v4 if need be.
if ! "$venv/bin/python" -c 'import numpy, gymnasium; assert "Taxi-v3" in gymnasium.registry' 2>/dev/null; then
    say "installing gymnasium (<1.3, which still has Taxi-v3) and numpy into $venv"
    "$venv/bin/python" -m pip install --quiet "gymnasium>=1.0,<1.3" numpy \
        || die "pip could not install gymnasium and numpy into $venv"
fi

say "building the taxi_speed example (release)"
cargo build --quiet --release -p helplab --example taxi_speed || die "cargo build failed"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

say "timing our Taxi ($rust_steps steps, $sweeps value-iteration sweeps, best of $rust_reps)"
cargo run --quiet --release -p helplab --example taxi_speed -- "$work/taxi.json" \
    --steps "$rust_steps" --sweeps "$sweeps" --reps "$rust_reps" >"$work/ours.json" \
    || die "the taxi_speed example failed"

say "timing Gymnasium Taxi-v3 ($gym_steps steps, wrapped and unwrapped) and numpy ($sweeps sweeps), one thread"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 NUMEXPR_NUM_THREADS=1 VECLIB_MAXIMUM_THREADS=1
"$venv/bin/python" "$here/gym_taxi.py" --table "$work/taxi.json" --ours "$work/ours.json" \
    --steps "$gym_steps" --reps "$py_reps" || die "gym_taxi.py failed"
