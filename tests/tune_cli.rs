//! `neurointerface tune`: every bad `search:` refused at its line and key;
//! the same search for any `--jobs` and after a kill -9 and resume; a
//! finished search reruns nothing; and on a two-parameter case the winner
//! is as good as the optimum of an independent grid run with `run`.

mod common;

use std::path::Path;
use std::process::Output;

use common::{assert_success, bin, read_parquet, stderr, stdout, write};
use polars::prelude::DataType;

/// A small experiment: 4 s runs, two variants, 8 replicates.
const TINY: &str = "name: tiny
base:
  sim: {dt: 0.02, duration: 4.0}
  reference: {kind: eight}
  disturbance:
    mass_change: {at: 2.0, factor: 2.0}
  controller:
    feedforward: model
    pd: {}
variants:
  ff+pd: {controller.fuzzy: null}
  ff+pd+fuzzy: {controller.fuzzy: {inputs: [e_long, e_lat, e_theta], labels: 3, range: [0.05, 0.05, 0.05]}}
replicates:
  count: 8
  seed: 1
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
analysis: {reference: ff+pd}
search:
  objective: rms_position_error_after_change
  budget: BUDGET
  seed: 7
  space:
    controller.fuzzy.eta: {log_uniform: {lo: 1.0, hi: 3000.0}}
    controller.fuzzy.range: {log_uniform: {lo: 0.005, hi: 0.5}, tied: true}
    controller.fuzzy.labels: {choice: [2, 3]}
    controller.pd.kp: {uniform: {lo: [0.2, 0.2, 0.2], hi: [5.0, 5.0, 5.0]}}
  holdout: {count: 10, seed: 99}
";

fn tiny(budget: u32) -> String {
    TINY.replace("BUDGET", &budget.to_string())
}

fn tune(file: &Path, out: &Path, jobs: &str) -> Output {
    bin()
        .arg("tune")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--jobs", jobs, "--quiet"])
        .output()
        .unwrap()
}

fn bad(dir: &Path, name: &str, text: &str) -> String {
    let file = write(dir, &format!("{name}.yaml"), text);
    let out = tune(&file, &dir.join("out"), "1");
    assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
    assert!(
        !dir.join("out").join("tiny").exists(),
        "{name}: nothing is written"
    );
    stderr(&out)
}

#[test]
fn every_bad_search_is_refused_at_its_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = tiny(400);
    let cases: [(&str, String, &[&str]); 10] = [
        (
            "empty_bounds",
            base.replace("hi: 3000.0}}", "hi: 1.0}}"),
            &[
                "tiny_or_file:",
                "search.space.controller.fuzzy.eta.log_uniform",
                "empty bounds",
            ],
        ),
        (
            "inverted_bounds",
            base.replace(
                "lo: [0.2, 0.2, 0.2], hi: [5.0, 5.0, 5.0]",
                "lo: [0.2, 6.0, 0.2], hi: [5.0, 5.0, 5.0]",
            ),
            &[
                "search.space.controller.pd.kp.uniform",
                "inverted bounds (element 1)",
            ],
        ),
        (
            "log_lo",
            base.replace("lo: 0.005, hi: 0.5", "lo: 0.0, hi: 0.5"),
            &[
                "search.space.controller.fuzzy.range.log_uniform.lo",
                "log_uniform needs lo > 0",
            ],
        ),
        (
            "unknown_key",
            base.replace("controller.fuzzy.eta:", "controller.fuzzy.etta:"),
            &["search.space.controller.fuzzy.etta", "eta"],
        ),
        (
            "tied_scalar",
            base.replace(
                "{log_uniform: {lo: 1.0, hi: 3000.0}}",
                "{log_uniform: {lo: 1.0, hi: 3000.0}, tied: true}",
            ),
            &[
                "search.space.controller.fuzzy.eta.tied",
                "holds a number, not a list",
            ],
        ),
        (
            "empty_choice",
            base.replace("choice: [2, 3]", "choice: []"),
            &[
                "search.space.controller.fuzzy.labels.choice",
                "a list of 1 to",
            ],
        ),
        (
            "small_budget",
            tiny(9),
            &[
                "search.budget",
                "smaller than one race to the first test",
                "at least 10",
            ],
        ),
        (
            "holdout_seed",
            base.replace("{count: 10, seed: 99}", "{count: 10, seed: 1}"),
            &["search.holdout.seed", "is the seed of `replicates:` (1)"],
        ),
        (
            "no_replicates",
            {
                let start = base.find("replicates:").unwrap();
                let end = base.find("analysis:").unwrap();
                format!("{}{}", &base[..start], &base[end..])
            },
            &["search", "this file has none"],
        ),
        (
            "no_search",
            base[..base.find("search:").unwrap()].to_string(),
            &["has no `search:` section"],
        ),
    ];
    for (name, text, wanted) in cases {
        let message = bad(d, name, &text);
        for w in wanted {
            let w = w.replace("tiny_or_file:", &format!("{name}.yaml:"));
            assert!(message.contains(&w), "{name}: `{w}` not in:\n{message}");
        }
        if name != "no_search" {
            // file:line:column before the key.
            assert!(
                message.contains(&format!("{name}.yaml:")),
                "{name}: {message}"
            );
        }
    }
}

