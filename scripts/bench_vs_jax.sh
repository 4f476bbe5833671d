#!/usr/bin/env bash
# The lane batches beside the batch-vectorised JAX peer (issue 12), paired:
# rounds alternate JAX and this runner on the same grid, so that both see the
# same machine load; each round times JAX's compiled scan (--repeat 3, its
# own median: Python start-up and compilation excluded, as in the issue's
# table) and this runner's whole process (3 runs, median), on the same CPU
# as JAX (its --pin) where both use one core. Prints per grid
# the medians over the rounds and the ratio JAX / ours round by round.
# Then the simulation alone, per core: criterion's lane batches
# (benches/lanes) against JAX's scan in run-steps per second, also paired.
#
# Usage: scripts/bench_vs_jax.sh PEERS_DIR [ROUNDS]
#   PEERS_DIR  the peers' folder (batch_jax.py, common.py, timecmd.py);
#   ROUNDS     default 5.
# Needs a Python with jax (PYTHON, default PEERS_DIR/.venv/bin/python; see
# the peers' README: python3 -m venv --system-site-packages .venv &&
# .venv/bin/pip install jax threadpoolctl).
set -euo pipefail
cd "$(dirname "$0")/.."
peers=$(cd "${1:?usage: scripts/bench_vs_jax.sh PEERS_DIR [ROUNDS]}" && pwd)
rounds=${2:-5}
python=${PYTHON:-$peers/.venv/bin/python}
cargo build --release --quiet
bin="$(pwd)/${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

pair() { # peer-grid experiment jobs jax-flags label
  python3 - "$python" "$peers" "$1" "$(pwd)/$2" "$3" "$4" "$5" "$rounds" "$bin" "$work" <<'PY'
import json, os, statistics, subprocess, sys
python, peers, grid, exp, jobs, flags, label, rounds, binp, work = sys.argv[1:11]
env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
# One core against one core: ours on the CPU JAX's --pin takes (the first
# of the affinity set). This machine's two vCPUs are not always equally
# fast (one ran 1.5x slower than the other for minutes at a time).
cpu = sorted(os.sched_getaffinity(0))[0]
pin = lambda: os.sched_setaffinity(0, {cpu})
jax, ours = [], []
for r in range(int(rounds)):
    out = subprocess.run([python, "batch_jax.py", "--grid", grid, "--repeat", "3", *flags.split()],
                         cwd=peers, env=env, check=True, capture_output=True, text=True).stdout
    jax.append(json.loads(out.strip().splitlines()[-1])["median_s"])
    out = subprocess.run(["python3", "timecmd.py", binp, exp, work, jobs, "3", grid],
                         cwd=peers, check=True, capture_output=True, text=True,
                         preexec_fn=pin if jobs == "1" else None).stdout
    ours.append(json.loads(out.strip().splitlines()[-1])["median_s"])
ratios = sorted(j / o for j, o in zip(jax, ours))
print(f"  {label}: JAX {statistics.median(jax):.3f} s, ours {statistics.median(ours):.3f} s "
      f"(min {min(ours):.3f} s); JAX / ours {statistics.median(ratios):.2f} "
      f"(rounds {ratios[0]:.2f}-{ratios[-1]:.2f}, {rounds} rounds)")
PY
}
echo "== lane batches beside the JAX peer (medians; JAX without start-up and compilation)"
pair base experiments/benchmark/rules27.yaml 1 "--pin" "1,000 x 27 rules, JAX 1 core vs --jobs 1"
pair rules125 experiments/benchmark/rules125.yaml 1 "--pin" "1,000 x 125 rules, JAX 1 core vs --jobs 1"
pair fine10k experiments/benchmark/runs10k.yaml 2 "--pin --procs 2" "10,000 x 27 rules, JAX 2 processes vs --jobs 2"

# Simulation against simulation, per core: criterion's lane batches
# (benches/lanes: two full batches of the 27- or 125-rule family, the best
# ISA the CPU has) beside JAX's compiled scan on one pinned core, rounds
# alternating. Both leave out start-up; ours also leaves out planning and
# storing, which the whole-process pairs above include.
isa=Avx2
grep -qw avx512f /proc/cpuinfo && isa=Avx512
kernel() { # peer-grid rules label
  python3 - "$python" "$peers" "$1" "$2" "$isa" "$rounds" "$3" <<'PY'
import json, os, statistics, subprocess, sys
python, peers, grid, rules, isa, rounds, label = sys.argv[1:8]
env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
runs, steps = (10_000 if grid == "fine10k" else 1_000), 3000
bench_steps = 64 * 3000  # benches/lanes: 64 runs of 3,000 steps an iteration
target = os.environ.get("CARGO_TARGET_DIR", "target")
cpu = sorted(os.sched_getaffinity(0))[0]  # JAX's --pin CPU: both on one core
pin = lambda: os.sched_setaffinity(0, {cpu})
jax, ours = [], []
for r in range(int(rounds)):
    out = subprocess.run([python, "batch_jax.py", "--grid", grid, "--repeat", "3", "--pin"],
                         cwd=peers, env=env, check=True, capture_output=True, text=True).stdout
    jax.append(runs * steps / json.loads(out.strip().splitlines()[-1])["median_s"])
    subprocess.run(["cargo", "bench", "--quiet", "--bench", "lanes", "--",
                    f"^r{rules}/lanes_{isa}$", "--warm-up-time", "1", "--measurement-time", "4",
                    "--noplot"], check=True, capture_output=True, text=True, preexec_fn=pin)
    est = json.load(open(f"{target}/criterion/r{rules}/lanes_{isa}/new/estimates.json"))
    ours.append(bench_steps / (est["median"]["point_estimate"] * 1e-9))
ratios = sorted(o / j for j, o in zip(jax, ours))
print(f"  {label}: JAX {statistics.median(jax) / 1e6:.2f} M run-steps/s, ours (lanes, {isa}) "
      f"{statistics.median(ours) / 1e6:.2f} M run-steps/s; ours / JAX {statistics.median(ratios):.2f} "
      f"(rounds {ratios[0]:.2f}-{ratios[-1]:.2f}, {rounds} rounds)")
PY
}
echo "== simulation per core: criterion's lane batches beside JAX's compiled scan (medians)"
kernel base 27 "27 rules, 1 core"
kernel rules125 125 "125 rules, 1 core"
