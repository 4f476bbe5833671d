//! Hostile input, round 2 (issue 21), through the binary, one section per
//! class: names that are safe everywhere; arguments checked before anything
//! is written.

mod common;

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;

use common::{assert_success, bin, stderr, stdout, write};

/// The bytes that must never reach a terminal from a name: each control
/// or invisible format character a hostile name was tried with, as YAML
/// writes it in a double-quoted string, and as the message escapes it.
const UNPRINTABLE: &[(&str, &str)] = &[
    ("\\e", "\\u{1b}"),
    ("\\a", "\\u{7}"),
    ("\\r", "\\u{d}"),
    ("\\n", "\\u{a}"),
    ("\\0", "\\u{0}"),
    ("\\t", "\\u{9}"),
    ("\\x7f", "\\u{7f}"),
    ("\\x9b", "\\u{9b}"),
    ("\\u202e", "\\u{202e}"),
    ("\\u200b", "\\u{200b}"),
];

/// No byte of standard error is a control character other than a newline,
/// and no invisible format character is in it.
#[track_caller]
fn assert_printable(what: &str, bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let bad: Vec<char> = text
        .chars()
        .filter(|&c| {
            (c.is_control() && c != '\n')
                || matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}')
        })
        .collect();
    assert!(
        bad.is_empty(),
        "{what}: {bad:?} reached the terminal:\n{text}"
    );
}

/// Plan, run and slurm of `file`: each exits 2, prints only printable text
/// naming `key` and `expected`, and writes nothing under `out`.
#[track_caller]
fn refused_everywhere(file: &Path, out: &Path, key: &str, expected: &str) {
    let plan = bin().arg("plan").arg(file).output().unwrap();
    let run = bin()
        .arg("run")
        .arg(file)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let slurm = bin()
        .arg("slurm")
        .arg(file)
        .args(["--shards", "1", "--out"])
        .arg(out)
        .output()
        .unwrap();
    for (command, output) in [("plan", &plan), ("run", &run), ("slurm", &slurm)] {
        let err = stderr(output);
        assert_eq!(output.status.code(), Some(2), "{command} {key}: {err}");
        assert!(err.contains(key), "{command}: {err}");
        assert!(err.contains(expected), "{command}: {err}");
        assert_printable(command, &output.stderr);
        assert_printable(command, &output.stdout);
    }
    assert!(!out.exists(), "{} was written", out.display());
}

/// Every control and format character in an experiment name, a variant
/// name or a description is refused by plan, run and slurm, with the
/// allowed set stated; the message shows the character escaped, never raw.
#[test]
fn names_with_control_or_format_characters_are_refused_with_the_allowed_set() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (yaml, escaped) in UNPRINTABLE {
        let file = write(
            dir.path(),
            "v.yaml",
            &format!(
                "base: {{sim: {{duration: 1.0}}}}\nvariants: {{\"a{yaml}b\": {{}}, plain: {{}}}}\n"
            ),
        );
        refused_everywhere(
            &file,
            &out,
            "variants.a",
            "a variant name is 1 to 255 bytes",
        );
        let plan = bin().arg("plan").arg(&file).output().unwrap();
        assert!(
            stderr(&plan).contains(&format!("a{escaped}b")),
            "{}",
            stderr(&plan)
        );

        let file = write(
            dir.path(),
            "n.yaml",
            &format!("name: \"r{yaml}x\"\nbase: {{sim: {{duration: 1.0}}}}\n"),
        );
        refused_everywhere(&file, &out, "name", "letters, digits and . _ - +");

        if *yaml != "\\n" && *yaml != "\\t" {
            let file = write(
                dir.path(),
                "d.yaml",
                &format!("description: \"two\\nlines {yaml}\"\nbase: {{sim: {{duration: 1.0}}}}\n"),
            );
            refused_everywhere(&file, &out, "description", "printable text");
        }
    }
    // Line breaks and tabs are what free text is made of.
    let file = write(
        dir.path(),
        "ok.yaml",
        "description: \"two\\nlines\\tand a tab\"\nbase: {sim: {duration: 1.0}}\n",
    );
    assert_success(&bin().arg("plan").arg(&file).output().unwrap());
}

