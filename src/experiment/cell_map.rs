//! Which run serves each cell of a plan: the map the paired comparisons
//! pair by (issue 20 §4). Runs that merge as duplicates serve every cell
//! they stand for, so a reference whose cells all merge into one run is
//! still the reference of every replicate, and a variant identical to
//! another still has its own cells.

use super::grid::{Dimension, Grid};
use super::plan::Plan;

/// One cell of a plan (not excluded) and the run that serves it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellRun {
    /// The cell's position in the grid's product (0-based, cell order).
    pub cell: usize,
    /// The index of its run in [`Plan::runs`] (and the row of `runs.parquet`).
    pub run: usize,
    /// The cell's variant, as an index into [`Plan::variant_names`].
    pub variant: Option<u32>,
    /// The cell's replicate (0-based), with `replicates:`.
    pub replicate: Option<u32>,
}

impl Plan {
    /// The variant names in written order (empty without variants).
    pub fn variant_names(&self) -> Vec<&str> {
        self.spec.variants.iter().map(|v| v.name.as_str()).collect()
    }

    /// Every cell that is not excluded, in cell order, with the run that
    /// serves it and the cell's own variant and replicate (a merged run's
    /// `variant` and `replicate` are its first cell's).
    pub fn cell_runs(&self) -> Vec<CellRun> {
        let grid = Grid::of(&self.spec);
        let variant_dimension = grid
            .dimensions
            .iter()
            .position(|d| *d == Dimension::Variant);
        let replicate_dimension = self
            .spec
            .replicate_group
            .and_then(|g| grid.dimensions.iter().position(|d| *d == Dimension::Zip(g)));
        let mut out: Vec<CellRun> = Vec::with_capacity(self.cells - self.excluded);
        for run in &self.runs {
            for &cell in &run.cells {
                let choice = grid.cell(cell);
                out.push(CellRun {
                    cell,
                    run: run.index,
                    variant: variant_dimension.map(|d| choice[d] as u32),
                    replicate: replicate_dimension.map(|d| choice[d] as u32),
                });
            }
        }
        out.sort_unstable_by_key(|c| c.cell);
        out
    }

    /// Variants whose every cell is served by the same run as the
    /// corresponding cell of an earlier variant: (variant, the earlier one),
    /// e.g. `("b", "a")` for "`b` has the same runs as `a`". Its cells still
    /// appear under its own name in every table.
    pub fn identical_variants(&self) -> Vec<(String, String)> {
        identical_variants(&self.variant_names(), &self.cell_runs())
    }
}

/// [`Plan::identical_variants`] from the variant names and the cell map.
pub(crate) fn identical_variants(names: &[&str], cells: &[CellRun]) -> Vec<(String, String)> {
    // Variant is the slowest dimension: the cells of one variant, in cell
    // order, run through the other dimensions in the same order for every
    // variant, so equal run lists mean the same runs cell for cell.
    let mut runs_of: Vec<Vec<usize>> = vec![Vec::new(); names.len()];
    for c in cells {
        if let Some(v) = c.variant {
            runs_of[v as usize].push(c.run);
        }
    }
    let mut out = Vec::new();
    for (b, runs) in runs_of.iter().enumerate() {
        if runs.is_empty() {
            continue;
        }
        if let Some(a) = (0..b).find(|&a| runs_of[a] == *runs) {
            out.push((names[b].to_string(), names[a].to_string()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        Plan::from_text(text, "t.yaml", "t", &[]).unwrap()
    }

    const BASE: &str = "base:
  sim: {duration: 0.5}
  controller: {feedforward: model, pd: {}}
";

    #[test]
    fn a_merged_reference_serves_every_replicate_cell() {
        // 2 variants × 3 replicates; `ref` does not depend on the drawn η,
        // so its 3 cells are one run, which serves all three.
        let p = plan(
            "base:
  sim: {duration: 0.5}
  controller:
    feedforward: model
    pd: {}
    fuzzy: {inputs: [e_x, e_y, e_theta], labels: 2, range: [0.1, 0.1, 0.1]}
variants:
  ref: {controller.fuzzy: null}
  fuzzy: {}
replicates:
  count: 3
  seed: 1
  draw:
    controller.fuzzy.eta: {uniform: {lo: 1.0, hi: 2.0}}
",
        );
        assert_eq!(p.runs.len(), 1 + 3);
        let cells = p.cell_runs();
        let by = |v: u32| -> Vec<(usize, Option<u32>)> {
            cells
                .iter()
                .filter(|c| c.variant == Some(v))
                .map(|c| (c.run, c.replicate))
                .collect()
        };
        assert_eq!(by(0), [(0, Some(0)), (0, Some(1)), (0, Some(2))]);
        assert_eq!(by(1), [(1, Some(0)), (2, Some(1)), (3, Some(2))]);
        assert_eq!(
            cells.iter().map(|c| c.cell).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4, 5]
        );
        assert!(p.identical_variants().is_empty());
    }

    #[test]
    fn a_variant_identical_to_an_earlier_one_is_named() {
        let p = plan(&format!(
            "{BASE}grid:
  robot.mass: [10, 12]
variants:
  a: {{}}
  b: {{}}
  heavy: {{robot.inertia: 6.0}}
"
        ));
        assert_eq!(p.runs.len(), 4);
        assert_eq!(p.identical_variants(), [("b".to_string(), "a".to_string())]);
        let cells = p.cell_runs();
        assert_eq!(cells.len(), 6);
        assert_eq!(
            cells.iter().map(|c| (c.variant, c.run)).collect::<Vec<_>>(),
            [
                (Some(0), 0),
                (Some(0), 1),
                (Some(1), 0),
                (Some(1), 1),
                (Some(2), 2),
                (Some(2), 3)
            ]
        );
    }
}
