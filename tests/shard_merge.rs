//! Shards and merge: `run --shard K/N` for every K, then `merge`, gives the
//! table and trajectory dataset of an unsharded run; missing shards and
//! conflicting records are named.

mod common;

use std::fs;
use std::path::Path;

use common::{assert_success_of, bin, read_parquet, run_command, stderr, write};
use polars::prelude::DataFrame;

/// 12 runs of mixed durations and rule counts, trajectories kept.
const EXPERIMENT: &str = "name: mix
base:
  sim: {duration: 2.0}
  controller: {feedforward: model, pd: {}, fuzzy: {labels: 3}}
grid:
  sim.duration: [1.0, 2.0, 4.0]
  controller.fuzzy.labels: [1, 2, 3, 5]
record: {trajectories: true, every: 7}
";

fn run(exp: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    run_command(exp, out)
        .args(["--quiet", "--jobs", "2"])
        .args(extra)
        .output()
        .unwrap()
}

fn merge(dirs: &[&Path]) -> std::process::Output {
    bin()
        .arg("merge")
        .args(dirs.iter().map(|d| d.to_str().unwrap()))
        .output()
        .unwrap()
}

/// The table without `wall_ms`, which is a timing.
fn table(dir: &Path) -> DataFrame {
    read_parquet(&dir.join("runs.parquet"))
        .drop("wall_ms")
        .unwrap()
}

fn trajectories(dir: &Path) -> Vec<(String, DataFrame)> {
    let mut files: Vec<_> = fs::read_dir(dir.join("trajectories"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                read_parquet(p),
            )
        })
        .collect()
}

#[test]
fn sharded_and_merged_equals_unsharded_for_one_three_and_seven_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = write(tmp.path(), "mix.yaml", EXPERIMENT);
    let local = tmp.path().join("local");
    assert_success_of("unsharded run", &run(&exp, &local, &[]));
    let reference = table(&local.join("mix"));
    assert_eq!(reference.height(), 12);
    let reference_trajectories = trajectories(&local.join("mix"));
    assert_eq!(reference_trajectories.len(), 12);
    for n in [1u32, 3, 7] {
        let out = tmp.path().join(format!("shared{n}"));
        let mut seen = std::collections::BTreeSet::new();
        for k in 1..=n {
            let before: std::collections::BTreeSet<_> = list(&out.join("mix").join("runs"));
            assert_success_of("shard", &run(&exp, &out, &["--shard", &format!("{k}/{n}")]));
            assert!(
                !out.join("mix/runs.parquet").exists(),
                "a shard wrote runs.parquet"
            );
            // No two shards write the same record.
            let after = list(&out.join("mix").join("runs"));
            for new in after.difference(&before) {
                assert!(seen.insert(new.clone()), "{new} written twice");
            }
        }
        assert_eq!(seen.len(), 12, "N = {n}");
        assert_success_of("merge", &merge(&[&out.join("mix")]));
        let merged = table(&out.join("mix"));
        for (a, b) in merged.columns().iter().zip(reference.columns()) {
            assert_eq!(a.name(), b.name());
            assert!(
                a.as_materialized_series()
                    .equals_missing(b.as_materialized_series()),
                "N = {n}: column {} differs: {:?} vs {:?}",
                a.name(),
                a.as_materialized_series().get(0),
                b.as_materialized_series().get(0)
            );
        }
        assert!(merged.equals_missing(&reference), "N = {n}: tables differ");
        same_trajectories(&trajectories(&out.join("mix")), &reference_trajectories);
    }
    // Shards in separate directories (no shared filesystem), merged into a fresh one.
    let parts: Vec<_> = (1..=3)
        .map(|k| tmp.path().join(format!("part{k}")))
        .collect();
    for (k, part) in parts.iter().enumerate() {
        assert_success_of(
            "shard",
            &run(&exp, part, &["--shard", &format!("{}/3", k + 1)]),
        );
    }
    let target = tmp.path().join("merged/mix");
    let dirs: Vec<_> = std::iter::once(target.clone())
        .chain(parts.iter().map(|p| p.join("mix")))
        .collect();
    let dirs: Vec<&Path> = dirs.iter().map(|p| p.as_path()).collect();
    assert_success_of("merge of separate directories", &merge(&dirs));
    assert!(table(&target).equals_missing(&reference), "tables differ");
    same_trajectories(&trajectories(&target), &reference_trajectories);
}

