//! `compare` as a nightly regression gate: the shipped nightly experiment
//! reproduces its committed baseline (`results/baselines/nightly/`), and the
//! gate fails exactly when a metric got worse beyond its rule or a run went
//! missing. Tables are edited with polars so that each case is one change
//! from a real baseline; no expected output comes from the code under test.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{bin, compare, floats, root, run_command};
use polars::prelude::*;

fn nightly_baseline() -> PathBuf {
    root().join("results/baselines/nightly/runs.parquet")
}

fn read(path: &Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

/// Write `frame` as a table that stands for itself (with its content
/// digest, as `run` writes one): the gate's rules are tested on it, not the
/// digest check (tests/table_digests.rs is that).
fn write(path: &Path, frame: &mut DataFrame) {
    let bytes = neurointerface::output::provenance::table_bytes(frame, None).unwrap();
    std::fs::write(path, bytes).unwrap();
}

/// The nightly baseline with `edit` applied, written to `dir/name`.
fn edited(dir: &Path, name: &str, edit: impl FnOnce(&mut DataFrame)) -> PathBuf {
    let mut frame = read(&nightly_baseline());
    edit(&mut frame);
    let path = dir.join(name);
    write(&path, &mut frame);
    path
}

fn strings(frame: &DataFrame, name: &str) -> Vec<Option<String>> {
    frame
        .column(name)
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.map(str::to_owned))
        .collect()
}

/// Set row `row` of a float column.
fn set_float(frame: &mut DataFrame, name: &str, row: usize, value: Option<f64>) {
    let mut values = floats(frame, name);
    values[row] = value;
    frame.with_column(Column::new(name.into(), values)).unwrap();
}

fn set_string(frame: &mut DataFrame, name: &str, row: usize, value: &str) {
    let mut values = strings(frame, name);
    values[row] = Some(value.to_string());
    frame.with_column(Column::new(name.into(), values)).unwrap();
}

/// Row of the first run of `variant` (with `robot.model` fierro_lewis, model feedforward).
fn row_of(frame: &DataFrame, variant: &str) -> usize {
    strings(frame, "variant")
        .iter()
        .position(|v| v.as_deref() == Some(variant))
        .unwrap()
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn nightly_experiment_matches_its_committed_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let run = run_command(&root().join("experiments/nightly.yaml"), dir.path())
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run));
    let out = compare(
        &dir.path().join("nightly"),
        &root().join("results/baselines/nightly"),
        &["--format", "markdown"],
    );
    let md = text(&out);
    assert_eq!(out.status.code(), Some(0), "{md}");
    assert!(md.starts_with("### Regression check: PASS"), "{md}");
    assert!(md.contains("57 baseline runs: 57 unchanged"), "{md}");
    // The experiment's own `regression:` section was read from the results.
    assert!(
        md.contains("| `final_position_error` | lower | 1e-2 | 1e-9 | experiment |"),
        "{md}"
    );
}

#[test]
fn nightly_baseline_covers_every_compensator_combination() {
    let table = read(&nightly_baseline());
    let distinct = |name: &str| {
        let mut v: Vec<String> = strings(&table, name).into_iter().flatten().collect();
        v.sort();
        v.dedup();
        v
    };
    assert_eq!(
        distinct("variant"),
        [
            "diverges",
            "ff",
            "ff+fuzzy",
            "ff+pd",
            "ff+pd+fuzzy",
            "ff+pd+fuzzy_accel",
            "ff+pd+fuzzy_accel_learning",
            "ff+pd+fuzzy_learning",
        ]
    );
    assert_eq!(distinct("controller.feedforward"), ["model", "nn"]);
    assert_eq!(distinct("robot.model"), ["consistent", "fierro_lewis"]);
    let changes = table.column("disturbance.mass_change").unwrap();
    assert!(changes.null_count() > 0 && changes.null_count() < table.height());
    let status = strings(&table, "status");
    assert_eq!(
        status
            .iter()
            .filter(|s| s.as_deref() == Some("diverged"))
            .count(),
        1
    );
    assert_eq!(
        status[row_of(&table, "diverges")].as_deref(),
        Some("diverged")
    );
    assert!(
        status
            .iter()
            .all(|s| matches!(s.as_deref(), Some("ok" | "diverged")))
    );
    let versions: Vec<Option<u32>> = table
        .column("model_version")
        .unwrap()
        .u32()
        .unwrap()
        .iter()
        .collect();
    assert!(
        versions
            .iter()
            .all(|v| *v == Some(neurointerface::MODEL_VERSION))
    );
}

