//! The run configuration: a serde mirror of the YAML a user writes for one
//! run, validated as a whole so that every problem is reported at once.
//!
//! Two stages, as ripgrep's `LowArgs` → `HiArgs`:
//!
//! 1. [`RunConfig`] is plain data (public fields, serde), unchecked: build it
//!    in code or parse it. [`RunConfig::validate`] checks every range and
//!    every rule that spans sections, and is the only way to obtain a
//!    [`ValidRunConfig`] (defaults written out). [`RunConfig::load`] and
//!    [`RunConfig::from_yaml_str`] parse and validate in one call, with
//!    every problem located in the file ([`ConfigError`]).
//! 2. [`crate::sim::Simulation::build`] turns a [`ValidRunConfig`] into the
//!    objects that run, in one step and without checking anything again.
//!
//! ```
//! use neurointerface::config::{PdConfig, RunConfig};
//!
//! let mut config = RunConfig::default();
//! config.controller.pd = Some(PdConfig::default());
//! config.sim.dt = 0.0;
//! let issues = config.clone().validate().unwrap_err();
//! assert_eq!(issues[0].path, "sim.dt");
//!
//! config.sim.dt = 0.01;
//! let valid = config.validate().expect("now valid");
//! assert_eq!(valid.sim.steps(), 6000); // read through Deref
//! ```

mod check;
mod controller;
mod fuzzy;
mod guard;
mod nn;
mod reference;
mod robot;
mod scenario;
mod sim;
mod source_map;

use std::fmt;
use std::ops::Deref;
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

pub(crate) use check::Checker;
pub use check::ConfigIssue;
// Every section of `controller:` (a new term's too), at its own visibility.
pub use controller::*;
pub use fuzzy::{FuzzyConfig, FuzzyInput, FuzzyOutput, LengthUnit};
pub use guard::{MAX_DEPTH, MAX_INPUT_BYTES};
pub(crate) use guard::{check_yaml, read_input};
pub(crate) use nn::MAX_HIDDEN_UNITS;
pub use nn::{NnConfig, NnFeatures, TrainingConfig, WheelSignal};
pub use reference::ReferenceConfig;
pub use robot::{PlantModel, RobotConfig};
pub use scenario::{DisturbanceConfig, InitialConfig, InitialVelocity, MassChange};
pub use sim::SimConfig;
pub use source_map::Location;
pub(crate) use source_map::{SourceMap, join_key};

/// One run of the controller stack, exactly the schema `simulate` takes.
/// Every section may be absent (its defaults apply). Unchecked: only
/// [`RunConfig::validate`] turns it into something that can run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The true robot (docs/model.md §2).
    pub robot: RobotConfig,
    /// Time grid (docs/model.md §1).
    pub sim: SimConfig,
    /// Trajectory to track (docs/model.md §5).
    pub reference: ReferenceConfig,
    /// Initial state (docs/model.md §11).
    pub initial: InitialConfig,
    /// Disturbances (docs/model.md §11).
    pub disturbance: DisturbanceConfig,
    /// Controller stack (docs/model.md §4, §6, §7, §9, §10).
    pub controller: ControllerConfig,
}

impl RunConfig {
    /// Check every range and every rule that spans sections, all at once,
    /// and write the implicit defaults out (nominal parameters, fuzzy
    /// ranges, the inertia factor). The only way to a [`ValidRunConfig`].
    pub fn validate(self) -> Result<ValidRunConfig, Vec<ConfigIssue>> {
        let issues = self.issues();
        if issues.is_empty() {
            Ok(ValidRunConfig(Arc::new(self.resolved())))
        } else {
            Err(issues)
        }
    }

    /// Read, parse and validate a YAML file.
    pub fn load(path: &Path) -> Result<ValidRunConfig, ConfigError> {
        let file = path.display().to_string();
        let text = read_input(path)?;
        Self::from_yaml_str(&text, &file)
    }

