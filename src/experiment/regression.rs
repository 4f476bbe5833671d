//! Per-metric rules of the regression gate: which way is better, and how far
//! a metric may move before the move counts.
//!
//! A rule comes in layers, each naming only the fields it sets; a higher
//! layer wins field by field: the command line (`--rule`, then `--rtol` /
//! `--atol` for every metric) > a rules file (`--rules`) > the experiment
//! file's `regression:` section > [`default_rule`].

use std::fmt;
use std::path::Path;

use serde_yaml_ng::Value;

use crate::config::{ConfigError, ConfigIssue};
use crate::metrics::Metrics;

/// The quantities a rule can name: every SPEC §12 metric, then `diverged_at`
/// (compared when both runs diverged).
pub const QUANTITIES: [&str; 13] = [
    Metrics::NAMES[0],
    Metrics::NAMES[1],
    Metrics::NAMES[2],
    Metrics::NAMES[3],
    Metrics::NAMES[4],
    Metrics::NAMES[5],
    Metrics::NAMES[6],
    Metrics::NAMES[7],
    Metrics::NAMES[8],
    Metrics::NAMES[9],
    Metrics::NAMES[10],
    Metrics::NAMES[11],
    "diverged_at",
];

/// Which way a metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Lower is better: a rise beyond tolerance is a regression, a fall an improvement.
    Lower,
    /// Higher is better.
    Higher,
    /// Any move beyond tolerance is a regression.
    Either,
    /// Shown when it moves beyond tolerance, never fails.
    Info,
}

impl Direction {
    /// Every direction, as written.
    pub const NAMES: [&'static str; 4] = ["lower", "higher", "either", "info"];

    /// Parse `lower`, `higher`, `either` or `info`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "lower" => Some(Self::Lower),
            "higher" => Some(Self::Higher),
            "either" => Some(Self::Either),
            "info" => Some(Self::Info),
            _ => None,
        }
    }

    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Lower => "lower",
            Self::Higher => "higher",
            Self::Either => "either",
            Self::Info => "info",
        }
    }
}

/// One metric's rule: a move counts when |now − base| > atol + rtol·|base|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// Which way is better.
    pub direction: Direction,
    /// Relative tolerance, finite, ≥ 0.
    pub rtol: f64,
    /// Absolute tolerance in the metric's unit, finite, ≥ 0.
    pub atol: f64,
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}, rtol {}, atol {}",
            self.direction.as_str(),
            short(self.rtol),
            short(self.atol)
        )
    }
}

/// A tolerance in short scientific notation (`1e-3`), `0` for zero.
pub fn short(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:e}")
    }
}

/// The built-in rule of a quantity of [`QUANTITIES`]:
/// - the tracking errors (`rms_/max_/final_position_error`, `rms_heading_error`,
///   `iae_position`, the before/after-change windows) and the network's
///   `nn_train_rmse`, `nn_validation_rmse`: `lower`, rtol 10⁻³, atol 10⁻⁹;
/// - `control_effort` and `max_abs_torque`: `info`, rtol 10⁻³, atol 10⁻⁹ (a
///   controller may trade effort for accuracy; shown, never fails);
/// - `diverged_at`: `either`, rtol 0, atol 10⁻⁹ s (any move of a whole step).
pub fn default_rule(name: &str) -> Rule {
    let direction = match name {
        "control_effort" | "max_abs_torque" => Direction::Info,
        "diverged_at" => Direction::Either,
        _ => Direction::Lower,
    };
    let rtol = if name == "diverged_at" { 0.0 } else { 1e-3 };
    Rule {
        direction,
        rtol,
        atol: 1e-9,
    }
}

/// What one layer says of one quantity: only the fields it names.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RulePatch {
    /// Direction, if set.
    pub direction: Option<Direction>,
    /// Relative tolerance, if set.
    pub rtol: Option<f64>,
    /// Absolute tolerance, if set.
    pub atol: Option<f64>,
}

