# Benchmark grid of issue 12 (the batch peers' grid "fine10k"): model feedforward + PD +
# fuzzy (e_x, e_y, e_theta; range 0.5; torque output), Fierro-Lewis, eight, 60 s at
# dt 0.02, mass change at 20 s; eta x mass factor x k_d. scripts/bench_runner.sh times it.
name: benchmark_runs10k
base:
  sim: {duration: 60.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 20.0, factor: 2.0}}
  controller: {feedforward: model, pd: {}, fuzzy: {}}
record: {trajectories: false}
grid:
  controller.fuzzy.eta: [0.06, 0.12, 0.18, 0.24, 0.3, 0.36, 0.42, 0.48, 0.54, 0.6, 0.66, 0.72, 0.78, 0.84, 0.9, 0.96, 1.02, 1.08, 1.14, 1.2, 1.26, 1.32, 1.38, 1.44, 1.5, 1.56, 1.62, 1.68, 1.74, 1.8, 1.86, 1.92, 1.98, 2.04, 2.1, 2.16, 2.22, 2.28, 2.34, 2.4, 2.46, 2.52, 2.58, 2.64, 2.7, 2.76, 2.82, 2.88, 2.94, 3.0, 3.06, 3.12, 3.18, 3.24, 3.3, 3.36, 3.42, 3.48, 3.54, 3.6, 3.66, 3.72, 3.78, 3.84, 3.9, 3.96, 4.02, 4.08, 4.14, 4.2, 4.26, 4.32, 4.38, 4.44, 4.5, 4.56, 4.62, 4.68, 4.74, 4.8, 4.86, 4.92, 4.98, 5.04, 5.1, 5.16, 5.22, 5.28, 5.34, 5.4, 5.46, 5.52, 5.58, 5.64, 5.7, 5.76, 5.82, 5.88, 5.94, 6.0]
  disturbance.mass_change.factor: [1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8]
  controller.pd.kd: [[1.0, 1.0, 1.0], [1.2, 1.2, 1.2], [1.4, 1.4, 1.4], [1.6, 1.6, 1.6], [1.8, 1.8, 1.8], [2.0, 2.0, 2.0], [2.2, 2.2, 2.2], [2.4, 2.4, 2.4], [2.6, 2.6, 2.6], [2.8, 2.8, 2.8]]
