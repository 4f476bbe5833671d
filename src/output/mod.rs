//! Results on disk: Parquet tables and atomic file writes.

pub mod atomic;
pub mod compare;
pub mod parquet;
pub mod plot;
pub mod report;
