//! Training the default network of docs/model.md §7: 3000 full-batch Adam epochs on
//! 6000 samples (120 s at Δt = 0.02 s), 4 → 20 tanh → 2. Target: under 2 s
//! on one core (issue 3). Training is single-threaded by design (fixed-order
//! sums, so weights are bit-identical everywhere).
//!
//! `cargo bench --bench nn_train`; the validation RMSE is printed once.

use criterion::{Criterion, criterion_group, criterion_main};
use neurointerface::config::RunConfig;
use neurointerface::control::InverseModel;
use neurointerface::control::nn::train;
use std::hint::black_box;
use std::time::Duration;

fn default_training(c: &mut Criterion) {
    let config = RunConfig::from_yaml_str("controller: {feedforward: nn}\n", "bench")
        .expect("valid bench config");
    let started = std::time::Instant::now();
    let network = train(&config).expect("trains");
    eprintln!(
        "default network: trained once in {:.2} s, {} epochs, train RMSE {:.3e} N m, validation RMSE {:.3e} N m",
        started.elapsed().as_secs_f64(),
        network.epochs_run(),
        network.train_rmse(),
        network.validation_rmse()
    );
    let mut group = c.benchmark_group("nn_train");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("default_3000_epochs_6000_samples_20_hidden", |b| {
        b.iter(|| train(black_box(&config)).expect("trains"))
    });
    group.finish();
}

criterion_group!(benches, default_training);
criterion_main!(benches);