/// The search's outputs, byte for byte.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let search = dir.join("tiny/search");
    let mut files = vec![
        "trials.parquet".to_string(),
        "tuned.parquet".to_string(),
        "report.md".to_string(),
    ];
    let mut best: Vec<String> = std::fs::read_dir(search.join("best"))
        .unwrap()
        .map(|e| format!("best/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    best.sort();
    files.extend(best);
    files
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(search.join(&f)).unwrap_or_else(|e| panic!("{f}: {e}"));
            (f, bytes)
        })
        .collect()
}

/// The same files with the same bytes (named, not dumped, when not).
fn same_outputs(got: &[(String, Vec<u8>)], want: &[(String, Vec<u8>)], what: &str) {
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(got), names(want), "{what}: other files");
    for ((name, a), (_, b)) in got.iter().zip(want) {
        assert!(a == b, "{what}: {name} differs");
    }
}

#[test]
fn a_search_is_the_same_for_any_jobs_and_after_kill_and_resume_and_a_finished_one_reruns_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "tiny.yaml", &tiny(600));
    let one = dir.path().join("one");
    let out = tune(&file, &one, "1");
    assert_success(&out);
    let reference = outputs(&one);
    let two = dir.path().join("two");
    assert_success(&tune(&file, &two, "2"));
    same_outputs(&outputs(&two), &reference, "--jobs 2");

    // A finished search reruns nothing and writes the same files.
    let again = tune(&file, &one, "2");
    assert_success(&again);
    assert!(stdout(&again).contains("(0 run now,"), "{}", stdout(&again));
    same_outputs(&outputs(&one), &reference, "a rerun");

    // Killed part way (SIGKILL as soon as a first batch is stored), then
    // resumed: the same files as a search never interrupted. A larger
    // budget, so that the kill lands well before the end.
    let long = write(dir.path(), "long.yaml", &tiny(4000));
    let clean = dir.path().join("clean");
    assert_success(&tune(&long, &clean, "2"));
    let reference = outputs(&clean);
    let killed = dir.path().join("killed");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_neurointerface"))
        .arg("tune")
        .arg(&long)
        .arg("--out")
        .arg(&killed)
        .args(["--jobs", "1", "--quiet"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let runs = killed.join("tiny/search/runs");
    let started = std::time::Instant::now();
    while std::fs::read_dir(&runs).map_or(0, |d| d.count()) == 0 && started.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        !killed.join("tiny/search/tuned.parquet").exists(),
        "the kill came after the end: nothing was resumed"
    );
    let resumed = tune(&long, &killed, "2");
    assert_success(&resumed);
    assert!(
        !stdout(&resumed).contains("(0 run now,"),
        "{}",
        stdout(&resumed)
    );
    same_outputs(&outputs(&killed), &reference, "resumed after kill -9");
}

