//! Run-steps per second of the lane path against the scalar path, in the
//! same process so that the ratio holds on a noisy machine: the shipped
//! benchmark family (model feedforward backward + PD + fuzzy with fixed
//! antecedents, Fierro–Lewis, figure eight, 60 s at Δt = 0.02, mass change
//! at 20 s; η × mass factor × k_d) with 27 and 125 rules. One element is
//! one run-step; each iteration simulates 16 runs (two lane batches).
//!
//! `cargo bench --bench lanes`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neurointerface::config::{RunConfig, ValidRunConfig};
use neurointerface::internals::{Isa, LaneRun, Portable, simulate_batch, simulate_batch_with};
use neurointerface::sim::simulate;
use std::hint::black_box;

/// Two full lane batches (`LANES` = 32).
const RUNS: usize = 64;

fn family(labels: usize) -> Vec<ValidRunConfig> {
    let etas = [0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0];
    let factors = [1.0, 1.4, 1.8, 2.2, 2.6, 2.8];
    (0..RUNS)
        .map(|n| {
            let text = format!(
                "sim: {{duration: 60.0}}\nreference: {{kind: eight}}\n\
                 disturbance: {{mass_change: {{at: 20.0, factor: {}}}}}\n\
                 controller: {{feedforward: model, pd: {{kd: [{k}, {k}, {k}]}}, fuzzy: {{labels: {labels}, eta: {}}}}}\n",
                factors[n % factors.len()],
                etas[n % etas.len()],
                k = 1.0 + 0.2 * (n % 10) as f64,
            );
            RunConfig::from_yaml_str(&text, "bench").expect("valid bench configuration")
        })
        .collect()
}

fn lanes_against_scalar(c: &mut Criterion) {
    for labels in [3, 5] {
        let configs = family(labels);
        let steps: u64 = configs.iter().map(|c| c.sim.steps() as u64).sum();
        let runs: Vec<LaneRun<'_>> = configs
            .iter()
            .map(|c| LaneRun {
                config: c,
                network: None,
            })
            .collect();
        for out in simulate_batch(&runs) {
            assert_eq!(out.expect("runs").steps, 3000, "every run completes");
        }
        let mut group = c.benchmark_group(format!("r{}", labels * labels * labels));
        group.throughput(Throughput::Elements(steps));
        group.sample_size(20);
        group.bench_function("scalar", |b| {
            b.iter(|| {
                for config in &configs {
                    black_box(simulate(black_box(config), None, &mut ()).expect("runs"));
                }
            })
        });
        for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable] {
            if !isa.available() {
                continue;
            }
            group.bench_function(format!("lanes_{isa:?}"), |b| {
                b.iter(|| black_box(simulate_batch_with::<Portable>(black_box(&runs), isa)))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, lanes_against_scalar);
criterion_main!(benches);
