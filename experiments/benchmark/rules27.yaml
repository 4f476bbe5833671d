# Benchmark grid of issue 12 (the batch peers' grid "base"): model feedforward + PD +
# fuzzy (e_x, e_y, e_theta; range 0.5; torque output), Fierro-Lewis, eight, 60 s at
# dt 0.02, mass change at 20 s; eta x mass factor x k_d. scripts/bench_runner.sh times it.
name: benchmark_rules27
base:
  sim: {duration: 60.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 20.0, factor: 2.0}}
  controller: {feedforward: model, pd: {}, fuzzy: {}}
record: {trajectories: false}
grid:
  controller.fuzzy.eta: [0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0]
  disturbance.mass_change.factor: [1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8]
  controller.pd.kd: [[1.0, 1.0, 1.0], [1.2, 1.2, 1.2], [1.4, 1.4, 1.4], [1.6, 1.6, 1.6], [1.8, 1.8, 1.8], [2.0, 2.0, 2.0], [2.2, 2.2, 2.2], [2.4, 2.4, 2.4], [2.6, 2.6, 2.6], [2.8, 2.8, 2.8]]
