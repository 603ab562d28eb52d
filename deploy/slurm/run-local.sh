#!/bin/bash
# Run the Slurm job scripts without Slurm: study.sbatch once per array index K = 1..N with
# the variables Slurm would set (SLURM_ARRAY_TASK_ID=K, SLURM_ARRAY_TASK_COUNT=N, …), then
# merge.sbatch, exactly as submit.sh's jobs would run them (the same command lines), one
# after the other on this machine. For trying a study's sharding, and for tests/schedulers.rs.
#
#   STUDY=model-specs/studies/terminal_velocity.toml OUT=/tmp/out \
#     ROLLGEN=target/release/rollgen N=3 deploy/slurm/run-local.sh
#
# ORDER=reverse runs the shards N..1 (a shard depends on no other). Exits non-zero as soon as
# a shard or the merge fails.
set -euo pipefail

die() { echo "run-local.sh: $*" >&2; exit 2; }

[[ -n "${STUDY:-}" ]] || die "set STUDY to the study file (TOML)"
[[ -n "${OUT:-}" ]] || die "set OUT to the output folder"
ROLLGEN="${ROLLGEN:-$(command -v rollgen || true)}"
[[ -n "$ROLLGEN" ]] || die "rollgen is not on PATH: set ROLLGEN to the binary's path"
N="${N:-4}"
[[ "$N" =~ ^[1-9][0-9]*$ ]] || die "N=$N: the number of shards must be a positive integer"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$OUT/logs"

if [[ "${ORDER:-}" == reverse ]]; then
  mapfile -t order < <(seq "$N" -1 1)
else
  mapfile -t order < <(seq 1 "$N")
fi
job=$$
for k in "${order[@]}"; do
  echo "run-local.sh: study.sbatch as array task $k of $N"
  # Only what Slurm sets: STUDY, OUT and ROLLGEN come from the caller's environment, as with
  # sbatch --export=ALL. N is not passed: the script takes the count from the array.
  if ! env -u N SLURM_JOB_ID="$job$k" SLURM_ARRAY_JOB_ID="$job" SLURM_ARRAY_TASK_ID="$k" \
    SLURM_ARRAY_TASK_COUNT="$N" SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX="$N" \
    SLURM_CPUS_PER_TASK="${CPUS:-1}" STUDY="$STUDY" OUT="$OUT" ROLLGEN="$ROLLGEN" \
    bash "$here/study.sbatch" >"$OUT/logs/study_${job}_$k.out" 2>&1; then
    cat "$OUT/logs/study_${job}_$k.out" >&2
    die "array task $k failed (log above: $OUT/logs/study_${job}_$k.out)"
  fi
done
echo "run-local.sh: merge.sbatch"
if ! env SLURM_JOB_ID="$job" STUDY="$STUDY" OUT="$OUT" ROLLGEN="$ROLLGEN" N="$N" \
  bash "$here/merge.sbatch" >"$OUT/logs/merge_$job.out" 2>&1; then
  cat "$OUT/logs/merge_$job.out" >&2
  die "the merge failed (log above: $OUT/logs/merge_$job.out)"
fi
echo "run-local.sh: merged into $OUT/merged"
