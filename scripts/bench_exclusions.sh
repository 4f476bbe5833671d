#!/usr/bin/env bash
# Planning with many exclusions (issue 21 §4): an N × N grid with N
# exclusions, each naming one value of the first axis and one of the second
# ({robot.mass: m_i, robot.inertia: [j_i, j_i']}), timed with `plan`
# (whole process, /usr/bin/time: wall and peak RSS).
#
# Usage: scripts/bench_exclusions.sh [N]   (default 1000: 1,000,000 cells)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-1000}
cargo build --release --quiet
bin="$(pwd)/${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$n" > "$work/ex.yaml" <<'PY'
import sys
n = int(sys.argv[1])
masses = [round(5.0 + 0.01 * i, 2) for i in range(n)]
inertias = [round(2.0 + 0.005 * i, 3) for i in range(n)]
print("name: ex\nbase: {sim: {duration: 1.0}}\ngrid:")
print("  robot.mass: [" + ", ".join(map(str, masses)) + "]")
print("  robot.inertia: [" + ", ".join(map(str, inertias)) + "]")
print("exclude:")
for i in range(n):
    print(f"  - {{robot.mass: {masses[i]}, robot.inertia: [{inertias[i]}, {inertias[(i * 7 + 3) % n]}]}}")
PY
echo "$(wc -c < "$work/ex.yaml") bytes, $n x $n cells, $n exclusions"
/usr/bin/time -f "plan: %e s wall, %M KB peak RSS" "$bin" plan "$work/ex.yaml" > "$work/plan.txt"
head -1 "$work/plan.txt"
