# The nightly regression experiment: every compensator combination the tool
# has, with model and NN feedforward, on both plant models, with and without
# a mass change, plus one run that diverges on purpose. Short runs (20 s,
# half the default eight's period) and a small network (300 epochs on 30 s of
# data) keep it to a second or two; what it checks is that the numbers do not
# get worse, not the paper's figures.
#
# 7 variants × 2 feedforwards × 2 plants × 2 disturbances = 56 runs, plus the
# `diverges` variant in one cell only: 57 runs. Its baseline is
# results/baselines/nightly/runs.parquet; scripts/nightly.sh runs and compares.
name: nightly
description: every compensator combination, both feedforwards and plants, with and without a mass change (regression gate)
base:
  sim: {dt: 0.02, duration: 20.0}
  reference: {kind: eight, size: 2.0, period: 20.0}
  controller:
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
    nn:
      epochs: 300
      training: {duration: 30.0}
grid:
  controller.feedforward: [model, nn]
  robot.model: [fierro_lewis, consistent]
  disturbance.mass_change: [null, {at: 10.0, factor: 2.0}]
variants:
  ff:                    {controller.pd: null}
  ff+pd:                 {}
  ff+pd+fuzzy:           {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], eta: 150.0}}
  ff+pd+fuzzy_learning:  {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], eta: 150.0, eta_center: 3.0, eta_width: 1.0e6}}
  ff+pd+fuzzy_accel:     {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], output: acceleration, eta: 2400.0}}
  ff+pd+fuzzy_accel_learning: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], output: acceleration, eta: 2400.0, eta_center: 3.0, eta_width: 1.0e6}}
  ff+fuzzy:              {controller.pd: null, controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], eta: 30.0}}
  # A learning rate far past stability (docs/fuzzy.md, "Choosing η"): the run must
  # end as `diverged`, and keep doing so.
  diverges:              {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05], eta: 1.0e5}}
exclude:
  - {variant: diverges, controller.feedforward: nn}
  - {variant: diverges, robot.model: consistent}
  - {variant: diverges, disturbance.mass_change: {at: 10.0, factor: 2.0}}
record: {trajectories: false}
# Rules for `compare` (the command line and a rules file take precedence).
regression:
  final_position_error: {rtol: 0.01}     # one sample, not an average: looser
  control_effort: {direction: info, rtol: 0.01}
