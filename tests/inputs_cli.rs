//! Hostile inputs through the binary: tables wider than a format width,
//! stdout closed early by the reader or failing (`/dev/full`), stderr
//! failing, and the types a table declares.

mod common;

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};

use common::{assert_success, bin, stdout, write};

/// 13,000 η values that all merge into one run (the fuzzy term is off):
/// its `cells` column is over 65,535 characters wide.
#[test]
fn plan_prints_a_column_wider_than_a_format_width() {
    let dir = tempfile::tempdir().unwrap();
    let values: Vec<String> = (1..=13_000)
        .map(|i| format!("{}", i as f64 * 1e-3))
        .collect();
    let text = format!(
        "base: {{controller: {{pd: {{}}}}}}\nvariants: {{off: {{controller.fuzzy: null}}}}\ngrid:\n  controller.fuzzy.eta: [{}]\n",
        values.join(", ")
    );
    let file = write(dir.path(), "wide.yaml", &text);
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&out);
    let text = stdout(&out);
    assert!(text.contains("13000 cells"), "{}", &text[..200]);
    let last_row = text.lines().last().unwrap();
    assert!(last_row.len() > 65_535, "{}", last_row.len());
    assert!(last_row.ends_with(",12999"));
}

/// `plan … | head -c 100`: the reader goes away after a few bytes; the
/// program ends quietly (killed by SIGPIPE, as any Unix tool), no panic.
#[test]
fn a_closed_stdout_ends_plan_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let a: Vec<String> = (1..=50)
        .map(|i| format!("{}", 5.0 + i as f64 * 0.1))
        .collect();
    let b: Vec<String> = (1..=40)
        .map(|i| format!("{}", 0.5 + i as f64 * 0.01))
        .collect();
    let text = format!(
        "base: {{controller: {{pd: {{}}}}, reference: {{kind: circle}}}}\ngrid:\n  robot.mass: [{}]\n  reference.speed: [{}]\n",
        a.join(", "),
        b.join(", ")
    );
    let file = write(dir.path(), "big.yaml", &text);
    let mut child = Command::new(env!("CARGO_BIN_EXE_neurointerface"))
        .arg("plan")
        .arg(&file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut reader = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    reader.read_exact(&mut first).unwrap();
    drop(reader);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains("Broken pipe"), "{err}");
    assert!(
        out.status.success() || out.status.signal() == Some(13),
        "{:?}",
        out.status
    );
}

/// An experiment of two short runs, `two`.
#[cfg(target_os = "linux")]
const TWO_RUNS: &str = "name: two\nbase: {sim: {duration: 1.0}, controller: {pd: {}}}\n\
    grid:\n  robot.mass: [9.0, 10.0]\n";

/// `neurointerface ARGS…` with standard output (or, with `stderr_full`,
/// standard error) on `/dev/full`, where every write fails with ENOSPC:
/// exit status and both streams (the full one reads empty).
#[cfg(target_os = "linux")]
fn with_a_full_stream(
    args: &[&std::ffi::OsStr],
    stderr_full: bool,
) -> (Option<i32>, String, String) {
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_neurointerface"));
    cmd.args(args);
    if stderr_full {
        cmd.stderr(full()).stdout(Stdio::piped());
    } else {
        cmd.stdout(full()).stderr(Stdio::piped());
    }
    let out = cmd.output().unwrap();
    (out.status.code(), stdout(&out), common::stderr(&out))
}

/// A standard output that fails (a full disk) is an error that names it,
/// exit status 1, never a panic; `run` still writes every table first.
#[cfg(target_os = "linux")]
#[test]
fn a_failing_stdout_is_an_error_and_run_keeps_its_tables() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(dir.path(), "two.yaml", TWO_RUNS);
    let results = dir.path().join("results");
    let config = write(dir.path(), "one.yaml", "sim: {duration: 1.0}\n");
    let cases: Vec<Vec<&std::ffi::OsStr>> = vec![
        vec!["plan".as_ref(), experiment.as_os_str()],
        vec!["simulate".as_ref(), config.as_os_str()],
        vec!["simulate".as_ref(), "--json".as_ref(), config.as_os_str()],
        vec![
            "run".as_ref(),
            experiment.as_os_str(),
            "--out".as_ref(),
            results.as_os_str(),
            "--quiet".as_ref(),
        ],
    ];
    for args in &cases {
        let (code, _, err) = with_a_full_stream(args, false);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.contains("error: cannot write to standard output: "),
            "{args:?}: {err}"
        );
    }
    let two = results.join("two");
    for table in ["runs.parquet", "summary.parquet"] {
        assert!(two.join(table).is_file(), "{table} missing");
    }
    // `compare` tells a failing stdout apart from bad input (status 2).
    let (code, _, err) = with_a_full_stream(
        &["compare".as_ref(), two.as_os_str(), two.as_os_str()],
        false,
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("cannot write to standard output"), "{err}");
}

/// A standard error that fails (progress and notes) is not fatal: the
/// command does its work and prints its results.
#[cfg(target_os = "linux")]
#[test]
fn a_failing_stderr_does_not_stop_run() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(dir.path(), "two.yaml", TWO_RUNS);
    let results = dir.path().join("results");
    let (code, out, _) = with_a_full_stream(
        &[
            "run".as_ref(),
            experiment.as_os_str(),
            "--out".as_ref(),
            results.as_os_str(),
        ],
        true,
    );
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("ok 2, diverged 0, failed 0"), "{out}");
    // An error told on a failing stderr still gives its exit status.
    let missing = dir.path().join("missing.yaml");
    let (code, _, _) = with_a_full_stream(&["plan".as_ref(), missing.as_os_str()], true);
    assert_eq!(code, Some(2));
}

