//! Hostile input, round 2 (issue 21), through the binary, one section per
//! class: names that are safe everywhere; arguments checked before anything
//! is written.

mod common;

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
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
            .args(["--shards", "2", "--out"])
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
