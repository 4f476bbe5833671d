//! The `compare` command, and the regression check it exists for: the
//! shipped fig9 experiment reproduces the committed baseline
//! (`results/baselines/fig9/runs.parquet`, made with `neurointerface run
//! experiments/fig9.yaml`). A change to the numbers of the simulation shows
//! up here; if it is intended, bump `MODEL_VERSION` and regenerate the baseline.

mod common;

use common::{assert_success, bin, root, run_command, stderr, stdout};

#[test]
fn fig9_metrics_match_the_committed_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let run = run_command(&root().join("experiments/fig9.yaml"), dir.path())
        .arg("--quiet")
        .output()
        .unwrap();
    assert_success(&run);
    // --strict: any change of the numbers fails, better or worse.
    let out = bin()
        .arg("compare")
        .arg(dir.path().join("fig9"))
        .arg(root().join("results/baselines/fig9"))
        .arg("--strict")
        .output()
        .unwrap();
    assert_success(&out);
    let stdout = stdout(&out);
    assert!(
        stdout.contains("24 baseline runs: 24 unchanged"),
        "{stdout}"
    );
}

#[test]
fn a_changed_experiment_is_reported_and_exits_1() {
    // A shorter duration and fewer training epochs give different runs (other
    // resolved configurations, so other run ids): the baseline's are missing.
    let dir = tempfile::tempdir().unwrap();
    let run = run_command(&root().join("experiments/fig9.yaml"), dir.path())
        .args([
            "--quiet",
            "--set",
            "sim.duration=2",
            "--set",
            "controller.nn.epochs=20",
        ])
        .output()
        .unwrap();
    assert_success(&run);
    let out = bin()
        .arg("compare")
        .arg(dir.path().join("fig9/runs.parquet"))
        .arg(root().join("results/baselines/fig9/runs.parquet"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = stdout(&out);
    assert!(stdout.contains("FAIL: 24 runs missing"), "{stdout}");
    assert!(stdout.contains("run: present -> absent"), "{stdout}");
}

#[test]
fn unreadable_tables_and_bad_tolerances_exit_2() {
    let out = bin()
        .args(["compare", "/nonexistent/a", "/nonexistent/b"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("/nonexistent/a"));
    let base = root().join("results/baselines/fig9");
    let out = bin()
        .arg("compare")
        .arg(&base)
        .arg(&base)
        .arg("--rtol=-1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--rtol must be"));
    // The baseline against itself matches exactly.
    let out = bin()
        .arg("compare")
        .arg(&base)
        .arg(&base)
        .args(["--rtol", "0"])
        .output()
        .unwrap();
    assert_success(&out);
}
