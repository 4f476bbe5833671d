//! Lane batches through the binary: `runs.parquet` is the same, cell by
//! cell and bit for bit (all but `wall_ms`), whether runs go through lane
//! batches or one by one (`NEUROINTERFACE_SCALAR=1`), with `--jobs 1` or 2,
//! alone or in a full batch, in a batch of mixed durations, and with lanes
//! that diverge.

mod common;

use std::fs;
use std::path::Path;

use common::write;
use neurointerface::output::parquet::read_parquet;
use polars::prelude::*;

fn run(experiment: &Path, out_dir: &Path, jobs: &str, scalar: bool) {
    let mut cmd = common::run_command(experiment, out_dir);
    cmd.args(["--jobs", jobs, "--quiet"]);
    if scalar {
        cmd.env("NEUROINTERFACE_SCALAR", "1");
    }
    common::assert_success(&cmd.output().unwrap());
}

/// 5 η × 2 mass factors × 2 k_d × 2 durations = 40 runs of one shape: a
/// full lane batch of 32 (the 20 runs of 6 s and 12 of 4 s, so of mixed
/// durations) and one of 8. The largest η diverge under the low threshold.
const GRID: &str = "\
name: lanes
base:
  sim: {duration: 6.0, divergence_threshold: 0.3}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 2.0, factor: 2.0}}
  controller: {feedforward: model, pd: {}, fuzzy: {}}
grid:
  controller.fuzzy.eta: [0.1, 5.0, 150.0, 1.0e6, 1.0e8]
  disturbance.mass_change.factor: [1.0, 2.5]
  controller.pd.kd: [[2.0, 2.0, 2.0], [1.2, 1.2, 1.2]]
  sim.duration: [6.0, 4.0]
";

/// Every column but `wall_ms`, each value as its bits (floats) or text.
fn cells(dir: &Path) -> (Vec<String>, Vec<Vec<Option<String>>>) {
    let table = read_parquet(&dir.join("lanes/runs.parquet"))
        .unwrap()
        .drop("wall_ms")
        .unwrap();
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for column in table.columns() {
        names.push(column.name().to_string());
        let values: Vec<Option<String>> = match column.dtype() {
            DataType::Float64 => {
                let c = column.f64().unwrap();
                (0..c.len())
                    .map(|i| c.get(i).map(|x| format!("{:016x}", x.to_bits())))
                    .collect()
            }
            _ => {
                let text = column.cast(&DataType::String).unwrap();
                let c = text.str().unwrap();
                (0..c.len()).map(|i| c.get(i).map(String::from)).collect()
            }
        };
        columns.push(values);
    }
    (names, columns)
}

/// Runs whose torque overflows Σ τ² (issue 10) next to ordinary ones in one
/// shape: 3 masses (inertia alike, offset 0, the nominal model the robot's)
/// × 4 η = 12 runs in one lane batch. Mass 1e308 overflows at k = 0, 3e155
/// part-way; both must be `diverged` with null metrics on either path.
const OVERFLOW: &str = "\
name: lanes
base:
  sim: {duration: 6.0}
  reference: {kind: eight}
  robot: {offset: 0.0}
  controller: {feedforward: model, pd: {}, fuzzy: {}}
grid:
  controller.fuzzy.eta: [0.1, 5.0, 150.0, 1.0]
zip:
  - robot.mass: [10.0, 3.0e155, 1.0e308]
    robot.inertia: [5.0, 3.0e155, 1.0e308]
";

#[test]
fn runs_whose_metrics_overflow_diverge_alike_on_both_paths() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "overflow.yaml", OVERFLOW);
    let scalar = dir.path().join("scalar");
    run(&file, &scalar, "1", true);
    let (names, reference) = cells(&scalar);
    let col = |name: &str| &reference[names.iter().position(|n| n == name).unwrap()];
    let statuses: Vec<_> = col("status").iter().map(|s| s.clone().unwrap()).collect();
    assert_eq!(
        statuses.iter().filter(|s| *s == "diverged").count(),
        8,
        "{statuses:?}"
    );
    for (i, status) in statuses.iter().enumerate() {
        let effort = &col("control_effort")[i];
        if status == "diverged" {
            assert_eq!(*effort, None, "row {i}: a diverged run has null metrics");
            assert!(col("diverged_at")[i].is_some());
        } else {
            let bits = u64::from_str_radix(effort.as_deref().unwrap(), 16).unwrap();
            assert!(f64::from_bits(bits).is_finite(), "row {i}");
        }
    }
    let lanes = dir.path().join("lanes");
    run(&file, &lanes, "2", false);
    let (lane_names, got) = cells(&lanes);
    assert_eq!(lane_names, names);
    for (name, (a, b)) in names.iter().zip(reference.iter().zip(&got)) {
        assert_eq!(a, b, "column {name} differs between lanes and scalar");
    }
}

