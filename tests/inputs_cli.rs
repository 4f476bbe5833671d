//! Hostile inputs through the binary: tables wider than a format width,
//! stdout closed early by the reader, and the types a table declares.

mod common;

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};

use common::{assert_success, bin, stdout, write};

/// 13,000 η values that all merge into one run (the fuzzy term is off):
/// its `cells` column is over 65,535 characters wide.
#[test]
fn plan_prints_a_column_wider_than_a_format_width() {
    let dir = tempfile::tempdir().unwrap();
    let values: Vec<String> = (1..=13_000)
        .map(|i| format!("{}", i as f64 * 1e-3))
        .collect();
    let text = format!(
        "base: {{controller: {{pd: {{}}}}}}\nvariants: {{off: {{controller.fuzzy: null}}}}\ngrid:\n  controller.fuzzy.eta: [{}]\n",
        values.join(", ")
    );
    let file = write(dir.path(), "wide.yaml", &text);
    let out = bin().arg("plan").arg(&file).output().unwrap();
    assert_success(&out);
    let text = stdout(&out);
    assert!(text.contains("13000 cells"), "{}", &text[..200]);
    let last_row = text.lines().last().unwrap();
    assert!(last_row.len() > 65_535, "{}", last_row.len());
    assert!(last_row.ends_with(",12999"));
}

/// `plan … | head -c 100`: the reader goes away after a few bytes; the
/// program ends quietly (killed by SIGPIPE, as any Unix tool), no panic.
#[test]
fn a_closed_stdout_ends_plan_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let a: Vec<String> = (1..=50)
        .map(|i| format!("{}", 5.0 + i as f64 * 0.1))
        .collect();
    let b: Vec<String> = (1..=40)
        .map(|i| format!("{}", 0.5 + i as f64 * 0.01))
        .collect();
    let text = format!(
        "base: {{controller: {{pd: {{}}}}, reference: {{kind: circle}}}}\ngrid:\n  robot.mass: [{}]\n  reference.speed: [{}]\n",
        a.join(", "),
        b.join(", ")
    );
    let file = write(dir.path(), "big.yaml", &text);
    let mut child = Command::new(env!("CARGO_BIN_EXE_neurointerface"))
        .arg("plan")
        .arg(&file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut reader = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    reader.read_exact(&mut first).unwrap();
    drop(reader);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains("Broken pipe"), "{err}");
    assert!(
        out.status.success() || out.status.signal() == Some(13),
        "{:?}",
        out.status
    );
}
