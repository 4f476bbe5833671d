//! Helpers shared by the integration tests: `mod common;` in each test
//! file. Every test binary uses a different subset of them.
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use assert_cmd::Command;
use polars::prelude::{DataFrame, ParquetReader, SerReader};

/// Two ok runs (`ff`, `ff+pd`) of 3 s with trajectories, every second step:
/// the smallest experiment `report` has something to draw for.
pub const TINY_EXPERIMENT: &str = "name: tiny
description: two variants on a short eight
base:
  sim: {duration: 3.0}
  controller: {pd: {}}
variants:
  ff: {controller.pd: null}
  ff+pd: {}
record: {trajectories: true, every: 2}
";

/// The `neurointerface` binary of this build.
pub fn bin() -> Command {
    Command::cargo_bin("neurointerface").unwrap()
}

/// `neurointerface run EXPERIMENT --out OUT`, to which a test adds its
/// options (`--jobs`, `--quiet`, `--shard`, …) and environment.
pub fn run_command(experiment: &Path, out: &Path) -> Command {
    let mut cmd = bin();
    cmd.arg("run").arg(experiment).arg("--out").arg(out);
    cmd
}

/// The crate's root directory (where `experiments/` and `results/` are).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Standard output as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The command exited with status 0; otherwise fail, showing its exit
/// status, standard output and standard error.
#[track_caller]
pub fn assert_success(out: &Output) {
    assert_success_of("the command", out);
}

/// As [`assert_success`], naming `what` ran (a file, a case) in the message.
#[track_caller]
pub fn assert_success_of(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what} failed ({})\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        stdout(out),
        stderr(out)
    );
}

/// Write `text` to `dir/name`; the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    fs::write(&path, text).unwrap();
    path
}

/// A whole Parquet file, read with polars directly (not through the crate).
pub fn read_parquet(path: &Path) -> DataFrame {
    let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    ParquetReader::new(file)
        .finish()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A global allocator that counts allocations. A test binary installs it
/// with `#[global_allocator] static GLOBAL: common::Counting = common::Counting;`
/// and reads the count with [`allocations`]. The count is the calling
/// thread's own: the test harness's threads (and other tests of the same
/// binary) may allocate at any moment, and a process-wide count took their
/// allocations for the measured code's (a clean-clone CI run once counted
/// 18 allocations against 14). What is measured must run on the test's
/// own thread, so a real allocation per step still fails the test.
pub struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // A const-initialised `Cell` has no destructor, so this access
        // never allocates or registers anything itself.
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Heap allocations made so far by the calling thread (under [`Counting`]).
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// The texts of an SVG document (plotters writes each `<text>` element's
/// content on its own line), trimmed, in document order.
pub fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|s| Some(s[s.find('>')? + 1..s.find("</text>")?].trim().to_string()))
        .collect()
}

/// Where a stored record is: its own file `runs/<id>.json` (`line` None),
/// or line `line` (from 1) of a pack `runs/batch-<hash>.jsonl`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoredAt {
    pub path: PathBuf,
    pub line: Option<usize>,
}

/// Every record in a `runs/` folder, single files and pack lines, with
/// where it is, sorted by place (temporaries left out). A compact pack's
/// line comes as the record it stands for ([`compact_decode`]); its header
/// is line 1.
pub fn stored_records(runs: &Path) -> Vec<(StoredAt, serde_json::Value)> {
    let mut found = Vec::new();
    let Ok(entries) = fs::read_dir(runs) else {
        return found;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if name.starts_with('.') {
            continue;
        }
        if name.ends_with(".json") {
            let value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
            found.push((StoredAt { path, line: None }, value));
        } else if name.starts_with("batch-") && name.ends_with(".jsonl") {
            let text = fs::read_to_string(&path).unwrap();
            let header = compact_header(&text);
            for (n, line) in text.lines().enumerate().skip(usize::from(header.is_some())) {
                let value = match header {
                    Some(header) => compact_decode(header, line),
                    None => serde_json::from_str(line).unwrap(),
                };
                let at = StoredAt {
                    path: path.clone(),
                    line: Some(n + 1),
                };
                found.push((at, value));
            }
        }
    }
    found.sort_by(|a, b| (&a.0.path, a.0.line).cmp(&(&b.0.path, b.0.line)));
    found
}

/// The header line of a compact pack (`{"pack":2,…}`), if `text` is one.
pub fn compact_header(text: &str) -> Option<&str> {
    text.starts_with("{\"pack\":2,")
        .then(|| text.lines().next().unwrap_or_default())
}

