//! What the summary and the report's analysis show: the experiment file's
//! `analysis:` section ([`Analysis`], its data types and checks live in
//! `experiment::analysis`, with the file they come from), and its defaults
//! filled in from the results ([`Analysis::resolve`] → [`Resolved`]).

use polars::prelude::*;

use super::{axis_columns, metric_columns};
use crate::output::runs_table::{REPLICATE, VARIANT};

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
    pub fn resolve(&self, runs: &DataFrame) -> Result<Resolved, String> {
        let axes = axis_columns(runs);
        let metrics_present = metric_columns(runs);
        let axis = |what: &str, name: &str| -> Result<String, String> {
            if axes.iter().any(|a| a == name) {
                Ok(name.to_string())
            } else {
                Err(format!(
                    "analysis.{what}: `{name}` is not an axis of the results; axes: {}",
                    axes.join(", ")
                ))
            }
        };
        let metric = |what: &str, name: &str| -> Result<String, String> {
            if metrics_present.contains(&name) {
                Ok(name.to_string())
            } else {
                Err(format!(
                    "analysis.{what}: `{name}` is not a metric of the results; metrics: {}",
                    metrics_present.join(", ")
                ))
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
                return Err(format!(
                    "analysis.reference: `{r}` is not a variant of the results; variants: {}",
                    variants.join(", ")
                ));
            }
            (None, first) => first.cloned(),
        };
        let has_values = |m: &str| runs.column(m).is_ok_and(|c| c.null_count() < c.len());
        let metrics = match &self.metrics {
            Some(list) => list
                .iter()
                .map(|m| metric("metrics", m))
                .collect::<Result<Vec<_>, _>>()?,
            None => [
                "rms_position_error",
                "rms_position_error_after_change",
                "control_effort",
            ]
            .into_iter()
            .filter(|m| has_values(m))
            .map(String::from)
            .collect(),
        };
        let first_metric = metrics
            .first()
            .cloned()
            .unwrap_or_else(|| "rms_position_error".to_string());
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