#[test]
fn lane_batches_give_the_scalar_bits_whatever_the_batching_and_threads() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "lanes.yaml", GRID);
    let scalar = dir.path().join("scalar");
    run(&file, &scalar, "1", true);
    let (names, reference) = cells(&scalar);
    assert_eq!(reference[0].len(), 40);
    let status = names.iter().position(|n| n == "status").unwrap();
    let diverged = reference[status]
        .iter()
        .filter(|s| s.as_deref() == Some("diverged"))
        .count();
    assert!(
        (1..40).contains(&diverged),
        "{diverged} runs diverged; the test wants some lanes to diverge and others not"
    );
    for jobs in ["1", "2"] {
        let lanes = dir.path().join(format!("lanes{jobs}"));
        run(&file, &lanes, jobs, false);
        let (lane_names, got) = cells(&lanes);
        assert_eq!(lane_names, names);
        for (name, (a, b)) in names.iter().zip(reference.iter().zip(&got)) {
            assert_eq!(a, b, "column {name} differs with --jobs {jobs}");
        }
    }
    // One run alone (a plan of one run stays on the scalar path): the same row.
    let alone = write(
        dir.path(),
        "alone.yaml",
        &GRID
            .replace("[0.1, 5.0, 150.0, 1.0e6, 1.0e8]", "[150.0]")
            .replace("[1.0, 2.5]", "[2.5]")
            .replace("[[2.0, 2.0, 2.0], [1.2, 1.2, 1.2]]", "[[1.2, 1.2, 1.2]]")
            .replace("[6.0, 4.0]", "[4.0]"),
    );
    let alone_dir = dir.path().join("alone");
    run(&alone, &alone_dir, "1", false);
    let (alone_names, one) = cells(&alone_dir);
    let id = alone_names.iter().position(|n| n == "run_id").unwrap();
    let row = reference[id]
        .iter()
        .position(|v| *v == one[id][0])
        .expect("the lone run is in the grid");
    for (name, column) in names.iter().zip(&reference) {
        if name == "run_index" {
            continue;
        }
        let j = alone_names.iter().position(|n| n == name).unwrap();
        assert_eq!(column[row], one[j][0], "column {name} of the lone run");
    }
}

/// The shipped benchmark grid of issue 12 (`experiments/benchmark/rules27.yaml`,
/// 1,000 runs of one shape, 27 rules), shortened to 2 s with the mass change
/// at 1 s so that the test is quick: every run gives the scalar bits.
#[test]
fn the_shipped_benchmark_grid_gives_the_scalar_bits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = fs::read_to_string(root.join("experiments/benchmark/rules27.yaml")).unwrap();
    let short = text
        .replace("name: benchmark_rules27", "name: lanes")
        .replace("sim: {duration: 60.0}", "sim: {duration: 2.0}")
        .replace("mass_change: {at: 20.0,", "mass_change: {at: 1.0,");
    assert_ne!(short, text);
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "benchmark.yaml", &short);
    let scalar = dir.path().join("scalar");
    run(&file, &scalar, "2", true);
    let lanes = dir.path().join("lanes");
    run(&file, &lanes, "2", false);
    let (names, reference) = cells(&scalar);
    let (lane_names, got) = cells(&lanes);
    assert_eq!(reference[0].len(), 1000);
    assert_eq!(lane_names, names);
    for (name, (a, b)) in names.iter().zip(reference.iter().zip(&got)) {
        assert_eq!(
            a, b,
            "column {name} differs between lanes and the scalar path"
        );
    }
}
