#!/usr/bin/env bash
# Queues the sharded reproduction and, once every shard has finished, the merge into one report.
# Usage: HELPLAB_OUT=/shared/help-run deploy/slurm/submit.sh [reproduce options...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${HELPLAB_OUT:?set HELPLAB_OUT to a folder every node can write}"
helplab="${HELPLAB:-helplab}"
mkdir -p "$out"
array=$(sbatch --parsable --export=ALL,HELPLAB_OUT="$out",HELPLAB="$helplab" "$here/reproduce-array.sbatch" "$@")
merge=$(sbatch --parsable --dependency=afterok:"$array" --job-name=helplab-merge --output="$out/merge.log" \
  --wrap "$helplab merge $out/part-* --out $out/report")
echo "queued shards as job $array and the merge as job $merge; the report will be $out/report/report.md"
