//! Steps per second of the full simulation loop (docs/model.md §11): model
//! feedforward + PD, with and without the adaptive fuzzy compensator
//! (docs/model.md §10) at r = 27, 125, 343 rules (3 inputs, ℓ = 3, 5, 7), on a 60 s
//! figure eight (3000 steps of Δt = 0.02 s). Criterion reports the
//! throughput in elements/s, one element being one step.
//!
//! `cargo bench --bench fuzzy_step`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use neurointerface::config::{FuzzyConfig, FuzzyInput, RunConfig, ValidRunConfig};
use neurointerface::internals::{Compensator, StepContext, fuzzy_term};
use neurointerface::sim::simulate;

const BASE: &str = "
sim: {dt: 0.02, duration: 60.0}
reference: {kind: eight, size: 2.0, period: 40.0}
disturbance:
  mass_change: {at: 20.0, factor: 2.0}
controller:
  feedforward: model
  pd: {}
";

/// The settings of `experiments/runs/fig9_model.yaml` (every run completes its
/// 3000 steps, so steps/s is not inflated by an early divergence).
const TUNED: &str = "inputs: [e_long, e_lat, e_theta], range: [0.05, 0.05, 0.05]";

fn config(fuzzy: &str) -> ValidRunConfig {
    let text = format!("{BASE}{fuzzy}");
    RunConfig::from_yaml_str(&text, "bench").expect("bench configuration is valid")
}

fn loop_throughput(c: &mut Criterion) {
    let mut cases = vec![("pd_only".to_string(), config(""))];
    for labels in [3, 5, 7] {
        cases.push((
            format!("pd_fuzzy_r{}", labels * labels * labels),
            config(&format!(
                "  fuzzy: {{{TUNED}, labels: {labels}, eta: 150.0}}\n"
            )),
        ));
    }
    // Antecedent learning uses the per-rule path (r exponentials per step).
    cases.push((
        "pd_fuzzy_r27_antecedents_learn".to_string(),
        config(&format!(
            "  fuzzy: {{{TUNED}, labels: 3, eta: 150.0, eta_center: 3.0, eta_width: 1.0e6}}\n"
        )),
    ));
    let steps = cases[0].1.sim.steps() as u64;
    let mut group = c.benchmark_group("sim_loop");
    group.throughput(Throughput::Elements(steps));
    for (name, cfg) in &cases {
        let outcome = simulate(cfg, None, &mut ()).expect("run builds");
        assert_eq!(outcome.steps as u64, steps, "{name} must run every step");
        group.bench_function(name.as_str(), |b| {
            b.iter(|| simulate(std::hint::black_box(cfg), None, &mut ()).expect("run builds"))
        });
    }
    group.finish();
}

/// The fuzzy term alone: `torque` (output, then learning) on 3000 synthetic
/// steps, without the rest of the loop. The term is built from a validated
/// configuration (the default robot, Δt = 0.02 s) through `internals`.
fn term_throughput(c: &mut Criterion) {
    // The nominal master model of the default robot, the one every term below gets.
    let (_, master) = fuzzy_term(&config("  fuzzy: {}\n")).expect("has a fuzzy term");
    let steps: Vec<StepContext<'_>> = (0..3000)
        .map(|k| {
            let t = k as f64 * 0.02;
            StepContext {
                dt: 0.02,
                q: Vector3::new(t.cos(), t.sin(), 0.3 * t),
                error: Vector3::new(
                    0.04 * t.sin(),
                    0.03 * (0.7 * t).cos(),
                    0.02 * (1.3 * t).sin(),
                ),
                error_rate: Vector3::new(
                    0.04 * t.cos(),
                    -0.02 * (0.7 * t).sin(),
                    0.03 * (1.3 * t).cos(),
                ),
                velocity_now: Vector2::zeros(),
                velocity_previous: Vector2::zeros(),
                master: &master,
            }
        })
        .collect();
    let mut group = c.benchmark_group("fuzzy_term");
    group.throughput(Throughput::Elements(steps.len() as u64));
    for (labels, eta_center, eta_width) in [
        (3, 0.0, 0.0),
        (5, 0.0, 0.0),
        (7, 0.0, 0.0),
        (3, 3.0, 1e6),
        (7, 3.0, 1e6),
    ] {
        let mut run = RunConfig::default();
        run.controller.fuzzy = Some(FuzzyConfig {
            inputs: vec![FuzzyInput::ELong, FuzzyInput::ELat, FuzzyInput::ETheta],
            labels,
            range: Some(vec![0.05; 3]),
            eta: 150.0,
            eta_center,
            eta_width,
            ..FuzzyConfig::default()
        });
        let run = run.validate().expect("valid bench configuration");
        let learns = if eta_center > 0.0 {
            "_antecedents_learn"
        } else {
            ""
        };
        let name = format!("r{}{learns}", labels * labels * labels);
        let (fresh, term_master) = fuzzy_term(&run).expect("has a fuzzy term");
        assert_eq!(term_master, master);
        group.bench_function(name.as_str(), |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |fz| {
                    let mut acc = Vector2::zeros();
                    for st in &steps {
                        acc += fz.torque(st);
                    }
                    acc
                },
                criterion::BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, loop_throughput, term_throughput);
criterion_main!(benches);
