#!/usr/bin/env bash
# Installs and starts a real single-node Slurm cluster on this machine:
# Debian's slurm-wlm (22.05 on bookworm) and munge, one controller
# (slurmctld) and one node daemon (slurmd), both in the foreground mode
# (-D) but sent to the background, so that no init system is needed.
#
# Usage: sudo scripts/slurm-testbed/start.sh        (needs root and apt)
#   Idempotent: when the daemons already run and the node is idle, it only
#   says so. Stop everything with scripts/slurm-testbed/stop.sh.
#
# Environment:
#   SLURM_PARTITION   partition name (default: debug)
#   SLURM_STATE       where the state, logs and pid files go (default: /var/lib/neurointerface-slurm)
#   SLURM_WAIT        seconds to wait for the node to become idle (default: 60)
#
# What it writes: /etc/munge/munge.key (only when absent), /etc/slurm/slurm.conf
# (overwritten; the previous one is kept as slurm.conf.bak), and $SLURM_STATE.
set -euo pipefail

partition=${SLURM_PARTITION:-debug}
state=${SLURM_STATE:-/var/lib/neurointerface-slurm}
wait_s=${SLURM_WAIT:-60}

say() { printf '[slurm start] %s\n' "$*"; }
die() { printf '[slurm start] error: %s\n' "$*" >&2; exit 1; }

[[ $(id -u) -eq 0 ]] || die "must run as root (it installs packages and starts daemons)"

node_idle() {
  # sinfo's state column for our partition; idle (or mixed/allocated, i.e. usable).
  local s
  s=$(sinfo -h -p "$partition" -o '%t' 2>/dev/null | head -n1) || return 1
  [[ "$s" == idle* || "$s" == mix* || "$s" == alloc* ]]
}

if pgrep -x slurmctld >/dev/null && pgrep -x slurmd >/dev/null && node_idle; then
  say "already running: $(sinfo -h -p "$partition" -o '%P %a %D %t %N')"
  exit 0
fi

# 1. Packages.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge (apt)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge procps >/dev/null
fi
say "slurm $(slurmctld -V 2>/dev/null | awk '{print $2}'), munge $(munged -V 2>/dev/null | awk '{print $1}' | sed 's/munge-//')"

# 2. munge: a key, its run directory owned by munge, the daemon as munge.
install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 0755 /run/munge
if [[ ! -s /etc/munge/munge.key ]]; then
  say "writing a new munge key"
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
if ! pgrep -x munged >/dev/null; then
  say "starting munged"
  runuser -u munge -- munged
fi
for _ in $(seq 1 20); do
  munge -n </dev/null | unmunge >/dev/null 2>&1 && break
  sleep 0.5
done
munge -n </dev/null | unmunge >/dev/null 2>&1 || die "munge does not work (see /var/log/munge/munged.log)"

# 3. slurm.conf, with the node line as slurmd itself detects the hardware.
host=$(hostname -s)
node_line=$(slurmd -C | head -n1)
[[ "$node_line" == NodeName=* ]] || die "slurmd -C printed no NodeName line: $node_line"
# slurmd -C prints the full host name; the controller looks nodes up by the short one.
node_line=$(sed -E "s/^NodeName=[^ ]+/NodeName=$host/" <<<"$node_line")
install -d -m 0755 /etc/slurm "$state" "$state/ctld" "$state/d" "$state/log"
[[ -f /etc/slurm/slurm.conf && ! -f /etc/slurm/slurm.conf.bak ]] && cp /etc/slurm/slurm.conf /etc/slurm/slurm.conf.bak
cat >/etc/slurm/slurm.conf <<CONF
# Written by scripts/slurm-testbed/start.sh: a single-node test cluster.
ClusterName=neurointerface
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
Waittime=0
$node_line State=UNKNOWN
PartitionName=$partition Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
say "wrote /etc/slurm/slurm.conf: $node_line"

# 4. Daemons, in the foreground mode, in the background.
if ! pgrep -x slurmctld >/dev/null; then
  say "starting slurmctld"
  nohup slurmctld -D >"$state/log/slurmctld.out" 2>&1 &
fi
for _ in $(seq 1 20); do scontrol ping >/dev/null 2>&1 && break; sleep 0.5; done
scontrol ping >/dev/null 2>&1 || die "slurmctld does not answer (see $state/log/slurmctld.log)"
if ! pgrep -x slurmd >/dev/null; then
  say "starting slurmd"
  nohup slurmd -D >"$state/log/slurmd.out" 2>&1 &
fi

# 5. Wait for the node.
for _ in $(seq 1 "$((wait_s * 2))"); do
  node_idle && break
  sleep 0.5
done
if ! node_idle; then
  # A node that registered before may come back down; resume it once.
  scontrol update nodename="$host" state=resume >/dev/null 2>&1 || true
  sleep 2
fi
node_idle || die "node $host is not idle after ${wait_s}s: $(sinfo -h -o '%P %t %N' 2>&1) (see $state/log/)"
say "ready: $(sinfo -h -p "$partition" -o 'partition %P, %D node(s) %N, state %t, %c cpus')"
