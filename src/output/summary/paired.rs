//! Paired comparisons of each variant with a reference variant, group by
//! group (issue 9 §3, issue 20 §1–4), on [`crate::stats`].
//!
//! Pairs are joined on the replicate index (common random numbers), never
//! on row order, over the *cells* of the experiment (`cells.parquet`): a run
//! merged as a duplicate serves every cell it stands for, so a reference
//! that does not depend on the drawn key still pairs with every replicate.
//! An axis that does not apply to a variant is null in its rows (dedupe: an
//! η axis on a variant without the fuzzy term): such an axis matches any
//! value, so the reference of the group (factor 2, η 150) is the `ff+pd`
//! cell with factor 2, whatever its η.
//!
//! Each comparison carries, besides the mean difference with its t
//! interval and the two-sided Wilcoxon signed-rank p:
//! - the Hodges–Lehmann shift (the effect the signed-rank test is about)
//!   with its distribution-free interval;
//! - the relative change with its Fieller interval;
//! - the outcome counts of both arms and an exact McNemar test of the
//!   divergences;
//! - with a margin for the metric, the two one-sided tests of equivalence
//!   and the test of a change beyond the margin;
//! - the p-values adjusted for the family of every comparison of the
//!   analysis (Holm by default), which the verdicts use.

use std::collections::BTreeMap;

use polars::prelude::*;

use super::keys::{KeyValue, digits_of, key_column};
use crate::metrics::Metrics;
use crate::output::runs_table::{REPLICATE, STATUS, VARIANT};
use crate::stats::{
    ALPHA, CONFIDENCE_95, Correction, Direction, DivergenceComparison, DivergenceVerdict,
    FiellerRelativeChange, HodgesLehmann, MarginTest, Outcome, PairedComparison,
    RankIntervalMethod, RelativeSet, StatsError, WALSH_MAX_N, adjust_p_values, compare_divergence,
    compare_paired, hodges_lehmann, margin_test, relative_change_fieller,
};

/// Why a [`VariantComparison`] has no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unpaired {
    /// A replicate index that is negative or does not fit 32 bits.
    #[error("replicate {0} out of range")]
    ReplicateOutOfRange(i64),
    /// The paired comparison refused its inputs (e.g. two runs of one
    /// replicate in a group).
    #[error(
        "{0} (a group holds more than one run per replicate: \
         list every axis that varies in analysis.group_by)"
    )]
    Refused(StatsError),
}

/// What the comparisons compare: the resolved analysis' parts they read.
#[derive(Debug, Clone, Copy)]
pub struct ComparisonSpec<'a> {
    /// Grouping axes (`variant`, if listed, is implied).
    pub group_by: &'a [String],
    /// The reference variant.
    pub reference: &'a str,
    /// The metrics compared.
    pub metrics: &'a [String],
    /// How the family's p-values are adjusted.
    pub correction: Correction,
    /// Relative margins by metric.
    pub margins: &'a [(String, f64)],
}

/// The effect sizes and tests of one comparison over the pairs where both
/// runs are ok.
#[derive(Debug, Clone, PartialEq)]
pub struct Effects {
    /// Mean difference (variant − reference) with its 95 % t interval, the
    /// two-sided Wilcoxon signed-rank p, the relative change d̄/r̄.
    pub paired: PairedComparison,
    /// Hodges–Lehmann shift with its 95 % interval from the signed-rank
    /// distribution (exact where the p is exact); None without pairs.
    pub shift: Option<HodgesLehmann>,
    /// The relative change with its 95 % Fieller set; None without pairs.
    pub relative: Option<FiellerRelativeChange>,
    /// With a margin for the metric (and ≥ 1 pair): the margin tests.
    pub margin: Option<MarginTest>,
}

