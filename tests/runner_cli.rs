//! The `plan` and `run` commands, driven as a user would: expansion,
//! dedupe, exclusions, zip, `--set`, validation errors with file:line and
//! key path, resume after a real kill, independence from `--jobs`, failing
//! runs, and the Parquet outputs read back.

mod common;

use std::fs;
use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use common::{
    assert_success, assert_success_of, bin, read_parquet, run_command, stderr, stdout,
    stored_record, write,
};
use neurointerface::experiment::Plan;
use neurointerface::metrics::Metrics;
use neurointerface::trajectory::StepRow;
use polars::prelude::*;

fn run(experiment: &Path, out_dir: &Path, extra: &[&str]) -> Output {
    run_command(experiment, out_dir)
        .args(extra)
        .output()
        .unwrap()
}

/// Three variants × a 3-value grid axis × a 2-value η axis × a zip group
/// of two positions, with one exclusion; the η axis only matters where the
/// fuzzy term is on, and no variant here switches it on, so η-cells merge.
const DEMO: &str = "\
name: demo
base:
  sim: {duration: 2.0}
  controller: {feedforward: model, pd: {}}
  disturbance: {mass_change: {at: 1.0, factor: 1.0}}
grid:
  disturbance.mass_change.factor: [1.0, 2.0, 3.0]
  controller.fuzzy.eta: [0.1, 1.0]
zip:
  - reference.kind: [circle, line]
    reference.speed: [0.5, 0.8]
variants:
  ff: {controller.pd: null, controller.fuzzy: null}
  ff+pd: {controller.fuzzy: null}
  soft-pd: {controller.pd.kp: [0.5, 0.5, 0.5], controller.fuzzy: null}
exclude:
  - {variant: ff, disturbance.mass_change.factor: [2.0, 3.0]}
record: {trajectories: true, every: 10}
";

#[test]
fn plan_counts_cells_exclusions_and_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "demo.yaml", DEMO);
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&out);
    let text = stdout(&out);
    // 3 variants × 3 factors × 2 η × 2 zip positions = 36 cells; the
    // exclusion removes ff with factor 2 and 3 (2 × 2 × 2 = 8 cells); the
    // η axis is switched off everywhere, so pairs of cells merge: 14 runs.
    assert!(
        text.contains("demo: 36 cells, 8 excluded, 14 merged as duplicates, 14 distinct runs"),
        "{text}"
    );
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[2].split_whitespace().collect();
    assert_eq!(
        header,
        [
            "run",
            "run_id",
            "variant",
            "disturbance.mass_change.factor",
            "controller.fuzzy.eta",
            "reference.kind",
            "reference.speed",
            "cells"
        ]
    );
    // Run 0: variant ff, factor 1, η not applying, circle; cells 0 and 2 (η = 0.1, 1.0).
    let first: Vec<&str> = lines[3].split_whitespace().collect();
    assert_eq!(first[0], "0");
    assert_eq!(first[2..], ["ff", "1.0", "-", "circle", "0.5", "0,2"]);
    assert_eq!(lines.len(), 3 + 14);
    // Nothing ran.
    assert!(!dir.path().join("results").exists());
}

/// Pins the expansion order documented in the README: `variant` slowest,
/// then grid axes in written order, then zip groups; the last fastest.
#[test]
fn expansion_order_is_variant_then_grid_then_zip_last_fastest() {
    let text = "\
base: {sim: {duration: 1.0}}
grid:
  robot.mass: [10, 20]
  controller.pd.kp: [[1, 1, 1], [2, 2, 2]]
zip:
  - reference.kind: [circle, line]
    reference.speed: [0.5, 0.8]
variants:
  a: {}
  b: {controller.known_friction: [0.0, 0.0]}
";
    let plan = Plan::from_text(text, "order.yaml", "order", &[]).unwrap();
    let rows: Vec<String> = plan
        .runs
        .iter()
        .map(|r| {
            let axes: Vec<String> = r
                .axes
                .iter()
                .map(|v| v.as_ref().map(|v| v.to_string()).unwrap_or("-".into()))
                .collect();
            format!("{} {}", r.variant.as_deref().unwrap_or(""), axes.join(" "))
        })
        .collect();
    let mut expected = Vec::new();
    for variant in ["a", "b"] {
        for mass in ["10.0", "20.0"] {
            for kp in ["[1.0,1.0,1.0]", "[2.0,2.0,2.0]"] {
                for (kind, speed) in [("\"circle\"", "0.5"), ("\"line\"", "0.8")] {
                    expected.push(format!("{variant} {mass} {kp} {kind} {speed}"));
                }
            }
        }
    }
    assert_eq!(rows, expected);
    assert_eq!(
        plan.axis_names,
        [
            "robot.mass",
            "controller.pd.kp",
            "reference.kind",
            "reference.speed"
        ]
    );
    assert_eq!(
        plan.runs.iter().map(|r| r.index).collect::<Vec<_>>(),
        (0..16).collect::<Vec<_>>()
    );
}