#[test]
fn the_tables_hold_every_candidate_and_the_held_out_comparison() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "tiny.yaml", &tiny(400));
    let out = tune(&file, dir.path(), "2");
    assert_success(&out);
    let search = dir.path().join("tiny/search");
    let trials = read_parquet(&search.join("trials.parquet"));
    for column in [
        "variant",
        "candidate",
        "iteration",
        "controller.fuzzy.eta",
        "controller.fuzzy.range",
        "controller.fuzzy.labels",
        "controller.pd.kp[0]",
        "replicates",
        "mean",
        "ci_low",
        "ci_high",
        "status",
        "eliminated_after",
        "best",
    ] {
        assert!(
            trials.column(column).is_ok(),
            "trials.parquet has no `{column}`"
        );
    }
    // The labels are integers, the fuzzy keys null for ff+pd.
    assert_eq!(
        trials.column("controller.fuzzy.labels").unwrap().dtype(),
        &DataType::Int64
    );
    let variant = trials.column("variant").unwrap().str().unwrap().clone();
    let eta = trials
        .column("controller.fuzzy.eta")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    for i in 0..trials.height() {
        assert_eq!(variant.get(i) == Some("ff+pd"), eta.get(i).is_none());
    }
    // One best per search, each spent within its budget.
    let best = trials.column("best").unwrap().bool().unwrap().clone();
    assert_eq!(best.iter().filter(|b| *b == Some(true)).count(), 2);
    let tuned = read_parquet(&search.join("tuned.parquet"));
    assert_eq!(tuned.height(), 2);
    let runs = tuned.column("search_runs").unwrap().u64().unwrap().clone();
    assert!(runs.iter().all(|r| r.unwrap() <= 400));
    let held = tuned
        .column("holdout_replicates")
        .unwrap()
        .u64()
        .unwrap()
        .clone();
    assert!(held.iter().all(|r| r == Some(10)));
    // The fuzzy variant is compared with the reference on 10 pairs.
    let verdict = tuned.column("verdict").unwrap().str().unwrap().clone();
    assert!(verdict.get(0).is_none());
    assert!(verdict.get(1).is_some());
    let pairs = tuned.column("n_pairs").unwrap().u64().unwrap().clone();
    assert_eq!(pairs.get(1), Some(10));
    // The winner's configuration runs with `simulate`.
    let best_yaml = search.join("best/ff+pd+fuzzy.yaml");
    let sim = bin()
        .arg("simulate")
        .arg(&best_yaml)
        .arg("--json")
        .output()
        .unwrap();
    assert_success(&sim);
    let json: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    let simulated = json["rms_position_error_after_change"].as_f64().unwrap();
    // It holds the tuned values of tuned.parquet.
    let config: serde_yaml_ng::Value =
        serde_yaml_ng::from_str(&std::fs::read_to_string(&best_yaml).unwrap()).unwrap();
    let tuned_eta = tuned
        .column("controller.fuzzy.eta")
        .unwrap()
        .f64()
        .unwrap()
        .get(1)
        .unwrap();
    assert_eq!(
        config["controller"]["fuzzy"]["eta"].as_f64(),
        Some(tuned_eta)
    );
    let holdout = read_parquet(&search.join("holdout_runs.parquet"));
    assert_eq!(holdout.height(), 20);
    assert!(simulated.is_finite() && simulated > 0.0);
    // The report section names the comparison and links its plots.
    let md = std::fs::read_to_string(search.join("report.md")).unwrap();
    assert!(md.contains("## Tuned ablation"), "{md}");
    assert!(md.contains("| ff+pd | "), "{md}");
    assert!(md.contains("(search_convergence.svg)"), "{md}");
    assert!(search.join("search_convergence.svg").exists());
}

/// Two tied gains, kp and kd of the PD term, on 8 replicates: the grid
/// optimum of an 11 × 11 `run` (an independent path: the plan's own cells)
/// against the winner of a race of 1200 runs.
#[test]
fn the_winner_of_a_two_parameter_search_is_as_good_as_an_independent_grid_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let common = "base:
  sim: {dt: 0.02, duration: 4.0}
  reference: {kind: eight}
  disturbance:
    mass_change: {at: 2.0, factor: 2.5}
  controller: {feedforward: model, pd: {}}
replicates:
  count: 8
  seed: 3
  draw:
    initial.offset: {uniform: {lo: [-0.05, -0.05, -0.05], hi: [0.05, 0.05, 0.05]}}
