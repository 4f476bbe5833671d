//! The plan: every distinct run of an experiment, resolved and identified.
//!
//! Each non-excluded cell's value tree is checked as a run configuration
//! (every type and range problem, attributed to the line that wrote the
//! value), then cells whose resolved configurations are equal become one
//! run, identified by a hash of that configuration and
//! [`crate::MODEL_VERSION`].

use std::collections::{HashMap, HashSet};
use std::path::Path;

use rayon::prelude::*;
use serde_yaml_ng::{Mapping, Value};
use sha2::{Digest, Sha256};

use super::grid::{self, Grid, MAX_CELLS, Writer};
use super::spec::{ExperimentSpec, RecordSpec, VARIANT_AXIS, is_inside};
use crate::config::{ConfigError, ConfigIssue, Problem, RunConfig};

/// At most this many problems are listed (the rest are counted).
pub const MAX_PROBLEMS: usize = 50;

/// Attempts at recovering from type errors in one cell (each one found
/// removes the offending value and tries again, so that several type
/// errors are all reported).
const MAX_TYPE_ERRORS_PER_CELL: usize = 20;

/// One distinct run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// Position in the plan (0-based), the order of the tables.
    pub index: usize,
    /// Stable identity: hash of the resolved configuration and the model version.
    pub id: String,
    /// The variant name, when the experiment has variants.
    pub variant: Option<String>,
    /// The value of each axis ([`Plan::axis_names`] order) in the resolved
    /// configuration, or None where the axis does not apply (a variant
    /// overrode or switched off what it sets).
    pub axes: Vec<Option<serde_json::Value>>,
    /// The resolved run configuration.
    pub config: RunConfig,
    /// The grid cells that gave this run (more than one after dedupe).
    pub cells: Vec<usize>,
}

/// An expanded experiment.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The checked experiment.
    pub spec: ExperimentSpec,
    /// Axis names (grid, then zip), without `variant`.
    pub axis_names: Vec<String>,
    /// Number of cells of the product (before exclusions).
    pub cells: usize,
    /// Number of cells excluded.
    pub excluded: usize,
    /// The distinct runs, in cell order of their first cell.
    pub runs: Vec<PlannedRun>,
}

/// What one cell of the grid gave.
enum Cell {
    /// Skipped by an exclusion.
    Excluded,
    /// Its problems: location in the file, the issue, and the cell's
    /// description when the problem is the base's.
    Invalid(Vec<(String, ConfigIssue, Option<String>)>),
    /// A run (index still to be assigned).
    Valid(Box<PlannedRun>),
}

/// Stable identity of a resolved run configuration: the first 16 hex
/// digits of SHA-256 over the model version and the configuration's JSON
/// (fields in schema order, shortest round-trip floats).
pub fn run_id(config: &RunConfig) -> String {
    let json = serde_json::to_string(config).unwrap_or_default();
    let mut hasher = Sha256::new();
    hasher.update(format!("neurointerface model v{}\n", crate::MODEL_VERSION));
    hasher.update(json.as_bytes());
    let digest = hasher.finalize();
    digest[..8].iter().map(|b| format!("{b:02x}")).collect()
}