#[test]
fn a_variant_switching_the_fuzzy_term_off_merges_eta_cells() {
    let text = "\
base: {sim: {duration: 1.0}}
grid:
  controller.fuzzy.eta: [0.1, 1.0, 5.0]
variants:
  nn: {controller.pd: null, controller.fuzzy: null}
  nn+pd+fuzzy: {controller.pd: {}, controller.fuzzy: {}}
";
    let plan = Plan::from_text(text, "x.yaml", "x", &[]).unwrap();
    assert_eq!(plan.cells, 6);
    // nn: one run (η does not apply); nn+pd+fuzzy: three.
    assert_eq!(plan.runs.len(), 4);
    assert_eq!(plan.runs[0].cells, [0, 1, 2]);
    assert_eq!(plan.runs[0].axes, [None]);
    assert!(plan.runs[0].config().controller.fuzzy.is_none());
    let etas: Vec<f64> = plan.runs[1..]
        .iter()
        .map(|r| r.config().controller.fuzzy.as_ref().unwrap().eta)
        .collect();
    assert_eq!(etas, [0.1, 1.0, 5.0]);
    assert_eq!(
        plan.runs[1].axes,
        [Some(std::sync::Arc::new(serde_json::json!(0.1)))]
    );
}

#[test]
fn run_writes_tables_trajectories_and_resolved_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "demo.yaml", DEMO);
    let results = dir.path().join("results");
    let out = run(&file, &results, &["--jobs", "2"]);
    assert_success(&out);
    let demo = results.join("demo");

    let table = read_parquet(&demo.join("runs.parquet"));
    assert_eq!(table.height(), 14);
    let names: Vec<String> = table
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut expected: Vec<String> = [
        "run_id",
        "run_index",
        "variant",
        "disturbance.mass_change.factor",
        "controller.fuzzy.eta",
        "reference.kind",
        "reference.speed",
        "status",
        "error",
        "diverged_at",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    expected.extend(Metrics::TABLE.iter().map(|m| m.name.to_string()));
    expected.push("wall_ms".into());
    expected.push("model_version".into());
    assert_eq!(names, expected);
    let dtype = |name: &str| table.column(name).unwrap().dtype().clone();
    assert_eq!(dtype("run_id"), DataType::String);
    assert_eq!(dtype("run_index"), DataType::UInt64);
    assert_eq!(dtype("disturbance.mass_change.factor"), DataType::Float64);
    assert_eq!(dtype("reference.kind"), DataType::String);
    assert_eq!(dtype("rms_position_error"), DataType::Float64);
    // η does not apply to any run here: an all-null column.
    assert_eq!(
        table.column("controller.fuzzy.eta").unwrap().null_count(),
        14
    );
    let index: Vec<u64> = table
        .column("run_index")
        .unwrap()
        .u64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    assert_eq!(index, (0..14).collect::<Vec<u64>>());
    assert!(
        strings(&table, "status")
            .iter()
            .all(|s| s.as_deref() == Some("ok"))
    );
    assert_eq!(table.column("error").unwrap().null_count(), 14);
    // A metric that only exists with a mass change is present here.
    assert_eq!(
        table
            .column("rms_position_error_after_change")
            .unwrap()
            .null_count(),
        0
    );
    assert_eq!(table.column("nn_train_rmse").unwrap().null_count(), 14);

    // One part file per run; 2 s / 0.02 s = 100 steps, every 10th kept.
    let ids: Vec<String> = strings(&table, "run_id").into_iter().flatten().collect();
    for id in &ids {
        let part = read_parquet(&demo.join("trajectories").join(format!("{id}.parquet")));
        assert_eq!(part.height(), 10);
        assert_eq!(part.width(), 2 + StepRow::COLUMNS.len());
        assert!(
            strings(&part, "run_id")
                .iter()
                .all(|r| r.as_deref() == Some(id.as_str()))
        );
        let k: Vec<u64> = part
            .column("k")
            .unwrap()
            .u64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        assert_eq!(k, (0..10).map(|i| i * 10).collect::<Vec<u64>>());
    }
    assert_eq!(fs::read_dir(demo.join("trajectories")).unwrap().count(), 14);
    // The part files share one schema: they read as one dataset.
    let mut all: Option<DataFrame> = None;
    for entry in fs::read_dir(demo.join("trajectories")).unwrap().flatten() {
        let part = read_parquet(&entry.path());
        match &mut all {
            None => all = Some(part),
            Some(all) => {
                all.vstack_mut(&part).unwrap();
            }
        }
    }
    assert_eq!(all.unwrap().height(), 140);
    assert_eq!(fs::read_dir(demo.join("runs")).unwrap().count(), 14);

    // The resolved experiment plans the same runs, and running it finds them all done.
    let resolved = demo.join("experiment.yaml");
    let again = Plan::load(&resolved, &[]).unwrap();
    assert_eq!(
        again.runs.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
        ids
    );
    let out = run(&resolved, &results, &[]);
    assert_success(&out);
    assert!(
        stdout(&out).contains("(0 run now, 14 already done"),
        "{}",
        stdout(&out)
    );
}

