//! Writing `runs.parquet` from a plan and its runs' records (the columns
//! are [`crate::output::runs_table`]'s, the path
//! [`Layout::runs_table`]).

use std::path::PathBuf;

use crate::atomic::write_bytes_replacing;
use crate::experiment::Plan;
use crate::output::cells_table::{CellRow, cells_frame};
use crate::output::provenance::table_bytes;
use crate::output::runs_table::{RunRow, TableShape, runs_frame};
use crate::results::{Layout, RunRecord, StoreError, records_digest};

/// Write `runs.parquet` atomically (see [`write_bytes_replacing`]): one
/// row per run of the plan, in run order; `records[i]` belongs to
/// `plan.runs[i]`; then `cells.parquet`, which maps each cell of the plan
/// to its run ([`write_cells_table`]). Both carry the digest of their
/// content and of `records` (`output::provenance`). The path of
/// `runs.parquet`.
pub(super) fn write_runs_table(
    layout: &Layout,
    plan: &Plan,
    records: &[RunRecord],
) -> Result<PathBuf, StoreError> {
    let path = layout.runs_table();
    let rows: Vec<RunRow<'_>> = plan
        .runs
        .iter()
        .zip(records)
        .map(|(run, record)| {
            run_row(
                record,
                run.index,
                run.variant.as_deref(),
                run.replicate,
                &run.axes,
            )
        })
        .collect();
    let shape = TableShape {
        axis_names: &plan.axis_names,
        variants: plan.has_variants(),
        replicates: plan.replicates().is_some(),
    };
    let table_error = |e: polars::prelude::PolarsError| StoreError::Table {
        path: path.clone(),
        message: e.to_string(),
    };
    let frame = runs_frame(shape, &rows).map_err(table_error)?;
    let digest = records_digest(records);
    let bytes = table_bytes(&frame, Some(&digest)).map_err(table_error)?;
    write_bytes_replacing(&path, &bytes).map_err(|source| StoreError::Io {
        path: path.clone(),
        source,
    })?;
    write_cells_table(layout, plan, &digest)?;
    Ok(path)
}

/// The `runs.parquet` row of `record`, at position `index`, with its
/// variant, replicate and axis values (what the table says of a run
/// besides its record).
pub(crate) fn run_row<'a>(
    record: &'a RunRecord,
    index: usize,
    variant: Option<&'a str>,
    replicate: Option<u32>,
    axes: &'a [Option<serde_json::Value>],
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
    let bytes = table_bytes(&frame, Some(records)).map_err(table_error)?;
    write_bytes_replacing(&path, &bytes).map_err(|source| StoreError::Io { path, source })
}
