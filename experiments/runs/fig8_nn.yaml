# Fig. 8 of the paper: the neurointerface (NN feedforward, docs/model.md §7) with the
# PD compensator (k_p = 1, k_d = 2, paper §V.A) on the figure eight, a
# reference the network was never trained on (it learns from sinusoidal
# torques on the master model). The first run trains the network (a few
# seconds) and caches it in <--cache>/nn/<key>.json; later runs load it.
# Drop `pd` to see the feedforward alone drift (about 2 m RMS over 60 s).
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
controller:
  feedforward: nn
  pd: {kp: [1.0, 1.0, 1.0], kd: [2.0, 2.0, 2.0]}
  nn:
    hidden: [20]
    features: taps
    epochs: 3000
    learning_rate: 0.01
    target_mse: 0.0
    init_range: 0.5
    seed: 1
    training:
      duration: 120.0
      right: {amplitude: [0.25, 0.125], period: [7.0, 3.1], phase: [0.0, 0.0]}
      left: {amplitude: [0.25, 0.125], period: [5.0, 2.3], phase: [1.0, 0.0]}
