//! What is read and written after the runs: Parquet tables
//! ([`parquet`]), the markdown report of an experiment's results
//! ([`report`]), the regression check against a baseline ([`compare`]),
//! and how a value is shown as table text ([`value_text`]).
//!
//! Inside: `plot` (SVG plots), `runs_table` (the one owner of the
//! `runs.parquet` columns: names, writer, reader).

pub(crate) mod cells_table;
pub mod compare;
pub mod parquet;
pub(crate) mod plot;
pub mod provenance;
pub mod report;
pub mod reproduction;
pub(crate) mod runs_table;
pub mod summary;
pub(crate) mod text;

pub use text::{markdown_text, value_text};
