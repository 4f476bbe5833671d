//! The completion stamp through the binary (issue 24 §2): a rerun with
//! nothing to do prints, byte for byte, what the whole path prints, without
//! touching the directory; anything that could make the whole path say
//! something else (a changed byte, another `--set`, a failed run, a torn
//! stamp) sends the rerun down the whole path.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::SystemTime;

use common::{assert_success, run_command, stderr, stdout, write};

const EXPERIMENT: &str = "name: s
base: {sim: {duration: 1.0}, controller: {pd: {}}}
grid:
  robot.mass: [9.0, 10.0]
variants:
  pd: {}
  stiff: {controller.pd.kp: [4, 4, 4]}
";

fn run(experiment: &Path, out: &Path, extra: &[&str]) -> Output {
    run_command(experiment, out)
        .args(["--jobs", "2"])
        .args(extra)
        .output()
        .unwrap()
}

/// When `summary.parquet` was last written (the whole path rewrites it).
fn summary_written(out: &Path) -> SystemTime {
    fs::metadata(out.join("s/summary.parquet"))
        .unwrap()
        .modified()
        .unwrap()
}

fn stamp(out: &Path) -> PathBuf {
    out.join("s/.complete")
}

fn setup() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "s.yaml", EXPERIMENT);
    let out = dir.path().join("out");
    assert_success(&run(&file, &out, &[]));
    assert!(
        stamp(&out).is_file(),
        "a finished batch stamps its directory"
    );
    (dir, file, out)
}

#[test]
fn a_stamped_rerun_prints_what_the_whole_path_prints_and_touches_nothing() {
    let (_dir, file, out) = setup();
    let written = summary_written(&out);
    let fast = run(&file, &out, &[]);
    assert_success(&fast);
    assert_eq!(
        summary_written(&out),
        written,
        "the stamped rerun rebuilt the summary"
    );
    assert!(
        stdout(&fast).contains("(0 run now, 4 already done, 0 networks of which 0 trained)"),
        "{}",
        stdout(&fast)
    );

    fs::remove_file(stamp(&out)).unwrap();
    let whole = run(&file, &out, &[]);
    assert_success(&whole);
    assert_ne!(summary_written(&out), written, "the whole path ran");
    assert_eq!(stdout(&fast), stdout(&whole));
    assert_eq!(stderr(&fast), stderr(&whole));
    // The whole path stamped the directory again.
    assert!(stamp(&out).is_file());

    // Quiet, and through another spelling of the results root.
    let quiet = run(&file, &out, &["--quiet"]);
    assert!(stderr(&quiet).is_empty(), "{}", stderr(&quiet));
    let spelled = out.join("s/..");
    let other = run(&file, &spelled, &[]);
    assert_success(&other);
    assert!(
        stdout(&other).contains(&format!(
            "results: {}",
            spelled.join("s/runs.parquet").display()
        )),
        "{}",
        stdout(&other)
    );
}

#[test]
fn a_changed_byte_a_torn_stamp_or_another_set_takes_the_whole_path() {
    let (_dir, file, out) = setup();
    let pack = fs::read_dir(out.join("s/runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "jsonl"))
        .expect("a pack");

    // A byte of the pack (a line's checksum no longer holds): the rerun
    // distrusts that line and runs its run again, as without a stamp.
    let text = fs::read_to_string(&pack).unwrap();
    let at = text.rfind("\"ok\"").expect("a status in the pack");
    let mut bytes = text.into_bytes();
    bytes[at + 1] = b'O';
    fs::write(&pack, &bytes).unwrap();
    let rerun = run(&file, &out, &[]);
    assert_success(&rerun);
    assert!(
        stdout(&rerun).contains("(1 run now, 3 already done"),
        "{}\n{}",
        stdout(&rerun),
        stderr(&rerun)
    );

    // A torn stamp is not believed: the whole path runs and stamps anew.
    let written = summary_written(&out);
    let whole = fs::read(stamp(&out)).unwrap();
    fs::write(stamp(&out), &whole[..whole.len() / 2]).unwrap();
    let torn = run(&file, &out, &[]);
    assert_success(&torn);
    assert_ne!(summary_written(&out), written);
    assert_eq!(fs::read(stamp(&out)).unwrap(), whole);

    // Another `--set` is another experiment, whatever its directory.
    let set = run(&file, &out, &["--set", "sim.duration=0.5"]);
    assert_success(&set);
    assert!(
        stdout(&set).contains("(4 run now, 0 already done"),
        "{}",
        stdout(&set)
    );

    // `--force` runs everything, stamp or not.
    let forced = run(&file, &out, &["--force"]);
    assert!(
        stdout(&forced).contains("(4 run now, 0 already done"),
        "{}",
        stdout(&forced)
    );
}

#[test]
fn a_batch_with_a_failed_run_is_not_stamped() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "s.yaml", EXPERIMENT);
    let out = dir.path().join("out");
    let failed = run_command(&file, &out)
        .env("NEUROINTERFACE_INJECT_PANIC", "1")
        .output()
        .unwrap();
    assert_eq!(failed.status.code(), Some(1), "{}", stderr(&failed));
    assert!(!stamp(&out).exists());
    // The next rerun finds the failed run and runs it again.
    let rerun = run(&file, &out, &[]);
    assert_success(&rerun);
    assert!(
        stdout(&rerun).contains("(1 run now, 3 already done"),
        "{}",
        stdout(&rerun)
    );
    assert!(stamp(&out).is_file());
}
