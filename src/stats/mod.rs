//! Statistics (placeholder, being written).
mod describe;
mod error;
mod normal;
mod portable;
mod special;
mod student_t;
pub use describe::{CONFIDENCE_95, Interval, Summary, describe, mean_interval};
pub use error::StatsError;
pub use student_t::{t_critical, t_quantile, t_sf};
