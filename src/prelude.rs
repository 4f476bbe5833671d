//! What a user of the library needs to plan, run, read and analyse an
//! experiment, in one `use neurointerface::prelude::*;` (as rapier's
//! prelude): the plan, the runner and its options, the results read back
//! and reported, one run simulated alone, its metrics, and the statistics.

pub use crate::MODEL_VERSION;
pub use crate::config::{ConfigError, RunConfig, ValidRunConfig};
pub use crate::experiment::Plan;
pub use crate::metrics::Metrics;
pub use crate::output::report::{ExperimentResults, RunSummary, write_report};
pub use crate::results::{ExperimentSnapshot, Layout, RunRecord};
pub use crate::runner::{BatchReport, RunObserver, RunOptions, run_plan};
pub use crate::sim::{RunOutcome, RunStatus, simulate};
pub use crate::stats::{Direction, Summary, compare_paired, describe};
