//! Regression gate: an experiment's `runs.parquet` against a baseline one.
//!
//! - [`rules`]: per-metric direction and tolerance, in layers;
//! - [`classify`]: each run and metric as a regression, an improvement,
//!   unchanged, new, missing or a status change;
//! - [`render`]: text, a markdown table for a pull request, JSON.
//!
//! This file reads and checks the tables: a table that cannot be used (no
//! `run_id` or `status`, a trajectory file, duplicate run ids, an unknown
//! status) is an error, never a silent pass.

pub mod classify;
pub mod render;
/// The rules (which way is better, tolerances) live with the experiment
/// file that states them; re-exported here, where they are applied.
pub use crate::experiment::regression as rules;

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::parquet::read_parquet;
use super::report::RunSummary;
use super::runs_table::{MODEL_VERSION, RUN_ID, STATUS, run_summaries};
use rules::QUANTITIES;

/// Statuses a run can have, best first.
pub const STATUSES: [&str; 3] = ["ok", "diverged", "failed"];

/// A checked `runs.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunsTable {
    /// The file.
    pub path: PathBuf,
    /// Every row, in table order.
    pub runs: Vec<RunSummary>,
    /// The `model_version` of every row, when the column is there and holds
    /// one value (tables written before the column existed: `None`, unknown).
    pub model_version: Option<u32>,
}

/// Why a table cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Missing, unreadable, or not Parquet.
    #[error("cannot read the runs table {}: {message}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// Readable, but not a runs table that can be compared.
    #[error("{} is not a usable runs table: {message}", path.display())]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Replace the file `target` by a copy of `bytes`, atomically (write to a
/// sibling, then rename): a baseline is never left half written.
pub fn replace_baseline(target: &Path, bytes: &[u8]) -> std::io::Result<()> {
    crate::atomic::write_bytes_replacing(target, bytes)
}

/// The `runs.parquet` a results path names: the path itself when it is a
/// file, `runs.parquet` inside it when it is a directory.
pub fn runs_table_path(path: &Path) -> PathBuf {
    crate::results::runs_table_in(path)
}

/// Read a `runs.parquet`, given it or the directory holding it.
pub fn read_runs_table(path: &Path) -> PolarsResult<DataFrame> {
    read_parquet(&runs_table_path(path))
}

