//! The `cells.parquet` table of an experiment: one row per cell of the
//! plan that is not excluded, in cell order, naming the run that serves it
//! (a row of `runs.parquet`) and the cell's own variant and replicate. Runs
//! merged as duplicates serve several cells; the analysis expands the runs
//! to their cells ([`cells_frame_of`]) so that pairing by replicate, and
//! every declared variant, survive the dedupe (issue 20 §4).
//!
//! Written by the runner from plain [`CellRow`]s (this module imports
//! neither the experiment nor the runner).

use polars::prelude::*;

use super::runs_table::{REPLICATE, RUN_INDEX, VARIANT};

/// Column: the cell's position in the grid's product (0-based).
pub(crate) const CELL: &str = "cell";

/// One cell as a row of `cells.parquet`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellRow<'a> {
    /// The cell's position in the product (0-based).
    pub(crate) cell: usize,
    /// The run that serves it (its `run_index`).
    pub(crate) run_index: usize,
    /// The cell's variant, with variants.
    pub(crate) variant: Option<&'a str>,
    /// The cell's replicate, with replicates.
    pub(crate) replicate: Option<u32>,
}

/// The `cells.parquet` table: `cell`, `run_index` (UInt64), then `variant`
/// (String) with variants and `replicate` (Int64) with replicates, as in
/// `runs.parquet`.
pub(crate) fn cells_frame(
    variants: bool,
    replicates: bool,
    rows: &[CellRow<'_>],
) -> PolarsResult<DataFrame> {
    let mut columns = vec![
        Column::new(
            CELL.into(),
            rows.iter().map(|r| r.cell as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            RUN_INDEX.into(),
            rows.iter().map(|r| r.run_index as u64).collect::<Vec<_>>(),
        ),
    ];
    if variants {
        columns.push(Column::new(
            VARIANT.into(),
            rows.iter().map(|r| r.variant).collect::<Vec<_>>(),
        ));
    }
    if replicates {
        columns.push(Column::new(
            REPLICATE.into(),
            rows.iter()
                .map(|r| r.replicate.map(i64::from))
                .collect::<Vec<_>>(),
        ));
    }
    DataFrame::new(rows.len(), columns)
}

/// The runs of `runs` (a `runs.parquet` frame) expanded to the cells of
/// `cells` (a `cells.parquet` frame): one row per cell, in cell order, the
/// row of the run that serves it with the cell's own `variant` and
/// `replicate`. Cells with the same variant, replicate and run (they differ
/// only in an axis that does not apply to the run, e.g. a Jacobian reading
/// of a variant without the fuzzy term) are one row: one observation.
/// Same columns as `runs`. An error names a `run_index` of the cells that
/// no run has, or a missing column.
pub(crate) fn cells_frame_of(runs: &DataFrame, cells: &DataFrame) -> PolarsResult<DataFrame> {
    let run_index: Vec<Option<u64>> = runs
        .column(RUN_INDEX)?
        .cast(&DataType::UInt64)?
        .u64()?
        .iter()
        .collect();
    let wanted = cells.column(RUN_INDEX)?.cast(&DataType::UInt64)?;
    // The cells' own variant and replicate, where runs.parquet has them.
    let own_column = |name: &str| -> PolarsResult<Option<Column>> {
        if runs.column(name).is_err() {
            return Ok(None);
        }
        let own = cells.column(name).map_err(|_| {
            polars_err!(ColumnNotFound: "cells.parquet has no `{name}` column, runs.parquet has")
        })?;
        Ok(Some(own.cast(runs.column(name)?.dtype())?))
    };
    let (variant, replicate) = (own_column(VARIANT)?, own_column(REPLICATE)?);
    // A plan without duplicates (every grid without a merged run): runs
    // 0, 1, … in their rows, cell i served by run i, so the expansion is
    // `runs` itself with the cells' own labels, its columns shared, not
    // copied (at a million runs, 0.3 GB, and no hash map or set built).
    let one_to_one = wanted.len() == run_index.len()
        && wanted
            .u64()?
            .iter()
            .zip(&run_index)
            .enumerate()
            .all(|(i, (w, r))| w == Some(i as u64) && *r == Some(i as u64));
    if one_to_one {
        let mut expanded = runs.clone();
        for (name, own) in [(VARIANT, variant), (REPLICATE, replicate)] {
            if let Some(own) = own {
                expanded.with_column(own.with_name(name.into()))?;
            }
        }
        return Ok(expanded);
    }
    let mut row_of = std::collections::HashMap::with_capacity(run_index.len());
    for (row, index) in run_index.iter().enumerate() {
        if let Some(index) = index {
            row_of.insert(*index, row as IdxSize);
        }
    }
    let text_of = |c: &Option<Column>, i: usize| -> PolarsResult<String> {
        Ok(match c {
            Some(c) => c.get(i)?.to_string(),
            None => String::new(),
        })
    };
    let mut rows = Vec::with_capacity(cells.height());
    let mut kept = Vec::with_capacity(cells.height());
    let mut seen = std::collections::HashSet::with_capacity(cells.height());
    for (i, index) in wanted.u64()?.iter().enumerate() {
        let row = index.and_then(|x| row_of.get(&x)).ok_or_else(|| {
            polars_err!(ComputeError:
                "cell row {i}: run_index {} is not a run of runs.parquet \
                 (the two tables are from different runs of the experiment)",
                index.map_or_else(|| "null".to_string(), |x| x.to_string()))
        })?;
        // Cells of one variant and replicate that one run serves (they
        // differ only in an axis that does not apply to it) are one
        // observation, not several.
        if seen.insert((text_of(&variant, i)?, text_of(&replicate, i)?, *row)) {
            rows.push(*row);
            kept.push(i as IdxSize);
        }
    }
    let indices = IdxCa::from_vec("rows".into(), rows);
    let kept = IdxCa::from_vec("cells".into(), kept);
    let mut expanded = runs.take(&indices)?;
    for (name, own) in [(VARIANT, variant), (REPLICATE, replicate)] {
        if let Some(own) = own {
            let own = own.take(&kept)?;
            expanded.with_column(own.with_name(name.into()))?;
        }
    }
    Ok(expanded)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_merged_run_serves_each_of_its_cells_under_the_cells_own_labels() {
        let runs = DataFrame::new(
            2,
            vec![
                Column::new(RUN_INDEX.into(), [0u64, 1]),
                Column::new(VARIANT.into(), ["a", "fuzzy"]),
                Column::new(REPLICATE.into(), [0i64, 1]),
                Column::new("m".into(), [1.5f64, 2.5]),
            ],
        )
        .unwrap();
        let rows = [
            CellRow {
                cell: 0,
                run_index: 0,
                variant: Some("a"),
                replicate: Some(0),
            },
            CellRow {
                cell: 1,
                run_index: 0,
                variant: Some("a"),
                replicate: Some(1),
            },
            CellRow {
                cell: 2,
                run_index: 0,
                variant: Some("b"),
                replicate: Some(0),
            },
            CellRow {
                cell: 3,
                run_index: 1,
                variant: Some("fuzzy"),
                replicate: Some(1),
            },
        ];
        let cells = cells_frame(true, true, &rows).unwrap();
        let out = cells_frame_of(&runs, &cells).unwrap();
        assert_eq!(out.get_column_names(), runs.get_column_names());
        let text = |c: &str| -> Vec<Option<String>> {
            out.column(c)
                .unwrap()
                .str()
                .unwrap()
                .iter()
                .map(|v| v.map(String::from))
                .collect()
        };
        assert_eq!(
            text(VARIANT),
            [Some("a"), Some("a"), Some("b"), Some("fuzzy")].map(|v| v.map(String::from))
        );
        let reps: Vec<Option<i64>> = out
            .column(REPLICATE)
            .unwrap()
            .i64()
            .unwrap()
            .iter()
            .collect();
        assert_eq!(reps, [Some(0), Some(1), Some(0), Some(1)]);
        let m: Vec<Option<f64>> = out.column("m").unwrap().f64().unwrap().iter().collect();
        assert_eq!(m, [Some(1.5), Some(1.5), Some(1.5), Some(2.5)]);
    }

    #[test]
    fn cells_one_run_serves_for_one_variant_and_replicate_are_one_row() {
        let runs = DataFrame::new(
            1,
            vec![
                Column::new(RUN_INDEX.into(), [0u64]),
                Column::new(VARIANT.into(), ["ref"]),
                Column::new(REPLICATE.into(), [0i64]),
            ],
        )
        .unwrap();
        // Three readings × two replicates of a reference without the term.
        let rows: Vec<CellRow<'_>> = (0..6)
            .map(|c| CellRow {
                cell: c,
                run_index: 0,
                variant: Some("ref"),
                replicate: Some((c % 2) as u32),
            })
            .collect();
        let out = cells_frame_of(&runs, &cells_frame(true, true, &rows).unwrap()).unwrap();
        let reps: Vec<Option<i64>> = out
            .column(REPLICATE)
            .unwrap()
            .i64()
            .unwrap()
            .iter()
            .collect();
        assert_eq!(reps, [Some(0), Some(1)]);
    }

    #[test]
    fn cells_served_one_by_one_give_the_runs_with_the_cells_own_labels() {
        let runs = DataFrame::new(
            3,
            vec![
                Column::new(RUN_INDEX.into(), [0u64, 1, 2]),
                Column::new(VARIANT.into(), ["a", "b", "c"]),
                Column::new("m".into(), [1.5f64, 2.5, 3.5]),
            ],
        )
        .unwrap();
        let rows: Vec<CellRow<'_>> = ["x", "b", "c"]
            .iter()
            .enumerate()
            .map(|(c, v)| CellRow {
                cell: c,
                run_index: c,
                variant: Some(v),
                replicate: None,
            })
            .collect();
        let out = cells_frame_of(&runs, &cells_frame(true, false, &rows).unwrap()).unwrap();
        assert_eq!(out.get_column_names(), runs.get_column_names());
        let variants: Vec<Option<&str>> =
            out.column(VARIANT).unwrap().str().unwrap().iter().collect();
        assert_eq!(variants, [Some("x"), Some("b"), Some("c")]);
        let m: Vec<Option<f64>> = out.column("m").unwrap().f64().unwrap().iter().collect();
        assert_eq!(m, [Some(1.5), Some(2.5), Some(3.5)]);
        // Out of order, the same cells take the general path to the same rows.
        let shuffled = runs
            .take(&IdxCa::from_vec("r".into(), vec![2, 0, 1]))
            .unwrap();
        let again = cells_frame_of(&shuffled, &cells_frame(true, false, &rows).unwrap()).unwrap();
        let m: Vec<Option<f64>> = again.column("m").unwrap().f64().unwrap().iter().collect();
        assert_eq!(m, [Some(1.5), Some(2.5), Some(3.5)]);
    }

    #[test]
    fn a_cell_naming_a_run_that_is_not_there_is_an_error() {
        let runs = DataFrame::new(1, vec![Column::new(RUN_INDEX.into(), [0u64])]).unwrap();
        let rows = [CellRow {
            cell: 0,
            run_index: 3,
            variant: None,
            replicate: None,
        }];
        let cells = cells_frame(false, false, &rows).unwrap();
        let e = cells_frame_of(&runs, &cells).unwrap_err().to_string();
        assert!(e.contains("run_index 3 is not a run"), "{e}");
    }
}
