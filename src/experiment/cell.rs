//! One cell of the grid as a value tree: the writers that put values into
//! it (base, `--set`, grid axes, zip axes, the variant, in that order), and
//! the tree they build, which is then checked as a run configuration.
//!
//! The order makes a variant's value win: a variant's
//! `controller.fuzzy: null` switches the fuzzy term off whatever an η axis
//! says, and runs that differ only in such a switched-off value are one run.

use serde_yaml_ng::{Mapping, Value};

use super::grid::{Dimension, Grid, axis_value};
use super::hint::show;
use super::key_path::{get_path, get_path_mut, set_path};
use super::schema::Schema;
use super::spec::{Axis, ExperimentSpec, VARIANT_AXIS};

/// Something that wrote a value into a cell's tree, in application order.
#[derive(Debug, Clone)]
pub(crate) struct Writer {
    /// Key path written ("" for the base).
    pub(crate) path: String,
    /// The value written.
    pub(crate) value: Value,
    /// Where it stands in the experiment file (`grid.a.b[1]`, `variants.v.a.b`, `base`).
    pub(crate) source: String,
    /// True for the base (and `--set`), whose problems are reported with the cell.
    pub(crate) is_base: bool,
}

/// One write of a cell, borrowed from the experiment: what [`writes`] lists
/// for [`build_tree_of`], and what [`Write::to_writer`] clones into a
/// [`Writer`] for a cell with a problem.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Write<'a> {
    /// Key path written ("" for the base).
    pub(crate) path: &'a str,
    /// The value written.
    pub(crate) value: &'a Value,
    /// Where it stands in the experiment file, without an axis value's index.
    source: &'a str,
    /// Which of an axis's values (`source[index]`); None for the rest.
    index: Option<usize>,
    /// True for the base and `--set`.
    is_base: bool,
}

impl Write<'_> {
    /// The write as an owned [`Writer`], its source in full.
    fn to_writer(self) -> Writer {
        Writer {
            path: self.path.to_string(),
            value: self.value.clone(),
            source: match self.index {
                Some(at) => format!("{}[{at}]", self.source),
                None => self.source.to_string(),
            },
            is_base: self.is_base,
        }
    }
}

/// The writes of the base as written: the base, then each `--set`.
fn base_writes(spec: &ExperimentSpec) -> impl Iterator<Item = Write<'_>> {
    let base = Write {
        path: "",
        value: &spec.base,
        source: "base",
        index: None,
        is_base: true,
    };
    std::iter::once(base).chain(spec.sets.iter().map(|s| Write {
        path: &s.path,
        value: &s.value,
        source: &s.source,
        index: None,
        is_base: true,
    }))
}

/// The writes of a cell, in their order: base, `--set`, grid axes, zip
/// axes, the variant.
pub(crate) fn writes<'a>(
    spec: &'a ExperimentSpec,
    grid: &'a Grid,
    choice: &'a [usize],
) -> impl Iterator<Item = Write<'a>> {
    let axes = grid
        .dimensions
        .iter()
        .zip(choice)
        .flat_map(move |(dimension, &at)| {
            let axes = match *dimension {
                Dimension::Grid(i) => std::slice::from_ref(&spec.grid[i]),
                Dimension::Zip(g) => spec.zip[g].axes.as_slice(),
                Dimension::Variant => &[],
            };
            axes.iter().map(move |a: &'a Axis| Write {
                path: &a.path,
                value: &a.values[at],
                source: &a.source,
                index: Some(at),
                is_base: false,
            })
        });
    // The variant's overrides come last, whatever its dimension's place.
    let variant = grid
        .dimensions
        .iter()
        .zip(choice)
        .filter(|(d, _)| **d == Dimension::Variant)
        .flat_map(move |(_, &at)| {
            spec.variants[at].overrides.iter().map(|o| Write {
                path: &o.path,
                value: &o.value,
                source: &o.source,
                index: None,
                is_base: false,
            })
        });
    base_writes(spec).chain(axes).chain(variant)
}

/// The writers of a cell ([`writes`], owned, with their sources).
pub(crate) fn writers(spec: &ExperimentSpec, grid: &Grid, choice: &[usize]) -> Vec<Writer> {
    writes(spec, grid, choice).map(Write::to_writer).collect()
}

/// The writers of the base as written: the base, then each `--set`.
pub(crate) fn base_writers(spec: &ExperimentSpec) -> Vec<Writer> {
    base_writes(spec).map(Write::to_writer).collect()
}

/// Apply writers in order to an empty tree.
///
/// `reference` is a tagged section: a writer that changes `reference.kind`
/// drops the keys written before it that the new kind does not accept
/// (switching an eight with `size: 3` to a line drops `size`), while keys
/// written with or after the new kind are kept and checked.
pub(crate) fn build_tree(writers: &[Writer]) -> Value {
    build_tree_of(writers.iter().map(|w| (w.path.as_str(), &w.value)))
}

