# Claim 1 of the reproduction (paper Fig. 8): the NN feedforward alone
# deviates from an untrained reference; NN + PD tracks it better.
# 16 replicates over the network seed (replicate r trains one network, used
# by both variants: common random numbers). 2 comparisons (2 metrics),
# corrected by Holm.
name: fig8_claim
description: NN feedforward alone vs NN + PD on the figure-eight (paper Fig. 8), 16 replicates over the NN seed
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
variants:
  nn+pd: {}
  nn: {controller.pd: null}
replicates:
  count: 16
  seed: 9
  draw:
    controller.nn.seed: seed
record: {trajectories: true, every: 10}
analysis:
  reference: nn+pd
  metrics: [rms_position_error, control_effort]
