# Ablation around Fig. 9: how much each term helps as the mass change grows,
# and how the fuzzy learning rate matters. 3 variants × 3 factors × 3 η = 27
# cells; η only matters where the fuzzy term is on, so the cells of the other
# two variants merge: 3 + 3 + 9 = 15 distinct runs. 30 s each.
name: ablation
description: contribution of PD and fuzzy terms vs mass-change size and fuzzy learning rate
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
record: {trajectories: false}
