# The paper's Fig. 9 setting under every reading of Eq. 23 (issue 22).
#
# Setup (paper §V.B): NN feedforward + PD (k_p = 1, k_d = 2), the mass
# doubles at t = 20 s, world-frame fuzzy inputs [e_x, e_y, e_theta], 3
# labels, and the paper's η = 0.1 fixed. What the paper leaves open is
# varied, each crossed with the others:
#   - controller.fuzzy.jacobian_dt p ∈ {2, 1, 0}: the power of Δt in the
#     output Jacobian G (2 = Eq. 23 as printed; 1 = one Euler step of
#     ∂q̇/∂τ; 0 = none), a grid axis;
#   - controller.fuzzy.length_unit ∈ {m, cm, mm}: the unit the term works in;
#   - the input range E ∈ {0.5, 0.05, 0.005} m, written in the unit
#     (range [E·s, E·s, E]: the heading range E rad is not a length);
#   - the remark under Eq. 23 (η' = η/(m r)): η = 0.1/(m̂ r̂) = 0.1/(10 ×
#     0.05) = 0.2 in metres, the `etaprime_*` variants.
# The reference is NN + PD (no fuzzy term): it does not depend on p, so its
# cells merge into one run per replicate and pair with every reading.
#
# 16 replicates over the network seed (common random numbers: replicate r
# trains one network, used by every variant). 1 + 12 × 3 = 37 runs per
# replicate, 592 runs of 60 s. The family is 36 comparisons × 2 metrics =
# 72 tests under Holm: a verdict needs a raw p below 0.05/72 = 7·10⁻⁴, and
# 16 pairs reach 2/2¹⁶ = 3·10⁻⁵.
name: fig9_readings
description: the paper's Fig. 9 setting (NN+PD, mass x2 at 20 s, world-frame inputs, 3 labels, eta 0.1) under every reading of Eq. 23, 16 replicates over the NN seed
base:
  sim: {dt: 0.02, duration: 60.0}
  reference: {kind: eight, size: 2.0, period: 40.0}
  disturbance:
    mass_change: {at: 20.0, factor: 2.0}
  controller:
    feedforward: nn
    pd: {kp: [1, 1, 1], kd: [2, 2, 2]}
    fuzzy: {inputs: [e_x, e_y, e_theta], labels: 3, eta: 0.1}
grid:
  controller.fuzzy.jacobian_dt: [2, 1, 0]
variants:
  nn+pd: {controller.fuzzy: null}
  m_E0.5: {controller.fuzzy.length_unit: m, controller.fuzzy.range: [0.5, 0.5, 0.5]}
  m_E0.05: {controller.fuzzy.length_unit: m, controller.fuzzy.range: [0.05, 0.05, 0.05]}
  m_E0.005: {controller.fuzzy.length_unit: m, controller.fuzzy.range: [0.005, 0.005, 0.005]}
  cm_E0.5: {controller.fuzzy.length_unit: cm, controller.fuzzy.range: [50, 50, 0.5]}
  cm_E0.05: {controller.fuzzy.length_unit: cm, controller.fuzzy.range: [5, 5, 0.05]}
  cm_E0.005: {controller.fuzzy.length_unit: cm, controller.fuzzy.range: [0.5, 0.5, 0.005]}
  mm_E0.5: {controller.fuzzy.length_unit: mm, controller.fuzzy.range: [500, 500, 0.5]}
  mm_E0.05: {controller.fuzzy.length_unit: mm, controller.fuzzy.range: [50, 50, 0.05]}
  mm_E0.005: {controller.fuzzy.length_unit: mm, controller.fuzzy.range: [5, 5, 0.005]}
  etaprime_m_E0.5: {controller.fuzzy.eta: 0.2, controller.fuzzy.range: [0.5, 0.5, 0.5]}
  etaprime_m_E0.05: {controller.fuzzy.eta: 0.2, controller.fuzzy.range: [0.05, 0.05, 0.05]}
  etaprime_m_E0.005: {controller.fuzzy.eta: 0.2, controller.fuzzy.range: [0.005, 0.005, 0.005]}
replicates:
  count: 16
  seed: 9
  draw:
    controller.nn.seed: seed
record: {trajectories: true, every: 10}
analysis:
  reference: nn+pd
  group_by: [variant, controller.fuzzy.jacobian_dt]
  metrics: [rms_position_error_after_change, control_effort]
  pivot: {rows: variant, columns: controller.fuzzy.jacobian_dt, metric: rms_position_error_after_change}
  best: {metric: rms_position_error_after_change}
  plots: {lines: false, heatmap: none}