    /// Parse and validate YAML text; `file` names it in errors.
    pub fn from_yaml_str(text: &str, file: &str) -> Result<ValidRunConfig, ConfigError> {
        check_yaml(text, file)?;
        let value: serde_yaml_ng::Value =
            serde_yaml_ng::from_str(text).map_err(|e| ConfigError::syntax(file, &e))?;
        Self::from_value(value).map_err(|issues| ConfigError::locate(file, text, "", issues))
    }

    /// Deserialise and validate a YAML tree. Type errors stop at the first
    /// (serde cannot go on past one); range errors are all collected.
    pub(crate) fn from_value(
        value: serde_yaml_ng::Value,
    ) -> Result<ValidRunConfig, Vec<ConfigIssue>> {
        let config: RunConfig = serde_path_to_error::deserialize(empty_is_defaults(value))
            .map_err(|e| vec![serde_issue(&e)])?;
        config.validate()
    }

    /// As [`RunConfig::from_value`], without tracking where in the tree
    /// deserialisation is (a quarter of its time): for a caller that
    /// redoes a failure with [`RunConfig::from_value`] to say where, as
    /// planning does. `None` when the tree is not a valid configuration.
    pub(crate) fn from_value_unlocated(value: serde_yaml_ng::Value) -> Option<ValidRunConfig> {
        let config: RunConfig = serde_yaml_ng::from_value(empty_is_defaults(value)).ok()?;
        config.validate().ok()
    }

    /// Every range problem of the whole configuration.
    pub(crate) fn issues(&self) -> Vec<ConfigIssue> {
        let mut c = Checker::new();
        self.robot.validate(&mut c);
        self.sim.validate(&mut c);
        self.reference.validate(&mut c);
        self.initial.validate(&mut c);
        self.disturbance.validate(&mut c);
        self.controller.validate(&self.robot, self.sim.dt, &mut c);
        if let (Some(mc), PlantModel::FierroLewis) =
            (&self.disturbance.mass_change, self.robot.model)
        {
            let m = self.robot.mass * mc.factor;
            let inertia = self.robot.inertia * mc.inertia_factor();
            let reduced = inertia - m * self.robot.offset * self.robot.offset;
            if reduced.is_finite() && reduced <= 0.0 && c.issues().is_empty() {
                c.fail(
                    "disturbance.mass_change",
                    format!(
                        "after the change the fierro_lewis plant would have I - m d^2 = {reduced} <= 0; \
                         raise inertia_factor (now {}) or lower factor (now {})",
                        mc.inertia_factor(),
                        mc.factor
                    ),
                );
            }
        }
        c.into_issues()
    }

    /// The same configuration with every implicit default written out
    /// (nominal parameters, fuzzy ranges, the inertia factor), so that two
    /// configurations that run identically compare and hash equal.
    pub(crate) fn resolved(mut self) -> Self {
        let nominal = self.controller.nominal.resolve(&self.robot);
        self.controller.nominal = NominalConfig {
            mass: Some(nominal.mass),
            inertia: Some(nominal.inertia),
            half_tread: Some(nominal.half_tread),
            wheel_radius: Some(nominal.wheel_radius),
        };
        if let Some(fuzzy) = &mut self.controller.fuzzy {
            fuzzy.range = Some(fuzzy.ranges());
        }
        if let Some(mc) = &mut self.disturbance.mass_change {
            mc.inertia_factor = Some(mc.inertia_factor());
        }
        self
    }

    /// The nominal parameters with defaults filled in.
    pub(crate) fn nominal(&self) -> NominalParams {
        self.controller.nominal.resolve(&self.robot)
    }
}

/// A [`RunConfig`] that passed [`RunConfig::validate`], every implicit
/// default written out. It can only be obtained by validation (its field is
/// private and it does not deserialise), so whatever is built from it
/// ([`crate::sim::Simulation::build`]) relies on its ranges without checking
/// them again. Read it through `Deref`; to change it, take it apart with
/// [`ValidRunConfig::into_inner`] and validate again.
///
/// The configuration is held behind an [`Arc`], so that a run's record
/// ([`crate::results::RunRecord::config`]) shares the plan's copy instead of
/// holding its own: at a million runs each copy is about 1 KB a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ValidRunConfig(Arc<RunConfig>);

