# Feedforward only (Fig. 2): the nominal master model's inverse, no feedback,
# with the mass doubling at 20 s of the fuzzy experiments. Without feedback
# the robot drifts off the eight (several metres after the change).
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
