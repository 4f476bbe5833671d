//! The grid: an experiment's cells as a mixed-radix product of its
//! dimensions, and the value each axis takes in a cell.
//!
//! Dimensions, slowest first: `variant` (when there are variants), then each
//! grid axis in written order, then each zip group in written order. The
//! last dimension varies fastest, like nested loops written in that order.
//! What a cell's run is made of is [`super::cell`]; which cells are skipped
//! is [`super::exclusion`].

use serde_yaml_ng::Value;

use super::spec::{ExperimentSpec, VARIANT_AXIS};
use crate::config::ConfigIssue;

/// Largest number of cells an experiment may expand to (a guard against a
/// typo that would plan billions of runs).
pub(crate) const MAX_CELLS: usize = 1_000_000;

/// One dimension of the product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Dimension {
    /// The named variants.
    Variant,
    /// A grid axis (index into `spec.grid`).
    Grid(usize),
    /// A zip group (index into `spec.zip`).
    Zip(usize),
}

/// The product of an experiment's dimensions.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    /// Dimensions, slowest first.
    pub(crate) dimensions: Vec<Dimension>,
    /// Number of positions of each dimension.
    pub(crate) radices: Vec<usize>,
}

impl Grid {
    /// The dimensions of a spec, in expansion order.
    pub(crate) fn of(spec: &ExperimentSpec) -> Self {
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
    pub(crate) fn cell_count(&self) -> Option<usize> {
        self.radices
            .iter()
            .try_fold(1usize, |n, r| n.checked_mul(*r))
    }

    /// The number of cells, or the problem when there are more than
    /// [`MAX_CELLS`].
    pub(crate) fn checked_cell_count(&self) -> Result<usize, ConfigIssue> {
        match self.cell_count() {
            Some(n) if n <= MAX_CELLS => Ok(n),
            n => Err(ConfigIssue {
                path: String::new(),
                message: format!(
                    "the grid has {} cells; at most {MAX_CELLS} are allowed, since a plan holds \
                     every resolved run in memory (about 2 KB each): split the experiment into \
                     files of at most {MAX_CELLS} cells (for example one per value of an axis); \
                     `--shard` splits the runs of one plan between processes, not the plan",
                    n.map_or_else(|| "too many".to_string(), |n| n.to_string())
                ),
            }),
        }
    }

    /// The position in each dimension of cell `n` (mixed radix, last fastest).
    pub(crate) fn cell(&self, mut n: usize) -> Vec<usize> {
        let mut choice = vec![0; self.radices.len()];
        for (slot, radix) in choice.iter_mut().zip(&self.radices).rev() {
            *slot = n % radix;
            n /= radix;
        }
        choice
    }
}

/// The value the axis named `axis` takes in a cell, as written.
pub(crate) fn axis_value(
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn too_many_cells_is_a_problem_not_an_overflow() {
        let grid = |radices: Vec<usize>| Grid {
            dimensions: (0..radices.len()).map(Dimension::Grid).collect(),
            radices,
        };
        assert_eq!(grid(vec![1000, 1000]).checked_cell_count(), Ok(MAX_CELLS));
        let e = grid(vec![1000, 1001]).checked_cell_count().unwrap_err();
        assert!(
            e.message
                .starts_with("the grid has 1001000 cells; at most 1000000 are allowed, since"),
            "{e}"
        );
        assert!(e.message.contains("split the experiment into files"), "{e}");
        let e = grid(vec![usize::MAX, 2]).checked_cell_count().unwrap_err();
        assert!(e.message.starts_with("the grid has too many cells"), "{e}");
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
