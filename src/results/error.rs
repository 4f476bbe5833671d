//! Why results could not be stored, and why a stored file is not trusted.

use std::fmt;
use std::io;
use std::path::PathBuf;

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
        /// The cause (polars' message).
        message: String,
    },
    /// A run's record (or a shard manifest) could not be encoded as JSON.
    #[error("cannot encode the record {}: {source}", path.display())]
    Encode {
        /// The record's file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
}

/// Why the bytes of a run record cannot be trusted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Distrust {
    /// Not JSON, or not JSON of a run record (serde's message).
    #[error("not a run record ({0})")]
    NotARecord(String),
    /// Written by a build from before records had checksums.
    #[error("no checksum (written by an older version)")]
    NoChecksum,
    /// The content is not what the checksum was computed from.
    #[error("checksum does not match the content (edited or damaged)")]
    Mismatch,
    /// A sound record, of another run than the one its name says.
    #[error("holds run {found}, not {wanted}")]
    OtherRun {
        /// The run id in the record.
        found: String,
        /// The run id it was read for.
        wanted: String,
    },
}

/// Where a run record is: its own file, or a line of a pack.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecordPlace {
    /// `runs/<run_id>.json`.
    File(PathBuf),
    /// Line `line` (from 1) of the pack `runs/batch-<hash>.jsonl`.
    PackLine {
        /// The pack file.
        pack: PathBuf,
        /// The line, from 1.
        line: usize,
    },
}

impl fmt::Display for RecordPlace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::File(path) => write!(f, "{}", path.display()),
            Self::PackLine { pack, line } => write!(f, "{} line {line}", pack.display()),
        }
    }
}

/// Why a stored record cannot stand for its run.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file is there but cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Unreadable {
        /// The record file or pack.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A pack read earlier has fewer lines now.
    #[error("{} has no line {line}", pack.display())]
    NoLine {
        /// The pack file.
        pack: PathBuf,
        /// The line, from 1.
        line: usize,
    },
    /// The file or line is read, but not trusted.
    #[error("{place}: {why}")]
    Untrusted {
        /// Where the record is.
        place: RecordPlace,
        /// Why it is not trusted.
        why: Distrust,
    },
}

/// A pack, or a line of one, that names no run, so its run (if any) runs
/// again: what a listing of `runs/` reports besides the records.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// The pack cannot be read.
    #[error("{}: cannot read it ({source}); its runs run again", path.display())]
    Unreadable {
        /// The pack file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A line is not JSON with a `run_id`.
    #[error("{pack} line {line}: not a run record (not JSON with a run_id); its run, if any, runs again", pack = pack.display())]
    NamesNoRun {
        /// The pack file.
        pack: PathBuf,
        /// The line, from 1.
        line: usize,
    },
}

/// Why a trajectory part file cannot be trusted (checked against the
/// SHA-256 its run's record holds).
#[derive(Debug, thiserror::Error)]
pub enum FileDistrust {
    /// The record holds no checksum of the file.
    #[error("its record holds no checksum of it")]
    NoChecksum,
    /// The file cannot be read.
    #[error("cannot read it ({0})")]
    Unreadable(io::Error),
    /// The bytes are not those the record's checksum was computed from.
    #[error("checksum does not match the record (truncated, edited or damaged)")]
    Mismatch,
}

/// A trajectory part file that is missing or cannot be trusted.
#[derive(Debug, thiserror::Error)]
#[error("{}: {why}", path.display())]
pub struct TrajectoryError {
    /// `trajectories/<run_id>.parquet`.
    pub path: PathBuf,
    /// Why it is not trusted.
    pub why: FileDistrust,
}
