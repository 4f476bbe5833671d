//! Factor importance of a grid sweep: which axis of a full-factorial grid of
//! experiments explains the variance of a metric.
//!
//! Given runs on a grid of factors (axes such as `robot.mass` with levels
//! [9, 10, 11]) and one metric value per run, [`factor_importance`] returns
//! for every factor its main effect and for every pair of factors their
//! two-way interaction as a share of the total variance,
//! η² = SS_effect / SS_total, plus a remainder row for what these do not
//! explain. [`main_effect_means`] and [`interaction_means`] give the means
//! behind the effects, for plots.
//!
//! # Estimators
//!
//! **Full factorial** ([`Estimator::FullFactorial`]): used when every cell
//! of the grid (every combination of levels) has the same number R ≥ 1 of
//! runs and every value is finite. The sums of squares are the exact ANOVA
//! decomposition of a balanced design, from the cell means ȳ_c, the grand
//! mean ȳ and the marginal means per level ȳ_a and per pair of levels ȳ_ab:
//!
//! - SS_A = R · (cells per level of A) · Σ_a (ȳ_a − ȳ)², df = a − 1;
//! - SS_AB = R · (cells per level pair) · Σ_ab (ȳ_ab − ȳ_a − ȳ_b + ȳ)²,
//!   df = (a − 1)(b − 1);
//! - higher-order interactions (three or more factors): SS_cells − Σ SS_main
//!   − Σ SS_pair, computed directly as R · Σ_c e_c² with e_c the part of
//!   ȳ_c − ȳ that the main effects and pairs do not explain (no
//!   cancellation), df = cells − 1 − Σ df_main − Σ df_pair;
//! - residual (replicate error): Σ_c Σ_r (y_cr − ȳ_c)², df = cells · (R − 1);
//! - SS_total = SS_cells + SS_residual = Σ (y − ȳ)².
//!
//! The rows therefore partition SS_total and their shares sum to 1 (to
//! rounding). With R = 1 there is no replicate error: for three or more
//! factors the higher-order interactions are reported as the
//! [`EffectKind::Residual`] row; for one or two factors the top term (the
//! main effect, or the interaction) absorbs the error and there is no
//! residual row.
//!
//! With R = 1 the rows carry shares only (no F, no interval). With R ≥ 2
//! each row but the residual gets an F test against the
//! replicate error, F = (SS/df) / (SS_residual/df_residual), with the upper
//! tail p = I_x(df₂/2, df₁/2) of F(df₁, df₂), x = df₂/(df₂ + df₁F). It
//! assumes independent, normal, homoscedastic errors within the cells; with
//! deterministic simulations (identical replicates, SS_residual = 0) there
//! is no F. With R ≥ 2 a percentile bootstrap gives a confidence interval
//! for each share (see below).
//!
//! **First-order Sobol indices** ([`Estimator::FirstOrderSobol`]): the
//! fallback when the design is not a balanced full factorial (missing
//! cells, unequal replicate counts, or NaN/±∞ values, which are dropped as
//! missing runs; the reason is in [`NotFactorial`]). For every factor,
//! S_i = Var_levels(E[Y | X_i = level]) / Var(Y), both population
//! variances over the finite runs, the first weighted by the number of runs
//! at each level: S_i = Σ_l n_l (ȳ_l − ȳ)² / Σ (y − ȳ)². Main effects only
//! (no interactions, F or CI); the remainder row is 1 − Σ S_i, which is
//! negative when the design confounds factors (their main effects then
//! overlap). For a balanced design S_i equals the main-effect η².
//!
//! # Bootstrap
//!
//! The replicates of every cell are resampled with replacement (R draws out
//! of the R values of the cell, independently per cell), the whole
//! decomposition is recomputed and the shares of every row collected; the
//! interval is the percentile interval at the requested confidence (order
//! statistic (B + 1)·p, interpolated linearly, clamped to the extremes).
//! Random numbers: one `ChaCha8Rng::seed_from_u64(seed)` stream, cells in
//! order, replicates in order, indices drawn by Lemire's unbiased
//! multiply-and-reject on 16-bit chunks of `next_u64` (whole words for more
//! than 2¹⁶ replicates), so the same inputs and seed give bit-identical
//! intervals on every machine.
//!
//! Limits of the interval: the percentile interval does not correct the
//! bias of η² (a main effect's share is too large by about
//! df·σ²/SS_total, the between-cell part of the replicate noise), and
//! resampling R of R values shrinks the replicate variance by (R − 1)/R.
//! Checked by simulation (200 seeded trials, 3 × 3 grid, R = 8, additive
//! effects with shares 4/13 and 3/13 plus unit normal noise): the main
//! effects' intervals cover the population share 92–93 % of the time. The
//! residual row's interval is biased low against the population share
//! σ²/Var(Y) (it covered it in only 58 % of those trials), and a true
//! interaction share of 0 is never covered (shares are > 0): read those
//! intervals as the sampling spread of η², not as intervals for the
//! population quantity.
//!
//! Cost: a replicate costs about runs + cells · (1 + k + k(k − 1)/2) steps
//! for k factors. When B replicates would exceed `BOOTSTRAP_WORK_CAP`
//! steps, B is reduced to what fits, if that is at least
//! `MIN_REDUCED_BOOTSTRAP` ([`BootstrapStatus::Reduced`]); otherwise the
//! bootstrap is skipped ([`BootstrapStatus::TooLarge`], `share_ci = None`):
//! with that many runs the shares are precise anyway. At the cap the
//! bootstrap takes about a second in an optimised build; where dependencies
//! are built without optimisation (the main crate's dev profile), ChaCha8
//! is about 150 times slower and a capped bootstrap can take 30 s or more.
//! A 1,000,000-run grid
//! is decomposed in O(runs · k + cells · k²) time and O(runs + Σ_i a_i +
//! Σ_{i<j} a_i a_j) memory; no design matrix is built.
//!
//! # Numerics and determinism
//!
//! All sums are compensated (Neumaier); deviations are taken from the grand
//! mean before squaring, so a large common offset costs no precision.
//! Everything is sequential in a fixed order (no hash maps), and the only
//! special function is the portable incomplete beta function: results are
//! bit-identical across runs and machines. Values beyond about 10¹⁵⁰ in
//! magnitude may overflow the squares. No function prints or panics.
//!
//! # Functions used from the sibling modules of `stats`
//!
//! - `super::special::beta_inc` (F upper tail),
//! - `super::student_t::t_critical` (confidence interval of a level mean),
//! - `super::describe::neumaier_sum` and its accumulator `Compensated`
//!   (compensated sums).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::describe::{Compensated, neumaier_sum};
use super::special::beta_inc;
use super::student_t::t_critical;

/// Most factors a design may have.
pub const MAX_FACTORS: usize = 64;
/// Most levels one factor may have (bounds the per-level tables).
pub const MAX_LEVELS: usize = 1 << 16;
/// Most entries of a table returned by [`interaction_means`].
pub const MAX_TABLE_ENTRIES: usize = 1 << 24;
/// Default number of bootstrap replicates B.
pub const DEFAULT_BOOTSTRAP: u32 = 999;
/// Default confidence level of the bootstrap intervals (95 %).
pub const DEFAULT_CONFIDENCE: f64 = 0.95;
/// Most work (B × (runs + cells · (1 + k + k(k − 1)/2)) steps) the bootstrap may take.
pub const BOOTSTRAP_WORK_CAP: u64 = 200_000_000;
/// Fewest replicates a reduced bootstrap may use; below, it is skipped.
pub const MIN_REDUCED_BOOTSTRAP: u32 = 199;

/// An argument the importance cannot be computed from. Messages say what
/// was given and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnovaError {
    /// A design without factors.
    #[error("the design has no factors; give at least one factor with 2 or more levels")]
    NoFactors,
    /// More than `MAX_FACTORS` (64) factors.
    #[error("the design has {0} factors; at most {MAX_FACTORS} are allowed")]
    TooManyFactors(usize),
    /// A factor with fewer than 2 levels (it cannot explain anything).
    #[error(
        "factor {index} (`{name}`) has {levels} level(s); a factor needs at least 2 levels (drop constant axes from the design)"
    )]
    TooFewLevels {
        /// 0-based position of the factor in the design.
        index: usize,
        /// Its name.
        name: String,
        /// Its number of levels.
        levels: usize,
    },
    /// A factor with more than `MAX_LEVELS` (65,536) levels.
    #[error("factor {index} (`{name}`) has {levels} levels; at most {MAX_LEVELS} are allowed")]
    TooManyLevels {
        /// 0-based position of the factor in the design.
        index: usize,
        /// Its name.
        name: String,
        /// Its number of levels.
        levels: usize,
    },
    /// A level-index slice whose length is not runs × factors.
    #[error(
        "{len} level indices were given for {runs} values and {factors} factors; give exactly values × factors indices (one row per run, factors in design order)"
    )]
    LevelsLength {
        /// Length of the level-index slice.
        len: usize,
        /// Number of values (runs).
        runs: usize,
        /// Number of factors.
        factors: usize,
    },
    /// A level index not below the factor's number of levels.
    #[error(
        "run {run} has level index {level} on factor {index} (`{name}`), which has {levels} levels (indices 0 to {max})",
        max = levels - 1
    )]
    LevelOutOfRange {
        /// 0-based run (row).
        run: usize,
        /// 0-based factor.
        index: usize,
        /// The factor's name.
        name: String,
        /// The offending level index.
        level: u32,
        /// The factor's number of levels.
        levels: usize,
    },
    /// No runs at all.
    #[error("no runs were given; the importance needs at least 2 runs")]
    NoRuns,
    /// No run with a finite value.
    #[error(
        "none of the {0} values is a finite number; NaN and ±∞ (diverged runs) are dropped and nothing is left"
    )]
    NoFiniteValues(usize),
    /// A confidence level outside (0, 1).
    #[error("confidence level {0} is outside (0, 1); write 95 % as 0.95")]
    Confidence(f64),
    /// A factor index outside the design.
    #[error("factor index {index} is out of range: the design has {factors} factors (indices 0 to {max})", max = factors.saturating_sub(1))]
    FactorIndex {
        /// The offending index.
        index: usize,
        /// Number of factors in the design.
        factors: usize,
    },
    /// An interaction table of a factor with itself.
    #[error("an interaction needs two different factors, got factor {0} twice")]
    SameFactor(usize),
    /// An interaction table larger than `MAX_TABLE_ENTRIES` (2²⁴ cells).
    #[error(
        "the interaction table would have {rows} × {columns} entries; at most {MAX_TABLE_ENTRIES} are allowed"
    )]
    TableTooLarge {
        /// Levels of the first factor.
        rows: usize,
        /// Levels of the second factor.
        columns: usize,
    },
}

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Factor {
    /// Name for reports, e.g. `robot.mass`.
    pub name: String,
    /// Number of levels (≥ 2); runs give their level as an index 0..levels.
    pub levels: usize,
}

