//! Paired comparisons of each variant with a reference variant, group by
//! group (issue 9 §3), on [`crate::stats::compare_paired`].
//!
//! Pairs are joined on the replicate index (common random numbers), never
//! on row order. An axis that does not apply to a variant is null in its
//! runs (dedupe: an η axis on a variant without the fuzzy term): such an
//! axis matches any value, so the reference run of the group (factor 2,
//! η 150) is the `ff+pd` run with factor 2, whatever its η.

use std::collections::BTreeMap;

use polars::prelude::*;

use crate::metrics::Metrics;
use crate::output::runs_table::{REPLICATE, STATUS, VARIANT, cell_text};
use crate::stats::{ALPHA, Direction, PairedComparison, StatsError, compare_paired};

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

/// One variant against the reference, in one group, for one metric.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantComparison {
    /// The grouping axes other than `variant`: (name, value as text; None
    /// where the axis applies to neither variant).
    pub axes: Vec<(String, Option<String>)>,
    /// The compared variant.
    pub variant: String,
    /// The reference variant.
    pub reference: String,
    /// The metric.
    pub metric: String,
    /// The comparison over the replicates where both runs are ok, or why
    /// there is none (e.g. two runs of one replicate in a group, when the
    /// grouping leaves out an axis that varies).
    pub result: Result<PairedComparison, Unpaired>,
}

impl VariantComparison {
    /// The verdict as a word: `better`, `worse`, `no significant difference`
    /// or `too few pairs`; for a metric without a better direction
    /// (`control_effort`, `max_abs_torque`: `info` in the regression rules)
    /// `higher` or `lower` instead of worse or better.
    pub fn verdict_text(&self) -> &'static str {
        use crate::stats::Verdict::*;
        let informative = metric_direction(&self.metric).1;
        match self.result.as_ref().map(|c| c.verdict) {
            Ok(Better) if informative => "lower",
            Ok(Worse) if informative => "higher",
            Ok(Better) => "better",
            Ok(Worse) => "worse",
            Ok(NoSignificantDifference) => "no significant difference",
            Ok(NotEnoughPairs) | Err(_) => "too few pairs",
        }
    }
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

/// A cell as an exact key (floats in shortest round-trip form) and as text.
fn exact(value: AnyValue<'_>) -> Option<String> {
    match value {
        AnyValue::Float64(v) => Some(format!("{v:?}")),
        AnyValue::Float32(v) => Some(format!("{v:?}")),
        other => cell_text(other),
    }
}

/// A group: the variant and the exact key of each axis (None: does not apply).
type GroupKey = (String, Vec<Option<String>>);

/// One group of runs: its display values and its rows.
struct Group {
    display: Vec<Option<String>>,
    rows: Vec<usize>,
}

