"""Optuna on the objective of `tune`, through the neurointerface binary.

Usage: bench_tune_optuna.py BIN EXPERIMENT SAMPLER SEED MODE WORK
  SAMPLER  tpe | cmaes
  MODE     batch: ask/tell, one experiment file (a variant per trial) per
           batch of 8 trials, run with `neurointerface run`;
           single: one trial at a time, the objective calls
           `neurointerface simulate --json` once per replicate.
Both modes: the budget of EXPERIMENT's `search.budget` runs (trials =
budget / replicates), the same search replicates (the file's `replicates:`,
their drawn offsets read from a `run` of the file), the same objective
(mean of `search.objective` over the replicates; a diverged or failed run
counts as 1.0, far above any ok value), then the winner re-run with `run`
on the file's held-out replicates. Prints one JSON line: sampler, seed,
mode, trials, the winner's values, its search mean, its held-out mean and
the wall time of the search (s; the held-out run excluded).
"""
import json, os, subprocess, sys, time

import optuna
import pyarrow.parquet as pq
import yaml  # PyYAML ships with optuna's dependencies

BIN, EXPERIMENT, SAMPLER, SEED, MODE, WORK = sys.argv[1:7]
SEED = int(SEED)
os.makedirs(WORK, exist_ok=True)
spec = yaml.safe_load(open(EXPERIMENT))
search = spec.pop("search")
R = spec["replicates"]["count"]
TRIALS = search["budget"] // R
METRIC = search["objective"]
PENALTY = 1.0
space = search["space"]
ETA = space["controller.fuzzy.eta"]["log_uniform"]
RANGE = space["controller.fuzzy.range"]["log_uniform"]
optuna.logging.set_verbosity(optuna.logging.WARNING)


def run_file(name, text):
    path = os.path.join(WORK, name + ".yaml")
    with open(path, "w") as f:
        f.write(text)
    subprocess.run([BIN, "run", path, "--out", WORK, "--quiet", "--jobs", "1"],
                   check=True, stdout=subprocess.DEVNULL)
    return pq.read_table(os.path.join(WORK, yaml.safe_load(text)["name"], "runs.parquet")).to_pylist()


def values(eta, rng):
    return {"controller.fuzzy.eta": eta, "controller.fuzzy.range": [rng, rng, rng]}


def mean(xs):
    return sum(xs) / len(xs)


def objective_of(rows):
    return mean([r[METRIC] if r["status"] == "ok" and r[METRIC] is not None else PENALTY for r in rows])


def batch_objective(trials, tag):
    doc = dict(spec)
    doc["name"] = f"optuna-{tag}"
    doc["variants"] = {f"t{t.number}": values(t.params["eta"], t.params["range"]) for t in trials}
    rows = run_file(doc["name"], yaml.safe_dump(doc))
    return [objective_of([r for r in rows if r["variant"] == f"t{t.number}"]) for t in trials]


# The search replicates' drawn offsets, for the one-at-a-time mode.
offsets = None
if MODE == "single":
    doc = dict(spec)
    doc["name"] = "optuna-replicates"
    rows = run_file(doc["name"], yaml.safe_dump(doc))
    offsets = [json.loads(r["initial.offset"]) if isinstance(r["initial.offset"], str) else r["initial.offset"]
               for r in sorted(rows, key=lambda r: r["replicate"])]
    base = spec["base"]


def single_objective(trial):
    eta = trial.suggest_float("eta", ETA["lo"], ETA["hi"], log=True)
    rng = trial.suggest_float("range", RANGE["lo"], RANGE["hi"], log=True)
    out = []
    for r, offset in enumerate(offsets):
        config = json.loads(json.dumps(base))
        config["controller"]["fuzzy"]["eta"] = eta
        config["controller"]["fuzzy"]["range"] = [rng, rng, rng]
        config.setdefault("initial", {})["offset"] = offset
        path = os.path.join(WORK, f"trial{trial.number}-r{r}.yaml")
        with open(path, "w") as f:
            yaml.safe_dump(config, f)
        res = subprocess.run([BIN, "simulate", path, "--json"], capture_output=True, text=True)
        try:
            j = json.loads(res.stdout)
            v = j.get(METRIC)
            out.append(v if j.get("status") == "ok" and v is not None else PENALTY)
        except (ValueError, KeyError):
            out.append(PENALTY)
    return mean(out)


sampler = (optuna.samplers.TPESampler(seed=SEED) if SAMPLER == "tpe"
           else optuna.samplers.CmaEsSampler(seed=SEED))
study = optuna.create_study(sampler=sampler, direction="minimize")
started = time.perf_counter()
if MODE == "single":
    study.optimize(single_objective, n_trials=TRIALS)
else:
    BATCH = 8
    done = 0
    while done < TRIALS:
        k = min(BATCH, TRIALS - done)
        trials = [study.ask() for _ in range(k)]
        for t in trials:
            t.suggest_float("eta", ETA["lo"], ETA["hi"], log=True)
            t.suggest_float("range", RANGE["lo"], RANGE["hi"], log=True)
        for t, v in zip(trials, batch_objective(trials, f"{SAMPLER}-{SEED}-{done}")):
            study.tell(t, v)
        done += k
seconds = time.perf_counter() - started
best = study.best_trial
# The winner on the held-out replicates: the file's replicates with the holdout's count and seed.
doc = dict(spec)
doc["name"] = f"optuna-holdout-{SAMPLER}-{SEED}-{MODE}"
doc["replicates"] = dict(spec["replicates"], count=search["holdout"]["count"], seed=search["holdout"]["seed"])
doc["variants"] = {"winner": values(best.params["eta"], best.params["range"])}
held = objective_of(run_file(doc["name"], yaml.safe_dump(doc)))
print(json.dumps({"sampler": SAMPLER, "seed": SEED, "mode": MODE, "trials": TRIALS,
                  "eta": best.params["eta"], "range": best.params["range"],
                  "search": best.value, "holdout": held, "seconds": seconds}))