/// The exit status and standard error of `neurointerface ARGS…`.
fn refused(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = bin().args(args).output().unwrap();
    (out.status.code(), common::stderr(&out))
}

/// A 160 kB list nested 80,000 deep and a 50 MB file (ten million numbers)
/// are refused before anything parses them, naming the file and the limit,
/// with exit status 2 (they took 23 s, and 25 s with 2 GB, before).
#[test]
fn deep_nesting_and_huge_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let n = 80_000;
    let deep = format!("{}1.0{}", "[".repeat(n), "]".repeat(n));
    let run = write(
        dir.path(),
        "deep.yaml",
        &format!("controller:\n  pd: {{kp: {deep}}}\n"),
    );
    let experiment = write(
        dir.path(),
        "deep_exp.yaml",
        &format!("base: {{}}\ngrid:\n  controller.pd.kp: {deep}\n"),
    );
    for (command, file) in [
        ("simulate", &run),
        ("plan", &experiment),
        ("run", &experiment),
    ] {
        let (code, err) = refused(&[command.as_ref(), file.as_os_str()]);
        assert_eq!(code, Some(2), "{command}: {err}");
        assert!(err.contains(&*file.to_string_lossy()), "{command}: {err}");
        assert!(err.contains("nest more than 32 deep"), "{command}: {err}");
    }
    // --set values are held to the same limits (1,000 deep: an argument
    // is limited to 128 kB).
    let plain = write(dir.path(), "plain.yaml", "base: {}\n");
    let set = format!(
        "controller.pd.kp={}1.0{}",
        "[".repeat(1000),
        "]".repeat(1000)
    );
    let (code, err) = refused(&[
        "plan".as_ref(),
        plain.as_os_str(),
        "--set".as_ref(),
        set.as_ref(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--set controller.pd.kp") && err.contains("32 deep"),
        "{err}"
    );

    let mut huge = String::with_capacity(50_000_100);
    huge.push_str("base: {}\ngrid:\n  robot.mass: [");
    while huge.len() < 50_000_000 {
        huge.push_str("10.0, ");
    }
    huge.push_str("10.0]\n");
    let big = write(dir.path(), "huge.yaml", &huge);
    let big_run = write(dir.path(), "huge_run.yaml", &huge);
    for (command, file) in [("plan", &big), ("simulate", &big_run)] {
        let (code, err) = refused(&[command.as_ref(), file.as_os_str()]);
        assert_eq!(code, Some(2), "{command}: {err}");
        assert!(err.contains(&*file.to_string_lossy()), "{command}: {err}");
        assert!(
            err.contains("limited to 1048576 bytes (1 MiB)"),
            "{command}: {err}"
        );
    }
}

/// YAML tags are refused anywhere, with the key path; so are aliases and
/// merge keys (an alias hid a list's real length from the checks).
#[test]
fn tags_and_aliases_are_refused_with_their_key_path() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "base:\n  sim: {dt: !custom 0.01}\n",
            "base.sim.dt",
            "`!custom`",
        ),
        (
            "base: {}\ngrid:\n  robot.mass: !!seq [10, 12]\n",
            "grid.robot.mass",
            "tags",
        ),
        (
            "base:\n  controller: {pd: {kp: &k [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}}\ngrid:\n  controller.pd.kd: [*k]\n",
            "grid.controller.pd.kd[0]",
            "aliases",
        ),
        (
            "defaults: &d {sim: {dt: 0.01}}\nbase:\n  <<: *d\n",
            "base.<<",
            "merge keys",
        ),
    ];
    for (text, path, what) in cases {
        let file = write(dir.path(), "tagged.yaml", text);
        let (code, err) = refused(&["plan".as_ref(), file.as_os_str()]);
        assert_eq!(code, Some(2), "{text}: {err}");
        assert!(err.contains("tagged.yaml:"), "{err}");
        assert!(
            err.contains(&format!(": {path}: ")) && err.contains(what),
            "{text}: {err}"
        );
    }
    let run = write(dir.path(), "run.yaml", "robot: {mass: !kg 10}\n");
    let (code, err) = refused(&["simulate".as_ref(), run.as_os_str()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("run.yaml:1:") && err.contains("robot.mass: YAML tags"),
        "{err}"
    );
}

/// Messages that say what happened (issue 10 §5): an integer beyond 64 bits
/// says what is allowed; a base value that every cell overrides is checked.
#[test]
fn an_oversized_integer_and_an_overridden_bad_base_value_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let run = write(
        dir.path(),
        "dur.yaml",
        "sim:\n  duration: 99999999999999999999999999\n",
    );
    let (code, err) = refused(&["simulate".as_ref(), run.as_os_str()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("dur.yaml:2:13: sim.duration: the integer 99999999999999999999999999 does not fit in 64 bits"), "{err}");
    assert!(!err.contains("u128"), "{err}");
    let experiment = write(
        dir.path(),
        "nan.yaml",
        "base:\n  sim: {dt: .nan}\ngrid:\n  sim.dt: [0.01]\n",
    );
    for command in ["plan", "run"] {
        let (code, err) = refused(&[command.as_ref(), experiment.as_os_str()]);
        assert_eq!(code, Some(2), "{command}: {err}");
        assert!(
            err.contains("nan.yaml:2:9: base.sim.dt: must be a finite number"),
            "{command}: {err}"
        );
    }
}
