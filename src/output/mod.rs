//! Results on disk: Parquet tables, reports and plots, baseline comparison.

pub mod compare;
pub mod parquet;
pub mod plot;
pub mod report;