/// Where the fields of a rule came from, lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Source {
    /// [`default_rule`].
    Default,
    /// The experiment file's `regression:` section.
    Experiment,
    /// A rules file (`--rules`).
    File,
    /// `--rule`, `--rtol`, `--atol`.
    CommandLine,
    /// `--strict`: every quantity `either`.
    Strict,
}

impl Source {
    /// Short name for tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Default => "default",
            Self::Experiment => "experiment",
            Self::File => "rules file",
            Self::CommandLine => "command line",
            Self::Strict => "--strict",
        }
    }
}

/// One layer: (quantity, patch) in the order written.
pub type RuleLayer = Vec<(String, RulePatch)>;

/// The rule of every quantity, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleSet {
    rules: Vec<(&'static str, Rule, Source)>,
}

impl Default for RuleSet {
    fn default() -> Self {
        Self {
            rules: QUANTITIES
                .iter()
                .map(|&q| (q, default_rule(q), Source::Default))
                .collect(),
        }
    }
}

impl RuleSet {
    /// Today's bit-for-bit check: every quantity `either`, one tolerance.
    pub fn strict(rtol: f64, atol: f64) -> Self {
        let rule = Rule {
            direction: Direction::Either,
            rtol,
            atol,
        };
        Self {
            rules: QUANTITIES
                .iter()
                .map(|&q| (q, rule, Source::Strict))
                .collect(),
        }
    }

    /// Apply a layer over what is there (its fields win).
    pub fn apply(&mut self, layer: &[(String, RulePatch)], source: Source) {
        for (name, patch) in layer {
            if *patch == RulePatch::default() {
                continue;
            }
            if let Some((_, rule, from)) = self.rules.iter_mut().find(|(q, _, _)| q == name) {
                rule.direction = patch.direction.unwrap_or(rule.direction);
                rule.rtol = patch.rtol.unwrap_or(rule.rtol);
                rule.atol = patch.atol.unwrap_or(rule.atol);
                *from = (*from).max(source);
            }
        }
    }

    /// Set the tolerances of every quantity.
    pub fn apply_to_all(&mut self, patch: RulePatch, source: Source) {
        let layer: RuleLayer = QUANTITIES.iter().map(|q| (q.to_string(), patch)).collect();
        self.apply(&layer, source);
    }

    /// The rule of a quantity of [`QUANTITIES`] (the default rule for any other name).
    pub fn get(&self, name: &str) -> Rule {
        self.rules
            .iter()
            .find(|(q, _, _)| *q == name)
            .map_or_else(|| default_rule(name), |(_, r, _)| *r)
    }

    /// Every rule with its quantity and source, in [`QUANTITIES`] order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, Rule, Source)> + '_ {
        self.rules.iter().copied()
    }
}

fn quantity(name: &str) -> Result<String, String> {
    if QUANTITIES.contains(&name) {
        return Ok(name.to_string());
    }
    let hint = QUANTITIES
        .iter()
        .map(|q| (strsim::jaro_winkler(name, q), q))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, q)| format!(" (did you mean `{q}`?)"))
        .unwrap_or_default();
    Err(format!(
        "unknown metric `{name}`{hint}; allowed: {}",
        QUANTITIES.join(", ")
    ))
}

fn tolerance(key: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(format!("{key} must be a finite number >= 0 (got {value})"))
    }
}

