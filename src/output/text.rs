//! How a value is shown as text in the tables: the plan's table, the axis
//! columns of `runs.parquet` and the report's cells all go through
//! [`value_text`].

/// A value as table text: None for null (a table shows `-` there), a
/// string as itself, anything else (a number, a boolean, a list, a
/// mapping) as its JSON text, e.g. `0.1`, `true`, `[1.0,1.0,1.0]`.
pub fn value_text(value: &serde_json::Value) -> Option<String> {
    match value {
        serde_json::Value::Null => None,
        serde_json::Value::String(s) => Some(s.clone()),
        other => Some(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn strings_are_themselves_and_the_rest_json() {
        assert_eq!(value_text(&json!(null)), None);
        assert_eq!(value_text(&json!("nn+pd")).as_deref(), Some("nn+pd"));
        assert_eq!(value_text(&json!(0.1)).as_deref(), Some("0.1"));
        assert_eq!(value_text(&json!(20.0)).as_deref(), Some("20.0"));
        assert_eq!(value_text(&json!(3)).as_deref(), Some("3"));
        assert_eq!(value_text(&json!(false)).as_deref(), Some("false"));
        assert_eq!(
            value_text(&json!([1.0, 1.0, 1.0])).as_deref(),
            Some("[1.0,1.0,1.0]")
        );
        assert_eq!(
            value_text(&json!({"kind": "line"})).as_deref(),
            Some(r#"{"kind":"line"}"#)
        );
    }
}
