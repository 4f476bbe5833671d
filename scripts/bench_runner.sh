#!/usr/bin/env bash
# Benchmark of the experiment runner (issue 5):
#
#  1. throughput: a 1,000-run grid of model feedforward + PD + fuzzy
#     (3 labels on 3 inputs = 27 rules), 60 s each (3,000 steps), no
#     trajectories, at --jobs 1 and --jobs 2 (runs/s), and the overhead
#     beyond the simulation itself: 1 - Σ(time inside simulate) / (jobs × wall);
#  2. memory: peak RSS of a 2,000-run grid with every step recorded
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
