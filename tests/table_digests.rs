//! Tables verified against their records (issue 21 §3): `runs.parquet`,
//! `cells.parquet` and the summaries carry the digest of their content and
//! of the records they were built from; `report` and `compare` use a table
//! only when both hold, rebuild a stale, edited, torn or missing one from
//! the records (one line saying so), and refuse one without records to
//! rebuild it from, naming the file.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{
    assert_success_of, bin, compare, floats, read_parquet, run_command, stderr, stdout, write,
};
use polars::prelude::*;

const EXPERIMENT: &str = "name: r2
base: {sim: {duration: 1.0}}
grid: {robot.mass: [9, 10, 11, 12]}
";

/// A run of the 4-run experiment under `tmp`: its results directory.
fn ran(tmp: &Path) -> PathBuf {
    let exp = write(tmp, "r2.yaml", EXPERIMENT);
    let out = tmp.join("o");
    let run = run_command(&exp, &out).arg("--quiet").output().unwrap();
    assert_success_of("run", &run);
    out.join("r2")
}

fn report(dir: &Path, out: &Path) -> std::process::Output {
    bin()
        .arg("report")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The table with `rms_position_error` of row 0 set to 0.5, written by
/// another writer (polars' own, no digest).
fn edit_metric(table: &Path) {
    let mut frame = read_parquet(table);
    let mut rms = floats(&frame, "rms_position_error");
    rms[0] = Some(0.5);
    frame
        .with_column(Column::new("rms_position_error".into(), rms))
        .unwrap();
    ParquetWriter::new(fs::File::create(table).unwrap())
        .finish(&mut frame)
        .unwrap();
}

/// The stored records' rms_position_error of run 0.
fn record_rms(dir: &Path, id: &str) -> f64 {
    common::stored_record(&dir.join("runs"), id)["metrics"]["rms_position_error"]
        .as_f64()
        .unwrap()
}

fn first_id(dir: &Path) -> String {
    let frame = read_parquet(&dir.join("runs.parquet"));
    frame
        .column("run_id")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string()
}

#[test]
fn an_edited_metric_is_rebuilt_from_the_records_by_report_and_compare() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = ran(tmp.path());
    let table = dir.join("runs.parquet");
    let id = first_id(&dir);
    let want = record_rms(&dir, &id);
    assert!((want - 0.5).abs() > 1e-3);

    edit_metric(&table);
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report", &out);
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "note: {}: it carries no content digest",
            table.display()
        )) && err.contains("rebuilt from the 4 run records"),
        "{err}"
    );
    assert_eq!(
        floats(&read_parquet(&table), "rms_position_error")[0],
        Some(want)
    );
    // Rebuilt: the next report trusts it and says nothing.
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report again", &out);
    assert!(!stderr(&out).contains("rebuilt"), "{}", stderr(&out));

    // compare rebuilds it too; the baseline is a copy made before the edit.
    let base = tmp.path().join("base");
    fs::create_dir(&base).unwrap();
    fs::copy(&table, base.join("runs.parquet")).unwrap();
    edit_metric(&table);
    let out = compare(&dir, &base, &["--strict"]);
    assert_success_of("compare", &out);
    assert!(
        stderr(&out).contains("rebuilt from the 4 run records"),
        "{}",
        stderr(&out)
    );
    assert!(stdout(&out).contains("4 unchanged"), "{}", stdout(&out));
}

#[test]
fn overwritten_bytes_a_torn_file_and_a_missing_table_are_rebuilt() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = ran(tmp.path());
    let table = dir.join("runs.parquet");
    let good = read_parquet(&table).drop("wall_ms").unwrap();
    let id = first_id(&dir);

    // 8 bytes of a run id overwritten in place: the digest still there, the content not.
    let mut bytes = fs::read(&table).unwrap();
    let at = bytes
        .windows(id.len())
        .position(|w| w == id.as_bytes())
        .expect("the run id is stored uncompressed");
    bytes[at..at + 8].copy_from_slice(b"deadbeef");
    fs::write(&table, &bytes).unwrap();
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report", &out);
    assert!(
        stderr(&out).contains("does not match its digest")
            || stderr(&out).contains("cannot be read"),
        "{}",
        stderr(&out)
    );
    assert!(
        read_parquet(&table)
            .drop("wall_ms")
            .unwrap()
            .equals_missing(&good)
    );

    // Torn: the first half of the file.
    let bytes = fs::read(&table).unwrap();
    fs::write(&table, &bytes[..bytes.len() / 2]).unwrap();
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report of a torn table", &out);
    assert!(stderr(&out).contains("cannot be read"), "{}", stderr(&out));
    assert!(
        read_parquet(&table)
            .drop("wall_ms")
            .unwrap()
            .equals_missing(&good)
    );

    // Missing, every record there.
    fs::remove_file(&table).unwrap();
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report without the table", &out);
    assert!(stderr(&out).contains("it is missing"), "{}", stderr(&out));
    assert!(
        read_parquet(&table)
            .drop("wall_ms")
            .unwrap()
            .equals_missing(&good)
    );
}

