//! Experiments: a YAML file describing a grid of runs → a [`Plan`] of
//! distinct, resolved, identified runs.
//!
//! Data flows one way: [`spec`] (the file, checked) → [`grid`] (expansion,
//! exclusions) → [`plan`] (resolved configurations, dedupe, run ids).

pub mod grid;
pub mod plan;
pub mod schema;
pub mod spec;

pub use plan::{Plan, PlannedRun, run_id};
pub use schema::Schema;
pub use spec::{ExperimentSpec, RecordSpec};
