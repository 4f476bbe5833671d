//! Results on disk, under `DIR/<name>/`:
//!
//! - `runs/<run_id>.json`: one run record per finished run, written
//!   atomically the moment the run ends (so a killed batch loses only the
//!   runs in flight, and the next batch skips the rest);
//! - `trajectories/<run_id>.parquet`: one part file per run (the per-step
//!   rows plus `run_id`), streamed in row groups so memory stays bounded;
//! - `runs.parquet`: the table of the plan's runs, written at the end;
//! - `experiment.yaml`: the experiment as resolved.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use polars::prelude::*;

use super::record::{RunRecord, TrajectoryInfo};
use super::table::runs_frame;
use crate::atomic::{remove_if_present, temporary_sibling, write_bytes_replacing};
use crate::experiment::Plan;
use crate::output::parquet::trajectory_frame;
use crate::trajectory::{Recorder, StepRow};

/// Rows buffered before a row group is written to a trajectory part file.
pub(crate) const TRAJECTORY_CHUNK_ROWS: usize = 65_536;

/// Why results could not be stored.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A file or directory could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A table could not be built or encoded.
    #[error("cannot build the table {}: {message}", path.display())]
    Table {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// A run's record could not be encoded as JSON.
    #[error("cannot encode the record {}: {message}", path.display())]
    Encode {
        /// The record's file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// The results directory of one experiment.
#[derive(Debug, Clone)]
pub(crate) struct Store {
    dir: PathBuf,
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl Store {
    /// Open (creating) `dir` with its `runs/` and `trajectories/` folders.
    pub(crate) fn open(dir: &Path) -> Result<Self, StoreError> {
        for sub in ["runs", "trajectories"] {
            let path = dir.join(sub);
            fs::create_dir_all(&path).map_err(io_error(&path))?;
        }
        let store = Self {
            dir: dir.to_path_buf(),
        };
        store.remove_stale_temporaries();
        Ok(store)
    }

    /// Remove temporary files left by a process that was killed mid-write
    /// (`.<name>.tmp.<pid>.<n>` whose pid is no longer running), so that a
    /// killed batch's partial trajectory does not linger. Temporaries of a
    /// live process (another batch on the same directory) are left alone;
    /// where liveness cannot be told (no `/proc`), nothing is removed.
    fn remove_stale_temporaries(&self) {
        if !Path::new("/proc/self").exists() {
            return;
        }
        for sub in ["runs", "trajectories"] {
            let Ok(entries) = fs::read_dir(self.dir.join(sub)) else {
                continue;
            };
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let Some(rest) = name.strip_prefix('.').and_then(|n| n.split_once(".tmp.")) else {
                    continue;
                };
                let pid = rest.1.split('.').next().and_then(|p| p.parse::<u32>().ok());
                if let Some(pid) = pid
                    && !Path::new(&format!("/proc/{pid}")).exists()
                {
                    let _ = fs::remove_file(entry.path());
                }
            }
        }
    }

    /// The experiment's directory.
    pub(crate) fn dir(&self) -> &Path {
        &self.dir
    }

    /// `runs/<id>.json`.
    pub(crate) fn record_path(&self, id: &str) -> PathBuf {
        self.dir.join("runs").join(format!("{id}.json"))
    }

    /// `trajectories/<id>.parquet`.
    pub(crate) fn trajectory_path(&self, id: &str) -> PathBuf {
        self.dir.join("trajectories").join(format!("{id}.parquet"))
    }

    /// `runs.parquet`.
    pub(crate) fn table_path(&self) -> PathBuf {
        self.dir.join("runs.parquet")
    }

    /// The stored record of a run, if there is a readable one.
    pub(crate) fn load(&self, id: &str) -> Option<RunRecord> {
        let text = fs::read(self.record_path(id)).ok()?;
        let record: RunRecord = serde_json::from_slice(&text).ok()?;
        (record.run_id == id).then_some(record)
    }

    /// Store a record atomically (see [`write_bytes_replacing`]).
    pub(crate) fn save(&self, record: &RunRecord) -> Result<(), StoreError> {
        let path = self.record_path(&record.run_id);
        let bytes = serde_json::to_vec(record).map_err(|e| StoreError::Encode {
            path: path.clone(),
            message: e.to_string(),
        })?;
        write_bytes_replacing(&path, &bytes).map_err(io_error(&path))
    }

    /// Write `experiment.yaml` atomically (see [`write_bytes_replacing`]).
    pub(crate) fn write_experiment(&self, text: &str) -> Result<PathBuf, StoreError> {
        let path = self.dir.join("experiment.yaml");
        write_bytes_replacing(&path, text.as_bytes()).map_err(io_error(&path))?;
        Ok(path)
    }

    /// Write `runs.parquet` atomically (see [`write_bytes_replacing`]): one
    /// row per run of the plan, in run order;
    /// `records[i]` belongs to `plan.runs[i]`.
    pub(crate) fn write_table(
        &self,
        plan: &Plan,
        records: &[RunRecord],
    ) -> Result<PathBuf, StoreError> {
        let path = self.table_path();
        let mut frame = runs_frame(plan, records).map_err(|e| StoreError::Table {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let mut bytes = Vec::new();
        ParquetWriter::new(&mut bytes)
            .finish(&mut frame)
            .map_err(|e| StoreError::Table {
                path: path.clone(),
                message: e.to_string(),
            })?;
        write_bytes_replacing(&path, &bytes).map_err(io_error(&path))?;
        Ok(path)
    }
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
    writer: Option<BatchedWriter<fs::File>>,
    rows: usize,
    error: Option<String>,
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
        let result = (|| -> Result<(), String> {
            let frame = self.frame(&self.buffer).map_err(|e| e.to_string())?;
            if self.writer.is_none() {
                let file = fs::File::create(&self.tmp)
                    .map_err(|e| format!("cannot create {}: {e}", self.tmp.display()))?;
                let writer = ParquetWriter::new(file)
                    .set_parallel(false)
                    .batched(frame.schema())
                    .map_err(|e| e.to_string())?;
                self.writer = Some(writer);
            }
            if frame.height() > 0
                && let Some(writer) = &mut self.writer
            {
                writer.write_batch(&frame).map_err(|e| e.to_string())?;
            }
            Ok(())
        })();
        if let Err(e) = result {
            self.error = Some(e);
        }
        self.rows += self.buffer.len();
        self.buffer.clear();
    }

    /// Write what is left and move the file into place; the rows written.
    pub(crate) fn finish(mut self) -> Result<TrajectoryInfo, String> {
        self.flush();
        let result = match (self.error.take(), self.writer.take()) {
            (Some(e), _) => Err(e),
            (None, Some(writer)) => writer.finish().map_err(|e| e.to_string()).and_then(|_| {
                // See `write_bytes_replacing` for why the old file goes first.
                remove_if_present(&self.path)
                    .and_then(|()| fs::rename(&self.tmp, &self.path))
                    .map_err(|e| e.to_string())
            }),
            (None, None) => Err("no trajectory was written".into()),
        };
        match result {
            Ok(()) => Ok(TrajectoryInfo {
                every: self.every,
                rows: self.rows,
            }),
            Err(e) => {
                let _ = fs::remove_file(&self.tmp);
                Err(format!("cannot write {}: {e}", self.path.display()))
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
