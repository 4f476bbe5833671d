//! Running a [`Plan`](crate::experiment::Plan): [`run_plan`] reuses what is
//! already stored, trains the networks the pending runs need, runs them in
//! parallel, stores each result the moment it is done and writes the
//! `runs.parquet` table; a [`RunObserver`] hears how it goes.
//!
//! Inside: `scheduler` (the batch), `lane_batches` (a batch of runs of one
//! shape), `networks` (the training phase), `trajectory_writer` (a run's
//! trajectory part file, streamed), `table` (`runs.parquet` from the records), `verify` (the tables
//! against the records they were built from), `lock` (one writer per results
//! directory), `merge` (assembling shards), `stamp` (the completion stamp a rerun with
//! nothing to do trusts), `sharding` (the split of a plan
//! into shards), `observer` (the events a batch reports). What is stored
//! where, and the records themselves, are [`crate::results`]'.

mod evaluator;
mod lane_batches;
pub(crate) mod lock;
mod merge;
mod networks;
mod observer;
mod scheduler;
mod sharding;
pub mod stamp;
pub use sharding::shard_balance;
mod table;
pub(crate) use table::run_row;
mod trajectory_writer;
mod verify;

pub use crate::cluster::ShardSpec;
pub use crate::results::{RunRecord, StoreError, TrajectoryInfo};
pub use evaluator::Evaluator;
pub use lock::{LockError, LockMode, ResultsLock};
pub use merge::{MergeError, MergeReport, MissingRun, merge};
pub use observer::{Phase, RunObserver};
pub use scheduler::{
    BatchReport, FailedRun, RunOptions, RunnerError, lock_for, run_plan, run_plan_locked,
};
pub use verify::{
    StaleTables, Staleness, TableCheck, TableCheckError, check_table_alone, check_tables,
};
