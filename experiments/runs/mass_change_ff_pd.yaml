# Feedforward + PD (Figs. 2, 4) under the mass doubling at 20 s: the baseline
# the fuzzy compensator is compared against (rms error after the change ≈ 0.094 m).
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
