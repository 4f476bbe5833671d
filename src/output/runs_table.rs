//! The `runs.parquet` table of an experiment, one row per run of the plan in
//! run order: its column names (the one place they are spelled), the writer
//! ([`runs_frame`] of plain [`RunRow`]s, which the runner builds from its
//! plan and records) and the reader ([`run_summaries`], used by `report`,
//! `compare` and the summary). It imports neither the experiment nor the
//! runner: the runner imports it.

use polars::prelude::*;

use super::text::{DEFAULT_DIGITS, distinguishing_digits, format_significant, value_text};
use crate::metrics::Metrics;

/// What to do about a `runs.parquet` that cannot be read (missing, torn,
/// hand-edited), for the errors of those who read it.
pub(crate) const READ_HINT: &str =
    "`neurointerface run` on the experiment writes it, or rebuilds it from the stored records";

/// Column: the run id (16 hex digits).
pub(crate) const RUN_ID: &str = "run_id";
/// Column: the run's position in the plan (0-based).
pub(crate) const RUN_INDEX: &str = "run_index";
/// Column: the variant name (only when the experiment has variants).
pub(crate) const VARIANT: &str = "variant";
/// Column: the replicate index, 0-based (only with `replicates:`).
pub(crate) const REPLICATE: &str = "replicate";
/// Column: `ok`, `diverged` or `failed`.
pub(crate) const STATUS: &str = "status";
/// Column: the failure message of a failed run.
pub(crate) const ERROR: &str = "error";
/// Column: the divergence time [s] of a diverged run.
pub(crate) const DIVERGED_AT: &str = "diverged_at";
/// Column: wall-clock time of the run [ms].
pub(crate) const WALL_MS: &str = "wall_ms";
/// Column: the model version the run was made with.
pub(crate) const MODEL_VERSION: &str = "model_version";

/// One run as a row of `runs.parquet`: plain values, built by the runner
/// from its plan and records (so this module imports neither).
#[derive(Debug, Clone)]
pub(crate) struct RunRow<'a> {
    /// Run id (16 hex digits).
    pub(crate) run_id: &'a str,
    /// Position in the plan (0-based).
    pub(crate) index: usize,
    /// Variant name, with variants.
    pub(crate) variant: Option<&'a str>,
    /// Replicate index, with replicates.
    pub(crate) replicate: Option<u32>,
    /// One value per axis of [`TableShape::axis_names`]; None where the
    /// axis does not apply to the run.
    pub(crate) axes: &'a [Option<std::sync::Arc<serde_json::Value>>],
    /// `ok`, `diverged` or `failed`.
    pub(crate) status: &'a str,
    /// The failure message of a failed run.
    pub(crate) error: Option<&'a str>,
    /// Divergence time [s] of a diverged run.
    pub(crate) diverged_at: Option<f64>,
    /// The docs/model.md §12 metrics, in [`Metrics::NAMES`] order.
    pub(crate) metrics: [Option<f64>; Metrics::NAMES.len()],
    /// Wall-clock time of the run [ms].
    pub(crate) wall_ms: f64,
    /// The model version the run was made with.
    pub(crate) model_version: u32,
}

/// The columns a table has besides the fixed ones.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TableShape<'a> {
    /// The axis names (grid, zip and drawn keys), without `variant`.
    pub(crate) axis_names: &'a [String],
    /// A `variant` column.
    pub(crate) variants: bool,
    /// A `replicate` column.
    pub(crate) replicates: bool,
}

/// The `runs.parquet` table, one row per run in the order given. Axis
/// columns take their type from the resolved values: Boolean, Int64,
/// Float64 or String; a list or mapping value is stored as its JSON text
/// (e.g. `[1.0,1.0,1.0]`); null where the axis does not apply to the run.
pub(crate) fn runs_frame(shape: TableShape<'_>, rows: &[RunRow<'_>]) -> PolarsResult<DataFrame> {
    runs_frame_of(shape, rows.len(), |i| rows[i].clone())
}

