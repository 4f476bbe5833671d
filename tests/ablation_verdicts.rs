//! Issue 20: verdicts a reviewer cannot fault. The reproductions F1–F4 of
//! the issue (pairing that survives dedupe, every declared variant in every
//! table, typed group keys printed apart), the corrected verdicts and the
//! best table at factor 1, through the command line.

mod common;

use std::path::Path;

use common::{assert_success, read_parquet, run_command, stderr, write};
use polars::prelude::*;

/// The base every reproduction shares (issue 20).
const BASE: &str = "base:
  sim: {duration: 20.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 10.0, factor: 2.0}}
  controller:
    feedforward: model
    pd: {}
";

/// FZ of the issue.
const FZ: &str = "{inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}";

/// D of the issue: 8 replicates over the initial offset.
const D: &str = "replicates:
  count: 8
  seed: 1
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
";

/// Run `text` as experiment `name` in `dir`; its results directory.
fn run(dir: &Path, name: &str, text: &str) -> (std::path::PathBuf, String) {
    let file = write(
        dir,
        &format!("{name}.yaml"),
        &format!("name: {name}\n{text}"),
    );
    let out = run_command(&file, &dir.join("out"))
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert_success(&out);
    (dir.join("out").join(name), stderr(&out))
}

fn strings(frame: &DataFrame, column: &str) -> Vec<String> {
    frame
        .column(column)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|v| v.unwrap_or("").to_string())
        .collect()
}

fn counts(frame: &DataFrame, column: &str) -> Vec<u32> {
    frame
        .column(column)
        .unwrap()
        .u32()
        .unwrap()
        .iter()
        .map(|v| v.unwrap())
        .collect()
}

fn report(results: &Path, dir: &Path) -> String {
    let out = common::bin()
        .arg("report")
        .arg(results)
        .arg("--out")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert_success(&out);
    std::fs::read_to_string(dir.join("report/README.md")).unwrap()
}

/// F1: the reference does not depend on the drawn η, so its 8 cells are one
/// run. That run is the reference of every replicate: 8 pairs, not 1.
#[test]
fn f1_a_merged_reference_pairs_with_every_replicate() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{}    fuzzy: {FZ}
variants: {{ff+pd: {{controller.fuzzy: null}}, ff+pd+fuzzy: {{}}}}
replicates: {{count: 8, seed: 1, draw: {{controller.fuzzy.eta: {{uniform: {{lo: 30.0, hi: 600.0}}}}}}}}
",
        BASE
    );
    let (results, _) = run(dir.path(), "f1", &text);
    let runs = read_parquet(&results.join("runs.parquet"));
    assert_eq!(runs.height(), 9, "1 reference run + 8 fuzzy runs");
    let cells = read_parquet(&results.join("cells.parquet"));
    assert_eq!(cells.height(), 16);
    let c = read_parquet(&results.join("comparisons.parquet"));
    assert!(c.height() > 0);
    assert!(counts(&c, "n_pairs").iter().all(|&n| n == 8), "{c}");
    assert!(
        strings(&c, "verdict").iter().all(|v| v != "too few pairs"),
        "{c}"
    );
    let summary = read_parquet(&results.join("summary.parquet"));
    assert_eq!(counts(&summary, "n_runs"), [8, 8], "{summary}");
}

/// F2: a reference identical to another variant merges with it; the
/// comparison still works, and the report says the two are the same runs.
#[test]
fn f2_a_reference_that_merges_with_another_variant_works() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{BASE}variants: {{baseline: {{}}, ref: {{}}, fuzzy: {{controller.fuzzy: {FZ}}}}}
{D}analysis: {{reference: ref}}
"
    );
    let (results, warnings) = run(dir.path(), "f2", &text);
    assert!(
        warnings.contains("variant `ref` has the same runs as `baseline`"),
        "{warnings}"
    );
    let c = read_parquet(&results.join("comparisons.parquet"));
    let variants = strings(&c, "variant");
    assert!(variants.iter().any(|v| v == "baseline"), "{c}");
    assert!(variants.iter().any(|v| v == "fuzzy"), "{c}");
    assert!(strings(&c, "reference").iter().all(|r| r == "ref"));
    assert!(counts(&c, "n_pairs").iter().all(|&n| n == 8), "{c}");
    let md = report(&results, dir.path());
    assert!(
        md.contains("Variant `ref` has the same runs as `baseline`"),
        "{md}"
    );
}

/// F3: two identical variants: both appear in every table; `plan` warns.
#[test]
fn f3_every_declared_variant_appears_in_every_table() {
    let dir = tempfile::tempdir().unwrap();
    let text =
        format!("{BASE}variants: {{a: {{}}, b: {{}}, fuzzy: {{controller.fuzzy: {FZ}}}}}\n{D}");
    let file = write(dir.path(), "f3.yaml", &format!("name: f3\n{text}"));
    let plan = common::bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&plan);
    assert!(
        stderr(&plan).contains("warning: variant `b` has the same runs as `a`"),
        "{}",
        stderr(&plan)
    );
    let (results, _) = run(dir.path(), "f3", &text);
    let summary = read_parquet(&results.join("summary.parquet"));
    assert_eq!(
        strings(&summary, "variant"),
        ["a", "b", "fuzzy"],
        "{summary}"
    );
    let c = read_parquet(&results.join("comparisons.parquet"));
    let variants = strings(&c, "variant");
    assert!(variants.iter().any(|v| v == "b"), "{c}");
    assert!(variants.iter().any(|v| v == "fuzzy"), "{c}");
    let md = report(&results, dir.path());
    assert!(md.contains("| b |"), "b in the summary table: {md}");
    assert!(md.contains("Variant `b` has the same runs as `a`"), "{md}");
}