/// The adjusted p-values of one comparison (None where the raw one is).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Adjusted {
    /// The Wilcoxon p, adjusted over the family.
    pub p: Option<f64>,
    /// The equivalence p (the larger one-sided p), adjusted over the
    /// comparisons with a margin.
    pub p_equivalence: Option<f64>,
    /// The p of a change beyond the margin (twice the smaller of the two
    /// one-sided p, at most 1), adjusted over the comparisons with a margin.
    pub p_beyond: Option<f64>,
}

/// One variant against the reference, in one group, for one metric.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantComparison {
    /// The grouping axes other than `variant`: (name, typed value; None
    /// where the axis applies to neither variant).
    pub axes: Vec<(String, Option<KeyValue>)>,
    /// The compared variant.
    pub variant: String,
    /// The reference variant.
    pub reference: String,
    /// The metric.
    pub metric: String,
    /// Outcome counts of both arms over the replicates both have, and the
    /// exact McNemar test of their divergences; None when refused.
    pub divergence: Option<DivergenceComparison>,
    /// The comparison over the replicates where both runs are ok, or why
    /// there is none.
    pub result: Result<Effects, Unpaired>,
    /// The relative margin of the metric, when the analysis gives one.
    pub margin: Option<f64>,
    /// The adjusted p-values (filled in over the whole family).
    pub adjusted: Adjusted,
    /// The correction used.
    pub correction: Correction,
    /// The number of comparisons with a p-value in the family.
    pub family_size: usize,
}

/// The verdict of a comparison on its metric alone (the pairs where both
/// runs are ok), at α = 0.05 on the adjusted p-values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricVerdict {
    /// Fewer than 2 pairs, or no comparison.
    TooFewPairs,
    /// Within ±δ of the reference (both one-sided tests).
    Equivalent(f64),
    /// Lower (`lower`) or higher than the reference by more than δ.
    BeyondMargin {
        /// The variant is lower.
        lower: bool,
        /// δ.
        margin: f64,
    },
    /// The signed-rank test rejects; the shift points `lower` or higher.
    Significant {
        /// The variant is lower.
        lower: bool,
    },
    /// Not shown at α.
    NoSignificantDifference,
}

impl VariantComparison {
    /// The verdict on the metric alone (see [`MetricVerdict`]).
    pub fn metric_verdict(&self) -> MetricVerdict {
        let Ok(effects) = &self.result else {
            return MetricVerdict::TooFewPairs;
        };
        if effects.paired.n_pairs() < 2 {
            return MetricVerdict::TooFewPairs;
        }
        if let (Some(margin), Some(test)) = (self.margin, &effects.margin) {
            if self.adjusted.p_equivalence.is_some_and(|p| p < ALPHA) {
                return MetricVerdict::Equivalent(margin);
            }
            if self.adjusted.p_beyond.is_some_and(|p| p < ALPHA) {
                return MetricVerdict::BeyondMargin {
                    lower: test.p_lower_by_more < test.p_higher_by_more,
                    margin,
                };
            }
        }
        // The direction is the shift's, the effect the signed-rank test is
        // about (the mean, when there is no shift).
        let shift = effects
            .shift
            .as_ref()
            .map(|s| s.estimate)
            .or(effects.paired.mean_difference())
            .unwrap_or(0.0);
        if self.adjusted.p.is_some_and(|p| p < ALPHA) && shift != 0.0 {
            MetricVerdict::Significant { lower: shift < 0.0 }
        } else {
            MetricVerdict::NoSignificantDifference
        }
    }

