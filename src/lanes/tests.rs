//! The lanes against the scalar loop, bit for bit, with every instruction
//! set (both use the portable functions of `crate::math`).

use std::sync::Arc;

use super::*;
use crate::config::{RunConfig, ValidRunConfig};
use crate::control::InverseModel;
use crate::sim::{RunStatus, simulate};

fn config(yaml: &str) -> RunConfig {
    RunConfig::from_yaml_str(yaml, "test")
        .expect("valid test configuration")
        .into_inner()
}

fn valid(config: RunConfig) -> ValidRunConfig {
    config.validate().expect("valid test configuration")
}

/// Every number of an outcome as bits (so that −0 ≠ +0 and NaN = NaN).
fn bits(o: &RunOutcome) -> (RunStatus, Option<u64>, usize, Vec<Option<u64>>) {
    (
        o.status,
        o.diverged_at.map(f64::to_bits),
        o.steps,
        o.metrics
            .values()
            .iter()
            .map(|v| v.map(f64::to_bits))
            .collect(),
    )
}

/// Each run through the lanes (every instruction set) against `simulate`.
fn assert_same_as_scalar(configs: &[RunConfig], network: Option<Arc<dyn InverseModel>>) {
    let configs: Vec<ValidRunConfig> = configs.iter().cloned().map(valid).collect();
    let runs: Vec<LaneRun<'_>> = configs
        .iter()
        .map(|c| LaneRun {
            config: c,
            network: network.clone(),
        })
        .collect();
    let scalar: Vec<_> = configs
        .iter()
        .map(|c| simulate(c, network.clone(), &mut ()).expect("scalar run"))
        .collect();
    for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable] {
        let lanes = simulate_batch_with::<Portable>(&runs, isa);
        for (i, (l, s)) in lanes.iter().zip(&scalar).enumerate() {
            let l = l.as_ref().expect("lane run");
            assert_eq!(
                bits(l),
                bits(s),
                "run {i} with {isa:?}: lanes {l:?}\nscalar {s:?}"
            );
        }
    }
}

const BENCH: &str = "
sim: {duration: 6.0}
reference: {kind: eight}
disturbance: {mass_change: {at: 2.0, factor: 2.0}}
controller: {feedforward: model, pd: {}, fuzzy: {}}
";

/// The benchmark family: η × mass factor × k_d, shortened; `count` runs
/// cycling through 11 settings, each with its own initial offset.
fn bench_grid(extra: &str, count: usize) -> Vec<RunConfig> {
    let settings = [
        (0.1, 1.0, 1.0),
        (6.0, 2.8, 2.8),
        (150.0, 2.0, 1.4),
        (1.5, 1.4, 2.2),
        (3.0, 2.6, 1.0),
        (0.5, 1.2, 2.6),
        (5.0, 1.8, 1.6),
        (2.0, 2.2, 2.0),
        (4.0, 1.6, 1.2),
        (1.0, 2.4, 2.4),
        (0.2, 1.0, 1.8),
    ];
    (0..count)
        .map(|n| {
            let (eta, factor, kd) = settings[n % settings.len()];
            let mut c = config(&format!("{BENCH}{extra}"));
            c.controller.fuzzy.as_mut().unwrap().eta = eta;
            c.disturbance.mass_change.as_mut().unwrap().factor = factor;
            c.disturbance.mass_change.as_mut().unwrap().inertia_factor = Some(factor);
            c.controller.pd.as_mut().unwrap().kd = [kd; 3];
            c.initial.offset = [0.01 * (n % 7) as f64, -0.005 * (n % 5) as f64, 0.02];
            c
        })
        .collect()
}

#[test]
fn benchmark_shape_matches_the_scalar_loop_in_full_and_partial_batches() {
    // One full batch and a partial one.
    assert_same_as_scalar(&bench_grid("", LANES + 5), None);
    // Alone.
    assert_same_as_scalar(&bench_grid("", 1), None);
}

