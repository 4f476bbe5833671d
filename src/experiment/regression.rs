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
use crate::metrics::{Direction, Metrics};

/// The quantities a rule can name: every docs/model.md §12 metric of
/// [`Metrics::TABLE`], in its order, then `diverged_at` (compared when both
/// runs diverged).
pub const QUANTITIES: [&str; Metrics::NAMES.len() + 1] = {
    let mut names = [DIVERGED_AT; Metrics::NAMES.len() + 1];
    let mut i = 0;
    while i < Metrics::NAMES.len() {
        names[i] = Metrics::NAMES[i];
        i += 1;
    }
    names
};

/// The quantity that is not a metric: the time a run diverged [s].
const DIVERGED_AT: &str = "diverged_at";

/// How a rule judges a move beyond its tolerance (written `direction:` in a
/// rule: `lower`, `higher`, `either` or `info`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gate {
    /// `lower` or `higher` is better: a move the other way is a regression,
    /// a move this way an improvement.
    Better(Direction),
    /// `either`: any move is a regression.
    Either,
    /// `info`: shown when it moves, never fails.
    Info,
}

impl Gate {
    /// Every gate, as written.
    pub const NAMES: [&'static str; 4] = ["lower", "higher", "either", "info"];

    /// `lower`: lower is better.
    pub const LOWER: Self = Self::Better(Direction::LowerIsBetter);
    /// `higher`: higher is better.
    pub const HIGHER: Self = Self::Better(Direction::HigherIsBetter);

    /// Parse `lower`, `higher`, `either` or `info`.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "lower" => Some(Self::LOWER),
            "higher" => Some(Self::HIGHER),
            "either" => Some(Self::Either),
            "info" => Some(Self::Info),
            _ => None,
        }
    }

    /// The name as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Better(Direction::LowerIsBetter) => "lower",
            Self::Better(Direction::HigherIsBetter) => "higher",
            Self::Either => "either",
            Self::Info => "info",
        }
    }
}

/// One metric's rule: a move counts when |now − base| > atol + rtol·|base|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// How a move is judged.
    pub gate: Gate,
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
            self.gate.as_str(),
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
/// - a metric: rtol 10⁻³, atol 10⁻⁹, judged by its row of [`Metrics::TABLE`]:
///   its better direction (`lower` for every tracking error and the
///   network's RMSEs) where it is [`gated`](crate::metrics::Metric::gated),
///   else `info` (`control_effort`, `max_abs_torque`: a controller may trade
///   effort for accuracy; shown, never fails);
/// - `diverged_at`: `either`, rtol 0, atol 10⁻⁹ s (any move of a whole step);
/// - any other name: `lower`, rtol 10⁻³, atol 10⁻⁹.
pub fn default_rule(name: &str) -> Rule {
    let gate = match Metrics::metric(name) {
        Some(m) if m.gated => Gate::Better(m.better),
        Some(_) => Gate::Info,
        None if name == DIVERGED_AT => Gate::Either,
        None => Gate::LOWER,
    };
    let rtol = if name == DIVERGED_AT { 0.0 } else { 1e-3 };
    Rule {
        gate,
        rtol,
        atol: 1e-9,
    }
}

/// What one layer says of one quantity: only the fields it names.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RulePatch {
    /// How a move is judged, if set.
    pub gate: Option<Gate>,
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
            gate: Gate::Either,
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
                rule.gate = patch.gate.unwrap_or(rule.gate);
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