/// An empty variant name, and one of 256 bytes, are refused; 255 bytes
/// of multi-byte text (é is two bytes) are a name.
#[test]
fn empty_and_overlong_variant_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for name in [
        String::new(),
        "x".repeat(256),
        format!("{}x", "é".repeat(128)),
    ] {
        let file = write(
            dir.path(),
            "v.yaml",
            &format!("base: {{sim: {{duration: 1.0}}}}\nvariants: {{\"{name}\": {{}}, b: {{}}}}\n"),
        );
        refused_everywhere(&file, &out, "variants.", "a variant name is 1 to 255 bytes");
    }
    let name = format!("{}x", "é".repeat(127));
    assert_eq!(name.len(), 255);
    let file = write(
        dir.path(),
        "v.yaml",
        &format!("base: {{sim: {{duration: 1.0}}}}\nvariants: {{\"{name}\": {{}}, b: {{}}}}\n"),
    );
    let plan = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&plan);
    assert!(stdout(&plan).contains(&name));
}

/// An experiment name longer than a file name may be is refused at plan
/// time (it failed in `run` with "File name too long"); one of exactly 255
/// bytes plans, runs and stores its results under that name.
#[test]
fn an_experiment_name_longer_than_a_file_name_is_refused_at_plan_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for n in [256, 300, 4096] {
        let file = write(
            dir.path(),
            "n.yaml",
            &format!(
                "name: {}\nbase: {{sim: {{duration: 1.0}}}}\n",
                "a".repeat(n)
            ),
        );
        refused_everywhere(&file, &out, "name", "longer than a file name may be");
        let plan = bin().arg("plan").arg(&file).output().unwrap();
        assert!(
            stderr(&plan).contains(&format!("({n} bytes)")),
            "{}",
            stderr(&plan)
        );
    }
    let name = "b".repeat(255);
    let file = write(
        dir.path(),
        "n.yaml",
        &format!("name: {name}\nbase: {{sim: {{duration: 0.2}}}}\n"),
    );
    let run = bin()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&run);
    assert!(out.join(&name).join("runs.parquet").is_file());
}

/// The default name is the file's stem; a stem that is not UTF-8 (or holds
/// an ESC) is refused, naming the key, and never printed raw.
#[test]
fn a_file_stem_that_is_not_a_safe_name_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for stem in [&b"r\xff"[..], b"r\x1b[2J", b"r\xc3"] {
        let mut name = stem.to_vec();
        name.extend_from_slice(b".yaml");
        let file = dir.path().join(OsStr::from_bytes(&name));
        std::fs::write(&file, "base: {sim: {duration: 1.0}}\n").unwrap();
        refused_everywhere(&file, &out, "name", "cannot name a directory");
        std::fs::remove_file(&file).unwrap();
    }
}