    /// The metric verdict as words: `better`, `worse`, `no significant
    /// difference`, `too few pairs`, `equivalent within ±5 %`, `better by
    /// more than 5 %`; for a metric without a better direction
    /// (`control_effort`, `max_abs_torque`: `info` in the regression rules)
    /// `lower` or `higher` instead of better or worse.
    pub fn metric_verdict_text(&self) -> String {
        let (direction, informative) = metric_direction(&self.metric);
        let word = |lower: bool| -> &'static str {
            let good = lower == (direction == Direction::LowerIsBetter);
            match (informative, lower, good) {
                (true, true, _) => "lower",
                (true, false, _) => "higher",
                (false, _, true) => "better",
                (false, _, false) => "worse",
            }
        };
        match self.metric_verdict() {
            MetricVerdict::TooFewPairs => "too few pairs".into(),
            MetricVerdict::Equivalent(m) => format!("equivalent within ±{}", percent(m)),
            MetricVerdict::BeyondMargin { lower, margin } => {
                format!("{} by more than {}", word(lower), percent(margin))
            }
            MetricVerdict::Significant { lower } => word(lower).into(),
            MetricVerdict::NoSignificantDifference => "no significant difference".into(),
        }
    }

    /// The verdict: the divergence counts when the variant diverged more or
    /// less often than the reference over the paired replicates ("diverges
    /// more: 3 of 8 vs 0 of 8"), whatever the metric's p; else the
    /// [metric verdict](Self::metric_verdict_text).
    pub fn verdict_text(&self) -> String {
        match &self.divergence {
            Some(
                d @ DivergenceComparison {
                    verdict: DivergenceVerdict::More { .. } | DivergenceVerdict::Less { .. },
                    ..
                },
            ) => d.to_string(),
            _ => self.metric_verdict_text(),
        }
    }
}

