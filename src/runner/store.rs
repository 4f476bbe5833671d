//! Results on disk, under `DIR/<name>/`:
//!
//! - `runs/<run_id>.json`: one [`RunRecord`] per finished run, written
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
use serde::{Deserialize, Serialize};

use crate::config::RunConfig;
use crate::experiment::Plan;
use crate::metrics::Metrics;
use crate::output::atomic::{remove_if_present, temporary_sibling, write_bytes_replacing};
use crate::output::parquet::trajectory_frame;
use crate::sim::RunStatus;
use crate::trajectory::{Recorder, StepRow};

/// Rows buffered before a row group is written to a trajectory part file.
pub const TRAJECTORY_CHUNK_ROWS: usize = 65_536;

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
}

/// What was stored of a run's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrajectoryInfo {
    /// Decimation: every n-th step was kept.
    pub every: usize,
    /// Rows in the part file.
    pub rows: usize,
}

/// The stored result of one run (`runs/<run_id>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Stable identity (hash of the resolved configuration and the model version).
    pub run_id: String,
    /// [`crate::MODEL_VERSION`] of the simulation that produced it.
    pub model_version: u32,
    /// `ok`, `diverged` or `failed`.
    pub status: RunStatus,
    /// Why the run failed (panic or error message).
    pub error: Option<String>,
    /// t_k of divergence, in s.
    pub diverged_at: Option<f64>,
    /// Steps simulated.
    pub steps: usize,
    /// SPEC §12 metrics (null where they do not apply).
    pub metrics: Metrics,
    /// Wall time of the whole run, trajectory writing included, in ms.
    pub wall_ms: f64,
    /// Wall time inside the simulation itself, in ms.
    pub sim_ms: f64,
    /// The trajectory part file, when one was written.
    pub trajectory: Option<TrajectoryInfo>,
    /// The resolved configuration that was run.
    pub config: RunConfig,
}

/// The results directory of one experiment.
#[derive(Debug, Clone)]
pub struct Store {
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
    pub fn open(dir: &Path) -> Result<Self, StoreError> {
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
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `runs/<id>.json`.
    pub fn record_path(&self, id: &str) -> PathBuf {
        self.dir.join("runs").join(format!("{id}.json"))
    }

    /// `trajectories/<id>.parquet`.
    pub fn trajectory_path(&self, id: &str) -> PathBuf {
        self.dir.join("trajectories").join(format!("{id}.parquet"))
    }

    /// `runs.parquet`.
    pub fn table_path(&self) -> PathBuf {
        self.dir.join("runs.parquet")
    }

    /// The stored record of a run, if there is a readable one.
    pub fn load(&self, id: &str) -> Option<RunRecord> {
        let text = fs::read(self.record_path(id)).ok()?;
        let record: RunRecord = serde_json::from_slice(&text).ok()?;
        (record.run_id == id).then_some(record)
    }

    /// Store a record atomically (see [`write_bytes_replacing`]).
    pub fn save(&self, record: &RunRecord) -> Result<(), StoreError> {
        let path = self.record_path(&record.run_id);
        let bytes = serde_json::to_vec(record).map_err(|e| StoreError::Table {
            path: path.clone(),
            message: e.to_string(),
        })?;
        write_bytes_replacing(&path, &bytes).map_err(io_error(&path))
    }

    /// Write `experiment.yaml` atomically (see [`write_bytes_replacing`]).
    pub fn write_experiment(&self, text: &str) -> Result<PathBuf, StoreError> {
        let path = self.dir.join("experiment.yaml");
        write_bytes_replacing(&path, text.as_bytes()).map_err(io_error(&path))?;
        Ok(path)
    }

    /// Write `runs.parquet` atomically (see [`write_bytes_replacing`]): one
    /// row per run of the plan, in run order;
    /// `records[i]` belongs to `plan.runs[i]`.
    pub fn write_table(&self, plan: &Plan, records: &[RunRecord]) -> Result<PathBuf, StoreError> {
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

/// The `runs.parquet` table (the last column, `model_version`, is the
/// [`crate::MODEL_VERSION`] of each record). Axis columns take their type from the
/// resolved values: Boolean, Int64, Float64 or String; a list or mapping
/// value is stored as its JSON text (e.g. `[1.0,1.0,1.0]`); null where the
/// axis does not apply to the run.
pub fn runs_frame(plan: &Plan, records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let height = records.len();
    let mut columns = vec![
        Column::new(
            "run_id".into(),
            records.iter().map(|r| r.run_id.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "run_index".into(),
            plan.runs.iter().map(|r| r.index as u64).collect::<Vec<_>>(),
        ),
    ];
    if plan.has_variants() {
        columns.push(Column::new(
            "variant".into(),
            plan.runs
                .iter()
                .map(|r| r.variant.clone())
                .collect::<Vec<_>>(),
        ));
    }
    for (a, name) in plan.axis_names.iter().enumerate() {
        let values: Vec<Option<&serde_json::Value>> =
            plan.runs.iter().map(|r| r.axes[a].as_ref()).collect();
        columns.push(axis_column(name, &values));
    }
    columns.push(Column::new(
        "status".into(),
        records
            .iter()
            .map(|r| r.status.as_str())
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "error".into(),
        records.iter().map(|r| r.error.clone()).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "diverged_at".into(),
        records.iter().map(|r| r.diverged_at).collect::<Vec<_>>(),
    ));
    for (m, name) in Metrics::NAMES.iter().enumerate() {
        columns.push(Column::new(
            (*name).into(),
            records
                .iter()
                .map(|r| r.metrics.values()[m])
                .collect::<Vec<_>>(),
        ));
    }
    columns.push(Column::new(
        "wall_ms".into(),
        records.iter().map(|r| r.wall_ms).collect::<Vec<_>>(),
    ));
    // Lets `compare` tell a stale baseline (every run id changed) from missing runs.
    columns.push(Column::new(
        "model_version".into(),
        records.iter().map(|r| r.model_version).collect::<Vec<_>>(),
    ));
    DataFrame::new(height, columns)
}

fn axis_column(name: &str, values: &[Option<&serde_json::Value>]) -> Column {
    use serde_json::Value as J;
    let present = || values.iter().flatten();
    let any = values.iter().any(Option::is_some);
    if any && present().all(|v| v.is_boolean()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_bool))
                .collect::<Vec<_>>(),
        );
    }
    if any && present().all(|v| v.is_i64()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_i64))
                .collect::<Vec<_>>(),
        );
    }
    if any && present().all(|v| v.is_number()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_f64))
                .collect::<Vec<_>>(),
        );
    }
    Column::new(
        name.into(),
        values
            .iter()
            .map(|v| match v {
                None | Some(J::Null) => None,
                Some(J::String(s)) => Some(s.clone()),
                Some(other) => Some(other.to_string()),
            })
            .collect::<Vec<_>>(),
    )
}

/// Streams a run's rows (every n-th step) into its part file: a temporary
/// sibling written in row groups of [`TRAJECTORY_CHUNK_ROWS`], renamed into
/// place by [`TrajectoryWriter::finish`]. Errors are kept and reported by
/// `finish` (a [`Recorder`] cannot fail).
pub struct TrajectoryWriter {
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
    pub fn new(path: PathBuf, run_id: &str, every: usize) -> Self {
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
    pub fn finish(mut self) -> Result<TrajectoryInfo, String> {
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
