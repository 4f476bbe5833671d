# Feedforward + PD + adaptive fuzzy compensator (Fig. 5, paper §V.B) under the
# mass doubling at 20 s. The paper's settings (inputs e_x, e_y, e_theta,
# range 0.5, eta 0.1) change almost nothing on this plant: the output Jacobian
# carries dt^2 = 4e-4, so eta 0.1 moves the consequents by ~1e-6 N m per step.
# Robot-frame inputs, a narrow range (the compensator saturates at 5 cm) and
# eta 150 cut the rms error after the change from 0.094 m to 0.019 m
# (README, "Adaptive fuzzy compensator").
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
  fuzzy:
    inputs: [e_long, e_lat, e_theta]
    labels: 3
    range: [0.05, 0.05, 0.05]
    output: torque
    eta: 150.0
