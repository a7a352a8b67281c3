#!/bin/bash
# Runs an experiment as a Slurm job array: one shard per array task, then a merge.
#
#   sbatch --array=0-7 experiments/compare/slurm_array.sh experiments/compare/example.yaml out/cmp
#   # when every task has finished (or: sbatch --dependency=afterok:<array job id> ...):
#   MERGE=1 sbatch experiments/compare/slurm_array.sh experiments/compare/example.yaml out/cmp
#
# Task I writes OUT/shard-I with `stereoloop compare EXPERIMENT --shard I/N`, N being the array's
# size (SLURM_ARRAY_TASK_COUNT; the array must be 0-based: --array=0-(N-1)). A rerun of a task
# resumes its shard. The merge combines OUT/shard-* into OUT (results.jsonl, summary.md,
# summary.csv, plots), the same files an unsharded run writes.
#SBATCH --job-name=stereoloop-compare
#SBATCH --cpus-per-task=4
#SBATCH --time=04:00:00
#SBATCH --output=stereoloop-compare-%A_%a.log
set -euo pipefail

EXPERIMENT=${1:?usage: slurm_array.sh EXPERIMENT.yaml OUT_DIR}
OUT=${2:?usage: slurm_array.sh EXPERIMENT.yaml OUT_DIR}
STEREOLOOP=${STEREOLOOP:-stereoloop}

if [[ "${MERGE:-0}" == "1" ]]; then
  exec "$STEREOLOOP" compare --merge "$OUT"/shard-* --out "$OUT"
fi

: "${SLURM_ARRAY_TASK_ID:?run with sbatch --array=0-(N-1), or set MERGE=1 to merge}"
N=${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is not set (Slurm >= 17.11 sets it)}
exec "$STEREOLOOP" compare "$EXPERIMENT" --shard "$SLURM_ARRAY_TASK_ID/$N" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT/shard-$SLURM_ARRAY_TASK_ID" --no-plot --quiet
