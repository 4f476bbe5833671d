//! The `analysis:` section of an experiment file (issue 9 §4): what the
//! summary groups by, the reference variant of the paired comparisons, the
//! metrics of the report's tables, the pivot, the best configuration and
//! the grid plots. Every key is optional (defaults: [`Analysis`]).
//!
//! ```yaml
//! analysis:
//!   group_by: [variant, disturbance.mass_change.factor]   # default: every axis but replicate and drawn keys
//!   reference: ff+pd                                       # default: the first variant
//!   metrics: [rms_position_error_after_change]             # default: rms_position_error, _after_change, control_effort
//!   pivot: {rows: disturbance.mass_change.factor, columns: variant, metric: rms_position_error}
//!   best: {metric: rms_position_error_after_change, over: controller.fuzzy.eta, per: [disturbance.mass_change.factor]}
//!   plots: {lines: true, heatmap: auto}                   # heatmap: auto | none | [x_axis, y_axis]
//!   correction: holm                                       # holm (default) | bh | none
//!   margin: {rms_position_error_after_change: 0.05}        # relative margins; default: none
//! ```
//!
//! Checked like every other section: unknown keys, wrong types, and names
//! that are not an axis, a variant or a metric are refused with the key
//! path, what is allowed and a did-you-mean.

use serde_yaml_ng::Value;

use super::hint::{did_you_mean, show};
use crate::config::ConfigIssue;
use crate::metrics::Metrics;
use crate::stats::Correction;

/// The `analysis:` section of an experiment file. Every field is optional;
/// `None` takes the default documented on it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Analysis {
    /// Grouping axes; default: every axis but `replicate` and the drawn keys.
    pub group_by: Option<Vec<String>>,
    /// Reference variant of the paired comparisons; default: the first variant.
    pub reference: Option<String>,
    /// Metrics of the report's tables; default: `rms_position_error`,
    /// `rms_position_error_after_change` (when a run has it, i.e. there is
    /// a mass change), `control_effort`.
    pub metrics: Option<Vec<String>>,
    /// The pivot table; absent: the defaults of [`PivotSpec`].
    pub pivot: Option<PivotSpec>,
    /// The best configuration per group; absent: the defaults of [`BestSpec`].
    pub best: Option<BestSpec>,
    /// The grid plots.
    pub plots: PlotsSpec,
    /// How the p-values of the paired comparisons are adjusted for their
    /// number (the family: every group × variant × metric of the
    /// comparisons); default Holm.
    pub correction: Correction,
    /// Relative margins δ by metric (0.05 is ±5 % of the reference mean):
    /// with one, a comparison of that metric can conclude "equivalent within
    /// ±δ" or "better/worse by more than δ"; default: none.
    pub margin: Vec<(String, f64)>,
    /// The keys of `replicates.draw` (they vary by replicate, so they are
    /// never grouping axes by default). Filled from the experiment file.
    pub drawn: Vec<String>,
}

/// `pivot: {rows, columns, metric}`: mean ± std of `metric`, one row per
/// value of `rows` (and of any other grouping axis, so that no groups are
/// pooled), one column per value of `columns`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PivotSpec {
    /// Default: the first grouping axis that is not `columns`.
    pub rows: Option<String>,
    /// Default: `variant`.
    pub columns: Option<String>,
    /// Default: the first analysis metric.
    pub metric: Option<String>,
}

/// `best: {metric, over, per}`: for each combination of the `per` axes,
/// the group with the best mean of `metric` among the groups where `over`
/// applies, with its interval.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BestSpec {
    /// Default: the first analysis metric.
    pub metric: Option<String>,
    /// The axis chosen; default: none (every group is a candidate).
    pub over: Option<String>,
    /// Default: none (one best over the whole experiment).
    pub per: Option<Vec<String>>,
}

/// `plots: {lines, heatmap}`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotsSpec {
    /// A line plot of the metric against each numeric grouping axis, one
    /// line per variant, with 95 % error bars; default true.
    pub lines: bool,
    /// Default [`HeatmapSpec::Auto`].
    pub heatmap: HeatmapSpec,
}

