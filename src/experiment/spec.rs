//! The experiment file: a mirror of the YAML a user writes, checked key by
//! key so that every structural problem is collected (not just the first).
//!
//! ```yaml
//! name: fig9                 # default: the file stem
//! description: ...
//! base: { ...a run configuration... }
//! grid:    { dotted.path: [values...], ... }          # Cartesian, in written order
//! zip:     [ { path: [...], path: [...] }, ... ]       # each group advances together
//! variants: { name: { dotted.path: value, ... }, ... } # the axis `variant`
//! exclude: [ { axis: value or [values...], ... }, ... ]
//! record:  { trajectories: false, every: 1 }
//! regression: { metric: {direction: lower, rtol: 0.01, atol: 0}, ... }   # rules for `compare`
//! replicates: { count: 8, seed: 0, draw: { controller.nn.seed: seed, ... } }
//! analysis: { group_by: [...], reference: ..., metrics: [...], pivot: {...}, best: {...}, plots: {...} }
//! ```
//!
//! `replicates` becomes one more zip group (the last dimension, axis
//! `replicate`): replicate r of every cell and variant writes the same drawn
//! values (common random numbers, [`crate::stats::draw`]).

use std::path::Path;

use serde::Serialize;
use serde_yaml_ng::{Mapping, Value};

use super::hint::{did_you_mean, show};
use super::key_path::is_inside;
use super::schema::Schema;
use crate::config::{ConfigError, ConfigIssue, Location, Problem, SourceMap};

/// Keys allowed at the top of an experiment file.
const TOP_LEVEL_KEYS: [&str; 12] = [
    "name",
    "description",
    "base",
    "grid",
    "zip",
    "variants",
    "exclude",
    "record",
    "regression",
    "replicates",
    "analysis",
    "search",
];

/// Most replicates an experiment may ask for.
const MAX_REPLICATES: u64 = 10_000;

/// The `replicates:` section: `count` replicates of every cell, each
/// setting the `draw` keys to values drawn from the experiment `seed`.
#[derive(Debug, Clone)]
pub(crate) struct Replicates {
    /// Number of replicates (≥ 1).
    pub(crate) count: u32,
    /// The experiment seed of the draws (default 0).
    pub(crate) seed: u64,
    /// Key path and distribution of each drawn key, in written order.
    pub(crate) draws: Vec<(String, crate::stats::Distribution)>,
}

/// The name of the axis formed by `variants`.
pub(crate) const VARIANT_AXIS: &str = "variant";

/// One axis: a dotted key path into the run configuration and its values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    /// Dotted key path, e.g. `controller.fuzzy.eta`; also the column name.
    pub(crate) path: String,
    /// The values, in the order written.
    pub(crate) values: Vec<Value>,
    /// Where the axis stands in the experiment file (`grid.<path>`, `zip[0].<path>`).
    pub(crate) source: String,
}

/// A group of axes that advance together.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ZipGroup {
    /// The axes, all with the same number of values.
    pub(crate) axes: Vec<Axis>,
    /// `zip[i]`.
    pub(crate) source: String,
}

impl ZipGroup {
    /// Number of positions (the common length).
    pub(crate) fn len(&self) -> usize {
        self.axes.first().map_or(0, |a| a.values.len())
    }
}

/// A value written at a key path of the run configuration.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Override {
    /// Dotted key path.
    pub(crate) path: String,
    /// The value (a mapping is merged into what is there, anything else replaces it).
    pub(crate) value: Value,
    /// Where it stands (`variants.<name>.<path>`, or `--set <path>`).
    pub(crate) source: String,
}

/// A named set of overrides; together they form the axis `variant`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Variant {
    /// Name, the value of the `variant` column.
    pub(crate) name: String,
    /// Overrides, in the order written.
    pub(crate) overrides: Vec<Override>,
    /// `variants.<name>`.
    pub(crate) source: String,
}

/// One condition of an exclusion: the axis takes one of these values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Condition {
    /// Axis name (`variant` or a grid/zip path).
    pub(crate) axis: String,
    /// The value as written: a value of the axis, or a list of them (any of).
    pub(crate) value: Value,
    /// `exclude[i].<axis>`.
    pub(crate) source: String,
}

