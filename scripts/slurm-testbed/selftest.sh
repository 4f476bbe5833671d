#!/usr/bin/env bash
# End-to-end test of sharded experiments on a real Slurm cluster, on this
# machine (not part of `cargo test`: it needs root and apt).
#
#  1. installs and starts a single-node Slurm (scripts/slurm-testbed/start.sh) and
#     checks arrays and dependencies on it (scripts/slurm-testbed/smoke.sh);
#  2. builds the release binary;
#  3. runs a 72-run experiment (mixed durations, rule counts, an NN variant,
#     trajectories) unsharded, as the reference;
#  4. submits it through `neurointerface slurm --shards 7 --submit`
#     (network job → array of 7 shards → merge job), waits, and checks that
#     the merged runs.parquet equals the unsharded one (compare at rtol 0,
#     both ways, and the reports' tables) and that the trajectory files are
#     the same bytes;
#  5. submits it again into a fresh directory with one run made to panic
#     (NEUROINTERFACE_INJECT_PANIC, inherited by the jobs) and one array task
#     cancelled before it starts: the merge job is cancelled by Slurm, and
#     `neurointerface merge` names the failed run and the missing runs with
#     their shards, exit status 1;
#  6. resubmits without the fault: only the failed and missing runs run, the
#     merge job completes, and the table equals the unsharded one.
#
# Usage: sudo scripts/slurm-testbed/selftest.sh [WORKDIR]    (default: a new temp dir)
# The cluster stays up afterwards; scripts/slurm-testbed/stop.sh stops it.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)

say() { printf '\n[selftest] %s\n' "$*"; }
die() { printf '\n[selftest] FAILED: %s\n' "$*" >&2; exit 1; }

work=${1:-$(mktemp -d /tmp/neurointerface-slurm-selftest.XXXXXX)}
mkdir -p "$work"
work=$(cd "$work" && pwd)
say "work directory $work"

say "1. Slurm cluster"
scripts/slurm-testbed/start.sh
scripts/slurm-testbed/smoke.sh
sinfo

say "2. release build"
cargo build --release --quiet
bin="$repo/target/release/neurointerface"
ls -l "$bin"

cat >"$work/selftest.yaml" <<'YAML'
# 2 variants x 3 durations x 4 rule counts x 3 mass factors = 72 runs.
name: selftest
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 10.0, factor: 2.0}
  controller:
    feedforward: model
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
    fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], eta: 150.0}
variants:
  model: {}
  nn:
    controller.feedforward: nn
    controller.nn: {epochs: 300}
grid:
  sim.duration: [30.0, 120.0, 600.0]
  controller.fuzzy.labels: [1, 3, 5, 7]
  disturbance.mass_change.factor: [1.5, 2.0, 2.5]
record: {trajectories: true, every: 25}
YAML

say "3. unsharded reference run"
"$bin" run "$work/selftest.yaml" --out "$work/local" --quiet
local_dir="$work/local/selftest"

# Waits for the given jobs to leave the queue (max 10 min).
wait_jobs() {
  local ids=$1
  for _ in $(seq 1 1200); do
    [[ -z "$(squeue -h -j "$ids" -o '%i' 2>/dev/null)" ]] && return 0
    sleep 0.5
  done
  die "jobs $ids still queued after 10 min"
}
job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n1; }
# The job id printed for `label:` by `neurointerface slurm --submit`.
id_of() { sed -n "s/^$1: \([0-9]*\)$/\1/p" "$2"; }
all_ids() { sed -n 's/^[a-z0-9 -]*: \([0-9][0-9]*\)$/\1/p' "$1" | paste -sd, -; }