impl Default for PlotsSpec {
    fn default() -> Self {
        Self {
            lines: true,
            heatmap: HeatmapSpec::Auto,
        }
    }
}

/// `heatmap: auto | none | [x_axis, y_axis]`.
#[derive(Debug, Clone, PartialEq)]
pub enum HeatmapSpec {
    /// The first two numeric grouping axes, when there are two.
    Auto,
    /// No heatmap.
    None,
    /// These two axes (x, y).
    Axes(String, String),
}

/// Keys of `analysis:`.
const KEYS: [&str; 8] = [
    "group_by",
    "reference",
    "metrics",
    "pivot",
    "best",
    "plots",
    "correction",
    "margin",
];
const CORRECTIONS: [&str; 3] = ["holm", "bh", "none"];
const PIVOT_KEYS: [&str; 3] = ["rows", "columns", "metric"];
const BEST_KEYS: [&str; 3] = ["metric", "over", "per"];
const PLOTS_KEYS: [&str; 2] = ["lines", "heatmap"];

/// The names an `analysis:` section may use.
pub(crate) struct Names<'a> {
    /// Every axis of the results: `variant` (with variants), the grid and
    /// zip paths, `replicate` and the drawn keys (with replicates).
    pub(crate) axes: &'a [String],
    /// The variant names.
    pub(crate) variants: &'a [String],
    /// The drawn keys of `replicates.draw`.
    pub(crate) drawn: &'a [String],
}

struct Checker {
    issues: Vec<ConfigIssue>,
}

impl Checker {
    fn fail(&mut self, path: &str, message: String) {
        self.issues.push(ConfigIssue {
            path: path.to_string(),
            message,
        });
    }

    /// A mapping whose keys are among `allowed`.
    fn mapping<'v>(
        &mut self,
        path: &str,
        value: &'v Value,
        allowed: &[&str],
    ) -> Option<&'v serde_yaml_ng::Mapping> {
        let Value::Mapping(m) = value else {
            self.fail(
                path,
                format!("must be a mapping with the keys {}", allowed.join(", ")),
            );
            return None;
        };
        for key in m.keys() {
            match key.as_str() {
                Some(k) if allowed.contains(&k) => {}
                Some(k) => self.fail(
                    &format!("{path}.{k}"),
                    format!(
                        "unknown key `{k}`{}; allowed: {}",
                        did_you_mean(k, allowed.iter().copied()),
                        allowed.join(", ")
                    ),
                ),
                None => self.fail(path, "keys must be strings".into()),
            }
        }
        Some(m)
    }

    /// A name from `allowed` (what: "an axis", …).
    fn name(&mut self, path: &str, value: &Value, allowed: &[&str], what: &str) -> Option<String> {
        let Some(name) = value.as_str() else {
            self.fail(
                path,
                format!("must be {what}, a string (got {})", show(value)),
            );
            return None;
        };
        if allowed.contains(&name) {
            return Some(name.to_string());
        }
        self.fail(
            path,
            format!(
                "`{name}` is not {what} of this experiment{}; allowed: {}",
                did_you_mean(name, allowed.iter().copied()),
                if allowed.is_empty() {
                    "none".to_string()
                } else {
                    allowed.join(", ")
                }
            ),
        );
        None
    }

    /// A list of names from `allowed`.
    fn names(
        &mut self,
        path: &str,
        value: &Value,
        allowed: &[&str],
        what: &str,
    ) -> Option<Vec<String>> {
        let Value::Sequence(items) = value else {
            self.fail(
                path,
                format!("must be a list of {what}s (got {})", show(value)),
            );
            return None;
        };
        let mut out = Vec::new();
        for (i, item) in items.iter().enumerate() {
            if let Some(n) = self.name(&format!("{path}[{i}]"), item, allowed, what) {
                if out.contains(&n) {
                    self.fail(&format!("{path}[{i}]"), format!("`{n}` is listed twice"));
                } else {
                    out.push(n);
                }
            }
        }
        Some(out)
    }
}

