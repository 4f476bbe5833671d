//! Stored results through the binary (issue 10 §1–§3): a resumed or no-op
//! rerun gives exactly the fresh table, damaged trajectory parts and cached
//! networks are redone with one line saying why, one writer per results
//! directory (disjoint shards excepted), closed pipes end quietly, and
//! `merge` refuses two valid records of one run that differ.

mod common;

use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{
    StoredAt, assert_success, assert_success_of, bin, read_parquet, replace_stored, root,
    run_command, stderr, stdout, stored_records, write,
};
use polars::prelude::*;

fn run(experiment: &Path, out: &Path, extra: &[&str]) -> Output {
    run_command(experiment, out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

fn spawn_run(experiment: &Path, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_neurointerface"))
        .arg("run")
        .arg(experiment)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Every cell of a table as text, floats as their bits, in column order;
/// `wall_ms` left out when `timings` is false (a fresh run measures anew).
fn cells(path: &Path, timings: bool) -> Vec<(String, Vec<Option<String>>)> {
    let table = read_parquet(path);
    table
        .columns()
        .iter()
        .filter(|c| timings || c.name().as_str() != "wall_ms")
        .map(|column| {
            let values = match column.dtype() {
                DataType::Float64 => column
                    .f64()
                    .unwrap()
                    .iter()
                    .map(|x| x.map(|x| format!("{:016x}", x.to_bits())))
                    .collect(),
                _ => {
                    let text = column.cast(&DataType::String).unwrap();
                    text.str()
                        .unwrap()
                        .iter()
                        .map(|s| s.map(String::from))
                        .collect()
                }
            };
            (column.name().to_string(), values)
        })
        .collect()
}

#[track_caller]
fn assert_same_cells(
    a: &[(String, Vec<Option<String>>)],
    b: &[(String, Vec<Option<String>>)],
    what: &str,
) {
    let names =
        |t: &[(String, Vec<Option<String>>)]| t.iter().map(|c| c.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(a), names(b), "{what}: columns");
    for ((name, x), (_, y)) in a.iter().zip(b) {
        let differing = x.iter().zip(y).filter(|(p, q)| p != q).count();
        assert_eq!(
            differing, 0,
            "{what}: column {name} differs in {differing} rows"
        );
        assert_eq!(x.len(), y.len(), "{what}: column {name}");
    }
}

fn json_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    let name = p.file_name().unwrap().to_string_lossy();
                    name.ends_with(".json") && !name.starts_with('.')
                })
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

/// Wait until `dir` holds `n` records, the child still running.
fn wait_for_records(child: &mut Child, dir: &Path, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(300);
    while json_files(dir).len() < n {
        assert!(Instant::now() < deadline, "no run finished in time");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the batch ended too early"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Run again: it succeeds and distrusts nothing (what was repaired stays trusted).
fn assert_rerun_trusts_everything(experiment: &Path, out: &Path, extra: &[&str]) {
    let again = run(experiment, out, extra);
    assert_success(&again);
    assert!(
        !stderr(&again).contains("not trusted"),
        "{}",
        stderr(&again)
    );
}

/// 30 runs of 100 s, every step recorded (scalar runs writing part files):
/// slow enough to be killed part-way. Mixed statuses: under the low
/// threshold the largest η diverge.
const SLOW: &str = "name: slow
base: {sim: {duration: 100.0, divergence_threshold: 0.3}, controller: {pd: {}, fuzzy: {}}}
grid:
  robot.mass: [9.0, 10.0, 11.0, 12.0, 13.0]
  controller.fuzzy.eta: [0.1, 5.0, 150.0, 1.0, 1.0e6, 1.0e8]
record: {trajectories: true, every: 1}
";

/// kill -9 part-way, then resume: the table equals a fresh run's, every
/// column bit for bit (all but `wall_ms`); a no-op rerun then leaves it
/// identical, `wall_ms` included (issue 10 §1).
#[test]
fn a_resumed_run_and_a_no_op_rerun_give_exactly_the_fresh_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "slow.yaml", SLOW);
    let fresh = dir.path().join("fresh");
    assert_success_of("fresh run", &run(&file, &fresh, &["--jobs", "2"]));
    let fresh_table = cells(&fresh.join("slow/runs.parquet"), false);
    let statuses = &fresh_table.iter().find(|c| c.0 == "status").unwrap().1;
    assert!(statuses.iter().any(|s| s.as_deref() == Some("diverged")));
    assert!(statuses.iter().any(|s| s.as_deref() == Some("ok")));

    let resumed = dir.path().join("resumed");
    let mut child = spawn_run(&file, &resumed, &["--jobs", "2"]);
    wait_for_records(&mut child, &resumed.join("slow/runs"), 4);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = json_files(&resumed.join("slow/runs")).len();
    assert!(done < 30, "the kill came too late to test anything");
    assert_success_of("resume", &run(&file, &resumed, &["--jobs", "2"]));
    let table = resumed.join("slow/runs.parquet");
    assert_same_cells(&fresh_table, &cells(&table, false), "resumed vs fresh");

    let before = cells(&table, true);
    assert_success_of("no-op rerun", &run(&file, &resumed, &["--jobs", "1"]));
    assert_same_cells(&before, &cells(&table, true), "no-op rerun");
}

/// A torn `runs.parquet` (cut to 2,000 bytes): `report` refuses it with
/// status 2 and says how to get it back; `run` rebuilds it from the stored
/// records without simulating anything, cell for cell the table it was.
#[test]
fn a_torn_runs_table_is_rebuilt_by_report_and_by_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "t.yaml",
        "name: t\nbase: {sim: {duration: 2.0}, controller: {pd: {}}}\n\
         grid:\n  robot.mass: [9.0, 10.0, 11.0]\n",
    );
    let out = dir.path().join("r");
    assert_success(&run(&file, &out, &[]));
    let table = out.join("t/runs.parquet");
    let original = cells(&table, false);
    let bytes = fs::read(&table).unwrap();
    let tear = || fs::write(&table, &bytes[..2000.min(bytes.len() / 2)]).unwrap();
    tear();

    // report rebuilds it from the records (issue 21 §3), saying so.
    let report = bin()
        .arg("report")
        .arg(out.join("t"))
        .arg("--out")
        .arg(dir.path().join("report"))
        .output()
        .unwrap();
    assert_success_of("report", &report);
    let err = stderr(&report);
    assert!(
        err.contains("cannot be read") && err.contains("rebuilt from the 3 run records"),
        "{err}"
    );
    assert_same_cells(&original, &cells(&table, false), "rebuilt by report");

    // So does run, without simulating anything again.
    tear();
    let rerun = run_command(&file, &out).output().unwrap();
    assert_success_of("rerun", &rerun);
    assert!(
        stdout(&rerun).contains("(0 run now, 3 already done"),
        "{}",
        stdout(&rerun)
    );
    assert_same_cells(&original, &cells(&table, false), "rebuilt vs original");
}