/// Batches of 8 or fewer runs take an 8-lane kernel, of 9 to 16 a 16-lane
/// one, larger ones 32 lanes: each width at its edges, against the scalar loop.
#[test]
fn every_kernel_width_matches_the_scalar_loop() {
    for count in [
        2,
        NARROW_LANES,
        NARROW_LANES + 1,
        HALF_LANES,
        HALF_LANES + 1,
    ] {
        assert_same_as_scalar(&bench_grid("", count), None);
    }
}

#[test]
fn mixed_durations_and_a_diverging_lane() {
    let mut runs = bench_grid("", LANES);
    runs[1].sim.duration = 2.5;
    runs[3].sim.duration = 0.04;
    runs[5].sim.duration = 7.3;
    // η = 10⁵ diverges within a few seconds (README); threshold lowered so it does so early.
    runs[6].controller.fuzzy.as_mut().unwrap().eta = 1e7;
    runs[6].sim.divergence_threshold = 0.05;
    // Diverges at once: the initial error is beyond the threshold.
    runs[7].initial.offset = [2.0, 0.0, 0.0];
    runs[7].sim.divergence_threshold = 1.0;
    let scalar: Vec<_> = runs
        .iter()
        .map(|c| simulate(&valid(c.clone()), None, &mut ()).unwrap())
        .collect();
    assert_eq!(scalar[6].status, RunStatus::Diverged, "{:?}", scalar[6]);
    assert_eq!(scalar[7].status, RunStatus::Diverged);
    assert_eq!(scalar[7].steps, 0);
    assert_same_as_scalar(&runs, None);
}

/// A lane whose torque overflows Σ τ² (issue 10: `robot: {mass: 1e308,
/// inertia: 1e308, offset: 0}`) diverges at the step where it happens, with
/// null metrics, on both paths; the other lanes of its batch are untouched.
#[test]
fn lanes_whose_torque_overflows_the_metrics_diverge_like_the_scalar_loop() {
    let mut runs = bench_grid("", 12);
    let huge = |c: &mut RunConfig, mass: f64| {
        c.robot.mass = mass;
        c.robot.inertia = mass;
        c.robot.offset = 0.0;
        c.controller.nominal.mass = Some(mass);
        c.controller.nominal.inertia = Some(mass);
        c.disturbance.mass_change.as_mut().unwrap().factor = 1.0;
        c.disturbance.mass_change.as_mut().unwrap().inertia_factor = Some(1.0);
    };
    // Overflows at once: |τ| ≈ 4e305, τ² = inf at k = 0.
    huge(&mut runs[2], 1e308);
    // Finite torques (|τ| < 1e154) whose sum of squares overflows later on.
    huge(&mut runs[5], 3e155);
    let scalar: Vec<_> = runs
        .iter()
        .map(|c| simulate(&valid(c.clone()), None, &mut ()).unwrap())
        .collect();
    assert_eq!(scalar[2].status, RunStatus::Diverged, "{:?}", scalar[2]);
    assert_eq!((scalar[2].steps, scalar[2].diverged_at), (0, Some(0.0)));
    assert_eq!(scalar[2].metrics, crate::metrics::Metrics::default());
    assert_eq!(scalar[5].status, RunStatus::Diverged, "{:?}", scalar[5]);
    assert!(
        scalar[5].steps > 0 && scalar[5].steps < 300,
        "{:?}",
        scalar[5]
    );
    assert_eq!(scalar[5].metrics, crate::metrics::Metrics::default());
    for (i, s) in scalar.iter().enumerate() {
        if i != 2 && i != 5 {
            assert_eq!(s.status, RunStatus::Ok, "run {i}: {s:?}");
        }
    }
    assert_same_as_scalar(&runs, None);
}

