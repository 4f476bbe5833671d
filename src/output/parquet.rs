//! Trajectories as polars DataFrames and Parquet files.

use std::io;
use std::path::Path;

use polars::prelude::*;

use super::atomic::write_atomically;
use crate::trajectory::StepRow;

/// The rows as a DataFrame: `k` (u64) and every column of
/// [`StepRow::FLOAT_COLUMNS`] (f64).
pub fn trajectory_frame(rows: &[StepRow]) -> PolarsResult<DataFrame> {
    let mut columns: Vec<Vec<f64>> = (0..StepRow::FLOAT_COLUMNS.len())
        .map(|_| Vec::with_capacity(rows.len()))
        .collect();
    for row in rows {
        for (column, value) in columns.iter_mut().zip(row.values()) {
            column.push(value);
        }
    }
    let mut frame_columns = Vec::with_capacity(columns.len() + 1);
    frame_columns.push(Column::new(
        "k".into(),
        rows.iter().map(|r| r.k as u64).collect::<Vec<_>>(),
    ));
    for (name, values) in StepRow::FLOAT_COLUMNS.iter().zip(columns) {
        frame_columns.push(Column::new((*name).into(), values));
    }
    DataFrame::new(rows.len(), frame_columns)
}

/// Write a DataFrame to a Parquet file atomically.
pub fn write_parquet(frame: &mut DataFrame, path: &Path) -> io::Result<()> {
    write_atomically(path, |file| {
        ParquetWriter::new(file)
            .finish(frame)
            .map(|_| ())
            .map_err(io::Error::other)
    })
}

/// Read a whole Parquet file.
pub fn read_parquet(path: &Path) -> PolarsResult<DataFrame> {
    let file = std::fs::File::open(path)?;
    ParquetReader::new(file).finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_round_trips_through_parquet() {
        let rows: Vec<StepRow> = (0..5)
            .map(|k| StepRow {
                k,
                t: k as f64 * 0.02,
                x: 1.0 + k as f64,
                tau_fz_l: -0.5,
                ..StepRow::default()
            })
            .collect();
        let mut frame = trajectory_frame(&rows).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write_parquet(&mut frame, &path).unwrap();
        let back = read_parquet(&path).unwrap();
        assert_eq!(back.height(), 5);
        assert_eq!(back.width(), 1 + StepRow::FLOAT_COLUMNS.len());
        let x: Vec<f64> = back
            .column("x")
            .unwrap()
            .f64()
            .unwrap()
            .into_no_null_iter()
            .collect();
        assert_eq!(x, [1.0, 2.0, 3.0, 4.0, 5.0]);
        let fz = back.column("tau_fz_l").unwrap().f64().unwrap().get(4);
        assert_eq!(fz, Some(-0.5));
    }
}