/// [`build_tree`] over (key path, value) pairs.
pub(crate) fn build_tree_of<'a>(writes: impl Iterator<Item = (&'a str, &'a Value)>) -> Value {
    let mut tree = Value::Mapping(Mapping::new());
    for (path, value) in writes {
        let before = get_path(&tree, "reference.kind").cloned();
        let previous_keys: Vec<Value> = get_path(&tree, "reference")
            .and_then(Value::as_mapping)
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        set_path(&mut tree, path, value);
        if get_path(&tree, "reference.kind") != before.as_ref() {
            drop_keys_of_the_old_kind(&mut tree, path, value, &previous_keys);
        }
    }
    tree
}

/// After the write of `value` at `path` changed `reference.kind`: remove the
/// keys of `previous_keys` that the new kind does not accept, unless that
/// write wrote them itself.
fn drop_keys_of_the_old_kind(tree: &mut Value, path: &str, value: &Value, previous_keys: &[Value]) {
    let written = get_path(value, "reference").or(match path {
        "reference" => Some(value),
        _ => None,
    });
    let accepted = get_path(tree, "reference.kind")
        .and_then(Value::as_str)
        .and_then(Schema::reference_keys);
    if let (Some(accepted), Some(Value::Mapping(reference))) =
        (accepted, get_path_mut(tree, "reference"))
    {
        for key in previous_keys {
            let name = key.as_str().unwrap_or_default();
            let rewritten = written
                .and_then(Value::as_mapping)
                .is_some_and(|m| m.contains_key(key));
            if !rewritten && !accepted.iter().any(|a| a == name) {
                reference.remove(key);
            }
        }
    }
}

/// `variant=nn, controller.fuzzy.eta=1` for messages.
pub(crate) fn describe_cell(spec: &ExperimentSpec, grid: &Grid, choice: &[usize]) -> String {
    let mut parts = Vec::new();
    if let Some(v) = axis_value(spec, grid, choice, VARIANT_AXIS) {
        parts.push(format!("{VARIANT_AXIS}={}", show(&v)));
    }
    for axis in spec.axes() {
        if let Some(v) = axis_value(spec, grid, choice, &axis.path) {
            parts.push(format!("{}={}", axis.path, show(&v)));
        }
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(s: &str) -> Value {
        serde_yaml_ng::from_str(s).unwrap()
    }

    fn writer(path: &str, value: &str) -> Writer {
        Writer {
            path: path.into(),
            value: yaml(value),
            source: format!("test.{path}"),
            is_base: path.is_empty(),
        }
    }

    #[test]
    fn borrowed_writes_build_the_tree_of_the_writers_in_every_cell() {
        let text = "base: {sim: {duration: 1}, reference: {kind: eight, size: 3}}\n\
            grid: {robot.mass: [10.0, 12.0], reference: [{kind: line}, {kind: eight}]}\n\
            zip: [{controller.pd.kp: [[1, 1, 1], [2, 2, 2]], controller.pd.kd: [[3, 3, 3], [4, 4, 4]]}]\n\
            variants: {a: {controller.fuzzy: null}, b: {controller.pd.kp: [9, 9, 9]}}\n\
            replicates: {count: 2, seed: 1, draw: {controller.nn.seed: seed}}\n";
        let sets = ["sim.dt=0.01".to_string()];
        let (spec, issues) =
            crate::experiment::spec::ExperimentSpec::parse(text, "t.yaml", "t", &sets).unwrap();
        assert!(issues.is_empty(), "{issues:?}");
        let grid = Grid::of(&spec);
        let cells = grid.cell_count().unwrap();
        assert_eq!(cells, 2 * 2 * 2 * 2 * 2);
        for n in 0..cells {
            let choice = grid.cell(n);
            let listed = writers(&spec, &grid, &choice);
            let borrowed: Vec<(&str, &Value)> = writes(&spec, &grid, &choice)
                .map(|w| (w.path, w.value))
                .collect();
            let expected: Vec<(&str, &Value)> =
                listed.iter().map(|w| (w.path.as_str(), &w.value)).collect();
            assert_eq!(borrowed, expected, "cell {n}");
            assert_eq!(
                build_tree_of(borrowed.into_iter()),
                build_tree(&listed),
                "cell {n}"
            );
        }
    }

    #[test]
    fn later_writers_win_and_mappings_merge() {
        let tree = build_tree(&[
            writer("", "{controller: {pd: {kp: [1, 1, 1]}}}"),
            writer("controller.pd.kd", "[2, 2, 2]"),
            writer("controller.pd", "null"),
            writer("controller.fuzzy.eta", "5"),
        ]);
        assert_eq!(tree, yaml("{controller: {pd: null, fuzzy: {eta: 5}}}"));
    }

    #[test]
    fn a_new_reference_kind_drops_only_the_old_kinds_keys_written_before_it() {
        let tree = build_tree(&[
            writer("", "{reference: {kind: eight, size: 3, period: 20}}"),
            writer("reference", "{kind: sine, period: 7}"),
        ]);
        // `size` is not a sine key and was written before: dropped. `period`
        // is not one either, but the writer that switched the kind wrote
        // it, so it stays (and the check of the run refuses it).
        assert_eq!(tree, yaml("{reference: {kind: sine, period: 7}}"));
        let tree = build_tree(&[
            writer("", "{reference: {kind: circle, speed: 0.2, radius: 3}}"),
            writer("reference.kind", "line"),
        ]);
        assert_eq!(tree, yaml("{reference: {kind: line, speed: 0.2}}"));
    }
}
