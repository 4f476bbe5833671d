//! Whether an experiment directory's tables are the ones its records make
//! (issue 21 §3), for the commands that read them (`report`, `compare`).
//!
//! `runs.parquet` and `cells.parquet` carry the digest of their content and
//! of the records they were built from (`output::provenance`). A table is
//! used as it is only when its content digest holds and
//!
//! - the records of its plan (`experiment.yaml`) are in `runs/` and make
//!   the digest it carries; or
//! - there are no records of its plan at all beside it (a baseline, or a
//!   directory whose `runs/` was removed): the table stands for itself.
//!
//! Otherwise it is stale (records changed since), edited, torn, foreign or
//! missing, and [`check_tables`] says so and why ([`StaleTables`]); the
//! caller rebuilds it from the records under the exclusive lock
//! ([`StaleTables::rebuild`]), saying so in one line. With no records to
//! rebuild it from, or only some, it is refused, naming the file
//! ([`TableCheckError`]).

use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};

use super::lock::ResultsLock;
use super::table::write_runs_table;
use crate::config::ConfigError;
use crate::experiment::Plan;
use crate::output::provenance::{TableTrust, table_trust};
use crate::results::{CELLS_TABLE, Layout, RecordsDigest, RunRecord, Store, StoreError};

/// What [`check_tables`] found.
#[derive(Debug)]
pub enum TableCheck {
    /// The tables are what the records beside them make.
    Verified,
    /// No records of the plan beside the table; its own digest holds.
    StandsAlone,
    /// No `runs.parquet` and no records: nothing to check.
    Absent,
    /// The tables must be rebuilt from the records before they are used.
    Stale(Box<StaleTables>),
}

/// Why tables are rebuilt.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Staleness {
    /// `runs.parquet` is not there, though every record is.
    Missing,
    /// It cannot be read as Parquet (torn or damaged).
    Unreadable(String),
    /// Its content digest is absent or does not match.
    Untrusted(TableTrust),
    /// It was built from other records than those in `runs/` now.
    OtherRecords,
    /// The cells table beside it is missing, unreadable, edited or stale.
    Cells(String),
}

impl fmt::Display for Staleness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Missing => f.write_str("it is missing"),
            Self::Unreadable(why) => write!(f, "it cannot be read ({why})"),
            Self::Untrusted(trust) => f.write_str(trust.distrust().unwrap_or("it is not trusted")),
            Self::OtherRecords => f.write_str(
                "it was built from other records than those beside it now (stale: \
                 records were added, removed or rewritten since)",
            ),
            Self::Cells(why) => write!(f, "its {CELLS_TABLE} {why}"),
        }
    }
}

/// Tables to rebuild: why, and the plan and records to rebuild them from.
#[derive(Debug)]
pub struct StaleTables {
    /// `runs.parquet`.
    pub table: PathBuf,
    /// Why it is rebuilt.
    pub why: Staleness,
    plan: Plan,
    records_in_order: Vec<RunRecord>,
    layout: Layout,
}

impl StaleTables {
    /// The records it is rebuilt from (one per run of the plan).
    pub fn records(&self) -> usize {
        self.records_in_order.len()
    }

    /// Write `runs.parquet` and `cells.parquet` again from the records.
    /// `_lock`: the exclusive lock of the directory, which the caller holds.
    pub fn rebuild(self, _lock: &ResultsLock) -> Result<PathBuf, StoreError> {
        write_runs_table(&self.layout, &self.plan, self.records_in_order)
    }
}

/// Why tables cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TableCheckError {
    /// An untrusted table with no records of its plan beside it.
    #[error(
        "{}: {why}; there are no run records beside it to rebuild it from (rerun the \
         experiment to write it again; for a table made elsewhere, `compare \
         --allow-unverified` uses it as it is)",
        path.display()
    )]
    Unverifiable {
        /// The table.
        path: PathBuf,
        /// Why it is not trusted.
        why: Staleness,
    },
    /// Some records of the plan are there, not all.
    #[error(
        "{}: {why}, and it cannot be rebuilt: {missing} of {total} planned runs have no trusted \
         record in {} (first: {first}); rerun the experiment (`neurointerface run`) to compute them",
        path.display(),
        records_dir.display()
    )]
    Incomplete {
        /// The table.
        path: PathBuf,
        /// Why it is not used as it is.
        why: Staleness,
        /// Runs without a trusted record.
        missing: usize,
        /// Runs in the plan.
        total: usize,
        /// `runs/`.
        records_dir: PathBuf,
        /// The first run without one, and why.
        first: String,
    },
    /// `experiment.yaml` cannot be planned.
    #[error(transparent)]
    Plan(#[from] ConfigError),
}