/// What is wrong with a rule as written (on the command line, or as a
/// string or a field in a rules mapping); the message says what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RuleError {
    /// Not a name of [`QUANTITIES`].
    #[error("unknown metric `{name}`{}; allowed: {}", .suggestion.map(|q| format!(" (did you mean `{q}`?)")).unwrap_or_default(), QUANTITIES.join(", "))]
    UnknownMetric {
        /// The name given.
        name: String,
        /// The closest quantity, if one is close (Jaro–Winkler ≥ 0.8).
        suggestion: Option<&'static str>,
    },
    /// An empty item between commas.
    #[error("empty field; give a direction ({}) and/or rtol=R, atol=A", Gate::NAMES.join(", "))]
    EmptyField,
    /// A direction word that is not one of [`Gate::NAMES`].
    #[error("unknown direction `{0}`; allowed: {allowed}", allowed = Gate::NAMES.join(", "))]
    UnknownDirection(String),
    /// A key other than a direction, `rtol` or `atol`.
    #[error("unknown field `{0}`; allowed: a direction ({allowed}), rtol=R, atol=A", allowed = Gate::NAMES.join(", "))]
    UnknownField(String),
    /// A field given twice (`direction`, `rtol` or `atol`).
    #[error("{}", if *.0 == "direction" { "the direction is given twice".to_string() } else { format!("{} is given twice", .0) })]
    Twice(&'static str),
    /// A tolerance that does not parse as a number.
    #[error("{key} must be a number (got `{text}`)")]
    NotANumber {
        /// `rtol` or `atol`.
        key: &'static str,
        /// The text given.
        text: String,
    },
    /// A tolerance that is negative, infinite or NaN.
    #[error("{key} must be a finite number >= 0 (got {value})")]
    BadTolerance {
        /// `rtol` or `atol`.
        key: &'static str,
        /// The number given.
        value: f64,
    },
    /// A `--rule` argument without `=`.
    #[error("`{0}`: expected METRIC=FIELDS, e.g. rms_position_error=lower,rtol=0.01")]
    NoFields(String),
    /// A problem of one `--rule` argument.
    #[error("`{text}`: {source}")]
    InArgument {
        /// The whole argument.
        text: String,
        /// What is wrong with it.
        source: Box<RuleError>,
    },
}

fn quantity(name: &str) -> Result<String, RuleError> {
    if QUANTITIES.contains(&name) {
        return Ok(name.to_string());
    }
    let suggestion = QUANTITIES
        .iter()
        .map(|q| (strsim::jaro_winkler(name, q), *q))
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, q)| q);
    Err(RuleError::UnknownMetric {
        name: name.to_string(),
        suggestion,
    })
}

fn tolerance(key: &'static str, value: f64) -> Result<f64, RuleError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(RuleError::BadTolerance { key, value })
    }
}

/// Parse the fields of a rule as written after `NAME=` on the command line:
/// comma-separated, a direction word and/or `rtol=R`, `atol=A`
/// (e.g. `lower,rtol=0.01`, `info`, `atol=1e-6`). Each field at most once.
pub fn parse_fields(text: &str) -> Result<RulePatch, RuleError> {
    let mut patch = RulePatch::default();
    for item in text.split(',').map(str::trim) {
        match item.split_once('=').map(|(k, v)| (k.trim(), v.trim())) {
            None if item.is_empty() => return Err(RuleError::EmptyField),
            None | Some(("direction", _)) => {
                let word = item.split_once('=').map_or(item, |(_, v)| v.trim());
                let gate =
                    Gate::parse(word).ok_or_else(|| RuleError::UnknownDirection(word.into()))?;
                if patch.gate.replace(gate).is_some() {
                    return Err(RuleError::Twice("direction"));
                }
            }
            Some((key, value)) if key == "rtol" || key == "atol" => {
                let key = if key == "rtol" { "rtol" } else { "atol" };
                let number: f64 = value.parse().map_err(|_| RuleError::NotANumber {
                    key,
                    text: value.into(),
                })?;
                let number = tolerance(key, number)?;
                let slot = if key == "rtol" {
                    &mut patch.rtol
                } else {
                    &mut patch.atol
                };
                if slot.replace(number).is_some() {
                    return Err(RuleError::Twice(key));
                }
            }
            Some((key, _)) => return Err(RuleError::UnknownField(key.into())),
        }
    }
    Ok(patch)
}

