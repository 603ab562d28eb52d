#!/bin/bash
# One shard of a rollgen study, as a task of a Slurm array job: task K of N runs
#   rollgen study "$STUDY" --shard K/N --out "$OUT/shard_K"
# Submit it with submit.sh (which also submits merge.sbatch after it), or by hand:
#   STUDY=/abs/model-specs/studies/radius_ratio.toml OUT=/shared/out ROLLGEN=/abs/rollgen \
#     sbatch --array=1-4 study.sbatch
# The --array below is only a default: the command line's --array (submit.sh's -a 1-$N) wins.
# STUDY, OUT and ROLLGEN must be readable (OUT writable) at the same paths on every node.
#SBATCH --job-name=rollgen-study
#SBATCH --array=1-4
#SBATCH --time=01:00:00
#SBATCH --cpus-per-task=2
#SBATCH --output=rollgen-study_%A_%a.out
set -euo pipefail

die() { echo "study.sbatch: $*" >&2; exit 2; }

[[ -n "${STUDY:-}" ]] || die "set STUDY to the study file (TOML), e.g. STUDY=\$PWD/model-specs/studies/radius_ratio.toml"
[[ -n "${OUT:-}" ]] || die "set OUT to the output folder on a shared filesystem (the shards go to \$OUT/shard_K)"
ROLLGEN="${ROLLGEN:-rollgen}"
[[ -n "${SLURM_ARRAY_TASK_ID:-}" && -n "${SLURM_ARRAY_TASK_COUNT:-}" ]] \
  || die "not a Slurm array task (no SLURM_ARRAY_TASK_ID): submit with sbatch --array=1-N (submit.sh does)"

# The number of shards: N when given (needed to re-run some shards alone, e.g. --array=3 with
# N=4), else the array's size, which is the shard count only for the whole array 1-N.
if [[ -n "${N:-}" ]]; then
  SHARDS="$N"
elif [[ "${SLURM_ARRAY_TASK_MIN:-1}" == 1 && "${SLURM_ARRAY_TASK_MAX:-$SLURM_ARRAY_TASK_COUNT}" == "$SLURM_ARRAY_TASK_COUNT" ]]; then
  SHARDS="$SLURM_ARRAY_TASK_COUNT"
else
  die "the array is not 1-N (min ${SLURM_ARRAY_TASK_MIN:-?}, max ${SLURM_ARRAY_TASK_MAX:-?}, count $SLURM_ARRAY_TASK_COUNT): set N to the number of shards"
fi
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || die "N=$SHARDS: the number of shards must be a positive integer"
K="$SLURM_ARRAY_TASK_ID"
if ! [[ "$K" =~ ^[1-9][0-9]*$ ]] || (( K > SHARDS )); then
  die "array index $K: shards are numbered 1..$SHARDS (use --array=1-$SHARDS)"
fi
[[ -r "$STUDY" ]] || die "STUDY=$STUDY: no such readable file on $(hostname)"
command -v "$ROLLGEN" >/dev/null || die "ROLLGEN=$ROLLGEN: not an executable (give the binary's path)"

# rayon would use every core of the node: keep to the cores Slurm gave this task.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
echo "rollgen study $STUDY shard $K/$SHARDS on $(hostname) with $RAYON_NUM_THREADS threads"
exec "$ROLLGEN" study "$STUDY" --shard "$K/$SHARDS" --out "$OUT/shard_$K"
