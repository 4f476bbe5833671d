//! The trajectory plots of `report` (issue 9 §4): a marker at the mass
//! change on the position-error plot, and with replicates the mean position
//! error over the replicates with a ±1 std band, per variant.

mod common;

use std::fs;

use common::{assert_success, bin, run_command, svg_texts, write};

/// Two variants × 3 replicates that draw the initial offset.
const REPLICATED: &str = "name: reps
base:
  sim: {duration: 4.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 1.5, factor: 2.0}}
  controller: {feedforward: model, pd: {}}
variants:
  ff: {controller.pd: null}
  ff+pd: {}
replicates:
  count: 3
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, 0.0], hi: [0.05, 0.05, 0.0]}}
record: {trajectories: true, every: 5}
";

#[test]
fn the_error_plot_marks_the_mass_change_and_replicates_get_a_band() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "reps.yaml", REPLICATED);
    let results = dir.path().join("results");
    let out = run_command(&file, &results)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_success(&out);
    let report = dir.path().join("report");
    let out = bin()
        .arg("report")
        .arg(results.join("reps"))
        .arg("--out")
        .arg(&report)
        .output()
        .unwrap();
    assert_success(&out);
    let errors = fs::read_to_string(report.join("position_error.svg")).unwrap();
    let t = svg_texts(&errors);
    // Next to the dashed line and in the legend.
    assert_eq!(
        t.iter().filter(|s| *s == "mass × 2 at 1.5 s").count(),
        2,
        "{t:?}"
    );
    assert!(t.iter().any(|s| s == "t [s]") && t.iter().any(|s| s == "position error [m]"));
    let md = fs::read_to_string(report.join("README.md")).unwrap();
    assert!(
        md.contains("![Position error over time, mean ± 1 std over the replicates](position_error_replicates.svg)"),
        "{md}"
    );
    let band = fs::read_to_string(report.join("position_error_replicates.svg")).unwrap();
    let t = svg_texts(&band);
    for want in [
        "reps: position error over the replicates",
        "ff (n = 3)",
        "ff+pd (n = 3)",
        "line: mean of the ok replicates; band: ±1 std",
        "mass × 2 at 1.5 s",
        "t [s]",
        "position error [m]",
    ] {
        assert!(t.iter().any(|s| s == want), "{want} missing from {t:?}");
    }
    // One shaded band per variant.
    assert_eq!(band.matches("<polygon").count(), 2, "{band}");
}