/// Parse one `--rule NAME=FIELDS` (see [`parse_fields`]).
pub fn parse_rule_arg(text: &str) -> Result<(String, RulePatch), RuleError> {
    let Some((name, fields)) = text.split_once('=') else {
        return Err(RuleError::NoFields(text.into()));
    };
    let in_argument = |e| RuleError::InArgument {
        text: text.into(),
        source: Box::new(e),
    };
    let name = quantity(name.trim()).map_err(in_argument)?;
    let patch = parse_fields(fields).map_err(in_argument)?;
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
                fail(here, e.to_string());
                continue;
            }
        };
        let patch = match body {
            Value::String(s) => match parse_fields(s) {
                Ok(p) => p,
                Err(e) => {
                    fail(here, e.to_string());
                    continue;
                }
            },
            Value::Mapping(m) => {
                let mut patch = RulePatch::default();
                for (k, v) in m {
                    let field = k.as_str().unwrap_or("?");
                    let path = format!("{here}.{field}");
                    match field {
                        "direction" => match v.as_str().and_then(Gate::parse) {
                            Some(g) => patch.gate = Some(g),
                            None => fail(
                                path,
                                format!(
                                    "must be one of {} (got {})",
                                    Gate::NAMES.join(", "),
                                    show(v)
                                ),
                            ),
                        },
                        key @ ("rtol" | "atol") => {
                            let key = if key == "rtol" { "rtol" } else { "atol" };
                            match number(v)
                                .ok_or_else(|| format!("must be a number (got {})", show(v)))
                                .and_then(|n| tolerance(key, n).map_err(|e| e.to_string()))
                            {
                                Ok(n) if key == "rtol" => patch.rtol = Some(n),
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
                gate: Some(Gate::LOWER),
                rtol: Some(0.01),
                atol: Some(1e-6)
            }
        );
        let (_, patch) = parse_rule_arg("control_effort= atol=2 , either").unwrap();
        assert_eq!(patch.gate, Some(Gate::Either));
        assert_eq!(patch.atol, Some(2.0));
        assert_eq!(patch.rtol, None);
        let (_, patch) = parse_rule_arg("diverged_at=direction=info").unwrap();
        assert_eq!(patch.gate, Some(Gate::Info));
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
            let e = parse_rule_arg(text).unwrap_err().to_string();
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
                gate: Some(Gate::Either),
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
                gate: Some(Gate::HIGHER),
                ..RulePatch::default()
            },
        )];
        rules.apply(&experiment, Source::Experiment);
        rules.apply(&file, Source::File);
        rules.apply(&command_line, Source::CommandLine);
        assert_eq!(
            rules.get("rms_position_error"),
            Rule {
                gate: Gate::HIGHER,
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
        assert_eq!(rules.get("control_effort").gate, Gate::Info);
        assert!(
            rules
                .iter()
                .any(|(q, _, s)| q == "control_effort" && s == Source::Default)
        );
    }

    #[test]
    fn the_quantities_are_the_metric_table_then_diverged_at() {
        assert_eq!(QUANTITIES.len(), 13);
        assert_eq!(QUANTITIES[..12], Metrics::NAMES);
        assert_eq!(QUANTITIES[12], "diverged_at");
        // The typed error keeps the suggestion it prints.
        assert_eq!(
            parse_rule_arg("iae_postion=lower"),
            Err(RuleError::InArgument {
                text: "iae_postion=lower".into(),
                source: Box::new(RuleError::UnknownMetric {
                    name: "iae_postion".into(),
                    suggestion: Some("iae_position"),
                }),
            })
        );
    }

    #[test]
    fn defaults_cover_every_quantity() {
        for q in QUANTITIES {
            let r = default_rule(q);
            assert!(r.rtol >= 0.0 && r.atol >= 0.0);
        }
        assert_eq!(default_rule("nn_validation_rmse").gate, Gate::LOWER);
        assert_eq!(default_rule("iae_position").gate, Gate::LOWER);
        assert_eq!(default_rule("max_abs_torque").gate, Gate::Info);
        assert_eq!(default_rule("diverged_at").gate, Gate::Either);
        let strict = RuleSet::strict(1e-9, 0.0);
        assert!(strict.iter().all(|(_, r, _)| r.gate == Gate::Either));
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
                        gate: Some(Gate::LOWER),
                        rtol: Some(0.01),
                        atol: None
                    }
                ),
                (
                    "control_effort".to_string(),
                    RulePatch {
                        gate: Some(Gate::Either),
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
