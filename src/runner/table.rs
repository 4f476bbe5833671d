//! Writing `runs.parquet` from a plan and its runs' records (the columns
//! are [`crate::output::runs_table`]'s, the path
//! [`Layout::runs_table`]).

use std::borrow::Borrow;
use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

use crate::experiment::Plan;
use crate::experiment::PlannedRun;
use crate::output::cells_table::{CellRow, cells_frame};
use crate::output::provenance::{TableFileError, write_table_file};
use crate::output::runs_table::{RecordColumns, RunPlace, RunRow, TableShape, runs_frame_from};
use crate::results::{Layout, RunRecord, StoreError, records_digest};

/// Write `runs.parquet` atomically (`atomic::write_replacing_with`): one
/// row per run of the plan, in run order; `records[i]` belongs to
/// `plan.runs[i]`; then `cells.parquet`, which maps each cell of the plan
/// to its run ([`write_cells_table`]). Both carry the digest of their
/// content and of `records` (`output::provenance`). The path of
/// `runs.parquet`.
pub(super) fn write_runs_table<C, R: Borrow<RunRecord<C>>>(
    layout: &Layout,
    plan: &Plan,
    records: Vec<R>,
) -> Result<PathBuf, StoreError> {
    let path = layout.runs_table();
    let shape = TableShape {
        axis_names: &plan.axis_names,
        variants: plan.has_variants(),
        replicates: plan.replicates().is_some(),
    };
    let table_error = |e: polars::prelude::PolarsError| StoreError::Table {
        path: path.clone(),
        message: e.to_string(),
    };
    let digest = records_digest(records.iter().map(Borrow::borrow));
    // Each record is let go once its row is in (at a million runs the
    // records and the frame are each about a quarter of a gigabyte).
    let height = records.len();
    let mut columns = RecordColumns::with_capacity(height);
    for (run, record) in plan.runs.iter().zip(records) {
        columns.push(&run_row(
            record.borrow(),
            run.index,
            run.variant.as_deref(),
            run.replicate,
            &run.axes,
        ));
    }
    let frame = runs_frame_from(shape, height, |i| run_place(&plan.runs[i]), columns)
        .map_err(table_error)?;
    write_table(&path, &frame, &digest)?;
    // The runs' frame (hundreds of MB at a million runs) is not held while
    // the cells' is made.
    drop(frame);
    write_cells_table(layout, plan, &digest)?;
    Ok(path)
}

/// Where `run` stands in its plan, as `runs.parquet` says.
fn run_place(run: &PlannedRun) -> RunPlace<'_> {
    RunPlace {
        index: run.index,
        variant: run.variant.as_deref(),
        replicate: run.replicate,
        axes: &run.axes,
    }
}

/// The `runs.parquet` row of `record`, at position `index`, with its
/// variant, replicate and axis values (what the table says of a run
/// besides its record).
pub(crate) fn run_row<'a, C>(
    record: &'a RunRecord<C>,
    index: usize,
    variant: Option<&'a str>,
    replicate: Option<u32>,
    axes: &'a [Option<std::sync::Arc<serde_json::Value>>],
) -> RunRow<'a> {
    RunRow {
        run_id: &record.run_id,
        index,
        variant,
        replicate,
        axes,
        status: record.status.as_str(),
        error: record.error.as_deref(),
        diverged_at: record.diverged_at,
        metrics: record.metrics.values(),
        wall_ms: record.wall_ms,
        model_version: record.model_version,
    }
}

/// Write `cells.parquet` atomically: one row per cell of the plan that is
/// not excluded, naming its run and its own variant and replicate.
fn write_cells_table(layout: &Layout, plan: &Plan, records: &str) -> Result<(), StoreError> {
    let path = layout.cells_table();
    let names = plan.variant_names();
    let cells = plan.cell_runs();
    let rows: Vec<CellRow<'_>> = cells
        .iter()
        .map(|c| CellRow {
            cell: c.cell,
            run_index: c.run,
            variant: c.variant.map(|v| names[v as usize]),
            replicate: c.replicate,
        })
        .collect();
    let table_error = |e: polars::prelude::PolarsError| StoreError::Table {
        path: path.clone(),
        message: e.to_string(),
    };
    let frame = cells_frame(plan.has_variants(), plan.replicates().is_some(), &rows)
        .map_err(table_error)?;
    write_table(&path, &frame, records)
}

/// Write `frame` to `path` with the records digest `records`, streamed
/// (`output::provenance::write_table_file`): an encoding failure is a
/// [`StoreError::Table`], a failed write a [`StoreError::Io`] of its kind.
fn write_table(path: &Path, frame: &DataFrame, records: &str) -> Result<(), StoreError> {
    write_table_file(path, frame, Some(records)).map_err(|e| match e {
        TableFileError::Encode(e) => StoreError::Table {
            path: path.to_path_buf(),
            message: e.to_string(),
        },
        TableFileError::Io(source) => StoreError::Io {
            path: path.to_path_buf(),
            source,
        },
    })
}