/// δ as a percentage: `5 %`, `2.5 %`.
pub(crate) fn percent(margin: f64) -> String {
    let p = 100.0 * margin;
    let text = format!("{p:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    format!("{text} %")
}

/// Which way `metric` improves, and whether it only informs, from its row
/// of [`Metrics::TABLE`] ([`better`](crate::metrics::Metric::better), and
/// not [`gated`](crate::metrics::Metric::gated): the regression gate's
/// default rule is `info`). Every error metric and the network RMSEs are
/// lower-is-better; `control_effort` and `max_abs_torque` inform (a
/// controller may rightly trade effort for accuracy): compared as
/// lower-is-better but worded `lower` / `higher`. A name not in the table:
/// lower-is-better.
pub fn metric_direction(metric: &str) -> (Direction, bool) {
    match Metrics::metric(metric) {
        Some(m) => (m.better, !m.gated),
        None => (Direction::LowerIsBetter, false),
    }
}

/// A group: the variant and the exact key of each axis (None: does not apply).
type GroupKey = (String, Vec<Option<String>>);

/// One group of rows: its typed axis values and its rows.
struct Group {
    values: Vec<Option<KeyValue>>,
    rows: Vec<usize>,
}

/// Compare every variant with `spec.reference`, per group of
/// `spec.group_by` and per metric of `spec.metrics`, in the groups'
/// first-appearance order, over the rows of `cells` (a `runs.parquet`
/// frame expanded to the cells, or the runs themselves). Only ok rows with
/// a value count for a metric; every row counts for the outcomes. The
/// p-values are adjusted over every comparison returned. An empty list
/// without a `variant` column.
pub fn compare_variants(
    cells: &DataFrame,
    spec: &ComparisonSpec<'_>,
) -> PolarsResult<Vec<VariantComparison>> {
    let Ok(variant_column) = cells.column(VARIANT) else {
        return Ok(Vec::new());
    };
    let variants = variant_column.str()?;
    let axes: Vec<&String> = spec.group_by.iter().filter(|a| *a != VARIANT).collect();
    let axis_columns: Vec<&Column> = axes
        .iter()
        .map(|a| cells.column(a))
        .collect::<PolarsResult<_>>()?;
    let replicates: Option<Vec<Option<i64>>> = match cells.column(REPLICATE) {
        Ok(c) => Some(c.cast(&DataType::Int64)?.i64()?.iter().collect()),
        Err(_) => None,
    };
    let outcomes: Vec<Outcome> = cells
        .column(STATUS)?
        .str()?
        .iter()
        .map(|s| match s {
            Some("ok") => Outcome::Ok,
            Some("diverged") => Outcome::Diverged,
            _ => Outcome::Failed,
        })
        .collect();
    let mut order: Vec<GroupKey> = Vec::new();
    let mut groups: BTreeMap<GroupKey, Group> = BTreeMap::new();
    for row in 0..cells.height() {
        let Some(variant) = variants.get(row) else {
            continue;
        };
        let mut key = Vec::with_capacity(axes.len());
        let mut values = Vec::with_capacity(axes.len());
        for c in &axis_columns {
            let v = KeyValue::of(c.get(row)?);
            key.push(v.as_ref().map(KeyValue::exact));
            values.push(v);
        }
        let id = (variant.to_string(), key);
        groups
            .entry(id.clone())
            .or_insert_with(|| {
                order.push(id);
                Group {
                    values,
                    rows: Vec::new(),
                }
            })
            .rows
            .push(row);
    }
    let metric_values: Vec<Vec<Option<f64>>> = spec
        .metrics
        .iter()
        .map(|m| -> PolarsResult<_> {
            Ok(cells
                .column(m)?
                .cast(&DataType::Float64)?
                .f64()?
                .iter()
                .collect())
        })
        .collect::<PolarsResult<_>>()?;
    let compatible = |a: &[Option<String>], b: &[Option<String>]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| x.is_none() || y.is_none() || x == y)
    };
    let replicate_of = |row: usize| -> Result<Option<u32>, Unpaired> {
        match &replicates {
            None => Ok(Some(0)),
            Some(reps) => match reps[row] {
                Some(r) => u32::try_from(r)
                    .map(Some)
                    .map_err(|_| Unpaired::ReplicateOutOfRange(r)),
                None => Ok(None),
            },
        }
    };
    let outcomes_of = |rows: &[usize]| -> Result<Vec<(u32, Outcome)>, Unpaired> {
        let mut out = Vec::with_capacity(rows.len());
        for &row in rows {
            if let Some(r) = replicate_of(row)? {
                out.push((r, outcomes[row]));
            }
        }
        Ok(out)
    };
    let references: Vec<&GroupKey> = order.iter().filter(|(v, _)| v == spec.reference).collect();
    let mut out = Vec::new();
    for other in order.iter().filter(|(v, _)| v != spec.reference) {
        let g = &groups[other];
        for r in references.iter().filter(|r| compatible(&r.1, &other.1)) {
            let rg = &groups[*r];
            let merged: Vec<(String, Option<KeyValue>)> = axes
                .iter()
                .zip(g.values.iter().zip(&rg.values))
                .map(|(a, (x, y))| ((*a).clone(), x.clone().or_else(|| y.clone())))
                .collect();
            let divergence = outcomes_of(&rg.rows).and_then(|reference| {
                let variant = outcomes_of(&g.rows)?;
                compare_divergence(&reference, &variant, ALPHA).map_err(Unpaired::Refused)
            });
            for (m, values) in spec.metrics.iter().zip(&metric_values) {
                let sample = |rows: &[usize]| -> Result<Vec<(u32, f64)>, Unpaired> {
                    let mut pairs = Vec::new();
                    for &row in rows {
                        let Some(replicate) = replicate_of(row)? else {
                            continue;
                        };
                        match values[row] {
                            Some(v) if outcomes[row] == Outcome::Ok => pairs.push((replicate, v)),
                            // Diverged and failed runs have no metric:
                            // their replicate simply does not pair.
                            _ => pairs.push((replicate, f64::NAN)),
                        }
                    }
                    Ok(pairs)
                };
                let margin = spec
                    .margins
                    .iter()
                    .find(|(name, _)| name == m)
                    .map(|(_, d)| *d);
                let result = sample(&rg.rows).and_then(|reference_values| {
                    let other_values = sample(&g.rows)?;
                    effects(&reference_values, &other_values, m, margin).map_err(Unpaired::Refused)
                });
                let (divergence, result) = match &divergence {
                    Ok(d) => (Some(d.clone()), result),
                    Err(e) => (None, Err(e.clone())),
                };
                out.push(VariantComparison {
                    axes: merged.clone(),
                    variant: other.0.clone(),
                    reference: spec.reference.to_string(),
                    metric: m.clone(),
                    divergence,
                    result,
                    margin,
                    adjusted: Adjusted::default(),
                    correction: spec.correction,
                    family_size: 0,
                });
            }
        }
    }
    adjust(&mut out, spec.correction);
    Ok(out)
}

