# Ablation around Fig. 9: how much each term helps as the mass change grows,
# and how the fuzzy learning rate matters, with 20 replicates of every cell.
# 3 variants × 3 factors × 3 η = 27 cells; η only matters where the fuzzy
# term is on, so the cells of the other two variants merge: 3 + 3 + 9 = 15
# distinct configurations, × 20 replicates = 300 runs of 30 s.
#
# Replicate r starts every configuration from the same drawn initial offset
# (common random numbers), so the variants are compared pair by pair.
# Why 20 replicates: the analysis makes 12 comparisons per metric × 3
# metrics = 36 tests, corrected by Holm's method, so the smallest p must be
# below 0.05/36 = 0.0014. With n pairs the smallest exact Wilcoxon p is
# 2/2^n: 8 replicates (0.0078) could never give a corrected verdict, 11 is
# the least that can (0.00098); 20 (1.9e-6) leaves room for verdicts on
# differences that are not all of one sign.
name: ablation
description: contribution of PD and fuzzy terms vs mass-change size and fuzzy learning rate, 20 replicates over the initial offset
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
  count: 20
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
