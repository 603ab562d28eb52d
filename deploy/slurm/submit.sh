#!/bin/bash
# Submit a sharded rollgen study to Slurm: an array job of N shards (study.sbatch), then the
# merge (merge.sbatch) with --dependency=afterok on it. Prints both job ids.
#
#   STUDY=model-specs/studies/radius_ratio.toml OUT=/shared/rollgen-out \
#     ROLLGEN=/shared/bin/rollgen N=4 deploy/slurm/submit.sh [EXTRA SBATCH OPTIONS...]
#
# STUDY (required): the study file. OUT (required): the output folder, on a filesystem every
# node sees. ROLLGEN: the binary (default: rollgen on PATH). N: the number of shards (default
# 4). CPUS: cores per shard (default 2). TIME: each shard's time limit (default 01:00:00).
# Extra arguments go to both sbatch calls (e.g. --partition=short --account=me).
set -euo pipefail

die() { echo "submit.sh: $*" >&2; exit 2; }

[[ -n "${STUDY:-}" ]] || die "set STUDY to the study file (TOML), e.g. STUDY=model-specs/studies/radius_ratio.toml"
[[ -n "${OUT:-}" ]] || die "set OUT to the output folder on a shared filesystem, e.g. OUT=\$HOME/rollgen-out"
ROLLGEN="${ROLLGEN:-$(command -v rollgen || true)}"
[[ -n "$ROLLGEN" ]] || die "rollgen is not on PATH: set ROLLGEN to the binary's path"
N="${N:-4}"
CPUS="${CPUS:-2}"
TIME="${TIME:-01:00:00}"
[[ "$N" =~ ^[1-9][0-9]*$ ]] || die "N=$N: the number of shards must be a positive integer"
[[ "$CPUS" =~ ^[1-9][0-9]*$ ]] || die "CPUS=$CPUS: the cores per shard must be a positive integer"
[[ -f "$STUDY" && -r "$STUDY" ]] || die "STUDY=$STUDY: no such readable file"
[[ -x "$ROLLGEN" && ! -d "$ROLLGEN" ]] || die "ROLLGEN=$ROLLGEN: not an executable file"
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm login node"
[[ ! -e "$OUT/merged" ]] || echo "submit.sh: $OUT/merged exists; the merge writes over rollgen's own files there" >&2

# Absolute paths: the jobs run on other nodes, perhaps from another directory.
STUDY="$(realpath "$STUDY")"
ROLLGEN="$(realpath "$ROLLGEN")"
mkdir -p "$OUT/logs"
OUT="$(realpath "$OUT")"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export STUDY OUT ROLLGEN N

study_job="$(sbatch --parsable --export=ALL --array="1-$N" --cpus-per-task="$CPUS" --time="$TIME" \
  --output="$OUT/logs/study_%A_%a.out" "$@" "$here/study.sbatch")"
study_job="${study_job%%;*}" # --parsable prints "id" or "id;cluster"
merge_job="$(sbatch --parsable --export=ALL --dependency="afterok:$study_job" --kill-on-invalid-dep=yes \
  --output="$OUT/logs/merge_%j.out" "$@" "$here/merge.sbatch")"
merge_job="${merge_job%%;*}"
echo "study array job $study_job (shards 1-$N), merge job $merge_job -> $OUT/merged"
