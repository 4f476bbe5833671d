# As fig9_model.yaml with the paper's fuzzy settings (docs/model.md §10 defaults:
# inputs e_x, e_y, e_theta, 3 labels, range 0.5, eta 0.1). On this plant the
# result is within 0.5 % of feedforward + PD alone.
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
  fuzzy: {}
