# Ablation around Fig. 9: how much each term helps as the mass change grows,
# and how the fuzzy learning rate matters, with 8 replicates of every cell.
# 3 variants × 3 factors × 3 η = 27 cells; η only matters where the fuzzy
# term is on, so the cells of the other two variants merge: 3 + 3 + 9 = 15
# distinct configurations, × 8 replicates = 120 runs of 30 s.
#
# Replicate r starts every configuration from the same drawn initial offset
# (common random numbers), so the variants are compared pair by pair. With
# n pairs the smallest Wilcoxon p is 2/2^n: 5 replicates could never reach
# p < 0.05, 8 can (2/256 = 0.0078).
name: ablation
description: contribution of PD and fuzzy terms vs mass-change size and fuzzy learning rate, 8 replicates over the initial offset
base:
  sim: {dt: 0.02, duration: 30.0}
  reference: {kind: eight}
  disturbance:
    mass_change: {at: 10.0, factor: 1.0}
  controller:
    feedforward: model
    pd: {}
grid:
  disturbance.mass_change.factor: [1.0, 2.0, 3.0]
  controller.fuzzy.eta: [30.0, 150.0, 600.0]
variants:
  ff:          {controller.pd: null, controller.fuzzy: null}
  ff+pd:       {controller.fuzzy: null}
  ff+pd+fuzzy: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}}
replicates:
  count: 8
  seed: 2026
  draw:
    # up to 5 cm and 0.05 rad off the reference at t = 0
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
record: {trajectories: false}
analysis:
  reference: ff+pd
  metrics: [rms_position_error_after_change, rms_position_error, control_effort]
  pivot: {rows: disturbance.mass_change.factor, columns: variant, metric: rms_position_error_after_change}
  best: {metric: rms_position_error_after_change, over: controller.fuzzy.eta, per: [disturbance.mass_change.factor]}
  plots: {lines: true, heatmap: [controller.fuzzy.eta, disturbance.mass_change.factor]}