/// Cells matching every condition are skipped.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Exclusion {
    /// All must hold.
    pub(crate) conditions: Vec<Condition>,
    /// `exclude[i]`.
    pub(crate) source: String,
}

/// What is stored of each run besides its metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RecordSpec {
    /// Store the per-step rows under `trajectories/`; default false.
    pub trajectories: bool,
    /// Keep every n-th step (k mod n = 0), n ≥ 1; default 1.
    pub every: usize,
}

impl Default for RecordSpec {
    fn default() -> Self {
        Self {
            trajectories: false,
            every: 1,
        }
    }
}

/// A parsed experiment file (stage one: checked, not yet expanded).
#[derive(Debug, Clone)]
pub(crate) struct ExperimentSpec {
    /// The file as named by the user (for messages).
    pub(crate) file: String,
    /// Where each key stands in the file.
    pub(crate) map: SourceMap,
    /// Output directory name; default the file stem.
    pub(crate) name: String,
    /// Free text.
    pub(crate) description: Option<String>,
    /// The base run configuration as written (a mapping; `--set` not applied).
    pub(crate) base: Value,
    /// `--set KEY=VALUE` overrides, applied to the base.
    pub(crate) sets: Vec<Override>,
    /// Cartesian axes, in written order.
    pub(crate) grid: Vec<Axis>,
    /// Zipped groups, in written order.
    pub(crate) zip: Vec<ZipGroup>,
    /// Named variants, in written order.
    pub(crate) variants: Vec<Variant>,
    /// Exclusions.
    pub(crate) exclude: Vec<Exclusion>,
    /// What to store.
    pub(crate) record: RecordSpec,
    /// Axis names that were refused (exclusions naming them are not checked again).
    pub(crate) refused_axes: Vec<String>,
    /// The `regression:` section (rules for `compare`), checked, kept as written.
    pub(crate) regression: Option<Value>,
    /// The `replicates:` section, when given.
    pub(crate) replicates: Option<Replicates>,
    /// Index in `zip` of the group the replicates' draws form.
    pub(crate) replicate_group: Option<usize>,
    /// The `analysis:` section, checked (every default when absent).
    pub(crate) analysis: super::analysis::Analysis,
    /// The `analysis:` section as written, for `experiment.yaml`.
    pub(crate) analysis_yaml: Option<Value>,
    /// The `search:` section (what `tune` searches), checked.
    pub(crate) search: Option<super::search::SearchSpec>,
    /// The `search:` section as written, for `experiment.yaml`.
    pub(crate) search_yaml: Option<Value>,
    /// The file's text and the `--set` strings it was read with, so that
    /// the held-out replicates can be planned from the same file
    /// ([`crate::experiment::Plan::holdout_plan`]).
    pub(crate) source: std::sync::Arc<(String, Vec<String>)>,
}

