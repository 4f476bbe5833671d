//! Exclusions: cells whose axes take the values an `exclude:` entry names
//! are skipped. Each entry is checked against the axes first (an unknown
//! axis, a value the axis does not have, an entry that matches no cell are
//! all problems of the file).
//!
//! Cost: each entry becomes, per dimension it names, the set of positions
//! it accepts (values compared once per position, not once per cell); its
//! cells are then enumerated directly, the product of the accepted positions
//! of the dimensions it names and every position of the others. Planning
//! costs the cells plus, per entry, its positions and the cells it matches,
//! never cells × entries (a 1,000 × 1,000 grid with 1,000 entries took more
//! than 90 s before this).

use serde_yaml_ng::Value;

use super::grid::{Dimension, Grid};
use super::hint::{did_you_mean, show};
use super::key_path::same_value;
use super::spec::{Condition, Exclusion, ExperimentSpec, VARIANT_AXIS};
use crate::config::ConfigIssue;

/// An axis and its values, as written (`variant` first when there are variants).
type AxisValues = (String, Vec<Value>);

/// A checked exclusion: for each condition, the axis and the accepted values.
struct Matcher {
    conditions: Vec<AxisValues>,
}

/// The dimension of `axis` and its value at each position of that dimension.
fn dimension_of(spec: &ExperimentSpec, grid: &Grid, axis: &str) -> Option<(usize, Vec<Value>)> {
    grid.dimensions
        .iter()
        .enumerate()
        .find_map(|(d, dimension)| match *dimension {
            Dimension::Variant if axis == VARIANT_AXIS => Some((
                d,
                spec.variants
                    .iter()
                    .map(|v| Value::String(v.name.clone()))
                    .collect(),
            )),
            Dimension::Grid(i) if spec.grid[i].path == axis => {
                Some((d, spec.grid[i].values.clone()))
            }
            Dimension::Zip(g) => spec.zip[g]
                .axes
                .iter()
                .find(|a| a.path == axis)
                .map(|a| (d, a.values.clone())),
            _ => None,
        })
}

impl Matcher {
    /// Per dimension, the positions every condition on it accepts
    /// (dimensions no condition names accept every position).
    fn accepted_positions(&self, spec: &ExperimentSpec, grid: &Grid) -> Vec<Vec<usize>> {
        let mut masks: Vec<Vec<bool>> = grid.radices.iter().map(|&r| vec![true; r]).collect();
        for (axis, accepted) in &self.conditions {
            match dimension_of(spec, grid, axis) {
                Some((d, values)) => {
                    for (slot, value) in masks[d].iter_mut().zip(&values) {
                        *slot &= accepted.iter().any(|a| same_value(a, value));
                    }
                }
                // An axis the grid does not have matches no cell.
                None => return vec![Vec::new(); grid.radices.len()],
            }
        }
        masks
            .into_iter()
            .map(|m| {
                m.iter()
                    .enumerate()
                    .filter(|(_, a)| **a)
                    .map(|(p, _)| p)
                    .collect()
            })
            .collect()
    }

    /// Mark every cell this exclusion matches in `excluded` (cell order:
    /// mixed radix, the last dimension fastest); the number of cells it matches.
    fn mark(&self, spec: &ExperimentSpec, grid: &Grid, excluded: &mut [bool]) -> usize {
        let positions = self.accepted_positions(spec, grid);
        if positions.is_empty() {
            // No dimension at all: the one cell matches an empty exclusion.
            if let Some(flag) = excluded.first_mut() {
                *flag = true;
                return 1;
            }
            return 0;
        }
        if positions.iter().any(Vec::is_empty) {
            return 0;
        }
        let mut strides = vec![1usize; grid.radices.len()];
        for d in (0..grid.radices.len().saturating_sub(1)).rev() {
            strides[d] = strides[d + 1] * grid.radices[d + 1];
        }
        // An odometer over the accepted positions of every dimension.
        let mut at = vec![0usize; positions.len()];
        let mut count = 0;
        loop {
            let n: usize = at
                .iter()
                .zip(&positions)
                .zip(&strides)
                .map(|((&i, p), s)| p[i] * s)
                .sum();
            if let Some(flag) = excluded.get_mut(n) {
                *flag = true;
                count += 1;
            }
            let mut d = positions.len();
            loop {
                if d == 0 {
                    return count;
                }
                d -= 1;
                at[d] += 1;
                if at[d] < positions[d].len() {
                    break;
                }
                at[d] = 0;
            }
        }
    }
}