/// Hex SHA-256 of a compact pack's header line, a newline and `content`.
fn compact_hash(header: &str, content: &str) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(format!("{header}\n{content}").as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// A compact pack's line as the record it stands for, read by the layout
/// its header states (the columns; the metric names; the configuration as
/// the base with the line's values at the paths), its `checksum` the
/// SHA-256 of the header, a newline and the line without its tag: written
/// here from the documented format, not by the crate's reader.
pub fn compact_decode(header: &str, line: &str) -> serde_json::Value {
    let h: serde_json::Value = serde_json::from_str(header).unwrap();
    let row: Vec<serde_json::Value> = serde_json::from_str(line).unwrap();
    let mut record = serde_json::Map::new();
    for (column, value) in h["columns"].as_array().unwrap().iter().zip(row) {
        match column.as_str().unwrap() {
            "metrics" => {
                let names = h["metrics"].as_array().unwrap();
                let metrics: serde_json::Map<String, serde_json::Value> = names
                    .iter()
                    .map(|n| n.as_str().unwrap().to_string())
                    .zip(value.as_array().unwrap().iter().cloned())
                    .collect();
                record.insert("metrics".into(), metrics.into());
            }
            "config" => {
                let mut config = h["config"]["base"].clone();
                let paths = h["config"]["paths"].as_array().unwrap();
                for (path, v) in paths.iter().zip(value.as_array().unwrap()) {
                    let mut at = &mut config;
                    for key in path.as_array().unwrap() {
                        at = &mut at[key.as_str().unwrap()];
                    }
                    *at = v.clone();
                }
                record.insert("config".into(), config);
            }
            "tag" => {}
            other => {
                record.insert(other.into(), value);
            }
        }
    }
    let content = &line[..line.len() - 20];
    record.insert("checksum".into(), compact_hash(header, content).into());
    serde_json::Value::Object(record)
}

/// The line of `record` (a record's JSON value) in the compact pack with
/// `header`: its values in the header's column order, its configuration's
/// values at the header's paths, and a tag that agrees with them (as a
/// tool that rewrote the record would store it).
pub fn compact_encode(header: &str, record: &serde_json::Value) -> String {
    let h: serde_json::Value = serde_json::from_str(header).unwrap();
    let mut row = Vec::new();
    for column in h["columns"].as_array().unwrap() {
        match column.as_str().unwrap() {
            "metrics" => row.push(serde_json::Value::Array(
                h["metrics"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| record["metrics"][n.as_str().unwrap()].clone())
                    .collect(),
            )),
            "config" => row.push(serde_json::Value::Array(
                h["config"]["paths"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|path| {
                        let mut at = &record["config"];
                        for key in path.as_array().unwrap() {
                            at = &at[key.as_str().unwrap()];
                        }
                        at.clone()
                    })
                    .collect(),
            )),
            "tag" => {}
            other => row.push(record[other].clone()),
        }
    }
    let text = serde_json::to_string(&row).unwrap();
    let content = &text[..text.len() - 1];
    let tag = &compact_hash(header, content)[..16];
    format!("{content},\"{tag}\"]")
}

/// The stored record of run `id` in `runs/`, wherever it is.
pub fn stored_record(runs: &Path, id: &str) -> serde_json::Value {
    stored_records(runs)
        .into_iter()
        .map(|(_, v)| v)
        .find(|v| v["run_id"] == id)
        .unwrap_or_else(|| panic!("no record of {id} in {}", runs.display()))
}

/// Replace the stored record at `at` with the text `json` (one line): in a
/// compact pack, a record's JSON object is written as its compact line
/// ([`compact_encode`]); any other text goes in as it is.
pub fn replace_stored(at: &StoredAt, json: &str) {
    match at.line {
        None => fs::write(&at.path, json).unwrap(),
        Some(n) => {
            let text = fs::read_to_string(&at.path).unwrap();
            let line = match (compact_header(&text), json.starts_with('{')) {
                (Some(header), true) => {
                    compact_encode(header, &serde_json::from_str(json).unwrap())
                }
                _ => json.to_string(),
            };
            let lines: Vec<String> = text
                .lines()
                .enumerate()
                .map(|(i, l)| {
                    if i + 1 == n {
                        line.clone()
                    } else {
                        l.to_string()
                    }
                })
                .collect();
            fs::write(&at.path, lines.join("\n") + "\n").unwrap();
        }
    }
}

/// A record's JSON value as one line with a fresh checksum (the SHA-256 of
/// its compact JSON without `checksum`, keys in order, then `checksum`
/// last), as a tool that rewrote the record would store it.
pub fn with_checksum(mut value: serde_json::Value) -> String {
    use sha2::{Digest, Sha256};
    value.as_object_mut().unwrap().shift_remove("checksum");
    let digest = Sha256::digest(serde_json::to_vec(&value).unwrap());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    value["checksum"] = serde_json::Value::String(hex);
    serde_json::to_string(&value).unwrap()
}

/// `neurointerface compare RESULTS BASELINE EXTRA...`, run.
pub fn compare(results: &Path, baseline: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("compare")
        .arg(results)
        .arg(baseline)
        .args(extra)
        .output()
        .unwrap()
}

/// The values of a Float64 column.
pub fn floats(frame: &DataFrame, name: &str) -> Vec<Option<f64>> {
    frame.column(name).unwrap().f64().unwrap().iter().collect()
}