impl Plan {
    /// Load, check and expand an experiment file with `--set` overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, ConfigError> {
        let (spec, issues) = ExperimentSpec::load(path, sets)?;
        Self::build(spec, issues)
    }

    /// Load from text (`file` names it in messages, `default_name` is the name when absent).
    pub fn from_text(
        text: &str,
        file: &str,
        default_name: &str,
        sets: &[String],
    ) -> Result<Self, ConfigError> {
        let (spec, issues) = ExperimentSpec::parse(text, file, default_name, sets)?;
        Self::build(spec, issues)
    }

    /// Expand a checked spec; `issues` are the spec's own problems, which
    /// are reported together with those found here.
    pub fn build(spec: ExperimentSpec, mut issues: Vec<ConfigIssue>) -> Result<Self, ConfigError> {
        let grid = Grid::of(&spec);
        let cells = match grid.cell_count() {
            Some(n) if n <= MAX_CELLS => n,
            n => {
                issues.push(ConfigIssue {
                    path: String::new(),
                    message: format!(
                        "the grid has {} cells; at most {MAX_CELLS} are allowed",
                        n.map_or_else(|| "too many".to_string(), |n| n.to_string())
                    ),
                });
                return Err(spec.error(issues));
            }
        };
        let (excluded_flags, exclusion_issues) = grid::excluded_cells(&spec, &grid, cells);
        issues.extend(exclusion_issues);
        let axis_names: Vec<String> = spec.axes().map(|a| a.path.clone()).collect();
        let multi = cells > 1;

        // A value the spec check already refused (an unknown key, a scalar
        // where a list is needed) is not reported a second time by serde.
        let refused_sources: HashSet<String> = issues.iter().map(|i| i.path.clone()).collect();
        let mut seen_problems: HashSet<(String, String)> = HashSet::new();
        let mut by_id: HashMap<String, usize> = HashMap::new();
        let mut runs: Vec<PlannedRun> = Vec::new();
        // Each cell is resolved and checked on its own, in parallel; the
        // results are then merged in cell order, so the plan is the same
        // whatever the number of threads.
        let outcomes: Vec<Cell> = (0..cells)
            .into_par_iter()
            .map(|n| {
                if excluded_flags[n] {
                    return Cell::Excluded;
                }
                let choice = grid.cell(n);
                let writers = grid::writers(&spec, &grid, &choice);
                let tree = grid::build_tree(&writers);
                match check_tree(tree.clone()) {
                    Err(found) => {
                        let located = found
                            .into_iter()
                            .map(|issue| {
                                let (source, from_base) = attribute(&issue.path, &writers);
                                let context = (from_base && multi)
                                    .then(|| describe_cell(&spec, &grid, &choice));
                                (source, issue, context)
                            })
                            .collect();
                        Cell::Invalid(located)
                    }
                    Ok(config) => {
                        let id = run_id(&config);
                        let json = serde_json::to_value(&config).unwrap_or_default();
                        let axes = spec
                            .axes()
                            .map(|axis| {
                                let written = grid::axis_value(&spec, &grid, &choice, &axis.path)?;
                                grid::contains(grid::get_path(&tree, &axis.path), &written)
                                    .then(|| json_at(&json, &axis.path))
                                    .flatten()
                            })
                            .collect();
                        let variant = grid::axis_value(&spec, &grid, &choice, VARIANT_AXIS)
                            .and_then(|v| v.as_str().map(String::from));
                        Cell::Valid(Box::new(PlannedRun {
                            index: 0,
                            id,
                            variant,
                            axes,
                            config,
                            cells: vec![n],
                        }))
                    }
                }
            })
            .collect();
        for (n, outcome) in outcomes.into_iter().enumerate() {
            match outcome {
                Cell::Excluded => {}
                Cell::Invalid(found) => {
                    for (source, issue, context) in found {
                        if refused_sources.contains(&source) {
                            continue;
                        }
                        if !seen_problems.insert((source.clone(), issue.message.clone())) {
                            continue;
                        }
                        let mut message = if names_key(&source, &issue.path) {
                            issue.message.clone()
                        } else {
                            format!("`{}`: {}", issue.path, issue.message)
                        };
                        if let Some(context) = context {
                            message.push_str(&format!(" (in the cell {context})"));
                        }
                        issues.push(ConfigIssue {
                            path: source,
                            message,
                        });
                    }
                }
                Cell::Valid(run) => {
                    if let Some(&existing) = by_id.get(&run.id) {
                        runs[existing].cells.push(n);
                        continue;
                    }
                    let mut run = *run;
                    run.index = runs.len();
                    by_id.insert(run.id.clone(), runs.len());
                    runs.push(run);
                }
            }
        }
        if !issues.is_empty() {
            let mut error = spec.error(issues);
            // In file order; problems without a line (`--set`, the whole grid) first.
            error
                .problems
                .sort_by_key(|p| p.location.map(|l| (l.line, l.column)));
            let total = error.problems.len();
            if total > MAX_PROBLEMS {
                error.problems.truncate(MAX_PROBLEMS);
                error.problems.push(Problem {
                    location: None,
                    path: String::new(),
                    message: format!("... and {} more problems", total - MAX_PROBLEMS),
                });
            }
            return Err(error);
        }
        let excluded = excluded_flags.iter().filter(|e| **e).count();
        Ok(Plan {
            spec,
            axis_names,
            cells,
            excluded,
            runs,
        })
    }

    /// True when the experiment has named variants (and so a `variant` column).
    pub fn has_variants(&self) -> bool {
        !self.spec.variants.is_empty()
    }

    /// What to store of each run.
    pub fn record(&self) -> RecordSpec {
        self.spec.record
    }

    /// The experiment name (its output directory).
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The experiment as resolved, as YAML that `run` accepts and that
    /// plans the same runs: name and `record` filled in, `--set` applied to
    /// the base, and the base's defaults written out (except where an axis
    /// or a variant changes `reference`, whose keys depend on its kind).
    pub fn resolved_yaml(&self) -> String {
        let spec = &self.spec;
        let mut base = spec.base.clone();
        for set in &spec.sets {
            grid::set_path(&mut base, &set.path, &set.value);
        }
        let written_base = base.clone();
        if let Ok(filled) = serde_yaml_ng::from_value::<RunConfig>(base.clone())
            && let Ok(mut filled) = serde_yaml_ng::to_value(&filled)
        {
            let touches_reference = spec
                .axes()
                .map(|a| a.path.as_str())
                .chain(
                    spec.variants
                        .iter()
                        .flat_map(|v| v.overrides.iter().map(|o| o.path.as_str())),
                )
                .any(|p| p == "reference" || is_inside(p, "reference"));
            if touches_reference && let Value::Mapping(m) = &mut filled {
                match grid::get_path(&written_base, "reference") {
                    Some(r) => {
                        m.insert("reference".into(), r.clone());
                    }
                    None => {
                        m.remove("reference");
                    }
                }
            }
            base = filled;
        }
        // Filling in the defaults is safe for every section but the tagged
        // `reference` (kept as written above when an axis or a variant
        // changes it); tests check that the result plans the same runs.
        self.experiment_yaml(base)
    }

    fn experiment_yaml(&self, base: Value) -> String {
        let spec = &self.spec;
        let mut top = Mapping::new();
        top.insert("name".into(), spec.name.clone().into());
        if let Some(d) = &spec.description {
            top.insert("description".into(), d.clone().into());
        }
        top.insert("base".into(), base);
        if !spec.grid.is_empty() {
            let mut g = Mapping::new();
            for axis in &spec.grid {
                g.insert(
                    axis.path.clone().into(),
                    Value::Sequence(axis.values.clone()),
                );
            }
            top.insert("grid".into(), Value::Mapping(g));
        }
        if !spec.zip.is_empty() {
            let groups = spec
                .zip
                .iter()
                .map(|group| {
                    let mut g = Mapping::new();
                    for axis in &group.axes {
                        g.insert(
                            axis.path.clone().into(),
                            Value::Sequence(axis.values.clone()),
                        );
                    }
                    Value::Mapping(g)
                })
                .collect();
            top.insert("zip".into(), Value::Sequence(groups));
        }
        if !spec.variants.is_empty() {
            let mut vs = Mapping::new();
            for variant in &spec.variants {
                let mut o = Mapping::new();
                for ov in &variant.overrides {
                    o.insert(ov.path.clone().into(), ov.value.clone());
                }
                vs.insert(variant.name.clone().into(), Value::Mapping(o));
            }
            top.insert("variants".into(), Value::Mapping(vs));
        }
        if !spec.exclude.is_empty() {
            let list = spec
                .exclude
                .iter()
                .map(|e| {
                    let mut m = Mapping::new();
                    for c in &e.conditions {
                        m.insert(c.axis.clone().into(), c.value.clone());
                    }
                    Value::Mapping(m)
                })
                .collect();
            top.insert("exclude".into(), Value::Sequence(list));
        }
        let mut record = Mapping::new();
        record.insert("trajectories".into(), spec.record.trajectories.into());
        record.insert("every".into(), (spec.record.every as u64).into());
        top.insert("record".into(), Value::Mapping(record));
        if let Some(regression) = &spec.regression {
            top.insert("regression".into(), regression.clone());
        }
        let body = serde_yaml_ng::to_string(&Value::Mapping(top)).unwrap_or_default();
        format!(
            "# Resolved from {} by neurointerface {} (model version {}): {} cells, {} excluded, {} distinct runs.\n\
             # Run it again with `neurointerface run` to reproduce every run; each run's full\n\
             # configuration is also in runs/<run_id>.json.\n{body}",
            spec.file,
            env!("CARGO_PKG_VERSION"),
            crate::MODEL_VERSION,
            self.cells,
            self.excluded,
            self.runs.len()
        )
    }
}