";
    // 11 values from 0.5 to 5, evenly on a log scale: the search's range.
    let values: Vec<f64> = (0..11)
        .map(|i| 0.5 * 10f64.powf(f64::from(i) / 10.0))
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("[{x}, {x}, {x}]"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let grid = format!(
        "name: grid\n{common}grid:\n  controller.pd.kp: [{}]\n  controller.pd.kd: [{}]\n",
        list(&values),
        list(&values)
    );
    let grid_file = write(dir.path(), "grid.yaml", &grid);
    let run = bin()
        .arg("run")
        .arg(&grid_file)
        .arg("--out")
        .arg(dir.path())
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert_success(&run);
    let runs = read_parquet(&dir.path().join("grid/runs.parquet"));
    let text = |name: &str| -> Vec<String> {
        let c = runs.column(name).unwrap();
        (0..runs.height())
            .map(|i| c.get(i).unwrap().to_string())
            .collect()
    };
    let (kps, kds) = (text("controller.pd.kp"), text("controller.pd.kd"));
    let metric = runs
        .column("rms_position_error_after_change")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    let mut sums: std::collections::BTreeMap<(String, String), (f64, usize)> = Default::default();
    for i in 0..runs.height() {
        let e = sums.entry((kps[i].clone(), kds[i].clone())).or_default();
        e.0 += metric.get(i).expect("every grid run is ok");
        e.1 += 1;
    }
    assert_eq!(sums.len(), 121);
    assert!(sums.values().all(|(_, n)| *n == 8));
    let grid_best = sums
        .values()
        .map(|(s, n)| s / *n as f64)
        .fold(f64::INFINITY, f64::min);
    let search = format!(
        "name: two\n{common}search:\n  objective: rms_position_error_after_change\n  budget: 1200\n  seed: 5\n  \
         space:\n    controller.pd.kp: {{log_uniform: {{lo: 0.5, hi: 5.0}}, tied: true}}\n    \
         controller.pd.kd: {{log_uniform: {{lo: 0.5, hi: 5.0}}, tied: true}}\n  holdout: {{count: 4, seed: 4}}\n"
    );
    let search_file = write(dir.path(), "two.yaml", &search);
    let out = bin()
        .arg("tune")
        .arg(&search_file)
        .arg("--out")
        .arg(dir.path())
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert_success(&out);
    let tuned = read_parquet(&dir.path().join("two/search/tuned.parquet"));
    let kp = tuned
        .column("controller.pd.kp")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    let kd = tuned
        .column("controller.pd.kd")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    // The winner on all 8 replicates (a race may have stopped it earlier),
    // by `run` on a file of its own.
    let check = format!(
        "name: check\n{}",
        common.replace(
            "pd: {}",
            &format!("pd: {{kp: [{kp}, {kp}, {kp}], kd: [{kd}, {kd}, {kd}]}}")
        )
    );
    let check_file = write(dir.path(), "check.yaml", &check);
    let run = bin()
        .arg("run")
        .arg(&check_file)
        .arg("--out")
        .arg(dir.path())
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert_success(&run);
    let checked = read_parquet(&dir.path().join("check/runs.parquet"));
    assert_eq!(checked.height(), 8);
    let winner = checked
        .column("rms_position_error_after_change")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.expect("ok"))
        .sum::<f64>()
        / 8.0;
    assert!(
        winner <= grid_best * 1.02,
        "winner kp {kp}, kd {kd}: {winner} vs the grid optimum {grid_best}"
    );
}

/// `plan` says what `tune` would do; `tune` without `--quiet` (stderr not a
/// terminal) prints a line per search each time its iteration changes, and
/// the held-out stage.
#[test]
fn plan_tells_the_search_and_tune_prints_plain_progress_lines() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "tiny.yaml", &tiny(400));
    let plan = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&plan);
    assert!(
        stdout(&plan).contains(
            "search: `rms_position_error_after_change` by race, 4 keys, at most 400 runs for each \
             of 2 variant × cell searches, then 10 held-out replicates per winner (`tune`)"
        ),
        "{}",
        stdout(&plan)
    );
    let out = bin()
        .arg("tune")
        .arg(&file)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_success(&out);
    let err = stderr(&out);
    for wanted in [
        "search ff+pd: iteration 1, ",
        "search ff+pd+fuzzy: iteration 2, ",
        " alive, best ",
        "held-out check: 2 winners × 10 fresh replicates",
    ] {
        assert!(err.contains(wanted), "`{wanted}` not in:\n{err}");
    }
    assert!(
        stdout(&out).contains("ff+pd+fuzzy vs ff+pd (held-out): "),
        "{}",
        stdout(&out)
    );
}