impl ExperimentSpec {
    /// Read and check a file; `sets` are the `--set KEY=VALUE` strings.
    /// On success the spec may still have problems that only expansion can
    /// find; [`crate::experiment::Plan::build`] reports those with these.
    pub(crate) fn load(
        path: &Path,
        sets: &[String],
    ) -> Result<(Self, Vec<ConfigIssue>), ConfigError> {
        let file = path.display().to_string();
        let text = crate::config::read_input(path)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "experiment".into());
        Self::parse(&text, &file, &stem, sets)
    }

    /// Check YAML text. Returns the spec (with refused parts left out) and
    /// every problem found, with paths in the experiment file's terms.
    pub(crate) fn parse(
        text: &str,
        file: &str,
        default_name: &str,
        sets: &[String],
    ) -> Result<(Self, Vec<ConfigIssue>), ConfigError> {
        Self::parse_with(text, file, default_name, sets, None)
    }

    /// As [`ExperimentSpec::parse`], with the `replicates:` section's count
    /// and seed replaced by `replicates` when given (the held-out replicates
    /// of a search are the file's replicates with the holdout's count and seed).
    pub(crate) fn parse_with(
        text: &str,
        file: &str,
        default_name: &str,
        sets: &[String],
        replicates_override: Option<(u32, u64)>,
    ) -> Result<(Self, Vec<ConfigIssue>), ConfigError> {
        crate::config::check_yaml(text, file)?;
        let raw_sets = sets.to_vec();
        let document: Value =
            serde_yaml_ng::from_str(text).map_err(|e| ConfigError::syntax(file, &e))?;
        let top = top_mapping(document, file)?;
        let mut p = Parser {
            schema: Schema::run_config(),
            issues: Vec::new(),
        };
        p.top_level_keys(&top);
        let name = p.name(top.get("name"), default_name);
        let description = p.description(top.get("description"));
        let base = p.base(top.get("base"));
        let sets = p.sets(sets);
        let mut refused_axes = Vec::new();
        let grid = p.grid(top.get("grid"), &mut refused_axes);
        let mut zip = p.zip(top.get("zip"), &mut refused_axes);
        let variants = p.variants(top.get("variants"));
        let exclude = p.exclusions(top.get("exclude"));
        let record = p.record(top.get("record"));
        let (replicates, replicate_group) =
            match p.replicates(top.get("replicates"), replicates_override) {
                Some((replicates, group)) => {
                    zip.push(group);
                    (Some(replicates), Some(zip.len() - 1))
                }
                None => (None, None),
            };
        p.overlapping_axes(&grid, &zip);
        let regression = top.get("regression").filter(|v| !v.is_null()).cloned();
        if let Some(section) = &regression {
            let (_, issues) = super::regression::parse_section(section, "regression");
            p.issues.extend(issues);
        }
        let analysis_yaml = top.get("analysis").filter(|v| !v.is_null()).cloned();
        let analysis = {
            let mut axes: Vec<String> = Vec::new();
            if !variants.is_empty() {
                axes.push(VARIANT_AXIS.to_string());
            }
            axes.extend(
                grid.iter()
                    .chain(zip.iter().flat_map(|g| g.axes.iter()))
                    .map(|a| a.path.clone()),
            );
            let drawn: Vec<String> = replicates
                .iter()
                .flat_map(|r| r.draws.iter().map(|(k, _)| k.clone()))
                .collect();
            if replicates.is_some() {
                axes.push("replicate".to_string());
            }
            let variant_names: Vec<String> = variants.iter().map(|v| v.name.clone()).collect();
            let names = super::analysis::Names {
                axes: &axes,
                variants: &variant_names,
                drawn: &drawn,
            };
            let (analysis, issues) = super::analysis::parse(analysis_yaml.as_ref(), &names);
            p.issues.extend(issues);
            (analysis, axes, drawn)
        };
        let (analysis, axes, drawn) = analysis;
        let search_yaml = top.get("search").filter(|v| !v.is_null()).cloned();
        // The held-out plan (replicates replaced) is only run, never searched.
        let search = if replicates_override.is_some() {
            None
        } else {
            super::search::parse(
                search_yaml.as_ref(),
                replicates.as_ref().map(|r| (r.count, r.seed)),
                &axes,
                &drawn,
                p.schema,
                &mut p.issues,
            )
        };
        let spec = ExperimentSpec {
            file: file.to_string(),
            map: SourceMap::from_yaml(text),
            name,
            description,
            base,
            sets,
            grid,
            zip,
            variants,
            exclude,
            record,
            refused_axes,
            regression,
            replicates,
            replicate_group,
            analysis,
            analysis_yaml,
            search,
            search_yaml,
            source: std::sync::Arc::new((text.to_string(), raw_sets)),
        };
        Ok((spec, p.issues))
    }

    /// Every axis (grid, then zip groups), in expansion order.
    pub(crate) fn axes(&self) -> impl Iterator<Item = &Axis> {
        self.grid
            .iter()
            .chain(self.zip.iter().flat_map(|g| g.axes.iter()))
    }

    /// Turn problems (paths in the experiment file's terms) into a located error.
    pub(crate) fn error(&self, issues: Vec<ConfigIssue>) -> ConfigError {
        ConfigError::locate_with(&self.file, &self.map, "", issues)
    }
}