/// Every effect size and test of one comparison; `reference` and `other`
/// are (replicate, value) with NaN for a run without a value.
fn effects(
    reference: &[(u32, f64)],
    other: &[(u32, f64)],
    metric: &str,
    margin: Option<f64>,
) -> Result<Effects, StatsError> {
    let paired = compare_paired(reference, other, metric_direction(metric).0, ALPHA)?;
    // compare_paired refused duplicates: each replicate has one value.
    let reference_by: BTreeMap<u32, f64> = reference.iter().copied().collect();
    let other_by: BTreeMap<u32, f64> = other.iter().copied().collect();
    let reference_values: Vec<f64> = paired.replicates.iter().map(|r| reference_by[r]).collect();
    let other_values: Vec<f64> = paired.replicates.iter().map(|r| other_by[r]).collect();
    let differences: Vec<f64> = other_values
        .iter()
        .zip(&reference_values)
        .map(|(o, r)| o - r)
        .collect();
    // More pairs than the Walsh averages are computed for: no shift (the
    // rest stands).
    let shift = if differences.len() > WALSH_MAX_N {
        None
    } else {
        hodges_lehmann(&differences, CONFIDENCE_95)?
    };
    let relative = relative_change_fieller(&reference_values, &other_values, CONFIDENCE_95)?;
    let margin = match margin {
        Some(d) if !reference_values.is_empty() => {
            Some(margin_test(&reference_values, &other_values, d, ALPHA)?)
        }
        _ => None,
    };
    Ok(Effects {
        paired,
        shift,
        relative,
        margin,
    })
}

/// Fill in the adjusted p-values over the family `comparisons` (every
/// comparison with a p-value; the margin tests form their own family of the
/// comparisons with a margin).
fn adjust(comparisons: &mut [VariantComparison], correction: Correction) {
    let raw = |f: &dyn Fn(&Effects) -> Option<f64>| -> Vec<Option<f64>> {
        comparisons
            .iter()
            .map(|c| c.result.as_ref().ok().and_then(f))
            .collect()
    };
    let p = raw(&|e| e.paired.p_value());
    let equivalence = raw(&|e| e.margin.as_ref().map(MarginTest::p_equivalence));
    let beyond = raw(&|e| {
        e.margin
            .as_ref()
            .map(|t| (2.0 * t.p_lower_by_more.min(t.p_higher_by_more)).min(1.0))
    });
    // Every raw p is in [0, 1] (the tests' own), so the adjustment cannot fail.
    let adjusted = |raw: &[Option<f64>]| {
        adjust_p_values(raw, correction).map_or_else(
            |_| (0, vec![None; raw.len()]),
            |a| (a.family_size, a.adjusted),
        )
    };
    let (family_size, p) = adjusted(&p);
    let (_, equivalence) = adjusted(&equivalence);
    let (_, beyond) = adjusted(&beyond);
    for (i, c) in comparisons.iter_mut().enumerate() {
        c.family_size = family_size;
        c.adjusted = Adjusted {
            p: p[i],
            p_equivalence: equivalence[i],
            p_beyond: beyond[i],
        };
    }
}

/// The name of an interval method in the tables.
fn rank_method(method: RankIntervalMethod) -> &'static str {
    match method {
        RankIntervalMethod::Exact => "exact",
        RankIntervalMethod::Normal => "normal",
    }
}