#[track_caller]
fn same_trajectories(a: &[(String, DataFrame)], b: &[(String, DataFrame)]) {
    assert_eq!(a.len(), b.len());
    for ((na, fa), (nb, fb)) in a.iter().zip(b) {
        assert_eq!(na, nb);
        assert!(fa.equals_missing(fb), "{na} differs");
    }
}

fn list(dir: &Path) -> std::collections::BTreeSet<String> {
    fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_missing_shard_makes_merge_exit_1_naming_it_and_its_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = write(tmp.path(), "mix.yaml", EXPERIMENT);
    let out = tmp.path().join("r");
    for k in [1, 3] {
        assert_success_of("shard", &run(&exp, &out, &["--shard", &format!("{k}/3")]));
    }
    let result = merge(&[&out.join("mix")]);
    assert_eq!(result.status.code(), Some(1));
    let err = stderr(&result);
    assert!(err.contains("shard 2/3"), "{err}");
    assert!(
        !err.contains("shard 1/3") && !err.contains("shard 3/3"),
        "{err}"
    );
    assert!(!out.join("mix/runs.parquet").exists());
    // Running the missing shard completes it.
    assert_success_of("shard 2", &run(&exp, &out, &["--shard", "2/3"]));
    assert_success_of("merge", &merge(&[&out.join("mix")]));
}

#[test]
fn an_edited_shard_record_is_not_trusted_and_a_failed_run_is_named_with_its_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = write(tmp.path(), "mix.yaml", EXPERIMENT);
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    assert_success_of("a", &run(&exp, &a, &[]));
    assert_success_of("b", &run(&exp, &b, &[]));
    let merged = tmp.path().join("m/mix");
    // Same records: agree (timings differ).
    assert_success_of("merge", &merge(&[&merged, &a.join("mix"), &b.join("mix")]));
    // One record edited in b: conflict.
    let record = fs::read_dir(b.join("mix/runs"))
        .unwrap()
        .flatten()
        .next()
        .unwrap()
        .path();
    let text = fs::read_to_string(&record).unwrap();
    let edited = text.replacen("\"steps\":", "\"steps\":1", 1);
    assert_ne!(text, edited);
    fs::write(&record, edited).unwrap();
    // The edited record no longer matches its checksum: it is not trusted,
    // so it cannot conflict; the merge takes the verified copy from `a`.
    let result = merge(&[&tmp.path().join("m2/mix"), &a.join("mix"), &b.join("mix")]);
    assert_success_of("merge past an edited record", &result);
    assert!(tmp.path().join("m2/mix/runs.parquet").is_file());
    // ... and is named, with why, as `run` names one.
    let err = stderr(&result);
    assert!(
        err.contains(&format!("not trusted: {}", record.display())) && err.contains("checksum"),
        "{err}"
    );

    // A shard with an injected panic: its run fails, merge names it and its shard.
    let out = tmp.path().join("f");
    for k in 1..=3 {
        let mut cmd = run_command(&exp, &out);
        cmd.args(["-q", "--shard", &format!("{k}/3")]);
        cmd.env("NEUROINTERFACE_INJECT_PANIC", "4");
        cmd.output().unwrap();
    }
    let result = merge(&[&out.join("mix")]);
    assert_eq!(result.status.code(), Some(1));
    let err = stderr(&result);
    assert!(
        err.contains("failed: run 4 ") && err.contains("in shard "),
        "{err}"
    );
    assert!(
        out.join("mix/runs.parquet").exists(),
        "failed runs are rows of the table, as for run"
    );
}