/// Check an `analysis:` section (None or null: every default) against the
/// experiment's names. Returns what it says (refused parts left at their
/// defaults) and its problems, with key paths such as `analysis.pivot.rows`.
pub(crate) fn parse(value: Option<&Value>, names: &Names<'_>) -> (Analysis, Vec<ConfigIssue>) {
    let mut analysis = Analysis {
        drawn: names.drawn.to_vec(),
        ..Analysis::default()
    };
    let mut c = Checker { issues: Vec::new() };
    let Some(value) = value.filter(|v| !v.is_null()) else {
        return (analysis, c.issues);
    };
    let Some(top) = c.mapping("analysis", value, &KEYS) else {
        return (analysis, c.issues);
    };
    let axes: Vec<&str> = names.axes.iter().map(String::as_str).collect();
    let metrics: Vec<&str> = Metrics::NAMES.to_vec();
    let variants: Vec<&str> = names.variants.iter().map(String::as_str).collect();
    if let Some(v) = top.get("group_by") {
        analysis.group_by = c.names("analysis.group_by", v, &axes, "an axis");
    }
    if let Some(v) = top.get("reference") {
        analysis.reference = c.name("analysis.reference", v, &variants, "a variant");
    }
    if let Some(v) = top.get("metrics") {
        analysis.metrics = c.names("analysis.metrics", v, &metrics, "a metric");
        if analysis.metrics.as_ref().is_some_and(Vec::is_empty) {
            c.fail("analysis.metrics", "needs at least one metric".into());
        }
    }
    if let Some(v) = top.get("pivot")
        && let Some(m) = c.mapping("analysis.pivot", v, &PIVOT_KEYS)
    {
        let mut pivot = PivotSpec::default();
        if let Some(v) = m.get("rows") {
            pivot.rows = c.name("analysis.pivot.rows", v, &axes, "an axis");
        }
        if let Some(v) = m.get("columns") {
            pivot.columns = c.name("analysis.pivot.columns", v, &axes, "an axis");
        }
        if let Some(v) = m.get("metric") {
            pivot.metric = c.name("analysis.pivot.metric", v, &metrics, "a metric");
        }
        analysis.pivot = Some(pivot);
    }
    if let Some(v) = top.get("best")
        && let Some(m) = c.mapping("analysis.best", v, &BEST_KEYS)
    {
        let mut best = BestSpec::default();
        if let Some(v) = m.get("metric") {
            best.metric = c.name("analysis.best.metric", v, &metrics, "a metric");
        }
        if let Some(v) = m.get("over") {
            best.over = c.name("analysis.best.over", v, &axes, "an axis");
        }
        if let Some(v) = m.get("per") {
            best.per = c.names("analysis.best.per", v, &axes, "an axis");
        }
        analysis.best = Some(best);
    }
    if let Some(v) = top.get("plots")
        && let Some(m) = c.mapping("analysis.plots", v, &PLOTS_KEYS)
    {
        let mut plots = PlotsSpec::default();
        match m.get("lines") {
            None => {}
            Some(Value::Bool(b)) => plots.lines = *b,
            Some(other) => c.fail(
                "analysis.plots.lines",
                format!("must be true or false (got {})", show(other)),
            ),
        }
        match m.get("heatmap") {
            None => {}
            Some(Value::String(s)) if s == "auto" => plots.heatmap = HeatmapSpec::Auto,
            Some(Value::String(s)) if s == "none" => plots.heatmap = HeatmapSpec::None,
            Some(Value::Null) | Some(Value::Bool(false)) => plots.heatmap = HeatmapSpec::None,
            Some(Value::Sequence(pair)) if pair.len() == 2 => {
                let x = c.name("analysis.plots.heatmap[0]", &pair[0], &axes, "an axis");
                let y = c.name("analysis.plots.heatmap[1]", &pair[1], &axes, "an axis");
                if let (Some(x), Some(y)) = (x, y) {
                    if x == y {
                        c.fail("analysis.plots.heatmap", "needs two different axes".into());
                    } else {
                        plots.heatmap = HeatmapSpec::Axes(x, y);
                    }
                }
            }
            Some(other) => c.fail(
                "analysis.plots.heatmap",
                format!(
                    "must be `auto`, `none` or two axes [x_axis, y_axis] (got {})",
                    show(other)
                ),
            ),
        }
        analysis.plots = plots;
    }
    if let Some(v) = top.get("correction") {
        match v.as_str() {
            Some("holm") => analysis.correction = Correction::Holm,
            Some("bh") => analysis.correction = Correction::Bh,
            Some("none") => analysis.correction = Correction::None,
            _ => c.fail(
                "analysis.correction",
                format!(
                    "must be one of {} (got {}){}",
                    CORRECTIONS.join(", "),
                    show(v),
                    v.as_str()
                        .map(|s| did_you_mean(s, CORRECTIONS.iter().copied()))
                        .unwrap_or_default()
                ),
            ),
        }
    }
    if let Some(v) = top.get("margin") {
        analysis.margin = parse_margins(&mut c, v, &metrics);
    }
    (analysis, c.issues)
}

