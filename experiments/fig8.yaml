# The paper's Fig. 8 (§V.A): the neurointerface (NN feedforward, docs/model.md §7)
# alone and with the PD compensator (k_p = 1, k_d = 2), on the figure eight —
# a reference the network was never trained on (it learns the master model's
# inverse from sinusoidal torques). The network is trained once before the
# runs and cached in <out>/cache.
name: fig8
description: NN feedforward alone vs NN feedforward + PD on an untrained reference (paper Fig. 8)
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
variants:
  nn: {controller.pd: null}
  nn+pd: {}
record: {trajectories: true, every: 5}
