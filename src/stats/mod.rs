//! Statistics (placeholder, being written).
mod describe;
mod error;
mod normal;
mod paired;
mod portable;
mod special;
mod student_t;
#[cfg(test)]
mod test_support;
mod wilcoxon;
pub use describe::{CONFIDENCE_95, Interval, Summary, describe, mean_interval};
pub use error::StatsError;
pub use paired::{ALPHA, Direction, PairedComparison, Verdict, compare_paired};
pub use student_t::{t_critical, t_quantile, t_sf};
pub use wilcoxon::{EXACT_MAX_N, PValueMethod, SignedRankTest, signed_rank_test};
