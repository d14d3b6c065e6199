#!/usr/bin/env bash
# A Slurm job array that runs `helplab reproduce` in shards: task I of N runs every N-th
# (experiment, arm, seed) job, starting with job I, and writes OUT/part-I/shards/reproduce-I-of-N.json.
# Submit it with submit.sh, which also queues the merge. Change --array to change N.
#SBATCH --job-name=helplab-reproduce
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=helplab-%A_%a.log
set -euo pipefail

helplab="${HELPLAB:-helplab}"
out="${HELPLAB_OUT:?set HELPLAB_OUT to a folder every node can write}"
n="${SLURM_ARRAY_TASK_COUNT:?not inside a Slurm job array}"
i="${SLURM_ARRAY_TASK_ID:?not inside a Slurm job array}"

# Extra arguments (for example --quick or --seeds 20) go to every shard alike: shards of one
# run must agree, and `helplab merge` refuses ones that do not.
"$helplab" reproduce --shard "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-0}" --out "$out/part-$i" --quiet "$@"
