#!/usr/bin/env bash
# `tune` against Optuna on the same objective, replicates and budget
# (issue 23 §8; the figures are in docs/tuning.md).
#
# The case: experiments/benchmark/tune_fuzzy.yaml (eta and a tied range of
# the fuzzy term, mass x 2.5, 8 search replicates, 640 runs, 16 held-out
# replicates). For each of 5 search seeds:
#   - ours: `tune` with race, cmaes, and random at 10x the budget;
#   - Optuna's TPE and CMA-ES samplers through the binary, by ask/tell with
#     one experiment file per batch of 8 trials (scripts/bench_tune_optuna.py);
#   - Optuna's TPE in its usual one-trial-at-a-time use: the objective calls
#     `simulate --json` once per replicate (the wall-time target);
# every one on one core (taskset -c 0, --jobs 1). Reported per method: the
# held-out mean of its winner (mean and range over the seeds) and the wall
# time of the search (the held-out re-run excluded for Optuna; for `tune`
# the whole command, held-out runs included).
#
# Usage: scripts/bench_tune.sh [SEEDS] [REPLICATES]
#   SEEDS       search seeds, default 5;
#   REPLICATES  search replicates, default 8 (the file's); the budget is
#               80 full evaluations: 80 x REPLICATES runs (random: 10x).
# Needs: pip install optuna cmaes pyarrow
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=${1:-5}
replicates=${2:-8}
cargo build --release --quiet
bin="$(pwd)/${CARGO_TARGET_DIR:-target}/release/neurointerface"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
exp=$work/tune_fuzzy.yaml
sed "s/  count: 8\$/  count: $replicates/; s/budget: 640/budget: $((80 * replicates))/" \
  experiments/benchmark/tune_fuzzy.yaml > "$exp"
python3 - "$bin" "$exp" "$seeds" "$work" "$replicates" <<'PY'
import json, os, statistics, subprocess, sys, time
import pyarrow.parquet as pq
binp, exp, seeds, work, replicates = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], int(sys.argv[5])
budget = 80 * replicates
text = open(exp).read()
pin = ["taskset", "-c", "0"]
results = {}
def add(method, held, seconds):
    results.setdefault(method, []).append((held, seconds))
for seed in range(1, seeds + 1):
    for method, b in [("race", budget), ("cmaes", budget), ("random", 10 * budget)]:
        t = (text.replace("method: race", f"method: {method}")
                 .replace("seed: 1\n", f"seed: {seed}\n")
                 .replace(f"budget: {budget}", f"budget: {b}"))
        path = os.path.join(work, f"{method}-{seed}.yaml")
        open(path, "w").write(t)
        out = os.path.join(work, f"out-{method}-{seed}")
        start = time.perf_counter()
        subprocess.run(pin + [binp, "tune", path, "--out", out, "--jobs", "1", "--quiet"],
                       check=True, stdout=subprocess.DEVNULL)
        seconds = time.perf_counter() - start
        row = pq.read_table(os.path.join(out, "tune_fuzzy", "search", "tuned.parquet")).to_pylist()[0]
        add(f"tune {method}" + (" (10x budget)" if method == "random" else ""), row["holdout_mean"], seconds)
    for sampler, mode in [("tpe", "batch"), ("cmaes", "batch"), ("tpe", "single")]:
        res = subprocess.run(pin + ["python3", "scripts/bench_tune_optuna.py", binp, exp, sampler,
                              str(seed), mode, os.path.join(work, f"optuna-{sampler}-{mode}-{seed}")],
                             check=True, capture_output=True, text=True)
        j = json.loads(res.stdout.strip().splitlines()[-1])
        add(f"Optuna {sampler.upper() if sampler == 'tpe' else 'CMA-ES'} ({'batched' if mode == 'batch' else 'one trial at a time'})",
            j["holdout"], j["seconds"])
print(f"{seeds} seeds, {replicates} search replicates, {budget} runs, one core each; held-out mean of the winner's rms_position_error_after_change (m) over 16 replicates\n")
print("| method | held-out mean (mean over seeds) | min | max | search wall time (s, median) |")
print("|---|---|---|---|---|")
for method, rows in results.items():
    held = [h for h, _ in rows]
    secs = [s for _, s in rows]
    print(f"| {method} | {statistics.mean(held):.5f} | {min(held):.5f} | {max(held):.5f} | {statistics.median(secs):.2f} |")
PY