/// Truncated, garbage and overwritten part files are each re-simulated by
/// `run`, with one line naming the run and why; the files then verify (a
/// further `run` trusts them all) and equal the originals byte for byte.
#[test]
fn damaged_trajectory_parts_are_resimulated_with_one_line_each() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "t.yaml",
        "name: t\nbase: {sim: {duration: 20.0}, controller: {pd: {}}}\n\
         grid:\n  robot.mass: [9.0, 10.0, 11.0, 12.0]\nrecord: {trajectories: true}\n",
    );
    let out = dir.path().join("r");
    assert_success(&run(&file, &out, &[]));
    let parts_dir = out.join("t/trajectories");
    let mut parts: Vec<PathBuf> = fs::read_dir(&parts_dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    parts.sort();
    assert_eq!(parts.len(), 4);
    let originals: Vec<Vec<u8>> = parts.iter().map(|p| fs::read(p).unwrap()).collect();
    let table = cells(&out.join("t/runs.parquet"), false);

    // Truncated to half; replaced by garbage; 64 bytes overwritten inside.
    let half = originals[0].len() / 2;
    fs::write(&parts[0], &originals[0][..half]).unwrap();
    fs::write(&parts[1], b"this is not a parquet file at all").unwrap();
    let mut edited = originals[2].clone();
    let middle = edited.len() / 2;
    edited[middle..middle + 64].copy_from_slice(&[0x5a; 64]);
    fs::write(&parts[2], &edited).unwrap();

    let rerun = run(&file, &out, &[]);
    assert_success(&rerun);
    let err = stderr(&rerun);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("not trusted")).collect();
    assert_eq!(lines.len(), 3, "{err}");
    for (part, line) in parts[..3].iter().zip(&lines) {
        let id = part.file_stem().unwrap().to_string_lossy();
        assert!(err.contains(&*id), "{id} not named in {err}");
        assert!(line.contains("runs again"), "{line}");
    }
    for (part, original) in parts.iter().zip(&originals) {
        assert_eq!(&fs::read(part).unwrap(), original, "{}", part.display());
    }
    assert_same_cells(
        &table,
        &cells(&out.join("t/runs.parquet"), false),
        "after repair",
    );
    assert_rerun_trusts_everything(&file, &out, &[]);
}

