#!/usr/bin/env bash
# Sweeps at scale (issue 24): a grid of 10 s runs with the fuzzy term
# (27 rules), 50 eta x 40 mass factors x 50 masses = 100,000 runs, or with
# 10 inertias as well, 1,000,000. Each phase is timed as a whole process
# with /usr/bin/time (wall, peak RSS): plan, run (--jobs 2), a no-op rerun
# (its completion stamp trusted), the same without the stamp, report; then
# bytes on disk per run and the report's size.
#
# Usage: scripts/bench_scale.sh [100000|1000000] [OUT_DIR]
#   (default 100000; OUT_DIR default a temporary directory, removed after)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-100000}
cargo build --release --quiet
bin="$(pwd)/${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=${2:-$(mktemp -d)}
[ -n "${2:-}" ] || trap 'rm -rf "$work"' EXIT
mkdir -p "$work"
python3 - "$runs" > "$work/scale.yaml" <<'PY'
import sys
runs = int(sys.argv[1])
etas = [round(0.1 * (i + 1), 1) for i in range(50)]
factors = [round(1.0 + 0.05 * i, 2) for i in range(40)]
masses = [round(8.0 + 0.1 * i, 1) for i in range(50)]
print("name: scale")
print("base:")
print("  sim: {duration: 10.0}")
print("  disturbance: {mass_change: {at: 5.0, factor: 2.0}}")
print("  controller: {feedforward: model, pd: {}, fuzzy: {}}")
print("grid:")
print("  controller.fuzzy.eta: [" + ", ".join(map(str, etas)) + "]")
print("  disturbance.mass_change.factor: [" + ", ".join(map(str, factors)) + "]")
print("  robot.mass: [" + ", ".join(map(str, masses)) + "]")
if runs >= 1000000:
    inertias = [round(4.0 + 0.2 * i, 1) for i in range(10)]
    print("  robot.inertia: [" + ", ".join(map(str, inertias)) + "]")
PY
t() { /usr/bin/time -f "$1: %e s wall, %M KB peak RSS" "${@:2}"; }
t plan "$bin" plan "$work/scale.yaml" > /dev/null
t run "$bin" run "$work/scale.yaml" --out "$work/out" --jobs 2 --quiet > /dev/null
t "no-op rerun" "$bin" run "$work/scale.yaml" --out "$work/out" --jobs 2 --quiet > /dev/null
# The whole path of a rerun (what a directory changed since its completion
# stamp, or without one, costs): without the stamp, every record is checked
# and the tables rebuilt; the rerun stamps the directory again.
rm "$work/out/scale/.complete"
t "no-op rerun, whole path" "$bin" run "$work/scale.yaml" --out "$work/out" --jobs 2 --quiet > /dev/null
t report "$bin" report "$work/out/scale" --out "$work/report" > /dev/null
bytes=$(du -sb "$work/out/scale" | cut -f1)
echo "on disk: $bytes bytes, $((bytes / runs)) bytes a run (records $(du -sb "$work/out/scale/runs" | cut -f1) bytes)"
echo "report: $(wc -c < "$work/report/README.md") bytes README.md"
