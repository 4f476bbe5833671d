//! Statistics for replicated experiments (issue 9): descriptive summaries
//! with Student t confidence intervals, the Wilcoxon signed-rank test, the
//! paired comparison of a variant against a reference, and reproducible
//! replicate draws (common random numbers).
//!
//! Pure functions of their arguments, depending on nothing else in the
//! crate but `math`'s argument reduction; they print nothing and
//! never panic on bad input (errors say what is allowed: [`StatsError`],
//! [`DrawError`]).
//!
//! | concept | items | file |
//! |---|---|---|
//! | one sample | [`describe`] → [`Summary`] (n, mean, std, SE, 95 % CI, median, min, max), [`mean_interval`] | `describe.rs` |
//! | Student t | [`t_quantile`], [`t_critical`], [`t_sf`] | `student_t.rs` |
//! | paired test | [`signed_rank_test`] → [`SignedRankTest`] | `wilcoxon.rs` |
//! | paired shift | [`hodges_lehmann`] → [`HodgesLehmann`] (median of the Walsh averages; [`ShiftInterval`] from the signed-rank distribution, exact or normal) | `hodges_lehmann.rs` |
//! | relative change | [`relative_change_fieller`] → [`FiellerRelativeChange`], [`RelativeSet`] (Fieller; unbounded when the reference mean is not distinguishable from 0) | `relative.rs` |
//! | variant vs reference | [`compare_paired`] → [`PairedComparison`], [`Verdict`] | `paired.rs` |
//! | margin | [`margin_test`] → [`MarginTest`], [`MarginVerdict`] (equivalence within ±δ by two one-sided signed-rank tests; beyond ±δ) | `margin.rs` |
//! | divergence | [`compare_divergence`] → [`DivergenceComparison`], [`DivergenceVerdict`], [`Outcome`] (counts of both arms, exact McNemar) | `divergence.rs` |
//! | best vs runner-up | [`best_vs_runner_up`] → [`BestVsRunnerUp`] (the above, composed for best − runner-up; a tie within a margin) | `best.rs` |
//! | which factor matters | [`factor_importance`] → [`Importance`] ([`Effect`] per main effect, two-way interaction and remainder: η² of a balanced full factorial with F tests and bootstrap CIs, or first-order Sobol indices otherwise), [`main_effect_means`], [`interaction_means`] | `anova.rs` |
//! | many tests | [`adjust_p_values`] → [`AdjustedPValues`], [`Correction`] (Holm, BH, none) | `multiple.rs` |
//! | replicate draws | [`Distribution`], [`draw`], [`stream`] | `draw.rs` |
//!
//! Internals: the standard normal (`normal.rs`: tail and AS 241 quantile),
//! ln Γ, ln B, I_x(a, b), Q(a, x) (`special.rs`), and portable `ln`
//! (`portable.rs`; `exp` is the simulation's own `math::exp`).
//!
//! # Assumptions
//!
//! - Confidence intervals of a mean, x̄ ± t_{0.975, n−1} s/√n: independent
//!   values whose mean is normally distributed — exact for normal data,
//!   approximate otherwise; with few replicates, skewed or heavy-tailed
//!   metrics make it too narrow. Checked by simulation: 2,000 seeded trials
//!   cover the true mean 93–97 % of the time (single samples and paired
//!   differences).
//! - Wilcoxon signed-rank: differences independent and symmetric about
//!   their centre under the null; zeros dropped, ties averaged; exact
//!   p-value for n ≤ 50 without ties, normal approximation otherwise.
//!   With n pairs the smallest exact p is 2/2ⁿ: a verdict at α = 0.05
//!   needs n ≥ 6 replicates (n = 5 gives at best p = 0.0625).
//!
//! # Numerics and portability
//!
//! Every elementary function is portable (`math::exp`, the one the
//! simulation uses, and fdlibm's `ln` in `portable.rs`), built from only
//! `+ − × ÷ sqrt` and bit operations, which IEEE 754 rounds
//! exactly; so every statistic, p-value and draw is bit-identical on every
//! machine, not only on one platform's libm. Sums are compensated
//! (Neumaier). Accuracy, tested against mpmath at 40–60 digits and SciPy:
//! t quantiles within 10⁻¹⁴ relative for ν from 0.05 to 10¹⁵ (7·10⁻¹⁵ worst
//! over a 228-point grid), p-values within about 10⁻¹⁴ relative.
//!
//! The t quantile is hand-written rather than taken from `statrs` (0.19):
//! statrs uses the platform libm (not portable bit for bit), loses accuracy
//! for large ν (t_{0.975}(10⁶) off by 6·10⁻⁵ relative; 2·10⁻¹³ at ν = 1000),
//! panics on p outside [0, 1], and has no signed-rank test, which was needed
//! anyway. Its build cost would have been small (about 20 s, `num-traits`
//! and `approx` with default features off).
mod anova;
mod best;
mod describe;
mod divergence;
mod draw;
mod error;
mod hodges_lehmann;
mod margin;
mod multiple;
mod normal;
mod paired;
pub(crate) mod portable;
mod relative;
mod special;
mod student_t;
#[cfg(test)]
mod test_support;
mod wilcoxon;

pub use anova::{
    AnovaError, BootstrapStatus, Design, Effect, EffectKind, Estimator, Factor, Importance,
    ImportanceOptions, LevelMean, NotFactorial, Runs, effect_name, factor_importance,
    interaction_means, main_effect_means,
};
pub use best::{BestVsRunnerUp, best_vs_runner_up};
pub use describe::{CONFIDENCE_95, Interval, Summary, describe, mean_interval};
pub use divergence::{
    DivergenceComparison, DivergenceVerdict, Outcome, OutcomeCounts, compare_divergence,
};
pub use draw::{Distribution, DrawError, DrawProblem, Drawn, Param, SEED_LIMIT, draw, stream};
pub use error::StatsError;
pub use hodges_lehmann::{
    HodgesLehmann, RankIntervalMethod, ShiftInterval, WALSH_MAX_N, hodges_lehmann,
};
pub use margin::{MarginTest, MarginVerdict, margin_test};
pub use multiple::{AdjustedPValues, Correction, adjust_p_values};
pub use paired::{ALPHA, Direction, PairedComparison, Verdict, compare_paired};
pub use relative::{FiellerRelativeChange, RelativeSet, relative_change_fieller};
pub use student_t::{t_critical, t_quantile, t_sf};
pub use wilcoxon::{EXACT_MAX_N, PValueMethod, SignedRankTest, signed_rank_test};
