//! The `runs.parquet` table of an experiment: one row per run of the plan,
//! in run order.

use polars::prelude::*;

use super::record::RunRecord;
use crate::experiment::Plan;
use crate::metrics::Metrics;
use crate::output::value_text;

/// The `runs.parquet` table. Axis columns take their type from the
/// resolved values: Boolean, Int64, Float64 or String; a list or mapping
/// value is stored as its JSON text (e.g. `[1.0,1.0,1.0]`); null where the
/// axis does not apply to the run.
pub(crate) fn runs_frame(plan: &Plan, records: &[RunRecord]) -> PolarsResult<DataFrame> {
    let height = records.len();
    let mut columns = vec![
        Column::new(
            "run_id".into(),
            records.iter().map(|r| r.run_id.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "run_index".into(),
            plan.runs.iter().map(|r| r.index as u64).collect::<Vec<_>>(),
        ),
    ];
    if plan.has_variants() {
        columns.push(Column::new(
            "variant".into(),
            plan.runs
                .iter()
                .map(|r| r.variant.clone())
                .collect::<Vec<_>>(),
        ));
    }
    for (a, name) in plan.axis_names.iter().enumerate() {
        let values: Vec<Option<&serde_json::Value>> =
            plan.runs.iter().map(|r| r.axes[a].as_ref()).collect();
        columns.push(axis_column(name, &values));
    }
    columns.push(Column::new(
        "status".into(),
        records
            .iter()
            .map(|r| r.status.as_str())
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "error".into(),
        records.iter().map(|r| r.error.clone()).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "diverged_at".into(),
        records.iter().map(|r| r.diverged_at).collect::<Vec<_>>(),
    ));
    for (m, name) in Metrics::NAMES.iter().enumerate() {
        columns.push(Column::new(
            (*name).into(),
            records
                .iter()
                .map(|r| r.metrics.values()[m])
                .collect::<Vec<_>>(),
        ));
    }
    columns.push(Column::new(
        "wall_ms".into(),
        records.iter().map(|r| r.wall_ms).collect::<Vec<_>>(),
    ));
    // Lets `compare` tell a stale baseline (every run id changed) from missing runs.
    columns.push(Column::new(
        "model_version".into(),
        records.iter().map(|r| r.model_version).collect::<Vec<_>>(),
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