/// A cached network whose weights were edited is retrained, with one line
/// saying why, and the results equal those of a fresh run.
#[test]
fn an_edited_cached_network_is_retrained_and_the_results_equal_the_fresh_ones() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "nn.yaml",
        "name: nn\nbase:\n  sim: {duration: 10.0}\n  controller:\n    feedforward: nn\n    pd: {}\n    \
         nn: {hidden: [6], epochs: 60, training: {duration: 20.0}}\n\
         grid:\n  controller.pd.kd: [[1, 1, 1], [2, 2, 2]]\n",
    );
    let out = dir.path().join("r");
    assert_success(&run(&file, &out, &[]));
    let fresh = cells(&out.join("nn/runs.parquet"), false);
    let cached = json_files(&out.join("cache/nn"));
    assert_eq!(cached.len(), 1);
    let text = fs::read_to_string(&cached[0]).unwrap();
    // Change one digit of the first weight (`params`, exact decimal strings).
    let at = text.find("\"params\"").expect("a params key");
    let digit = at
        + text[at..]
            .find(|c: char| c.is_ascii_digit() && c != '0')
            .unwrap();
    let mut bytes = text.into_bytes();
    bytes[digit] = if bytes[digit] == b'9' {
        b'8'
    } else {
        bytes[digit] + 1
    };
    fs::write(&cached[0], &bytes).unwrap();

    let rerun = run(&file, &out, &["--force"]);
    assert_success(&rerun);
    let err = stderr(&rerun);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("not trusted")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("retrained"), "{err}");
    assert_same_cells(
        &fresh,
        &cells(&out.join("nn/runs.parquet"), false),
        "retrained",
    );
    // The cache file was rewritten and is trusted again.
    assert_rerun_trusts_everything(&file, &out, &["--force"]);
}

/// A second `run` into a directory in use stops with the holder's pid;
/// disjoint shards into one directory do not block each other (§3).
#[test]
fn one_writer_per_results_directory_but_disjoint_shards_share_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "slow.yaml", SLOW);
    let out = dir.path().join("r");
    let mut first = spawn_run(&file, &out, &["--jobs", "1"]);
    wait_for_records(&mut first, &out.join("slow/runs"), 1);
    let second = run(&file, &out, &[]);
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(
        still_running,
        "the first run ended before the second started"
    );
    assert_eq!(second.status.code(), Some(1), "{}", stderr(&second));
    let err = stderr(&second);
    assert!(err.contains(&format!("pid {}", first.id())), "{err}");
    assert!(err.contains("in use"), "{err}");

    // Shards 1/2 and 2/2 at the same time into one directory: both finish.
    let shared = dir.path().join("shared");
    let mut one = spawn_run(&file, &shared, &["--jobs", "1", "--shard", "1/2"]);
    wait_for_records(&mut one, &shared.join("slow/runs"), 1);
    let one_running = one.try_wait().unwrap().is_none();
    let two = run(&file, &shared, &["--jobs", "1", "--shard", "2/2"]);
    let one_out = one.wait_with_output().unwrap();
    assert!(
        one_running,
        "shard 1 ended before shard 2 started: nothing was tested"
    );
    assert_success_of("shard 2/2 beside 1/2", &two);
    assert!(
        one_out.status.success(),
        "{}",
        String::from_utf8_lossy(&one_out.stderr)
    );
    assert_eq!(json_files(&shared.join("slow/runs")).len(), 30);
}