/// The factors of a grid sweep, in the order the runs give their levels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Design {
    /// The factors (1 to `MAX_FACTORS`).
    pub factors: Vec<Factor>,
}

/// The runs of a sweep, row-major: run `r` has level index
/// `levels[r * k + i]` on factor `i` (k factors, design order) and the
/// metric value `values[r]` (any unit; NaN/±∞ mark missing runs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Runs<'a> {
    /// Level indices, `values.len() × k` of them.
    pub levels: &'a [u32],
    /// One metric value per run.
    pub values: &'a [f64],
}

/// Options of [`factor_importance`]; `Default` gives B = 999, seed 0 and 95 %.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportanceOptions {
    /// Bootstrap replicates B for the share intervals (default 999; 0 = no
    /// bootstrap). Only used by the full-factorial estimator with R ≥ 2.
    pub bootstrap: u32,
    /// Seed of the bootstrap's `ChaCha8Rng::seed_from_u64`.
    pub seed: u64,
    /// Confidence level of the share intervals, in (0, 1) (default 0.95).
    pub confidence: f64,
}

impl Default for ImportanceOptions {
    fn default() -> Self {
        Self {
            bootstrap: DEFAULT_BOOTSTRAP,
            seed: 0,
            confidence: DEFAULT_CONFIDENCE,
        }
    }
}

/// Why the design is not a balanced full factorial (checked in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NotFactorial {
    /// Some values are NaN or ±∞; those runs were dropped.
    NonFinite {
        /// Number of dropped runs.
        dropped: usize,
    },
    /// Some cells (level combinations) have no run.
    MissingCells {
        /// Cells in the full grid (product of the level counts, saturating).
        expected: u128,
        /// Cells with at least one run.
        observed: usize,
    },
    /// The cells do not all have the same number of runs.
    UnequalReplicates {
        /// Fewest runs in a cell.
        min: usize,
        /// Most runs in a cell.
        max: usize,
    },
}

/// The estimator behind an [`Importance`]; the report must say which.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimator {
    /// Exact ANOVA sums of squares of a balanced full factorial.
    FullFactorial {
        /// Runs per cell R (≥ 1).
        replicates: usize,
    },
    /// First-order Sobol indices from the level means (main effects only).
    FirstOrderSobol {
        /// Why the full-factorial estimator could not be used.
        reason: NotFactorial,
    },
}

/// What one row of the decomposition is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EffectKind {
    /// Main effect of factor `i` (design order).
    Main(usize),
    /// Two-way interaction of factors `i < j`.
    Interaction(usize, usize),
    /// All interactions of three or more factors (full factorial, R ≥ 2,
    /// k ≥ 3).
    HigherOrder,
    /// What remains: the replicate error (R ≥ 2); the higher-order
    /// interactions (R = 1, k ≥ 3); 1 − Σ S_i (Sobol fallback).
    Residual,
}

/// One row of the decomposition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effect {
    /// Which effect.
    pub kind: EffectKind,
    /// Sum of squares (metric unit squared).
    pub ss: f64,
    /// Degrees of freedom (nominal for the Sobol fallback's remainder).
    pub df: f64,
    /// ss / SS_total (0 when SS_total = 0).
    pub share: f64,
    /// F statistic against the replicate error (full factorial, R ≥ 2,
    /// SS_residual > 0; not for the residual row).
    pub f: Option<f64>,
    /// Upper-tail p-value of `f` under F(df, df_residual).
    pub p_value: Option<f64>,
    /// Bootstrap percentile interval (lower, upper) of `share`.
    pub share_ci: Option<(f64, f64)>,
}

/// What became of the bootstrap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BootstrapStatus {
    /// Done with this many replicates (those with SS_total = 0 left out).
    Done {
        /// Replicates behind the intervals.
        replicates: u32,
    },
    /// B reduced to fit `BOOTSTRAP_WORK_CAP` (2·10⁸ steps).
    Reduced {
        /// B asked for.
        requested: u32,
        /// Replicates behind the intervals.
        used: u32,
    },
    /// Skipped: even `MIN_REDUCED_BOOTSTRAP` (199) resamples exceed the cap.
    TooLarge {
        /// Estimated steps of the requested B.
        work: u64,
        /// `BOOTSTRAP_WORK_CAP`.
        cap: u64,
    },
    /// `options.bootstrap` was 0.
    NotRequested,
    /// No replicates to resample: R = 1, or the Sobol fallback.
    NotApplicable,
    /// SS_total = 0: there are no shares to resample.
    ConstantResponse,
}

/// The result of [`factor_importance`].
#[derive(Debug, Clone, PartialEq)]
pub struct Importance {
    /// Which estimator was used (and why, for the fallback).
    pub estimator: Estimator,
    /// Rows in canonical order: main effects in factor order, pairs (i < j)
    /// in lexicographic order, then higher-order, then residual. Rows
    /// with no degrees of freedom are left out.
    pub effects: Vec<Effect>,
    /// Σ (y − ȳ)² over the runs used (metric unit squared).
    pub total_ss: f64,
    /// Runs used (finite values).
    pub n: usize,
    /// SS_total = 0 (all values equal): every share is reported as 0, with
    /// no F and no interval.
    pub constant_response: bool,
    /// What became of the bootstrap.
    pub bootstrap: BootstrapStatus,
}

/// Mean of the metric over the runs at one level of one factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelMean {
    /// Finite runs at the level.
    pub n: usize,
    /// Their mean (metric unit); `None` without runs.
    pub mean: Option<f64>,
    /// t interval of the mean across these runs, x̄ ± t_{(1+c)/2, n−1} s/√n;
    /// `None` for n < 2.
    pub ci: Option<(f64, f64)>,
}

/// Display name of an effect: the factor's name, two names joined by
/// " × ", "higher-order interactions" or "residual" (`factor #i` for an
/// index outside the design).
pub fn effect_name(design: &Design, kind: EffectKind) -> String {
    let name = |i: usize| {
        design
            .factors
            .get(i)
            .map_or_else(|| format!("factor #{i}"), |f| f.name.clone())
    };
    match kind {
        EffectKind::Main(i) => name(i),
        EffectKind::Interaction(i, j) => format!("{} × {}", name(i), name(j)),
        EffectKind::HigherOrder => "higher-order interactions".to_string(),
        EffectKind::Residual => "residual".to_string(),
    }
}

/// Main effects, two-way interactions and the remainder as shares of the
/// total variance of the runs' values, by the exact ANOVA of a balanced
/// full factorial or, where the design is not one, by first-order Sobol
/// indices (see the module documentation).
///
/// Errors: an invalid design or runs ([`AnovaError`]), a confidence level
/// outside (0, 1), no runs, or no finite value.
pub fn factor_importance(
    design: &Design,
    runs: Runs<'_>,
    options: &ImportanceOptions,
) -> Result<Importance, AnovaError> {
    importance_with_cap(design, runs, options, BOOTSTRAP_WORK_CAP)
}

/// [`factor_importance`] with the bootstrap's work cap as a parameter.
fn importance_with_cap(
    design: &Design,
    runs: Runs<'_>,
    options: &ImportanceOptions,
    cap: u64,
) -> Result<Importance, AnovaError> {
    let levels = validate(design, runs)?;
    if !(options.confidence > 0.0 && options.confidence < 1.0) {
        return Err(AnovaError::Confidence(options.confidence));
    }
    if runs.values.is_empty() {
        return Err(AnovaError::NoRuns);
    }
    let finite = runs.values.iter().filter(|v| v.is_finite()).count();
    if finite == 0 {
        return Err(AnovaError::NoFiniteValues(runs.values.len()));
    }
    if finite < runs.values.len() {
        let reason = NotFactorial::NonFinite {
            dropped: runs.values.len() - finite,
        };
        return Ok(sobol(&levels, runs, reason));
    }
    match check_balance(&levels, runs) {
        Err(reason) => Ok(sobol(&levels, runs, reason)),
        Ok((layout, replicates)) => Ok(full_factorial(&layout, runs, replicates, options, cap)),
    }
}

/// Per factor, per level: the mean of the finite runs at that level and a
/// t confidence interval at level `confidence` (e.g. 0.95) across those
/// runs (not across cell means: the other factors' effects count as part
/// of the spread). NaN/±∞ values are skipped.
pub fn main_effect_means(
    design: &Design,
    runs: Runs<'_>,
    confidence: f64,
) -> Result<Vec<Vec<LevelMean>>, AnovaError> {
    let levels = validate(design, runs)?;
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(AnovaError::Confidence(confidence));
    }
    let k = levels.len();
    Ok((0..k)
        .map(|i| {
            let at = |r: usize| runs.levels[r * k + i] as usize;
            let (counts, means) = group_means(levels[i], runs.values, at);
            let mut squares = vec![Compensated::default(); levels[i]];
            let mut linear = vec![Compensated::default(); levels[i]];
            for (r, &y) in runs.values.iter().enumerate() {
                if let (true, Some(m)) = (y.is_finite(), means[at(r)]) {
                    squares[at(r)].add((y - m) * (y - m));
                    linear[at(r)].add(y - m);
                }
            }
            (0..levels[i])
                .map(|l| level_mean(counts[l], means[l], squares[l], linear[l], confidence))
                .collect()
        })
        .collect())
}

