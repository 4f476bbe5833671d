//! `report` on results that are not as `run` left them (issue 10): diverged
//! runs, deleted or damaged trajectory part files, an `--out` that is a file.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{TINY_EXPERIMENT as TINY, assert_success, bin, run_command, stderr, svg_texts, write};

/// One ok run and one that diverges at once (η = 10⁸) and flies off.
const WILD: &str = "name: wild
base:
  sim: {duration: 8.0}
  reference: {kind: eight}
  disturbance: {mass_change: {at: 2.0, factor: 2.0}}
  controller: {feedforward: model, pd: {}}
variants:
  ff+pd: {}
  wild: {controller.fuzzy: {eta: 1.0e8}}
record: {trajectories: true}
";

/// Run `experiment` into `dir/results`; the experiment's results directory.
fn run(dir: &Path, name: &str, experiment: &str) -> PathBuf {
    let file = write(dir, &format!("{name}.yaml"), experiment);
    let out = run_command(&file, &dir.join("results"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert_success(&out);
    dir.join("results").join(name)
}

/// `report` of `results` into `dir/report`; its README.md.
fn report(dir: &Path, results: &Path) -> String {
    let out = bin()
        .arg("report")
        .arg(results)
        .arg("--out")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert_success(&out);
    fs::read_to_string(dir.join("report/README.md")).unwrap()
}

#[test]
fn diverged_paths_do_not_set_the_scale_and_their_exit_is_marked() {
    let dir = tempfile::tempdir().unwrap();
    let results = run(dir.path(), "wild", WILD);
    report(dir.path(), &results);
    let svg = fs::read_to_string(dir.path().join("report/paths.svg")).unwrap();
    let texts = svg_texts(&svg);
    // The eight spans about [-1, 1] × [0, 2] m in 8 s; the ticks stay near it
    // (the diverged path reaches far beyond before it stops).
    let ticks: Vec<f64> = texts.iter().filter_map(|t| t.parse().ok()).collect();
    assert!(ticks.len() >= 6, "{texts:?}");
    assert!(ticks.iter().all(|v| v.abs() <= 3.0), "axis ticks {ticks:?}");
    assert!(
        texts.iter().any(|t| t == "diverged, leaves the frame"),
        "{texts:?}"
    );
    let errors = fs::read_to_string(dir.path().join("report/position_error.svg")).unwrap();
    let texts_e = svg_texts(&errors);
    assert!(texts_e.iter().any(|t| t == "diverged, leaves the frame"));
    // The error axis is the ok run's: its max is about 0.1 m, not 100 m.
    let ticks: Vec<f64> = texts_e.iter().filter_map(|t| t.parse().ok()).collect();
    assert!(ticks.iter().all(|v| *v <= 8.5), "{ticks:?}");
}

#[test]
fn deleted_trajectories_are_missing_not_unrecorded_and_run_writes_them_again() {
    let dir = tempfile::tempdir().unwrap();
    let results = run(dir.path(), "tiny", TINY);
    fs::remove_dir_all(results.join("trajectories")).unwrap();
    let md = report(dir.path(), &results);
    assert!(!md.contains("No trajectories were recorded"), "{md}");
    assert!(!md.contains("record: {trajectories: true}"), "{md}");
    assert!(
        md.contains("The trajectories of 2 runs are missing from `trajectories/`")
            && md.contains("`neurointerface run` on the experiment writes them again"),
        "{md}"
    );
    // And so it does.
    run(dir.path(), "tiny", TINY);
    let md = report(dir.path(), &results);
    assert!(
        md.contains("![Paths](paths.svg)") && !md.contains("missing"),
        "{md}"
    );
}

#[test]
fn a_damaged_part_file_is_skipped_with_one_line_saying_which_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let results = run(dir.path(), "tiny", TINY);
    let mut parts: Vec<PathBuf> = fs::read_dir(results.join("trajectories"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    parts.sort();
    let damaged = &parts[0];
    let mut bytes = fs::read(damaged).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle..middle + 64].fill(0x5a);
    fs::write(damaged, bytes).unwrap();
    let md = report(dir.path(), &results);
    let name = damaged.file_name().unwrap().to_string_lossy();
    let line = format!(
        "- `trajectories/{name}` skipped: checksum does not match the record (truncated, edited or damaged)."
    );
    assert!(md.contains(&line), "{md}");
    assert_eq!(md.matches("skipped").count(), 1, "{md}");
    // The other run is still drawn.
    assert!(md.contains("![Paths](paths.svg)"), "{md}");
    // A truncated one, too.
    fs::write(damaged, b"PAR1").unwrap();
    let md = report(dir.path(), &results);
    assert!(md.contains(&line), "{md}");
}

#[test]
fn out_that_is_a_file_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let results = run(dir.path(), "tiny", TINY);
    let file = write(dir.path(), "a_file", "x");
    let out = bin()
        .arg("report")
        .arg(&results)
        .arg("--out")
        .arg(&file)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("is a file, not a directory"), "{err}");
    assert!(!err.contains("os error 17"), "{err}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "x");
}