/// [`runs_frame`] of the `height` rows `row(0)`, …, `row(height - 1)`,
/// built column by column: no vector of rows is made (at a million runs,
/// 320 MB of them), each column asks `row` for its rows in turn. `row` must
/// be cheap and give the same row each time it is asked.
pub(crate) fn runs_frame_of<'a>(
    shape: TableShape<'_>,
    height: usize,
    row: impl Fn(usize) -> RunRow<'a>,
) -> PolarsResult<DataFrame> {
    let rows = || (0..height).map(&row);
    let mut columns = vec![
        Column::new(RUN_ID.into(), rows().map(|r| r.run_id).collect::<Vec<_>>()),
        Column::new(
            RUN_INDEX.into(),
            rows().map(|r| r.index as u64).collect::<Vec<_>>(),
        ),
    ];
    if shape.variants {
        columns.push(Column::new(
            VARIANT.into(),
            rows().map(|r| r.variant).collect::<Vec<_>>(),
        ));
    }
    if shape.replicates {
        columns.push(Column::new(
            REPLICATE.into(),
            rows()
                .map(|r| r.replicate.map(i64::from))
                .collect::<Vec<_>>(),
        ));
    }
    for (a, name) in shape.axis_names.iter().enumerate() {
        let values: Vec<Option<&serde_json::Value>> = rows()
            .map(|r| r.axes.get(a).and_then(Option::as_deref))
            .collect();
        columns.push(axis_column(name, &values));
    }
    columns.push(Column::new(
        STATUS.into(),
        rows().map(|r| r.status).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        ERROR.into(),
        rows().map(|r| r.error).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        DIVERGED_AT.into(),
        rows().map(|r| r.diverged_at).collect::<Vec<_>>(),
    ));
    for (m, name) in Metrics::NAMES.iter().enumerate() {
        columns.push(Column::new(
            (*name).into(),
            rows().map(|r| r.metrics[m]).collect::<Vec<_>>(),
        ));
    }
    columns.push(Column::new(
        WALL_MS.into(),
        rows().map(|r| r.wall_ms).collect::<Vec<_>>(),
    ));
    // Lets `compare` tell a stale baseline (every run id changed) from missing runs.
    columns.push(Column::new(
        MODEL_VERSION.into(),
        rows().map(|r| r.model_version).collect::<Vec<_>>(),
    ));
    DataFrame::new(height, columns)
}

fn axis_column(name: &str, values: &[Option<&serde_json::Value>]) -> Column {
    use serde_json::Value as J;
    let present = || values.iter().flatten();
    let any = values.iter().any(Option::is_some);
    if any && present().all(|v| v.is_boolean()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_bool))
                .collect::<Vec<_>>(),
        );
    }
    if any && present().all(|v| v.is_i64()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_i64))
                .collect::<Vec<_>>(),
        );
    }
    if any && present().all(|v| v.is_number()) {
        return Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.and_then(J::as_f64))
                .collect::<Vec<_>>(),
        );
    }
    Column::new(
        name.into(),
        values
            .iter()
            .map(|v| v.and_then(value_text))
            .collect::<Vec<_>>(),
    )
}

/// One row of `runs.parquet`, as text for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Run id.
    pub run_id: String,
    /// (axis name, value) for every axis column, `-` where it does not
    /// apply. The names are shared by every run of a table (one allocation
    /// an axis, not one a run and axis).
    pub axes: Vec<(std::sync::Arc<str>, String)>,
    /// `ok`, `diverged` or `failed`.
    pub status: String,
    /// The failure message.
    pub error: Option<String>,
    /// Divergence time, in s.
    pub diverged_at: Option<f64>,
    /// Every docs/model.md §12 metric, in [`Metrics::NAMES`] order (by
    /// name: [`RunSummary::metric`]). A fixed array: a million runs'
    /// summaries hold no vector and no name of their own.
    pub metrics: [Option<f64>; Metrics::NAMES.len()],
}

impl RunSummary {
    /// A metric by name.
    pub fn metric(&self, name: &str) -> Option<f64> {
        Metrics::NAMES
            .iter()
            .position(|n| *n == name)
            .and_then(|i| self.metrics[i])
    }