/// The table of marginal means of the finite runs at level `a` of factor
/// `i` and level `b` of factor `j` (rows a, columns b; metric unit);
/// `None` where no finite run has that pair of levels.
pub fn interaction_means(
    design: &Design,
    runs: Runs<'_>,
    i: usize,
    j: usize,
) -> Result<Vec<Vec<Option<f64>>>, AnovaError> {
    let levels = validate(design, runs)?;
    let k = levels.len();
    for index in [i, j] {
        if index >= k {
            return Err(AnovaError::FactorIndex { index, factors: k });
        }
    }
    if i == j {
        return Err(AnovaError::SameFactor(i));
    }
    let (rows, columns) = (levels[i], levels[j]);
    if rows.saturating_mul(columns) > MAX_TABLE_ENTRIES {
        return Err(AnovaError::TableTooLarge { rows, columns });
    }
    let at = |r: usize| runs.levels[r * k + i] as usize * columns + runs.levels[r * k + j] as usize;
    let (_, means) = group_means(rows * columns, runs.values, at);
    Ok(means.chunks(columns).map(<[_]>::to_vec).collect())
}

// ---------------------------------------------------------------------------
// Validation and the balance check.

/// Checks the design and the runs' shape and level indices; returns the
/// level counts.
fn validate(design: &Design, runs: Runs<'_>) -> Result<Vec<usize>, AnovaError> {
    let k = design.factors.len();
    if k == 0 {
        return Err(AnovaError::NoFactors);
    }
    if k > MAX_FACTORS {
        return Err(AnovaError::TooManyFactors(k));
    }
    for (index, factor) in design.factors.iter().enumerate() {
        let problem = if factor.levels < 2 {
            AnovaError::TooFewLevels {
                index,
                name: factor.name.clone(),
                levels: factor.levels,
            }
        } else if factor.levels > MAX_LEVELS {
            AnovaError::TooManyLevels {
                index,
                name: factor.name.clone(),
                levels: factor.levels,
            }
        } else {
            continue;
        };
        return Err(problem);
    }
    let n = runs.values.len();
    if n.checked_mul(k) != Some(runs.levels.len()) {
        return Err(AnovaError::LevelsLength {
            len: runs.levels.len(),
            runs: n,
            factors: k,
        });
    }
    for (run, row) in runs.levels.chunks_exact(k).enumerate() {
        for (index, (&level, factor)) in row.iter().zip(&design.factors).enumerate() {
            if level as usize >= factor.levels {
                return Err(AnovaError::LevelOutOfRange {
                    run,
                    index,
                    name: factor.name.clone(),
                    level,
                    levels: factor.levels,
                });
            }
        }
    }
    Ok(design.factors.iter().map(|f| f.levels).collect())
}

/// The cell layout and R when every cell has the same number R ≥ 1 of runs
/// (values already known finite), else why not.
fn check_balance(levels: &[usize], runs: Runs<'_>) -> Result<(Layout, usize), NotFactorial> {
    let n = runs.values.len();
    let expected = levels
        .iter()
        .fold(1u128, |p, &l| p.saturating_mul(l as u128));
    let cells = match usize::try_from(expected) {
        Ok(cells) if cells <= n => cells,
        _ => {
            return Err(NotFactorial::MissingCells {
                expected,
                observed: distinct_rows(runs.levels, levels.len()),
            });
        }
    };
    let layout = Layout::new(levels, cells);
    let mut counts = vec![0usize; cells];
    for row in runs.levels.chunks_exact(levels.len()) {
        counts[layout.cell_of(row)] += 1;
    }
    let observed = counts.iter().filter(|&&c| c > 0).count();
    if observed < cells {
        return Err(NotFactorial::MissingCells { expected, observed });
    }
    let min = counts.iter().copied().min().unwrap_or(0);
    let max = counts.iter().copied().max().unwrap_or(0);
    if min != max {
        return Err(NotFactorial::UnequalReplicates { min, max });
    }
    Ok((layout, min))
}

/// Number of distinct level rows (cells with runs), by sorting row indices.
fn distinct_rows(levels: &[u32], k: usize) -> usize {
    let row = |r: usize| &levels[r * k..(r + 1) * k];
    let mut order: Vec<usize> = (0..levels.len() / k).collect();
    order.sort_unstable_by(|&a, &b| row(a).cmp(row(b)));
    let mut distinct = usize::from(!order.is_empty());
    for pair in order.windows(2) {
        if row(pair[0]) != row(pair[1]) {
            distinct += 1;
        }
    }
    distinct
}

// ---------------------------------------------------------------------------
// Group means.

/// Counts and means of the finite values per group `group(run)` ∈ 0..groups,
/// each mean refined by one correction pass (x̄ += Σ(y − x̄)/n); `None` for
/// an empty group.
fn group_means(
    groups: usize,
    values: &[f64],
    group: impl Fn(usize) -> usize,
) -> (Vec<usize>, Vec<Option<f64>>) {
    let mut counts = vec![0usize; groups];
    let mut sums = vec![Compensated::default(); groups];
    for (r, &y) in values.iter().enumerate().filter(|(_, y)| y.is_finite()) {
        counts[group(r)] += 1;
        sums[group(r)].add(y);
    }
    let mut means: Vec<Option<f64>> = sums
        .iter()
        .zip(&counts)
        .map(|(s, &n)| (n > 0).then(|| s.value() / n as f64))
        .collect();
    let mut corrections = vec![Compensated::default(); groups];
    for (r, &y) in values.iter().enumerate().filter(|(_, y)| y.is_finite()) {
        if let Some(m) = means[group(r)] {
            corrections[group(r)].add(y - m);
        }
    }
    for ((mean, correction), &n) in means.iter_mut().zip(&corrections).zip(&counts) {
        if let Some(m) = mean {
            *m += correction.value() / n as f64;
        }
    }
    (counts, means)
}

/// A [`LevelMean`] from n, the mean, Σ(y − m)² and Σ(y − m).
fn level_mean(
    n: usize,
    mean: Option<f64>,
    squares: Compensated,
    linear: Compensated,
    confidence: f64,
) -> LevelMean {
    let ci = mean.filter(|_| n >= 2).and_then(|m| {
        let nf = n as f64;
        let ss = (squares.value() - linear.value() * linear.value() / nf).max(0.0);
        let se = (ss / (nf - 1.0)).sqrt() / nf.sqrt();
        let t = t_critical(confidence, nf - 1.0).ok()?;
        Some((m - t * se, m + t * se))
    });
    LevelMean { n, mean, ci }
}

/// Mean of a block and Σ(y − ȳ)² (corrected two-pass: Σ(y − m)² −
/// (Σ(y − m))²/n, so a constant block has 0 exactly).
fn mean_and_ss(block: &[f64]) -> (f64, f64) {
    let n = block.len() as f64;
    let mean = neumaier_sum(block.iter().copied()) / n;
    let mut squares = Compensated::default();
    let mut linear = Compensated::default();
    for &y in block {
        squares.add((y - mean) * (y - mean));
        linear.add(y - mean);
    }
    let ss = squares.value() - linear.value() * linear.value() / n;
    (mean + linear.value() / n, ss.max(0.0))
}

// ---------------------------------------------------------------------------
// The first-order Sobol fallback.

/// First-order Sobol indices over the finite runs (at least one).
fn sobol(levels: &[usize], runs: Runs<'_>, reason: NotFactorial) -> Importance {
    let k = levels.len();
    let finite: Vec<f64> = runs
        .values
        .iter()
        .copied()
        .filter(|y| y.is_finite())
        .collect();
    let n = finite.len();
    let (grand, total_ss) = mean_and_ss(&finite);
    let constant = total_ss <= 0.0;
    let mut effects = Vec::with_capacity(k + 1);
    for (i, &count) in levels.iter().enumerate() {
        let (counts, means) = group_means(count, runs.values, |r| runs.levels[r * k + i] as usize);
        let mut ss = Compensated::default();
        for (&n_l, mean) in counts.iter().zip(&means) {
            if let Some(m) = mean {
                ss.add(n_l as f64 * (m - grand) * (m - grand));
            }
        }
        let observed = counts.iter().filter(|&&c| c > 0).count();
        effects.push(plain_effect(
            EffectKind::Main(i),
            ss.value(),
            observed.saturating_sub(1) as f64,
        ));
    }
    let explained = neumaier_sum(effects.iter().map(|e| e.ss));
    let df_explained: f64 = effects.iter().map(|e| e.df).sum();
    effects.push(plain_effect(
        EffectKind::Residual,
        total_ss - explained,
        (n as f64 - 1.0) - df_explained,
    ));
    set_shares(&mut effects, total_ss);
    Importance {
        estimator: Estimator::FirstOrderSobol { reason },
        effects,
        total_ss,
        n,
        constant_response: constant,
        bootstrap: BootstrapStatus::NotApplicable,
    }
}

/// An effect with its SS and df only.
fn plain_effect(kind: EffectKind, ss: f64, df: f64) -> Effect {
    Effect {
        kind,
        ss,
        df,
        share: 0.0,
        f: None,
        p_value: None,
        share_ci: None,
    }
}

/// share = ss / total (0 for total = 0).
fn set_shares(effects: &mut [Effect], total_ss: f64) {
    for effect in effects {
        effect.share = if total_ss > 0.0 {
            effect.ss / total_ss
        } else {
            0.0
        };
    }
}

// ---------------------------------------------------------------------------
// The balanced full factorial.

