//! Expansion of an experiment into cells: a mixed-radix product of its
//! dimensions, exclusions, and the value trees each cell's run is read from.
//!
//! Dimensions, slowest first: `variant` (when there are variants), then each
//! grid axis in written order, then each zip group in written order. The
//! last dimension varies fastest, like nested loops written in that order.
//! Overrides are applied to the base in the order base → `--set` → grid
//! axes → zip axes → the variant, so a variant's value wins: a variant's
//! `controller.fuzzy: null` switches the fuzzy term off whatever an η axis
//! says, and runs that differ only in such a switched-off value are one run.

use serde_yaml_ng::{Mapping, Value};

use super::schema::Schema;
use super::spec::{Axis, ExperimentSpec, VARIANT_AXIS, did_you_mean, show};
use crate::config::ConfigIssue;

/// Largest number of cells an experiment may expand to (a guard against a
/// typo that would plan billions of runs).
pub const MAX_CELLS: usize = 1_000_000;

/// One dimension of the product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// The named variants.
    Variant,
    /// A grid axis (index into `spec.grid`).
    Grid(usize),
    /// A zip group (index into `spec.zip`).
    Zip(usize),
}

/// The product of an experiment's dimensions.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Dimensions, slowest first.
    pub dimensions: Vec<Dimension>,
    /// Number of positions of each dimension.
    pub radices: Vec<usize>,
}

impl Grid {
    /// The dimensions of a spec, in expansion order.
    pub fn of(spec: &ExperimentSpec) -> Self {
        let mut dimensions = Vec::new();
        let mut radices = Vec::new();
        if !spec.variants.is_empty() {
            dimensions.push(Dimension::Variant);
            radices.push(spec.variants.len());
        }
        for (i, axis) in spec.grid.iter().enumerate() {
            dimensions.push(Dimension::Grid(i));
            radices.push(axis.values.len());
        }
        for (i, group) in spec.zip.iter().enumerate() {
            dimensions.push(Dimension::Zip(i));
            radices.push(group.len());
        }
        Self {
            dimensions,
            radices,
        }
    }

    /// Number of cells (1 for an experiment without axes), None on overflow.
    pub fn cell_count(&self) -> Option<usize> {
        self.radices
            .iter()
            .try_fold(1usize, |n, r| n.checked_mul(*r))
    }

    /// The position in each dimension of cell `n` (mixed radix, last fastest).
    pub fn cell(&self, mut n: usize) -> Vec<usize> {
        let mut choice = vec![0; self.radices.len()];
        for (slot, radix) in choice.iter_mut().zip(&self.radices).rev() {
            *slot = n % radix;
            n /= radix;
        }
        choice
    }
}

/// The value the axis named `axis` takes in a cell, as written.
pub fn axis_value(
    spec: &ExperimentSpec,
    grid: &Grid,
    choice: &[usize],
    axis: &str,
) -> Option<Value> {
    for (dimension, &at) in grid.dimensions.iter().zip(choice) {
        match *dimension {
            Dimension::Variant if axis == VARIANT_AXIS => {
                return Some(Value::String(spec.variants[at].name.clone()));
            }
            Dimension::Grid(i) if spec.grid[i].path == axis => {
                return Some(spec.grid[i].values[at].clone());
            }
            Dimension::Zip(g) => {
                if let Some(a) = spec.zip[g].axes.iter().find(|a| a.path == axis) {
                    return Some(a.values[at].clone());
                }
            }
            _ => {}
        }
    }
    None
}

/// Something that wrote a value into a cell's tree, in application order.
#[derive(Debug, Clone)]
pub struct Writer {
    /// Key path written ("" for the base).
    pub path: String,
    /// The value written.
    pub value: Value,
    /// Where it stands in the experiment file (`grid.a.b[1]`, `variants.v.a.b`, `base`).
    pub source: String,
    /// True for the base (and `--set`), whose problems are reported with the cell.
    pub is_base: bool,
}