/// The document as a mapping (an empty file is an empty one); anything
/// else is refused at once.
fn top_mapping(document: Value, file: &str) -> Result<Mapping, ConfigError> {
    match document {
        Value::Mapping(m) => Ok(m),
        Value::Null => Ok(Mapping::new()),
        _ => Err(ConfigError {
            file: file.into(),
            problems: vec![Problem {
                location: Some(Location { line: 1, column: 1 }),
                path: String::new(),
                message: format!(
                    "an experiment file is a mapping with the keys {}",
                    TOP_LEVEL_KEYS.join(", ")
                ),
            }],
        }),
    }
}

/// The longest experiment or variant name, in bytes: a file name's limit
/// (`NAME_MAX`, 255 on Linux, macOS and the common file systems), since the
/// experiment name is the results directory's name.
pub(crate) const MAX_NAME_BYTES: usize = 255;

/// A name quoted in a message: control characters escaped, and at most 40
/// characters shown (with the length in bytes when cut).
fn quoted_name(name: &str) -> String {
    let shown: String = name.chars().take(40).collect();
    let shown = crate::config::printable(&shown, false).into_owned();
    if shown.len() < name.len() && name.chars().count() > 40 {
        format!("`{shown}…` ({} bytes)", name.len())
    } else {
        format!("`{shown}`")
    }
}

/// Why `name` cannot name a variant, if it cannot: a variant name is
/// shown in tables, plots, messages and reports, so it must be non-empty,
/// at most [`MAX_NAME_BYTES`] bytes, and free of control characters and
/// invisible format characters ([`crate::config::is_unprintable`]).
fn variant_name_problem(name: &str) -> Option<String> {
    const ALLOWED: &str = "a variant name is 1 to 255 bytes of printable text \
                           (no control characters such as ESC, BEL, CR, LF, TAB or NUL, \
                           no invisible format characters)";
    if name.is_empty() {
        Some(format!("an empty variant name; {ALLOWED}"))
    } else if name.len() > MAX_NAME_BYTES {
        Some(format!("{} is too long; {ALLOWED}", quoted_name(name)))
    } else if name.chars().any(crate::config::is_unprintable) {
        Some(format!(
            "{} holds a control or format character; {ALLOWED}",
            quoted_name(name)
        ))
    } else {
        None
    }
}

/// Can `name` name a directory on every platform without surprises?
fn is_safe_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '+'))
}

struct Parser {
    schema: &'static Schema,
    issues: Vec<ConfigIssue>,
}

impl Parser {
    fn fail(&mut self, path: &str, message: impl Into<String>) {
        self.issues.push(ConfigIssue {
            path: path.to_string(),
            message: message.into(),
        });
    }

    /// Check a key path into the run config; false when refused.
    fn key_path(&mut self, source: &str, key: &Value) -> Option<String> {
        let Some(path) = key.as_str() else {
            self.fail(
                source,
                "a key path must be a string such as controller.pd.kp",
            );
            return None;
        };
        if path == VARIANT_AXIS {
            self.fail(
                source,
                "`variant` is the axis of `variants:`; declare named variants there",
            );
            return None;
        }
        match self.schema.lookup(path) {
            Ok(_) => Some(path.to_string()),
            Err(message) => {
                self.fail(source, message.to_string());
                None
            }
        }
    }

    /// Unknown keys inside a value written at `path`; `source` locates the value.
    fn value_keys(&mut self, path: &str, value: &Value, source: &str) {
        for (rel, message) in self.schema.unknown_keys(path, value) {
            self.fail(&format!("{source}.{rel}"), message);
        }
    }

    /// Every top-level key must be one of [`TOP_LEVEL_KEYS`].
    fn top_level_keys(&mut self, top: &Mapping) {
        for key in top.keys() {
            match key.as_str() {
                Some(k) if TOP_LEVEL_KEYS.contains(&k) => {}
                Some(k) => self.fail(
                    k,
                    format!(
                        "unknown key `{k}`{}; allowed: {}",
                        did_you_mean(k, TOP_LEVEL_KEYS),
                        TOP_LEVEL_KEYS.join(", ")
                    ),
                ),
                None => self.fail("", "top-level keys must be strings"),
            }
        }
    }

