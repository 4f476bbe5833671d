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
/// 320 MB of them). `row` must be cheap and give the same row each time it
/// is asked.
pub(crate) fn runs_frame_of<'a>(
    shape: TableShape<'_>,
    height: usize,
    row: impl Fn(usize) -> RunRow<'a>,
) -> PolarsResult<DataFrame> {
    let mut records = RecordColumns::with_capacity(height);
    for i in 0..height {
        records.push(&row(i));
    }
    runs_frame_from(shape, height, |i| row(i).place(), records)
}

/// Where a run stands in its plan: what a row of `runs.parquet` says of a
/// run besides its record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunPlace<'a> {
    /// Position in the plan (0-based).
    pub(crate) index: usize,
    /// Variant name, with variants.
    pub(crate) variant: Option<&'a str>,
    /// Replicate index, with replicates.
    pub(crate) replicate: Option<u32>,
    /// One value per axis of [`TableShape::axis_names`].
    pub(crate) axes: &'a [Option<std::sync::Arc<serde_json::Value>>],
}

impl<'a> RunRow<'a> {
    /// The row's [`RunPlace`].
    pub(crate) fn place(&self) -> RunPlace<'a> {
        RunPlace {
            index: self.index,
            variant: self.variant,
            replicate: self.replicate,
            axes: self.axes,
        }
    }
}

/// The columns of `runs.parquet` that come from the runs' records (run
/// id, status, error, divergence time, metrics, wall time, model version),
/// built a row at a time in their final form (a value and a validity bit
/// each), so that whoever holds the records can let each go once its row
/// is in: at a million runs the records and these columns are each about
/// a quarter of a gigabyte, and are then never both held whole.
pub(crate) struct RecordColumns {
    run_id: StringChunkedBuilder,
    status: StringChunkedBuilder,
    error: StringChunkedBuilder,
    diverged_at: PrimitiveChunkedBuilder<Float64Type>,
    metrics: Vec<PrimitiveChunkedBuilder<Float64Type>>,
    wall_ms: PrimitiveChunkedBuilder<Float64Type>,
    model_version: PrimitiveChunkedBuilder<UInt32Type>,
    rows: usize,
}

impl RecordColumns {
    /// Empty columns with room for `height` rows.
    pub(crate) fn with_capacity(height: usize) -> Self {
        let float = |name: &str| PrimitiveChunkedBuilder::<Float64Type>::new(name.into(), height);
        Self {
            run_id: StringChunkedBuilder::new(RUN_ID.into(), height),
            status: StringChunkedBuilder::new(STATUS.into(), height),
            error: StringChunkedBuilder::new(ERROR.into(), height),
            diverged_at: float(DIVERGED_AT),
            metrics: Metrics::NAMES.iter().map(|name| float(name)).collect(),
            wall_ms: float(WALL_MS),
            model_version: PrimitiveChunkedBuilder::new(MODEL_VERSION.into(), height),
            rows: 0,
        }
    }

    /// Append the record columns of `row` (its place is not read).
    pub(crate) fn push(&mut self, row: &RunRow<'_>) {
        self.run_id.append_value(row.run_id);
        self.status.append_value(row.status);
        self.error.append_option(row.error);
        self.diverged_at.append_option(row.diverged_at);
        for (column, value) in self.metrics.iter_mut().zip(row.metrics) {
            column.append_option(value);
        }
        self.wall_ms.append_value(row.wall_ms);
        self.model_version.append_value(row.model_version);
        self.rows += 1;
    }
}