/// Read and check a runs table (see the module docs for what is refused).
pub fn load_runs_table(path: &Path) -> Result<RunsTable, TableError> {
    let path = runs_table_path(path);
    let frame = read_parquet(&path).map_err(|e| TableError::Unreadable {
        path: path.clone(),
        message: e.to_string(),
    })?;
    check_frame(&frame).map_err(|message| TableError::Unusable {
        path: path.clone(),
        message,
    })?;
    let runs = run_summaries(&frame).map_err(|e| TableError::Unusable {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let model_version = model_version(&frame);
    Ok(RunsTable {
        path,
        runs,
        model_version,
    })
}

/// Everything [`load_runs_table`] refuses, as one message.
pub fn check_frame(frame: &DataFrame) -> Result<(), String> {
    let has = |name: &str| frame.column(name).is_ok();
    if !has(STATUS) && has("k") && has("t") {
        return Err(
            "it is a trajectory file (one row per step: k, t, x, …), not a runs table; \
             give the experiment's runs.parquet or its directory"
                .into(),
        );
    }
    let lacking: Vec<&str> = [RUN_ID, STATUS].into_iter().filter(|c| !has(c)).collect();
    if !lacking.is_empty() {
        return Err(format!(
            "it lacks the column{} {}; a runs table as written by `neurointerface run` has \
             run_id, status and the metrics",
            if lacking.len() == 1 { "" } else { "s" },
            lacking
                .iter()
                .map(|c| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(" and ")
        ));
    }
    let strings = |name: &str| -> Result<Vec<Option<String>>, String> {
        let column = frame.column(name).map_err(|e| e.to_string())?;
        let column = column.str().map_err(|_| {
            format!(
                "column `{name}` must hold strings (it is {})",
                column.dtype()
            )
        })?;
        Ok(column.iter().map(|v| v.map(str::to_owned)).collect())
    };
    let ids = strings(RUN_ID)?;
    let mut seen = HashSet::new();
    for (row, id) in ids.iter().enumerate() {
        match id {
            None => return Err(format!("row {row} has no run_id")),
            Some(id) if !seen.insert(id.as_str()) => {
                return Err(format!("run id {id} appears twice"));
            }
            Some(_) => {}
        }
    }
    for (row, status) in strings(STATUS)?.iter().enumerate() {
        match status.as_deref() {
            Some(s) if STATUSES.contains(&s) => {}
            other => {
                return Err(format!(
                    "row {row} has status {}; allowed: {}",
                    other.map_or_else(|| "null".to_string(), |s| format!("`{s}`")),
                    STATUSES.join(", ")
                ));
            }
        }
    }
    for name in QUANTITIES {
        if let Ok(column) = frame.column(name) {
            let dtype = column.dtype();
            if !(dtype.is_primitive_numeric() || matches!(dtype, DataType::Null)) {
                return Err(format!("column `{name}` must hold numbers (it is {dtype})"));
            }
        }
    }
    if let Ok(column) = frame.column(MODEL_VERSION)
        && !(column.dtype().is_integer() || matches!(column.dtype(), DataType::Null))
    {
        return Err(format!(
            "column `model_version` must hold whole numbers (it is {})",
            column.dtype()
        ));
    }
    Ok(())
}

/// The single model version of a table, if it records one.
fn model_version(frame: &DataFrame) -> Option<u32> {
    let column = frame.column(MODEL_VERSION).ok()?;
    let column = column.cast(&DataType::UInt32).ok()?;
    let mut versions = column.u32().ok()?.iter();
    let first = versions.next()??;
    versions.all(|v| v == Some(first)).then_some(first)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(columns: Vec<Column>) -> DataFrame {
        let height = columns.first().map_or(0, |c| c.len());
        DataFrame::new(height, columns).unwrap()
    }

    fn ids(values: &[&str]) -> Column {
        Column::new("run_id".into(), values.to_vec())
    }

    fn status(values: &[&str]) -> Column {
        Column::new("status".into(), values.to_vec())
    }

    #[test]
    fn unusable_tables_are_refused_with_the_reason() {
        let cases = [
            (frame(vec![ids(&["a"])]), "lacks the column `status`"),
            (
                frame(vec![Column::new("x".into(), [1.0])]),
                "lacks the columns `run_id` and `status`",
            ),
            (
                frame(vec![
                    ids(&["a"]),
                    Column::new("k".into(), [0u64]),
                    Column::new("t".into(), [0.0]),
                ]),
                "trajectory file",
            ),
            (
                frame(vec![ids(&["a", "a"]), status(&["ok", "ok"])]),
                "run id a appears twice",
            ),
            (
                frame(vec![ids(&["a"]), status(&["fine"])]),
                "row 0 has status `fine`; allowed: ok, diverged, failed",
            ),
            (
                frame(vec![
                    ids(&["a"]),
                    status(&["ok"]),
                    Column::new("rms_position_error".into(), ["0.1"]),
                ]),
                "column `rms_position_error` must hold numbers",
            ),
            (
                frame(vec![Column::new("run_id".into(), [1u64]), status(&["ok"])]),
                "column `run_id` must hold strings",
            ),
            (
                frame(vec![
                    Column::new("run_id".into(), [None::<&str>]),
                    status(&["ok"]),
                ]),
                "row 0 has no run_id",
            ),
        ];
        for (f, expected) in cases {
            let e = check_frame(&f).unwrap_err();
            assert!(e.contains(expected), "{expected}: {e}");
        }
        assert_eq!(check_frame(&frame(vec![ids(&[]), status(&[])])), Ok(()));
    }

    #[test]
    fn model_version_is_known_only_when_recorded_and_single() {
        let with = |v: Vec<Option<u32>>| {
            let n = v.len();
            let names: Vec<String> = (0..n).map(|i| i.to_string()).collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            frame(vec![
                ids(&names),
                status(&vec!["ok"; n]),
                Column::new("model_version".into(), v),
            ])
        };
        assert_eq!(model_version(&with(vec![Some(3), Some(3)])), Some(3));
        assert_eq!(model_version(&with(vec![Some(3), Some(4)])), None);
        assert_eq!(model_version(&with(vec![Some(3), None])), None);
        assert_eq!(
            model_version(&frame(vec![ids(&["a"]), status(&["ok"])])),
            None
        );
    }
}
