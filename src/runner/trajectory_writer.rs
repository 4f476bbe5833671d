//! Writing a run's trajectory part file `trajectories/<run_id>.parquet`
//! (its path: [`crate::results::Layout::trajectory`]) while the run runs.

use std::fs;
use std::io;
use std::path::PathBuf;

use polars::prelude::*;

use crate::atomic::{remove_if_present, temporary_sibling};
use crate::output::parquet::{Codec, StreamWriter, trajectory_frame};
use crate::results::{TrajectoryInfo, sha256_hex};
use crate::trajectory::{Recorder, StepRow};

/// Rows buffered before a row group is written to a trajectory part file.
pub(crate) const TRAJECTORY_CHUNK_ROWS: usize = 65_536;

/// A part file written and moved into place.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct WrittenTrajectory {
    /// What was kept: the decimation and the rows.
    pub info: TrajectoryInfo,
    /// Hex SHA-256 of the file's bytes (the record's `trajectory_sha256`).
    pub sha256: String,
}

/// Why a part file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {cause}", path.display())]
pub(crate) struct TrajectoryWriteError {
    /// `trajectories/<run_id>.parquet`.
    pub path: PathBuf,
    /// What failed.
    pub cause: WriteCause,
}

/// What failed while writing a part file.
#[derive(Debug, thiserror::Error)]
pub(crate) enum WriteCause {
    /// Creating, reading back or renaming the file.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// Building or encoding the Parquet.
    #[error("{0}")]
    Parquet(#[from] PolarsError),
    /// The run recorded nothing (no `begin`, no row).
    #[error("no trajectory was written")]
    Empty,
}

/// Streams a run's rows (every n-th step) into its part file: a temporary
/// sibling written in row groups of [`TRAJECTORY_CHUNK_ROWS`], renamed into
/// place by [`TrajectoryWriter::finish`]. Errors are kept and reported by
/// `finish` (a [`Recorder`] cannot fail).
pub(crate) struct TrajectoryWriter {
    run_id: String,
    every: usize,
    path: PathBuf,
    tmp: PathBuf,
    buffer: Vec<StepRow>,
    writer: Option<StreamWriter<fs::File>>,
    rows: usize,
    error: Option<WriteCause>,
}

impl TrajectoryWriter {
    /// A writer for `path`, keeping steps with k mod `every` = 0.
    pub(crate) fn new(path: PathBuf, run_id: &str, every: usize) -> Self {
        let tmp = temporary_sibling(&path);
        Self {
            run_id: run_id.to_string(),
            every: every.max(1),
            path,
            tmp,
            buffer: Vec::new(),
            writer: None,
            rows: 0,
            error: None,
        }
    }

    fn frame(&self, rows: &[StepRow]) -> PolarsResult<DataFrame> {
        let mut frame = trajectory_frame(rows)?;
        frame.insert_column(
            0,
            Column::new("run_id".into(), vec![self.run_id.as_str(); rows.len()]),
        )?;
        Ok(frame)
    }

    fn flush(&mut self) {
        if self.error.is_some() {
            self.buffer.clear();
            return;
        }
        let result = (|| -> Result<(), WriteCause> {
            let frame = self.frame(&self.buffer)?;
            if self.writer.is_none() {
                crate::atomic::refuse_special(&self.path)?;
                let file = crate::atomic::create_new(&self.tmp)?;
                self.writer = Some(StreamWriter::new(file, frame.schema(), Codec::Zstd)?);
            }
            if frame.height() > 0
                && let Some(writer) = &mut self.writer
            {
                writer.write(&frame)?;
            }
            Ok(())
        })();
        if let Err(e) = result {
            self.error = Some(e);
        }
        self.rows += self.buffer.len();
        self.buffer.clear();
    }

    /// Write what is left and move the file into place; the rows written
    /// and the hex SHA-256 of the file's bytes.
    pub(crate) fn finish(mut self) -> Result<WrittenTrajectory, TrajectoryWriteError> {
        self.flush();
        let result = match (self.error.take(), self.writer.take()) {
            (Some(e), _) => Err(e),
            (None, Some(writer)) => writer.finish().map_err(WriteCause::from).and_then(|_| {
                // See `write_bytes_replacing` for why the old file goes first.
                // The checksum is of the bytes as they reached the file.
                let hash = sha256_hex(&fs::read(&self.tmp)?);
                crate::atomic::refuse_special(&self.path)?;
                remove_if_present(&self.path)?;
                fs::rename(&self.tmp, &self.path)?;
                Ok(hash)
            }),
            (None, None) => Err(WriteCause::Empty),
        };
        match result {
            Ok(sha256) => Ok(WrittenTrajectory {
                info: TrajectoryInfo {
                    every: self.every,
                    rows: self.rows,
                },
                sha256,
            }),
            Err(cause) => {
                let _ = fs::remove_file(&self.tmp);
                Err(TrajectoryWriteError {
                    path: self.path.clone(),
                    cause,
                })
            }
        }
    }
}

impl Drop for TrajectoryWriter {
    fn drop(&mut self) {
        // A writer dropped without `finish` (a panicking run) leaves no temporary behind.
        if self.writer.is_some() {
            self.writer = None;
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

impl Recorder for TrajectoryWriter {
    fn begin(&mut self, steps: usize) {
        self.buffer
            .reserve(steps.div_ceil(self.every).min(TRAJECTORY_CHUNK_ROWS));
    }

    #[inline]
    fn record(&mut self, row: &StepRow) {
        if row.k.is_multiple_of(self.every) {
            self.buffer.push(*row);
            if self.buffer.len() >= TRAJECTORY_CHUNK_ROWS {
                self.flush();
            }
        }
    }
}
