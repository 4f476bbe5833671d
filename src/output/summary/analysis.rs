//! What the summary and the report's analysis show: the experiment file's
//! `analysis:` section ([`Analysis`], its data types and checks live in
//! `experiment::analysis`, with the file they come from), and its defaults
//! filled in from the results ([`Analysis::resolve`] → [`Resolved`]).

use polars::prelude::*;

use super::{axis_columns, metric_columns};
use crate::metrics::Metrics;
use crate::output::runs_table::{REPLICATE, VARIANT};
use crate::stats::Correction;

pub use crate::experiment::analysis::{Analysis, BestSpec, HeatmapSpec, PivotSpec, PlotsSpec};

/// An [`Analysis`] with every default filled in from a `runs.parquet` frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// Grouping axes, in table order.
    pub group_by: Vec<String>,
    /// The reference variant (None without variants).
    pub reference: Option<String>,
    /// Metrics of the tables, each a column of the runs.
    pub metrics: Vec<String>,
    /// The pivot table; None when there is no column axis.
    pub pivot: Option<ResolvedPivot>,
    /// Best (metric, over, per).
    pub best: (String, Option<String>, Vec<String>),
    /// Line plots on.
    pub lines: bool,
    /// Heatmap axes (x, y).
    pub heatmap: Option<(String, String)>,
    /// Numeric grouping axes other than `variant` (for the line plots).
    pub numeric_axes: Vec<String>,
    /// How the comparisons' p-values are adjusted.
    pub correction: Correction,
    /// Relative margins by metric.
    pub margin: Vec<(String, f64)>,
}

/// A field of the `analysis:` section that names what the results lack;
/// the message names the key path and lists what the results have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// An axis name that is not a column of the runs.
    #[error("analysis.{field}: `{name}` is not an axis of the results; axes: {}", .axes.join(", "))]
    NotAnAxis {
        /// The key under `analysis` (`group_by`, `pivot.rows`, …).
        field: &'static str,
        /// The name given.
        name: String,
        /// The axes of the results.
        axes: Vec<String>,
    },
    /// A metric name that is not a metric column of the runs.
    #[error("analysis.{field}: `{name}` is not a metric of the results; metrics: {}", .metrics.join(", "))]
    NotAMetric {
        /// The key under `analysis` (`metrics`, `pivot.metric`, `best.metric`).
        field: &'static str,
        /// The name given.
        name: String,
        /// The metrics of the results.
        metrics: Vec<&'static str>,
    },
    /// `analysis.reference` names no variant of the runs.
    #[error("analysis.reference: `{name}` is not a variant of the results; variants: {}", .variants.join(", "))]
    NotAVariant {
        /// The name given.
        name: String,
        /// The variants of the results.
        variants: Vec<String>,
    },
}

/// The pivot of a [`Resolved`] analysis: mean ± std of `metric`, a row per
/// value of the `rows` axis, a column per value of the `columns` axis.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedPivot {
    /// The rows axis; None when there is no other grouping axis.
    pub rows: Option<String>,
    /// The columns axis.
    pub columns: String,
    /// The metric shown.
    pub metric: String,
}

/// Whether a column holds numbers.
fn is_numeric(runs: &DataFrame, name: &str) -> bool {
    runs.column(name)
        .is_ok_and(|c| c.dtype().is_primitive_numeric())
}