#[test]
fn a_worse_metric_fails_with_a_markdown_table_and_a_better_one_passes() {
    let dir = tempfile::tempdir().unwrap();
    let table = read(&nightly_baseline());
    let row = row_of(&table, "ff+pd");
    let rms = floats(&table, "rms_position_error")[row].unwrap();
    // The baseline was 10 % better than now: now is 10 % worse.
    let better = edited(dir.path(), "better.parquet", |f| {
        set_float(f, "rms_position_error", row, Some(rms / 1.1))
    });
    let out = compare(&nightly_baseline(), &better, &["--format", "markdown"]);
    let md = text(&out);
    assert_eq!(out.status.code(), Some(1), "{md}");
    assert!(
        md.starts_with("### Regression check: FAIL: 1 run regressed"),
        "{md}"
    );
    let id = strings(&table, "run_id")[row].clone().unwrap();
    let line = md
        .lines()
        .find(|l| l.contains(&id))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(line.starts_with("| **regression** |"), "{line}");
    // markdown_text escapes `_` (the name shows as written).
    assert!(
        line.contains("| ff+pd | model | fierro\\_lewis | - |"),
        "{line}"
    );
    assert!(line.contains("`rms_position_error`"), "{line}");
    assert!(line.contains("| +10.0 % |"), "{line}");
    assert!(
        md.contains("57 baseline runs: 56 unchanged, 1 regressed"),
        "{md}"
    );

    // The other way round it is an improvement: exit 0, still listed.
    let worse = edited(dir.path(), "worse.parquet", |f| {
        set_float(f, "rms_position_error", row, Some(rms * 1.1))
    });
    let out = compare(&nightly_baseline(), &worse, &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(0), "{t}");
    assert!(
        t.lines()
            .any(|l| l.starts_with("improvement") && l.contains(&id)),
        "{t}"
    );
    assert!(t.contains("PASS: nothing regressed"), "{t}");
    // --strict keeps the old behaviour: any change fails.
    let out = compare(&nightly_baseline(), &worse, &["--strict"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));

    // Within the rule's tolerance (default rtol 1e-3): unchanged.
    let close = edited(dir.path(), "close.parquet", |f| {
        set_float(f, "rms_position_error", row, Some(rms * (1.0 - 5e-4)))
    });
    let out = compare(&nightly_baseline(), &close, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("57 unchanged"), "{}", text(&out));
}

