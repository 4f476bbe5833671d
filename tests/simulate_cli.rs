//! The `simulate` command, driven as a user would: metrics table, JSON,
//! trajectory Parquet, and errors for bad files.

mod common;

use std::fs;

use common::{assert_success, assert_success_of, bin, read_parquet, root, run_command, write};
use neurointerface::metrics::Metrics;

const SHORT_EIGHT: &str = "sim: {duration: 4.0}\ncontroller: {pd: {}}\n";

#[test]
fn json_has_status_diverged_at_and_every_metric() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "run.yaml", SHORT_EIGHT);
    let out = bin()
        .args(["simulate", "--json"])
        .arg(&config)
        .output()
        .unwrap();
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let object = json.as_object().unwrap();
    let mut keys: Vec<&str> = object.keys().map(String::as_str).collect();
    let mut expected = vec!["status", "diverged_at"];
    expected.extend(Metrics::TABLE.map(|m| m.name));
    keys.sort();
    expected.sort();
    assert_eq!(keys, expected);
    assert_eq!(json["status"], "ok");
    assert!(json["diverged_at"].is_null());
    assert!(json["rms_position_error"].as_f64().unwrap() > 0.0);
    assert!(json["rms_position_error_after_change"].is_null());
    assert!(json["nn_train_rmse"].is_null());
}

#[test]
fn table_lists_every_metric() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "run.yaml", SHORT_EIGHT);
    let out = bin().arg("simulate").arg(&config).output().unwrap();
    assert_success(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(": ok"), "{text}");
    for name in Metrics::TABLE.map(|m| m.name) {
        assert!(text.contains(name), "{name} missing from\n{text}");
    }
}

#[test]
fn trajectory_parquet_has_the_documented_columns_and_one_row_per_step() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "run.yaml", SHORT_EIGHT);
    let path = dir.path().join("out/traj.parquet");
    let out = bin()
        .arg("simulate")
        .arg(&config)
        .arg("--trajectory")
        .arg(&path)
        .output()
        .unwrap();
    assert_success(&out);
    let frame = read_parquet(&path);
    assert_eq!(frame.height(), 200);
    for name in [
        "t",
        "x",
        "y",
        "theta",
        "x_ref",
        "y_ref",
        "theta_ref",
        "e_x",
        "e_y",
        "e_theta",
        "tau_r",
        "tau_l",
        "tau_ff_r",
        "tau_ff_l",
        "tau_pd_r",
        "tau_pd_l",
        "tau_fz_r",
        "tau_fz_l",
    ] {
        let column = frame
            .column(name)
            .unwrap_or_else(|_| panic!("no column {name}"));
        assert_eq!(
            column.dtype(),
            &polars::prelude::DataType::Float64,
            "{name}"
        );
    }
    let t = frame.column("t").unwrap().f64().unwrap();
    assert_eq!(t.get(0), Some(0.0));
    assert!((t.get(199).unwrap() - 3.98).abs() < 1e-12);
}

#[test]
fn a_bad_config_names_file_line_and_key_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(
        dir.path(),
        "bad.yaml",
        "robot:\n  mass: -3\nsim:\n  dt: 0\ncontroller:\n  pdd: {}\n",
    );
    let out = bin().arg("simulate").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("bad.yaml:6:3: controller.pdd: unknown field `pdd`"),
        "{err}"
    );
    // Range errors are reported all at once, once the types are right.
    fs::write(&config, "robot:\n  mass: -3\nsim:\n  dt: 0\n").unwrap();
    let out = bin().arg("simulate").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("bad.yaml:2:3: robot.mass: must be > 0 (got -3)"),
        "{err}"
    );
    assert!(
        err.contains("bad.yaml:4:3: sim.dt: must be > 0 (got 0)"),
        "{err}"
    );
    assert!(err.contains("2 problems"), "{err}");
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let out = bin()
        .args(["simulate", "/nonexistent/x.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("/nonexistent/x.yaml") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn a_diverging_run_is_reported_as_data() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(
        dir.path(),
        "div.yaml",
        "initial: {offset: [0.01, 0, 0]}\ncontroller: {pd: {kp: [1.0e5, 1.0e5, 1.0e5], kd: [0, 0, 0]}}\n",
    );
    let out = bin()
        .args(["simulate", "--json"])
        .arg(&config)
        .output()
        .unwrap();
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "diverged");
    assert!(json["diverged_at"].as_f64().unwrap() > 0.0);
    assert!(json["rms_position_error"].is_null());
}

