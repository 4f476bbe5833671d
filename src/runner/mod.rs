//! Running a [`Plan`](crate::experiment::Plan): [`run_plan`] reuses what is
//! already stored, trains the networks the pending runs need, runs them in
//! parallel, stores each result the moment it is done and writes the
//! `runs.parquet` table; a [`RunObserver`] hears how it goes.
//!
//! Inside: `scheduler` (the batch), `networks` (the training phase),
//! `store` (the results directory: records, trajectory part files),
//! `record` (one run's stored result), `record_packs` (a lane batch's
//! records in one file),
//! `observer` (the events a batch reports).

mod lane_batches;
pub(crate) mod lock;
mod merge;
mod networks;
mod observer;
mod record;
mod record_packs;
mod scheduler;
mod sharding;
pub use sharding::shard_balance;
mod store;

pub use crate::cluster::ShardSpec;
pub use lock::LockError;
pub use merge::{MergeError, MergeReport, MissingRun, merge};
pub use observer::{Phase, RunObserver};
pub use record::{RunRecord, TrajectoryInfo};
pub use scheduler::{BatchReport, FailedRun, RunOptions, RunnerError, run_plan};
pub use store::StoreError;