/// Paths that a batch script cannot hold exactly (not UTF-8, a newline or
/// another control character, a quote, whitespace) are refused by `slurm`
/// before it writes anything, with exit status 2.
#[test]
fn slurm_refuses_output_paths_a_script_cannot_hold_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "r.yaml",
        "name: r\nbase: {sim: {duration: 1.0}}\n",
    );
    for (bad, expected) in [
        (&b"o\xff"[..], "not valid UTF-8"),
        (b"o\nrm -rf x", "control character"),
        (b"o\x1b]0;t\x07", "control character"),
        (b"o'q", "a quote"),
        (b"o\"q", "a quote"),
        (b"o q", "whitespace"),
    ] {
        let out = dir.path().join(OsStr::from_bytes(bad));
        let slurm = bin()
            .arg("slurm")
            .arg(&file)
            .args(["--shards", "1", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = stderr(&slurm);
        assert_eq!(slurm.status.code(), Some(2), "{bad:?}: {err}");
        assert!(err.contains(expected), "{bad:?}: {err}");
        assert_printable("slurm", &slurm.stderr);
        assert!(!out.exists(), "{bad:?}: {} was written", out.display());
    }
}

// Class 6: every argument is checked before any file is written, and bad
// arguments exit 2 with a message.

/// A regular file, a FIFO, a socket and a path under a regular file: none
/// can be an output directory. Made under `dir`; the socket's listener is
/// kept alive by the caller.
fn not_directories(dir: &Path) -> (Vec<std::path::PathBuf>, std::os::unix::net::UnixListener) {
    let file = write(dir, "file", "keep me\n");
    let fifo = dir.join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let socket = dir.join("socket");
    let listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    (
        vec![
            file.clone(),
            fifo,
            socket,
            file.join("sub"),
            "/dev/null".into(),
        ],
        listener,
    )
}

/// `run --out`, `report --out`, `slurm --out` and `simulate --cache` given
/// a file, FIFO, socket, device or a path below a file exit 2 naming the
/// flag, and the file is left as it was.
#[test]
fn output_directories_that_are_not_directories_exit_2_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(
        dir.path(),
        "r.yaml",
        "name: r\nbase: {sim: {duration: 0.2}}\n",
    );
    let config = write(dir.path(), "c.yaml", "sim: {duration: 0.2}\n");
    let results = dir.path().join("results");
    assert_success(
        &bin()
            .arg("run")
            .arg(&experiment)
            .arg("--out")
            .arg(&results)
            .output()
            .unwrap(),
    );
    let (bad, _listener) = not_directories(dir.path());
    let stored = results.join("r");
    for path in &bad {
        let cases: Vec<(&str, Vec<&OsStr>)> = vec![
            (
                "--out",
                vec![
                    "run".as_ref(),
                    experiment.as_os_str(),
                    "--out".as_ref(),
                    path.as_os_str(),
                ],
            ),
            (
                "--out",
                vec![
                    "report".as_ref(),
                    stored.as_os_str(),
                    "--out".as_ref(),
                    path.as_os_str(),
                ],
            ),
            (
                "--out",
                vec![
                    "slurm".as_ref(),
                    experiment.as_os_str(),
                    "--shards".as_ref(),
                    "1".as_ref(),
                    "--out".as_ref(),
                    path.as_os_str(),
                ],
            ),
            (
                "--cache",
                vec![
                    "simulate".as_ref(),
                    config.as_os_str(),
                    "--cache".as_ref(),
                    path.as_os_str(),
                ],
            ),
            (
                "results directory",
                vec!["report".as_ref(), path.as_os_str()],
            ),
        ];
        for (flag, args) in cases {
            let out = bin().args(&args).output().unwrap();
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains(flag) && err.contains(&path.display().to_string()),
                "{args:?}: {err}"
            );
            assert!(err.contains("not a directory"), "{args:?}: {err}");
        }
    }
    assert_eq!(std::fs::read_to_string(&bad[0]).unwrap(), "keep me\n");
    assert!(std::fs::metadata(&bad[1]).unwrap().file_type().is_fifo());
}

/// `simulate --trajectory` onto a directory, FIFO, socket or device, or
/// below a regular file, exits 2 before simulating; the special file is
/// still what it was (a device was replaced by a Parquet file before).
#[test]
fn a_trajectory_file_that_is_not_a_regular_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let config = write(dir.path(), "c.yaml", "sim: {duration: 0.2}\n");
    let (bad, _listener) = not_directories(dir.path());
    let link = dir.path().join("link");
    std::os::unix::fs::symlink(&bad[0], &link).unwrap();
    let mut targets: Vec<std::path::PathBuf> = bad[1..].to_vec();
    targets.extend([dir.path().to_path_buf(), link.clone()]);
    for path in &targets {
        let out = bin()
            .arg("simulate")
            .arg(&config)
            .arg("--trajectory")
            .arg(path)
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
        assert!(err.contains("--trajectory"), "{err}");
        assert!(stdout(&out).is_empty(), "simulated: {}", stdout(&out));
    }
    assert!(std::fs::metadata(&bad[1]).unwrap().file_type().is_fifo());
    assert!(
        std::fs::symlink_metadata(&bad[2])
            .unwrap()
            .file_type()
            .is_socket()
    );
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&bad[0]).unwrap(), "keep me\n");
    // A new file in an existing directory is written.
    let fresh = dir.path().join("t.parquet");
    assert_success(
        &bin()
            .arg("simulate")
            .arg(&config)
            .arg("--trajectory")
            .arg(&fresh)
            .output()
            .unwrap(),
    );
    assert!(fresh.is_file());
}

