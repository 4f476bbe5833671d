#!/usr/bin/env bash
# Benchmark of the experiment runner (issue 5):
#
#  1. throughput: a 1,000-run grid of model feedforward + PD + fuzzy
#     (3 labels on 3 inputs = 27 rules), 60 s each (3,000 steps), no
#     trajectories, at --jobs 1 and --jobs 2 (runs/s), and the overhead
#     beyond the simulation itself: 1 - Σ(time inside simulate) / (jobs × wall);
#  2. lane batches against the scalar path (NEUROINTERFACE_SCALAR=1), the
#     two alternating run by run: 1,000 runs at --jobs 1 and 2, 10,000 runs
#     (10 x finer kd axis) at --jobs 2; medians of BENCH_REPS (default 5);
#  3. memory: peak RSS of a 2,000-run grid with every step recorded
#     (2,000 × 3,000 = 6 M trajectory rows), from /usr/bin/time -v.
#
# Usage: scripts/bench_runner.sh [--pd-only]
#   --pd-only  leave the fuzzy term out (for builds without it).
# Needs /usr/bin/time (apt-get install -y time) and python3 (stdlib only).
set -euo pipefail
cd "$(dirname "$0")/.."

fuzzy='fuzzy: {labels: 3, eta: 0.1}'
label='model FF + PD + fuzzy (27 rules)'
if [[ "${1:-}" == "--pd-only" ]]; then
  fuzzy='fuzzy: null'
  label='model FF + PD (no fuzzy)'
fi

cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# 10 masses × 10 kp × 10 kd = 1,000 distinct runs.
cat > "$work/throughput.yaml" <<YAML
name: throughput
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight}
  controller: {feedforward: model, pd: {}, $fuzzy}
grid:
  robot.mass: [9.0, 9.2, 9.4, 9.6, 9.8, 10.0, 10.2, 10.4, 10.6, 10.8]
  controller.pd.kp: [[0.5,0.5,0.5],[0.6,0.6,0.6],[0.7,0.7,0.7],[0.8,0.8,0.8],[0.9,0.9,0.9],[1,1,1],[1.1,1.1,1.1],[1.2,1.2,1.2],[1.3,1.3,1.3],[1.4,1.4,1.4]]
  controller.pd.kd: [[1.5,1.5,1.5],[1.6,1.6,1.6],[1.7,1.7,1.7],[1.8,1.8,1.8],[1.9,1.9,1.9],[2,2,2],[2.1,2.1,2.1],[2.2,2.2,2.2],[2.3,2.3,2.3],[2.4,2.4,2.4]]
record: {trajectories: false}
YAML

