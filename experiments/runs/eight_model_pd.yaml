# Model-based feedforward + PD on the default figure eight (docs/model.md defaults).
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
controller:
  feedforward: model
  pd: {}