#[test]
fn a_stale_table_or_cells_table_is_rebuilt_and_the_summaries_carry_the_records_digest() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = ran(tmp.path());
    let runs = dir.join("runs.parquet");
    let cells = dir.join("cells.parquet");
    let key = "neurointerface.records_sha256";
    let records_of = |path: &Path| {
        let (_, metadata) =
            neurointerface::output::parquet::read_parquet_with_metadata(path).unwrap();
        metadata.into_iter().find(|(k, _)| k == key).map(|(_, v)| v)
    };
    let digest = records_of(&runs).expect("runs.parquet carries the records digest");
    assert_eq!(records_of(&cells).as_deref(), Some(digest.as_str()));
    assert_eq!(
        records_of(&dir.join("summary.parquet")).as_deref(),
        Some(digest.as_str())
    );

    // A record rewritten (a failed run's record replaced by a valid one of
    // other timings changes the records digest): here, a record re-stored
    // with another wall time and a fresh checksum, as a rerun would.
    let id = first_id(&dir);
    let (at, mut value) = common::stored_records(&dir.join("runs"))
        .into_iter()
        .find(|(_, v)| v["run_id"] == id.as_str())
        .unwrap();
    value["wall_ms"] = serde_json::json!(12345.0);
    let json = common::with_checksum(value);
    common::replace_stored(&at, &json);
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report", &out);
    assert!(stderr(&out).contains("other records"), "{}", stderr(&out));
    assert_ne!(records_of(&runs).unwrap(), digest);
    let wall: Vec<Option<f64>> = floats(&read_parquet(&runs), "wall_ms");
    assert_eq!(wall[0], Some(12345.0));

    // cells.parquet replaced by another writer's copy: rebuilt.
    let mut frame = read_parquet(&cells);
    ParquetWriter::new(fs::File::create(&cells).unwrap())
        .finish(&mut frame)
        .unwrap();
    let out = report(&dir, &tmp.path().join("rep"));
    assert_success_of("report", &out);
    assert!(stderr(&out).contains("cells.parquet"), "{}", stderr(&out));
    assert_eq!(records_of(&cells), records_of(&runs));
}

#[test]
fn without_records_an_untrusted_table_is_refused_naming_it_and_missing_records_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = ran(tmp.path());
    let table = dir.join("runs.parquet");

    // A copy that stands alone (no records beside it) is trusted by its digest.
    let alone = tmp.path().join("alone");
    fs::create_dir(&alone).unwrap();
    fs::copy(&table, alone.join("runs.parquet")).unwrap();
    assert_success_of("compare", &compare(&dir, &alone, &[]));
    // Edited, it is refused (exit 2), naming the file; --allow-unverified uses it.
    edit_metric(&alone.join("runs.parquet"));
    let out = compare(&dir, &alone, &[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains(&format!(
            "{}: it carries no content digest",
            alone.join("runs.parquet").display()
        )) && err.contains("no run records beside it"),
        "{err}"
    );
    let out = compare(&dir, &alone, &["--allow-unverified"]);
    assert!(
        stderr(&out).contains("used as it is (--allow-unverified)"),
        "{}",
        stderr(&out)
    );
    // The baseline's edited 0.5 against the results' record value: better.
    assert_eq!(out.status.code(), Some(0), "{}", stdout(&out));
    assert!(stdout(&out).contains("1 improved"), "{}", stdout(&out));
    // report refuses it too.
    fs::copy(root_experiment(&dir), alone.join("experiment.yaml")).unwrap();
    let out = report(&alone, &tmp.path().join("rep-alone"));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no run records beside it"),
        "{}",
        stderr(&out)
    );

    // Some records gone: the stale table cannot be rebuilt; the runs are named.
    // (The 4 runs are one lane batch, so their records are lines of one
    // pack: one line is damaged, the others stay.)
    let (at, _) = common::stored_records(&dir.join("runs")).remove(0);
    common::replace_stored(&at, "{\"run_id\": \"damaged\"}");
    edit_metric(&table);
    let out = report(&dir, &tmp.path().join("rep"));
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("it cannot be rebuilt")
            && err.contains("1 of 4 planned runs have no trusted record"),
        "{err}"
    );
}

fn root_experiment(dir: &Path) -> PathBuf {
    dir.join("experiment.yaml")
}
