//! What is read and written after the runs: Parquet tables
//! ([`parquet`]), the markdown report of an experiment's results
//! ([`report`]), the regression check against a baseline ([`compare`]),
//! and how a value is shown as table text ([`value_text`]).
//!
//! Inside: `plot` (SVG line plots).

pub mod compare;
pub mod parquet;
pub(crate) mod plot;
pub mod report;
mod text;

pub use text::value_text;