impl ValidRunConfig {
    /// The configuration, to edit (and validate again).
    pub fn into_inner(self) -> RunConfig {
        Arc::unwrap_or_clone(self.0)
    }

    /// The configuration as shared (clone the [`Arc`] for a copy that
    /// costs no memory).
    pub fn shared(&self) -> &Arc<RunConfig> {
        &self.0
    }
}

/// The tree a run configuration is read from: an empty file (null) is a
/// run with every default.
fn empty_is_defaults(value: serde_yaml_ng::Value) -> serde_yaml_ng::Value {
    match value {
        serde_yaml_ng::Value::Null => serde_yaml_ng::Value::Mapping(Default::default()),
        other => other,
    }
}

/// Most distinct sections [`SharedSections`] keeps to share.
const MAX_SHARED_SECTIONS: usize = 16;

/// One copy of the sections that runs have the same: a plan passes each
/// run's configuration through [`SharedSections::share`], and a run whose
/// `controller.nn` section is bit for bit one seen lately holds that copy
/// instead of its own (at a million runs of a grid that leaves the network
/// alone, 0.3 GB less). What is written and the run ids do not change.
#[derive(Debug, Default)]
pub struct SharedSections {
    /// The last distinct `controller.nn` sections, most recently used first.
    nn: Vec<Arc<NnConfig>>,
}

impl SharedSections {
    /// Let `config` share the sections it has the same as a configuration
    /// passed before; one held elsewhere too (its [`Arc`] shared) is left
    /// alone.
    pub fn share(&mut self, config: &mut ValidRunConfig) {
        let Some(inner) = Arc::get_mut(&mut config.0) else {
            return;
        };
        let nn = &mut inner.controller.nn;
        match self.nn.iter().position(|seen| seen.is_identical(nn)) {
            Some(at) => {
                *nn = Arc::clone(&self.nn[at]);
                self.nn[..=at].rotate_right(1);
            }
            None => {
                self.nn.insert(0, Arc::clone(nn));
                self.nn.truncate(MAX_SHARED_SECTIONS);
            }
        }
    }
}

impl Deref for ValidRunConfig {
    type Target = RunConfig;

    fn deref(&self) -> &RunConfig {
        &self.0
    }
}

/// serde_yaml_ng cannot hold an integer beyond 64 bits and says
/// "`path`: invalid type: integer `N` as u128, expected any YAML value";
/// say instead what is allowed. Returns the key path and the message.
pub(crate) fn integer_out_of_range(message: &str) -> Option<(String, String)> {
    let (path, rest) = match message.find(": invalid type: integer `") {
        Some(at) => (&message[..at], &message[at + 2..]),
        None => ("", message),
    };
    let digits = rest.strip_prefix("invalid type: integer `")?;
    let digits = &digits[..digits.find('`')?];
    if !(rest.contains("as u128") || rest.contains("as i128")) {
        return None;
    }
    let real: f64 = digits.parse().ok()?;
    Some((
        path.to_string(),
        format!(
            "the integer {digits} does not fit in 64 bits: integers are allowed from {} to {}; \
             a real number is written with a decimal point or an exponent ({real:e}), and is \
             then checked against the key's range",
            i64::MIN,
            u64::MAX
        ),
    ))
}

/// Turn a serde error with its path into an issue.
fn serde_issue<E: fmt::Display>(error: &serde_path_to_error::Error<E>) -> ConfigIssue {
    let path = error.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let message = error.inner().to_string();
    // serde_yaml_ng appends " at line L column C" for positions inside a
    // Value it cannot know; the source map gives the real line instead.
    let message = match message.find(" at line ") {
        Some(cut) => message[..cut].to_string(),
        None => message,
    };
    // Inside an internally tagged enum (`reference:`) serde reports an
    // unknown key at the enclosing mapping; point at the key itself.
    let path = match unknown_field_name(&message) {
        Some(key) if !path.ends_with(key) => join_key(&path, key),
        _ => path,
    };
    ConfigIssue { path, message }
}

