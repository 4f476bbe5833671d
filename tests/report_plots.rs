//! The plots of `report` (issue 9 §4, issue 20 §6): a marker at the mass
//! change on the position-error plot; one run per variant in the path and
//! error plots; with replicates the mean position error over the
//! replicates with a band of the 95 % CI of the mean, per variant; and the
//! Pareto plot of error against control effort.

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

/// The texts of an SVG joined by spaces (a legend entry may be wrapped).
fn words(texts: &[String]) -> String {
    texts.join(" ")
}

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
    // One run per variant: replicate 0 of ff and of ff+pd, named by variant.
    for plot in ["paths.svg", "position_error.svg"] {
        let t = svg_texts(&fs::read_to_string(report.join(plot)).unwrap());
        for variant in ["ff", "ff+pd"] {
            assert_eq!(
                t.iter().filter(|s| *s == variant).count(),
                1,
                "{variant} in {plot}: {t:?}"
            );
        }
        assert!(
            words(&t).contains("one run per variant (replicate 0)"),
            "{plot}: {t:?}"
        );
    }
    let md = fs::read_to_string(report.join("README.md")).unwrap();
    for link in [
        "![Paths](paths.svg)\n\nOne run per variant (replicate 0): ff, ff+pd.",
        "![Position error over time](position_error.svg)\n\nOne run per variant (replicate 0): ff, ff+pd.",
        "![Position error over time, mean and 95 % CI of the mean over the replicates](position_error_replicates.svg)",
        "the band is the 95 % confidence interval of that mean",
        "cut at 0 (a position error is never negative): ff (n = 3), ff+pd (n = 3).",
    ] {
        assert!(md.contains(link), "{link} missing from {md}");
    }
    let band = fs::read_to_string(report.join("position_error_replicates.svg")).unwrap();
    let t = svg_texts(&band);
    for want in [
        "reps: position error over the replicates",
        "ff (n = 3)",
        "ff+pd (n = 3)",
        "mass × 2 at 1.5 s",
        "t [s]",
        "position error [m]",
    ] {
        assert!(t.iter().any(|s| s == want), "{want} missing from {t:?}");
    }
    assert!(
        words(&t).contains("band: 95 % CI of the mean over the n replicates (Student t), cut at 0"),
        "{t:?}"
    );
    // One shaded band per variant.
    assert_eq!(band.matches("<polygon").count(), 2, "{band}");
    // The Pareto plot: the first error metric against control effort, a
    // point per configuration (one per variant here), the front named.
    assert!(
        md.contains("## Trade-off: rms\\_position\\_error against control\\_effort"),
        "{md}"
    );
    assert!(md.contains("](pareto.svg)"), "{md}");
    let pareto = svg_texts(&fs::read_to_string(report.join("pareto.svg")).unwrap());
    for want in [
        "reps: rms_position_error vs control_effort",
        "control_effort [N² m² s]",
        "rms_position_error [m]",
        "ff",
        "ff+pd",
    ] {
        assert!(
            pareto.iter().any(|s| s == want),
            "{want} missing from {pareto:?}"
        );
    }
    assert!(
        words(&pareto).contains("non-dominated front ("),
        "{pareto:?}"
    );
}