/// Check the tables of the experiment directory `dir` against its records
/// (see the module docs). Reads only; rebuilding is the caller's.
pub fn check_tables(dir: &Path) -> Result<TableCheck, TableCheckError> {
    let layout = Layout::new(dir);
    let table = layout.runs_table();
    let trust = trust_of(&table);
    let experiment = layout.experiment_file();
    let records_dir = layout.records_dir();
    if !(experiment.is_file() && records_dir.is_dir()) {
        return stands_alone(table, trust);
    }
    let plan = Plan::load(&experiment, &[])?;
    let store = Store::at(dir);
    // The records are digested as they are read, and kept only when the
    // tables must be rebuilt from them: then they are read a second time
    // (a verified table, the usual case, never holds them all at once).
    let read = read_records(&plan, &store, false);
    if read.digest.count() == 0 {
        return stands_alone(table, trust);
    }
    let ReadRecords {
        digest,
        missing,
        first,
        ..
    } = read;
    let digest = digest.finish();
    let why = match trust {
        None => Some(Staleness::Missing),
        Some(Err(why)) => Some(why),
        Some(Ok(TableTrust::Intact { records: stored })) => {
            if missing == 0 && stored.as_deref() == Some(digest.as_str()) {
                cells_staleness(&layout, stored.as_deref())
            } else {
                Some(Staleness::OtherRecords)
            }
        }
        Some(Ok(other)) => Some(Staleness::Untrusted(other)),
    };
    let Some(why) = why else {
        return Ok(TableCheck::Verified);
    };
    if missing > 0 {
        return Err(TableCheckError::Incomplete {
            path: table,
            why,
            missing,
            total: plan.runs.len(),
            records_dir,
            first: first.unwrap_or_default(),
        });
    }
    let records = read_records(&plan, &store, true).records;
    Ok(TableCheck::Stale(Box::new(StaleTables {
        table,
        why,
        plan,
        records_in_order: records,
        layout,
    })))
}

/// What [`read_records`] found of a plan's records.
struct ReadRecords {
    /// The digest of the trusted records, in run order.
    digest: RecordsDigest,
    /// Those records, when asked to keep them.
    records: Vec<RunRecord>,
    /// Runs without a trusted record.
    missing: usize,
    /// The first of those, and why.
    first: Option<String>,
}

/// Read the stored record of each run of `plan` from `store` (`runs/`
/// listed once, each record moved out of the listing, not copied),
/// digesting the trusted ones in run order; kept when `keep`.
fn read_records(plan: &Plan, store: &Store, keep: bool) -> ReadRecords {
    let ids: HashSet<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    let mut listing = store.listing(&ids);
    let mut read = ReadRecords {
        digest: RecordsDigest::default(),
        records: Vec::with_capacity(if keep { plan.runs.len() } else { 0 }),
        missing: 0,
        first: None,
    };
    for run in &plan.runs {
        let loaded = match &mut listing {
            Some(listing) => store.take_listed(listing, &run.id, run.config().shared()),
            None => store.load_planned(&run.id, run.config().shared()),
        };
        match loaded {
            Ok(Some(record)) => {
                read.digest.add(&record);
                if keep {
                    read.records.push(record);
                }
            }
            Ok(None) => {
                read.missing += 1;
                read.first
                    .get_or_insert_with(|| format!("run {} ({}): no record", run.index, run.id));
            }
            Err(why) => {
                read.missing += 1;
                read.first
                    .get_or_insert_with(|| format!("run {} ({}): {why}", run.index, run.id));
            }
        }
    }
    read
}

/// Check a table file that is not its directory's `runs.parquet` (so no
/// records go with it): usable when its own digest holds.
pub fn check_table_alone(table: &Path) -> Result<TableCheck, TableCheckError> {
    stands_alone(table.to_path_buf(), trust_of(table))
}

/// What the table at `table` says of itself: None when it is not there,
/// `Err` when it cannot be read as Parquet.
fn trust_of(table: &Path) -> Option<Result<TableTrust, Staleness>> {
    table
        .exists()
        .then(|| table_trust(table).map_err(|e| Staleness::Unreadable(e.to_string())))
}

/// A table with no records beside it: usable when its own digest holds.
fn stands_alone(
    table: PathBuf,
    trust: Option<Result<TableTrust, Staleness>>,
) -> Result<TableCheck, TableCheckError> {
    match trust {
        None => Ok(TableCheck::Absent),
        Some(Ok(TableTrust::Intact { .. })) => Ok(TableCheck::StandsAlone),
        Some(Ok(other)) => Err(TableCheckError::Unverifiable {
            path: table,
            why: Staleness::Untrusted(other),
        }),
        Some(Err(why)) => Err(TableCheckError::Unverifiable { path: table, why }),
    }
}

/// Why `cells.parquet` does not go with a verified `runs.parquet` built
/// from the records `records` (None: it does).
fn cells_staleness(layout: &Layout, records: Option<&str>) -> Option<Staleness> {
    let path = layout.cells_table();
    if !path.exists() {
        return Some(Staleness::Cells("is missing".into()));
    }
    match table_trust(&path) {
        Err(e) => Some(Staleness::Cells(format!("cannot be read ({e})"))),
        Ok(TableTrust::Intact { records: stored }) if stored.as_deref() == records => None,
        Ok(TableTrust::Intact { .. }) => Some(Staleness::Cells(
            "was built from other records than the runs table".into(),
        )),
        Ok(other) => Some(Staleness::Cells(
            other.distrust().unwrap_or("is not trusted").to_string(),
        )),
    }
}
