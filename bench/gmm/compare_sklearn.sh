#!/usr/bin/env bash
# Compares help-lfd's GMM with scikit-learn's GaussianMixture, single thread each, on the same
# data (N = 200,000, D = 4, K = 8 by default), two ways:
#  1. per EM iteration, from identical initial parameters (ITERS iterations, default 10);
#  2. end to end, each timed as a whole process: `helplab gmm fit DATA.csv --k K --max-iter 50
#     --tol 0 --restarts 1` against a Python process that reads the same CSV with numpy and fits
#     GaussianMixture(init_params="kmeans", max_iter=50, tol=0): reading the CSV, k-means and
#     50 EM iterations. Best of E2E_REPS (default 3) runs each, alternating the two tools.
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
cargo build --quiet --release -p helplab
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

# End to end, each as a whole process.
"$PY" bench/gmm/sklearn_em.py csv "$TMP/data.f64" "$TMP/data.csv" "$D"
E2E_ITERS=50; E2E_REPS=${E2E_REPS:-3}
best() { "$PY" -c "import sys; print(min(float(v) for v in sys.argv[1:]))" "$@"; }
SK_TIMES=(); RS_TIMES=()
for _ in $(seq "$E2E_REPS"); do
  t0=$(date +%s.%N); "$PY" bench/gmm/sklearn_em.py end-to-end "$TMP/data.csv" "$K" "$E2E_ITERS" >"$TMP/sk.json"; t1=$(date +%s.%N)
  SK_TIMES+=("$(echo "$t1 - $t0" | bc -l)")
  t0=$(date +%s.%N); target/release/helplab gmm fit "$TMP/data.csv" --k "$K" --max-iter "$E2E_ITERS" --tol 0 \
      --restarts 1 --json >"$TMP/rs.json"; t1=$(date +%s.%N)
  RS_TIMES+=("$(echo "$t1 - $t0" | bc -l)")
done
SK_E2E=$(best "${SK_TIMES[@]}"); RS_E2E=$(best "${RS_TIMES[@]}")
"$PY" - "$SK_E2E" "$RS_E2E" "$TMP/sk.json" "$TMP/rs.json" "$E2E_ITERS" "$E2E_REPS" <<'PYEOF'
import json, sys
sk_s, rs_s = float(sys.argv[1]), float(sys.argv[2])
sk = json.load(open(sys.argv[3])); rs = json.load(open(sys.argv[4]))
rs_ll = rs.get("fit", {}).get("log_likelihood", rs.get("log_likelihood"))
print(f"end to end (read the CSV, k-means, {sys.argv[5]} EM iterations; whole process, best of {sys.argv[6]}):")
print(f"scikit-learn: {sk_s:7.2f} s  mean log-likelihood {sk['mean_log_likelihood']:.6f}")
print(f"helplab     : {rs_s:7.2f} s  mean log-likelihood {rs_ll}")
print(f"end-to-end speed-up (scikit-learn / helplab): {sk_s/rs_s:.1f}x")
PYEOF
