# The paper's Fig. 9 (§V.B): the neurointerface with PD, without and with the
# adaptive fuzzy compensator, while the robot's mass suddenly doubles at
# t = 20 s (the controller is not told; the paper gives neither the time nor
# the size of the change, these are ours).
#
# nn+pd+fuzzy_paper uses the paper's settings (inputs e_x, e_y, e_theta,
# 3 labels, range 0.5, eta 0.1, centres and widths fixed). On this plant they
# change almost nothing: the output Jacobian (Eq. 23) carries dt^2 = 4e-4, so
# eta = 0.1 moves the consequents by ~1e-6 N m per step.
# nn+pd+fuzzy_tuned uses robot-frame inputs, 3 labels, and the eta and range
# that `neurointerface tune experiments/fig9_tune.yaml` found (race, seed 7,
# 1560 runs on these 8 network seeds; held-out on 8 other seeds: 10.4 mm RMS
# after the change), rounded to 3 significant digits: eta = 608, range =
# 20.3 mm. They cut the error after the change by about 90 % against nn+pd,
# at the same control effort as the hand-picked settings used before the
# search (a 5 cm range and eta = 150: about 75 %).
#
# 8 replicates over the network's seed: replicate r trains the same network
# for every variant (common random numbers), so each fuzzy variant is
# compared with NN + PD pair by pair, with a confidence interval over the
# networks (8 pairs can reach Wilcoxon p = 2/2^8 < 0.05; 5 could not).
name: fig9
description: NN+PD vs NN+PD+fuzzy under a sudden doubling of the mass at t = 20 s (paper Fig. 9), 8 replicates over the NN seed
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 20.0, factor: 2.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}      # paper §V.A
variants:
  nn+pd: {}
  nn+pd+fuzzy_paper:
    controller.fuzzy: {inputs: [e_x, e_y, e_theta], labels: 3, range: [0.5, 0.5, 0.5], eta: 0.1}
  nn+pd+fuzzy_tuned:
    controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.0203, 0.0203, 0.0203], eta: 608.0}   # from experiments/fig9_tune.yaml
replicates:
  count: 8
  seed: 9
  draw:
    controller.nn.seed: seed
record: {trajectories: true, every: 5}
analysis:
  reference: nn+pd
  metrics: [rms_position_error_after_change, rms_position_error, control_effort]