/// `merge` with a shard directory that is a file, is absent, or holds no
/// results exits 2 naming it (it was ignored: exit 1, "runs missing").
#[test]
fn merge_refuses_shard_directories_that_hold_no_results() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(
        dir.path(),
        "r2.yaml",
        "name: r2\nbase: {sim: {duration: 0.2}}\ngrid: {robot.mass: [9, 10]}\n",
    );
    let main = dir.path().join("m");
    let out = bin()
        .arg("run")
        .arg(&experiment)
        .arg("--out")
        .arg(&main)
        .args(["--shard", "1/2"])
        .output()
        .unwrap();
    assert_success(&out);
    let file = write(dir.path(), "FILE", "x");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    for (shard, why) in [
        (file.clone(), "not a directory"),
        (dir.path().join("absent"), "does not exist"),
        (empty.clone(), "not an experiment's results directory"),
    ] {
        let out = bin()
            .arg("merge")
            .arg(main.join("r2"))
            .arg(&shard)
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", shard.display());
        assert!(err.contains("shard directory"), "{err}");
        assert!(
            err.contains(&shard.display().to_string()) && err.contains(why),
            "{err}"
        );
        assert!(!main.join("r2").join("runs.parquet").exists());
    }
}

/// `slurm` with a bad --partition, --time, --cpus-per-task or --shards
/// exits 2 and writes nothing (it wrote experiment.yaml and exited 1).
#[test]
fn slurm_checks_every_flag_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(
        dir.path(),
        "r2.yaml",
        "name: r2\nbase: {sim: {duration: 1.0}}\ngrid: {robot.mass: [9, 10, 11, 12]}\n",
    );
    let out = dir.path().join("o");
    for (flags, expected) in [
        (&["--shards", "2", "--partition", "a;b"][..], "--partition"),
        (&["--shards", "2", "--partition", "a,,b"], "--partition"),
        (&["--shards", "2", "--time", "soon"], "--time"),
        (&["--shards", "2", "--time", "1:2:3:4"], "--time"),
        (
            &["--shards", "2", "--cpus-per-task", "0"],
            "--cpus-per-task",
        ),
        (&["--shards", "0"], "--shards"),
    ] {
        let run = bin()
            .arg("slurm")
            .arg(&experiment)
            .args(flags)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = stderr(&run);
        assert_eq!(run.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(expected), "{flags:?}: {err}");
        assert!(!out.exists(), "{flags:?} wrote {}", out.display());
    }
}

// Class 7: empty and degenerate experiment files.

/// An empty file, a file of comments, `base: null`, `base: ~`, a file of
/// only `name:` or only a grid: each is refused by plan, run and slurm
/// (it planned as one default run), naming `base`; `base: {}` is one run.
#[test]
fn an_experiment_without_a_base_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for text in [
        "",
        "# nothing here\n",
        "base: null\n",
        "name: r\nbase: ~\n",
        "name: r\n",
        "name: r\ngrid: {robot.mass: [9, 10]}\n",
    ] {
        let file = write(dir.path(), "e.yaml", text);
        refused_everywhere(
            &file,
            &out,
            "base",
            "every experiment needs a base run configuration",
        );
    }
    let file = write(dir.path(), "e.yaml", "name: r\nbase: {}\n");
    let plan = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&plan);
    assert!(
        stdout(&plan).contains("1 distinct run"),
        "{}",
        stdout(&plan)
    );
}

