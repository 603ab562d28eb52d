#!/bin/bash
# End-to-end test on a real, throwaway Slurm cluster on this machine: starts munged,
# slurmctld and slurmd (one node, localhost, private ports and folders under a temporary
# directory), submits study.sbatch as an array job and merge.sbatch after it with submit.sh,
# waits for both, and compares the merged outputs byte for byte with an unsharded
# `rollgen study`. Needs Debian's slurm-wlm (slurmctld, slurmd, sbatch) and munge:
#   apt-get install -y slurm-wlm
#   ROLLGEN=target/release/rollgen deploy/slurm/test-local.sh [STUDY] [N]
# Defaults: STUDY=model-specs/studies/terminal_velocity.toml (3 cases), N=2. Stops the
# daemons it started (by their pids) when it ends, however it ends. Exit 0: identical;
# 1: a failure; 77: Slurm cannot run on this machine (its daemons do not start), skipped.
set -euo pipefail

die() { echo "test-local.sh: $*" >&2; exit 1; }
# The machine cannot run a Slurm here (daemons that do not start): exit 77, "skipped", so a
# caller can tell it from a failed test (exit 1: a job failed or the outputs differ).
skip() { echo "test-local.sh: SKIPPED: $*" >&2; exit 77; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
STUDY="$(realpath "${1:-$repo/model-specs/studies/terminal_velocity.toml}")"
N="${2:-2}"
ROLLGEN="$(realpath "${ROLLGEN:-$repo/target/release/rollgen}")"
[[ -x "$ROLLGEN" ]] || die "ROLLGEN=$ROLLGEN: build it first (cargo build --release) or set ROLLGEN"
for t in munged slurmctld slurmd sbatch scontrol; do
  command -v "$t" >/dev/null || die "$t not found: apt-get install -y slurm-wlm (it brings munge)"
done

work="$(mktemp -d "${TMPDIR:-/tmp}/rollgen-slurm.XXXXXX")"
pids=()
cleanup() {
  local p _
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  # The daemons write their state as they stop: wait for them (5 s at most) before removing
  # it, and never let the clean-up decide the test's result.
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
  done
  rm -rf "$work" 2>/dev/null || true
}
trap cleanup EXIT
mkdir -p "$work"/{state,spool,log,munge,out}
chmod 755 "$work" "$work/munge" # munged wants its socket folder reachable by all

# munge: a fresh key and a private socket.
head -c 1024 /dev/urandom >"$work/munge/munge.key"
chmod 600 "$work/munge/munge.key"
munged --socket="$work/munge/sock" --key-file="$work/munge/munge.key" \
  --log-file="$work/log/munged.log" --pid-file="$work/munge/pid" --seed-file="$work/munge/seed" \
  || skip "munged did not start: $(tail -n 3 "$work/log/munged.log" 2>/dev/null)"
pids+=("$(cat "$work/munge/pid")")

# Two free ports near 16817 (Slurm's own are 6817, 6818).
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=16817
while ! port_free "$ctld_port" || ! port_free "$((ctld_port + 1))"; do ctld_port=$((ctld_port + 2)); done
node="$(hostname -s)"
me="$(id -un)"
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=rollgen-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
AuthType=auth/munge
AuthInfo=socket=$work/munge/sock
CredType=cred/munge
SlurmUser=$me
SlurmdUser=$me
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
DependencyParameters=kill_invalid_depend
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -c || skip "slurmctld did not start: $(tail -n 5 "$work/log/slurmctld.log" 2>/dev/null)"
for _ in $(seq 50); do [[ -s "$work/slurmctld.pid" ]] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd || skip "slurmd did not start: $(tail -n 5 "$work/log/slurmd.log" 2>/dev/null)"
for _ in $(seq 50); do [[ -s "$work/slurmd.pid" ]] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -qx idle && break
  sleep 0.2
done
sinfo -h -o %t | grep -qx idle || skip "the node did not come up: $(sinfo 2>&1; tail -n 5 "$work/log/slurmd.log")"

# Submit exactly as a user would.
line="$(STUDY="$STUDY" OUT="$work/out" ROLLGEN="$ROLLGEN" N="$N" CPUS=1 TIME=00:10:00 "$here/submit.sh")"
echo "$line"
read -r study_job merge_job < <(sed -E 's/^study array job ([0-9]+) .* merge job ([0-9]+) .*/\1 \2/' <<<"$line")
[[ "$study_job" =~ ^[0-9]+$ && "$merge_job" =~ ^[0-9]+$ ]] || die "cannot read the job ids from: $line"

state() { scontrol show job -o "$1" | grep -o 'JobState=[A-Z_]*' | sort -u | sed 's/JobState=//' | tr '\n' ' '; }
for _ in $(seq 600); do
  s="$(state "$merge_job")"
  case "$s" in
    "COMPLETED ") break ;;
    *FAILED*|*CANCELLED*|*TIMEOUT*|*NODE_FAIL*|*OUT_OF_MEMORY*)
      cat "$work"/out/logs/* >&2 || true
      die "merge job $merge_job: $s(study array: $(state "$study_job"))" ;;
  esac
  sleep 1
done
[[ "$(state "$merge_job")" == "COMPLETED " ]] || die "merge job $merge_job not done in 600 s: $(state "$merge_job")"
[[ "$(state "$study_job")" == "COMPLETED " ]] || die "study array $study_job: $(state "$study_job")"
echo "slurm: array $study_job and merge $merge_job COMPLETED"
grep -h '^rollgen study' "$work"/out/logs/study_* | sort

# The unsharded run, and the comparison: the same files (rollgen's lock file aside), byte for byte.
"$ROLLGEN" study "$STUDY" --out "$work/whole" >/dev/null
diff -r -x .rollgen-lock "$work/whole" "$work/out/merged" >&2 \
  || die "the merged outputs differ from the unsharded run's (above)"
n="$(find "$work/whole" -type f ! -name .rollgen-lock | wc -l)"
(( n > 0 )) || die "the unsharded run wrote no files"
echo "test-local.sh: $n files of $STUDY: the merge of $N Slurm shards is byte-identical to the unsharded run"