#[test]
fn adding_an_axis_value_runs_only_the_new_cells_and_force_reruns_all() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results");
    let small = "name: grow\nbase: {sim: {duration: 1.0}, controller: {pd: {}}}\ngrid:\n  robot.mass: [10, 12]\n";
    let file = write(dir.path(), "grow.yaml", small);
    let out = run(&file, &results, &["--quiet"]);
    assert_success(&out);
    assert!(
        stdout(&out).contains("(2 run now, 0 already done"),
        "{}",
        stdout(&out)
    );
    assert_eq!(stderr(&out), "", "--quiet prints no progress");
    fs::write(&file, small.replace("[10, 12]", "[10, 12, 14]")).unwrap();
    let out = run(&file, &results, &[]);
    assert!(
        stdout(&out).contains("(1 run now, 2 already done"),
        "{}",
        stdout(&out)
    );
    assert!(
        stderr(&out).contains("2 of 3 runs already done"),
        "{}",
        stderr(&out)
    );
    let out = run(&file, &results, &["--force"]);
    assert!(
        stdout(&out).contains("(3 run now, 0 already done"),
        "{}",
        stdout(&out)
    );
    let table = read_parquet(&results.join("grow").join("runs.parquet"));
    assert_eq!(table.height(), 3);
    assert_eq!(
        table
            .column("robot.mass")
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect::<Vec<_>>(),
        [10.0, 12.0, 14.0]
    );
}

#[test]
fn set_overrides_a_base_key_typed_by_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "s.yaml",
        "base: {sim: {duration: 1.0}}\ngrid:\n  robot.mass: [10, 12]\n",
    );
    let plain = Plan::load(&file, &[]).unwrap();
    let set = Plan::load(
        &file,
        &["sim.duration=0.5".into(), "controller.pd={}".into()],
    )
    .unwrap();
    assert_eq!(set.runs[0].config().sim.duration, 0.5);
    assert!(set.runs[0].config().controller.pd.is_some());
    assert_ne!(plain.runs[0].id, set.runs[0].id);
    let results = dir.path().join("r");
    let out = run(
        &file,
        &results,
        &[
            "--set",
            "sim.duration=0.5",
            "--set",
            "controller.pd.kp=[2, 2, 2]",
        ],
    );
    assert_success(&out);
    let id = Plan::load(
        &file,
        &[
            "sim.duration=0.5".into(),
            "controller.pd.kp=[2, 2, 2]".into(),
        ],
    )
    .unwrap()
    .runs[0]
        .id
        .clone();
    // The two runs were one lane batch: their records are in one pack.
    let record = stored_record(&results.join("s/runs"), &id);
    assert_eq!(record["steps"], 25);
    assert_eq!(
        record["config"]["controller"]["pd"]["kp"],
        serde_json::json!([2.0, 2.0, 2.0])
    );

    // A wrong key or a wrongly typed value is bad input, named with --set.
    let out = run(
        &file,
        &results,
        &["--set", "sim.durration=2", "--set", "sim.dt=fast"],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains(
            "--set sim.durration: unknown key `durration` in `sim`; did you mean `sim.duration`?"
        ),
        "{err}"
    );
    assert!(
        err.contains("--set sim.dt: invalid type: string \"fast\", expected f64"),
        "{err}"
    );
    let out = run(&file, &results, &["--set", "novalue"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("expected KEY=VALUE"),
        "{}",
        stderr(&out)
    );
}

