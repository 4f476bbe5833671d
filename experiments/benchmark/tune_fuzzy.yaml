# The benchmark case of scripts/bench_tune.sh (docs/tuning.md): the fuzzy
# term's learning rate eta and a tied input range, mass x 2.5 at 10 s, on 8
# search replicates over the initial offset; each winner is re-run on 16
# held-out replicates (seed 99). The same objective and replicates are
# given to Optuna's TPE and CMA-ES samplers through this binary.
name: tune_fuzzy
description: eta and a tied range of ff+pd+fuzzy under mass x 2.5, the tuning benchmark
base:
  sim: {dt: 0.02, duration: 20.0}
  reference: {kind: eight}
  disturbance:
    mass_change: {at: 10.0, factor: 2.5}
  controller:
    feedforward: model
    pd: {}
    fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}
replicates:
  count: 8
  seed: 2026
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
search:
  objective: rms_position_error_after_change
  method: race
  budget: 640
  seed: 1
  space:
    controller.fuzzy.eta: {log_uniform: {lo: 1.0, hi: 3000.0}}
    controller.fuzzy.range: {log_uniform: {lo: 0.005, hi: 0.5}, tied: true}
  holdout: {count: 16, seed: 99}
