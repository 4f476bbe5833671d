//! Where a derived table came from, written into the table itself (issue
//! 21 §3): the Parquet key-value metadata of `runs.parquet`,
//! `cells.parquet`, `summary.parquet` and `comparisons.parquet` holds
//!
//! - `neurointerface.table_sha256`: the SHA-256 of the table's content
//!   ([`frame_digest`]: every column's name and every value, in order), so
//!   that an edited, re-encoded or foreign table is told apart from one
//!   this tool wrote;
//! - `neurointerface.records_sha256`: the digest of the run records it was
//!   built from ([`crate::results::records_digest`]), so that a table left
//!   behind by records that changed since is told apart from a current one.
//!
//! Reading a table back ([`read_table`]) says which of those hold
//! ([`TableTrust`]); what to do about it (rebuild from the records, or
//! refuse) is the runner's (`runner::check_tables`), which owns records.

use std::path::Path;

use polars::prelude::*;
use sha2::{Digest, Sha256};

use super::parquet::{Codec, StreamWriter, read_parquet_with_metadata};

/// The key of the content digest.
pub const TABLE_DIGEST_KEY: &str = "neurointerface.table_sha256";
/// The key of the records digest.
pub const RECORDS_DIGEST_KEY: &str = "neurointerface.records_sha256";

/// What a table read back says of itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TableTrust {
    /// Its content is what its digest says: written by this tool, unedited.
    /// `records`: the digest of the records it was built from (None: a
    /// table not built from records).
    Intact {
        /// The records digest it carries.
        records: Option<String>,
    },
    /// No content digest: written by another tool, by hand, or by a
    /// version of this one before digests.
    NoDigest,
    /// A content digest that does not match the content: edited or damaged
    /// since it was written.
    Edited,
}

impl TableTrust {
    /// Why the table cannot be trusted as it is, as a phrase (None when it
    /// is intact).
    pub fn distrust(&self) -> Option<&'static str> {
        match self {
            Self::Intact { .. } => None,
            Self::NoDigest => Some(
                "it carries no content digest (written by hand, by another tool, or by a \
                 version of neurointerface before 2026-12-18)",
            ),
            Self::Edited => Some(
                "its content does not match its digest (edited or damaged since it was written)",
            ),
        }
    }
}

/// The SHA-256 (64 hex digits) of a frame's content: its height, then per
/// column its name, a type class (float, signed or unsigned integer,
/// boolean, string, null; other types as their text) and every value
/// (null or not; floats by their bits). Two frames that read back alike
/// have the same digest, whatever the chunking or the in-memory string
/// type; any changed value, name, order or row changes it.
pub fn frame_digest(frame: &DataFrame) -> PolarsResult<String> {
    let mut hash = Buffered::new();
    hash.update(&(frame.height() as u64).to_le_bytes());
    hash.update(&(frame.width() as u64).to_le_bytes());
    for column in frame.columns() {
        let name = column.name().as_bytes();
        hash.update(&(name.len() as u64).to_le_bytes());
        hash.update(name);
        match column {
            // A column of one null (a summary statistic null in every
            // group) is hashed as its values would be, without them.
            Column::Scalar(scalar) if scalar.is_full_null() => {
                hash.update(type_class(column.dtype()));
                for _ in 0..column.len() {
                    value(&mut hash, None);
                }
            }
            _ => column_values(&mut hash, column.as_materialized_series())?,
        }
    }
    Ok(crate::results::hex_digest(&hash.finalize()))
}

/// A SHA-256 fed through a 64 KiB buffer: the digest of the bytes given,
/// as one `Sha256::update` of them would make it, with one call into the
/// hash per 64 KiB instead of three per value (a million-row summary
/// hashes 100 million values).
struct Buffered {
    hash: Sha256,
    buffer: Vec<u8>,
}

impl Buffered {
    const CAPACITY: usize = 1 << 16;

    fn new() -> Self {
        Self {
            hash: Sha256::new(),
            buffer: Vec::with_capacity(Self::CAPACITY),
        }
    }

    fn update(&mut self, bytes: &[u8]) {
        if self.buffer.len() + bytes.len() > Self::CAPACITY {
            self.hash.update(&self.buffer);
            self.buffer.clear();
            if bytes.len() > Self::CAPACITY {
                self.hash.update(bytes);
                return;
            }
        }
        self.buffer.extend_from_slice(bytes);
    }

    fn finalize(mut self) -> [u8; 32] {
        self.hash.update(&self.buffer);
        self.hash.finalize().into()
    }
}

/// One 8-byte value as [`value`] hashes it, in one update.
fn value8(hash: &mut Buffered, bytes: Option<[u8; 8]>) {
    match bytes {
        None => hash.update(&[0u8]),
        Some(bytes) => {
            let mut all = [0u8; 17];
            all[0] = 1;
            all[1..9].copy_from_slice(&8u64.to_le_bytes());
            all[9..].copy_from_slice(&bytes);
            hash.update(&all);
        }
    }
}

