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
    /// A p-value that is NaN or outside [0, 1].
    #[error("p-value {value} at position {index} is not a number in [0, 1]")]
    PValue {
        /// 0-based position in the input slice.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Two samples that must pair up value by value have different lengths.
    #[error(
        "paired samples differ in length: {reference} reference values, {other} other values; give one value per pair on each side"
    )]
    LengthMismatch {
        /// Number of reference values.
        reference: usize,
        /// Number of other values.
        other: usize,
    },
    /// A sample too large for a statistic whose cost grows as n².
    #[error("{n} values are more than the {max} this statistic accepts (its cost grows as n²)")]
    TooManyValues {
        /// Number of values given.
        n: usize,
        /// The largest number allowed.
        max: usize,
    },
    /// A relative margin that is not a finite number > 0.
    #[error("relative margin {0} must be a finite number > 0; write ±5 % as 0.05")]
    Margin(f64),
    /// A negative reference value where a relative margin needs a
    /// non-negative metric (a positive reference mean).
    #[error(
        "reference value {value} at position {index} is negative; a relative margin needs a metric that is never negative (an error, an effort)"
    )]
    NegativeReference {
        /// 0-based position in the input slice.
        index: usize,
        /// The offending value.
        value: f64,
    },
}
