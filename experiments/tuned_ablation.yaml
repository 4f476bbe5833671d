# A tuned ablation: each variant at its tuned best, not at hand-picked
# settings. At hand-picked settings (experiments/ablation.yaml) ff+pd+fuzzy
# is 5x worse than ff+pd at factor 1, because eta and the range were never
# tuned for that case: an ablation then measures the settings, not the terms.
#
# `neurointerface tune experiments/tuned_ablation.yaml` searches, for each
# variant and each mass factor (3 x 3 = 9 searches), the keys of `search.space`
# that apply to the variant: the PD gains for every variant; eta, the tied
# input range and the label count where the fuzzy term is on. Every search
# gets the same budget (4000 runs) and the same 16 search replicates (common
# random numbers: replicate r draws the same initial offset for every
# candidate of every variant). Each winner is then re-run on 20 fresh
# held-out replicates (the replicates below with seed 99), and the tuned
# variants are compared with tuned ff+pd, pair by pair, Holm-corrected.
#
# `run` on this file runs the variants at the settings written here (the
# defaults), not tuned; `report results/tuned_ablation` shows the tuned table.
name: tuned_ablation
description: ff+pd vs ff+pd+fuzzy (torque and acceleration output), each tuned on the same budget and replicates, under mass x1, x2 and x3 at 10 s
base:
  sim: {dt: 0.02, duration: 20.0}
  reference: {kind: eight}
  disturbance:
    mass_change: {at: 10.0, factor: 1.0}
  controller:
    feedforward: model
    pd: {}
grid:
  disturbance.mass_change.factor: [1.0, 2.0, 3.0]
variants:
  ff+pd: {controller.fuzzy: null}
  ff+pd+fuzzy: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}}
  ff+pd+fuzzy_accel: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05], output: acceleration}}
replicates:
  count: 16
  seed: 2026
  draw:
    # up to 5 cm and 0.05 rad off the reference at t = 0
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
analysis:
  reference: ff+pd
  metrics: [rms_position_error_after_change, rms_position_error, control_effort]
search:
  objective: rms_position_error_after_change
  method: race
  budget: 4000
  seed: 7
  space:
    # Each gain of each axis is its own dimension, on a log scale: tied gains
    # (one kp, one kd) were tried and lose a factor of 4 at factor 1, since
    # the heading wants other gains than the position.
    controller.pd.kp: {log_uniform: {lo: [0.1, 0.1, 0.1], hi: [1000.0, 1000.0, 1000.0]}}
    controller.pd.kd: {log_uniform: {lo: [0.1, 0.1, 0.1], hi: [1000.0, 1000.0, 1000.0]}}
    controller.fuzzy.eta: {log_uniform: {lo: 1.0, hi: 3000.0}}
    controller.fuzzy.range: {log_uniform: {lo: 0.005, hi: 0.5}, tied: true}
    controller.fuzzy.labels: {choice: [2, 3, 5]}
  holdout: {count: 20, seed: 99}
