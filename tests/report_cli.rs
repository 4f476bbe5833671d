//! The `report` command on real results: a markdown table with a row per
//! run, SVG plots when trajectories were recorded, a clear error otherwise.

mod common;

use std::fs;

use common::{TINY_EXPERIMENT as EXPERIMENT, assert_success, bin, run_command, stderr, write};

#[test]
fn report_has_a_row_per_run_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "tiny.yaml", EXPERIMENT);
    let out_dir = dir.path().join("results");
    let status = run_command(&file, &out_dir)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_success(&status);
    let report_dir = dir.path().join("report");
    let out = bin()
        .arg("report")
        .arg(out_dir.join("tiny"))
        .arg("--out")
        .arg(&report_dir)
        .output()
        .unwrap();
    assert_success(&out);
    let md = fs::read_to_string(report_dir.join("README.md")).unwrap();
    assert!(
        md.starts_with("# tiny\n\ntwo variants on a short eight"),
        "{md}"
    );
    assert!(md.contains("2 runs: 2 ok, 0 diverged, 0 failed."), "{md}");
    assert!(
        md.contains(" | ff | ok | ") && md.contains(" | ff+pd | ok | "),
        "{md}"
    );
    assert!(md.contains("![Paths](paths.svg)"));
    for svg in ["paths.svg", "position_error.svg"] {
        let text = fs::read_to_string(report_dir.join(svg)).unwrap();
        assert!(text.contains("<svg") && text.contains("ff+pd"), "{svg}");
    }
}

#[test]
fn report_on_missing_results_says_what_to_do_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("report")
        .arg(dir.path().join("nothing"))
        .arg("--out")
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("runs.parquet") && err.contains("neurointerface run"),
        "{err}"
    );
}