/// Every kind of problem, each reported with file:line:column and key path,
/// all in one go, and nothing run.
#[test]
fn every_problem_is_reported_with_file_line_and_key_path() {
    let dir = tempfile::tempdir().unwrap();
    let text = "\
name: bad
bse: {}
base:
  sim: {duration: 2, dtt: 0.01}
  controller: {pd: {kp: [1, 1, 1]}}
grid:
  controler.pd.kd: [[1, 1, 1]]
  controller.pd.kp: [1, 2]
  sim.duration: [1, \"long\", -3]
  robot.offset: [0.1, 1.0]
zip:
  - reference.kind: [circle, line]
    reference.speed: [0.5, 0.8, 1.0]
  - initial.offset: [[0, 0, 0], [0.1, 0, 0]]
    robot.mass: [10, 11]
variants:
  a: {controller.fuzzy: null}
  b: {controller.fuzzy: {etaa: 1}}
exclude:
  - {variant: c}
  - {variannt: a}
  - {initial.offset: [0, 0, 0], robot.mass: 11}
record: {trajectories: maybe, evry: 2}
";
    let file = write(dir.path(), "bad.yaml", text);
    let results = dir.path().join("results");
    let out = run(&file, &results, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    let f = file.display().to_string();
    for expected in [
        format!("{f}:2:1: bse: unknown key `bse` (did you mean `base`?)"),
        format!("{f}:4:22: base.sim.dtt: unknown key `dtt` in `sim`; did you mean `sim.dt`?"),
        format!(
            "{f}:7:3: grid.controler.pd.kd: unknown key `controler` in the run configuration; did you mean `controller`?"
        ),
        format!("{f}:8:22: grid.controller.pd.kp[0]: `controller.pd.kp` takes a list"),
        format!("{f}:9:21: grid.sim.duration[1]: invalid type: string \"long\", expected f64"),
        format!("{f}:9:29: grid.sim.duration[2]: must be > 0 (got -3)"),
        format!(
            "{f}:13:5: zip[0].reference.speed: zip group 0: `reference.speed` has 3 values but `reference.kind` has 2"
        ),
        format!(
            "{f}:18:26: variants.b.controller.fuzzy.etaa: unknown key `etaa` in `controller.fuzzy`; did you mean `controller.fuzzy.eta`?"
        ),
        format!("{f}:20:6: exclude[0].variant: \"c\" is not a value of the axis `variant`"),
        format!(
            "{f}:21:6: exclude[1].variannt: `variannt` is not an axis (did you mean `variant`?)"
        ),
        format!("{f}:22:5: exclude[2]: matches no cell of the grid"),
        format!("{f}:23:10: record.trajectories: must be true or false"),
        format!("{f}:23:31: record.evry: unknown key `evry` (did you mean `every`?)"),
    ] {
        assert!(err.contains(&expected), "missing\n  {expected}\nin\n{err}");
    }
    // A value that is valid alone but not with the base: I - m d^2 <= 0.
    assert!(
        err.contains("robot.inertia: the fierro_lewis plant needs I - m d^2 > 0"),
        "{err}"
    );
    assert!(err.contains("robot.offset=1.0"), "{err}");
    assert!(
        !results.exists(),
        "nothing may run or be written on bad input"
    );

    // plan reports the same problems, with the same exit code.
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr(&out), err);
}

#[test]
fn yaml_syntax_errors_and_missing_files_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "broken.yaml", "grid:\n  robot.mass: [1, 2\n");
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("not valid YAML"), "{}", stderr(&out));
    let out = bin()
        .arg("plan")
        .arg(dir.path().join("absent.yaml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("cannot read the file"),
        "{}",
        stderr(&out)
    );
}