/// One value: a presence byte, then its bytes.
fn value(hash: &mut Buffered, bytes: Option<&[u8]>) {
    match bytes {
        None => hash.update(&[0u8]),
        Some(bytes) => {
            hash.update(&[1u8]);
            hash.update(&(bytes.len() as u64).to_le_bytes());
            hash.update(bytes);
        }
    }
}

/// The byte that names the type class of a column of `dtype` in the digest.
fn type_class(dtype: &DataType) -> &'static [u8] {
    if dtype.is_float() {
        b"f"
    } else if dtype.is_unsigned_integer() {
        b"u"
    } else if dtype.is_signed_integer() {
        b"i"
    } else if dtype.is_bool() {
        b"b"
    } else if matches!(dtype, DataType::Null) {
        b"n"
    } else {
        // Strings, and anything else as its text.
        b"s"
    }
}

fn column_values(hash: &mut Buffered, series: &Series) -> PolarsResult<()> {
    let class = type_class(series.dtype());
    hash.update(class);
    match class {
        b"f" => {
            let cast = series.cast(&DataType::Float64)?;
            for v in cast.f64()?.iter() {
                value8(hash, v.map(|v| v.to_bits().to_le_bytes()));
            }
        }
        b"u" => {
            let cast = series.cast(&DataType::UInt64)?;
            for v in cast.u64()?.iter() {
                value8(hash, v.map(u64::to_le_bytes));
            }
        }
        b"i" => {
            let cast = series.cast(&DataType::Int64)?;
            for v in cast.i64()?.iter() {
                value8(hash, v.map(i64::to_le_bytes));
            }
        }
        b"b" => {
            for v in series.bool()?.iter() {
                value(hash, v.map(|v| [u8::from(v)]).as_ref().map(|b| &b[..]));
            }
        }
        b"n" => {
            for _ in 0..series.len() {
                value(hash, None);
            }
        }
        _ => {
            let cast = series.cast(&DataType::String)?;
            for v in cast.str()?.iter() {
                value(hash, v.map(str::as_bytes));
            }
        }
    }
    Ok(())
}

/// The bytes of a Parquet file of `frame` ([`Codec::Snappy`]) that carries
/// its content digest and, when given, the digest of the records it was
/// built from.
pub fn table_bytes(frame: &DataFrame, records: Option<&str>) -> PolarsResult<Vec<u8>> {
    let mut bytes = Vec::new();
    encode_table(&mut bytes, frame, records)?;
    Ok(bytes)
}

/// Encode `frame` as Parquet ([`Codec::Snappy`]) into `out`, its footer
/// carrying its content digest ([`frame_digest`]) and, when given, the
/// records digest `records`. The digest is computed while the row groups
/// are encoded (on two threads: at a million summary rows each is about a
/// second).
fn encode_table<W: std::io::Write + Send>(
    out: W,
    frame: &DataFrame,
    records: Option<&str>,
) -> PolarsResult<()> {
    let (digest, row_groups) = rayon::join(
        || frame_digest(frame),
        || -> PolarsResult<StreamWriter<W>> {
            let mut writer = StreamWriter::new(out, frame.schema(), Codec::Snappy)?;
            writer.write(frame)?;
            Ok(writer)
        },
    );
    let writer = row_groups?;
    let mut metadata = vec![(TABLE_DIGEST_KEY.to_string(), digest?)];
    if let Some(records) = records {
        metadata.push((RECORDS_DIGEST_KEY.to_string(), records.to_string()));
    }
    writer.finish_with(&metadata).map(|_| ())
}