/// Parse the fields of a rule as written after `NAME=` on the command line:
/// comma-separated, a direction word and/or `rtol=R`, `atol=A`
/// (e.g. `lower,rtol=0.01`, `info`, `atol=1e-6`). Each field at most once.
pub fn parse_fields(text: &str) -> Result<RulePatch, String> {
    let mut patch = RulePatch::default();
    let directions = Direction::NAMES.join(", ");
    for item in text.split(',').map(str::trim) {
        match item.split_once('=').map(|(k, v)| (k.trim(), v.trim())) {
            None if item.is_empty() => {
                return Err(format!(
                    "empty field; give a direction ({directions}) and/or rtol=R, atol=A"
                ));
            }
            None | Some(("direction", _)) => {
                let word = item.split_once('=').map_or(item, |(_, v)| v.trim());
                let direction = Direction::parse(word)
                    .ok_or_else(|| format!("unknown direction `{word}`; allowed: {directions}"))?;
                if patch.direction.replace(direction).is_some() {
                    return Err("the direction is given twice".into());
                }
            }
            Some((key @ ("rtol" | "atol"), value)) => {
                let number: f64 = value
                    .parse()
                    .map_err(|_| format!("{key} must be a number (got `{value}`)"))?;
                let number = tolerance(key, number)?;
                let slot = if key == "rtol" {
                    &mut patch.rtol
                } else {
                    &mut patch.atol
                };
                if slot.replace(number).is_some() {
                    return Err(format!("{key} is given twice"));
                }
            }
            Some((key, _)) => {
                return Err(format!(
                    "unknown field `{key}`; allowed: a direction ({directions}), rtol=R, atol=A"
                ));
            }
        }
    }
    Ok(patch)
}

/// Parse one `--rule NAME=FIELDS` (see [`parse_fields`]).
pub fn parse_rule_arg(text: &str) -> Result<(String, RulePatch), String> {
    let Some((name, fields)) = text.split_once('=') else {
        return Err(format!(
            "`{text}`: expected METRIC=FIELDS, e.g. rms_position_error=lower,rtol=0.01"
        ));
    };
    let name = quantity(name.trim()).map_err(|e| format!("`{text}`: {e}"))?;
    let patch = parse_fields(fields).map_err(|e| format!("`{text}`: {e}"))?;
    Ok((name, patch))
}

fn show(value: &Value) -> String {
    serde_json::to_string(value).unwrap_or_else(|_| format!("{value:?}"))
}

fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => s.trim().parse().ok(),
        _ => None,
    }
}

/// Check a rules mapping (a rules file, or an experiment's `regression:`):
/// metric → `{direction: lower, rtol: 0.01, atol: 1e-6}` (each key optional)
/// or the command-line form as a string (`lower, rtol=0.01`). Every problem
/// is returned, with its key path under `prefix` (`regression` or empty).
pub fn parse_section(value: &Value, prefix: &str) -> (RuleLayer, Vec<ConfigIssue>) {
    let at = |rel: &str| {
        if prefix.is_empty() {
            rel.to_string()
        } else if rel.is_empty() {
            prefix.to_string()
        } else {
            format!("{prefix}.{rel}")
        }
    };
    let mut layer = RuleLayer::new();
    let mut issues = Vec::new();
    let mut fail = |path: String, message: String| issues.push(ConfigIssue { path, message });
    let mapping = match value {
        Value::Null => return (layer, issues),
        Value::Mapping(m) => m,
        _ => {
            fail(
                at(""),
                "must be a mapping of metric names to rules, e.g. \
                 {rms_position_error: {direction: lower, rtol: 0.01}}"
                    .into(),
            );
            return (layer, issues);
        }
    };
    for (key, body) in mapping {
        let Some(name) = key.as_str() else {
            fail(at(""), "metric names must be strings".into());
            continue;
        };
        let here = at(name);
        let name = match quantity(name) {
            Ok(n) => n,
            Err(e) => {
                fail(here, e);
                continue;
            }
        };
        let patch = match body {
            Value::String(s) => match parse_fields(s) {
                Ok(p) => p,
                Err(e) => {
                    fail(here, e);
                    continue;
                }
            },
            Value::Mapping(m) => {
                let mut patch = RulePatch::default();
                for (k, v) in m {
                    let field = k.as_str().unwrap_or("?");
                    let path = format!("{here}.{field}");
                    match field {
                        "direction" => match v.as_str().and_then(Direction::parse) {
                            Some(d) => patch.direction = Some(d),
                            None => fail(
                                path,
                                format!(
                                    "must be one of {} (got {})",
                                    Direction::NAMES.join(", "),
                                    show(v)
                                ),
                            ),
                        },
                        "rtol" | "atol" => {
                            match number(v)
                                .ok_or_else(|| format!("must be a number (got {})", show(v)))
                                .and_then(|n| tolerance(field, n))
                            {
                                Ok(n) if field == "rtol" => patch.rtol = Some(n),
                                Ok(n) => patch.atol = Some(n),
                                Err(e) => fail(path, e),
                            }
                        }
                        other => fail(
                            path,
                            format!("unknown key `{other}`; allowed: direction, rtol, atol"),
                        ),
                    }
                }
                patch
            }
            _ => {
                fail(
                    here,
                    "a rule is a mapping {direction, rtol, atol} or a string such as \
                     \"lower, rtol=0.01\""
                        .into(),
                );
                continue;
            }
        };
        layer.push((name, patch));
    }
    (layer, issues)
}