    /// A short label: the axis values, `name=value` joined by commas.
    pub fn label(&self) -> String {
        if self.axes.is_empty() {
            return self.run_id.clone();
        }
        self.axes
            .iter()
            .map(|(name, value)| {
                let short = name.rsplit('.').next().unwrap_or(name);
                if &**name == "variant" {
                    value.clone()
                } else {
                    format!("{short}={value}")
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A cell of `runs.parquet` as text: a float to four significant digits
/// ([`format_number`]), anything else as [`value_text`] shows the value
/// it holds; None for null.
pub(crate) fn cell_text(value: AnyValue<'_>) -> Option<String> {
    cell_text_digits(value, DEFAULT_DIGITS)
}

/// [`cell_text`] with floats to `sig` significant digits (see
/// [`column_digits`]).
pub(crate) fn cell_text_digits(value: AnyValue<'_>, sig: usize) -> Option<String> {
    let value: serde_json::Value = match value {
        AnyValue::Float64(v) => return Some(format_significant(v, sig)),
        AnyValue::Null => serde_json::Value::Null,
        AnyValue::Boolean(b) => b.into(),
        AnyValue::Int64(i) => i.into(),
        AnyValue::UInt64(u) => u.into(),
        AnyValue::String(s) => s.into(),
        AnyValue::StringOwned(s) => s.as_str().into(),
        other => other.to_string().into(),
    };
    value_text(&value)
}

/// The significant digits with which the floats of column `name` of
/// `frame` all print differently ([`distinguishing_digits`]; 4 for a
/// column that is not Float64 or is missing).
pub(crate) fn column_digits(frame: &DataFrame, name: &str) -> usize {
    match frame.column(name).ok().and_then(|c| c.f64().ok()) {
        Some(values) => {
            let values: Vec<f64> = values.iter().flatten().collect();
            distinguishing_digits(&values)
        }
        None => DEFAULT_DIGITS,
    }
}

/// Columns of `runs.parquet` that are neither an axis nor a metric.
const NOT_AXES: [&str; 7] = [
    RUN_ID,
    RUN_INDEX,
    STATUS,
    ERROR,
    DIVERGED_AT,
    WALL_MS,
    MODEL_VERSION,
];

/// The axis columns of a `runs.parquet` frame (`variant`, `replicate` and
/// every grid, zip and drawn axis: every column that is neither fixed nor
/// a metric), in table order.
pub fn axis_columns(frame: &DataFrame) -> Vec<String> {
    frame
        .get_column_names()
        .into_iter()
        .map(|n| n.to_string())
        .filter(|n| !NOT_AXES.contains(&n.as_str()) && !Metrics::NAMES.contains(&n.as_str()))
        .collect()
}

/// Every row of a `runs.parquet` table as a [`RunSummary`], in table order.
/// `run_id` and `status` are required; `error`, `diverged_at` and metric
/// columns that are absent read as null. Every other column is an axis.
pub(crate) fn run_summaries(frame: &DataFrame) -> PolarsResult<Vec<RunSummary>> {
    let axis_names = axis_columns(frame);
    let shared_names: Vec<std::sync::Arc<str>> = axis_names
        .iter()
        .map(|a| std::sync::Arc::from(a.as_str()))
        .collect();
    let digits: Vec<usize> = axis_names.iter().map(|a| column_digits(frame, a)).collect();
    let text_at = |name: &str, i: usize| -> PolarsResult<Option<String>> {
        Ok(cell_text(frame.column(name)?.get(i)?))
    };
    let optional_text_at = |name: &str, i: usize| -> PolarsResult<Option<String>> {
        match frame.column(name) {
            Err(_) => Ok(None),
            Ok(_) => text_at(name, i),
        }
    };
    let float_at = |name: &str, i: usize| -> PolarsResult<Option<f64>> {
        Ok(match frame.column(name) {
            Err(_) => None,
            Ok(c) => c.get(i)?.extract::<f64>(),
        })
    };
    let mut runs = Vec::with_capacity(frame.height());
    for i in 0..frame.height() {
        let mut axes = Vec::with_capacity(axis_names.len());
        for ((axis, name), &sig) in axis_names.iter().zip(&shared_names).zip(&digits) {
            let text = cell_text_digits(frame.column(axis)?.get(i)?, sig);
            axes.push((name.clone(), text.unwrap_or_else(|| "-".into())));
        }
        let mut metrics = [None; Metrics::NAMES.len()];
        for (value, name) in metrics.iter_mut().zip(Metrics::NAMES) {
            *value = float_at(name, i)?;
        }
        runs.push(RunSummary {
            run_id: text_at(RUN_ID, i)?.unwrap_or_default(),
            axes,
            status: text_at(STATUS, i)?.unwrap_or_default(),
            error: optional_text_at(ERROR, i)?,
            diverged_at: float_at(DIVERGED_AT, i)?,
            metrics,
        });
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn column(values: &[Option<serde_json::Value>]) -> Column {
        let values: Vec<Option<&serde_json::Value>> = values.iter().map(Option::as_ref).collect();
        axis_column("a", &values)
    }

    #[test]
    fn axis_columns_are_typed_from_their_values() {
        let c = column(&[Some(json!(true)), None]);
        assert_eq!(c.dtype(), &DataType::Boolean);
        let c = column(&[Some(json!(3)), Some(json!(4))]);
        assert_eq!(c.dtype(), &DataType::Int64);
        // 10 and 12.5 together are floats, 10 read back as 10.0.
        let c = column(&[Some(json!(10)), Some(json!(12.5)), None]);
        assert_eq!(c.dtype(), &DataType::Float64);
        assert_eq!(c.f64().unwrap().get(0), Some(10.0));
        assert_eq!(c.null_count(), 1);
        // Anything else is text: strings as themselves, lists as JSON, null as null.
        let c = column(&[
            Some(json!("circle")),
            Some(json!([1.0, 2.5])),
            Some(serde_json::Value::Null),
        ]);
        let text: Vec<Option<&str>> = c.str().unwrap().iter().collect();
        assert_eq!(text, [Some("circle"), Some("[1.0,2.5]"), None]);
    }
}
