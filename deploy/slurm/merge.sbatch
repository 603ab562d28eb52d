#!/bin/bash
# The merge of a sharded rollgen study, after every shard succeeded:
#   sbatch --dependency=afterok:STUDY_JOB_ID merge.sbatch   (submit.sh does this)
# runs  rollgen study-merge "$OUT/shard_1" … "$OUT/shard_N" --out "$OUT/merged".
# The shards are listed in numeric order (a shell glob would sort shard_10 before shard_2);
# study-merge checks the manifests and does not depend on the order.
#SBATCH --job-name=rollgen-merge
#SBATCH --time=00:30:00
#SBATCH --cpus-per-task=1
#SBATCH --output=rollgen-merge_%j.out
set -euo pipefail

die() { echo "merge.sbatch: $*" >&2; exit 2; }

[[ -n "${OUT:-}" ]] || die "set OUT to the output folder of the study, the one holding shard_1 … shard_N"
ROLLGEN="${ROLLGEN:-rollgen}"
command -v "$ROLLGEN" >/dev/null || die "ROLLGEN=$ROLLGEN: not an executable (give the binary's path)"
[[ -d "$OUT" ]] || die "OUT=$OUT: no such folder"

# The shard numbers present, in numeric order.
found=()
for d in "$OUT"/shard_*; do
  [[ -d "$d" ]] || continue
  k="${d##*/shard_}"
  [[ "$k" =~ ^[1-9][0-9]*$ ]] || die "$d: not a shard folder (shard_K, K = 1, 2, …)"
  found+=("$k")
done
(( ${#found[@]} > 0 )) || die "no shard folders $OUT/shard_K"
mapfile -t found < <(printf '%s\n' "${found[@]}" | sort -n)
SHARDS="${N:-${found[-1]}}" # without N: up to the highest shard found
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || die "N=$SHARDS: the number of shards must be a positive integer"

shards=()
for ((k = 1; k <= SHARDS; k++)); do
  [[ -d "$OUT/shard_$k" ]] || die "$OUT/shard_$k is missing (shard $k of $SHARDS did not run or failed; found: ${found[*]})"
  shards+=("$OUT/shard_$k")
done
(( ${found[-1]} <= SHARDS )) || die "$OUT/shard_${found[-1]} is beyond N=$SHARDS (left from another run? remove it or set N)"

echo "rollgen study-merge of ${#shards[@]} shards into $OUT/merged"
exec "$ROLLGEN" study-merge "${shards[@]}" --out "$OUT/merged"