#[test]
fn robot_frame_inputs_acceleration_output_other_label_counts() {
    for extra in [
        "controller: {feedforward: model, pd: {}, fuzzy: {inputs: [e_long, e_lat, e_theta], range: [0.05, 0.04, 0.06]}}\n",
        "controller: {feedforward: model, pd: {}, fuzzy: {labels: 5, output: acceleration}}\n",
        "controller: {feedforward: model, pd: {}, fuzzy: {labels: 1, inputs: [e_long, e_theta]}}\n",
        "controller: {feedforward: model, pd: {}, fuzzy: {labels: 7, inputs: [de_x, de_y, de_theta, e_x]}}\n",
        "controller: {feedforward: model, pd: {}, fuzzy: {labels: 2, inputs: [e_y]}}\n",
        // More labels than the vectorised recurrence holds: lane by lane.
        "controller: {feedforward: model, pd: {}, fuzzy: {labels: 17, inputs: [e_x, e_theta]}}\n",
    ] {
        // The base's controller line replaced by this one.
        let base = BENCH.replace(
            "controller: {feedforward: model, pd: {}, fuzzy: {}}\n",
            extra,
        );
        let mut v = Vec::new();
        for (n, eta) in [0.1, 150.0, 2400.0, 30.0, 1.0].into_iter().enumerate() {
            let mut c = config(&base);
            c.controller.fuzzy.as_mut().unwrap().eta = eta;
            c.initial.offset = [0.02 * n as f64, 0.01, -0.03 * n as f64];
            v.push(c);
        }
        assert_same_as_scalar(&v, None);
    }
}

#[test]
fn other_shapes_plants_references_limits_and_numbers() {
    let cases = [
        // PD only, consistent plant, circle, lookahead, zero start velocity.
        "robot: {model: consistent}\nreference: {kind: circle}\ninitial: {velocity: zero}\ncontroller: {feedforward: model, feedforward_timing: lookahead, pd: {kp: [2, 1, 3]}}\n",
        // Feedforward only, sine, friction.
        "robot: {viscous_friction: [0.1, 0.05]}\nreference: {kind: sine}\ncontroller: {feedforward: model}\n",
        // No feedforward, torque limit, line.
        "reference: {kind: line}\ncontroller: {feedforward: none, pd: {}, fuzzy: {eta: 5.0}, torque_limit: 0.3}\n",
        // Nominal parameters off the true ones.
        "controller: {nominal: {mass: 12.0, inertia: 6.0}, pd: {}, fuzzy: {eta: 10.0}}\n",
    ];
    for case in cases {
        let mut v = Vec::new();
        for n in 0..5 {
            let mut c = config(&format!("sim: {{duration: 4.0}}\n{case}"));
            c.robot.mass = 10.0 + 0.5 * n as f64;
            c.robot.offset = 0.1 + 0.01 * n as f64;
            c.sim.dt = [0.02, 0.01, 0.02, 0.05, 0.02][n];
            c.initial.offset = [0.01 * n as f64, 0.0, 0.01];
            v.push(c);
        }
        assert_same_as_scalar(&v, None);
    }
}

#[test]
fn mixed_references_share_a_batch() {
    let mut v = Vec::new();
    for (n, kind) in ["eight", "circle", "line", "sine", "eight"]
        .iter()
        .enumerate()
    {
        let mut c = config(&format!(
            "sim: {{duration: 3.0}}\nreference: {{kind: {kind}}}\ncontroller: {{pd: {{}}, fuzzy: {{}}}}\n"
        ));
        c.controller.fuzzy.as_mut().unwrap().eta = 10.0 * n as f64;
        v.push(c);
    }
    if let crate::config::ReferenceConfig::Eight { size, .. } = &mut v[4].reference {
        *size = 3.0;
    }
    assert_same_as_scalar(&v, None);
}

#[test]
fn nn_feedforward_with_a_shared_network() {
    let base = "sim: {duration: 4.0}\ncontroller:\n  feedforward: nn\n  nn: {hidden: [6], epochs: 50, training: {duration: 10.0}}\n  pd: {}\n  fuzzy: {}\n";
    let first = config(base);
    let network: Arc<dyn InverseModel> =
        Arc::new(crate::control::nn::train(&valid(first.clone())).expect("small network trains"));
    let mut v = Vec::new();
    for n in 0..6 {
        let mut c = first.clone();
        c.controller.fuzzy.as_mut().unwrap().eta = n as f64;
        if n == 4 {
            c.reference = crate::config::ReferenceConfig::Circle {
                speed: 0.5,
                radius: 2.0,
            };
        }
        v.push(c);
    }
    assert_same_as_scalar(&v, Some(network));
}

