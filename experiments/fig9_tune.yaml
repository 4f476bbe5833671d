# Where fig9's `nn+pd+fuzzy_tuned` settings come from: a search of the
# fuzzy term's learning rate eta and its (tied) input range, robot-frame
# inputs and 3 labels as in fig9, on fig9's own setting and its 8 network
# seeds (the search replicates; common random numbers: replicate r trains
# the same network for every candidate), the PD gains left at the paper's.
# Each winner is re-tested on 8 other network seeds (the held-out
# replicates: fig9's replicates with seed 10).
#
#   neurointerface tune experiments/fig9_tune.yaml
#
# The winner is written into experiments/fig9.yaml, rounded to 3 significant
# digits (docs/tuning.md has the run's figures).
#
# The range starts at 2 cm: a first search down to 5 mm chose 7.7 mm and
# eta = 576, which made the fuzzy term a near-switching controller that
# chattered on 2 of the 8 networks (control effort x20 and x35, the error
# after the change 6.0 mm instead of 8.8 mm). The objective sees only the
# error; the bound keeps the effort where the other variants have it.
name: fig9_tune
description: the search behind fig9's nn+pd+fuzzy_tuned (eta and a tied range, robot-frame inputs, 3 labels)
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 20.0, factor: 2.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}      # paper §V.A
    fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3}
replicates:
  count: 8
  seed: 9
  draw:
    controller.nn.seed: seed
search:
  objective: rms_position_error_after_change
  method: race
  budget: 1600
  seed: 7
  space:
    controller.fuzzy.eta: {log_uniform: {lo: 0.1, hi: 3000.0}}
    controller.fuzzy.range: {log_uniform: {lo: 0.02, hi: 0.5}, tied: true}
  holdout: {count: 8, seed: 10}