# Checks that a merged experiment directory equals the unsharded one.
same_as_local() {
  local dir=$1
  "$bin" compare "$dir" "$local_dir" --rtol 0 --atol 0
  "$bin" compare "$local_dir" "$dir" --rtol 0 --atol 0
  # The report's table holds every run's axis values, status and metrics
  # (not wall_ms); the two must be the same text.
  "$bin" report "$dir" --out "$work/report-a" >/dev/null
  "$bin" report "$local_dir" --out "$work/report-b" >/dev/null
  sed "s#$dir#DIR#g" "$work/report-a/README.md" >"$work/report-a.md"
  sed "s#$local_dir#DIR#g" "$work/report-b/README.md" >"$work/report-b.md"
  diff "$work/report-a.md" "$work/report-b.md" || die "the reports differ"
  rm -rf "$work/report-a" "$work/report-b"
  # The same trajectory files, byte for byte.
  diff <(cd "$dir/trajectories" && ls) <(cd "$local_dir/trajectories" && ls) || die "trajectory file sets differ"
  local n=0
  for f in "$local_dir"/trajectories/*.parquet; do
    cmp -s "$f" "$dir/trajectories/$(basename "$f")" || die "trajectory $(basename "$f") differs"
    n=$((n + 1))
  done
  echo "runs.parquet: same runs, statuses, metrics (rtol 0) and report table; $n trajectory files identical"
}

say "4. sharded on Slurm: neurointerface slurm --shards 7 --submit"
"$bin" slurm "$work/selftest.yaml" --out "$work/cluster" --shards 7 --cpus-per-task 1 --time 10:00 --submit | tee "$work/submit1.txt"
ids=$(all_ids "$work/submit1.txt")
merge=$(id_of merge "$work/submit1.txt")
[[ -n "$merge" ]] || die "no merge job id printed"
wait_jobs "$ids"
squeue
state=$(job_state "$merge")
echo "merge job $merge: $state"
[[ "$state" == COMPLETED ]] || { cat "$work"/cluster/selftest/slurm/logs/*; die "merge job $state"; }
cat "$work"/cluster/selftest/slurm/logs/merge-"$merge".out
ls "$work/cluster/selftest/slurm/logs"
same_as_local "$work/cluster/selftest"

say "5. one run panics and one array task is cancelled before it starts"
# Keep the node's 2 CPUs busy, so that every task is still pending when one is cancelled.
blocker=$(sbatch --parsable --cpus-per-task=2 --job-name=blocker -o /dev/null --wrap 'sleep 600')
blocker=${blocker%%;*}
for _ in $(seq 1 60); do [[ "$(job_state "$blocker")" == RUNNING ]] && break; sleep 0.5; done
NEUROINTERFACE_INJECT_PANIC=0 "$bin" slurm "$work/selftest.yaml" --out "$work/faulty" --shards 7 --cpus-per-task 1 --time 10:00 --submit | tee "$work/submit2.txt"
array=$(id_of 'shards 1-7' "$work/submit2.txt")
merge=$(id_of merge "$work/submit2.txt")
scancel "${array}_6"   # task 6 = shard 7/7
scancel "$blocker"
wait_jobs "$(all_ids "$work/submit2.txt")"
for t in 0 1 2 3 4 5 6; do echo "task ${array}_$t (shard $((t + 1))/7): $(job_state "${array}_$t")"; done
state=$(job_state "$merge")
echo "merge job $merge: $state"
[[ "$state" == CANCELLED ]] || die "merge job $state, expected CANCELLED (a shard failed)"
set +e
"$bin" merge "$work/faulty/selftest" 2>&1 | tee "$work/merge2.txt"
status=${PIPESTATUS[0]}
set -e
echo "merge exit status: $status"
[[ $status -eq 1 ]] || die "merge exit status $status, expected 1"
grep -q 'shard 7/7' "$work/merge2.txt" || die "merge did not name shard 7/7"
grep -q 'run 0 ' "$work/merge2.txt" || die "merge did not name the failed run 0"

say "6. resubmitted without the fault: only the failed and missing runs run"
"$bin" slurm "$work/selftest.yaml" --out "$work/faulty" --shards 7 --cpus-per-task 1 --time 10:00 --submit | tee "$work/submit3.txt"
merge=$(id_of merge "$work/submit3.txt")
wait_jobs "$(all_ids "$work/submit3.txt")"
state=$(job_state "$merge")
echo "merge job $merge: $state"
[[ "$state" == COMPLETED ]] || { cat "$work"/faulty/selftest/slurm/logs/*; die "merge job $state"; }
grep -h 'already done\|runs now\|shard' "$work"/faulty/selftest/slurm/logs/shard-"$(id_of 'shards 1-7' "$work/submit3.txt")"_*.out | head -20 || true
cat "$work"/faulty/selftest/slurm/logs/merge-"$merge".out
same_as_local "$work/faulty/selftest"

say "all checks passed (work directory $work)"