/// F4: group keys stay f64 in the tables and print with the digits that
/// tell them apart.
#[test]
fn f4_close_group_keys_stay_typed_and_print_apart() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{BASE}grid: {{disturbance.mass_change.factor: [2.0001, 2.0002]}}
variants: {{ff+pd: {{}}, fuzzy: {{controller.fuzzy: {FZ}}}}}
{D}"
    );
    let (results, _) = run(dir.path(), "f4", &text);
    let c = read_parquet(&results.join("comparisons.parquet"));
    let factor = c.column("disturbance.mass_change.factor").unwrap();
    assert_eq!(factor.dtype(), &DataType::Float64);
    let mut values: Vec<f64> = factor.f64().unwrap().iter().flatten().collect();
    values.dedup();
    assert_eq!(values, [2.0001, 2.0002], "{c}");
    let summary = read_parquet(&results.join("summary.parquet"));
    assert_eq!(
        summary
            .column("disturbance.mass_change.factor")
            .unwrap()
            .dtype(),
        &DataType::Float64
    );
    let md = report(&results, dir.path());
    assert!(
        md.contains("| 2.0001 |") && md.contains("| 2.0002 |"),
        "{md}"
    );
    assert!(!md.contains("(several groups)"), "{md}");
    assert!(!md.contains("| 2.000 |"), "{md}");
}

/// The corrected verdicts: the family's size and method are stated, and
/// with 20 replicates a clear difference survives Holm's correction.
#[test]
fn corrected_verdicts_state_the_family_and_use_the_adjusted_p() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{BASE}variants: {{ff: {{controller.pd: null}}, ff+pd: {{}}}}
replicates:
  count: 20
  seed: 1
  draw:
    initial.offset: {{uniform: {{lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}}}
analysis:
  reference: ff+pd
  metrics: [rms_position_error, rms_position_error_after_change, control_effort]
"
    );
    let (results, _) = run(dir.path(), "holm", &text);
    let c = read_parquet(&results.join("comparisons.parquet"));
    assert_eq!(c.height(), 3);
    assert!(strings(&c, "correction").iter().all(|m| m == "holm"));
    assert!(counts(&c, "family_size").iter().all(|&m| m == 3));
    let p: Vec<f64> = c
        .column("p_value")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .flatten()
        .collect();
    let adjusted: Vec<f64> = c
        .column("p_adjusted")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .flatten()
        .collect();
    // Holm by hand: sort ascending, multiply by m, m − 1, …, running max.
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((3 - rank) as f64 * p[i]).min(1.0));
        assert_eq!(adjusted[i], running, "row {i}");
    }
    let verdicts = strings(&c, "verdict");
    let rms = strings(&c, "metric")
        .iter()
        .position(|m| m == "rms_position_error")
        .unwrap();
    // Without PD the error is far larger in every replicate: p = 2/2²⁰.
    assert!(adjusted[rms] < 0.05);
    assert_eq!(verdicts[rms], "worse");
    let md = report(&results, dir.path());
    assert!(md.contains("## Verdicts"), "{md}");
    assert!(
        md.contains("3 paired comparisons with a p-value form the family"),
        "{md}"
    );
    assert!(md.contains("Holm's method"), "{md}");
}

/// The best table at factor 1: every configuration is a candidate, also
/// `ff+pd`, which does not depend on η (the report named the fuzzy variant,
/// 4.8× worse, because η-free configurations were left out).
#[test]
fn the_best_at_factor_one_includes_configurations_without_the_axis() {
    let dir = tempfile::tempdir().unwrap();
    let text = "base:
  sim: {dt: 0.02, duration: 20.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 10.0, factor: 1.0}}
  controller: {feedforward: model, pd: {}}
grid:
  controller.fuzzy.eta: [30.0, 150.0, 600.0]
variants:
  ff+pd: {controller.fuzzy: null}
  ff+pd+fuzzy: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}}
replicates:
  count: 6
  seed: 2026
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
analysis:
  reference: ff+pd
  best: {metric: rms_position_error, over: controller.fuzzy.eta}
";
    let (results, _) = run(dir.path(), "best", text);
    let summary = read_parquet(&results.join("summary.parquet"));
    let means: Vec<Option<f64>> = summary
        .column("rms_position_error_mean")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .collect();
    let variants = strings(&summary, "variant");
    // Independently of the table: the lowest mean of the summary.
    let lowest = (0..means.len())
        .min_by(|&a, &b| means[a].unwrap().total_cmp(&means[b].unwrap()))
        .unwrap();
    assert_eq!(variants[lowest], "ff+pd", "{summary}");
    let md = report(&results, dir.path());
    let best = md.split("## Best configuration").nth(1).unwrap();
    let row = best
        .lines()
        .find(|l| l.starts_with("| ff+pd |"))
        .unwrap_or_else(|| panic!("{best}"));
    assert!(
        row.contains("| ff+pd+fuzzy, eta="),
        "runner-up is a fuzzy η: {row}"
    );
    assert!(best.contains("4 in the first row"), "{best}");
    assert!(best.contains("including those where `controller.fuzzy.eta` does not apply"));
}