#[test]
fn control_effort_is_shown_but_never_fails_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let row = row_of(&read(&nightly_baseline()), "ff+pd+fuzzy");
    let base = edited(dir.path(), "b.parquet", |f| {
        set_float(f, "control_effort", row, Some(0.001))
    });
    let out = compare(&nightly_baseline(), &base, &["--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["pass"], true);
    assert_eq!(json["runs"]["changed"], 1);
    assert_eq!(json["findings"][0]["class"], "changed");
    assert_eq!(json["findings"][0]["subject"], "control_effort");
    assert_eq!(json["findings"][0]["baseline"], 0.001);
    // A rule on the command line makes it count.
    let out = compare(
        &nightly_baseline(),
        &base,
        &["--rule", "control_effort=lower,rtol=0.01"],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
}

#[test]
fn rules_take_precedence_command_line_then_file_then_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let table = read(&nightly_baseline());
    let row = row_of(&table, "ff+pd");
    let rms = floats(&table, "rms_position_error")[row].unwrap();
    // Now 10 % worse than the baseline.
    let base = edited(dir.path(), "b.parquet", |f| {
        set_float(f, "rms_position_error", row, Some(rms / 1.1))
    });
    let experiment = dir.path().join("experiment.yaml");
    std::fs::write(
        &experiment,
        "name: x\nregression:\n  rms_position_error: {rtol: 0.5}\n",
    )
    .unwrap();
    let strict_file = dir.path().join("strict.yaml");
    std::fs::write(&strict_file, "rms_position_error: {rtol: 0.01}\n").unwrap();
    let e = experiment.to_str().unwrap();
    let r = strict_file.to_str().unwrap();
    let code = |extra: &[&str]| compare(&nightly_baseline(), &base, extra).status.code();
    assert_eq!(code(&[]), Some(1), "default rtol 1e-3");
    assert_eq!(code(&["--experiment", e]), Some(0), "experiment: rtol 0.5");
    assert_eq!(
        code(&["--experiment", e, "--rules", r]),
        Some(1),
        "file beats experiment"
    );
    assert_eq!(
        code(&[
            "--experiment",
            e,
            "--rules",
            r,
            "--rule",
            "rms_position_error=rtol=0.2"
        ]),
        Some(0),
        "--rule beats the file"
    );
    assert_eq!(
        code(&["--rules", r, "--rtol", "0.2"]),
        Some(0),
        "--rtol beats the file"
    );
    assert_eq!(
        code(&["--rtol", "0.2", "--rule", "rms_position_error=rtol=0"]),
        Some(1),
        "--rule beats --rtol"
    );
    assert_eq!(
        code(&["--rule", "rms_position_error=higher"]),
        Some(0),
        "higher is better: a rise is an improvement"
    );
    assert_eq!(code(&["--rule", "rms_position_error=info"]), Some(0));
}

#[test]
fn missing_runs_fail_unless_allowed_and_new_runs_never_do() {
    let dir = tempfile::tempdir().unwrap();
    let table = read(&nightly_baseline());
    let n = table.height();
    let fewer = dir.path().join("fewer.parquet");
    write(&fewer, &mut table.slice(1, n - 1));
    let out = compare(&fewer, &nightly_baseline(), &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("FAIL: 1 run missing"), "{t}");
    assert_eq!(
        compare(&fewer, &nightly_baseline(), &["--allow-missing"])
            .status
            .code(),
        Some(0)
    );
    // The other way round: one new run, nothing missing.
    let out = compare(&nightly_baseline(), &fewer, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(
        text(&out).contains("1 new runs only in the results"),
        "{}",
        text(&out)
    );
    // A metric that became null is missing too.
    let row = row_of(&table, "ff+pd");
    let lost = edited(dir.path(), "lost.parquet", |f| {
        set_float(f, "rms_heading_error", row, None)
    });
    assert_eq!(
        compare(&lost, &nightly_baseline(), &[]).status.code(),
        Some(1)
    );
    assert_eq!(
        compare(&lost, &nightly_baseline(), &["--allow-missing"])
            .status
            .code(),
        Some(0)
    );
}

#[test]
fn status_changes_are_regressions_or_improvements() {
    let dir = tempfile::tempdir().unwrap();
    let row = row_of(&read(&nightly_baseline()), "ff+pd");
    let diverged = edited(dir.path(), "d.parquet", |f| {
        set_string(f, "status", row, "diverged")
    });
    // ok in the baseline, diverged now: a regression.
    let out = compare(&diverged, &nightly_baseline(), &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(
        t.lines()
            .any(|l| l.starts_with("regression") && l.contains("status: ok -> diverged")),
        "{t}"
    );
    // diverged in the baseline, ok now: an improvement.
    let out = compare(&nightly_baseline(), &diverged, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let failed = edited(dir.path(), "f.parquet", |f| {
        set_string(f, "status", row, "failed")
    });
    assert_eq!(compare(&failed, &diverged, &[]).status.code(), Some(1));
}

/// Regression test: a baseline of ±inf matched any value (|now − base| ≤
/// rtol·∞), and NaN matched NaN, so the gate passed.
#[test]
fn non_finite_baselines_match_only_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let row = row_of(&read(&nightly_baseline()), "ff+pd");
    let with = |name: &str, v: f64| {
        edited(dir.path(), name, |f| {
            set_float(f, "rms_position_error", row, Some(v))
        })
    };
    let plus = with("plus.parquet", f64::INFINITY);
    let minus = with("minus.parquet", f64::NEG_INFINITY);
    let nan = with("nan.parquet", f64::NAN);
    let code =
        |results: &Path, base: &Path, extra: &[&str]| compare(results, base, extra).status.code();
    let real = nightly_baseline();
    for base in [&plus, &minus, &nan] {
        assert_eq!(code(&real, base, &[]), Some(1), "{}", base.display());
        // Not even a huge tolerance lets it through.
        assert_eq!(
            code(&real, base, &["--rtol", "1e300", "--atol", "1e300"]),
            Some(1)
        );
        assert_eq!(code(base, &real, &[]), Some(1));
    }
    assert_eq!(code(&plus, &plus, &[]), Some(0));
    assert_eq!(code(&minus, &minus, &[]), Some(0));
    assert_eq!(code(&plus, &minus, &[]), Some(1));
    assert_eq!(code(&minus, &plus, &[]), Some(1));
    assert_eq!(code(&nan, &nan, &[]), Some(1), "NaN is never unchanged");
    assert_eq!(code(&nan, &nan, &["--strict"]), Some(1));
    let out = compare(&real, &plus, &["--format", "json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["findings"][0]["baseline"], "inf");
    assert_eq!(json["findings"][0]["class"], "regression");
}

/// Regression test: a baseline with the right columns and no rows "matched".
#[test]
fn an_empty_baseline_is_bad_input_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let empty = edited(dir.path(), "empty.parquet", |f| *f = f.slice(0, 0));
    let out = compare(&nightly_baseline(), &empty, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("has no runs"), "{}", text(&out));
    let out = compare(&nightly_baseline(), &empty, &["--allow-empty"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("57 new runs"), "{}", text(&out));
}

/// Regression test: a baseline without run_id or status, or a trajectory
/// file, gave exit 1 (a difference) instead of 2 (a table that cannot be used).
#[test]
fn unusable_baselines_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let real = nightly_baseline();
    for column in ["run_id", "status"] {
        let path = edited(dir.path(), &format!("no_{column}.parquet"), |f| {
            *f = f.drop(column).unwrap()
        });
        let out = compare(&real, &path, &[]);
        assert_eq!(out.status.code(), Some(2), "{}", text(&out));
        assert!(
            text(&out).contains(&format!("lacks the column `{column}`")),
            "{}",
            text(&out)
        );
        // Also as the results.
        assert_eq!(compare(&path, &real, &[]).status.code(), Some(2));
    }
    let trajectory = dir.path().join("trajectory.parquet");
    let sim = bin()
        .arg("simulate")
        .arg(root().join("experiments/runs/eight_model_pd.yaml"))
        .arg("--trajectory")
        .arg(&trajectory)
        .output()
        .unwrap();
    assert!(sim.status.success(), "{}", text(&sim));
    let out = compare(&real, &trajectory, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("trajectory file"), "{}", text(&out));
    let not_parquet = dir.path().join("x.parquet");
    std::fs::write(&not_parquet, "not parquet").unwrap();
    assert_eq!(compare(&real, &not_parquet, &[]).status.code(), Some(2));
    let twice = edited(dir.path(), "twice.parquet", |f| {
        let first = f.slice(0, 1);
        f.vstack_mut(&first).unwrap();
    });
    let out = compare(&real, &twice, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("appears twice"), "{}", text(&out));
}

#[test]
fn bad_rules_and_tolerances_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let real = nightly_baseline();
    let bad_file = dir.path().join("rules.yaml");
    std::fs::write(&bad_file, "rms_position_error:\n  rtol: -1\n").unwrap();
    let bad_experiment = dir.path().join("e.yaml");
    std::fs::write(&bad_experiment, "regression:\n  rms_eror: lower\n").unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["--rtol=-1"], "--rtol must be a finite number >= 0"),
        (&["--atol", "inf"], "--atol must be a finite number >= 0"),
        (
            &["--rule", "rms_position_error=rtol=-0.1"],
            "rtol must be a finite number >= 0",
        ),
        (
            &["--rule", "rms_position_error=sideways"],
            "unknown direction",
        ),
        (&["--rule", "rms=lower"], "unknown metric `rms`"),
        (
            &["--strict", "--rule", "rms_position_error=lower"],
            "takes no --rule",
        ),
        (
            &["--rules", "/nonexistent/rules.yaml"],
            "/nonexistent/rules.yaml",
        ),
    ];
    for (extra, expected) in cases {
        let out = compare(&real, &real, extra);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {}", text(&out));
        assert!(text(&out).contains(expected), "{extra:?}: {}", text(&out));
    }
    let out = compare(&real, &real, &["--rules", bad_file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).contains("rules.yaml:2:"), "{}", text(&out));
    let out = compare(
        &real,
        &real,
        &["--experiment", bad_experiment.to_str().unwrap()],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out).contains("regression.rms_eror: unknown metric"),
        "{}",
        text(&out)
    );
}