    /// `name`: a string that can name the output directory; default the file stem.
    fn name(&mut self, value: Option<&Value>, default_name: &str) -> String {
        let name = match value {
            None | Some(Value::Null) => default_name.to_string(),
            Some(Value::String(s)) => s.clone(),
            Some(_) => {
                self.fail("name", "must be a string");
                default_name.to_string()
            }
        };
        if name == "cache" {
            self.fail(
                "name",
                "`cache` is where trained networks are kept (DIR/cache); choose another name",
            );
        } else if !is_safe_name(&name) {
            self.fail(
                "name",
                format!(
                    "{} cannot name a directory; use 1 to {MAX_NAME_BYTES} letters, digits \
                     and . _ - + (not starting with a dot)",
                    quoted_name(&name)
                ),
            );
        } else if name.len() > MAX_NAME_BYTES {
            self.fail(
                "name",
                format!(
                    "{} is longer than a file name may be; use 1 to {MAX_NAME_BYTES} letters, \
                     digits and . _ - + (not starting with a dot)",
                    quoted_name(&name)
                ),
            );
        }
        name
    }

    /// `description`: free text.
    fn description(&mut self, value: Option<&Value>) -> Option<String> {
        match value {
            None | Some(Value::Null) => None,
            Some(Value::String(s))
                if s.chars()
                    .any(|c| c != '\n' && c != '\t' && crate::config::is_unprintable(c)) =>
            {
                self.fail(
                    "description",
                    "holds a control or format character (ESC, BEL, CR, NUL, ...); \
                     free text may hold any printable text, line breaks and tabs",
                );
                None
            }
            Some(Value::String(s)) => Some(s.clone()),
            Some(_) => {
                self.fail("description", "must be a string");
                None
            }
        }
    }

    /// `base`: a run configuration (a mapping) whose keys the schema knows;
    /// its values are checked per cell, once every override is applied.
    /// `base`: required, a mapping (`{}` for every default). An empty file,
    /// `base: null` or a file of only `name:` is refused rather than planned
    /// as one default run.
    fn base(&mut self, value: Option<&Value>) -> Value {
        match value {
            None | Some(Value::Null) => {
                self.fail(
                    "base",
                    format!(
                        "{} `base:`; every experiment needs a base run configuration, \
                         as `simulate` takes it (`base: {{}}` for every default)",
                        if value.is_none() { "no" } else { "an empty" }
                    ),
                );
                Value::Mapping(Mapping::new())
            }
            Some(v @ Value::Mapping(_)) => {
                self.value_keys("", v, "base");
                v.clone()
            }
            Some(_) => {
                self.fail(
                    "base",
                    "must be a mapping: a run configuration, as `simulate` takes",
                );
                Value::Mapping(Mapping::new())
            }
        }
    }