summary() { # dir jobs wall
  python3 - "$1" "$2" "$3" <<'PY'
import json, pathlib, sys
d, jobs, wall = pathlib.Path(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
recs = [json.loads(p.read_text()) for p in d.glob("runs/*.json")]
sim = sum(r["sim_ms"] for r in recs) / 1e3
bad = sum(r["status"] == "failed" for r in recs)
print(f"  runs {len(recs)} (failed {bad}), wall {wall:.2f} s, {len(recs)/wall:.1f} runs/s, "
      f"simulate {sim:.2f} s in total, overhead {100*(1 - sim/(jobs*wall)):.1f} % of {jobs} x wall")
PY
}

echo "== throughput: 1,000 runs, $label, 60 s each, no trajectories"
declare -A rate
for jobs in 1 2; do
  out="$work/out$jobs"
  start=$(date +%s.%N)
  "$bin" run "$work/throughput.yaml" --out "$out" --jobs "$jobs" --force --quiet > "$work/stdout$jobs" || true
  end=$(date +%s.%N)
  wall=$(python3 -c "print($end - $start)")
  echo "--jobs $jobs (whole process):"
  summary "$out/throughput" "$jobs" "$wall"
  rate[$jobs]=$(python3 -c "print(1000 / $wall)")
done
python3 -c "print(f'  speed-up --jobs 2 / --jobs 1: {${rate[2]} / ${rate[1]}:.2f}x')"

# Lane batches against the scalar path (NEUROINTERFACE_SCALAR=1), paired:
# the two alternate, so that both see the same machine load. Whole-process
# wall time, median of $reps pairs. 10,000 runs: 10 x finer kd axis.
reps=${BENCH_REPS:-5}
sed -e 's/name: throughput/name: fine/' \
    -e 's/^  controller.pd.kd: .*$/  controller.pd.kd: [[1.5,1.5,1.5],[1.51,1.51,1.51],[1.52,1.52,1.52],[1.53,1.53,1.53],[1.54,1.54,1.54],[1.55,1.55,1.55],[1.56,1.56,1.56],[1.57,1.57,1.57],[1.58,1.58,1.58],[1.59,1.59,1.59],[1.6,1.6,1.6],[1.61,1.61,1.61],[1.62,1.62,1.62],[1.63,1.63,1.63],[1.64,1.64,1.64],[1.65,1.65,1.65],[1.66,1.66,1.66],[1.67,1.67,1.67],[1.68,1.68,1.68],[1.69,1.69,1.69],[1.7,1.7,1.7],[1.71,1.71,1.71],[1.72,1.72,1.72],[1.73,1.73,1.73],[1.74,1.74,1.74],[1.75,1.75,1.75],[1.76,1.76,1.76],[1.77,1.77,1.77],[1.78,1.78,1.78],[1.79,1.79,1.79],[1.8,1.8,1.8],[1.81,1.81,1.81],[1.82,1.82,1.82],[1.83,1.83,1.83],[1.84,1.84,1.84],[1.85,1.85,1.85],[1.86,1.86,1.86],[1.87,1.87,1.87],[1.88,1.88,1.88],[1.89,1.89,1.89],[1.9,1.9,1.9],[1.91,1.91,1.91],[1.92,1.92,1.92],[1.93,1.93,1.93],[1.94,1.94,1.94],[1.95,1.95,1.95],[1.96,1.96,1.96],[1.97,1.97,1.97],[1.98,1.98,1.98],[1.99,1.99,1.99],[2.0,2.0,2.0],[2.01,2.01,2.01],[2.02,2.02,2.02],[2.03,2.03,2.03],[2.04,2.04,2.04],[2.05,2.05,2.05],[2.06,2.06,2.06],[2.07,2.07,2.07],[2.08,2.08,2.08],[2.09,2.09,2.09],[2.1,2.1,2.1],[2.11,2.11,2.11],[2.12,2.12,2.12],[2.13,2.13,2.13],[2.14,2.14,2.14],[2.15,2.15,2.15],[2.16,2.16,2.16],[2.17,2.17,2.17],[2.18,2.18,2.18],[2.19,2.19,2.19],[2.2,2.2,2.2],[2.21,2.21,2.21],[2.22,2.22,2.22],[2.23,2.23,2.23],[2.24,2.24,2.24],[2.25,2.25,2.25],[2.26,2.26,2.26],[2.27,2.27,2.27],[2.28,2.28,2.28],[2.29,2.29,2.29],[2.3,2.3,2.3],[2.31,2.31,2.31],[2.32,2.32,2.32],[2.33,2.33,2.33],[2.34,2.34,2.34],[2.35,2.35,2.35],[2.36,2.36,2.36],[2.37,2.37,2.37],[2.38,2.38,2.38],[2.39,2.39,2.39],[2.4,2.4,2.4],[2.41,2.41,2.41],[2.42,2.42,2.42],[2.43,2.43,2.43],[2.44,2.44,2.44],[2.45,2.45,2.45],[2.46,2.46,2.46],[2.47,2.47,2.47],[2.48,2.48,2.48],[2.49,2.49,2.49]]/' \
    "$work/throughput.yaml" > "$work/fine.yaml"
paired() { # file jobs runs label
  python3 - "$bin" "$1" "$2" "$3" "$4" "$reps" "$work" <<'PY'
import os, statistics, subprocess, sys, time
binp, exp, jobs, runs, label, reps, work = sys.argv[1:8]
times = {"scalar": [], "lanes": []}
for i in range(int(reps)):
    for mode in ("scalar", "lanes"):
        env = dict(os.environ)
        env["NEUROINTERFACE_SCALAR"] = "1" if mode == "scalar" else "0"
        out = os.path.join(work, f"paired-{mode}")
        t0 = time.perf_counter()
        subprocess.run([binp, "run", exp, "--out", out, "--jobs", jobs, "--force", "--quiet"],
                       check=True, stdout=subprocess.DEVNULL, env=env)
        times[mode].append(time.perf_counter() - t0)
s, l = statistics.median(times["scalar"]), statistics.median(times["lanes"])
steps = int(runs) * 3000
print(f"  {label}, --jobs {jobs}: scalar {s:.3f} s, lanes {l:.3f} s (medians of {reps}), "
      f"{steps / l / 1e6:.1f} M run-steps/s whole process, lanes {s / l:.2f}x the scalar path")
PY
}
echo "== lane batches against the scalar path (paired, whole process)"
paired "$work/throughput.yaml" 1 1000 "1,000 x 27 rules"
paired "$work/throughput.yaml" 2 1000 "1,000 x 27 rules"
paired "$work/fine.yaml" 2 10000 "10,000 x 27 rules"

echo "== memory: 2,000 runs x 3,000 steps, every step recorded (6 M rows)"
sed -e 's/name: throughput/name: memory/' \
    -e 's/record: {trajectories: false}/record: {trajectories: true, every: 1}/' \
    -e 's/^  robot.mass: \[\(.*\)\]$/  robot.mass: [\1]\n  robot.offset: [0.1, 0.11]/' \
    "$work/throughput.yaml" > "$work/memory.yaml"
/usr/bin/time -v "$bin" run "$work/memory.yaml" --out "$work/mem" --jobs 2 --quiet \
  > "$work/mem.stdout" 2> "$work/mem.time" || true
grep -E "Maximum resident set size|Elapsed \(wall clock\)" "$work/mem.time" | sed 's/^\s*/  /'
python3 - "$work/mem/memory" <<'PY'
import json, pathlib, sys
d = pathlib.Path(sys.argv[1])
recs = [json.loads(p.read_text()) for p in d.glob("runs/*.json")]
rows = sum((r.get("trajectory") or {}).get("rows", 0) for r in recs)
size = sum(p.stat().st_size for p in d.glob("trajectories/*.parquet"))
print(f"  runs {len(recs)}, trajectory rows {rows:,}, part files {size/2**20:.0f} MiB")
PY