/// `slurm --shards N` with N above the number of runs (7 here; 8, 1,000
/// and 10,000,000 tried) exits 2 stating the limit and writes nothing (it
/// wrote 9,995 files without a word); N equal to the runs is fine.
#[test]
fn slurm_refuses_more_shards_than_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "r7.yaml",
        "name: r7\nbase: {sim: {duration: 1.0}}\ngrid: {robot.mass: [9, 10, 11, 12, 13, 14, 15]}\n",
    );
    let out = dir.path().join("o");
    for shards in ["8", "1000", "10000000"] {
        let slurm = bin()
            .arg("slurm")
            .arg(&file)
            .args(["--shards", shards, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = stderr(&slurm);
        assert_eq!(slurm.status.code(), Some(2), "{shards}: {err}");
        assert!(
            err.contains(&format!(
                "--shards {shards}: r7 has 7 runs, so at most 7 shards"
            )),
            "{err}"
        );
        assert!(!out.exists());
    }
    let slurm = bin()
        .arg("slurm")
        .arg(&file)
        .args(["--shards", "7", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&slurm);
    assert!(out.join("r7/slurm/shards-1.sh").is_file());
}

// Class 8: the network's training cost is capped, as the rule base is.

/// Networks whose weights × epochs × samples exceed 10¹¹ are refused at
/// once by simulate and plan, stating the cost and the limit (four layers
/// of 4,096 units ran for minutes with one epoch); the default network,
/// and one just under the cap, are accepted.
#[test]
fn a_network_too_costly_to_train_is_refused_stating_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    for (nn, cost) in [
        // 3 × 4097 × 4096 + 5 × 4096 + 4097 × 2 weights, one epoch, 6000 samples.
        ("{hidden: [4096, 4096, 4096, 4096], epochs: 1}", "3.022e11"),
        // 5 × 1000 + 1001 × 2 = 7002 weights × 3000 epochs × 6000 samples.
        ("{hidden: [1000]}", "1.260e11"),
        // 142 weights × 10⁶ epochs × 6000 samples.
        ("{epochs: 1000000}", "8.520e11"),
        // 142 weights × 3000 epochs × 10⁶ samples (2,000 s at dt = 0.002).
        ("{training: {duration: 2000.0}}", "4.260e11"),
    ] {
        let config = write(
            dir.path(),
            "c.yaml",
            &format!(
                "sim: {{duration: 1.0, dt: 0.02}}\ncontroller:\n  feedforward: nn\n  nn: {nn}\n"
            )
            .replace(
                "dt: 0.02}",
                if nn.contains("2000") {
                    "dt: 0.002}"
                } else {
                    "dt: 0.02}"
                },
            ),
        );
        // Refused by the configuration check (exit 2), which comes before
        // any training.
        let out = bin().arg("simulate").arg(&config).output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{nn}: {err}");
        assert!(
            err.contains(&format!("costs {cost} weight-sample-epochs")),
            "{nn}: {err}"
        );
        assert!(err.contains("at most 1e11 are allowed"), "{nn}: {err}");
        let experiment = write(
            dir.path(),
            "e.yaml",
            "base:\n  sim: {duration: 1.0}\n  controller: {feedforward: nn}\ngrid:\n  controller.nn.hidden: [[20], [2000]]\n",
        );
        let plan = bin().arg("plan").arg(&experiment).output().unwrap();
        assert_eq!(plan.status.code(), Some(2), "{}", stderr(&plan));
        assert!(
            stderr(&plan).contains("at most 1e11 are allowed"),
            "{}",
            stderr(&plan)
        );
    }
    // The default network (2.556e9) and 700 units (4902 × 3000 × 6000 =
    // 8.8e10) plan.
    let experiment = write(
        dir.path(),
        "ok.yaml",
        "base:\n  sim: {duration: 1.0}\n  controller: {feedforward: nn}\ngrid:\n  controller.nn.hidden: [[20], [700]]\n",
    );
    assert_success(&bin().arg("plan").arg(&experiment).output().unwrap());
}

// Class 9: `--quiet` hides progress, never errors.

/// Runs whose results cannot be stored (here: a directory stands where
/// each record goes, as a full disk fails every write) are told on stderr
/// one by one and counted in one line, with `--quiet` and without; the
/// exit status is 1. `--quiet` hid all of them before.
#[test]
fn runs_that_cannot_be_stored_are_told_and_counted_even_when_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(
        dir.path(),
        "r3.yaml",
        "name: r3\nbase: {sim: {duration: 0.2}}\ngrid: {robot.mass: [9, 10, 11]}\n",
    );
    let out = dir.path().join("o");
    let run = |quiet: bool| {
        let mut cmd = bin();
        cmd.arg("run")
            .arg(&experiment)
            .arg("--out")
            .arg(&out)
            .env("NEUROINTERFACE_SCALAR", "1");
        if quiet {
            cmd.arg("--quiet");
        }
        cmd.output().unwrap()
    };
    assert_success(&run(true));
    let records = out.join("r3/runs");
    let names: Vec<std::ffi::OsString> = std::fs::read_dir(&records)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".json"))
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
    for quiet in [true, false] {
        for name in &names {
            let at = records.join(name);
            if at.is_file() {
                std::fs::remove_file(&at).unwrap();
            }
            std::fs::create_dir_all(at.join("in-the-way")).unwrap();
        }
        let failed = run(quiet);
        let err = stderr(&failed);
        assert_eq!(failed.status.code(), Some(1), "quiet {quiet}: {err}");
        assert_eq!(
            err.matches("cannot store the result").count(),
            3,
            "quiet {quiet}: {err}"
        );
        assert!(
            err.contains("error: 3 of 3 runs could not be stored"),
            "quiet {quiet}: {err}"
        );
        for name in &names {
            std::fs::remove_dir_all(records.join(name)).unwrap();
        }
    }
    // Nothing in the way: the next run stores them, and says nothing of it.
    let again = run(true);
    assert_success(&again);
    assert!(!stderr(&again).contains("could not be stored"));
}