/// Why a table could not be written by [`write_table_file`].
#[derive(Debug, thiserror::Error)]
pub enum TableFileError {
    /// polars could not encode the frame.
    #[error("{0}")]
    Encode(#[source] PolarsError),
    /// The file could not be written (its `io::ErrorKind` kept).
    #[error("{0}")]
    Io(#[source] std::io::Error),
}

/// Size of the buffer a table is encoded through on its way to the disk.
const TABLE_BUFFER_BYTES: usize = 1 << 20;

/// Write the Parquet file [`table_bytes`] would make of `frame` at `path`,
/// atomically and replacing what is there
/// (`atomic::write_replacing_with`), encoded through a 1 MiB buffer
/// straight into the temporary file: the file's bytes are never held in
/// memory whole (a million-run table is hundreds of MB).
pub fn write_table_file(
    path: &Path,
    frame: &DataFrame,
    records: Option<&str>,
) -> Result<(), TableFileError> {
    let mut encode_error = None;
    let written = crate::atomic::write_replacing_with(path, |file| {
        let mut out = std::io::BufWriter::with_capacity(TABLE_BUFFER_BYTES, file);
        if let Err(e) = encode_table(&mut out, frame, records) {
            encode_error = Some(e);
            return Err(std::io::Error::other("the table could not be encoded"));
        }
        std::io::Write::flush(&mut out)
    });
    match (written, encode_error) {
        // A write that failed inside the encoder (a full disk, say) is an
        // I/O error still, of its own kind.
        (_, Some(PolarsError::IO { error, .. })) => Err(TableFileError::Io(std::io::Error::new(
            error.kind(),
            error.to_string(),
        ))),
        (_, Some(e)) => Err(TableFileError::Encode(e)),
        (Err(e), None) => Err(TableFileError::Io(e)),
        (Ok(()), None) => Ok(()),
    }
}

/// Read a table written by [`table_bytes`] (or any Parquet file), with
/// what its metadata says of it.
pub fn read_table(path: &Path) -> PolarsResult<(DataFrame, TableTrust)> {
    let (frame, metadata) = read_parquet_with_metadata(path)?;
    let get = |key: &str| {
        metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
    };
    let trust = match get(TABLE_DIGEST_KEY) {
        None => TableTrust::NoDigest,
        Some(stored) if stored == frame_digest(&frame)? => TableTrust::Intact {
            records: get(RECORDS_DIGEST_KEY),
        },
        Some(_) => TableTrust::Edited,
    };
    Ok((frame, trust))
}

/// What the file at `path` says of itself, [`read_table`] without the frame.
pub fn table_trust(path: &Path) -> PolarsResult<TableTrust> {
    read_table(path).map(|(_, trust)| trust)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> DataFrame {
        DataFrame::new(
            3,
            vec![
                Column::new("run_id".into(), ["a", "b", "c"]),
                Column::new("index".into(), [0u64, 1, 2]),
                Column::new("replicate".into(), [Some(0i64), None, Some(2)]),
                Column::new("ok".into(), [true, false, true]),
                Column::new("rms".into(), [Some(0.25f64), Some(f64::NAN), None]),
            ],
        )
        .unwrap()
    }

    #[test]
    fn a_table_written_to_its_file_is_the_bytes_of_table_bytes_and_replaces_the_old_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        std::fs::write(&path, b"old").unwrap();
        write_table_file(&path, &frame(), Some("abc")).unwrap();
        let expected = table_bytes(&frame(), Some("abc")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), expected);
        let (_, trust) = read_table(&path).unwrap();
        assert_eq!(
            trust,
            TableTrust::Intact {
                records: Some("abc".into())
            }
        );
        // Only the table is left in the directory: no temporary file.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_table_that_cannot_be_written_is_an_io_error_of_its_kind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-dir-parent").join("x");
        std::fs::write(dir.path().join("no-such-dir-parent"), b"a file").unwrap();
        match write_table_file(&path, &frame(), None) {
            Err(TableFileError::Io(e)) => assert_eq!(e.kind(), std::io::ErrorKind::NotADirectory),
            other => panic!("{other:?}"),
        }
    }

    fn write(dir: &Path, frame: &DataFrame, records: Option<&str>) -> std::path::PathBuf {
        let path = dir.join("t.parquet");
        std::fs::write(&path, table_bytes(frame, records).unwrap()).unwrap();
        path
    }

