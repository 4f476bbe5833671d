//! Trajectories as polars DataFrames and Parquet files.

use std::io;
use std::path::Path;

use polars::prelude::*;

use crate::atomic::write_atomically;
use crate::trajectory::StepRow;

/// The rows as a DataFrame: `k` (u64), then every column of
/// [`StepRow::COLUMNS`] (f64), in that order.
pub fn trajectory_frame(rows: &[StepRow]) -> PolarsResult<DataFrame> {
    let mut columns = Vec::with_capacity(1 + StepRow::COLUMNS.len());
    columns.push(Column::new(
        "k".into(),
        rows.iter().map(|r| r.k as u64).collect::<Vec<_>>(),
    ));
    for column in &StepRow::COLUMNS {
        let values: Vec<f64> = rows.iter().map(column.get).collect();
        columns.push(Column::new(column.name.into(), values));
    }
    DataFrame::new(rows.len(), columns)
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
        assert_eq!(back.width(), 1 + StepRow::COLUMNS.len());
        let names: Vec<&str> = back.get_column_names().iter().map(|n| n.as_str()).collect();
        let expected: Vec<&str> = std::iter::once("k")
            .chain(StepRow::COLUMNS.iter().map(|c| c.name))
            .collect();
        assert_eq!(names, expected);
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