/// Run `args` with stdout into a pipe whose reader goes away before the
/// program writes (`… | head -1` at its harshest: the outputs here are
/// smaller than a pipe's buffer, so a reader that took one line first would
/// let every write succeed and test nothing). The process must end quietly:
/// killed by SIGPIPE (13, shell status 141), or exit 0, and no panic text
/// on stderr (a Rust program that ignores SIGPIPE panics in `println!`).
fn ends_quietly_when_the_reader_goes(args: &[&std::ffi::OsStr]) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_neurointerface"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{args:?}: {err}"
    );
    assert!(
        out.status.success() || out.status.signal() == Some(13),
        "{args:?}: {:?} {err}",
        out.status
    );
}

/// `compare … | head -1`, `simulate … | head -1`, `run … | head -1`.
#[test]
fn compare_simulate_and_run_end_quietly_when_stdout_closes() {
    let dir = tempfile::tempdir().unwrap();
    let baseline = root().join("results/baselines/nightly/runs.parquet");
    ends_quietly_when_the_reader_goes(&[
        "compare".as_ref(),
        baseline.as_os_str(),
        baseline.as_os_str(),
        "--rtol".as_ref(),
        "0".as_ref(),
    ]);
    let config = write(
        dir.path(),
        "s.yaml",
        "sim: {duration: 2.0}\ncontroller: {pd: {}}\n",
    );
    ends_quietly_when_the_reader_goes(&["simulate".as_ref(), config.as_os_str()]);
    let experiment = write(
        dir.path(),
        "e.yaml",
        "name: e\nbase: {sim: {duration: 2.0}}\ngrid:\n  robot.mass: [9.0, 10.0]\n",
    );
    let out = dir.path().join("r");
    ends_quietly_when_the_reader_goes(&[
        "run".as_ref(),
        experiment.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
}

/// Rewrite `record` with `edit` applied and a checksum that matches the
/// new content (as the store computes it: for a file, SHA-256 of the
/// compact JSON of every other key, in order; for a compact pack's line,
/// its tag), so that it is a valid record of the run.
fn rewrite_valid(record: &StoredAt, edit: impl FnOnce(&mut serde_json::Value)) {
    let (_, mut value) = stored_records(record.path.parent().unwrap())
        .into_iter()
        .find(|(at, _)| at == record)
        .unwrap();
    edit(&mut value);
    replace_stored(record, &common::with_checksum(value));
}

/// Two records of one run that both verify but differ in more than their
/// timings are a conflict for `merge` (exit 2); a re-checksummed record
/// that differs only in its timings is not.
#[test]
fn merge_refuses_two_valid_but_different_records_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "m.yaml",
        "name: m\nbase: {sim: {duration: 2.0}, controller: {pd: {}}}\ngrid:\n  robot.mass: [9.0, 10.0]\n",
    );
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert_success(&run(&file, &a, &[]));
    assert_success(&run(&file, &b, &[]));
    // The two runs were one lane batch: b's records are lines of one pack.
    let (record, _) = stored_records(&b.join("m/runs")).remove(0);
    assert!(record.line.is_some(), "{record:?}");
    let merge = |target: &str| {
        bin()
            .arg("merge")
            .arg(dir.path().join(target).join("m"))
            .arg(a.join("m"))
            .arg(b.join("m"))
            .output()
            .unwrap()
    };
    // Only the timings changed: still the same run.
    rewrite_valid(&record, |v| v["wall_ms"] = 12345.0.into());
    assert_success_of("merge with other timings", &merge("t1"));
    // Packed records are copied in as files of their own: the record of
    // the line, whole, with the checksum of its file.
    let copied = stored_records(&dir.path().join("t1/m/runs"));
    assert_eq!(copied.len(), 2);
    let packed_in_a = stored_records(&a.join("m/runs"));
    let without_checksum = |v: &serde_json::Value| {
        let mut v = v.clone();
        v.as_object_mut().unwrap().shift_remove("checksum");
        v
    };
    for (at, value) in &copied {
        assert_eq!(at.line, None, "{at:?}");
        assert!(
            packed_in_a
                .iter()
                .any(|(_, p)| without_checksum(p) == without_checksum(value)),
            "{at:?}"
        );
        let bytes = fs::read_to_string(&at.path).unwrap();
        assert_eq!(bytes, common::with_checksum(value.clone()), "{at:?}");
    }
    // A metric changed, with a valid checksum: a conflict.
    rewrite_valid(&record, |v| {
        v["metrics"]["rms_position_error"] = 123.456.into()
    });
    let out = merge("t2");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("conflicting records") && err.contains("differ in more than their timings"),
        "{err}"
    );
    // It names the pack the edited record is in.
    let pack = record.path.file_name().unwrap().to_string_lossy();
    assert!(err.contains(&*pack), "{err}");
    assert!(!dir.path().join("t2/m/runs.parquet").exists());
}

