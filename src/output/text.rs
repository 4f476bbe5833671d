//! How a value is shown as text in the tables: the plan's table, the axis
//! columns of `runs.parquet` and the report's cells all go through
//! [`value_text`]; text written into the markdown reports goes through
//! [`markdown_text`].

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

/// Text as it was written, for a markdown table cell or heading: `&`, `<`
/// and `>` become HTML entities (so `<script>` shows, and does nothing), and
/// the characters that start markdown inside a line (backslash, backtick,
/// `*`, `_`, `[`, `]`, `|`, `~`, `#`, `$`) get a backslash (CommonMark:
/// any ASCII punctuation may be backslash-escaped), so that code spans,
/// `*bold*`, links, math and `|` show as themselves. Line breaks become
/// spaces. `nn+pd`, `1.5` and `ff (paper)` stay as they are.
pub fn markdown_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '\\' | '`' | '*' | '_' | '[' | ']' | '|' | '~' | '#' | '$' => {
                out.push('\\');
                out.push(c);
            }
            // A line break would end the table row.
            '\n' | '\r' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Four significant digits; scientific notation outside [10⁻³, 10⁵).
pub(crate) fn format_number(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() || !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:.3e}")
    } else {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn markdown_text_escapes_html_and_markdown_punctuation() {
        assert_eq!(markdown_text("nn+pd (1.5)"), "nn+pd (1.5)");
        assert_eq!(
            markdown_text("<script>alert(1)</script>"),
            "&lt;script&gt;alert(1)&lt;/script&gt;"
        );
        assert_eq!(
            markdown_text("`x` *b* _i_ [l](u) $m$"),
            "\\`x\\` \\*b\\* \\_i\\_ \\[l\\](u) \\$m\\$"
        );
        assert_eq!(markdown_text("a|b\nc"), "a\\|b c");
        assert_eq!(markdown_text("A&B"), "A&amp;B");
        assert_eq!(markdown_text("plain 0 1"), "plain 0 1");
    }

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