#[test]
fn runs_the_lanes_cannot_take_are_simulated_alone() {
    let good = valid(config(BENCH));
    let mut learning = config(BENCH);
    learning.controller.fuzzy.as_mut().unwrap().eta_center = 1.0;
    let learning = valid(learning);
    let mut nn = config(BENCH);
    nn.controller.feedforward = crate::config::FeedforwardKind::Nn;
    let nn = valid(nn);
    let mut other_shape = config(BENCH);
    other_shape.controller.pd = None;
    let other_shape = valid(other_shape);
    let all = [&good, &learning, &nn, &other_shape, &good];
    let runs = all.map(|c| LaneRun {
        config: c,
        network: None,
    });
    let out = simulate_batch(&runs);
    for (c, o) in all.iter().zip(&out) {
        let alone = simulate(c, None, &mut ());
        match (o, &alone) {
            (Ok(a), Ok(b)) => assert_eq!(bits(a), bits(b)),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            _ => panic!("{o:?} against {alone:?}"),
        }
    }
    assert!(out[2].is_err(), "nn without a network");
    assert_eq!(LaneShape::of(&learning), None);
}

/// The reference kinds, one lane each in the enumerated batches below.
const REFERENCES: [&str; 4] = ["line", "circle", "eight", "sine"];

/// Every option of every term against the scalar loop, by enumeration:
/// feedforward none / model / nn × its timing × PD on or off × the fuzzy
/// term off or on with torque or acceleration output × both plants × a
/// torque limit or none × a mass change or none × both initial velocities.
/// Each batch holds one lane per reference kind, and numbers that differ
/// from lane to lane (mass, offset, gains, η, initial offset).
#[test]
fn every_combination_of_options_matches_the_scalar_loop() {
    let nn = "  nn: {hidden: [4], epochs: 20, training: {duration: 4.0}}\n";
    let trained = config(&format!("controller:\n  feedforward: nn\n{nn}"));
    let network: Arc<dyn InverseModel> =
        Arc::new(crate::control::nn::train(&valid(trained)).expect("small network trains"));
    let mut cases = 0;
    for feedforward in ["none", "model", "nn"] {
        for timing in ["backward", "lookahead"] {
            for pd in [false, true] {
                for fuzzy in [None, Some("torque"), Some("acceleration")] {
                    for plant in ["fierro_lewis", "consistent"] {
                        for limit in [false, true] {
                            for change in [false, true] {
                                for velocity in ["reference", "zero"] {
                                    let mut yaml = format!(
                                        "sim: {{duration: 1.0}}\nrobot: {{model: {plant}}}\n\
                                         initial: {{velocity: {velocity}}}\ncontroller:\n  \
                                         feedforward: {feedforward}\n  feedforward_timing: {timing}\n{nn}"
                                    );
                                    if pd {
                                        yaml += "  pd: {kp: [2, 1, 3]}\n";
                                    }
                                    if let Some(output) = fuzzy {
                                        yaml += &format!(
                                            "  fuzzy: {{output: {output}, inputs: [e_long, e_lat, de_theta]}}\n"
                                        );
                                    }
                                    if limit {
                                        yaml += "  torque_limit: 0.05\n";
                                    }
                                    if change {
                                        yaml +=
                                            "disturbance: {mass_change: {at: 0.5, factor: 1.8}}\n";
                                    }
                                    let runs: Vec<RunConfig> = REFERENCES
                                        .iter()
                                        .enumerate()
                                        .map(|(n, kind)| {
                                            let mut c = config(&format!(
                                                "{yaml}reference: {{kind: {kind}}}\n"
                                            ));
                                            let x = n as f64;
                                            c.robot.mass = 10.0 + 0.7 * x;
                                            c.robot.offset = 0.1 + 0.02 * x;
                                            c.initial.offset = [0.02 * x, -0.01 * x, 0.05];
                                            if let Some(p) = c.controller.pd.as_mut() {
                                                p.kd = [1.0 + 0.3 * x; 3];
                                            }
                                            if let Some(f) = c.controller.fuzzy.as_mut() {
                                                f.eta = 40.0 * (x + 1.0);
                                            }
                                            c
                                        })
                                        .collect();
                                    assert_same_as_scalar(&runs, Some(network.clone()));
                                    cases += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    assert_eq!(cases, 3 * 2 * 2 * 3 * 2 * 2 * 2 * 2);
}

/// Every fuzzy input alone, every label count of the vectorised recurrence
/// and one past it, both outputs; then every input at once.
#[test]
fn every_fuzzy_input_label_count_and_output_matches_the_scalar_loop() {
    let base = "sim: {duration: 1.0}\ndisturbance: {mass_change: {at: 0.4, factor: 2.0}}\n";
    let batch = |fuzzy: &str| -> Vec<RunConfig> {
        REFERENCES
            .iter()
            .enumerate()
            .map(|(n, kind)| {
                let mut c = config(&format!(
                    "{base}reference: {{kind: {kind}}}\ncontroller: {{pd: {{}}, fuzzy: {fuzzy}}}\n"
                ));
                let x = n as f64;
                c.controller.fuzzy.as_mut().unwrap().eta = 100.0 * (x + 0.5);
                c.initial.offset = [0.03 * x, -0.02 * x, 0.1 * x];
                c
            })
            .collect()
    };
    for input in crate::config::FuzzyInput::NAMES {
        for labels in 1..=17 {
            for output in ["torque", "acceleration"] {
                assert_same_as_scalar(
                    &batch(&format!(
                        "{{inputs: [{input}], labels: {labels}, output: {output}, range: [0.08]}}"
                    )),
                    None,
                );
            }
        }
    }
    let all = crate::config::FuzzyInput::NAMES.join(", ");
    for output in ["torque", "acceleration"] {
        assert_same_as_scalar(
            &batch(&format!("{{inputs: [{all}], labels: 2, output: {output}}}")),
            None,
        );
    }
}

/// Every reading of Eq. 23 (`jacobian_dt` × `length_unit`, both outputs),
/// robot- and world-frame length inputs and a rate input, lanes mixing
/// readings in one batch: the lane path gives the scalar bits.
#[test]
fn every_reading_of_eq_23_matches_the_scalar_loop() {
    let base = "sim: {duration: 1.5}\ndisturbance: {mass_change: {at: 0.5, factor: 2.0}}\n";
    let readings: Vec<(u32, &str)> = [2u32, 1, 0]
        .into_iter()
        .flat_map(|p| ["m", "cm", "mm"].map(move |u| (p, u)))
        .collect();
    for output in ["torque", "acceleration"] {
        for inputs in ["[e_x, e_y, e_theta]", "[e_long, e_lat, de_x, de_y]"] {
            // One batch per reading, one lane per reference kind.
            for &(p, unit) in &readings {
                let batch: Vec<RunConfig> = REFERENCES
                    .iter()
                    .enumerate()
                    .map(|(n, kind)| {
                        let mut c = config(&format!(
                            "{base}reference: {{kind: {kind}}}\ncontroller: {{pd: {{}}, fuzzy: \
                             {{inputs: {inputs}, labels: 3, output: {output}, \
                             jacobian_dt: {p}, length_unit: {unit}}}}}\n"
                        ));
                        let x = n as f64;
                        c.controller.fuzzy.as_mut().unwrap().eta = 0.1 + 50.0 * x;
                        c.initial.offset = [0.03 * x, -0.02 * x, 0.1 * x];
                        c
                    })
                    .collect();
                assert_same_as_scalar(&batch, None);
            }
            // Every reading in one batch, lane by lane.
            let mixed: Vec<RunConfig> = readings
                .iter()
                .enumerate()
                .map(|(n, &(p, unit))| {
                    let mut c = config(&format!(
                        "{base}controller: {{pd: {{}}, fuzzy: {{inputs: {inputs}, labels: 2, \
                         output: {output}, jacobian_dt: {p}, length_unit: {unit}}}}}\n"
                    ));
                    c.controller.fuzzy.as_mut().unwrap().eta = 0.1 * (n as f64 + 1.0);
                    c.initial.offset = [0.01 * n as f64, 0.0, 0.02];
                    c
                })
                .collect();
            assert_same_as_scalar(&mixed, None);
        }
    }
}
