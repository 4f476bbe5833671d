# Feedforward + adaptive fuzzy compensator without PD (Fig. 6) under the mass
# doubling at 20 s. The fuzzy term learns like an integrator and adds no
# damping: it roughly halves the drift of feedforward alone but stays far
# behind feedforward + PD.
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  fuzzy:
    inputs: [e_long, e_lat, e_theta]
    range: [0.05, 0.05, 0.05]
    eta: 30.0