/// Check a cell's tree as a run configuration. A type error stops serde, so
/// the offending value is removed and the check repeated, collecting every
/// type error, then the range problems of what remains.
fn check_tree(mut tree: Value) -> Result<RunConfig, Vec<ConfigIssue>> {
    let mut found = Vec::new();
    for _ in 0..MAX_TYPE_ERRORS_PER_CELL {
        match RunConfig::from_value(tree.clone()) {
            Ok(config) if found.is_empty() => return Ok(config),
            Ok(_) => return Err(found),
            Err(issues) => {
                let type_error = serde_yaml_ng::from_value::<RunConfig>(tree.clone()).is_err();
                if !type_error {
                    found.extend(issues);
                    return Err(found);
                }
                let Some(issue) = issues.into_iter().next() else {
                    return Err(found);
                };
                let removed = !issue.path.is_empty() && grid::remove_path(&mut tree, &issue.path);
                found.push(issue);
                if !removed {
                    return Err(found);
                }
            }
        }
    }
    Err(found)
}

/// Which writer a problem at run-config path `path` comes from: the last
/// one whose value holds that path, else one that wrote inside it (a
/// missing key of a section an axis started), else the base. Returns the
/// location in the experiment file and whether it is the base's.
fn attribute(path: &str, writers: &[Writer]) -> (String, bool) {
    let key_path = path.split('[').next().unwrap_or(path);
    for w in writers.iter().rev() {
        if w.path.is_empty() {
            continue;
        }
        if key_path == w.path || is_inside(key_path, &w.path) {
            let rest = &path[w.path.len()..];
            let rest_keys = rest.trim_start_matches('.');
            let rest_key_path = rest_keys.split('[').next().unwrap_or("");
            let holds =
                rest_key_path.is_empty() || grid::get_path(&w.value, rest_key_path).is_some();
            if holds {
                return (format!("{}{rest}", w.source), w.is_base);
            }
        }
    }
    for w in writers.iter().rev() {
        if !w.path.is_empty() && is_inside(&w.path, key_path) {
            return (w.source.clone(), w.is_base);
        }
    }
    let base_path = if path.is_empty() {
        "base".to_string()
    } else {
        format!("base.{path}")
    };
    (base_path, true)
}

