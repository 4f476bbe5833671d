//! Trajectories as polars DataFrames and Parquet files, and the one
//! Parquet writer every table goes through ([`write_frame`],
//! [`StreamWriter`]).
//!
//! Polars' own `ParquetWriter` declares strings with the Arrow type
//! `string_view` (its in-memory type), which pyarrow cannot sort. The writer
//! here converts each batch at the oldest compat level, so that strings are
//! declared `large_string` (`LargeUtf8`) in the file's `ARROW:schema`, which
//! pyarrow, pandas, DuckDB and polars all read, sort and filter.

use std::io::{self, Write};
use std::path::Path;

use polars::prelude::*;
use polars_parquet::write::{
    CompressionOptions, FileWriter, KeyValue, RowGroupIterator, Version, WriteOptions,
    get_dtype_encoding, schema_to_metadata_key,
};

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
        let values: Vec<f64> = rows.iter().map(|r| column.value(r)).collect();
        columns.push(Column::new(column.name.into(), values));
    }
    DataFrame::new(rows.len(), columns)
}

/// Rows per row group of [`write_frame`] (polars' default).
const ROW_GROUP_ROWS: usize = 512 * 512;

/// How a file's pages are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    /// zstd (its default level): the per-step trajectories, where the bytes
    /// matter.
    Zstd,
    /// Snappy, Parquet's most widely read codec: the small tables (`runs`,
    /// `summary`, `comparisons`), a hundred-odd column chunks written once
    /// per command, where zstd's new compression context per page (which
    /// asks the CPU its features each time, slow in a VM) cost more than the
    /// bytes it saved: snappy files are 5–18 % bigger, and a 1,000-run `run`
    /// about 3 % faster.
    Snappy,
}

/// A Parquet writer with every column converted at the oldest compat level
/// (strings `large_string`), compressed with a [`Codec`], with column
/// statistics. Write frames of one schema with [`StreamWriter::write`],
/// then [`StreamWriter::finish`] once.
pub struct StreamWriter<W: Write> {
    writer: FileWriter<W>,
    options: WriteOptions,
    encodings: Vec<Vec<polars_parquet::write::Encoding>>,
}

impl<W: Write> StreamWriter<W> {
    /// A writer for frames with this schema, compressed with `codec`.
    pub fn new(out: W, schema: &Schema, codec: Codec) -> PolarsResult<Self> {
        let arrow = schema.to_arrow(CompatLevel::oldest());
        let compression = match codec {
            Codec::Zstd => ParquetCompression::Zstd(None),
            Codec::Snappy => ParquetCompression::Snappy,
        };
        let options = WriteOptions {
            statistics: StatisticsOptions::default(),
            compression: CompressionOptions::from(compression),
            version: Version::V1,
            data_page_size: None,
        };
        let encodings = arrow
            .iter_values()
            .map(|f| get_dtype_encoding(&f.dtype))
            .collect();
        let writer = FileWriter::try_new(out, arrow, options)?;
        Ok(Self {
            writer,
            options,
            encodings,
        })
    }

    /// Append a frame (its schema must be the one given to `new`) as row
    /// groups of at most 512 × 512 = 262,144 rows (`ROW_GROUP_ROWS`).
    pub fn write(&mut self, frame: &DataFrame) -> PolarsResult<()> {
        if frame.height() == 0 {
            return Ok(());
        }
        let mut frame = frame.clone();
        frame.rechunk_mut();
        let schema = self.writer.schema().clone();
        let mut offset = 0;
        while offset < frame.height() {
            let len = ROW_GROUP_ROWS.min(frame.height() - offset);
            let part = frame.slice(offset as i64, len);
            let batches = part.iter_chunks(CompatLevel::oldest(), false).map(Ok);
            let groups = RowGroupIterator::try_new(
                batches,
                &schema,
                self.options,
                self.encodings.clone().into(),
            )?;
            for group in groups {
                self.writer.write(len as u64, group?)?;
            }
            offset += len;
        }
        Ok(())
    }

    /// Write the footer (with the `ARROW:schema` key); the total file size.
    pub fn finish(self) -> PolarsResult<u64> {
        self.finish_with(&[])
    }

    /// [`finish`](Self::finish), with `metadata` as key-value pairs of the
    /// footer after the `ARROW:schema` key (read back by
    /// [`read_parquet_with_metadata`]).
    pub fn finish_with(mut self, metadata: &[(String, String)]) -> PolarsResult<u64> {
        let mut pairs = vec![schema_to_metadata_key(self.writer.schema())];
        pairs.extend(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), Some(v.clone()))),
        );
        self.writer.end(Some(pairs))
    }
}

/// Write a whole frame as one Parquet file into `out`, compressed with
/// `codec`: the writer every table uses (runs, summaries with
/// [`Codec::Snappy`]; trajectories with [`Codec::Zstd`]).
pub fn write_frame<W: Write>(frame: &DataFrame, out: W, codec: Codec) -> PolarsResult<u64> {
    let mut writer = StreamWriter::new(out, frame.schema(), codec)?;
    writer.write(frame)?;
    writer.finish()
}