/// Compare every variant with `reference`, per group of `group_by` (the
/// `variant` axis, if listed, is implied) and per metric of `metrics`, in
/// the groups' first-appearance order. Only ok runs with a value count. An
/// empty list without a `variant` column.
pub fn compare_variants(
    runs: &DataFrame,
    group_by: &[String],
    reference: &str,
    metrics: &[String],
) -> PolarsResult<Vec<VariantComparison>> {
    let Ok(variant_column) = runs.column(VARIANT) else {
        return Ok(Vec::new());
    };
    let variants = variant_column.str()?;
    let axes: Vec<&String> = group_by.iter().filter(|a| *a != VARIANT).collect();
    let axis_columns: Vec<&Column> = axes
        .iter()
        .map(|a| runs.column(a))
        .collect::<PolarsResult<_>>()?;
    let replicates: Option<Vec<Option<i64>>> = match runs.column(REPLICATE) {
        Ok(c) => Some(c.cast(&DataType::Int64)?.i64()?.iter().collect()),
        Err(_) => None,
    };
    let ok: Vec<bool> = runs
        .column(STATUS)?
        .str()?
        .iter()
        .map(|s| s == Some("ok"))
        .collect();
    let mut order: Vec<GroupKey> = Vec::new();
    let mut groups: BTreeMap<GroupKey, Group> = BTreeMap::new();
    for row in 0..runs.height() {
        let Some(variant) = variants.get(row) else {
            continue;
        };
        let mut key = Vec::with_capacity(axes.len());
        let mut display = Vec::with_capacity(axes.len());
        for c in &axis_columns {
            let v = c.get(row)?;
            key.push(exact(v.clone()));
            display.push(cell_text(v));
        }
        let id = (variant.to_string(), key);
        groups
            .entry(id.clone())
            .or_insert_with(|| {
                order.push(id);
                Group {
                    display,
                    rows: Vec::new(),
                }
            })
            .rows
            .push(row);
    }
    let metric_values: Vec<Vec<Option<f64>>> = metrics
        .iter()
        .map(|m| -> PolarsResult<_> {
            Ok(runs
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
    let references: Vec<&GroupKey> = order.iter().filter(|(v, _)| v == reference).collect();
    let mut out = Vec::new();
    for other in order.iter().filter(|(v, _)| v != reference) {
        let g = &groups[other];
        for r in references.iter().filter(|r| compatible(&r.1, &other.1)) {
            let rg = &groups[*r];
            let merged: Vec<(String, Option<String>)> = axes
                .iter()
                .zip(g.display.iter().zip(&rg.display))
                .map(|(a, (x, y))| ((*a).clone(), x.clone().or_else(|| y.clone())))
                .collect();
            for (m, values) in metrics.iter().zip(&metric_values) {
                let sample = |rows: &[usize]| -> Result<Vec<(u32, f64)>, Unpaired> {
                    let mut pairs = Vec::new();
                    for &row in rows {
                        let replicate = match &replicates {
                            None => 0,
                            Some(reps) => match reps[row] {
                                Some(r) => u32::try_from(r)
                                    .map_err(|_| Unpaired::ReplicateOutOfRange(r))?,
                                None => continue,
                            },
                        };
                        match values[row] {
                            Some(v) if ok[row] => pairs.push((replicate, v)),
                            // Diverged and failed runs have no metric:
                            // their replicate simply does not pair.
                            _ => pairs.push((replicate, f64::NAN)),
                        }
                    }
                    Ok(pairs)
                };
                let result = sample(&rg.rows).and_then(|reference_values| {
                    let other_values = sample(&g.rows)?;
                    compare_paired(
                        &reference_values,
                        &other_values,
                        metric_direction(m).0,
                        ALPHA,
                    )
                    .map_err(Unpaired::Refused)
                });
                out.push(VariantComparison {
                    axes: merged.clone(),
                    variant: other.0.clone(),
                    reference: reference.to_string(),
                    metric: m.clone(),
                    result,
                });
            }
        }
    }
    Ok(out)
}

/// The comparisons as a table (`comparisons.parquet`): the grouping axes
/// (String, null where the axis applies to neither variant), `variant`,
/// `reference`, `metric`, `n_pairs` (UInt32), `mean_difference` (other −
/// reference), `ci95_low`, `ci95_high`, `relative_change` (mean difference
/// / reference mean), `p_value` (Wilcoxon signed-rank, two-sided),
/// `verdict` (as [`VariantComparison::verdict_text`]), `note` (why there is no
/// comparison).
pub fn comparisons_frame(comparisons: &[VariantComparison]) -> PolarsResult<DataFrame> {
    let height = comparisons.len();
    let mut columns = Vec::new();
    let axis_names: Vec<String> = comparisons
        .first()
        .map(|c| c.axes.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    for (i, name) in axis_names.iter().enumerate() {
        columns.push(Column::new(
            name.into(),
            comparisons
                .iter()
                .map(|c| c.axes[i].1.clone())
                .collect::<Vec<_>>(),
        ));
    }
    let text = |name: &str, f: &dyn Fn(&VariantComparison) -> Option<String>| {
        Column::new(name.into(), comparisons.iter().map(f).collect::<Vec<_>>())
    };
    let float = |name: &str, f: &dyn Fn(&PairedComparison) -> Option<f64>| {
        Column::new(
            name.into(),
            comparisons
                .iter()
                .map(|c| c.result.as_ref().ok().and_then(f))
                .collect::<Vec<_>>(),
        )
    };
    columns.push(text("variant", &|c| Some(c.variant.clone())));
    columns.push(text("reference", &|c| Some(c.reference.clone())));
    columns.push(text("metric", &|c| Some(c.metric.clone())));
    columns.push(Column::new(
        "n_pairs".into(),
        comparisons
            .iter()
            .map(|c| c.result.as_ref().map_or(0, |r| r.n_pairs() as u32))
            .collect::<Vec<_>>(),
    ));
    columns.push(float("mean_difference", &|r| r.mean_difference()));
    columns.push(float("ci95_low", &|r| r.ci95().map(|c| c.lo)));
    columns.push(float("ci95_high", &|r| r.ci95().map(|c| c.hi)));
    columns.push(float("relative_change", &|r| r.relative_change));
    columns.push(float("p_value", &|r| r.p_value()));
    columns.push(text("verdict", &|c| Some(c.verdict_text().to_string())));
    columns.push(text("note", &|c| {
        c.result.as_ref().err().map(ToString::to_string)
    }));
    DataFrame::new(height, columns)
}
