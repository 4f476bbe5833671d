//! `simulate` with `feedforward: nn`: the first call trains the network and
//! caches it under `--cache`, the second loads it; both say which.

mod common;

use std::fs;

use common::{assert_success, bin, root, write};

/// A cheap network (1000 samples, 200 epochs) on a short eight with PD.
const SMALL_NN: &str = "sim: {duration: 4.0}\nreference: {kind: eight}\ncontroller:\n  feedforward: nn\n  pd: {}\n  nn: {epochs: 200, training: {duration: 20.0}}\n";

#[test]
fn first_run_trains_and_caches_the_network_the_second_loads_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "nn.yaml", SMALL_NN);
    let cache = dir.path().join("cache");

    let out = bin()
        .arg("simulate")
        .arg(&config)
        .arg("--cache")
        .arg(&cache)
        .output()
        .unwrap();
    assert_success(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("network: trained in"), "{text}");
    assert!(text.contains("(200 epochs)"), "{text}");
    let files: Vec<_> = fs::read_dir(cache.join("nn")).unwrap().collect();
    assert_eq!(files.len(), 1, "one cache file");
    let file = files[0].as_ref().unwrap().path();
    assert_eq!(file.extension().and_then(|e| e.to_str()), Some("json"));
    assert!(text.contains(&file.display().to_string()), "{text}");

    // Second call, JSON: the note goes to stderr, stdout stays one JSON object.
    let out = bin()
        .args(["simulate", "--json"])
        .arg(&config)
        .arg("--cache")
        .arg(&cache)
        .output()
        .unwrap();
    assert_success(&out);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("network: loaded from cache"), "{err}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "ok");
    assert!(json["nn_train_rmse"].as_f64().unwrap() > 0.0);
    assert!(json["nn_validation_rmse"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_unwritable_cache_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "nn.yaml", SMALL_NN);
    // A file where the cache directory should be.
    let blocker = dir.path().join("cache");
    fs::write(&blocker, "not a directory").unwrap();
    let out = bin()
        .arg("simulate")
        .arg(&config)
        .arg("--cache")
        .arg(&blocker)
        .output()
        .unwrap();
    // A bad --cache is bad input, told before anything trains (exit 2).
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--cache"), "{err}");
    assert!(err.contains("is a file, not a directory"), "{err}");
    assert!(err.contains(&blocker.display().to_string()), "{err}");
}

#[test]
fn the_fig8_example_runs_and_pd_holds_the_robot_on_the_eight() {
    let example = root().join("experiments/runs/fig8_nn.yaml");
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["simulate", "--json"])
        .arg(&example)
        .arg("--cache")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_success(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "ok");
    // Measured 6.2 mm (see control::nn::tests for the Fig. 8 comparison).
    assert!(
        json["rms_position_error"].as_f64().unwrap() < 0.02,
        "{json}"
    );
}