/// A string column as owned values (null: None).
fn strings(frame: &DataFrame, name: &str) -> Vec<Option<String>> {
    let column = frame.column(name).unwrap().str().unwrap();
    (0..column.len())
        .map(|i| column.get(i).map(String::from))
        .collect()
}

fn table_without_wall_time(path: &Path) -> DataFrame {
    read_parquet(path).drop("wall_ms").unwrap()
}

#[test]
fn tables_are_identical_with_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "demo.yaml", DEMO);
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    assert_success(&run(&file, &one, &["--jobs", "1"]));
    assert_success(&run(&file, &two, &["--jobs", "2"]));
    let a = table_without_wall_time(&one.join("demo/runs.parquet"));
    let b = table_without_wall_time(&two.join("demo/runs.parquet"));
    assert_eq!(a.height(), 14);
    assert!(a.equals_missing(&b), "{a:?}\n{b:?}");
    let id = a
        .column("run_id")
        .unwrap()
        .str()
        .unwrap()
        .get(5)
        .unwrap()
        .to_string();
    let part = format!("demo/trajectories/{id}.parquet");
    let ta = read_parquet(&one.join(&part));
    let tb = read_parquet(&two.join(&part));
    assert!(ta.equals_missing(&tb));
}

#[test]
fn a_failing_run_does_not_stop_the_others_and_is_retried_next_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "f.yaml",
        "name: f\nbase: {sim: {duration: 1.0}, controller: {pd: {}}}\n\
         grid:\n  initial.offset: [[0, 0, 0], [0.1, 0, 0], [500, 0, 0], [0, 0.1, 0]]\n\
         record: {trajectories: true, every: 1}\n",
    );
    let results = dir.path().join("r");
    // Run 1 panics (fault injection); run 2 starts 500 m off: diverged.
    let out = run_command(&file, &results)
        .env("NEUROINTERFACE_INJECT_PANIC", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("ok 2, diverged 1, failed 1"), "{text}");
    assert!(text.contains("failed: run 1 ("), "{text}");
    assert!(stderr(&out).contains("FAILED run 1"), "{}", stderr(&out));
    let table = read_parquet(&results.join("f/runs.parquet"));
    let status: Vec<String> = strings(&table, "status").into_iter().flatten().collect();
    assert_eq!(status, ["ok", "failed", "diverged", "ok"]);
    let error = table.column("error").unwrap().str().unwrap();
    assert!(
        error
            .get(1)
            .unwrap()
            .contains("panicked: injected panic in run 1")
    );
    assert_eq!(error.get(0), None);
    let diverged_at = table.column("diverged_at").unwrap().f64().unwrap();
    assert_eq!(diverged_at.get(2), Some(0.0));
    assert_eq!(
        table
            .column("rms_position_error")
            .unwrap()
            .f64()
            .unwrap()
            .get(2),
        None
    );
    // The diverged run stopped before its first row: an empty part file
    // with the same columns as the others.
    let ids: Vec<String> = strings(&table, "run_id").into_iter().flatten().collect();
    let empty = read_parquet(&results.join(format!("f/trajectories/{}.parquet", ids[2])));
    let full = read_parquet(&results.join(format!("f/trajectories/{}.parquet", ids[0])));
    assert_eq!(empty.height(), 0);
    assert_eq!(full.height(), 50);
    assert_eq!(empty.schema(), full.schema());
    assert!(
        !results
            .join(format!("f/trajectories/{}.parquet", ids[1]))
            .exists()
    );
    // The list-valued axis is stored as JSON text.
    let offsets = table.column("initial.offset").unwrap().str().unwrap();
    assert_eq!(offsets.get(2), Some("[500.0,0.0,0.0]"));

    // Next time only the failed run runs again, and now succeeds.
    let out = run(&file, &results, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("(1 run now, 3 already done"),
        "{}",
        stdout(&out)
    );
}

fn finished_runs(dir: &Path) -> usize {
    fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".json"))
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .count()
        })
        .unwrap_or(0)
}

