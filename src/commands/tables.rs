//! The tables a command reads, checked against the records they were built
//! from first (`runner::check_tables`): a stale or edited table is rebuilt
//! from the records under the directory's exclusive lock, with one line on
//! standard error saying so.

use std::path::Path;

use neurointerface::results::{Layout, results_dir_of, runs_table_in};
use neurointerface::runner::{
    LockMode, ResultsLock, TableCheck, TableCheckError, check_table_alone, check_tables,
};

use super::CommandError;

/// Check the tables of the experiment directory `dir`, rebuilding them
/// when stale. `lock`: the exclusive lock the caller holds, or None to
/// take it for the rebuild only. `allow_unverified`: a table that cannot
/// be trusted and has no records to be rebuilt from is used as it is, with
/// a warning, instead of refused.
pub(crate) fn check_and_rebuild(
    dir: &Path,
    lock: Option<&ResultsLock>,
    allow_unverified: bool,
) -> Result<(), CommandError> {
    settle(check_tables(dir), dir, lock, allow_unverified)
}

/// [`check_and_rebuild`] for a results path as `compare` takes it: a
/// directory or its `runs.parquet` is checked against the records beside
/// it; another table file stands alone.
pub(crate) fn check_results_path(path: &Path, allow_unverified: bool) -> Result<(), CommandError> {
    let table = runs_table_in(path);
    let dir = results_dir_of(path);
    if table == Layout::new(&dir).runs_table() {
        check_and_rebuild(&dir, None, allow_unverified)
    } else {
        settle(check_table_alone(&table), &dir, None, allow_unverified)
    }
}

fn settle(
    check: Result<TableCheck, TableCheckError>,
    dir: &Path,
    lock: Option<&ResultsLock>,
    allow_unverified: bool,
) -> Result<(), CommandError> {
    let stale = match check {
        Ok(TableCheck::Stale(stale)) => stale,
        Ok(TableCheck::Verified | TableCheck::StandsAlone | TableCheck::Absent) => return Ok(()),
        Err(TableCheckError::Unverifiable { path, why }) if allow_unverified => {
            errln!(
                "warning: {}: {why}; used as it is (--allow-unverified)",
                path.display()
            );
            return Ok(());
        }
        Err(e) => return Err(e.into()),
    };
    let line = format!(
        "note: {}: {}; rebuilt from the {} run records beside it",
        stale.table.display(),
        stale.why,
        stale.records()
    );
    match lock {
        Some(lock) => stale.rebuild(lock)?,
        None => {
            let lock = ResultsLock::acquire(dir, LockMode::Exclusive)?;
            stale.rebuild(&lock)?
        }
    };
    errln!("{line}");
    Ok(())
}