/// Every shipped run configuration (`experiments/runs/*.yaml`) is valid and
/// runs; NN ones are shortened (fewer epochs) to keep the suite fast.
#[test]
fn shipped_run_configs_run() {
    let dir = root().join("experiments/runs");
    let cache = tempfile::tempdir().unwrap();
    let mut count = 0;
    for entry in fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("yaml") {
            continue;
        }
        let text = fs::read_to_string(&path).unwrap();
        let config = if text.contains("feedforward: nn") {
            // Same file, fewer epochs: the network is tested in its own suite.
            let short = cache.path().join(path.file_name().unwrap());
            fs::write(&short, text.replace("epochs: 3000", "epochs: 30")).unwrap();
            short
        } else {
            path.clone()
        };
        let out = bin()
            .args(["simulate", "--json", "--cache"])
            .arg(cache.path())
            .arg(&config)
            .output()
            .unwrap();
        assert_success_of(&path.display().to_string(), &out);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["status"], "ok", "{}", path.display());
        count += 1;
    }
    assert!(count >= 8, "found {count} run configs");
}

/// A robot so heavy that Σ τ² Δt overflows part-way (issue 10): the run is
/// `diverged` at the step where the metric stopped being finite, with null
/// metrics, and `simulate`'s text, its JSON, the run record and
/// `runs.parquet` (first written and rebuilt by a no-op rerun) all say the
/// same; no `inf` anywhere.
#[test]
fn a_run_whose_metrics_overflow_is_diverged_everywhere_alike() {
    let dir = tempfile::tempdir().unwrap();
    let robot = "robot: {mass: 3.0e155, inertia: 3.0e155, offset: 0.0}\nsim: {duration: 6.0}\ncontroller: {pd: {}}\n";
    let config = write(dir.path(), "heavy.yaml", robot);
    let out = bin()
        .args(["simulate", "--json"])
        .arg(&config)
        .output()
        .unwrap();
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "diverged", "{json}");
    let at = json["diverged_at"].as_f64().unwrap();
    assert!(at > 0.0 && at < 6.0, "{json}");
    for metric in &Metrics::TABLE {
        assert!(json[metric.name].is_null(), "{}: {json}", metric.name);
    }
    let text = bin().arg("simulate").arg(&config).output().unwrap();
    assert_success(&text);
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    assert!(text.contains(": diverged"), "{text}");
    assert!(text.contains(&format!("diverged at t = {at} s")), "{text}");
    assert!(!text.contains("inf"), "{text}");

    let indented: String = robot.lines().map(|l| format!("  {l}\n")).collect();
    let experiment = write(
        dir.path(),
        "heavy_exp.yaml",
        &format!("name: heavy\nbase:\n{indented}"),
    );
    let results = dir.path().join("results");
    let table = || {
        let out = run_command(&experiment, &results)
            .arg("--quiet")
            .output()
            .unwrap();
        assert_success(&out);
        read_parquet(&results.join("heavy/runs.parquet"))
    };
    for (pass, t) in [table(), table()].iter().enumerate() {
        assert_eq!(t.height(), 1);
        let status = t
            .column("status")
            .unwrap()
            .str()
            .unwrap()
            .get(0)
            .map(String::from);
        assert_eq!(status.as_deref(), Some("diverged"), "pass {pass}");
        let got = t
            .column("diverged_at")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .unwrap();
        assert_eq!(got.to_bits(), at.to_bits(), "pass {pass}");
        for metric in &Metrics::TABLE {
            let column = t.column(metric.name).unwrap();
            assert_eq!(
                column.null_count(),
                1,
                "pass {pass}: {} = {column:?}",
                metric.name
            );
        }
    }
    let runs = fs::read_dir(results.join("heavy/runs")).unwrap();
    let records: Vec<_> = runs
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    assert_eq!(records.len(), 1);
    let record: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&records[0]).unwrap()).unwrap();
    assert_eq!(record["status"], "diverged");
    assert_eq!(
        record["diverged_at"].as_f64().unwrap().to_bits(),
        at.to_bits()
    );
    for metric in &Metrics::TABLE {
        assert!(
            record["metrics"][metric.name].is_null(),
            "{}: {record}",
            metric.name
        );
    }
}