// Class 1 (the lock): the lock file is opened with O_NOFOLLOW.

/// A `.lock` that is a symbolic link (to a file outside, or dangling) or
/// a FIFO is refused by `run` and `merge` with a message saying what it
/// is; the outside file is not written (it was overwritten before) and a
/// FIFO does not hang the command.
#[test]
fn a_lock_file_that_is_a_link_or_a_fifo_is_refused_never_followed() {
    let dir = tempfile::tempdir().unwrap();
    let experiment = write(
        dir.path(),
        "r.yaml",
        "name: r\nbase: {sim: {duration: 0.2}}\n",
    );
    let out = dir.path().join("o");
    let run = || {
        bin()
            .arg("run")
            .arg(&experiment)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    assert_success(&run());
    let lock = out.join("r/.lock");
    let outside = write(dir.path(), "outside", "secret\n");
    let cases: [(&str, &dyn Fn()); 3] = [
        ("symbolic link", &|| {
            std::os::unix::fs::symlink(&outside, &lock).unwrap()
        }),
        ("symbolic link", &|| {
            std::os::unix::fs::symlink(dir.path().join("nowhere"), &lock).unwrap()
        }),
        ("not a regular file", &|| {
            assert!(
                std::process::Command::new("mkfifo")
                    .arg(&lock)
                    .status()
                    .unwrap()
                    .success()
            )
        }),
    ];
    for (expected, make) in cases {
        std::fs::remove_file(&lock).unwrap();
        make();
        for output in [
            run(),
            bin().arg("merge").arg(out.join("r")).output().unwrap(),
        ] {
            let err = stderr(&output);
            assert!(!output.status.success(), "{expected}: {err}");
            assert!(err.contains(".lock") && err.contains(expected), "{err}");
        }
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "secret\n");
        assert!(!dir.path().join("nowhere").exists());
    }
}

// Class 1: every file is written as a new file renamed into place; a
// symlink, FIFO or device found where a file goes is refused, never
// written through or replaced.

