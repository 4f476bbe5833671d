#!/usr/bin/env bash
# Stops the single-node Slurm cluster that scripts/slurm-testbed/start.sh started:
# cancels every job, then stops slurmd, slurmctld and munged by the pids
# they recorded. Packages, the munge key and slurm.conf stay.
#
# Usage: sudo scripts/slurm-testbed/stop.sh
set -euo pipefail

state=${SLURM_STATE:-/var/lib/neurointerface-slurm}
say() { printf '[slurm stop] %s\n' "$*"; }

[[ $(id -u) -eq 0 ]] || { echo "[slurm stop] error: must run as root" >&2; exit 1; }

if command -v scancel >/dev/null && scontrol ping >/dev/null 2>&1; then
  scancel --full --quiet --user=root 2>/dev/null || true
fi

stop_pid() { # name pidfile
  local name=$1 file=$2 pid
  [[ -s "$file" ]] || { say "$name: no pid file"; return 0; }
  pid=$(cat "$file")
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
    if kill -0 "$pid" 2>/dev/null; then kill -9 "$pid"; fi
    say "$name (pid $pid) stopped"
  else
    say "$name: not running"
  fi
  rm -f "$file"
}

stop_pid slurmd "$state/slurmd.pid"
stop_pid slurmctld "$state/slurmctld.pid"
stop_pid munged /run/munge/munged.pid
