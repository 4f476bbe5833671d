//! Runs derived from a plan for a search: a planned run's cell with a
//! candidate's values written last (after the base, the axes, the draws and
//! the variant, as if a variant had written them), resolved, checked and
//! identified exactly as planning does, so that a candidate × replicate is
//! an ordinary run with the run id `run` would give it; and the checks of
//! the `search:` section that need the planned runs.

use serde_yaml_ng::Value;

use super::cell;
use super::grid::Grid;
use super::planned::{PlannedRun, run_id_of_json};
use super::search::KeyRange;
use super::spec::ExperimentSpec;
use crate::config::{ConfigIssue, RunConfig};

/// Derives runs from a plan's cells (holds the plan's grid).
pub struct Deriver<'a> {
    spec: &'a ExperimentSpec,
    grid: Grid,
}

impl<'a> Deriver<'a> {
    /// A deriver of runs from the cells of `spec`.
    pub(crate) fn new(spec: &'a ExperimentSpec) -> Self {
        Deriver {
            spec,
            grid: Grid::of(spec),
        }
    }
}

impl Deriver<'_> {
    /// The run of plan cell `cell` (default: `base`'s first cell) with
    /// `values` written last, as a [`PlannedRun`] with `base`'s variant, axes
    /// and replicate, and that one cell. The problems of the resolved
    /// configuration when it is not a valid run.
    pub fn run(
        &self,
        base: &PlannedRun,
        cell: Option<usize>,
        values: &[(String, serde_json::Value)],
    ) -> Result<PlannedRun, Vec<ConfigIssue>> {
        let cell = cell.or(base.cells.first().copied());
        let spec = self.spec;
        let extra: Vec<(String, Value)> = values
            .iter()
            .map(|(path, v)| {
                (
                    path.clone(),
                    serde_yaml_ng::to_value(v).unwrap_or(Value::Null),
                )
            })
            .collect();
        let tree = match cell {
            Some(n) => {
                let choice = self.grid.cell(n);
                let writes = cell::writes(spec, &self.grid, &choice);
                cell::build_tree_of(
                    writes
                        .map(|w| (w.path, w.value))
                        .chain(extra.iter().map(|(p, v)| (p.as_str(), v))),
                )
            }
            // A run derived already: its configuration, then the values.
            None => {
                let mut tree = serde_yaml_ng::to_value(base.config()).unwrap_or(Value::Null);
                for (p, v) in &extra {
                    super::key_path::set_path(&mut tree, p, v);
                }
                tree
            }
        };
        let config = RunConfig::from_value(tree)?;
        let json = serde_json::to_string(&*config).unwrap_or_default();
        Ok(PlannedRun {
            index: 0,
            id: run_id_of_json(&json),
            variant: base.variant.clone(),
            axes: base.axes.clone(),
            replicate: base.replicate,
            config: Some(config),
            cells: cell.map(|n| vec![n]).unwrap_or_default(),
        })
    }
}

/// The checks of `search:` that need the runs: each key applies to some
/// variant; its bounds (and each choice) make a valid run of every variant
/// it applies to; the budget pays for one step of the method for each
/// variant's space. Paths are in the file's terms (`search.space.<key>`).
pub(super) fn check_search(spec: &ExperimentSpec, runs: &[PlannedRun]) -> Vec<ConfigIssue> {
    let Some(search) = spec.search.as_ref() else {
        return Vec::new();
    };
    let mut issues = Vec::new();
    let deriver = Deriver::new(spec);
    // The first run of each variant (or of the experiment).
    let mut firsts: Vec<&PlannedRun> = Vec::new();
    for run in runs {
        if !firsts.iter().any(|f| f.variant == run.variant) {
            firsts.push(run);
        }
    }
    let mut applied = vec![false; search.keys.len()];
    for run in &firsts {
        let json = serde_json::to_value(run.config()).unwrap_or_default();
        let space = search.space_for(&json);
        for (k, key) in search.keys.iter().enumerate() {
            let Some(param) = space.params.iter().find(|p| p.path == key.path) else {
                continue;
            };
            applied[k] = true;
            let probes: Vec<serde_json::Value> = match &key.range {
                KeyRange::Choice(options) => options.clone(),
                KeyRange::Continuous { lo, .. } => {
                    let at = |u: f64| {
                        let point = crate::search::Point {
                            unit: vec![u; lo.len()],
                            choices: Vec::new(),
                        };
                        let one = crate::search::Space {
                            params: vec![param.clone()],
                        };
                        one.values(&point).remove(0).1
                    };
                    vec![at(0.0), at(1.0)]
                }
            };
            if let (
                KeyRange::Continuous {
                    lo, lists: true, ..
                },
                Some(current),
            ) = (
                &key.range,
                json_at(&json, &key.path).and_then(|v| v.as_array().map(Vec::len)),
            ) && current != lo.len()
            {
                issues.push(ConfigIssue {
                    path: key.source.clone(),
                    message: format!(
                        "`{}` holds {current} values{}, but the bounds have {}",
                        key.path,
                        variant_words(run),
                        lo.len()
                    ),
                });
                continue;
            }
            for probe in probes {
                if let Err(found) = deriver.run(run, None, &[(key.path.clone(), probe.clone())]) {
                    for issue in found {
                        issues.push(ConfigIssue {
                            path: key.source.clone(),
                            message: format!(
                                "at {}{}: {} ({})",
                                super::hint::show(
                                    &serde_yaml_ng::to_value(&probe).unwrap_or(Value::Null)
                                ),
                                variant_words(run),
                                issue.message,
                                issue.path
                            ),
                        });
                    }
                    break;
                }
            }
        }
        let settings = crate::search::Settings {
            method: search.method,
            direction: crate::stats::Direction::LowerIsBetter,
            replicates: spec.replicates.as_ref().map_or(1, |r| r.count),
            budget: search.budget,
            seed: search.seed,
            block: search.block,
            first_test: search.first_test,
            population: search.population,
            alpha: crate::stats::ALPHA,
        };
        if space.params.is_empty() {
            continue;
        }
        let dims = space.continuous_dims() + space.choice_sizes().len();
        if dims > crate::search::sobol::MAX_DIMS {
            issues.push(ConfigIssue {
                path: "search.space".into(),
                message: format!(
                    "{dims} dimensions{} are more than the {} a search supports",
                    variant_words(run),
                    crate::search::sobol::MAX_DIMS
                ),
            });
            continue;
        }
        let (step, needed) = crate::search::smallest_step(&space, &settings);
        if search.budget < needed {
            issues.push(ConfigIssue {
                path: "search.budget".into(),
                message: format!(
                    "{} runs is smaller than one {step} ({needed} runs){}; raise it to at least {needed}",
                    search.budget,
                    variant_words(run)
                ),
            });
        }
    }
    for (key, applied) in search.keys.iter().zip(applied) {
        if !applied {
            issues.push(ConfigIssue {
                path: key.source.clone(),
                message: format!(
                    "`{}` applies to no variant: the section holding it is off (null) in every one",
                    key.path
                ),
            });
        }
    }
    issues
}

fn json_at<'a>(json: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    let mut node = json;
    for segment in path.split('.') {
        node = node.get(segment)?;
    }
    Some(node)
}

fn variant_words(run: &PlannedRun) -> String {
    match &run.variant {
        Some(v) => format!(" for variant `{}`", crate::config::printable(v, false)),
        None => String::new(),
    }
}