/// A shard reads the records of its own runs only: with every record of a
/// finished unsharded run damaged, shard 1/3 distrusts (and reruns) just the
/// runs of its part, never those its neighbours will run.
#[test]
fn a_shard_reads_only_the_records_of_its_own_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = write(tmp.path(), "mix.yaml", EXPERIMENT);
    let out = tmp.path().join("o");
    assert_success_of("unsharded", &run(&exp, &out, &[]));
    let runs = out.join("mix/runs");
    let records: Vec<_> = list(&runs)
        .into_iter()
        .filter(|name| name.ends_with(".json"))
        .map(|name| runs.join(name))
        .collect();
    assert_eq!(records.len(), 12);
    for record in &records {
        let text = fs::read_to_string(record).unwrap();
        let edited = text.replacen("\"steps\":", "\"steps\":1", 1);
        assert_ne!(text, edited);
        fs::write(record, edited).unwrap();
    }
    let result = run(&exp, &out, &["--shard", "1/3"]);
    assert_success_of("shard 1/3", &result);
    let err = stderr(&result);
    let distrusted = err.lines().filter(|l| l.contains("runs again")).count();
    let manifest: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(out.join("mix/shards/shard-1-of-3.json")).unwrap(),
    )
    .unwrap();
    let part = manifest["runs"].as_u64().unwrap() as usize;
    assert!(part > 0 && part < 12, "{manifest}");
    assert_eq!(distrusted, part, "{err}");
}

/// 24 runs of one shape without trajectories: lane batches, their records
/// in packs.
const PACKED: &str = "name: packed
base:
  sim: {duration: 1.0}
  controller: {feedforward: model, pd: {}, fuzzy: {labels: 3}}
grid:
  robot.mass: [9.0, 9.5, 10.0, 10.5, 11.0, 11.5]
  controller.pd.kd: [[1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4]]
";

/// Shards whose records are in packs, in one shared directory and in
/// separate ones, merge into the unsharded table; every run's record is
/// written by exactly one shard.
#[test]
fn shards_of_lane_batches_store_packs_and_merge_into_the_unsharded_table() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = write(tmp.path(), "packed.yaml", PACKED);
    let local = tmp.path().join("local");
    assert_success_of("unsharded run", &run(&exp, &local, &[]));
    let reference = table(&local.join("packed"));
    assert_eq!(reference.height(), 24);
    let shared = tmp.path().join("shared");
    let mut ids = Vec::new();
    for k in 1..=3 {
        let before = common::stored_records(&shared.join("packed/runs")).len();
        assert_success_of(
            "shard",
            &run(&exp, &shared, &["--shard", &format!("{k}/3")]),
        );
        let stored = common::stored_records(&shared.join("packed/runs"));
        assert!(stored.iter().any(|(at, _)| at.line.is_some()), "no pack");
        assert_eq!(stored.len(), before + 8, "shard {k}/3");
        ids.extend(stored.into_iter().map(|(_, v)| v["run_id"].clone()));
    }
    ids.sort_by_key(|v| v.to_string());
    ids.dedup();
    assert_eq!(ids.len(), 24);
    assert_success_of("merge", &merge(&[&shared.join("packed")]));
    assert!(table(&shared.join("packed")).equals_missing(&reference));

    // Separate directories: the packed records are copied in, each as a file.
    let parts: Vec<_> = (1..=2).map(|k| tmp.path().join(format!("p{k}"))).collect();
    for (k, part) in parts.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        assert_success_of("shard", &run(&exp, part, &["--shard", &shard]));
    }
    let target = tmp.path().join("merged/packed");
    let dirs = [
        target.clone(),
        parts[0].join("packed"),
        parts[1].join("packed"),
    ];
    let dirs: Vec<&Path> = dirs.iter().map(|p| p.as_path()).collect();
    assert_success_of("merge of separate directories", &merge(&dirs));
    assert!(table(&target).equals_missing(&reference));
    let copied = common::stored_records(&target.join("runs"));
    assert_eq!(copied.len(), 24);
    assert!(copied.iter().all(|(at, _)| at.line.is_none()));
}

/// Merging a directory that holds no experiment is bad input (exit 2, the
/// kind of `MergeError::NoExperiment`), told once, with what to do.
#[test]
fn merge_of_a_directory_without_an_experiment_exits_2_saying_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let result = merge(&[dir.path()]);
    assert_eq!(result.status.code(), Some(2), "{}", stderr(&result));
    let err = stderr(&result);
    assert_eq!(err.matches("error: ").count(), 1, "{err}");
    assert!(
        err.contains("no experiment.yaml in")
            && err.contains("run the experiment (or one shard) there first"),
        "{err}"
    );
}
