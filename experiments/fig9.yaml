# The paper's Fig. 9 comparison (§V.B): feedforward only, + PD, + PD + adaptive
# fuzzy (η = 0.1, centres and widths fixed), tracking the figure eight while the
# robot's mass suddenly doubles at t = 20 s (the controller is not told).
# The paper gives neither the time nor the size of the change; these are ours.
# The feedforward is the paper's neurointerface (feedforward: nn, the default
# network of SPEC §7), trained once before the runs and cached in results/cache.
name: fig9
description: feedforward vs +PD vs +PD+fuzzy under a sudden mass change (paper Fig. 9)
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 20.0, factor: 2.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}      # paper §V.A
    fuzzy: {labels: 3, eta: 0.1}             # 3 labels on e_x, e_y, e_theta: 27 rules
variants:
  feedforward:      {controller.pd: null, controller.fuzzy: null}
  feedforward+pd:   {controller.fuzzy: null}
  feedforward+pd+fuzzy: {}
record: {trajectories: true, every: 5}