/// The grid's cells (row-major, last factor fastest) and the offsets of the
/// flat per-level and per-level-pair tables.
#[derive(Debug)]
struct Layout {
    levels: Vec<usize>,
    cells: usize,
    main_offsets: Vec<usize>,
    main_len: usize,
    pairs: Vec<(usize, usize)>,
    pair_offsets: Vec<usize>,
    pair_len: usize,
}

impl Layout {
    fn new(levels: &[usize], cells: usize) -> Self {
        let k = levels.len();
        let mut main_offsets = Vec::with_capacity(k);
        let mut main_len = 0;
        for &l in levels {
            main_offsets.push(main_len);
            main_len += l;
        }
        let mut pairs = Vec::new();
        let mut pair_offsets = Vec::new();
        let mut pair_len = 0;
        for i in 0..k {
            for j in i + 1..k {
                pairs.push((i, j));
                pair_offsets.push(pair_len);
                pair_len += levels[i] * levels[j];
            }
        }
        Self {
            levels: levels.to_vec(),
            cells,
            main_offsets,
            main_len,
            pairs,
            pair_offsets,
            pair_len,
        }
    }

    fn cell_of(&self, row: &[u32]) -> usize {
        row.iter()
            .zip(&self.levels)
            .fold(0, |cell, (&l, &count)| cell * count + l as usize)
    }

    /// Steps of one bootstrap replicate (see the module documentation).
    fn replicate_work(&self, n: usize) -> u64 {
        let k = self.levels.len() as u64;
        n as u64 + self.cells as u64 * (1 + k + k * k.saturating_sub(1) / 2)
    }

    /// Rows and their df, in canonical order, for R runs per cell.
    fn rows(&self, replicates: usize) -> Vec<(EffectKind, f64)> {
        let k = self.levels.len();
        let df_main: Vec<usize> = self.levels.iter().map(|l| l - 1).collect();
        let mut rows: Vec<(EffectKind, f64)> = (0..k)
            .map(|i| (EffectKind::Main(i), df_main[i] as f64))
            .collect();
        let mut df_higher = self.cells - 1 - df_main.iter().sum::<usize>();
        for &(i, j) in &self.pairs {
            let df = df_main[i] * df_main[j];
            df_higher -= df;
            rows.push((EffectKind::Interaction(i, j), df as f64));
        }
        if k >= 3 {
            let kind = if replicates >= 2 {
                EffectKind::HigherOrder
            } else {
                EffectKind::Residual
            };
            rows.push((kind, df_higher as f64));
        }
        if replicates >= 2 {
            let df = self.cells * (replicates - 1);
            rows.push((EffectKind::Residual, df as f64));
        }
        rows
    }
}

/// Sums of squares from the cell means (R runs per cell).
#[derive(Debug)]
struct CellSums {
    main: Vec<f64>,
    pair: Vec<f64>,
    /// Interactions of three or more factors (0 for k ≤ 2).
    higher: f64,
    /// R Σ_c (ȳ_c − ȳ)².
    cells: f64,
}

impl CellSums {
    /// The SS of the rows of [`Layout::rows`], given the within-cell SS.
    fn row_ss(&self, within: f64, replicates: usize) -> Vec<f64> {
        let mut ss: Vec<f64> = self.main.iter().chain(&self.pair).copied().collect();
        if self.main.len() >= 3 {
            ss.push(self.higher);
        }
        if replicates >= 2 {
            ss.push(within);
        }
        ss
    }
}

/// Reusable tables of [`decompose`].
struct Workspace {
    main: Vec<Compensated>,
    pair: Vec<Compensated>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    odometer: Vec<usize>,
}

impl Workspace {
    fn new(layout: &Layout) -> Self {
        Self {
            main: vec![Compensated::default(); layout.main_len],
            pair: vec![Compensated::default(); layout.pair_len],
            alpha: vec![0.0; layout.main_len],
            beta: vec![0.0; layout.pair_len],
            odometer: vec![0; layout.levels.len()],
        }
    }

    fn reset(&mut self) {
        self.main.fill(Compensated::default());
        self.pair.fill(Compensated::default());
        self.odometer.fill(0);
    }

    /// Steps the odometer of level indices to the next cell (last fastest).
    fn advance(&mut self, levels: &[usize]) {
        for (digit, &count) in self.odometer.iter_mut().zip(levels).rev() {
            *digit += 1;
            if *digit < count {
                return;
            }
            *digit = 0;
        }
    }
}

/// The exact balanced decomposition of the cell means (see the module
/// documentation): one pass for the marginal sums of the deviations
/// d_c = ȳ_c − ȳ, one (k ≥ 3) for the higher-order remainder e_c.
fn decompose(
    layout: &Layout,
    cell_means: &[f64],
    replicates: usize,
    ws: &mut Workspace,
) -> CellSums {
    let levels = &layout.levels;
    let k = levels.len();
    let cells = layout.cells as f64;
    let r = replicates as f64;
    let grand = neumaier_sum(cell_means.iter().copied()) / cells;
    ws.reset();
    let mut dev = Compensated::default();
    let mut dev2 = Compensated::default();
    for &mean in cell_means {
        let d = mean - grand;
        dev.add(d);
        dev2.add(d * d);
        accumulate_cell(layout, ws, d);
        ws.advance(levels);
    }
    // δ = mean of the d_c (0 up to rounding): ȳ is ȳ + δ exactly.
    let delta = dev.value() / cells;
    let mut main = Vec::with_capacity(k);
    for (&count, &offset) in levels.iter().zip(&layout.main_offsets) {
        let per_level = cells / count as f64;
        let range = offset..offset + count;
        let mut ss = Compensated::default();
        for slot in range {
            let alpha = ws.main[slot].value() / per_level - delta;
            ws.alpha[slot] = alpha;
            ss.add(alpha * alpha);
        }
        main.push(r * per_level * ss.value());
    }
    let mut pair = Vec::with_capacity(layout.pairs.len());
    for (p, &(i, j)) in layout.pairs.iter().enumerate() {
        let per_pair = cells / (levels[i] * levels[j]) as f64;
        let mut ss = Compensated::default();
        for a in 0..levels[i] {
            let alpha_a = ws.alpha[layout.main_offsets[i] + a];
            for b in 0..levels[j] {
                let slot = layout.pair_offsets[p] + a * levels[j] + b;
                let alpha_b = ws.alpha[layout.main_offsets[j] + b];
                let beta = ws.pair[slot].value() / per_pair - alpha_a - alpha_b - delta;
                ws.beta[slot] = beta;
                ss.add(beta * beta);
            }
        }
        pair.push(r * per_pair * ss.value());
    }
    let higher = if k >= 3 {
        r * higher_order_ss(layout, cell_means, grand, delta, ws)
    } else {
        0.0
    };
    let cells_ss = r * (dev2.value() - cells * delta * delta).max(0.0);
    CellSums {
        main,
        pair,
        higher,
        cells: cells_ss,
    }
}

/// Adds the deviation `d` of the odometer's cell to its per-level and
/// per-level-pair sums.
fn accumulate_cell(layout: &Layout, ws: &mut Workspace, d: f64) {
    let levels = &layout.levels;
    for (i, &digit) in ws.odometer.iter().enumerate() {
        ws.main[layout.main_offsets[i] + digit].add(d);
    }
    for (p, &(i, j)) in layout.pairs.iter().enumerate() {
        let slot = layout.pair_offsets[p] + ws.odometer[i] * levels[j] + ws.odometer[j];
        ws.pair[slot].add(d);
    }
}

/// Σ_c e_c² with e_c = (ȳ_c − ȳ − δ) − Σ_i α_i − Σ_{i<j} αβ_ij (α, αβ in
/// `ws`; ȳ + δ the exact grand mean).
fn higher_order_ss(
    layout: &Layout,
    cell_means: &[f64],
    grand: f64,
    delta: f64,
    ws: &mut Workspace,
) -> f64 {
    let levels = &layout.levels;
    ws.odometer.fill(0);
    let mut ss = Compensated::default();
    for &mean in cell_means {
        let mut explained = Compensated::default();
        for (i, &digit) in ws.odometer.iter().enumerate() {
            explained.add(ws.alpha[layout.main_offsets[i] + digit]);
        }
        for (p, &(i, j)) in layout.pairs.iter().enumerate() {
            let slot = layout.pair_offsets[p] + ws.odometer[i] * levels[j] + ws.odometer[j];
            explained.add(ws.beta[slot]);
        }
        let e = ((mean - grand) - delta) - explained.value();
        ss.add(e * e);
        ws.advance(levels);
    }
    ss.value()
}

/// The runs' values grouped by cell (R consecutive values per cell, in run
/// order within a cell).
fn group_by_cell(layout: &Layout, runs: Runs<'_>, replicates: usize) -> Vec<f64> {
    let k = layout.levels.len();
    let mut filled = vec![0usize; layout.cells];
    let mut grouped = vec![0.0; runs.values.len()];
    for (row, &y) in runs.levels.chunks_exact(k).zip(runs.values) {
        let cell = layout.cell_of(row);
        grouped[cell * replicates + filled[cell]] = y;
        filled[cell] += 1;
    }
    grouped
}

/// Cell means and the within-cell SS of grouped values.
fn cell_stats(grouped: &[f64], replicates: usize, means: &mut [f64]) -> f64 {
    let mut within = Compensated::default();
    for (block, mean) in grouped.chunks_exact(replicates).zip(means.iter_mut()) {
        let (m, ss) = mean_and_ss(block);
        *mean = m;
        within.add(ss);
    }
    within.value()
}

