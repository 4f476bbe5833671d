//! Steps per second of the per-step loop: model feedforward + PD on the
//! default 60 s figure eight (3000 steps), nothing recorded.
//!
//! `cargo bench --bench sim_loop`; criterion reports the throughput in
//! elements (= steps) per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neurointerface::config::RunConfig;
use neurointerface::sim::simulate;
use std::hint::black_box;

fn model_feedforward_and_pd(c: &mut Criterion) {
    let config = RunConfig::from_yaml_str(
        "sim: {dt: 0.02, duration: 60.0}\nreference: {kind: eight}\ncontroller: {feedforward: model, pd: {}}\n",
        "bench",
    )
    .expect("valid bench config");
    let steps = config.sim.steps() as u64;
    let mut group = c.benchmark_group("sim_loop");
    group.throughput(Throughput::Elements(steps));
    group.bench_function("model_ff_pd_eight_60s", |b| {
        b.iter(|| simulate(black_box(&config), None, &mut ()).expect("runs"))
    });
    group.finish();
}

criterion_group!(benches, model_feedforward_and_pd);
criterion_main!(benches);