/// `margin: {metric: δ, …}`: each key a metric, each δ a number in (0, 1].
fn parse_margins(c: &mut Checker, value: &Value, metrics: &[&str]) -> Vec<(String, f64)> {
    let Value::Mapping(m) = value else {
        c.fail(
            "analysis.margin",
            format!(
                "must be a mapping from a metric to a relative margin, e.g. \
                 {{rms_position_error_after_change: 0.05}} (got {})",
                show(value)
            ),
        );
        return Vec::new();
    };
    let mut out = Vec::new();
    for (key, delta) in m {
        let Some(metric) = c.name("analysis.margin", key, metrics, "a metric") else {
            continue;
        };
        let path = format!("analysis.margin.{metric}");
        match delta.as_f64() {
            Some(d) if d.is_finite() && d > 0.0 && d <= 1.0 => out.push((metric, d)),
            _ => c.fail(
                &path,
                format!(
                    "must be a relative margin, a number in (0, 1] (0.05 is ±5 % of the \
                     reference mean; got {})",
                    show(delta)
                ),
            ),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(text: &str) -> (Analysis, Vec<String>) {
        let value: Value = serde_yaml_ng::from_str(text).unwrap();
        let axes = [
            "variant".to_string(),
            "disturbance.mass_change.factor".to_string(),
            "controller.fuzzy.eta".to_string(),
            "replicate".to_string(),
            "initial.offset".to_string(),
        ];
        let variants = ["ff".to_string(), "ff+pd".to_string()];
        let drawn = ["initial.offset".to_string()];
        let names = Names {
            axes: &axes,
            variants: &variants,
            drawn: &drawn,
        };
        let (a, issues) = parse(Some(&value), &names);
        (
            a,
            issues
                .into_iter()
                .map(|i| format!("{}: {}", i.path, i.message))
                .collect(),
        )
    }

    #[test]
    fn every_key_is_read() {
        let (a, issues) = check(
            "group_by: [variant, disturbance.mass_change.factor]
reference: ff+pd
metrics: [rms_position_error_after_change, control_effort]
pivot: {rows: disturbance.mass_change.factor, metric: control_effort}
best: {over: controller.fuzzy.eta, per: [disturbance.mass_change.factor]}
plots: {lines: false, heatmap: [controller.fuzzy.eta, disturbance.mass_change.factor]}
correction: bh
margin: {rms_position_error_after_change: 0.05, control_effort: 0.1}",
        );
        assert!(issues.is_empty(), "{issues:?}");
        assert_eq!(a.correction, Correction::Bh);
        assert_eq!(
            a.margin,
            [
                ("rms_position_error_after_change".to_string(), 0.05),
                ("control_effort".to_string(), 0.1)
            ]
        );
        assert_eq!(
            a.group_by.unwrap(),
            ["variant", "disturbance.mass_change.factor"]
        );
        assert_eq!(a.reference.as_deref(), Some("ff+pd"));
        assert_eq!(a.metrics.unwrap().len(), 2);
        let pivot = a.pivot.unwrap();
        assert_eq!(pivot.columns, None);
        assert_eq!(pivot.metric.as_deref(), Some("control_effort"));
        let best = a.best.unwrap();
        assert_eq!(best.over.as_deref(), Some("controller.fuzzy.eta"));
        assert!(!a.plots.lines);
        assert_eq!(
            a.plots.heatmap,
            HeatmapSpec::Axes(
                "controller.fuzzy.eta".into(),
                "disturbance.mass_change.factor".into()
            )
        );
        assert_eq!(a.drawn, ["initial.offset"]);
    }

    #[test]
    fn correction_defaults_to_holm_and_bad_corrections_and_margins_are_refused() {
        let (a, issues) = check("reference: ff+pd");
        assert!(issues.is_empty());
        assert_eq!((a.correction, a.margin.len()), (Correction::Holm, 0));
        let (_, issues) = check(
            "correction: holmes
margin: {rms_position_eror: 0.05, control_effort: 0, rms_position_error: 1.5}",
        );
        let text = issues.join("\n");
        assert!(
            text.contains("analysis.correction: must be one of holm, bh, none (got `holmes`) (did you mean `holm`?)")
                || text.contains("analysis.correction: must be one of holm, bh, none"),
            "{text}"
        );
        assert!(
            text.contains("`rms_position_eror` is not a metric"),
            "{text}"
        );
        assert!(
            text.contains(
                "analysis.margin.control_effort: must be a relative margin, a number in (0, 1]"
            ),
            "{text}"
        );
        assert!(
            text.contains("analysis.margin.rms_position_error: must be a relative margin"),
            "{text}"
        );
        let (_, issues) = check("margin: 0.05");
        assert!(
            issues
                .join("")
                .contains("analysis.margin: must be a mapping"),
            "{issues:?}"
        );
    }

    #[test]
    fn problems_are_located_in_the_experiment_file() {
        let text = "name: tiny
base:
  sim: {duration: 0.5}
grid:
  robot.mass: [10, 12]
analysis:
  group_by: [robot.mas]
";
        let error = crate::experiment::Plan::from_text(text, "tiny.yaml", "tiny", &[])
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("tiny.yaml:7:")
                && error.contains("analysis.group_by[0]")
                && error.contains("(did you mean `robot.mass`?)"),
            "{error}"
        );
        // The resolved experiment keeps the section, so `report` reads it back.
        let text = text.replace("robot.mas]", "robot.mass]");
        let plan = crate::experiment::Plan::from_text(&text, "tiny.yaml", "tiny", &[]).unwrap();
        assert_eq!(
            plan.analysis().group_by.as_deref(),
            Some(&["robot.mass".to_string()][..])
        );
        assert!(
            plan.resolved_yaml().contains("analysis:"),
            "{}",
            plan.resolved_yaml()
        );
    }

    #[test]
    fn an_absent_section_is_every_default() {
        let axes = ["variant".to_string()];
        let names = Names {
            axes: &axes,
            variants: &[],
            drawn: &[],
        };
        let (a, issues) = parse(None, &names);
        assert!(issues.is_empty());
        assert_eq!(a, Analysis::default());
    }

    #[test]
    fn bad_names_are_refused_with_path_allowed_values_and_a_hint() {
        let (_, issues) = check(
            "group_by: [varient]
reference: ff+pdd
metrics: [rms_positon_error]
pivot: {rows: eta, colums: variant}
best: {over: 3}
plots: {lines: yes please, heatmap: [variant, variant]}
plot: {}",
        );
        let all = issues.join("\n");
        for expected in [
            "analysis.group_by[0]: `varient` is not an axis of this experiment (did you mean `variant`?); allowed: variant, disturbance.mass_change.factor",
            "analysis.reference: `ff+pdd` is not a variant of this experiment (did you mean `ff+pd`?); allowed: ff, ff+pd",
            "analysis.metrics[0]: `rms_positon_error` is not a metric of this experiment (did you mean `rms_position_error`?)",
            "analysis.pivot.colums: unknown key `colums` (did you mean `columns`?); allowed: rows, columns, metric",
            "analysis.pivot.rows: `eta` is not an axis",
            "analysis.best.over: must be an axis, a string (got 3)",
            "analysis.plots.lines: must be true or false",
            "analysis.plots.heatmap: needs two different axes",
            "analysis.plot: unknown key `plot` (did you mean `plots`?)",
        ] {
            assert!(all.contains(expected), "missing {expected:?} in\n{all}");
        }
    }
}