/// Kills a real batch with SIGKILL once some runs are stored, then checks
/// the next `run` skips exactly those and completes the rest.
#[test]
fn resume_after_kill_runs_only_what_was_not_finished() {
    let dir = tempfile::tempdir().unwrap();
    // 40 runs of 200 s (10 000 steps) each, every step stored: several
    // seconds in all, a fraction of a second each.
    let file = write(
        dir.path(),
        "k.yaml",
        "name: k\nbase: {sim: {duration: 200.0}, controller: {pd: {}}}\n\
         grid:\n  robot.mass: [9, 10, 11, 12, 13, 14, 15, 16, 17, 18]\n  \
         controller.pd.kd: [[1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4]]\n\
         record: {trajectories: true, every: 1}\n",
    );
    let results = dir.path().join("r");
    let runs_dir = results.join("k/runs");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("neurointerface"))
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&results)
        .arg("--jobs")
        .arg("2")
        .arg("--quiet")
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while finished_runs(&runs_dir) < 5 {
        assert!(Instant::now() < deadline, "no run finished in time");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch ended before it could be killed"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = finished_runs(&runs_dir);
    assert!(done < 40, "the kill came too late to test anything");
    assert!(!results.join("k/runs.parquet").exists());

    let out = run(&file, &results, &["--jobs", "2"]);
    assert_success(&out);
    let expected = format!("({} run now, {done} already done", 40 - done);
    assert!(
        stdout(&out).contains(&expected),
        "{expected} not in {}",
        stdout(&out)
    );
    let table = read_parquet(&results.join("k/runs.parquet"));
    assert_eq!(table.height(), 40);
    assert!(
        strings(&table, "status")
            .iter()
            .all(|s| s.as_deref() == Some("ok"))
    );
    assert_eq!(finished_runs(&runs_dir), 40);
    // What the killed batch was writing is cleaned up; every part file is complete.
    for sub in ["runs", "trajectories"] {
        let leftovers: Vec<_> = fs::read_dir(results.join("k").join(sub))
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
    for entry in fs::read_dir(results.join("k/trajectories"))
        .unwrap()
        .flatten()
    {
        assert_eq!(read_parquet(&entry.path()).height(), 10_000);
    }
}

/// Networks are a phase before the runs: each distinct one is trained once
/// (shared by the runs that need it), cached in DIR/cache, and loaded from
/// there next time; a network that cannot be trained fails exactly the runs
/// that need it.
#[test]
fn networks_are_trained_once_cached_and_their_failures_fail_only_their_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "nn.yaml",
        "name: nn\n\
         base:\n  sim: {duration: 1.0}\n  controller:\n    feedforward: nn\n    \
         nn: {hidden: [4], epochs: 100, training: {duration: 10.0}}\n\
         grid:\n  controller.pd.kp: [[1, 1, 1], [2, 2, 2]]\n\
         variants:\n  nn: {controller.pd: null}\n  nn+pd: {}\n  \
         diverging: {controller.nn.learning_rate: 1.0e300}\n",
    );
    let results = dir.path().join("r");
    let out = run(&file, &results, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stdout(&out);
    // nn: 1 run (the gain axis does not apply), nn+pd: 2, diverging: 2.
    assert!(
        text.contains("5 distinct runs (5 run now, 0 already done, 2 networks of which 1 trained)"),
        "{text}"
    );
    assert!(text.contains("ok 3, diverged 0, failed 2"), "{text}");
    assert!(
        text.contains("its network could not be trained: network training diverged"),
        "{text}"
    );
    assert!(
        stderr(&out).contains("training: FAILED network"),
        "{}",
        stderr(&out)
    );
    let table = read_parquet(&results.join("nn/runs.parquet"));
    let status: Vec<String> = strings(&table, "status").into_iter().flatten().collect();
    assert_eq!(status, ["ok", "ok", "ok", "failed", "failed"]);
    let rmse = table.column("nn_train_rmse").unwrap().f64().unwrap();
    assert!(rmse.get(0).unwrap() > 0.0);
    assert_eq!(rmse.get(0), rmse.get(2), "one network shared by the runs");
    assert_eq!(fs::read_dir(results.join("cache/nn")).unwrap().count(), 1);

    // Next time: only the failed runs, and only their network (which fails again).
    let out = run(&file, &results, &[]);
    assert!(
        stdout(&out).contains("(2 run now, 3 already done, 1 network of which 0 trained)"),
        "{}",
        stdout(&out)
    );
    // With --force every run again, the good network loaded from the cache.
    let out = run(&file, &results, &["--force"]);
    assert!(
        stdout(&out).contains("(5 run now, 0 already done, 2 networks of which 0 trained)"),
        "{}",
        stdout(&out)
    );
}

