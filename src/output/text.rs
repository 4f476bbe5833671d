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
    format_significant(v, DEFAULT_DIGITS)
}

/// Significant digits of a number in a table unless more are needed to
/// tell values apart ([`distinguishing_digits`]).
pub(crate) const DEFAULT_DIGITS: usize = 4;

/// `sig` significant digits (1 to 17); scientific notation outside
/// [10⁻³, 10⁵).
pub(crate) fn format_significant(v: f64, sig: usize) -> String {
    let sig = sig.clamp(1, 17);
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() || !(1e-3..1e5).contains(&v.abs()) {
        let decimals = sig - 1;
        format!("{v:.decimals$e}")
    } else {
        let digits = (sig as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    }
}

/// The fewest significant digits, at least [`DEFAULT_DIGITS`], with which
/// the distinct values of `values` all print differently through
/// [`format_significant`] (2.0001 and 2.0002 need 5; 17 tells any two
/// doubles apart).
pub(crate) fn distinguishing_digits(values: &[f64]) -> usize {
    let mut distinct: Vec<f64> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| a == b);
    (DEFAULT_DIGITS..17)
        .find(|&sig| {
            distinct
                .windows(2)
                .all(|w| format_significant(w[0], sig) != format_significant(w[1], sig))
        })
        .unwrap_or(17)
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
    fn digits_grow_until_the_values_differ() {
        assert_eq!(distinguishing_digits(&[1.0, 2.0, 3.0]), 4);
        assert_eq!(distinguishing_digits(&[2.0001, 2.0002]), 5);
        assert_eq!(format_significant(2.0001, 5), "2.0001");
        assert_eq!(format_significant(2.0002, 5), "2.0002");
        assert_eq!(distinguishing_digits(&[1e7, 1.00001e7]), 6);
        assert_eq!(format_significant(1.00001e7, 6), "1.00001e7");
        assert_eq!(distinguishing_digits(&[0.1, 0.1 + f64::EPSILON]), 16);
        // Neighbouring doubles need all 17.
        let next = f64::from_bits(0.1f64.to_bits() + 1);
        assert_eq!(distinguishing_digits(&[0.1, next]), 17);
        assert_eq!(distinguishing_digits(&[]), 4);
        assert_eq!(distinguishing_digits(&[5.0, 5.0]), 4);
        assert_eq!(format_significant(0.012345, 4), "0.01235");
        assert_eq!(format_significant(2.5e-5, 4), "2.500e-5");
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

/// Markdown tables longer than this show only their best and worst rows
/// (issue 24 §4): a report stays readable at any run count.
pub(crate) const TABLE_ROW_LIMIT: usize = 50;

/// The rows a markdown table of `n` rows shows: None (all of them) up to
/// [`TABLE_ROW_LIMIT`]; else the `TABLE_ROW_LIMIT / 2` best and as many
/// worst by `key`, best first (lower is better unless `higher_is_better`;
/// a row without a key ranks worst, ties by position).
pub(crate) fn best_and_worst(
    n: usize,
    key: impl Fn(usize) -> Option<f64>,
    higher_is_better: bool,
) -> Option<Vec<usize>> {
    if n <= TABLE_ROW_LIMIT {
        return None;
    }
    let mut order: Vec<(usize, Option<f64>)> = (0..n)
        .map(|i| (i, key(i).filter(|v| !v.is_nan())))
        .collect();
    order.sort_by(|a, b| {
        let by_value = match (a.1, b.1) {
            (Some(x), Some(y)) if higher_is_better => y.total_cmp(&x),
            (Some(x), Some(y)) => x.total_cmp(&y),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        };
        by_value.then(a.0.cmp(&b.0))
    });
    let half = TABLE_ROW_LIMIT / 2;
    let mut shown: Vec<usize> = order[..half].iter().map(|(i, _)| *i).collect();
    shown.extend(order[n - half..].iter().map(|(i, _)| *i));
    Some(shown)
}

/// The line above a table cut by [`best_and_worst`] to `shown` of its
/// `total` rows (`noun`s, e.g. "run"), ranked by `by` (markdown): which are
/// shown, and the file (`file`) that has every row.
pub(crate) fn cut_note(
    total: usize,
    noun: &str,
    shown: usize,
    higher_is_better: bool,
    by: &str,
    file: &str,
) -> String {
    let (best, worst) = if higher_is_better {
        ("highest", "lowest")
    } else {
        ("lowest", "highest")
    };
    format!(
        "{total} {noun}s: the {} with the {best} {by} and the {} with the {worst} (or none) \
         are shown, best first; every {noun} is in `{file}`.\n",
        shown / 2,
        shown - shown / 2
    )
}

#[cfg(test)]
mod best_and_worst_tests {
    use super::*;

    #[test]
    fn short_tables_show_everything_and_long_ones_their_ends() {
        assert_eq!(best_and_worst(TABLE_ROW_LIMIT, |_| Some(1.0), false), None);
        let n = 120;
        // Values 119 − i: row 119 is the lowest.
        let shown = best_and_worst(n, |i| Some((n - 1 - i) as f64), false).unwrap();
        assert_eq!(shown.len(), TABLE_ROW_LIMIT);
        assert_eq!(shown[0], 119);
        assert_eq!(shown[24], 95);
        assert_eq!(shown[25], 24);
        assert_eq!(shown[49], 0);
        // Higher is better: the other way round; a missing value ranks worst.
        let shown = best_and_worst(n, |i| (i != 5).then_some(i as f64), true).unwrap();
        assert_eq!((shown[0], shown[49]), (119, 5));
        assert_eq!(
            cut_note(120, "run", 50, false, "rms", "runs.parquet"),
            "120 runs: the 25 with the lowest rms and the 25 with the highest (or none) are \
             shown, best first; every run is in `runs.parquet`.\n"
        );
    }
}
