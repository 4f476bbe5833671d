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
use crate::results::runs_table_in;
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
    #[error("{} is not a usable runs table: {reason}", path.display())]
    Unusable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: Unusable,
    },
}

/// Replace the file `target` by a copy of `bytes`, atomically (write to a
/// sibling, then rename): a baseline is never left half written.
pub fn replace_baseline(target: &Path, bytes: &[u8]) -> std::io::Result<()> {
    crate::atomic::write_bytes_replacing(target, bytes)
}

/// Read a `runs.parquet`, given it or the directory holding it.
pub fn read_runs_table(path: &Path) -> PolarsResult<DataFrame> {
    read_parquet(&runs_table_in(path))
}

/// Read and check a runs table (see the module docs for what is refused).
pub fn load_runs_table(path: &Path) -> Result<RunsTable, TableError> {
    let path = runs_table_in(path);
    let frame = read_parquet(&path).map_err(|e| TableError::Unreadable {
        path: path.clone(),
        message: e.to_string(),
    })?;
    check_frame(&frame).map_err(|reason| TableError::Unusable {
        path: path.clone(),
        reason,
    })?;
    let runs = run_summaries(&frame).map_err(|e| TableError::Unusable {
        path: path.clone(),
        reason: Unusable::Rows(e.to_string()),
    })?;
    let model_version = model_version(&frame);
    Ok(RunsTable {
        path,
        runs,
        model_version,
    })
}

/// Why a readable table is not a runs table that can be compared (the
/// first problem [`check_frame`] finds).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unusable {
    /// A trajectory file (one row per step) was given.
    #[error(
        "it is a trajectory file (one row per step: k, t, x, …), not a runs table; \
         give the experiment's runs.parquet or its directory"
    )]
    TrajectoryFile,
    /// `run_id` or `status` (or both) is missing.
    #[error(
        "it lacks the column{} {}; a runs table as written by `neurointerface run` has \
         run_id, status and the metrics",
        if .0.len() == 1 { "" } else { "s" },
        .0.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(" and ")
    )]
    LacksColumns(Vec<&'static str>),
    /// `run_id` or `status` does not hold strings.
    #[error("column `{column}` must hold strings (it is {dtype})")]
    NotStrings {
        /// The column.
        column: &'static str,
        /// Its type, as polars names it.
        dtype: String,
    },
    /// A null run id (0-based row).
    #[error("row {0} has no run_id")]
    NoRunId(usize),
    /// A run id on two rows.
    #[error("run id {0} appears twice")]
    DuplicateRunId(String),
    /// A status that is not one of [`STATUSES`] (`None`: null).
    #[error(
        "row {row} has status {}; allowed: {}",
        .status.as_ref().map_or_else(|| "null".to_string(), |s| format!("`{s}`")),
        STATUSES.join(", ")
    )]
    BadStatus {
        /// 0-based row.
        row: usize,
        /// The status found.
        status: Option<String>,
    },
    /// A metric (or `diverged_at`) column that does not hold numbers.
    #[error("column `{column}` must hold numbers (it is {dtype})")]
    NotNumbers {
        /// The column.
        column: &'static str,
        /// Its type, as polars names it.
        dtype: String,
    },
    /// A `model_version` column that does not hold whole numbers.
    #[error("column `model_version` must hold whole numbers (it is {0})")]
    ModelVersion(String),
    /// polars could not read the rows.
    #[error("{0}")]
    Rows(String),
}

/// Everything [`load_runs_table`] refuses.
pub fn check_frame(frame: &DataFrame) -> Result<(), Unusable> {
    let has = |name: &str| frame.column(name).is_ok();
    if !has(STATUS) && has("k") && has("t") {
        return Err(Unusable::TrajectoryFile);
    }
    let lacking: Vec<&str> = [RUN_ID, STATUS].into_iter().filter(|c| !has(c)).collect();
    if !lacking.is_empty() {
        return Err(Unusable::LacksColumns(lacking));
    }
    let strings = |name: &'static str| -> Result<Vec<Option<String>>, Unusable> {
        let column = frame
            .column(name)
            .map_err(|e| Unusable::Rows(e.to_string()))?;
        let column = column.str().map_err(|_| Unusable::NotStrings {
            column: name,
            dtype: column.dtype().to_string(),
        })?;
        Ok(column.iter().map(|v| v.map(str::to_owned)).collect())
    };
    let ids = strings(RUN_ID)?;
    let mut seen = HashSet::new();
    for (row, id) in ids.iter().enumerate() {
        match id {
            None => return Err(Unusable::NoRunId(row)),
            Some(id) if !seen.insert(id.as_str()) => {
                return Err(Unusable::DuplicateRunId(id.clone()));
            }
            Some(_) => {}
        }
    }
    for (row, status) in strings(STATUS)?.into_iter().enumerate() {
        match status.as_deref() {
            Some(s) if STATUSES.contains(&s) => {}
            _ => return Err(Unusable::BadStatus { row, status }),
        }
    }
    for name in QUANTITIES {
        if let Ok(column) = frame.column(name) {
            let dtype = column.dtype();
            if !(dtype.is_primitive_numeric() || matches!(dtype, DataType::Null)) {
                return Err(Unusable::NotNumbers {
                    column: name,
                    dtype: dtype.to_string(),
                });
            }
        }
    }
    if let Ok(column) = frame.column(MODEL_VERSION)
        && !(column.dtype().is_integer() || matches!(column.dtype(), DataType::Null))
    {
        return Err(Unusable::ModelVersion(column.dtype().to_string()));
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
            let e = check_frame(&f).unwrap_err().to_string();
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