/// The shipped experiments stay valid: fig9 runs end to end (shortened
/// with --set), ablation plans the documented counts.
#[test]
fn shipped_experiments_plan_and_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = bin()
        .arg("plan")
        .arg(root.join("experiments/ablation.yaml"))
        .output()
        .unwrap();
    assert_success(&out);
    assert!(
        stdout(&out).contains("540 cells, 0 excluded, 240 merged as duplicates, 300 distinct runs"),
        "{}",
        stdout(&out)
    );
    for (file, counts) in [
        (
            "fig8.yaml",
            "2 cells, 0 excluded, 0 merged as duplicates, 2 distinct runs",
        ),
        (
            "fig9.yaml",
            "24 cells, 0 excluded, 0 merged as duplicates, 24 distinct runs",
        ),
    ] {
        let out = bin()
            .arg("plan")
            .arg(root.join("experiments").join(file))
            .output()
            .unwrap();
        assert_success_of(file, &out);
        assert!(stdout(&out).contains(counts), "{file}: {}", stdout(&out));
    }
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &root.join("experiments/fig9.yaml"),
        dir.path(),
        &[
            "--set",
            "sim.duration=4",
            "--set",
            "disturbance.mass_change.at=2",
            "--set",
            "controller.nn.epochs=50",
        ],
    );
    assert_success(&out);
    assert!(
        stdout(&out).contains("ok 24, diverged 0, failed 0"),
        "{}",
        stdout(&out)
    );
    let table = read_parquet(&dir.path().join("fig9/runs.parquet"));
    let variants: Vec<String> = strings(&table, "variant").into_iter().flatten().collect();
    // 8 replicates (over the NN seed) of each variant, the replicate fastest.
    let expected: Vec<&str> = ["nn+pd", "nn+pd+fuzzy_paper", "nn+pd+fuzzy_tuned"]
        .iter()
        .flat_map(|v| [*v; 8])
        .collect();
    assert_eq!(variants, expected);
    let fuzzy_rows = read_parquet(&dir.path().join(format!(
        "fig9/trajectories/{}.parquet",
        strings(&table, "run_id")[16].as_deref().unwrap()
    )));
    // 4 s / 0.02 s = 200 steps, every 5th kept; the fuzzy term acts.
    assert_eq!(fuzzy_rows.height(), 40);
    let tau_fz = fuzzy_rows.column("tau_fz_r").unwrap().f64().unwrap();
    assert!(tau_fz.into_no_null_iter().any(|t| t != 0.0));
}

/// `slurm` writes its scripts where the results directory's layout says
/// (`slurm/`, the frozen `slurm/experiment.yaml`, the same text as the
/// results' `experiment.yaml`, `slurm/logs/`); a bad `--time` is bad input
/// (exit 2), named, and nothing is submitted.
#[test]
fn slurm_writes_its_scripts_into_the_results_directory_and_refuses_a_bad_time_with_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "tiny.yaml",
        "name: tiny\nbase:\n  sim: {duration: 0.5}\n  controller: {feedforward: model, pd: {}}\n\
         grid:\n  robot.mass: [10, 12, 14]\n",
    );
    let out_dir = dir.path().join("out");
    let slurm = |extra: &[&str]| {
        bin()
            .arg("slurm")
            .arg(&file)
            .args(["--shards", "2", "--out"])
            .arg(&out_dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let out = slurm(&["--time", "1:2:3:4"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--time `1:2:3:4`: expected"),
        "{}",
        stderr(&out)
    );
    let out = slurm(&[]);
    assert_success(&out);
    let results = out_dir.join("tiny");
    let frozen = fs::read_to_string(results.join("slurm/experiment.yaml")).unwrap();
    assert_eq!(
        fs::read_to_string(results.join("experiment.yaml")).unwrap(),
        frozen
    );
    assert!(results.join("slurm/logs").is_dir());
    let merge = fs::read_to_string(results.join("slurm/merge.sh")).unwrap();
    assert!(
        merge.contains(&format!("merge {}", results.display())),
        "{merge}"
    );
    assert!(results.join("slurm/submit.sh").is_file());
}
