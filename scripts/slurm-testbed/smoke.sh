#!/usr/bin/env bash
# Checks that the Slurm cluster of scripts/slurm-testbed/start.sh works the way the
# generated scripts rely on it (nothing of neurointerface runs here):
#
#  1. the cluster's MaxArraySize and MaxJobCount (`scontrol show config`);
#  2. a job array of 4 trivial tasks, and a job chained to it with
#     --dependency=afterok:<array id>, which starts only after every task
#     succeeded;
#  3. an array with one failing task, and a job chained afterok with
#     --kill-on-invalid-dep=yes: Slurm cancels it instead of leaving it
#     pending forever (what the merge job does when a shard fails).
#
# Usage: sudo scripts/slurm-testbed/smoke.sh      (after scripts/slurm-testbed/start.sh)
set -euo pipefail

say() { printf '[slurm smoke] %s\n' "$*"; }
die() { printf '[slurm smoke] FAILED: %s\n' "$*" >&2; exit 1; }

work=$(mktemp -d /tmp/slurm-smoke.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"

# Waits until none of the given jobs is pending or running (max 120 s).
wait_jobs() {
  for _ in $(seq 1 240); do
    [[ -z "$(squeue -h -j "$1" -o '%i' 2>/dev/null)" ]] && return 0
    sleep 0.5
  done
  die "jobs $1 still queued after 120 s: $(squeue -j "$1" 2>&1)"
}

# State of a finished job from scontrol (kept MinJobAge seconds).
job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n1; }

say "1. caps: $(scontrol show config | grep -E '^(MaxArraySize|MaxJobCount) ' | tr -s ' ' | paste -sd ';' -)"

array=$(sbatch --parsable --array=0-3 -o 'task_%A_%a.out' \
  --wrap 'echo "task $SLURM_ARRAY_TASK_ID of array $SLURM_ARRAY_JOB_ID on $(hostname)"')
array=${array%%;*}
after=$(sbatch --parsable --dependency=afterok:"$array" -o 'after_%j.out' \
  --wrap 'echo "after: $(ls task_*.out | wc -l) task outputs present"')
after=${after%%;*}
say "2. submitted array $array (4 tasks) and job $after (afterok:$array)"
wait_jobs "$array,$after"
cat task_*.out | sort | sed 's/^/     /'
sed 's/^/     /' "after_$after.out"
[[ $(ls task_*.out | wc -l) -eq 4 ]] || die "expected 4 task outputs"
grep -q 'after: 4 task outputs present' "after_$after.out" || die "the chained job ran before all tasks"
[[ $(job_state "$after") == COMPLETED ]] || die "chained job state $(job_state "$after")"
say "   ok: the chained job ran after all 4 tasks, state COMPLETED"

bad=$(sbatch --parsable --array=0-2 -o 'bad_%A_%a.out' \
  --wrap '[ "$SLURM_ARRAY_TASK_ID" != 1 ] || { echo "task 1 fails on purpose"; exit 3; }; echo "task $SLURM_ARRAY_TASK_ID ok"')
bad=${bad%%;*}
never=$(sbatch --parsable --dependency=afterok:"$bad" --kill-on-invalid-dep=yes -o 'never_%j.out' \
  --wrap 'echo "this must not run"')
never=${never%%;*}
say "3. submitted array $bad (task 1 fails) and job $never (afterok:$bad, kill-on-invalid-dep)"
wait_jobs "$bad,$never"
cat bad_*.out | sort | sed 's/^/     /'
[[ ! -e "never_$never.out" ]] || die "the chained job ran although a task failed"
state=$(job_state "$never")
[[ $state == CANCELLED ]] || die "chained job state $state, expected CANCELLED"
say "   ok: task 1 failed ($(job_state "${bad}_1")), the chained job was $state without running"
say "all checks passed"
