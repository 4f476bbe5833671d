#!/usr/bin/env bash
# Per-step cost of each controller term, as the runner itself measures it
# (the `sim_ms` of each run record): the figures behind the shard cost model
# (src/cluster/shard.rs, `per_step`) that the criterion benches do not give,
# namely the bare loop, the model feedforward, PD and the NN feedforward by
# hidden layer size, plus the fuzzy term for comparison with the benches.
#
# Each configuration runs 2,000 s of the eight (100,000 steps) with 9
# replicates, interleaved (replicate-major), at --jobs 1; the table gives the
# median ns per step and, in the last column, that median scaled so that
# model feedforward + PD is the 125.6 ns of `cargo bench --bench fuzzy_step`.
#
# Usage: scripts/shard_costs.sh       (needs python3, stdlib only)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

pd='{kp: [1, 1, 1], kd: [2, 2, 2]}'
cat >"$work/costs.yaml" <<YAML
name: costs
base:
  sim: {dt: 0.02, duration: 2000.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  controller: {feedforward: model, pd: $pd}
grid:
  robot.coulomb_friction: [[0.005, 0.005], [0.0051, 0.005], [0.0052, 0.005], [0.0053, 0.005], [0.0054, 0.005], [0.0055, 0.005], [0.0056, 0.005], [0.0057, 0.005], [0.0058, 0.005]]
zip:
  - controller.feedforward: [none, model, model, nn, nn, nn, model, model, model, model, model]
    controller.pd: [$pd, null, $pd, $pd, $pd, $pd, $pd, $pd, $pd, $pd, $pd]
    controller.nn.hidden: [[20], [20], [20], [20], [40], [20, 20], [20], [20], [20], [20], [20]]
    controller.fuzzy: [null, null, null, null, null, null, {labels: 3}, {labels: 5}, {labels: 7}, {labels: 3, eta_center: 0.1, eta_width: 0.1}, {labels: 5, eta_center: 0.1, eta_width: 0.1}]
record: {trajectories: false}
YAML
"$bin" run "$work/costs.yaml" --out "$work/out" --jobs 1 --quiet >/dev/null
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$work/out/costs/runs" <<'PY'
import glob, json, statistics, sys
groups = {}
# Records: files of their own and lines of lane batches' packs.
records = [json.load(open(p)) for p in glob.glob(sys.argv[1] + "/*.json")] + [
    json.loads(line) for p in glob.glob(sys.argv[1] + "/batch-*.jsonl") for line in open(p)]
for r in records:
    c = r["config"]["controller"]
    fz = c.get("fuzzy")
    label = c["feedforward"]
    if c["feedforward"] == "nn":
        label += " " + "x".join(map(str, c["nn"]["hidden"]))
    label += " + PD" if c["pd"] else ""
    if fz:
        label += " + fuzzy %d rules%s" % (fz["labels"] ** len(fz["inputs"]),
                                          ", learning" if fz["eta_center"] > 0 else "")
    groups.setdefault(label, []).append(r["sim_ms"] * 1e6 / r["steps"])
medians = {k: statistics.median(v) for k, v in groups.items()}
scale = 125.6 / medians["model + PD"]
print("%-40s %6s %12s %12s" % ("configuration", "runs", "ns/step", "scaled"))
for k in sorted(medians, key=medians.get):
    print("%-40s %6d %12.1f %12.1f" % (k, len(groups[k]), medians[k], medians[k] * scale))
PY
