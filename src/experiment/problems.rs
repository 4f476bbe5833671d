//! Problems found in the cells of the grid, reported as problems of the
//! experiment file: each attributed to the value that caused it (the axis
//! value, the variant's override, or the base), reported once however many
//! cells share it, in file order, at most [`MAX_PROBLEMS`] of them.

use std::collections::HashSet;

use super::cell::{Writer, describe_cell};
use super::grid::Grid;
use super::key_path::{get_path, is_inside};
use super::spec::ExperimentSpec;
use crate::config::{ConfigError, ConfigIssue, Problem};

/// At most this many problems are listed (the rest are counted).
pub(crate) const MAX_PROBLEMS: usize = 50;

/// A problem of one cell's run configuration, located in the file.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CellProblem {
    /// Where the value that caused it stands in the experiment file.
    pub(crate) source: String,
    /// The problem, with its run-configuration key path.
    pub(crate) issue: ConfigIssue,
    /// The cell (`variant=nn, robot.mass=12`), when the problem is the
    /// base's and the grid has several cells: the base is valid alone, but
    /// not with this cell's values.
    pub(crate) cell: Option<String>,
}

/// Locate the problems of the cell at `choice`, whose tree `writers` built.
pub(crate) fn locate(
    found: Vec<ConfigIssue>,
    writers: &[Writer],
    spec: &ExperimentSpec,
    grid: &Grid,
    choice: &[usize],
    several_cells: bool,
) -> Vec<CellProblem> {
    found
        .into_iter()
        .map(|issue| {
            let (source, from_base) = attribute(&issue.path, writers);
            let cell = (from_base && several_cells).then(|| describe_cell(spec, grid, choice));
            CellProblem {
                source,
                issue,
                cell,
            }
        })
        .collect()
}

/// Locate the problems of the base as written (with `--set`), which must
/// be a valid run configuration on its own, whatever the cells override.
pub(crate) fn locate_base(found: Vec<ConfigIssue>, writers: &[Writer]) -> Vec<CellProblem> {
    found
        .into_iter()
        .map(|issue| CellProblem {
            source: attribute(&issue.path, writers).0,
            issue,
            cell: None,
        })
        .collect()
}

/// The problems of an experiment file: the spec's own, then those of the
/// cells, each once.
pub(crate) struct FileProblems {
    issues: Vec<ConfigIssue>,
    /// Locations the spec check already refused: serde does not report
    /// them a second time (an unknown key, a scalar where a list is needed).
    refused: HashSet<String>,
    /// (location, message) pairs already reported by another cell.
    seen: HashSet<(String, String)>,
}

impl FileProblems {
    /// Start from the problems the spec check found.
    pub(crate) fn new(issues: Vec<ConfigIssue>) -> Self {
        let refused = issues.iter().map(|i| i.path.clone()).collect();
        Self {
            issues,
            refused,
            seen: HashSet::new(),
        }
    }

    /// Add the problems of one cell, skipping those already known.
    pub(crate) fn add_cell(&mut self, found: Vec<CellProblem>) {
        for CellProblem {
            source,
            issue,
            cell,
        } in found
        {
            if self.refused.contains(&source)
                || !self.seen.insert((source.clone(), issue.message.clone()))
            {
                continue;
            }
            let mut message = if names_key(&source, &issue.path) {
                issue.message
            } else {
                format!("`{}`: {}", issue.path, issue.message)
            };
            if let Some(cell) = cell {
                message.push_str(&format!(" (in the cell {cell})"));
            }
            self.issues.push(ConfigIssue {
                path: source,
                message,
            });
        }
    }

    /// Nothing was found.
    pub(crate) fn is_empty(&self) -> bool {
        self.issues.is_empty()
    }

    /// The problems as one located error: in file order (problems without a
    /// line, such as `--set` or the whole grid, first), at most
    /// [`MAX_PROBLEMS`] and a line counting the rest.
    pub(crate) fn into_error(self, spec: &ExperimentSpec) -> ConfigError {
        let mut error = spec.error(self.issues);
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
        error
    }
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
            let holds = rest_key_path.is_empty() || get_path(&w.value, rest_key_path).is_some();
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn a_location_that_names_the_key_is_not_followed_by_it_again() {
        assert!(names_key("grid.sim.duration[1]", "sim.duration"));
        assert!(names_key("base.controller.pd.kp[0]", "controller.pd.kp[0]"));
        assert!(!names_key(
            "grid.controller.fuzzy[1]",
            "controller.fuzzy.eta"
        ));
    }

    #[test]
    fn each_problem_is_reported_once_and_not_where_the_spec_check_refused_it() {
        let issue = |path: &str, message: &str| ConfigIssue {
            path: path.into(),
            message: message.into(),
        };
        let problem = |source: &str, path: &str, cell: Option<&str>| CellProblem {
            source: source.into(),
            issue: issue(path, "must be > 0 (got -3)"),
            cell: cell.map(String::from),
        };
        let mut problems = FileProblems::new(vec![issue("grid.robot.mass[0]", "refused")]);
        problems.add_cell(vec![
            problem("grid.sim.duration[2]", "sim.duration", None),
            problem("grid.robot.mass[0]", "robot.mass", None),
        ]);
        problems.add_cell(vec![
            problem("grid.sim.duration[2]", "sim.duration", None),
            problem(
                "base.robot.inertia",
                "robot.inertia",
                Some("robot.offset=1.0"),
            ),
            problem("grid.controller.fuzzy[0]", "controller.fuzzy.eta", None),
        ]);
        let found: Vec<(String, String)> = problems
            .issues
            .into_iter()
            .map(|i| (i.path, i.message))
            .collect();
        let expected = [
            ("grid.robot.mass[0]", "refused"),
            ("grid.sim.duration[2]", "must be > 0 (got -3)"),
            (
                "base.robot.inertia",
                "must be > 0 (got -3) (in the cell robot.offset=1.0)",
            ),
            (
                "grid.controller.fuzzy[0]",
                "`controller.fuzzy.eta`: must be > 0 (got -3)",
            ),
        ];
        assert_eq!(found, expected.map(|(p, m)| (p.to_string(), m.to_string())));
    }
}