    /// `grid`: a mapping of key paths to lists of values.
    fn grid(&mut self, value: Option<&Value>, refused: &mut Vec<String>) -> Vec<Axis> {
        match value {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Mapping(m)) => m
                .iter()
                .filter_map(|(k, v)| self.axis("grid", k, v, refused))
                .collect(),
            Some(_) => {
                self.fail("grid", "must be a mapping of key paths to lists of values");
                Vec::new()
            }
        }
    }

    fn axis(
        &mut self,
        section: &str,
        key: &Value,
        value: &Value,
        refused: &mut Vec<String>,
    ) -> Option<Axis> {
        let source = format!("{section}.{}", key.as_str().unwrap_or("?"));
        let Some(path) = self.key_path(&source, key) else {
            refused.extend(key.as_str().map(String::from));
            return None;
        };
        let values = match value {
            Value::Sequence(values) if !values.is_empty() => values.clone(),
            Value::Sequence(_) => {
                self.fail(&source, "an axis needs at least one value");
                refused.push(path);
                return None;
            }
            other => {
                self.fail(
                    &source,
                    format!(
                        "an axis is a list of values; write [{}] for a single value",
                        show(other)
                    ),
                );
                refused.push(path);
                return None;
            }
        };
        let list = self.schema.is_list(&path);
        for (i, v) in values.iter().enumerate() {
            let at = format!("{source}[{i}]");
            self.value_keys(&path, v, &at);
            if list && !matches!(v, Value::Sequence(_)) {
                self.fail(
                    &at,
                    format!(
                        "`{path}` takes a list, so each value of its axis is a list: \
                         write a list of lists, e.g. [[1, 1, 1], [2, 2, 2]] (got {})",
                        show(v)
                    ),
                );
            }
        }
        Some(Axis {
            path,
            values,
            source,
        })
    }

    fn zip(&mut self, value: Option<&Value>, refused: &mut Vec<String>) -> Vec<ZipGroup> {
        let groups = match value {
            None | Some(Value::Null) => return Vec::new(),
            Some(Value::Sequence(groups)) => groups,
            Some(_) => {
                self.fail(
                    "zip",
                    "must be a list of groups, each a mapping of key paths to lists of equal length",
                );
                return Vec::new();
            }
        };
        let mut out = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            let source = format!("zip[{g}]");
            let Value::Mapping(m) = group else {
                self.fail(
                    &source,
                    "a zip group is a mapping of key paths to lists of values",
                );
                continue;
            };
            if m.is_empty() {
                self.fail(&source, "a zip group needs at least one axis");
                continue;
            }
            let axes: Vec<Axis> = m
                .iter()
                .filter_map(|(k, v)| self.axis(&source, k, v, refused))
                .collect();
            let Some(first) = axes.first() else {
                continue;
            };
            let mut equal = true;
            for axis in &axes[1..] {
                if axis.values.len() != first.values.len() {
                    equal = false;
                    self.fail(
                        &axis.source,
                        format!(
                            "zip group {g}: `{}` has {} values but `{}` has {}; \
                             zipped axes advance together and need the same number of values",
                            axis.path,
                            axis.values.len(),
                            first.path,
                            first.values.len()
                        ),
                    );
                }
            }
            if equal {
                out.push(ZipGroup { axes, source });
            } else {
                refused.extend(axes.into_iter().map(|a| a.path));
            }
        }
        out
    }

    fn overrides(&mut self, mapping: &Mapping, source: &str) -> Vec<Override> {
        let mut out = Vec::new();
        for (k, v) in mapping {
            let at = format!("{source}.{}", k.as_str().unwrap_or("?"));
            if let Some(path) = self.key_path(&at, k) {
                self.value_keys(&path, v, &at);
                out.push(Override {
                    path,
                    value: v.clone(),
                    source: at,
                });
            }
        }
        out
    }

    fn variants(&mut self, value: Option<&Value>) -> Vec<Variant> {
        let mapping = match value {
            None | Some(Value::Null) => return Vec::new(),
            Some(Value::Mapping(m)) => m,
            Some(_) => {
                self.fail(
                    "variants",
                    "must be a mapping of names to overrides, e.g. {nn: {controller.pd: null}}",
                );
                return Vec::new();
            }
        };
        if mapping.is_empty() {
            self.fail("variants", "needs at least one variant (or leave it out)");
        }
        let mut out = Vec::new();
        for (name, body) in mapping {
            let Some(name) = name.as_str().map(String::from).or_else(|| match name {
                Value::Number(n) => Some(n.to_string()),
                Value::Bool(b) => Some(b.to_string()),
                _ => None,
            }) else {
                self.fail("variants", "a variant name must be a string");
                continue;
            };
            let source = format!("variants.{name}");
            if let Some(problem) = variant_name_problem(&name) {
                self.fail(&source, problem);
            }
            let overrides = match body {
                Value::Null => Vec::new(),
                Value::Mapping(m) => self.overrides(m, &source),
                _ => {
                    self.fail(
                        &source,
                        "a variant is a mapping of key paths to values, e.g. {controller.fuzzy: null}",
                    );
                    continue;
                }
            };
            out.push(Variant {
                name,
                overrides,
                source,
            });
        }
        out
    }

    fn exclusions(&mut self, value: Option<&Value>) -> Vec<Exclusion> {
        let list = match value {
            None | Some(Value::Null) => return Vec::new(),
            Some(Value::Sequence(list)) => list,
            Some(_) => {
                self.fail(
                    "exclude",
                    "must be a list of mappings from axis names to values, e.g. [{variant: nn}]",
                );
                return Vec::new();
            }
        };
        let mut out = Vec::new();
        for (i, item) in list.iter().enumerate() {
            let source = format!("exclude[{i}]");
            match item {
                Value::Mapping(m) if !m.is_empty() => {
                    let mut conditions = Vec::new();
                    for (k, v) in m {
                        match k.as_str() {
                            Some(axis) => conditions.push(Condition {
                                axis: axis.to_string(),
                                value: v.clone(),
                                source: format!("{source}.{axis}"),
                            }),
                            None => self.fail(&source, "an axis name must be a string"),
                        }
                    }
                    out.push(Exclusion { conditions, source });
                }
                _ => self.fail(
                    &source,
                    "an exclusion is a non-empty mapping from axis names to a value or a list of values",
                ),
            }
        }
        out
    }

    fn record(&mut self, value: Option<&Value>) -> RecordSpec {
        let mut record = RecordSpec::default();
        let mapping = match value {
            None | Some(Value::Null) => return record,
            Some(Value::Mapping(m)) => m,
            Some(_) => {
                self.fail(
                    "record",
                    "must be a mapping such as {trajectories: true, every: 10}",
                );
                return record;
            }
        };
        for (k, v) in mapping {
            match (k.as_str(), v) {
                (Some("trajectories"), Value::Bool(b)) => record.trajectories = *b,
                (Some("trajectories"), _) => {
                    self.fail("record.trajectories", "must be true or false")
                }
                (Some("every"), Value::Number(n)) if n.as_u64().is_some_and(|n| n >= 1) => {
                    record.every = n
                        .as_u64()
                        .and_then(|n| usize::try_from(n).ok())
                        .unwrap_or(1)
                }
                (Some("every"), _) => self.fail(
                    "record.every",
                    format!("must be a whole number >= 1 (got {})", show(v)),
                ),
                (Some(other), _) => self.fail(
                    &format!("record.{other}"),
                    format!(
                        "unknown key `{other}`{}; allowed: trajectories, every",
                        did_you_mean(other, ["trajectories", "every"])
                    ),
                ),
                (None, _) => self.fail("record", "keys must be strings"),
            }
        }
        record
    }

    fn sets(&mut self, sets: &[String]) -> Vec<Override> {
        let mut out = Vec::new();
        for set in sets {
            let Some((key, text)) = set.split_once('=') else {
                self.fail(
                    &format!("--set {set}"),
                    "expected KEY=VALUE, e.g. --set controller.pd.kp=[2,2,2]",
                );
                continue;
            };
            let key = key.trim();
            let source = format!("--set {key}");
            if let Err(refused) = crate::config::check_yaml(text, &source) {
                for problem in refused.problems {
                    let at = if problem.path.is_empty() {
                        String::new()
                    } else {
                        format!(" (at {})", problem.path)
                    };
                    self.fail(&source, format!("{}{at}", problem.message));
                }
                continue;
            }
            let value: Value = match serde_yaml_ng::from_str(text) {
                Ok(v) => v,
                Err(e) => {
                    let message = e.to_string();
                    match crate::config::integer_out_of_range(&message) {
                        Some((_, explained)) => self.fail(&source, explained),
                        None => self.fail(&source, format!("the value is not valid YAML: {e}")),
                    }
                    continue;
                }
            };
            if let Some(path) = self.key_path(&source, &Value::String(key.to_string())) {
                self.value_keys(&path, &value, &source);
                out.push(Override {
                    path,
                    value,
                    source,
                });
            }
        }
        out
    }

    /// Two axes on the same path, or one inside the other, cannot both apply.
    /// `replicates: {count, seed, draw}`: the section and the zip group of
    /// its draws (one axis per drawn key, `count` values), or None (with the
    /// problems recorded) when absent or wrong. Every distribution is
    /// checked here, so a bad one is refused before anything runs.
    fn replicates(
        &mut self,
        value: Option<&Value>,
        replacement: Option<(u32, u64)>,
    ) -> Option<(Replicates, ZipGroup)> {
        const KEYS: [&str; 3] = ["count", "seed", "draw"];
        let m = match value {
            None | Some(Value::Null) => return None,
            Some(Value::Mapping(m)) => m,
            Some(_) => {
                self.fail(
                    "replicates",
                    "must be a mapping {count: N, seed: S, draw: {key.path: distribution, ...}}",
                );
                return None;
            }
        };
        for key in m.keys() {
            let k = key.as_str().unwrap_or("?");
            if !KEYS.contains(&k) {
                self.fail(
                    &format!("replicates.{k}"),
                    format!(
                        "unknown key `{k}`{}; allowed: {}",
                        did_you_mean(k, KEYS),
                        KEYS.join(", ")
                    ),
                );
            }
        }
        let count = match m.get("count").and_then(Value::as_u64) {
            Some(n) if (1..=MAX_REPLICATES).contains(&n) => n as u32,
            _ => {
                self.fail(
                    "replicates.count",
                    format!("must be an integer from 1 to {MAX_REPLICATES}"),
                );
                return None;
            }
        };
        let seed = match m.get("seed") {
            None | Some(Value::Null) => 0,
            Some(v) => match v.as_u64() {
                Some(s) => s,
                None => {
                    self.fail("replicates.seed", "must be a non-negative integer");
                    return None;
                }
            },
        };
        let (count, seed) = replacement.unwrap_or((count, seed));
        let Some(Value::Mapping(draw)) = m.get("draw") else {
            self.fail(
                "replicates.draw",
                "must be a mapping of key paths to distributions                  (seed, {uniform: {lo, hi}} or {normal: {mean, std}})",
            );
            return None;
        };
        let mut draws = Vec::new();
        let mut axes = Vec::new();
        let issues_before = self.issues.len();
        for (k, v) in draw {
            let source = format!("replicates.draw.{}", k.as_str().unwrap_or("?"));
            let Some(path) = self.key_path(&source, k) else {
                continue;
            };
            let dist: crate::stats::Distribution = match serde_yaml_ng::from_value(v.clone()) {
                Ok(d) => d,
                Err(e) => {
                    self.fail(&source, e.to_string());
                    continue;
                }
            };
            let problems = dist.problems(&path);
            if !problems.is_empty() {
                for problem in problems {
                    self.fail(&source, problem.problem.to_string());
                }
                continue;
            }
            let mut values = Vec::with_capacity(count as usize);
            for r in 0..count {
                match crate::stats::draw(seed, &path, r, &dist) {
                    Ok(drawn) => {
                        values.push(serde_yaml_ng::to_value(drawn.to_json()).unwrap_or(Value::Null))
                    }
                    Err(e) => {
                        self.fail(&source, e.problem.to_string());
                        break;
                    }
                }
            }
            draws.push((path.clone(), dist));
            axes.push(Axis {
                path,
                values,
                source,
            });
        }
        if self.issues.len() > issues_before {
            return None;
        }
        if axes.is_empty() {
            // Replicates that draw nothing would be identical runs.
            self.fail(
                "replicates.draw",
                "names no key; each replicate must draw at least one key                  (e.g. controller.nn.seed: seed)",
            );
            return None;
        }
        Some((
            Replicates { count, seed, draws },
            ZipGroup {
                axes,
                source: "replicates".into(),
            },
        ))
    }

    fn overlapping_axes(&mut self, grid: &[Axis], zip: &[ZipGroup]) {
        let all: Vec<&Axis> = grid
            .iter()
            .chain(zip.iter().flat_map(|g| &g.axes))
            .collect();
        for (i, a) in all.iter().enumerate() {
            for b in &all[..i] {
                if a.path == b.path || is_inside(&a.path, &b.path) || is_inside(&b.path, &a.path) {
                    self.fail(
                        &a.source,
                        format!(
                            "overlaps the axis `{}` ({}); an axis may appear once, \
                             and not inside another",
                            b.path, b.source
                        ),
                    );
                }
            }
        }
    }
}

/// The `analysis:` section of the experiment file at `path` (a results
/// directory's is [`crate::results::ExperimentSnapshot::analysis`]),
/// checked; every default when the file has none.
pub fn load_analysis(path: &Path) -> Result<super::analysis::Analysis, ConfigError> {
    let (spec, issues) = ExperimentSpec::load(path, &[])?;
    if issues.is_empty() {
        Ok(spec.analysis)
    } else {
        Err(spec.error(issues))
    }
}