/// `slurm` and `run` with a symlink (to a file outside) or a FIFO planted
/// where they write `slurm/merge.sh`, `slurm/experiment.yaml` or the
/// results' `experiment.yaml`: each is refused naming the path, the outside
/// file keeps its bytes and its mode, and the planted entry is still there.
#[test]
fn symlinks_and_fifos_in_an_output_directory_are_refused_never_written_through() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = write(d, "r.yaml", "name: r\nbase: {sim: {duration: 1.0}}\n");
    let outside = d.join("v");
    let planted = |command: &str, rel: &str, fifo: bool| -> std::path::PathBuf {
        let out = d.join(format!("o-{command}-{}-{fifo}", rel.replace('/', "_")));
        let target = out.join("r").join(rel);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        if fifo {
            make_fifo(&target);
        } else {
            std::os::unix::fs::symlink(&outside, &target).unwrap();
        }
        out
    };
    for (command, rel) in [
        ("slurm", "slurm/merge.sh"),
        ("slurm", "slurm/experiment.yaml"),
        ("slurm", "experiment.yaml"),
        ("run", "experiment.yaml"),
    ] {
        for fifo in [false, true] {
            std::fs::write(&outside, "keep me\n").unwrap();
            std::fs::set_permissions(&outside, std::fs::Permissions::from_mode(0o600)).unwrap();
            let out = planted(command, rel, fifo);
            let mut cmd = bin();
            cmd.arg(command).arg(&file).arg("--out").arg(&out);
            match command {
                "slurm" => cmd.args(["--shards", "1"]),
                _ => cmd.arg("--quiet"),
            };
            let output = cmd.output().unwrap();
            let err = stderr(&output);
            assert_ne!(
                output.status.code(),
                Some(0),
                "{command} {rel} {fifo}: {err}"
            );
            let kind = if fifo {
                "is a FIFO"
            } else {
                "is a symbolic link"
            };
            assert!(
                err.contains(kind) && err.contains(rel),
                "{command} {rel} {fifo}: {err}"
            );
            assert_printable(command, &output.stderr);
            assert_eq!(std::fs::read_to_string(&outside).unwrap(), "keep me\n");
            let mode = std::fs::metadata(&outside).unwrap().permissions().mode() & 0o777;
            assert_eq!(
                mode, 0o600,
                "{command} {rel}: the outside file's mode changed"
            );
            let t = std::fs::symlink_metadata(out.join("r").join(rel))
                .unwrap()
                .file_type();
            assert!(
                if fifo { t.is_fifo() } else { t.is_symlink() },
                "{command} {rel}"
            );
            if command == "slurm" {
                // Every target is checked before the first is written.
                let written = std::fs::read_dir(out.join("r/slurm")).map_or(0, |d| {
                    d.flatten()
                        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
                        .count()
                });
                assert_eq!(written, 0, "{rel}: slurm wrote some files first");
            }
        }
    }
}

// Class 2: every writer takes the lock.

/// While another process holds `DIR/<name>/.lock` (a `run`, say: here the
/// test holds it), `report` (it rewrites summary.parquet and
/// comparisons.parquet) and `slurm` (it rewrites experiment.yaml) refuse,
/// naming the directory in use, and change nothing.
#[test]
fn report_and_slurm_refuse_while_another_process_holds_the_lock() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = write(
        d,
        "r2.yaml",
        "name: r2\nbase: {sim: {duration: 1.0}}\ngrid: {robot.mass: [9, 10]}\n",
    );
    let out = d.join("o");
    assert_success(
        &bin()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap(),
    );
    let results = out.join("r2");
    let before: Vec<(String, Vec<u8>)> = ["summary.parquet", "experiment.yaml", "runs.parquet"]
        .iter()
        .map(|f| {
            (
                f.to_string(),
                std::fs::read(results.join(f)).unwrap_or_default(),
            )
        })
        .collect();
    let lock = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(results.join(".lock"))
        .unwrap();
    lock.try_lock().unwrap();
    let report = bin()
        .arg("report")
        .arg(&results)
        .arg("--out")
        .arg(d.join("rep"))
        .output()
        .unwrap();
    let slurm = bin()
        .arg("slurm")
        .arg(&file)
        .args(["--shards", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    for (what, output) in [("report", &report), ("slurm", &slurm)] {
        let err = stderr(output);
        assert_eq!(output.status.code(), Some(1), "{what}: {err}");
        assert!(err.contains("is in use"), "{what}: {err}");
    }
    assert!(!results.join("slurm").exists(), "slurm wrote its scripts");
    for (f, bytes) in &before {
        assert_eq!(
            &std::fs::read(results.join(f)).unwrap_or_default(),
            bytes,
            "{f} changed"
        );
    }
    lock.unlock().unwrap();
    // Once it is free, both work.
    assert_success(
        &bin()
            .arg("report")
            .arg(&results)
            .arg("--out")
            .arg(d.join("rep"))
            .output()
            .unwrap(),
    );
}

// Class 3: a FIFO where the tool reads back a file of its own.

/// Make a FIFO at `path` (its parent must exist).
fn make_fifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only makes a node.
    assert_eq!(
        unsafe { libc::mkfifo(c.as_ptr(), 0o644) },
        0,
        "{}",
        path.display()
    );
}