/// Which cells are excluded (one flag per cell), and the problems of the
/// `exclude:` section: unknown axes (with did-you-mean), values that are
/// not values of their axis, and exclusions that match no cell.
pub(crate) fn excluded_cells(
    spec: &ExperimentSpec,
    grid: &Grid,
    cells: usize,
) -> (Vec<bool>, Vec<ConfigIssue>) {
    let mut issues = Vec::new();
    let axes = axis_values(spec);
    let matchers: Vec<Option<Matcher>> = spec
        .exclude
        .iter()
        .map(|exclusion| matcher(spec, exclusion, &axes, &mut issues))
        .collect();
    let mut excluded = vec![false; cells];
    let matched: Vec<usize> = matchers
        .iter()
        .map(|m| m.as_ref().map_or(0, |m| m.mark(spec, grid, &mut excluded)))
        .collect();
    for ((exclusion, matcher), matched) in spec.exclude.iter().zip(&matchers).zip(matched) {
        if matcher.is_some() && matched == 0 {
            issues.push(ConfigIssue {
                path: exclusion.source.clone(),
                message: "matches no cell of the grid: this combination never occurs \
                          (axes of one zip group pair their values by position)"
                    .into(),
            });
        }
    }
    (excluded, issues)
}

/// Every axis with its values: `variant` (when there are variants), then
/// the grid and zip axes.
fn axis_values(spec: &ExperimentSpec) -> Vec<AxisValues> {
    let mut axes = Vec::new();
    if !spec.variants.is_empty() {
        axes.push((
            VARIANT_AXIS.to_string(),
            spec.variants
                .iter()
                .map(|v| Value::String(v.name.clone()))
                .collect(),
        ));
    }
    for axis in spec.axes() {
        axes.push((axis.path.clone(), axis.values.clone()));
    }
    axes
}

/// The matcher of one exclusion, or None when one of its conditions cannot
/// be used (its problems go to `issues`; a condition on an axis the spec
/// check already refused is left out silently).
fn matcher(
    spec: &ExperimentSpec,
    exclusion: &Exclusion,
    axes: &[AxisValues],
    issues: &mut Vec<ConfigIssue>,
) -> Option<Matcher> {
    let mut conditions = Vec::new();
    let mut usable = true;
    for condition in &exclusion.conditions {
        if spec.refused_axes.contains(&condition.axis) {
            usable = false;
            continue;
        }
        match accepted_values(condition, axes) {
            Ok(accepted) => conditions.push((condition.axis.clone(), accepted)),
            Err(found) => {
                issues.extend(found);
                usable = false;
            }
        }
    }
    usable.then_some(Matcher { conditions })
}

