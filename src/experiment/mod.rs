//! Experiments: a YAML file describing a grid of runs → a [`Plan`] of
//! distinct, resolved, identified runs.
//!
//! Data flows one way through the modules: `spec` (the file, checked key
//! by key against the run configuration's `schema`) → `grid` (the
//! mixed-radix product of the axes) and `exclusion` (cells skipped) →
//! `cell` (each cell's value tree, built by writing values at dotted
//! paths, `key_path`) → `plan` (each cell checked as a run configuration,
//! duplicates merged, run ids; the problems of all cells located in the
//! file by `problems`) → `resolved` (the experiment written back as YAML).
//! `hint` holds the wording shared by their messages. `regression` reads
//! the per-metric rules of the regression gate (the file's `regression:`
//! section, rules files and `--rule` arguments), which `output::compare`
//! applies.
//!
//! Public: [`Plan`] (load, from text), its [`PlannedRun`]s and [`RecordSpec`],
//! the [`regression`] rules, and [`load_analysis`] (the `analysis:` section
//! of an experiment file, e.g. a results directory's `experiment.yaml`).

pub mod analysis;
mod cell;
mod cell_map;
mod derive;
mod exclusion;
mod grid;
mod hint;
mod key_path;
mod plan;
mod planned;
mod problems;
pub mod regression;
mod resolved;
mod schema;
pub mod search;
mod spec;

pub use cell_map::CellRun;
pub use derive::Deriver;
pub use plan::{Plan, PlanSource, PlannedRun};
pub use search::{Holdout, KeyRange, SearchKey, SearchSpec};
pub use spec::{RecordSpec, load_analysis};