/// The records of a lane batch's runs are one pack (`runs/batch-….jsonl`);
/// the next `run` reuses every one of them; a line edited without its
/// checksum reruns only its run, named by pack and line, and that run then
/// has a file of its own, which the run after trusts.
#[test]
fn packed_records_resume_and_a_damaged_line_reruns_only_its_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "p.yaml",
        "name: p\nbase: {sim: {duration: 1.0}, controller: {pd: {}}}\ngrid:\n  robot.mass: [9.0, 9.5, 10.0]\n  controller.pd.kp: [[2, 2, 2], [3, 3, 3]]\n",
    );
    let out = dir.path().join("o");
    assert_success(&run(&file, &out, &[]));
    let runs = out.join("p/runs");
    let stored = stored_records(&runs);
    assert_eq!(stored.len(), 6);
    let pack = stored[0].0.path.clone();
    assert!(
        stored
            .iter()
            .all(|(at, _)| at.path == pack && at.line.is_some()),
        "{stored:?}"
    );
    let table = |o: &Path| {
        let t = read_parquet(&o.join("p/runs.parquet"));
        t.drop("wall_ms").unwrap()
    };
    let first = table(&out);

    let again = run(&file, &out, &[]);
    assert_success(&again);
    assert!(
        stdout(&again).contains("(0 run now, 6 already done"),
        "{}",
        stdout(&again)
    );

    let (at, damaged) = &stored[2];
    let n = at.line.unwrap();
    let text = fs::read_to_string(&pack).unwrap();
    let line = text.lines().nth(n - 1).unwrap();
    // Its steps (after the error and the divergence time, both null), by hand.
    let steps = format!("null,null,{},[", damaged["steps"]);
    let edited = line.replacen(&steps, "null,null,1,[", 1);
    assert_ne!(edited, line);
    replace_stored(at, &edited);
    let rerun = run(&file, &out, &[]);
    assert_success(&rerun);
    let err = stderr(&rerun);
    assert!(
        err.contains(&format!(
            "{} line {n}: checksum does not match",
            pack.display()
        )),
        "{err}"
    );
    assert!(
        stdout(&rerun).contains("(1 run now, 5 already done"),
        "{}",
        stdout(&rerun)
    );
    let id = damaged["run_id"].as_str().unwrap();
    assert!(runs.join(format!("{id}.json")).is_file());
    assert!(table(&out).equals_missing(&first));
    assert_rerun_trusts_everything(&file, &out, &[]);
}

/// `--force` reruns a grid stored in packs: each run gets a file of its own
/// (the newest record stands for its run), the packs that only held those
/// runs are removed, the table is the same, and the next run reuses all.
#[test]
fn force_over_packed_records_leaves_files_of_their_own_and_no_stale_pack() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "f.yaml",
        "name: f\nbase: {sim: {duration: 1.0}, controller: {pd: {}}}\ngrid:\n  robot.mass: [9.0, 10.0, 11.0]\n",
    );
    let out = dir.path().join("o");
    assert_success(&run(&file, &out, &[]));
    let runs = out.join("f/runs");
    assert!(
        stored_records(&runs)
            .iter()
            .all(|(at, _)| at.line.is_some())
    );
    let table = || {
        read_parquet(&out.join("f/runs.parquet"))
            .drop("wall_ms")
            .unwrap()
    };
    let first = table();
    let forced = run(&file, &out, &["--force"]);
    assert_success(&forced);
    assert!(
        stdout(&forced).contains("(3 run now, 0 already done"),
        "{}",
        stdout(&forced)
    );
    let stored = stored_records(&runs);
    assert_eq!(stored.len(), 3);
    assert!(stored.iter().all(|(at, _)| at.line.is_none()), "{stored:?}");
    assert!(table().equals_missing(&first));
    let again = run(&file, &out, &[]);
    assert_success(&again);
    assert!(
        stdout(&again).contains("(0 run now, 3 already done"),
        "{}",
        stdout(&again)
    );
}