/// The writers of a cell: base, `--set`, grid axes, zip axes, the variant.
pub fn writers(spec: &ExperimentSpec, grid: &Grid, choice: &[usize]) -> Vec<Writer> {
    let mut out = vec![Writer {
        path: String::new(),
        value: spec.base.clone(),
        source: "base".into(),
        is_base: true,
    }];
    for set in &spec.sets {
        out.push(Writer {
            path: set.path.clone(),
            value: set.value.clone(),
            source: set.source.clone(),
            is_base: true,
        });
    }
    let axis_writer = |axis: &Axis, at: usize| Writer {
        path: axis.path.clone(),
        value: axis.values[at].clone(),
        source: format!("{}[{at}]", axis.source),
        is_base: false,
    };
    let mut variant = None;
    for (dimension, &at) in grid.dimensions.iter().zip(choice) {
        match *dimension {
            Dimension::Variant => variant = Some(at),
            Dimension::Grid(i) => out.push(axis_writer(&spec.grid[i], at)),
            Dimension::Zip(g) => out.extend(spec.zip[g].axes.iter().map(|a| axis_writer(a, at))),
        }
    }
    if let Some(v) = variant {
        for o in &spec.variants[v].overrides {
            out.push(Writer {
                path: o.path.clone(),
                value: o.value.clone(),
                source: o.source.clone(),
                is_base: false,
            });
        }
    }
    out
}

/// Apply writers in order to an empty tree.
///
/// `reference` is a tagged section: a writer that changes `reference.kind`
/// drops the keys written before it that the new kind does not accept
/// (switching an eight with `size: 3` to a line drops `size`), while keys
/// written with or after the new kind are kept and checked.
pub fn build_tree(writers: &[Writer]) -> Value {
    let mut tree = Value::Mapping(Mapping::new());
    for w in writers {
        let before = get_path(&tree, "reference.kind").cloned();
        let previous_keys: Vec<Value> = get_path(&tree, "reference")
            .and_then(Value::as_mapping)
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        set_path(&mut tree, &w.path, &w.value);
        let after = get_path(&tree, "reference.kind").cloned();
        if before != after {
            let written = get_path(&w.value, "reference").or(match w.path.as_str() {
                "reference" => Some(&w.value),
                _ => None,
            });
            let accepted = after
                .as_ref()
                .and_then(Value::as_str)
                .and_then(Schema::reference_keys);
            if let (Some(accepted), Some(Value::Mapping(reference))) =
                (accepted, get_path_mut(&mut tree, "reference"))
            {
                for key in previous_keys {
                    let name = key.as_str().unwrap_or_default();
                    let rewritten = written
                        .and_then(Value::as_mapping)
                        .is_some_and(|m| m.contains_key(&key));
                    if !rewritten && !accepted.iter().any(|a| a == name) {
                        reference.remove(&key);
                    }
                }
            }
        }
    }
    tree
}

fn get_path_mut<'a>(tree: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    let mut node = tree;
    for segment in path.split('.') {
        node = node.as_mapping_mut()?.get_mut(segment)?;
    }
    Some(node)
}

/// Write `value` at the dotted `path`: intermediate sections are created
/// (replacing a null), a mapping is merged into a mapping already there,
/// anything else replaces what is there.
pub fn set_path(tree: &mut Value, path: &str, value: &Value) {
    let mut node = tree;
    if !path.is_empty() {
        for segment in path.split('.') {
            if !matches!(node, Value::Mapping(_)) {
                *node = Value::Mapping(Mapping::new());
            }
            let Value::Mapping(m) = node else { return };
            let key = Value::String(segment.to_string());
            if !m.contains_key(&key) {
                m.insert(key.clone(), Value::Null);
            }
            let Some(child) = m.get_mut(&key) else { return };
            node = child;
        }
    }
    merge(node, value);
}

fn merge(target: &mut Value, value: &Value) {
    match (target, value) {
        (Value::Mapping(t), Value::Mapping(v)) => {
            for (k, child) in v {
                match t.get_mut(k) {
                    Some(existing) => merge(existing, child),
                    None => {
                        t.insert(k.clone(), child.clone());
                    }
                }
            }
        }
        (target, value) => *target = value.clone(),
    }
}

/// The value at a dotted path, if present.
pub fn get_path<'a>(tree: &'a Value, path: &str) -> Option<&'a Value> {
    if path.is_empty() {
        return Some(tree);
    }
    let mut node = tree;
    for segment in path.split('.') {
        node = node.as_mapping()?.get(segment)?;
    }
    Some(node)
}

