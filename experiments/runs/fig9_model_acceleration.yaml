# As fig9_model.yaml with the acceleration-output compensator of Fig. 7
# (tau_FZ = T_I u). Its learning signal and output both pass through T_I
# (entries ~0.25), so eta must be ~16x larger for the same effect.
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
  fuzzy:
    inputs: [e_long, e_lat, e_theta]
    range: [0.05, 0.05, 0.05]
    output: acceleration
    eta: 2400.0
