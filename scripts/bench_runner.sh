#!/usr/bin/env bash
# Benchmark of the experiment runner (issue 5):
#
#  1. throughput: a 1,000-run grid of model feedforward + PD + fuzzy
#     (3 labels on 3 inputs = 27 rules), 60 s each (3,000 steps), no
#     trajectories, at --jobs 1 and --jobs 2 (runs/s), and the overhead
#     beyond the simulation itself: 1 - Σ(time inside simulate) / (jobs × wall);
#  2. lane batches against the scalar path (NEUROINTERFACE_SCALAR=1), the
#     two alternating run by run, on the shipped benchmark grids of issue 12
#     (experiments/benchmark/): 1,000 x 27 rules at --jobs 1 and 2, 1,000 x
#     125 rules at --jobs 1, 10,000 x 27 rules at --jobs 2; wall and CPU
#     medians of BENCH_REPS (default 5) pairs;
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
# Records: files of their own and lines of lane batches' packs.
recs = [json.loads(p.read_text()) for p in d.glob("runs/*.json")] + [
    json.loads(line) for p in d.glob("runs/batch-*.jsonl") for line in p.read_text().splitlines()]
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
# the two alternate, so that both see the same machine load, on the shipped
# benchmark grids of issue 12 (experiments/benchmark/: the batch peers'
# grids, eta x mass factor x k_d, mass change at 20 s). Whole process, median
# of $reps pairs: wall time and CPU time (user + system of the child).
reps=${BENCH_REPS:-5}
paired() { # file jobs runs label
  python3 - "$bin" "$1" "$2" "$3" "$4" "$reps" "$work" <<'PY'
import os, resource, statistics, subprocess, sys, time
binp, exp, jobs, runs, label, reps, work = sys.argv[1:8]
wall = {"scalar": [], "lanes": []}
cpu = {"scalar": [], "lanes": []}
for i in range(int(reps)):
    for mode in ("scalar", "lanes"):
        env = dict(os.environ)
        env["NEUROINTERFACE_SCALAR"] = "1" if mode == "scalar" else "0"
        out = os.path.join(work, f"paired-{mode}")
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([binp, "run", exp, "--out", out, "--jobs", jobs, "--force", "--quiet"],
                       check=True, stdout=subprocess.DEVNULL, env=env)
        wall[mode].append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu[mode].append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
med = lambda d: {k: statistics.median(v) for k, v in d.items()}
w, c = med(wall), med(cpu)
ratios = sorted(s / l for s, l in zip(wall["scalar"], wall["lanes"]))
steps = int(runs) * 3000
print(f"  {label}, --jobs {jobs}: wall scalar {w['scalar']:.3f} s, lanes {w['lanes']:.3f} s "
      f"(min {min(wall['lanes']):.3f} s); CPU scalar {c['scalar']:.3f} s, lanes {c['lanes']:.3f} s; "
      f"{steps / w['lanes'] / 1e6:.1f} M run-steps/s wall; lanes {statistics.median(ratios):.2f}x "
      f"the scalar path (pairwise wall ratios {ratios[0]:.2f}-{ratios[-1]:.2f}, {reps} pairs)")
PY
}
echo "== lane batches against the scalar path (paired, whole process)"
paired experiments/benchmark/rules27.yaml 1 1000 "1,000 x 27 rules"
paired experiments/benchmark/rules27.yaml 2 1000 "1,000 x 27 rules"
paired experiments/benchmark/rules125.yaml 1 1000 "1,000 x 125 rules"
paired experiments/benchmark/runs10k.yaml 2 10000 "10,000 x 27 rules"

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
# Records: files of their own and lines of lane batches' packs.
recs = [json.loads(p.read_text()) for p in d.glob("runs/*.json")] + [
    json.loads(line) for p in d.glob("runs/batch-*.jsonl") for line in p.read_text().splitlines()]
rows = sum((r.get("trajectory") or {}).get("rows", 0) for r in recs)
size = sum(p.stat().st_size for p in d.glob("trajectories/*.parquet"))
print(f"  runs {len(recs)}, trajectory rows {rows:,}, part files {size/2**20:.0f} MiB")
PY