/// The full-factorial estimate (layout checked balanced with R runs/cell).
fn full_factorial(
    layout: &Layout,
    runs: Runs<'_>,
    replicates: usize,
    options: &ImportanceOptions,
    cap: u64,
) -> Importance {
    let grouped = group_by_cell(layout, runs, replicates);
    let mut means = vec![0.0; layout.cells];
    let within = cell_stats(&grouped, replicates, &mut means);
    let mut ws = Workspace::new(layout);
    let sums = decompose(layout, &means, replicates, &mut ws);
    let total_ss = sums.cells + within;
    let constant = total_ss <= 0.0;
    let rows = layout.rows(replicates);
    let ss = sums.row_ss(within, replicates);
    let mut effects: Vec<Effect> = rows
        .iter()
        .zip(&ss)
        .map(|(&(kind, df), &ss)| plain_effect(kind, ss, df))
        .collect();
    set_shares(&mut effects, total_ss);
    if replicates >= 2 && !constant {
        add_f_tests(&mut effects);
    }
    let bootstrap = if constant {
        BootstrapStatus::ConstantResponse
    } else if replicates < 2 {
        BootstrapStatus::NotApplicable
    } else if options.bootstrap == 0 {
        BootstrapStatus::NotRequested
    } else {
        let (status, intervals) = bootstrap(layout, &grouped, replicates, options, cap, &mut ws);
        for (effect, ci) in effects.iter_mut().zip(intervals) {
            effect.share_ci = ci;
        }
        status
    };
    Importance {
        estimator: Estimator::FullFactorial { replicates },
        effects,
        total_ss,
        n: runs.values.len(),
        constant_response: constant,
        bootstrap,
    }
}

/// F and p of every row against the last row (the replicate error), when
/// that error is > 0.
fn add_f_tests(effects: &mut [Effect]) {
    let Some((error, tested)) = effects.split_last_mut() else {
        return;
    };
    if !(error.ss > 0.0 && error.df > 0.0) {
        return;
    }
    let mean_square_error = error.ss / error.df;
    for effect in tested {
        let f = (effect.ss / effect.df) / mean_square_error;
        effect.f = Some(f);
        effect.p_value = Some(f_upper_tail(f, effect.df, error.df));
    }
}

/// P(F > f) under F(df1, df2): I_x(df2/2, df1/2) with x = df2/(df2 + df1 f)
/// and 1 − x = df1 f/(df2 + df1 f) passed without cancellation.
fn f_upper_tail(f: f64, df1: f64, df2: f64) -> f64 {
    if f <= 0.0 {
        return 1.0;
    }
    if f == f64::INFINITY {
        return 0.0;
    }
    let scaled = df1 * f;
    let denominator = df2 + scaled;
    beta_inc(
        0.5 * df2,
        0.5 * df1,
        df2 / denominator,
        scaled / denominator,
    )
}

/// Unbiased uniform indices from one `ChaCha8Rng` stream by Lemire's
/// multiply-and-reject ("Fast random integer generation in an interval",
/// ACM TOMS 2019), on 16-bit chunks of `next_u64` (low chunk first) for
/// n ≤ 2¹⁶, on whole `next_u64` words above: four draws per generated word
/// for the usual replicate counts (ChaCha8 dominates the bootstrap's cost,
/// by far in builds where dependencies are not optimised).
struct IndexDraws {
    rng: ChaCha8Rng,
    word: u64,
    chunks_left: u32,
}

impl IndexDraws {
    fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            word: 0,
            chunks_left: 0,
        }
    }

    fn chunk(&mut self) -> u64 {
        if self.chunks_left == 0 {
            self.word = self.rng.next_u64();
            self.chunks_left = 4;
        }
        let chunk = self.word & 0xFFFF;
        self.word >>= 16;
        self.chunks_left -= 1;
        chunk
    }

    /// A uniform index in 0..n, n ≥ 1.
    fn below(&mut self, n: u64) -> u64 {
        const CHUNK: u64 = 1 << 16;
        if n > CHUNK {
            let mut product = u128::from(self.rng.next_u64()) * u128::from(n);
            if (product as u64) < n {
                let threshold = n.wrapping_neg() % n;
                while (product as u64) < threshold {
                    product = u128::from(self.rng.next_u64()) * u128::from(n);
                }
            }
            return (product >> 64) as u64;
        }
        let mut product = self.chunk() * n;
        if product % CHUNK < n {
            let threshold = (CHUNK - n) % n;
            while product % CHUNK < threshold {
                product = self.chunk() * n;
            }
        }
        product / CHUNK
    }
}

/// How many replicates the cap allows, and the status if not all.
fn bootstrap_plan(
    layout: &Layout,
    n: usize,
    requested: u32,
    cap: u64,
) -> Result<u32, BootstrapStatus> {
    let per_replicate = layout.replicate_work(n).max(1);
    let work = per_replicate.saturating_mul(u64::from(requested));
    if work <= cap {
        return Ok(requested);
    }
    let fits = cap / per_replicate;
    if fits >= u64::from(MIN_REDUCED_BOOTSTRAP) {
        Ok(fits as u32)
    } else {
        Err(BootstrapStatus::TooLarge { work, cap })
    }
}

/// Percentile intervals of every row's share by resampling the replicates
/// within each cell.
fn bootstrap(
    layout: &Layout,
    grouped: &[f64],
    replicates: usize,
    options: &ImportanceOptions,
    cap: u64,
    ws: &mut Workspace,
) -> (BootstrapStatus, Vec<Option<(f64, f64)>>) {
    let rows = layout.rows(replicates).len();
    let b = match bootstrap_plan(layout, grouped.len(), options.bootstrap, cap) {
        Ok(b) => b,
        Err(status) => return (status, vec![None; rows]),
    };
    let mut draws = IndexDraws::new(options.seed);
    let mut shares: Vec<Vec<f64>> = vec![Vec::with_capacity(b as usize); rows];
    let mut sample = vec![0.0; grouped.len()];
    let mut means = vec![0.0; layout.cells];
    for _ in 0..b {
        for (cell, out) in grouped
            .chunks_exact(replicates)
            .zip(sample.chunks_exact_mut(replicates))
        {
            for slot in out {
                *slot = cell[draws.below(replicates as u64) as usize];
            }
        }
        let within = cell_stats(&sample, replicates, &mut means);
        let sums = decompose(layout, &means, replicates, ws);
        let total = sums.cells + within;
        if total > 0.0 {
            for (row, ss) in shares.iter_mut().zip(sums.row_ss(within, replicates)) {
                row.push(ss / total);
            }
        }
    }
    let used = shares.first().map_or(0, Vec::len) as u32;
    let intervals = shares
        .iter_mut()
        .map(|row| percentile_interval(row, options.confidence))
        .collect();
    let status = if b < options.bootstrap {
        BootstrapStatus::Reduced {
            requested: options.bootstrap,
            used,
        }
    } else {
        BootstrapStatus::Done { replicates: used }
    };
    (status, intervals)
}

/// The percentile interval at level `confidence` of `values` (sorted in
/// place): the order statistics at (B + 1)(1 ∓ c)/2, interpolated linearly
/// and clamped to the extremes (Hyndman & Fan type 6); `None` if empty.
fn percentile_interval(values: &mut [f64], confidence: f64) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    values.sort_unstable_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - confidence);
    Some((
        quantile_sorted(values, tail),
        quantile_sorted(values, 1.0 - tail),
    ))
}

