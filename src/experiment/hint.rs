//! Wording shared by the problems of an experiment file: the did-you-mean
//! hint for a misspelt name, and a value shown in a message.

use serde_yaml_ng::Value;

/// Jaro–Winkler similarity from which a candidate counts as "close".
const CLOSE: f64 = 0.8;

/// The candidate closest to `word` (Jaro–Winkler similarity ≥ 0.8), if any.
pub(crate) fn closest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score >= CLOSE)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// `` (did you mean `x`?)`` for the closest candidate, or nothing.
pub(crate) fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> String {
    closest(word, candidates)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// A YAML value in a message: flow style, one line, strings quoted.
pub(crate) fn show(value: &Value) -> String {
    match serde_json::to_string(value) {
        Ok(s) => s,
        Err(_) => format!("{value:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closest_name_is_suggested_only_when_close() {
        let names = ["trajectories", "every"];
        assert_eq!(closest("evry", names), Some("every"));
        assert_eq!(did_you_mean("evry", names), " (did you mean `every`?)");
        assert_eq!(closest("zzz", names), None);
        assert_eq!(did_you_mean("zzz", names), "");
    }

    #[test]
    fn values_show_on_one_line_with_strings_quoted() {
        let v: Value = serde_yaml_ng::from_str("{a: [1, 2.5], b: c}").unwrap();
        assert_eq!(show(&v), r#"{"a":[1,2.5],"b":"c"}"#);
    }
}
