# Claim 3 of the reproduction: the paper leaves learning the antecedents
# (centres and widths, Eqs. 39 and 48) to future work. The project's
# antecedent learning, tested: the tuned consequent-only setting of fig9
# (robot-frame inputs, E = 5 cm, η = 150) against the same with centres and
# widths learning (η_c = 3, η_wd = 10⁶, the values of docs/fuzzy.md), and
# NN + PD as a second reference point. Mass × 2 at 20 s, 16 replicates over
# the network seed.
name: antecedents
description: consequent-only fuzzy learning vs learned centres and widths (the paper's future work), NN+PD, mass x2 at 20 s, 16 replicates over the NN seed
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 20.0, factor: 2.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
    fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05], eta: 150.0}
variants:
  consequents: {}
  antecedents: {controller.fuzzy.eta_center: 3.0, controller.fuzzy.eta_width: 1.0e6}
  nn+pd: {controller.fuzzy: null}
replicates:
  count: 16
  seed: 9
  draw:
    controller.nn.seed: seed
record: {trajectories: true, every: 10}
analysis:
  reference: consequents
  metrics: [rms_position_error_after_change, control_effort]