#[test]
fn an_experiment_with_a_bad_regression_section_is_refused_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("e.yaml");
    std::fs::write(
        &file,
        "base: {sim: {duration: 1.0}}\nregression:\n  rms_position_error: {direction: down}\n",
    )
    .unwrap();
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("e.yaml:3:")
            && text(&out).contains("regression.rms_position_error.direction"),
        "{}",
        text(&out)
    );
}

#[test]
fn a_model_version_change_is_one_line_and_an_old_baseline_still_compares() {
    let dir = tempfile::tempdir().unwrap();
    let real = nightly_baseline();
    let version = neurointerface::MODEL_VERSION;
    let newer = edited(dir.path(), "v2.parquet", |f| {
        let n = f.height();
        f.with_column(Column::new("model_version".into(), vec![version + 1; n]))
            .unwrap();
    });
    let out = compare(&newer, &real, &[]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(
        t.contains(&format!(
            "baseline made with MODEL_VERSION {version}, results with {}: refresh the baseline",
            version + 1
        )),
        "{t}"
    );
    assert!(!t.contains("missing"), "{t}");
    // A baseline written before runs.parquet had the column: unknown, compared as usual.
    let old = edited(dir.path(), "old.parquet", |f| {
        *f = f.drop("model_version").unwrap()
    });
    let out = compare(&real, &old, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(text(&out).contains("57 unchanged"), "{}", text(&out));
}

#[test]
fn accept_copies_the_results_after_printing_and_refuses_failed_runs() {
    let dir = tempfile::tempdir().unwrap();
    let table = read(&nightly_baseline());
    let row = row_of(&table, "ff+pd");
    let rms = floats(&table, "rms_position_error")[row].unwrap();
    let worse = edited(dir.path(), "worse.parquet", |f| {
        set_float(f, "rms_position_error", row, Some(rms * 2.0))
    });
    let baseline_dir = dir.path().join("baseline");
    std::fs::create_dir(&baseline_dir).unwrap();
    std::fs::copy(nightly_baseline(), baseline_dir.join("runs.parquet")).unwrap();
    let out = compare(&worse, &baseline_dir, &["--accept"]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(0), "{t}");
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("regression"),
        "{t}"
    );
    assert!(t.contains("baseline updated"), "{t}");
    assert_eq!(
        std::fs::read(baseline_dir.join("runs.parquet")).unwrap(),
        std::fs::read(&worse).unwrap()
    );
    assert_eq!(compare(&worse, &baseline_dir, &[]).status.code(), Some(0));

    let failed = edited(dir.path(), "failed.parquet", |f| {
        set_string(f, "status", row, "failed")
    });
    let out = compare(&failed, &baseline_dir, &["--accept"]);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("not accepted"), "{t}");
    assert!(
        t.contains("status: ok -> failed"),
        "the comparison is printed first: {t}"
    );
    assert_eq!(
        std::fs::read(baseline_dir.join("runs.parquet")).unwrap(),
        std::fs::read(&worse).unwrap(),
        "the baseline is left as it was"
    );
    // A baseline that is not there yet is created.
    let fresh = dir.path().join("fresh");
    let out = compare(&worse, &fresh, &["--accept"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    assert!(fresh.join("runs.parquet").is_file());
}