/// Read a rules file (YAML, the format of [`parse_section`]).
pub fn load_rules_file(path: &Path) -> Result<RuleLayer, ConfigError> {
    let file = path.display().to_string();
    let text = crate::config::read_input(path)?;
    parse_rules_text(&text, &file, "")
}

/// Parse rules from YAML text: the whole document (`key` empty) or the
/// section under a top-level `key` (absent: no rules).
pub fn parse_rules_text(text: &str, file: &str, key: &str) -> Result<RuleLayer, ConfigError> {
    crate::config::check_yaml(text, file)?;
    let document: Value =
        serde_yaml_ng::from_str(text).map_err(|e| ConfigError::syntax(file, &e))?;
    let section = if key.is_empty() {
        document
    } else {
        document.get(key).cloned().unwrap_or(Value::Null)
    };
    let (layer, issues) = parse_section(&section, key);
    if issues.is_empty() {
        Ok(layer)
    } else {
        Err(ConfigError::locate(file, text, "", issues))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_fields_parse_in_any_order() {
        let (name, patch) = parse_rule_arg("rms_position_error=lower,rtol=0.01,atol=1e-6").unwrap();
        assert_eq!(name, "rms_position_error");
        assert_eq!(
            patch,
            RulePatch {
                direction: Some(Direction::Lower),
                rtol: Some(0.01),
                atol: Some(1e-6)
            }
        );
        let (_, patch) = parse_rule_arg("control_effort= atol=2 , either").unwrap();
        assert_eq!(patch.direction, Some(Direction::Either));
        assert_eq!(patch.atol, Some(2.0));
        assert_eq!(patch.rtol, None);
        let (_, patch) = parse_rule_arg("diverged_at=direction=info").unwrap();
        assert_eq!(patch.direction, Some(Direction::Info));
    }

    #[test]
    fn bad_command_line_rules_say_what_is_allowed() {
        let cases = [
            (
                "rms_position_eror=lower",
                "did you mean `rms_position_error`",
            ),
            ("rms_position_error", "expected METRIC=FIELDS"),
            ("rms_position_error=", "empty field"),
            ("rms_position_error=down", "unknown direction `down`"),
            (
                "rms_position_error=rtol=-0.1",
                "rtol must be a finite number >= 0",
            ),
            (
                "rms_position_error=atol=inf",
                "atol must be a finite number >= 0",
            ),
            ("rms_position_error=atol=x", "atol must be a number"),
            (
                "rms_position_error=lower,higher",
                "direction is given twice",
            ),
            ("rms_position_error=rtol=1,rtol=2", "rtol is given twice"),
            ("rms_position_error=tol=1", "unknown field `tol`"),
        ];
        for (text, expected) in cases {
            let e = parse_rule_arg(text).unwrap_err();
            assert!(e.contains(expected), "{text}: {e}");
        }
    }

    #[test]
    fn layers_win_field_by_field_in_the_order_applied() {
        let mut rules = RuleSet::default();
        assert_eq!(
            rules.get("rms_position_error"),
            default_rule("rms_position_error")
        );
        let experiment = vec![(
            "rms_position_error".to_string(),
            RulePatch {
                direction: Some(Direction::Either),
                rtol: Some(0.5),
                atol: Some(0.25),
            },
        )];
        let file = vec![(
            "rms_position_error".to_string(),
            RulePatch {
                rtol: Some(0.1),
                ..RulePatch::default()
            },
        )];
        let command_line = vec![(
            "rms_position_error".to_string(),
            RulePatch {
                direction: Some(Direction::Higher),
                ..RulePatch::default()
            },
        )];
        rules.apply(&experiment, Source::Experiment);
        rules.apply(&file, Source::File);
        rules.apply(&command_line, Source::CommandLine);
        assert_eq!(
            rules.get("rms_position_error"),
            Rule {
                direction: Direction::Higher,
                rtol: 0.1,
                atol: 0.25
            }
        );
        let (_, _, source) = rules.iter().next().unwrap();
        assert_eq!(source, Source::CommandLine);
        // A layer that names no field changes nothing, not even the source.
        rules.apply_to_all(RulePatch::default(), Source::CommandLine);
        assert!(
            rules
                .iter()
                .any(|(q, _, s)| q == "iae_position" && s == Source::Default)
        );
        // Untouched metrics keep their defaults and source.
        assert_eq!(rules.get("control_effort").direction, Direction::Info);
        assert!(
            rules
                .iter()
                .any(|(q, _, s)| q == "control_effort" && s == Source::Default)
        );
    }

    #[test]
    fn defaults_cover_every_quantity() {
        for q in QUANTITIES {
            let r = default_rule(q);
            assert!(r.rtol >= 0.0 && r.atol >= 0.0);
        }
        assert_eq!(
            default_rule("nn_validation_rmse").direction,
            Direction::Lower
        );
        assert_eq!(default_rule("iae_position").direction, Direction::Lower);
        assert_eq!(default_rule("max_abs_torque").direction, Direction::Info);
        assert_eq!(default_rule("diverged_at").direction, Direction::Either);
        let strict = RuleSet::strict(1e-9, 0.0);
        assert!(
            strict
                .iter()
                .all(|(_, r, _)| r.direction == Direction::Either)
        );
    }

    #[test]
    fn a_rules_section_takes_mappings_and_strings_and_reports_every_problem() {
        let text = "\
regression:
  rms_position_error: {direction: lower, rtol: 0.01}
  control_effort: either, atol=5
  nn_train_rmse: {rtol: -1, atol: oops, direction: sideways, margin: 1}
  rms_eror: lower
  max_abs_torque: 3
";
        let e = parse_rules_text(text, "x.yaml", "regression").unwrap_err();
        let shown = e.to_string();
        for expected in [
            "x.yaml:4:",
            "regression.nn_train_rmse.rtol: rtol must be a finite number >= 0 (got -1)",
            "regression.nn_train_rmse.atol: must be a number",
            "regression.nn_train_rmse.direction: must be one of lower, higher, either, info",
            "regression.nn_train_rmse.margin: unknown key `margin`",
            "x.yaml:5:",
            "regression.rms_eror: unknown metric",
            "regression.max_abs_torque: a rule is a mapping",
        ] {
            assert!(shown.contains(expected), "{expected} not in\n{shown}");
        }
        assert_eq!(e.problems.len(), 6, "{shown}");
        let good =
            "rms_position_error: {direction: lower, rtol: 0.01}\ncontrol_effort: either, atol=5\n";
        let layer = parse_rules_text(good, "r.yaml", "").unwrap();
        assert_eq!(
            layer,
            vec![
                (
                    "rms_position_error".to_string(),
                    RulePatch {
                        direction: Some(Direction::Lower),
                        rtol: Some(0.01),
                        atol: None
                    }
                ),
                (
                    "control_effort".to_string(),
                    RulePatch {
                        direction: Some(Direction::Either),
                        rtol: None,
                        atol: Some(5.0)
                    }
                ),
            ]
        );
        // No section: no rules.
        assert_eq!(
            parse_rules_text("name: x\n", "e.yaml", "regression").unwrap(),
            vec![]
        );
    }
}