/// The values a condition accepts: the one value written, or each value of
/// a list written (unless the list is itself a value of the axis, as for an
/// axis over `controller.pd.kp`). Errs with a problem for an unknown axis,
/// and one for each value that is not a value of the axis.
fn accepted_values(
    condition: &Condition,
    axes: &[AxisValues],
) -> Result<Vec<Value>, Vec<ConfigIssue>> {
    let Some((_, values)) = axes.iter().find(|(name, _)| *name == condition.axis) else {
        let names: Vec<&str> = axes.iter().map(|(n, _)| n.as_str()).collect();
        return Err(vec![ConfigIssue {
            path: condition.source.clone(),
            message: format!(
                "`{}` is not an axis{}; the axes are: {}",
                condition.axis,
                did_you_mean(&condition.axis, names.iter().copied()),
                if names.is_empty() {
                    "(none)".to_string()
                } else {
                    names.join(", ")
                }
            ),
        }]);
    };
    let is_one_value = values.iter().any(|v| same_value(v, &condition.value));
    let (accepted, listed) = match &condition.value {
        Value::Sequence(list) if !is_one_value => (list.clone(), true),
        single => (vec![single.clone()], false),
    };
    let problems: Vec<ConfigIssue> = accepted
        .iter()
        .enumerate()
        .filter(|(_, value)| !values.iter().any(|v| same_value(v, value)))
        .map(|(i, value)| ConfigIssue {
            path: if listed {
                format!("{}[{i}]", condition.source)
            } else {
                condition.source.clone()
            },
            message: format!(
                "{} is not a value of the axis `{}`; its values are {}",
                show(value),
                condition.axis,
                values.iter().map(show).collect::<Vec<_>>().join(", ")
            ),
        })
        .collect();
    if problems.is_empty() {
        Ok(accepted)
    } else {
        Err(problems)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The experiment of `text` (a grid and exclusions) around the default base.
    fn spec(text: &str) -> ExperimentSpec {
        let text = format!("base: {{}}\n{text}");
        let (spec, issues) = ExperimentSpec::parse(&text, "t.yaml", "t", &[]).unwrap();
        assert!(issues.is_empty(), "{issues:?}");
        spec
    }

    fn exclude(text: &str) -> (Vec<bool>, Vec<ConfigIssue>) {
        let spec = spec(text);
        let grid = Grid::of(&spec);
        excluded_cells(&spec, &grid, grid.cell_count().unwrap())
    }

    /// The cells a brute-force check of every cell against every condition
    /// excludes (the independent value: the axis's value in each cell).
    fn brute_force(spec: &ExperimentSpec) -> Vec<bool> {
        let grid = Grid::of(spec);
        let axes = axis_values(spec);
        let mut issues = Vec::new();
        let matchers: Vec<Matcher> = spec
            .exclude
            .iter()
            .filter_map(|e| matcher(spec, e, &axes, &mut issues))
            .collect();
        (0..grid.cell_count().unwrap())
            .map(|n| {
                let choice = grid.cell(n);
                matchers.iter().any(|m| {
                    m.conditions.iter().all(|(axis, accepted)| {
                        super::super::grid::axis_value(spec, &grid, &choice, axis)
                            .is_some_and(|v| accepted.iter().any(|a| same_value(a, &v)))
                    })
                })
            })
            .collect()
    }

    #[test]
    fn direct_enumeration_excludes_what_checking_every_cell_excludes() {
        let s = spec(
            "grid:\n  robot.mass: [9, 10, 11, 12]\n  controller.pd.kp: [[1, 1, 1], [2, 2, 2], [3, 3, 3]]\n\
             zip:\n  - {sim.duration: [1, 2, 3], sim.dt: [0.01, 0.02, 0.01]}\n\
             variants: {a: {}, b: {controller.pd: null}}\n\
             exclude:\n  - {robot.mass: [9, 12], sim.dt: 0.01}\n  - {variant: b, controller.pd.kp: [3, 3, 3]}\n  \
             - {robot.mass: 10, variant: [a, b], sim.duration: 2}\n  - {sim.duration: 3}\n",
        );
        let grid = Grid::of(&s);
        let (flags, issues) = excluded_cells(&s, &grid, grid.cell_count().unwrap());
        assert!(issues.is_empty(), "{issues:?}");
        assert_eq!(flags, brute_force(&s));
        assert!(flags.iter().filter(|f| **f).count() > 10);
    }

    #[test]
    fn a_list_means_any_of_its_values_unless_it_is_a_value_itself() {
        // Cells: (mass, kp) = (10, 1s), (10, 2s), (12, 1s), (12, 2s).
        let (flags, issues) = exclude(
            "grid:\n  robot.mass: [10, 12]\n  controller.pd.kp: [[1, 1, 1], [2, 2, 2]]\n\
             exclude:\n  - {robot.mass: [10, 12], controller.pd.kp: [2, 2, 2]}\n",
        );
        assert!(issues.is_empty(), "{issues:?}");
        assert_eq!(flags, [false, true, false, true]);
    }

    #[test]
    fn unknown_axes_foreign_values_and_empty_matches_are_problems() {
        let (flags, issues) = exclude(
            "grid:\n  robot.mass: [10, 12]\n\
             exclude:\n  - {robot.mas: 10}\n  - {robot.mass: [10, 11]}\n  - {robot.mass: 12}\n",
        );
        assert_eq!(flags, [false, true], "only the usable exclusion applies");
        let found: Vec<(&str, &str)> = issues
            .iter()
            .map(|i| (i.path.as_str(), i.message.as_str()))
            .collect();
        assert_eq!(
            found,
            [
                (
                    "exclude[0].robot.mas",
                    "`robot.mas` is not an axis (did you mean `robot.mass`?); the axes are: robot.mass"
                ),
                (
                    "exclude[1].robot.mass[1]",
                    "11 is not a value of the axis `robot.mass`; its values are 10, 12"
                ),
            ]
        );
        let (_, issues) = exclude(
            "zip:\n  - {robot.mass: [10, 12], sim.duration: [1, 2]}\n\
             exclude:\n  - {robot.mass: 10, sim.duration: 2}\n",
        );
        assert_eq!(issues.len(), 1);
        assert_eq!(issues[0].path, "exclude[0]");
        assert!(issues[0].message.starts_with("matches no cell"));
    }
}