    #[test]
    fn a_written_table_reads_back_intact_with_its_records_digest() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(dir.path(), &frame(), Some("r1"));
        let (read, trust) = read_table(&path).unwrap();
        assert_eq!(
            trust,
            TableTrust::Intact {
                records: Some("r1".into())
            }
        );
        assert_eq!(
            frame_digest(&read).unwrap(),
            frame_digest(&frame()).unwrap()
        );
        let path = write(dir.path(), &frame(), None);
        assert_eq!(
            table_trust(&path).unwrap(),
            TableTrust::Intact { records: None }
        );
    }

    /// The digest is the documented byte stream, hashed: the value below is
    /// Python's `hashlib.sha256` over that stream built by hand (height and
    /// width as little-endian u64; per column the name's length and bytes,
    /// its type class, then per value 0, or 1, the length and the bytes;
    /// NaN as its bits 0x7ff8000000000000). Tables already written carry
    /// digests of this stream, so it must not change.
    #[test]
    fn the_digest_is_the_documented_byte_stream() {
        assert_eq!(
            frame_digest(&frame()).unwrap(),
            "0f2e72242b37ffdbc85b072c9667176cab76be499c0b95a19608eb14953ac254"
        );
    }

    #[test]
    fn a_column_of_one_null_hashes_and_writes_as_its_null_values_would() {
        let with = |column: Column| {
            let mut f = frame();
            f.with_column(column).unwrap();
            f
        };
        for dtype in [DataType::Float64, DataType::UInt32, DataType::String] {
            let scalar = with(Column::full_null("gap".into(), 3, &dtype));
            let values = with(
                Column::full_null("gap".into(), 3, &dtype)
                    .as_materialized_series()
                    .clone()
                    .into_column(),
            );
            assert!(matches!(scalar.column("gap").unwrap(), Column::Scalar(_)));
            assert!(matches!(values.column("gap").unwrap(), Column::Series(_)));
            assert_eq!(
                frame_digest(&scalar).unwrap(),
                frame_digest(&values).unwrap(),
                "{dtype}"
            );
            assert_eq!(
                table_bytes(&scalar, Some("r")).unwrap(),
                table_bytes(&values, Some("r")).unwrap(),
                "{dtype}"
            );
        }
        // And as a column built from nulls (the summary's, before).
        let built = with(Column::new("gap".into(), [None::<f64>, None, None]));
        let scalar = with(Column::full_null("gap".into(), 3, &DataType::Float64));
        assert_eq!(
            frame_digest(&scalar).unwrap(),
            frame_digest(&built).unwrap()
        );
        assert_eq!(
            table_bytes(&scalar, None).unwrap(),
            table_bytes(&built, None).unwrap()
        );
    }

    #[test]
    fn the_buffered_hash_is_the_hash_of_the_bytes_given() {
        // Pieces smaller than, filling, straddling and larger than the
        // buffer, against one plain SHA-256 of their concatenation.
        let sizes = [
            0,
            1,
            17,
            Buffered::CAPACITY - 18,
            1,
            Buffered::CAPACITY,
            3,
            70_000,
            5,
        ];
        let mut all = Vec::new();
        let mut buffered = Buffered::new();
        for (i, &n) in sizes.iter().enumerate() {
            let piece: Vec<u8> = (0..n).map(|k| (k * 31 + i * 7) as u8).collect();
            buffered.update(&piece);
            all.extend_from_slice(&piece);
        }
        let plain: [u8; 32] = Sha256::digest(&all).into();
        assert_eq!(buffered.finalize(), plain);
        assert_eq!(
            Buffered::new().finalize(),
            <[u8; 32]>::from(Sha256::digest(b""))
        );
    }

    #[test]
    fn the_digest_sees_every_value_name_and_order() {
        let base = frame_digest(&frame()).unwrap();
        let changed = |edit: &dyn Fn(&mut DataFrame)| {
            let mut f = frame();
            edit(&mut f);
            frame_digest(&f).unwrap()
        };
        let edits: [&dyn Fn(&mut DataFrame); 6] = [
            &|f| {
                f.with_column(Column::new(
                    "rms".into(),
                    [Some(0.5f64), Some(f64::NAN), None],
                ))
                .unwrap();
            },
            &|f| {
                f.with_column(Column::new("run_id".into(), ["a", "b", "d"]))
                    .unwrap();
            },
            &|f| {
                f.with_column(Column::new(
                    "replicate".into(),
                    [Some(0i64), Some(1), Some(2)],
                ))
                .unwrap();
            },
            &|f| {
                f.rename("ok", "fine".into()).unwrap();
            },
            &|f| {
                *f = f
                    .select(["index", "run_id", "replicate", "ok", "rms"])
                    .unwrap()
            },
            &|f| *f = f.slice(0, 2),
        ];
        for (i, edit) in edits.iter().enumerate() {
            assert_ne!(changed(edit), base, "edit {i} not seen");
        }
        // The same content in two chunks is the same content.
        let mut two = frame().slice(0, 1);
        two.vstack_mut(&frame().slice(1, 2)).unwrap();
        assert_eq!(frame_digest(&two).unwrap(), base);
    }

    #[test]
    fn an_edited_or_foreign_table_is_told_apart() {
        let dir = tempfile::tempdir().unwrap();
        // A table without metadata (another writer).
        let path = dir.path().join("plain.parquet");
        let mut bytes = Vec::new();
        super::super::parquet::write_frame(&frame(), &mut bytes, Codec::Snappy).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(table_trust(&path).unwrap(), TableTrust::NoDigest);
        // Another frame's bytes under this frame's digest: edited.
        let mut other = frame();
        other
            .with_column(Column::new("rms".into(), [Some(0.5f64), None, None]))
            .unwrap();
        let digest = frame_digest(&frame()).unwrap();
        let mut bytes = Vec::new();
        let mut writer = StreamWriter::new(&mut bytes, other.schema(), Codec::Snappy).unwrap();
        writer.write(&other).unwrap();
        writer
            .finish_with(&[(TABLE_DIGEST_KEY.to_string(), digest)])
            .unwrap();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(table_trust(&path).unwrap(), TableTrust::Edited);
        assert!(TableTrust::Edited.distrust().unwrap().contains("edited"));
    }
}