/// Remove the node at a serde path such as `a.b[2].c`; false when absent.
pub fn remove_path(tree: &mut Value, path: &str) -> bool {
    let mut segments: Vec<Segment> = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            segments.push(Segment::Key(key.to_string()));
        }
        while let Some(end) = rest.find(']') {
            match rest[1..end].parse() {
                Ok(i) => segments.push(Segment::Index(i)),
                Err(_) => return false,
            }
            rest = &rest[end + 1..];
        }
    }
    let Some((last, parents)) = segments.split_last() else {
        return false;
    };
    let mut node = tree;
    for s in parents {
        let next = match (s, node) {
            (Segment::Key(k), Value::Mapping(m)) => m.get_mut(k.as_str()),
            (Segment::Index(i), Value::Sequence(v)) => v.get_mut(*i),
            _ => None,
        };
        match next {
            Some(n) => node = n,
            None => return false,
        }
    }
    match (last, node) {
        (Segment::Key(k), Value::Mapping(m)) => m.remove(k.as_str()).is_some(),
        (Segment::Index(i), Value::Sequence(v)) if *i < v.len() => {
            v.remove(*i);
            true
        }
        _ => false,
    }
}

enum Segment {
    Key(String),
    Index(usize),
}

/// Does `tree` hold everything `value` says (a mapping: each of its keys,
/// recursively; anything else: an equal value)?
pub fn contains(tree: Option<&Value>, value: &Value) -> bool {
    match (tree, value) {
        (Some(Value::Mapping(t)), Value::Mapping(v)) => {
            v.iter().all(|(k, child)| contains(t.get(k), child))
        }
        (Some(t), v) => same_value(t, v),
        (None, _) => false,
    }
}

/// Equality of YAML values that treats 1 and 1.0 as the same number.
pub fn same_value(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Sequence(x), Value::Sequence(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same_value(a, b))
        }
        (Value::Mapping(x), Value::Mapping(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_value(v, w)))
        }
        (Value::Tagged(x), Value::Tagged(y)) => x.tag == y.tag && same_value(&x.value, &y.value),
        _ => a == b,
    }
}

/// A resolved exclusion: for each condition, the axis and the accepted values.
struct Matcher {
    conditions: Vec<(String, Vec<Value>)>,
}

