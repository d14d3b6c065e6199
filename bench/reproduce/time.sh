#!/usr/bin/env bash
# Times `helplab reproduce` (the README's main job, `--seeds auto`) RUNS times on this machine and
# prints each run's wall time with the load average before it, the range, and whether the runs
# wrote the same results and claims, but for each result's wall clock (they must: the same command
# gives the same seeds).
#
# Usage: bench/reproduce/time.sh [RUNS]   (default 3; builds the release binary first)
# With KEEP=DIR the last run's outputs are copied to DIR (e.g. for bench/readme/results.py).
# The issue-20 budget is 180 s a run on the 2-core machine; a loaded host can take twice as long,
# so read the load averages beside the times.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs="${1:-3}"
case "$runs" in '' | *[!0-9]* | 0) echo "RUNS must be a positive integer, got '$runs'" >&2; exit 2 ;; esac

cargo build --release -q -p helplab
bin=target/release/helplab
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

times=()
for i in $(seq 1 "$runs"); do
  load="$(cut -d' ' -f1-3 /proc/loadavg)"
  start="$(date +%s%N)"
  "$bin" reproduce --quiet --out "$work/run$i" >/dev/null
  end="$(date +%s%N)"
  t="$(awk -v ns="$((end - start))" 'BEGIN { printf "%.1f", ns / 1e9 }')"
  times+=("$t")
  printf 'run %d: %6.1f s   (load average before: %s)   %s\n' "$i" "$t" "$load" \
    "$(grep -o '^\*\*[0-9]* claims:[^*]*' "$work/run$i/report.md" | tr -d '*')"
done

sorted="$(printf '%s\n' "${times[@]}" | sort -n)"
printf 'range: %.1f - %.1f s over %d runs (budget 180 s)\n' "$(head -1 <<<"$sorted")" "$(tail -1 <<<"$sorted")" "$runs"

# Every file of results/ and claims.json must be the same, but for the wall clock each result holds.
same="$(python3 - "$work" "$runs" <<'PY'
import json, sys
from pathlib import Path

def load(path):
    data = json.loads(path.read_text())
    if isinstance(data, dict):
        data.pop("elapsed_seconds", None)
    return data

work, runs = Path(sys.argv[1]), int(sys.argv[2])
first = sorted(p.relative_to(work / "run1") for p in (work / "run1").rglob("*.json"))
same = True
for i in range(2, runs + 1):
    other = sorted(p.relative_to(work / f"run{i}") for p in (work / f"run{i}").rglob("*.json"))
    if other != first or any(load(work / "run1" / f) != load(work / f"run{i}" / f) for f in first):
        same = False
print("yes" if same else "no")
PY
)"
echo "results/*.json and claims.json identical across runs (but for elapsed_seconds): $same"
if [ -n "${KEEP:-}" ]; then
  rm -rf "$KEEP" && cp -r "$work/run$runs" "$KEEP" && echo "kept run $runs in $KEEP"
fi
[ "$same" = yes ]