/// Type-6 quantile of sorted values: position h = (B + 1) p (1-based),
/// snapped to the nearest integer within 10⁻⁹ (so that B = 999 at 95 %
/// takes the 25th and 975th values exactly, despite 0.025's rounding).
fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let count = sorted.len();
    let mut h = (count + 1) as f64 * p;
    if (h - h.round()).abs() <= 1e-9 * h.abs() {
        h = h.round();
    }
    let h = h.clamp(1.0, count as f64);
    let below = h.floor();
    let index = below as usize - 1;
    let fraction = h - below;
    match sorted.get(index + 1) {
        Some(&next) if fraction > 0.0 => sorted[index] + fraction * (next - sorted[index]),
        _ => sorted[index],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::{assert_rel, normal_pair};

    /// A design with factors named f0, f1, … of the given level counts.
    fn design(levels: &[usize]) -> Design {
        Design {
            factors: levels
                .iter()
                .enumerate()
                .map(|(i, &levels)| Factor {
                    name: format!("f{i}"),
                    levels,
                })
                .collect(),
        }
    }

    /// The full grid, cells row-major (last factor fastest), `r` replicates
    /// per cell (fastest of all); `value(levels, run index)`.
    fn grid(
        levels: &[usize],
        r: usize,
        mut value: impl FnMut(&[u32], usize) -> f64,
    ) -> (Vec<u32>, Vec<f64>) {
        let cells: usize = levels.iter().product();
        let mut rows = Vec::new();
        let mut values = Vec::new();
        let mut digits = vec![0u32; levels.len()];
        for _ in 0..cells {
            for _ in 0..r {
                values.push(value(&digits, values.len()));
                rows.extend_from_slice(&digits);
            }
            for (d, &l) in digits.iter_mut().zip(levels).rev() {
                *d += 1;
                if (*d as usize) < l {
                    break;
                }
                *d = 0;
            }
        }
        (rows, values)
    }

    fn runs<'a>(data: &'a (Vec<u32>, Vec<f64>)) -> Runs<'a> {
        Runs {
            levels: &data.0,
            values: &data.1,
        }
    }

    fn no_bootstrap() -> ImportanceOptions {
        ImportanceOptions {
            bootstrap: 0,
            ..ImportanceOptions::default()
        }
    }

    fn kinds(importance: &Importance) -> Vec<EffectKind> {
        importance.effects.iter().map(|e| e.kind).collect()
    }

    fn share_sum(importance: &Importance) -> f64 {
        importance.effects.iter().map(|e| e.share).sum()
    }

    /// Values of the hand-computed 2 × 3 example, R = 2 (A slow, B, replicate fastest).
    const TWO_BY_THREE: [f64; 12] = [
        2.0, 4.0, 5.0, 7.0, 8.0, 10.0, 6.0, 8.0, 7.0, 11.0, 9.0, 13.0,
    ];

    fn two_by_three() -> (Vec<u32>, Vec<f64>) {
        grid(&[2, 3], 2, |_, i| TWO_BY_THREE[i])
    }

    #[test]
    fn two_by_three_by_hand() {
        // Cells (A, B): (0,0) {2, 4} → 3, (0,1) {5, 7} → 6, (0,2) {8, 10} → 9,
        //               (1,0) {6, 8} → 7, (1,1) {7, 11} → 9, (1,2) {9, 13} → 11.
        // Grand mean 90/12 = 7.5; A means 6, 9; B means 5, 7.5, 10.
        // SS_A = 3·2·((6 − 7.5)² + (9 − 7.5)²) = 27, df 1.
        // SS_B = 2·2·((5 − 7.5)² + 0 + (10 − 7.5)²) = 50, df 2.
        // AB residuals ȳ_ab − ȳ_a − ȳ_b + ȳ: −½, 0, ½, ½, 0, −½ → SS_AB = 2·1 = 2, df 2.
        // SS_E: 2 + 2 + 2 + 2 + 8 + 8 = 24, df 6 → MS_E = 4. SS_total = 103
        // (Σ(y − 7.5)² directly: 30.25 + 12.25 + 6.25 + .25 + .25 + 6.25 + 2.25
        //  + .25 + .25 + 12.25 + 2.25 + 30.25 = 103).
        // F_A = 27/4 = 6.75, F_B = 25/4 = 6.25, F_AB = 1/4 = 0.25.
        // p: F(1, 6) tail at 6.75 from SciPy 1.17.1 (f.sf) = 0.04076740686322287;
        // F(2, ν) tail is (1 + 2F/ν)^(−ν/2): (12/37)³ and (12/13)³ = 1728/2197.
        let data = two_by_three();
        let got = factor_importance(&design(&[2, 3]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(got.estimator, Estimator::FullFactorial { replicates: 2 });
        assert_eq!(
            kinds(&got),
            [
                EffectKind::Main(0),
                EffectKind::Main(1),
                EffectKind::Interaction(0, 1),
                EffectKind::Residual
            ]
        );
        assert_rel(got.total_ss, 103.0, 1e-15, "SS_total");
        let want = [
            (27.0, 1.0, Some(6.75), Some(0.04076740686322287)),
            (50.0, 2.0, Some(6.25), Some((12.0f64 / 37.0).powi(3))),
            (2.0, 2.0, Some(0.25), Some(1728.0 / 2197.0)),
            (24.0, 6.0, None, None),
        ];
        for (effect, (ss, df, f, p)) in got.effects.iter().zip(want) {
            assert_rel(effect.ss, ss, 1e-14, "SS");
            assert_eq!(effect.df, df);
            assert_rel(effect.share, ss / 103.0, 1e-14, "share");
            assert_eq!(effect.f.is_some(), f.is_some());
            if let (Some(got_f), Some(f), Some(got_p), Some(p)) = (effect.f, f, effect.p_value, p) {
                assert_rel(got_f, f, 1e-14, "F");
                assert_rel(got_p, p, 1e-13, "p");
            }
            assert_eq!(effect.share_ci, None);
        }
        assert_eq!(got.bootstrap, BootstrapStatus::NotRequested);
        assert!(!got.constant_response);
    }

    /// y of the statsmodels check (statsmodels_check.py): 3 × 4 × 2, R = 3.
    fn three_way() -> (Vec<u32>, Vec<f64>) {
        grid(&[3, 4, 2], 3, |l, i| {
            let (a, b, c) = (f64::from(l[0]), f64::from(l[1]), f64::from(l[2]));
            1.0 + 0.5 * a + 0.2 * b * b + 0.1 * a * b + 0.3 * a * c - 0.15 * b * c
                + 0.08 * a * b * c
                + 0.4 * (7.0 * i as f64).sin()
        })
    }

    #[test]
    fn three_way_against_statsmodels() {
        // statsmodels 0.15.0: ols('y ~ C(a)*C(b)*C(c)') + anova_lm(typ=2)
        // (typ=1 identical, balanced); see statsmodels_check.py.
        // (SS, df, F, PR(>F)).
        let want = [
            (
                EffectKind::Main(0),
                32.82779784935803,
                2.0,
                438.4279672274724,
                1.4588532067803523e-31,
            ),
            (
                EffectKind::Main(1),
                44.416664799862865,
                3.0,
                395.46785214548936,
                7.867017750884911e-34,
            ),
            (
                EffectKind::Main(2),
                0.9498744903515884,
                1.0,
                25.37188414752117,
                7.10504972409719e-06,
            ),
            (
                EffectKind::Interaction(0, 1),
                2.2603736145637248,
                6.0,
                10.062721980879262,
                3.48885566335139e-07,
            ),
            (
                EffectKind::Interaction(0, 2),
                2.6055573644519083,
                2.0,
                34.79822874605523,
                4.5743349052795746e-10,
            ),
            (
                EffectKind::Interaction(1, 2),
                0.43686079536197614,
                3.0,
                3.8896301918847427,
                0.014417781165734174,
            ),
            (
                EffectKind::HigherOrder,
                2.952738665671376,
                6.0,
                13.144989873976341,
                9.75634053452691e-09,
            ),
        ];
        let data = three_way();
        let got = factor_importance(&design(&[3, 4, 2]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(got.effects.len(), want.len() + 1);
        assert_rel(got.total_ss, 88.24689515832961, 1e-12, "SS_total");
        for (effect, (kind, ss, df, f, p)) in got.effects.iter().zip(want) {
            assert_eq!(effect.kind, kind);
            assert_rel(effect.ss, ss, 1e-9, &format!("SS {kind:?}"));
            assert_eq!(effect.df, df);
            assert_rel(effect.f.unwrap(), f, 1e-9, &format!("F {kind:?}"));
            assert_rel(effect.p_value.unwrap(), p, 1e-9, &format!("p {kind:?}"));
        }
        let residual = got.effects.last().unwrap();
        assert_eq!(residual.kind, EffectKind::Residual);
        assert_rel(residual.ss, 1.7970275787078576, 1e-9, "SS_E");
        assert_eq!(residual.df, 48.0);
        assert!((share_sum(&got) - 1.0).abs() < 1e-13);
    }

    #[test]
    fn additive_grid_without_noise_gives_exact_variance_ratios() {
        // y = f1(a) + f2(b) on a balanced 3 × 4 grid: the shares are the
        // population variance ratios. Var(f1) = ((−2)² + (−1)² + 3²)/3 = 14/3,
        // Var(f2) = (1² + (−2)² + (−1)² + 2²)/4 = 5/2, total 43/6:
        // shares 28/43 and 15/43, no interaction, no replicate error.
        let f1 = [0.0, 1.0, 5.0];
        let f2 = [2.0, -1.0, 0.0, 3.0];
        let data = grid(&[3, 4], 2, |l, _| f1[l[0] as usize] + f2[l[1] as usize]);
        let options = ImportanceOptions {
            seed: 7,
            ..ImportanceOptions::default()
        };
        let got = factor_importance(&design(&[3, 4]), runs(&data), &options).unwrap();
        assert_rel(got.effects[0].share, 28.0 / 43.0, 1e-14, "share f1");
        assert_rel(got.effects[1].share, 15.0 / 43.0, 1e-14, "share f2");
        assert!(got.effects[2].share.abs() < 1e-12, "interaction");
        assert_eq!(got.effects[3].ss, 0.0, "identical replicates");
        // No replicate error: no F; every resample is the data itself.
        assert!(got.effects.iter().all(|e| e.f.is_none()));
        assert_eq!(got.bootstrap, BootstrapStatus::Done { replicates: 999 });
        let (lo, hi) = got.effects[0].share_ci.unwrap();
        assert_rel(lo, 28.0 / 43.0, 1e-14, "CI lo");
        assert_rel(hi, 28.0 / 43.0, 1e-14, "CI hi");
    }

    #[test]
    fn bootstrap_interval_covers_the_true_share() {
        // y = f1(a) + f2(b) + N(0, 1) on 3 × 3 with R = 8 (Box–Muller noise
        // on the platform libm, independent of this module). True shares:
        // Var(f1) = 2/3, Var(f2) = 1/2, σ² = 1, total 13/6 → 4/13 and 3/13.
        // (Observed: 185 and 184 of 200. The residual row, true share 6/13,
        // is not checked: see the module documentation on its bias.)
        let f1 = [-1.0, 0.0, 1.0];
        let f2 = [0.0, 0.0, 1.5];
        let truth = [4.0 / 13.0, 3.0 / 13.0];
        let trials = 200;
        let mut covered = [0usize; 2];
        let mut rng = ChaCha8Rng::seed_from_u64(2_024);
        for trial in 0..trials {
            let mut noise = Vec::new();
            while noise.len() < 72 {
                let (z1, z2) = normal_pair(&mut rng);
                noise.extend([z1, z2]);
            }
            let data = grid(&[3, 3], 8, |l, i| {
                f1[l[0] as usize] + f2[l[1] as usize] + noise[i]
            });
            let options = ImportanceOptions {
                seed: trial,
                ..ImportanceOptions::default()
            };
            let got = factor_importance(&design(&[3, 3]), runs(&data), &options).unwrap();
            for (count, (effect, truth)) in covered.iter_mut().zip(got.effects.iter().zip(truth)) {
                let (lo, hi) = effect.share_ci.unwrap();
                assert!(lo <= effect.share && effect.share <= hi);
                *count += usize::from(lo <= truth && truth <= hi);
            }
        }
        for (i, count) in covered.iter().enumerate() {
            let rate = *count as f64 / trials as f64;
            assert!((0.90..=0.99).contains(&rate), "factor {i}: coverage {rate}");
        }
    }

    #[test]
    fn missing_cell_falls_back_to_sobol() {
        // 2 × 2 without cell (1, 1): runs (0,0) 1, (0,0) 3, (0,1) 5, (1,0) 7.
        // ȳ = 4, SS_total = 9 + 1 + 1 + 9 = 20.
        // A: level 0 {1, 3, 5} mean 3 (n 3), level 1 {7} → 3·1 + 1·9 = 12 → S = 0.6.
        // B: level 0 {1, 3, 7} mean 11/3 (n 3), level 1 {5} → 3/9 + 1 = 4/3 → S = 1/15.
        // Remainder 1 − 0.6 − 1/15 = 1/3.
        let levels = [0, 0, 0, 0, 0, 1, 1, 0];
        let values = [1.0, 3.0, 5.0, 7.0];
        let data = (levels.to_vec(), values.to_vec());
        let got = factor_importance(&design(&[2, 2]), runs(&data), &ImportanceOptions::default())
            .unwrap();
        assert_eq!(
            got.estimator,
            Estimator::FirstOrderSobol {
                reason: NotFactorial::MissingCells {
                    expected: 4,
                    observed: 3
                }
            }
        );
        assert_eq!(
            kinds(&got),
            [
                EffectKind::Main(0),
                EffectKind::Main(1),
                EffectKind::Residual
            ]
        );
        assert_rel(got.total_ss, 20.0, 1e-15, "total");
        assert_rel(got.effects[0].share, 0.6, 1e-15, "S_A");
        assert_rel(got.effects[1].share, 1.0 / 15.0, 1e-14, "S_B");
        assert_rel(got.effects[2].share, 1.0 / 3.0, 1e-14, "remainder");
        assert!(
            got.effects
                .iter()
                .all(|e| e.f.is_none() && e.share_ci.is_none())
        );
        assert_eq!(got.bootstrap, BootstrapStatus::NotApplicable);
    }

    #[test]
    fn sobol_equals_main_effect_eta_squared_when_balanced() {
        // Identity: in a balanced design S_i = SS_i / SS_total (the
        // statsmodels values of three_way_against_statsmodels).
        let data = three_way();
        let full = factor_importance(&design(&[3, 4, 2]), runs(&data), &no_bootstrap()).unwrap();
        let reason = NotFactorial::UnequalReplicates { min: 0, max: 0 };
        let fallback = sobol(&[3, 4, 2], runs(&data), reason);
        let statsmodels = [32.82779784935803, 44.416664799862865, 0.9498744903515884];
        for ((sobol, full), ss) in fallback.effects.iter().zip(&full.effects).zip(statsmodels) {
            assert_rel(sobol.share, full.share, 1e-12, "identity");
            assert_rel(sobol.share, ss / 88.24689515832961, 1e-9, "vs statsmodels");
        }
    }

    #[test]
    fn unequal_replicates_and_non_finite_values_fall_back() {
        let mut data = two_by_three();
        data.0.extend([0, 0]);
        data.1.push(3.0);
        let got = factor_importance(&design(&[2, 3]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(
            got.estimator,
            Estimator::FirstOrderSobol {
                reason: NotFactorial::UnequalReplicates { min: 2, max: 3 }
            }
        );
        // A diverged run (NaN) is dropped: the rest is the hand example without
        // its first run; the Sobol index of A then is, by hand: values
        // A0 {4, 5, 7, 8, 10} mean 6.8, A1 {6, 8, 7, 11, 9, 13} mean 9, ȳ = 88/11;
        // SS_A = 5 (6.8 − 8)² + 6 (9 − 8)² = 7.2 + 6 = 13.2 (ȳ = 8);
        // SS_total = Σ y² − 11·64 = 774 − 704 = 70 → S_A = 13.2/70.
        let mut data = two_by_three();
        data.1[0] = f64::NAN;
        let got = factor_importance(&design(&[2, 3]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(
            got.estimator,
            Estimator::FirstOrderSobol {
                reason: NotFactorial::NonFinite { dropped: 1 }
            }
        );
        assert_eq!(got.n, 11);
        assert_rel(got.total_ss, 70.0, 1e-14, "total");
        assert_rel(got.effects[0].share, 13.2 / 70.0, 1e-14, "S_A");
        data.1.fill(f64::INFINITY);
        assert_eq!(
            factor_importance(&design(&[2, 3]), runs(&data), &no_bootstrap()),
            Err(AnovaError::NoFiniteValues(12))
        );
    }

    #[test]
    fn constant_response_gives_zero_shares_and_a_flag() {
        let data = grid(&[2, 3], 3, |_, _| 4.25);
        let got = factor_importance(&design(&[2, 3]), runs(&data), &ImportanceOptions::default())
            .unwrap();
        assert!(got.constant_response);
        assert_eq!(got.total_ss, 0.0);
        assert_eq!(got.bootstrap, BootstrapStatus::ConstantResponse);
        assert!(
            got.effects
                .iter()
                .all(|e| e.share == 0.0 && e.f.is_none() && e.share_ci.is_none())
        );
        let mut data = data;
        data.1.pop();
        data.0.truncate(data.0.len() - 2);
        let got = factor_importance(&design(&[2, 3]), runs(&data), &no_bootstrap()).unwrap();
        assert!(got.constant_response);
        assert!(got.effects.iter().all(|e| e.share == 0.0));
    }

    #[test]
    fn single_factor_is_a_one_way_anova() {
        // Levels {1, 3}, {4, 6}, {7, 9}: means 2, 5, 8, ȳ = 5; SS_A = 2·18 = 36
        // (df 2), SS_E = 6 (df 3), F = 18/2 = 9; p = (1 + 2·9/3)^(−3/2) = 7^(−1.5)
        // (SciPy f.sf(9, 2, 3) = 0.05399492471560389).
        let values = [1.0, 3.0, 4.0, 6.0, 7.0, 9.0];
        let data = grid(&[3], 2, |_, i| values[i]);
        let got = factor_importance(&design(&[3]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(kinds(&got), [EffectKind::Main(0), EffectKind::Residual]);
        assert_rel(got.effects[0].ss, 36.0, 1e-15, "SS_A");
        assert_rel(got.effects[1].ss, 6.0, 1e-15, "SS_E");
        assert_rel(got.effects[0].f.unwrap(), 9.0, 1e-15, "F");
        assert_rel(got.effects[0].p_value.unwrap(), 7f64.powf(-1.5), 1e-14, "p");
    }

    #[test]
    fn one_replicate_has_no_f_and_no_interval() {
        // The 2 × 3 cell means as single runs: SS_A = 3·4.5 = 13.5,
        // SS_B = 2·12.5 = 25, SS_AB = 1 (confounded with error), total 39.5.
        let means = [3.0, 6.0, 9.0, 7.0, 9.0, 11.0];
        let data = grid(&[2, 3], 1, |_, i| means[i]);
        let got = factor_importance(&design(&[2, 3]), runs(&data), &ImportanceOptions::default())
            .unwrap();
        assert_eq!(got.estimator, Estimator::FullFactorial { replicates: 1 });
        assert_eq!(
            kinds(&got),
            [
                EffectKind::Main(0),
                EffectKind::Main(1),
                EffectKind::Interaction(0, 1)
            ]
        );
        for (effect, ss) in got.effects.iter().zip([13.5, 25.0, 1.0]) {
            assert_rel(effect.ss, ss, 1e-14, "SS");
            assert_rel(effect.share, ss / 39.5, 1e-14, "share");
            assert!(effect.f.is_none() && effect.share_ci.is_none());
        }
        assert_eq!(got.bootstrap, BootstrapStatus::NotApplicable);

        // 2 × 2 × 2, R = 1, y = 2 x_a + x_a x_b x_c with x = ±1: SS_A = 8·4 = 32,
        // the three-way term 8·1 = 8 is the residual; total 40.
        let x = |l: u32| if l == 0 { -1.0 } else { 1.0 };
        let data = grid(&[2, 2, 2], 1, |l, _| {
            2.0 * x(l[0]) + x(l[0]) * x(l[1]) * x(l[2])
        });
        let got = factor_importance(&design(&[2, 2, 2]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(got.effects.len(), 7);
        assert_eq!(got.effects[6].kind, EffectKind::Residual);
        assert_eq!(got.effects[6].df, 1.0);
        assert_rel(got.effects[0].share, 0.8, 1e-15, "A");
        assert_rel(got.effects[6].share, 0.2, 1e-14, "residual");
        assert!(got.effects[1..6].iter().all(|e| e.share.abs() < 1e-15));
    }

    #[test]
    fn shares_sum_to_one() {
        let data = three_way();
        let got = factor_importance(
            &design(&[3, 4, 2]),
            runs(&data),
            &ImportanceOptions::default(),
        )
        .unwrap();
        assert!((share_sum(&got) - 1.0).abs() < 1e-13);
        // Four factors, R = 2, a large offset: still a partition.
        let data = grid(&[2, 3, 2, 3], 2, |l, i| {
            1e6 + f64::from(l[0] * l[1] + l[2] * l[3] * l[0]) + (1.3 * i as f64).sin()
        });
        let got = factor_importance(&design(&[2, 3, 2, 3]), runs(&data), &no_bootstrap()).unwrap();
        assert_eq!(got.effects.len(), 4 + 6 + 2);
        assert!((share_sum(&got) - 1.0).abs() < 1e-12);
        // The offset costs no precision: the same grid at offset 0.
        let data0 = grid(&[2, 3, 2, 3], 2, |l, i| {
            f64::from(l[0] * l[1] + l[2] * l[3] * l[0]) + (1.3 * i as f64).sin()
        });
        let got0 =
            factor_importance(&design(&[2, 3, 2, 3]), runs(&data0), &no_bootstrap()).unwrap();
        for (a, b) in got.effects.iter().zip(&got0.effects) {
            assert!((a.share - b.share).abs() < 1e-8, "{:?}", a.kind);
        }
    }

    #[test]
    fn bootstrap_is_deterministic() {
        let data = three_way();
        let options = ImportanceOptions {
            bootstrap: 199,
            seed: 42,
            confidence: 0.9,
        };
        let a = factor_importance(&design(&[3, 4, 2]), runs(&data), &options).unwrap();
        let b = factor_importance(&design(&[3, 4, 2]), runs(&data), &options).unwrap();
        assert_eq!(a.bootstrap, BootstrapStatus::Done { replicates: 199 });
        for (x, y) in a.effects.iter().zip(&b.effects) {
            let (x, y) = (x.share_ci.unwrap(), y.share_ci.unwrap());
            assert_eq!(
                (x.0.to_bits(), x.1.to_bits()),
                (y.0.to_bits(), y.1.to_bits())
            );
        }
        let other = ImportanceOptions {
            seed: 43,
            ..options
        };
        let c = factor_importance(&design(&[3, 4, 2]), runs(&data), &other).unwrap();
        assert_ne!(a.effects[0].share_ci, c.effects[0].share_ci);
        assert_eq!(a.effects[0].share, c.effects[0].share);
    }

    #[test]
    fn bootstrap_is_reduced_then_skipped_on_large_grids() {
        // 10³ cells × 200 replicates: 200,000 + 1,000 · 7 = 207,000 steps per
        // replicate; 2·10⁸ / 207,000 = 966.2 → 966 replicates.
        let layout = Layout::new(&[10, 10, 10], 1_000);
        assert_eq!(
            bootstrap_plan(&layout, 200_000, 999, BOOTSTRAP_WORK_CAP),
            Ok(966)
        );
        assert_eq!(
            bootstrap_plan(&layout, 200_000, 500, BOOTSTRAP_WORK_CAP),
            Ok(500)
        );
        // End to end with a small cap: 72 runs, 24 cells, 3 factors → 72 +
        // 24 · 7 = 240 steps per replicate.
        let data = three_way();
        let options = ImportanceOptions::default();
        let d = design(&[3, 4, 2]);
        let got = importance_with_cap(&d, runs(&data), &options, 240 * 500).unwrap();
        assert_eq!(
            got.bootstrap,
            BootstrapStatus::Reduced {
                requested: 999,
                used: 500
            }
        );
        assert!(got.effects.iter().all(|e| e.share_ci.is_some()));
        let got = importance_with_cap(&d, runs(&data), &options, 240 * 198).unwrap();
        assert_eq!(
            got.bootstrap,
            BootstrapStatus::TooLarge {
                work: 240 * 999,
                cap: 240 * 198
            }
        );
        assert!(got.effects.iter().all(|e| e.share_ci.is_none()));
        // 1,000,000 runs: 100 × 100 × 50 cells × 2 replicates; 4.5·10⁶ steps
        // per replicate, only 44 would fit: skipped.
        let data = grid(&[100, 100, 50], 2, |l, i| {
            f64::from(l[1]) + 0.1 * (i as f64).sin()
        });
        let got = factor_importance(&design(&[100, 100, 50]), runs(&data), &options).unwrap();
        assert_eq!(
            got.bootstrap,
            BootstrapStatus::TooLarge {
                work: 4_500_000 * 999,
                cap: BOOTSTRAP_WORK_CAP
            }
        );
        assert_eq!(got.n, 1_000_000);
        assert!(got.effects[1].share > 0.99);
        assert!((share_sum(&got) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn level_and_interaction_means() {
        // Hand example: A level 0 has {2, 4, 5, 7, 8, 10}: mean 6, s² = 42/5;
        // t_{0.975, 5} = 2.5705818356363146 (SciPy) → 6 ∓ t √(8.4/6) =
        // (2.958446554277779, 9.04155344572222) (NumPy/SciPy).
        let data = two_by_three();
        let means = main_effect_means(&design(&[2, 3]), runs(&data), 0.95).unwrap();
        assert_eq!(means.len(), 2);
        assert_eq!(means[1].len(), 3);
        let a0 = means[0][0];
        assert_eq!(a0.n, 6);
        assert_rel(a0.mean.unwrap(), 6.0, 1e-15, "mean");
        let (lo, hi) = a0.ci.unwrap();
        assert_rel(lo, 2.958446554277779, 1e-12, "lo");
        assert_rel(hi, 9.04155344572222, 1e-12, "hi");
        for (level, want) in means[1].iter().zip([5.0, 7.5, 10.0]) {
            assert_rel(level.mean.unwrap(), want, 1e-15, "B mean");
        }
        let table = interaction_means(&design(&[2, 3]), runs(&data), 0, 1).unwrap();
        let want = [[3.0, 6.0, 9.0], [7.0, 9.0, 11.0]];
        for (row, want) in table.iter().zip(want) {
            for (got, want) in row.iter().zip(want) {
                assert_rel(got.unwrap(), want, 1e-15, "cell mean");
            }
        }
        let transposed = interaction_means(&design(&[2, 3]), runs(&data), 1, 0).unwrap();
        assert_eq!(transposed[2][1], Some(11.0));
        // A missing pair of levels: None; a single run: no interval.
        let data = (vec![0, 0, 0, 1, 1, 0], vec![1.0, 2.0, 5.0]);
        let table = interaction_means(&design(&[2, 2]), runs(&data), 0, 1).unwrap();
        assert_eq!(table, [[Some(1.0), Some(2.0)], [Some(5.0), None]]);
        let means = main_effect_means(&design(&[2, 2]), runs(&data), 0.95).unwrap();
        assert_eq!(
            means[0][1],
            LevelMean {
                n: 1,
                mean: Some(5.0),
                ci: None
            }
        );
        assert_eq!(
            interaction_means(&design(&[2, 2]), runs(&data), 1, 1),
            Err(AnovaError::SameFactor(1))
        );
        assert_eq!(
            interaction_means(&design(&[2, 2]), runs(&data), 0, 2),
            Err(AnovaError::FactorIndex {
                index: 2,
                factors: 2
            })
        );
    }

    #[test]
    fn invalid_inputs_are_errors_with_clear_messages() {
        let options = ImportanceOptions::default();
        let data = two_by_three();
        let err = |d: &Design, r: Runs<'_>, o: &ImportanceOptions| {
            factor_importance(d, r, o).unwrap_err()
        };
        assert_eq!(
            err(&design(&[]), runs(&(vec![], vec![])), &options),
            AnovaError::NoFactors
        );
        assert_eq!(
            err(&design(&[2; 65]), runs(&(vec![], vec![])), &options),
            AnovaError::TooManyFactors(65)
        );
        let e = err(&design(&[2, 1]), runs(&data), &options);
        assert_eq!(
            e.to_string(),
            "factor 1 (`f1`) has 1 level(s); a factor needs at least 2 levels (drop constant axes from the design)"
        );
        assert!(matches!(
            err(&design(&[2, MAX_LEVELS + 1]), runs(&data), &options),
            AnovaError::TooManyLevels { index: 1, .. }
        ));
        let e = err(&design(&[2, 2]), runs(&data), &options);
        assert_eq!(
            e.to_string(),
            "run 4 has level index 2 on factor 1 (`f1`), which has 2 levels (indices 0 to 1)"
        );
        let short = (data.0[..5].to_vec(), data.1.clone());
        assert_eq!(
            err(&design(&[2, 3]), runs(&short), &options),
            AnovaError::LevelsLength {
                len: 5,
                runs: 12,
                factors: 2
            }
        );
        let bad = ImportanceOptions {
            confidence: 95.0,
            ..options
        };
        assert_eq!(
            err(&design(&[2, 3]), runs(&data), &bad),
            AnovaError::Confidence(95.0)
        );
        assert_eq!(
            err(&design(&[2, 3]), runs(&(vec![], vec![])), &options),
            AnovaError::NoRuns
        );
        assert_eq!(
            main_effect_means(&design(&[2, 3]), runs(&data), 0.0),
            Err(AnovaError::Confidence(0.0))
        );
    }

    #[test]
    fn effect_names() {
        let d = Design {
            factors: vec![
                Factor {
                    name: "robot.mass".into(),
                    levels: 3,
                },
                Factor {
                    name: "controller.fuzzy.eta".into(),
                    levels: 4,
                },
            ],
        };
        assert_eq!(effect_name(&d, EffectKind::Main(0)), "robot.mass");
        assert_eq!(
            effect_name(&d, EffectKind::Interaction(0, 1)),
            "robot.mass × controller.fuzzy.eta"
        );
        assert_eq!(
            effect_name(&d, EffectKind::HigherOrder),
            "higher-order interactions"
        );
        assert_eq!(effect_name(&d, EffectKind::Residual), "residual");
        assert_eq!(effect_name(&d, EffectKind::Main(5)), "factor #5");
    }

    #[test]
    fn percentile_and_uniform_draws() {
        // Type 6: B = 999, p = 0.025 → the 25th smallest exactly.
        let mut values: Vec<f64> = (1..=999).rev().map(f64::from).collect();
        assert_eq!(percentile_interval(&mut values, 0.95), Some((25.0, 975.0)));
        assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0], 0.5), 2.0);
        assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0], 0.001), 1.0);
        assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        // Uniform indices: counts within ±5 % of 10,000 (about ±5 σ), for a
        // chunked bound and a whole-word bound.
        for n in [3u64, 100_003] {
            let mut draws = IndexDraws::new(1);
            let mut counts = [0usize; 3];
            for _ in 0..30_000 {
                let index = draws.below(n);
                assert!(index < n);
                counts[(index * 3 / n) as usize] += 1;
            }
            assert!(
                counts.iter().all(|&c| (9_500..10_500).contains(&c)),
                "{counts:?}"
            );
        }
        // n = 1 always gives 0; n = 2¹⁶ takes the chunk as it is.
        let mut draws = IndexDraws::new(2);
        assert!((0..100).all(|_| draws.below(1) == 0));
        assert!((0..100).all(|_| draws.below(1 << 16) < 1 << 16));
    }
}