/// `run EXPERIMENT --out OUT --quiet`, killed after a minute: a command
/// that waits for a FIFO's writer ends with no exit code instead of
/// hanging the test.
fn run_without_hanging(experiment: &Path, out: &Path) -> std::process::Output {
    common::run_command(experiment, out)
        .arg("--quiet")
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap()
}

/// A FIFO planted as a record pack in `runs/`, as the `runs.parquet` that
/// `report` reads back, and as the experiment file itself: no command
/// waits for a writer that never comes. The pack is distrusted by name
/// ("a FIFO, not a regular file") and the stored runs it would hold run
/// again; `report` ends; a lone run's record file that is a FIFO makes the
/// run run again, and its result is refused, not written through it; an
/// experiment file that is a FIFO nobody writes reads as empty and is
/// refused (exit 2). Before, each of these hung.
#[test]
fn a_fifo_where_a_file_is_read_back_never_hangs_a_command() {
    use std::time::Duration;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = write(
        d,
        "f.yaml",
        "name: f\nbase: {sim: {duration: 0.2}}\ngrid:\n  robot.mass: [10, 11, 12, 13]\n",
    );
    let out = d.join("out");
    let run = || run_without_hanging(&file, &out);
    assert_success(&run());
    let runs = out.join("f/runs");
    make_fifo(&runs.join("batch-0123456789abcdef.jsonl"));
    let rerun = run();
    let err = stderr(&rerun);
    assert_eq!(rerun.status.code(), Some(0), "{err}");
    assert!(
        err.contains("batch-0123456789abcdef.jsonl") && err.contains("a FIFO, not a regular file"),
        "{err}"
    );
    assert_printable("run", &rerun.stderr);
    assert!(
        stdout(&rerun).contains("0 run now, 4 already done"),
        "{}",
        stdout(&rerun)
    );

    let table = out.join("f/runs.parquet");
    std::fs::remove_file(&table).unwrap();
    make_fifo(&table);
    let report = bin()
        .arg("report")
        .arg(out.join("f"))
        .arg("--out")
        .arg(d.join("report"))
        .timeout(Duration::from_secs(60))
        .output()
        .unwrap();
    assert!(report.status.code().is_some(), "report was killed: it hung");
    assert_printable("report", &report.stderr);
    let err = stderr(&report);
    assert!(
        report.status.success() || err.contains("a FIFO"),
        "{}: {err}",
        report.status
    );

    // A lone run's record file that is a FIFO: read as unreadable, the
    // run runs again, and its result is refused rather than written
    // through the FIFO (exit 1, the FIFO left in place).
    let one = write(d, "h.yaml", "name: h\nbase: {sim: {duration: 0.2}}\n");
    let run_one = || run_without_hanging(&one, &out);
    assert_success(&run_one());
    let record = std::fs::read_dir(out.join("h/runs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
        .expect("a lone run's record file");
    std::fs::remove_file(&record).unwrap();
    make_fifo(&record);
    let rerun = run_one();
    let err = stderr(&rerun);
    assert_eq!(rerun.status.code(), Some(1), "{err}");
    assert!(
        err.contains("a FIFO, not a regular file; run 0 runs again")
            && err.contains("refusing to write through it"),
        "{err}"
    );
    assert_printable("run", &rerun.stderr);
    assert!(
        std::fs::symlink_metadata(&record)
            .unwrap()
            .file_type()
            .is_fifo()
    );

    let fifo = d.join("g.yaml");
    make_fifo(&fifo);
    let planned = run_without_hanging(&fifo, &out);
    assert_eq!(planned.status.code(), Some(2), "{}", stderr(&planned));
    assert!(stderr(&planned).contains("g.yaml"), "{}", stderr(&planned));
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo(),
        "the FIFO is left in place"
    );
}