/// Which cells are excluded (one flag per cell), and the problems of the
/// `exclude:` section: unknown axes (with did-you-mean), values that are
/// not values of their axis, and exclusions that match no cell.
pub fn excluded_cells(
    spec: &ExperimentSpec,
    grid: &Grid,
    cells: usize,
) -> (Vec<bool>, Vec<ConfigIssue>) {
    let mut issues = Vec::new();
    let mut axis_values: Vec<(String, Vec<Value>)> = Vec::new();
    if !spec.variants.is_empty() {
        axis_values.push((
            VARIANT_AXIS.to_string(),
            spec.variants
                .iter()
                .map(|v| Value::String(v.name.clone()))
                .collect(),
        ));
    }
    for axis in spec.axes() {
        axis_values.push((axis.path.clone(), axis.values.clone()));
    }
    let mut matchers = Vec::new();
    for exclusion in &spec.exclude {
        let mut matcher = Matcher {
            conditions: Vec::new(),
        };
        let mut usable = true;
        for condition in &exclusion.conditions {
            if spec.refused_axes.contains(&condition.axis) {
                usable = false;
                continue;
            }
            let Some((_, values)) = axis_values.iter().find(|(name, _)| *name == condition.axis)
            else {
                let names: Vec<&str> = axis_values.iter().map(|(n, _)| n.as_str()).collect();
                let hint = did_you_mean(&condition.axis, names.iter().copied());
                issues.push(ConfigIssue {
                    path: condition.source.clone(),
                    message: format!(
                        "`{}` is not an axis{}; the axes are: {}",
                        condition.axis,
                        hint.map(|h| format!(" (did you mean `{h}`?)"))
                            .unwrap_or_default(),
                        if names.is_empty() {
                            "(none)".to_string()
                        } else {
                            names.join(", ")
                        }
                    ),
                });
                usable = false;
                continue;
            };
            let is_one_value = values.iter().any(|v| same_value(v, &condition.value));
            let accepted: Vec<Value> = match &condition.value {
                Value::Sequence(list) if !is_one_value => list.clone(),
                single => vec![single.clone()],
            };
            for (i, value) in accepted.iter().enumerate() {
                if !values.iter().any(|v| same_value(v, value)) {
                    let shown: Vec<String> = values.iter().map(show).collect();
                    let at = if matches!(condition.value, Value::Sequence(_)) && !is_one_value {
                        format!("{}[{i}]", condition.source)
                    } else {
                        condition.source.clone()
                    };
                    issues.push(ConfigIssue {
                        path: at,
                        message: format!(
                            "{} is not a value of the axis `{}`; its values are {}",
                            show(value),
                            condition.axis,
                            shown.join(", ")
                        ),
                    });
                    usable = false;
                }
            }
            matcher.conditions.push((condition.axis.clone(), accepted));
        }
        matchers.push(usable.then_some(matcher));
    }
    let mut excluded = vec![false; cells];
    let mut matched = vec![0usize; matchers.len()];
    for (n, flag) in excluded.iter_mut().enumerate() {
        let choice = grid.cell(n);
        for (m, matcher) in matchers.iter().enumerate() {
            let Some(matcher) = matcher else { continue };
            let hit = matcher.conditions.iter().all(|(axis, accepted)| {
                axis_value(spec, grid, &choice, axis)
                    .is_some_and(|v| accepted.iter().any(|a| same_value(a, &v)))
            });
            if hit {
                matched[m] += 1;
                *flag = true;
            }
        }
    }
    for (m, exclusion) in spec.exclude.iter().enumerate() {
        if matchers[m].is_some() && matched[m] == 0 {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(s: &str) -> Value {
        serde_yaml_ng::from_str(s).unwrap()
    }

    #[test]
    fn mixed_radix_last_dimension_fastest() {
        let g = Grid {
            dimensions: vec![Dimension::Variant, Dimension::Grid(0), Dimension::Zip(0)],
            radices: vec![2, 3, 2],
        };
        assert_eq!(g.cell_count(), Some(12));
        assert_eq!(g.cell(0), [0, 0, 0]);
        assert_eq!(g.cell(1), [0, 0, 1]);
        assert_eq!(g.cell(2), [0, 1, 0]);
        assert_eq!(g.cell(6), [1, 0, 0]);
        assert_eq!(g.cell(11), [1, 2, 1]);
    }

    #[test]
    fn set_path_creates_merges_and_replaces() {
        let mut tree = yaml("{controller: {fuzzy: null, pd: {kp: [1, 1, 1]}}}");
        set_path(&mut tree, "controller.fuzzy.eta", &yaml("5"));
        set_path(&mut tree, "controller.pd", &yaml("{kd: [0, 0, 0]}"));
        assert_eq!(
            tree,
            yaml("{controller: {fuzzy: {eta: 5}, pd: {kp: [1, 1, 1], kd: [0, 0, 0]}}}")
        );
        set_path(&mut tree, "controller.fuzzy", &yaml("null"));
        assert_eq!(get_path(&tree, "controller.fuzzy"), Some(&Value::Null));
        assert!(!contains(
            get_path(&tree, "controller.fuzzy.eta"),
            &yaml("5")
        ));
    }

    #[test]
    fn remove_path_handles_keys_and_indices() {
        let mut tree = yaml("{a: {b: [1, {c: 2}]}}");
        assert!(remove_path(&mut tree, "a.b[1].c"));
        assert_eq!(tree, yaml("{a: {b: [1, {}]}}"));
        assert!(remove_path(&mut tree, "a.b[0]"));
        assert!(!remove_path(&mut tree, "a.x"));
    }

    #[test]
    fn numbers_compare_by_value() {
        assert!(same_value(&yaml("1"), &yaml("1.0")));
        assert!(same_value(&yaml("[1, 2]"), &yaml("[1.0, 2]")));
        assert!(!same_value(&yaml("1"), &yaml("\"1\"")));
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Cells enumerate every combination exactly once, in lexicographic
        /// order of their positions (the last dimension fastest).
        #[test]
        fn cells_are_the_product_in_lexicographic_order(radices in proptest::collection::vec(1usize..5, 0..5)) {
            let grid = Grid {
                dimensions: (0..radices.len()).map(Dimension::Grid).collect(),
                radices: radices.clone(),
            };
            let n = grid.cell_count().unwrap();
            prop_assert_eq!(n, radices.iter().product::<usize>());
            let cells: Vec<Vec<usize>> = (0..n).map(|i| grid.cell(i)).collect();
            for pair in cells.windows(2) {
                prop_assert!(pair[0] < pair[1]);
            }
            for cell in &cells {
                prop_assert!(cell.iter().zip(&radices).all(|(c, r)| c < r));
            }
        }
    }
}
