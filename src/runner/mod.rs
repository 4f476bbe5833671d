//! Running a [`crate::experiment::Plan`]: the [`scheduler`] (networks
//! first, then runs in parallel, resume, progress) and the [`store`]
//! (results on disk).

mod lane_batches;
pub mod networks;
pub mod progress;
pub mod scheduler;
pub mod store;

pub use progress::ProgressMode;
pub use scheduler::{BatchReport, FailedRun, RunOptions, RunnerError, run_plan};
pub use store::{RunRecord, Store};