/// The `runs.parquet` frame of `height` runs: `records`, pushed in row
/// order, and `place(0)`, …, `place(height - 1)` (cheap, the same each
/// time asked), in the table's column order (see [`runs_frame`]).
pub(crate) fn runs_frame_from<'a>(
    shape: TableShape<'_>,
    height: usize,
    place: impl Fn(usize) -> RunPlace<'a>,
    records: RecordColumns,
) -> PolarsResult<DataFrame> {
    if records.rows != height {
        polars_bail!(ShapeMismatch: "{} records for {height} runs", records.rows);
    }
    let places = || (0..height).map(&place);
    let mut columns = vec![
        records.run_id.finish().into_column(),
        Column::new(
            RUN_INDEX.into(),
            places().map(|r| r.index as u64).collect::<Vec<_>>(),
        ),
    ];
    if shape.variants {
        columns.push(Column::new(
            VARIANT.into(),
            places().map(|r| r.variant).collect::<Vec<_>>(),
        ));
    }
    if shape.replicates {
        columns.push(Column::new(
            REPLICATE.into(),
            places()
                .map(|r| r.replicate.map(i64::from))
                .collect::<Vec<_>>(),
        ));
    }
    for (a, name) in shape.axis_names.iter().enumerate() {
        let values: Vec<Option<&serde_json::Value>> = places()
            .map(|r| r.axes.get(a).and_then(Option::as_deref))
            .collect();
        columns.push(axis_column(name, &values));
    }
    columns.push(records.status.finish().into_column());
    columns.push(records.error.finish().into_column());
    columns.push(records.diverged_at.finish().into_column());
    columns.extend(
        records
            .metrics
            .into_iter()
            .map(|m| m.finish().into_column()),
    );
    columns.push(records.wall_ms.finish().into_column());
    // Lets `compare` tell a stale baseline (every run id changed) from missing runs.
    columns.push(records.model_version.finish().into_column());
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

    fn two_rows<'a>(axes: &'a [Option<std::sync::Arc<serde_json::Value>>]) -> Vec<RunRow<'a>> {
        let mut metrics = [None; Metrics::NAMES.len()];
        metrics[0] = Some(0.5);
        let ok = RunRow {
            run_id: "00000000000000aa",
            index: 0,
            variant: Some("pd"),
            replicate: None,
            axes,
            status: "ok",
            error: None,
            diverged_at: None,
            metrics,
            wall_ms: 1.25,
            model_version: 2,
        };
        let failed = RunRow {
            run_id: "00000000000000bb",
            index: 1,
            status: "failed",
            error: Some("boom"),
            diverged_at: Some(3.0),
            metrics: [None; Metrics::NAMES.len()],
            ..ok.clone()
        };
        vec![ok, failed]
    }

    #[test]
    fn the_frame_has_its_columns_in_order_with_every_value_and_null() {
        let axes = [Some(std::sync::Arc::new(json!(10.5)))];
        let rows = two_rows(&axes);
        let names = ["robot.mass".to_string()];
        let shape = TableShape {
            axis_names: &names,
            variants: true,
            replicates: false,
        };
        let frame = runs_frame(shape, &rows).unwrap();
        let mut expected = vec![
            RUN_ID,
            RUN_INDEX,
            VARIANT,
            "robot.mass",
            STATUS,
            ERROR,
            DIVERGED_AT,
        ];
        expected.extend(Metrics::NAMES);
        expected.extend([WALL_MS, MODEL_VERSION]);
        let got: Vec<&str> = frame
            .get_column_names()
            .iter()
            .map(|n| n.as_str())
            .collect();
        assert_eq!(got, expected);
        let text = |c: &str| frame[c].str().unwrap().iter().collect::<Vec<_>>();
        assert_eq!(
            text(RUN_ID),
            [Some("00000000000000aa"), Some("00000000000000bb")]
        );
        assert_eq!(text(STATUS), [Some("ok"), Some("failed")]);
        assert_eq!(text(ERROR), [None, Some("boom")]);
        let float = |c: &str| frame[c].f64().unwrap().iter().collect::<Vec<_>>();
        assert_eq!(float(DIVERGED_AT), [None, Some(3.0)]);
        assert_eq!(float(Metrics::NAMES[0]), [Some(0.5), None]);
        assert_eq!(float(Metrics::NAMES[1]), [None, None]);
        assert_eq!(float(WALL_MS), [Some(1.25), Some(1.25)]);
        assert_eq!(float("robot.mass"), [Some(10.5), Some(10.5)]);
        let version: Vec<Option<u32>> = frame[MODEL_VERSION].u32().unwrap().iter().collect();
        assert_eq!(version, [Some(2), Some(2)]);
    }

    #[test]
    fn record_columns_of_another_height_are_refused() {
        let rows = two_rows(&[]);
        let shape = TableShape {
            axis_names: &[],
            variants: false,
            replicates: false,
        };
        let mut records = RecordColumns::with_capacity(2);
        records.push(&rows[0]);
        let made = runs_frame_from(shape, 2, |i| rows[i].place(), records);
        assert!(
            made.unwrap_err()
                .to_string()
                .contains("1 records for 2 runs")
        );
    }
}