impl Analysis {
    /// The defaults filled in from `runs` (a `runs.parquet` frame); an error
    /// names a field whose axis, variant or metric the runs do not have.
    /// Without `metrics`, the metrics of [`Metrics::TABLE`] marked
    /// [`in_summary`](crate::metrics::Metric::in_summary) that some run has.
    pub fn resolve(&self, runs: &DataFrame) -> Result<Resolved, AnalysisError> {
        let axes = axis_columns(runs);
        let metrics_present = metric_columns(runs);
        let axis = |field: &'static str, name: &str| -> Result<String, AnalysisError> {
            if axes.iter().any(|a| a == name) {
                Ok(name.to_string())
            } else {
                Err(AnalysisError::NotAnAxis {
                    field,
                    name: name.to_string(),
                    axes: axes.clone(),
                })
            }
        };
        let metric = |field: &'static str, name: &str| -> Result<String, AnalysisError> {
            if metrics_present.contains(&name) {
                Ok(name.to_string())
            } else {
                Err(AnalysisError::NotAMetric {
                    field,
                    name: name.to_string(),
                    metrics: metrics_present.clone(),
                })
            }
        };
        let group_by = match &self.group_by {
            Some(list) => list
                .iter()
                .map(|a| axis("group_by", a))
                .collect::<Result<Vec<_>, _>>()?,
            None => axes
                .iter()
                .filter(|a| a.as_str() != REPLICATE && !self.drawn.contains(a))
                .cloned()
                .collect(),
        };
        let variants = variant_names(runs);
        let reference = match (&self.reference, variants.first()) {
            (Some(r), _) if variants.contains(r) => Some(r.clone()),
            (Some(r), _) => {
                return Err(AnalysisError::NotAVariant {
                    name: r.clone(),
                    variants,
                });
            }
            (None, first) => first.cloned(),
        };
        let has_values = |m: &str| runs.column(m).is_ok_and(|c| c.null_count() < c.len());
        let metrics = match &self.metrics {
            Some(list) => list
                .iter()
                .map(|m| metric("metrics", m))
                .collect::<Result<Vec<_>, _>>()?,
            None => Metrics::TABLE
                .iter()
                .filter(|m| m.in_summary && has_values(m.name))
                .map(|m| m.name.to_string())
                .collect(),
        };
        // With no metric to show, the pivot and the best follow the first
        // default one.
        let first_metric = metrics.first().cloned().unwrap_or_else(|| {
            let first = Metrics::TABLE.iter().find(|m| m.in_summary);
            first.map_or(Metrics::NAMES[0], |m| m.name).to_string()
        });
        let pivot_spec = self.pivot.clone().unwrap_or_default();
        let columns = match &pivot_spec.columns {
            Some(c) => Some(axis("pivot.columns", c)?),
            None => group_by.iter().find(|a| a.as_str() == VARIANT).cloned(),
        };
        let pivot = match columns {
            None => None,
            Some(columns) => {
                let rows = match &pivot_spec.rows {
                    Some(r) => Some(axis("pivot.rows", r)?),
                    None => group_by.iter().find(|a| **a != columns).cloned(),
                };
                let m = match &pivot_spec.metric {
                    Some(m) => metric("pivot.metric", m)?,
                    None => first_metric.clone(),
                };
                Some(ResolvedPivot {
                    rows,
                    columns,
                    metric: m,
                })
            }
        };
        let best_spec = self.best.clone().unwrap_or_default();
        let best = (
            match &best_spec.metric {
                Some(m) => metric("best.metric", m)?,
                None => first_metric.clone(),
            },
            best_spec
                .over
                .as_deref()
                .map(|o| axis("best.over", o))
                .transpose()?,
            best_spec
                .per
                .iter()
                .flatten()
                .map(|p| axis("best.per", p))
                .collect::<Result<Vec<_>, _>>()?,
        );
        let numeric_axes: Vec<String> = group_by
            .iter()
            .filter(|a| a.as_str() != VARIANT && is_numeric(runs, a))
            .cloned()
            .collect();
        let heatmap = match &self.plots.heatmap {
            HeatmapSpec::None => None,
            HeatmapSpec::Auto => match numeric_axes.as_slice() {
                [x, y, ..] => Some((x.clone(), y.clone())),
                _ => None,
            },
            HeatmapSpec::Axes(x, y) => Some((axis("plots.heatmap", x)?, axis("plots.heatmap", y)?)),
        };
        Ok(Resolved {
            group_by,
            reference,
            metrics,
            pivot,
            best,
            lines: self.plots.lines,
            heatmap,
            numeric_axes,
            correction: self.correction,
            margin: self.margin.clone(),
        })
    }
}

/// The distinct variants of the runs in first-appearance order (empty
/// without a `variant` column).
pub(crate) fn variant_names(runs: &DataFrame) -> Vec<String> {
    let Ok(column) = runs.column(VARIANT) else {
        return Vec::new();
    };
    let Ok(text) = column.str() else {
        return Vec::new();
    };
    let mut names: Vec<String> = Vec::new();
    for v in text.iter().flatten() {
        if !names.iter().any(|n| n == v) {
            names.push(v.to_string());
        }
    }
    names
}