/// `X` of a serde "unknown field `X`, expected …" message.
fn unknown_field_name(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unknown field `")?;
    Some(&rest[..rest.find('`')?])
}

/// A problem with its place in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Where in the file, when known.
    pub location: Option<Location>,
    /// Key path (empty for the whole document).
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// Why a configuration file was refused: every problem found, each with
/// file, line and key path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ConfigError {
    /// The file, as named by the user.
    pub file: String,
    /// Each problem, in the order found.
    pub problems: Vec<Problem>,
}

impl ConfigError {
    /// The file could not be read at all.
    pub(crate) fn unreadable(file: &str, error: &std::io::Error) -> Self {
        Self {
            file: file.to_string(),
            problems: vec![Problem {
                location: None,
                path: String::new(),
                message: format!("cannot read the file: {error}"),
            }],
        }
    }

    /// A YAML syntax error (with the parser's own location).
    pub(crate) fn syntax(file: &str, error: &serde_yaml_ng::Error) -> Self {
        let location = error.location().map(|l| Location {
            line: l.line(),
            column: l.column(),
        });
        let mut message = error.to_string();
        if let Some(cut) = message.find(" at line ") {
            message.truncate(cut);
        }
        let (path, message) = match integer_out_of_range(&message) {
            Some((path, explained)) => (path, explained),
            None => (String::new(), format!("not valid YAML: {message}")),
        };
        Self {
            file: file.to_string(),
            problems: vec![Problem {
                location,
                path,
                message,
            }],
        }
    }

    /// Attach locations to issues whose paths are relative to `prefix` in `text`.
    pub(crate) fn locate(file: &str, text: &str, prefix: &str, issues: Vec<ConfigIssue>) -> Self {
        let map = SourceMap::from_yaml(text);
        Self::locate_with(file, &map, prefix, issues)
    }

    /// As [`ConfigError::locate`], with a source map already built.
    pub(crate) fn locate_with(
        file: &str,
        map: &SourceMap,
        prefix: &str,
        issues: Vec<ConfigIssue>,
    ) -> Self {
        let problems = issues
            .into_iter()
            .map(|issue| {
                let full = if issue.path.is_empty() {
                    prefix.to_string()
                } else {
                    join_key(prefix, &issue.path)
                };
                Problem {
                    location: map.locate(&full),
                    path: full,
                    message: issue.message,
                }
            })
            .collect();
        Self {
            file: file.to_string(),
            problems,
        }
    }
}

/// `text` with every character that could act on a terminal instead of
/// printing (C0 and C1 controls, DEL, and the invisible format characters
/// that reorder or hide text: U+200B..U+200F, U+202A..U+202E,
/// U+2066..U+2069, U+FEFF) written as a Rust escape (`\u{1b}`), so that
/// a name or path quoted in a message cannot move the cursor, clear the
/// screen or retitle the terminal.
/// `keep_newlines` keeps LF as it is (for messages laid out on lines).
pub fn printable(text: &str, keep_newlines: bool) -> std::borrow::Cow<'_, str> {
    let plain = |c: char| !is_unprintable(c) || (keep_newlines && c == '\n');
    if text.chars().all(plain) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if plain(c) {
            out.push(c);
        } else {
            out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
        }
    }
    std::borrow::Cow::Owned(out)
}

/// Does `c` act on a terminal or hide text instead of printing (see
/// [`printable`])?
pub fn is_unprintable(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{feff}')
}

impl fmt::Display for Problem {
    /// `path: message` (the location is printed by [`ConfigError`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.path.is_empty() {
            write!(f, "{}: ", printable(&self.path, false))?;
        }
        f.write_str(&printable(&self.message, true))
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "{} has {n} problem{}:",
            printable(&self.file, false),
            if n == 1 { "" } else { "s" }
        )?;
        let file = printable(&self.file, false);
        for p in &self.problems {
            match p.location {
                Some(l) => write!(f, "\n  {file}:{}:{}: {p}", l.line, l.column)?,
                None => write!(f, "\n  {file}: {p}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
