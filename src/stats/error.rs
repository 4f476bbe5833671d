//! The one error type of the statistics: arguments outside a function's domain.

/// An argument a statistic cannot be computed from. Messages say what was
/// given and what is allowed; the caller adds the file and key path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A probability outside the open interval (0, 1).
    #[error("probability {0} is outside (0, 1)")]
    Probability(f64),
    /// Degrees of freedom that are not a positive number (+∞ is allowed).
    #[error("degrees of freedom {0} must be a number > 0")]
    DegreesOfFreedom(f64),
    /// A confidence level outside (0, 1), e.g. 95 instead of 0.95.
    #[error("confidence level {0} is outside (0, 1); write 95 % as 0.95")]
    Confidence(f64),
    /// A significance level α outside (0, 1).
    #[error("significance level alpha = {0} is outside (0, 1)")]
    Alpha(f64),
    /// A NaN or infinite value in a sample that must be finite.
    #[error(
        "value {value} at position {index} is not a finite number; filter out missing values first"
    )]
    NonFinite {
        /// 0-based position in the input slice.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The same replicate index twice on one side of a paired comparison.
    #[error(
        "replicate {replicate} appears more than once among the {side} values; a paired comparison needs at most one value per replicate"
    )]
    DuplicateReplicate {
        /// `"reference"` or `"other"`.
        side: &'static str,
        /// The repeated replicate index.
        replicate: u32,
    },
}
