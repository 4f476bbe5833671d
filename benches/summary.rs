//! Summarising 100,000 runs: a synthetic `runs.parquet` frame of 1,000
//! groups (10 variants × 100 mass factors) × 100 replicates, every docs/model.md §12
//! metric, 1 % of the runs diverged (null metrics), grouped by variant and
//! factor ([`neurointerface::output::summary::summarize`]). Target: < 1 s.
//!
//! `cargo bench --bench summary`

use criterion::{Criterion, criterion_group, criterion_main};
use neurointerface::metrics::Metrics;
use neurointerface::output::summary::summarize;
use polars::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const VARIANTS: usize = 10;
const FACTORS: usize = 100;
const REPLICATES: usize = 100;

fn runs() -> DataFrame {
    let n = VARIANTS * FACTORS * REPLICATES;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let variant: Vec<String> = (0..n)
        .map(|i| format!("variant-{}", i / (FACTORS * REPLICATES)))
        .collect();
    let factor: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i / REPLICATES) % FACTORS) as f64 / 50.0)
        .collect();
    let replicate: Vec<i64> = (0..n).map(|i| (i % REPLICATES) as i64).collect();
    let diverged: Vec<bool> = (0..n).map(|_| rng.random::<f64>() < 0.01).collect();
    let status: Vec<&str> = diverged
        .iter()
        .map(|&d| if d { "diverged" } else { "ok" })
        .collect();
    let mut columns = vec![
        Column::new(
            "run_id".into(),
            (0..n).map(|i| format!("{i:016x}")).collect::<Vec<_>>(),
        ),
        Column::new("run_index".into(), (0..n as u64).collect::<Vec<_>>()),
        Column::new("variant".into(), variant),
        Column::new("replicate".into(), replicate),
        Column::new("disturbance.mass_change.factor".into(), factor),
        Column::new("status".into(), status),
    ];
    for metric in &Metrics::TABLE {
        let values: Vec<Option<f64>> = diverged
            .iter()
            .map(|&d| (!d).then(|| rng.random::<f64>()))
            .collect();
        columns.push(Column::new(metric.name.into(), values));
    }
    DataFrame::new(n, columns).expect("a valid frame")
}

fn summary_of_100k_runs(c: &mut Criterion) {
    let frame = runs();
    let by = [
        "variant".to_string(),
        "disturbance.mass_change.factor".to_string(),
    ];
    let summary = summarize(&frame, &by).expect("summarised");
    assert_eq!(summary.height(), VARIANTS * FACTORS);
    let mut group = c.benchmark_group("summary");
    group.sample_size(10);
    group.bench_function("100k_runs_1000_groups_12_metrics", |b| {
        b.iter(|| summarize(black_box(&frame), &by).expect("summarised"))
    });
    group.finish();
}

criterion_group!(benches, summary_of_100k_runs);
criterion_main!(benches);
