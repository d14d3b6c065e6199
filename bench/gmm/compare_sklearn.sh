#!/usr/bin/env bash
# Compares one EM iteration of help-lfd with scikit-learn's GaussianMixture, single thread
# each, from identical data and initial parameters (N = 200,000, D = 4, K = 8 by default).
# Creates bench/.venv (gitignored) with numpy and scikit-learn on first use.
# Usage: bench/gmm/compare_sklearn.sh [N] [D] [K] [ITERS]
set -euo pipefail
cd "$(dirname "$0")/../.."
N=${1:-200000}; D=${2:-4}; K=${3:-8}; ITERS=${4:-10}
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 VECLIB_MAXIMUM_THREADS=1 NUMEXPR_NUM_THREADS=1

if [ ! -x bench/.venv/bin/python ]; then
  python3 -m venv bench/.venv
fi
# The venv may be shared with other benchmarks: install what this one needs if missing.
if ! bench/.venv/bin/python -c "import numpy, sklearn" 2>/dev/null; then
  bench/.venv/bin/pip install --quiet numpy scikit-learn
fi
PY=bench/.venv/bin/python

TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$PY" bench/gmm/sklearn_em.py prepare "$TMP/data.f64" "$TMP/init.json" "$N" "$D" "$K" 7
cargo build --quiet --release -p help-lfd --example em_timing
SK=$("$PY" bench/gmm/sklearn_em.py time "$TMP/data.f64" "$TMP/init.json" "$D" "$ITERS")
RS=$(target/release/examples/em_timing "$TMP/data.f64" "$D" "$TMP/init.json" "$ITERS")
"$PY" - "$SK" "$RS" "$N" "$D" "$K" "$ITERS" <<'PYEOF'
import json, sys
sk, rs = json.loads(sys.argv[1]), json.loads(sys.argv[2])
n, d, k, iters = sys.argv[3:7]
print(f"EM on N={n}, D={d}, K={k}, {iters} iterations from the same start, one thread each")
print(f"scikit-learn {sk['sklearn_version']}: {sk['seconds_per_iter']*1e3:9.2f} ms/iter  mean log-likelihood {sk['mean_log_likelihood']:.10f}")
print(f"help-lfd          : {rs['seconds_per_iter']*1e3:9.2f} ms/iter  mean log-likelihood {rs['mean_log_likelihood']:.10f}"
      f"  (bare em_step: {rs['em_step_seconds_per_iter']*1e3:.2f} ms/iter)")
print(f"speed-up (scikit-learn / help-lfd): {sk['seconds_per_iter']/rs['seconds_per_iter']:.1f}x")
print(f"log-likelihood difference: {abs(sk['mean_log_likelihood']-rs['mean_log_likelihood']):.2e}")
PYEOF
