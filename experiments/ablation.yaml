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
  controller.fuzzy.eta: [0.03, 0.1, 0.3]
variants:
  ff:          {controller.pd: null, controller.fuzzy: null}
  ff+pd:       {controller.fuzzy: null}
  ff+pd+fuzzy: {controller.fuzzy: {labels: 3}}
record: {trajectories: false}