/// Does the location `source` already name the run-config key `path`
/// (`grid.sim.duration[1]` names `sim.duration`)?
fn names_key(source: &str, path: &str) -> bool {
    let strip = |s: &str| {
        let mut s = s;
        while s.ends_with(']') {
            match s.rfind('[') {
                Some(i) => s = &s[..i],
                None => break,
            }
        }
        s.to_string()
    };
    strip(source).ends_with(&strip(path))
}

/// `variant=nn, controller.fuzzy.eta=1` for messages.
fn describe_cell(spec: &ExperimentSpec, grid: &Grid, choice: &[usize]) -> String {
    let mut parts = Vec::new();
    if let Some(v) = grid::axis_value(spec, grid, choice, VARIANT_AXIS) {
        parts.push(format!("{VARIANT_AXIS}={}", super::spec::show(&v)));
    }
    for axis in spec.axes() {
        if let Some(v) = grid::axis_value(spec, grid, choice, &axis.path) {
            parts.push(format!("{}={}", axis.path, super::spec::show(&v)));
        }
    }
    parts.join(", ")
}

fn json_at(json: &serde_json::Value, path: &str) -> Option<serde_json::Value> {
    let mut node = json;
    for segment in path.split('.') {
        node = node.get(segment)?;
    }
    Some(node.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        Plan::from_text(text, "t.yaml", "t", &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn run_ids_are_stable_hex_and_follow_the_resolved_configuration() {
        let a = run_id(&RunConfig::default().resolved());
        assert_eq!(a.len(), 16);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_eq!(a, run_id(&RunConfig::default().resolved()));
        // Writing a default explicitly does not change the identity.
        let explicit = plan("base: {robot: {mass: 10.0}, controller: {nominal: {mass: 10}}}");
        assert_eq!(explicit.runs[0].id, a);
        let other = plan("base: {robot: {mass: 11.0}}");
        assert_ne!(other.runs[0].id, a);
    }

    #[test]
    fn problems_point_at_the_value_that_caused_them() {
        let writers = vec![
            Writer {
                path: String::new(),
                value: serde_yaml_ng::from_str("{sim: {dt: 0.02}}").unwrap(),
                source: "base".into(),
                is_base: true,
            },
            Writer {
                path: "controller.fuzzy".into(),
                value: serde_yaml_ng::from_str("{eta: -1}").unwrap(),
                source: "grid.controller.fuzzy[1]".into(),
                is_base: false,
            },
            Writer {
                path: "controller.fuzzy".into(),
                value: serde_yaml_ng::from_str("{}").unwrap(),
                source: "variants.on.controller.fuzzy".into(),
                is_base: false,
            },
            Writer {
                path: "disturbance.mass_change.factor".into(),
                value: serde_yaml_ng::from_str("2").unwrap(),
                source: "grid.disturbance.mass_change.factor[0]".into(),
                is_base: false,
            },
        ];
        // The variant's {} does not hold eta; the axis value does.
        assert_eq!(
            attribute("controller.fuzzy.eta", &writers),
            ("grid.controller.fuzzy[1].eta".into(), false)
        );
        // A missing key of a section an axis started is the axis's.
        assert_eq!(
            attribute("disturbance.mass_change", &writers),
            ("grid.disturbance.mass_change.factor[0]".into(), false)
        );
        assert_eq!(attribute("sim.dt", &writers), ("base.sim.dt".into(), true));
        assert_eq!(
            attribute("robot.mass", &writers),
            ("base.robot.mass".into(), true)
        );
    }

    #[test]
    fn several_type_errors_of_one_cell_are_all_found() {
        let tree = serde_yaml_ng::from_str(
            "{sim: {dt: fast, duration: long}, robot: {mass: -1}, controller: {pd: {kp: 1}}}",
        )
        .unwrap();
        let issues = check_tree(tree).unwrap_err();
        let paths: Vec<&str> = issues.iter().map(|i| i.path.as_str()).collect();
        assert_eq!(
            paths,
            ["sim.dt", "sim.duration", "controller.pd.kp", "robot.mass"]
        );
    }

    #[test]
    fn resolved_experiment_plans_the_same_runs_even_when_an_axis_changes_the_reference_kind() {
        let p = plan(
            "base: {reference: {kind: eight, size: 3}, sim: {duration: 1}}\n\
             zip:\n  - reference: [{kind: eight, size: 3}, {kind: line, speed: 0.2}]\n",
        );
        let text = p.resolved_yaml();
        let again = Plan::from_text(&text, "r.yaml", "t", &[]).unwrap();
        assert_eq!(
            again.runs.iter().map(|r| &r.id).collect::<Vec<_>>(),
            p.runs.iter().map(|r| &r.id).collect::<Vec<_>>()
        );
        assert!(
            text.contains("divergence_threshold"),
            "defaults are written out:\n{text}"
        );
    }

    #[test]
    fn changing_the_reference_kind_drops_keys_of_the_old_kind() {
        // The grid's period is written before the zip's kind: it applies to
        // the eight and is dropped (and shown as not applying) for the circle.
        let p = plan(
            "base: {reference: {kind: eight, size: 3}, sim: {duration: 1}}\n\
             grid:\n  reference.period: [20]\n\
             zip:\n  - reference.kind: [eight, circle]\n",
        );
        assert_eq!(
            p.runs[0].config.reference,
            crate::config::ReferenceConfig::Eight {
                size: 3.0,
                period: 20.0
            }
        );
        assert_eq!(
            p.runs[1].config.reference,
            crate::config::ReferenceConfig::Circle {
                speed: 0.5,
                radius: 2.0
            }
        );
        assert_eq!(p.runs[0].axes[0], Some(serde_json::json!(20.0)));
        assert_eq!(p.runs[1].axes[0], None);
    }

    #[test]
    fn set_applies_before_axes_and_variants_win() {
        let p = Plan::from_text(
            "base: {sim: {duration: 1}}\n\
             grid:\n  controller.pd.kp: [[3, 3, 3]]\n\
             variants:\n  off: {controller.pd: null}\n  on: {}\n",
            "t.yaml",
            "t",
            &["controller.pd.kp=[9, 9, 9]".into(), "sim.duration=2".into()],
        )
        .unwrap();
        assert_eq!(p.runs.len(), 2);
        assert!(p.runs[0].config.controller.pd.is_none());
        assert_eq!(p.runs[0].axes, [None]);
        assert_eq!(
            p.runs[1].config.controller.pd.as_ref().unwrap().kp,
            [3.0; 3]
        );
        assert_eq!(p.runs[1].config.sim.duration, 2.0);
    }
}