/// Write a trajectory frame to a Parquet file atomically ([`Codec::Zstd`]).
pub fn write_parquet(frame: &mut DataFrame, path: &Path) -> io::Result<()> {
    write_atomically(path, |file| {
        write_frame(frame, file, Codec::Zstd)
            .map(|_| ())
            .map_err(io::Error::other)
    })
}

/// Read a whole Parquet file.
pub fn read_parquet(path: &Path) -> PolarsResult<DataFrame> {
    let file = crate::atomic::open_regular(path)?;
    ParquetReader::new(file).finish()
}

/// Read a whole Parquet file and the key-value pairs of its footer (but
/// `ARROW:schema`), in the order written.
pub fn read_parquet_with_metadata(path: &Path) -> PolarsResult<(DataFrame, Vec<(String, String)>)> {
    let file = crate::atomic::open_regular(path)?;
    let mut reader = ParquetReader::new(file);
    let metadata = reader
        .get_metadata()?
        .key_value_metadata()
        .iter()
        .flatten()
        .filter(|kv| kv.key != "ARROW:schema")
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect();
    Ok((reader.finish()?, metadata))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The column types of an `ARROW:schema` value as written (base64 of an
    /// IPC schema message, with or without the continuation marker), decoded
    /// without polars' reading conversion (which turns every string type
    /// into a view).
    fn declared_dtypes(encoded: &str) -> Vec<ArrowDataType> {
        use base64::Engine as _;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(encoded)
            .unwrap();
        let message = if bytes[0..4] == [255u8; 4] {
            &bytes[8..]
        } else {
            &bytes[..]
        };
        let (schema, _, _) = polars_arrow::io::ipc::read::deserialize_schema(message).unwrap();
        schema.iter_values().map(|f| f.dtype.clone()).collect()
    }

    #[test]
    fn strings_are_declared_large_string_in_the_file() {
        let frame = DataFrame::new(
            2,
            vec![
                Column::new("run_id".into(), ["b", "a"]),
                Column::new("x".into(), [1.5f64, 2.5]),
            ],
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write_parquet(&mut frame.clone(), &path).unwrap();
        // The footer really carries the Arrow schema, and it says LargeUtf8.
        let mut file = std::fs::File::open(&path).unwrap();
        let metadata = polars_parquet::read::read_metadata(&mut file).unwrap();
        let keys: Vec<String> = metadata
            .key_value_metadata()
            .iter()
            .flatten()
            .map(|kv| kv.key.clone())
            .collect();
        assert!(keys.iter().any(|k| k == "ARROW:schema"), "{keys:?}");
        let encoded = metadata
            .key_value_metadata()
            .iter()
            .flatten()
            .find(|kv| kv.key == "ARROW:schema")
            .and_then(|kv| kv.value.clone())
            .unwrap();
        let dtypes = declared_dtypes(&encoded);
        assert_eq!(dtypes, [ArrowDataType::LargeUtf8, ArrowDataType::Float64]);
        // And polars still reads it back unchanged.
        assert!(read_parquet(&path).unwrap().equals(&frame));
    }

    #[test]
    fn long_frames_are_split_into_row_groups() {
        let n = ROW_GROUP_ROWS + 10;
        let frame = DataFrame::new(
            n,
            vec![Column::new("k".into(), (0..n as u64).collect::<Vec<_>>())],
        )
        .unwrap();
        let mut bytes = Vec::new();
        write_frame(&frame, &mut bytes, Codec::Snappy).unwrap();
        let metadata =
            polars_parquet::read::read_metadata(&mut std::io::Cursor::new(&bytes)).unwrap();
        assert_eq!(metadata.row_groups.len(), 2);
        assert_eq!(metadata.num_rows, n);
    }

    #[test]
    fn trajectory_round_trips_through_parquet() {
        let rows: Vec<StepRow> = (0..5)
            .map(|k| {
                let mut row = StepRow {
                    k,
                    t: k as f64 * 0.02,
                    x: 1.0 + k as f64,
                    ..StepRow::default()
                };
                row.terms[2][1] = -0.5; // tau_fz_l
                row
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

    /// The codec asked for is the one the file declares for every column.
    #[test]
    fn each_codec_is_the_one_the_file_declares() {
        use polars_parquet::parquet::compression::Compression;
        let frame = DataFrame::new(
            3,
            vec![
                Column::new("run_id".into(), ["c", "b", "a"]),
                Column::new("x".into(), [1.5f64, 2.5, 3.5]),
            ],
        )
        .unwrap();
        for (codec, declared) in [
            (Codec::Snappy, Compression::Snappy),
            (Codec::Zstd, Compression::Zstd),
        ] {
            let mut bytes = Vec::new();
            write_frame(&frame, &mut bytes, codec).unwrap();
            let metadata =
                polars_parquet::read::read_metadata(&mut std::io::Cursor::new(&bytes)).unwrap();
            let codecs: Vec<Compression> = metadata.row_groups[0]
                .parquet_columns()
                .iter()
                .map(|c| c.compression())
                .collect();
            assert_eq!(codecs, [declared, declared], "{codec:?}");
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("t.parquet");
            std::fs::write(&path, &bytes).unwrap();
            assert!(read_parquet(&path).unwrap().equals(&frame), "{codec:?}");
        }
    }
}