/// The comparisons as a table (`comparisons.parquet`), one row per
/// comparison:
/// - the grouping axes, typed as in `runs.parquet` (null where the axis
///   applies to neither variant); `variant`, `reference`, `metric`;
/// - outcomes over the paired replicates: `reference_ok`,
///   `reference_diverged`, `reference_failed`, `variant_ok`,
///   `variant_diverged`, `variant_failed` (UInt32), `divergence_p` (exact
///   McNemar, two-sided);
/// - over the pairs where both runs are ok: `n_pairs` (UInt32),
///   `mean_difference` (variant − reference) with `ci95_low`, `ci95_high`
///   (Student t); `hl_shift` (Hodges–Lehmann) with `hl_ci_low`,
///   `hl_ci_high`, `hl_ci_confidence` (achieved), `hl_ci_method` (`exact` or
///   `normal`); `relative_change` (d̄/r̄) with `relative_ci_low`,
///   `relative_ci_high` (Fieller, null unless bounded) and
///   `relative_ci_kind` (`bounded`, `unbounded` or `all`);
/// - `p_value` (Wilcoxon signed-rank, two-sided), `p_adjusted`,
///   `correction`, `family_size`;
/// - `margin` (relative δ, null without one), `p_equivalence`,
///   `p_equivalence_adjusted`, `p_beyond_margin`, `p_beyond_margin_adjusted`;
/// - `metric_verdict`, `verdict` (as [`VariantComparison::verdict_text`]),
///   `note` (why there is no comparison).
pub fn comparisons_frame(comparisons: &[VariantComparison]) -> PolarsResult<DataFrame> {
    let height = comparisons.len();
    let mut columns = Vec::new();
    let axis_names: Vec<String> = comparisons
        .first()
        .map(|c| c.axes.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    for (i, name) in axis_names.iter().enumerate() {
        let values: Vec<Option<KeyValue>> =
            comparisons.iter().map(|c| c.axes[i].1.clone()).collect();
        columns.push(key_column(name, &values));
    }
    let text = |name: &str, f: &dyn Fn(&VariantComparison) -> Option<String>| {
        Column::new(name.into(), comparisons.iter().map(f).collect::<Vec<_>>())
    };
    let count = |name: &str, f: &dyn Fn(&DivergenceComparison) -> usize| {
        Column::new(
            name.into(),
            comparisons
                .iter()
                .map(|c| c.divergence.as_ref().map(|d| f(d) as u32))
                .collect::<Vec<_>>(),
        )
    };
    let float = |name: &str, f: &dyn Fn(&Effects) -> Option<f64>| {
        Column::new(
            name.into(),
            comparisons
                .iter()
                .map(|c| c.result.as_ref().ok().and_then(f))
                .collect::<Vec<_>>(),
        )
    };
    let of = |name: &str, f: &dyn Fn(&VariantComparison) -> Option<f64>| {
        Column::new(name.into(), comparisons.iter().map(f).collect::<Vec<_>>())
    };
    columns.push(text("variant", &|c| Some(c.variant.clone())));
    columns.push(text("reference", &|c| Some(c.reference.clone())));
    columns.push(text("metric", &|c| Some(c.metric.clone())));
    columns.push(count("reference_ok", &|d| d.reference.ok));
    columns.push(count("reference_diverged", &|d| d.reference.diverged));
    columns.push(count("reference_failed", &|d| d.reference.failed));
    columns.push(count("variant_ok", &|d| d.variant.ok));
    columns.push(count("variant_diverged", &|d| d.variant.diverged));
    columns.push(count("variant_failed", &|d| d.variant.failed));
    columns.push(of("divergence_p", &|c| {
        c.divergence.as_ref().map(|d| d.p_value)
    }));
    columns.push(Column::new(
        "n_pairs".into(),
        comparisons
            .iter()
            .map(|c| c.result.as_ref().map_or(0, |r| r.paired.n_pairs() as u32))
            .collect::<Vec<_>>(),
    ));
    columns.push(float("mean_difference", &|r| r.paired.mean_difference()));
    columns.push(float("ci95_low", &|r| r.paired.ci95().map(|c| c.lo)));
    columns.push(float("ci95_high", &|r| r.paired.ci95().map(|c| c.hi)));
    let shift_ci = |r: &Effects| r.shift.as_ref().and_then(|s| s.interval);
    columns.push(float("hl_shift", &|r| r.shift.as_ref().map(|s| s.estimate)));
    columns.push(float("hl_ci_low", &|r| shift_ci(r).map(|c| c.interval.lo)));
    columns.push(float("hl_ci_high", &|r| shift_ci(r).map(|c| c.interval.hi)));
    columns.push(float("hl_ci_confidence", &|r| {
        shift_ci(r).map(|c| c.achieved_confidence)
    }));
    columns.push(text("hl_ci_method", &|c| {
        c.result
            .as_ref()
            .ok()
            .and_then(shift_ci)
            .map(|ci| rank_method(ci.method).to_string())
    }));
    let relative_set = |r: &Effects| r.relative.as_ref().and_then(|x| x.set);
    columns.push(float("relative_change", &|r| r.paired.relative_change));
    columns.push(float("relative_ci_low", &|r| {
        relative_set(r).and_then(|s| s.bounded()).map(|c| c.lo)
    }));
    columns.push(float("relative_ci_high", &|r| {
        relative_set(r).and_then(|s| s.bounded()).map(|c| c.hi)
    }));
    columns.push(text("relative_ci_kind", &|c| {
        c.result
            .as_ref()
            .ok()
            .and_then(relative_set)
            .map(|s| relative_kind(&s).to_string())
    }));
    columns.push(float("p_value", &|r| r.paired.p_value()));
    columns.push(of("p_adjusted", &|c| c.adjusted.p));
    columns.push(text("correction", &|c| {
        Some(c.correction.name().to_string())
    }));
    columns.push(Column::new(
        "family_size".into(),
        comparisons
            .iter()
            .map(|c| c.family_size as u32)
            .collect::<Vec<_>>(),
    ));
    columns.push(of("margin", &|c| c.margin));
    columns.push(float("p_equivalence", &|r| {
        r.margin.as_ref().map(MarginTest::p_equivalence)
    }));
    columns.push(of("p_equivalence_adjusted", &|c| c.adjusted.p_equivalence));
    columns.push(float("p_beyond_margin", &|r| {
        r.margin
            .as_ref()
            .map(|t| (2.0 * t.p_lower_by_more.min(t.p_higher_by_more)).min(1.0))
    }));
    columns.push(of("p_beyond_margin_adjusted", &|c| c.adjusted.p_beyond));
    columns.push(text("metric_verdict", &|c| Some(c.metric_verdict_text())));
    columns.push(text("verdict", &|c| Some(c.verdict_text())));
    columns.push(text("note", &|c| {
        c.result.as_ref().err().map(ToString::to_string)
    }));
    DataFrame::new(height, columns)
}

/// `bounded`, `unbounded` (the complement of an interval) or `all`.
pub(crate) fn relative_kind(set: &RelativeSet) -> &'static str {
    match set {
        RelativeSet::Bounded(_) => "bounded",
        RelativeSet::Outside { .. } => "unbounded",
        RelativeSet::All => "all",
    }
}

/// The significant digits of each axis of `comparisons` (so that groups
/// whose values differ print differently).
pub(crate) fn axis_digits(comparisons: &[VariantComparison]) -> Vec<usize> {
    let n = comparisons.first().map_or(0, |c| c.axes.len());
    (0..n)
        .map(|i| digits_of(comparisons.iter().map(|c| &c.axes[i].1)))
        .collect()
}
