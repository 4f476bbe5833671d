//! The searches of a plan: one per variant × grid cell (the replicates of
//! a cell are the search's instances), each with the base run of every
//! replicate and the space of the keys that apply to its variant.

use std::collections::BTreeMap;

use crate::experiment::{Plan, PlannedRun, SearchSpec};
use crate::search::{Settings, Space};
use crate::stats::ALPHA;

/// One variant × grid cell of a plan, searched on its own.
#[derive(Debug, Clone)]
pub struct Group {
    /// The variant, with variants.
    pub variant: Option<String>,
    /// The grid cell (0-based, variants and replicates left out).
    pub cell: usize,
    /// The grid axes' values of the cell (drawn keys left out), in the
    /// plan's axis order: (name, value or None where it does not apply).
    pub axes: Vec<(String, Option<serde_json::Value>)>,
    /// Per replicate r: the index of its run in the plan and the plan cell
    /// it stands for.
    pub replicates: Vec<(usize, usize)>,
    /// The keys that apply to the variant.
    pub space: Space,
    /// The search's settings (its own seed).
    pub settings: Settings,
}

impl Group {
    /// Text naming the group in messages and file names: the variant, and
    /// `cellK` when the experiment has grid axes.
    pub fn label(&self, with_cell: bool) -> String {
        match (&self.variant, with_cell) {
            (Some(v), true) => format!("{v}-cell{}", self.cell),
            (Some(v), false) => v.clone(),
            (None, true) => format!("cell{}", self.cell),
            (None, false) => "experiment".to_string(),
        }
    }

    /// The base run of replicate `r`.
    pub fn base<'p>(&self, plan: &'p Plan, r: u32) -> (&'p PlannedRun, usize) {
        let (run, cell) = self.replicates[r as usize];
        (&plan.runs[run], cell)
    }
}

/// The grid axes of `plan` (its axes without the replicates' drawn keys).
pub fn grid_axes(plan: &Plan) -> Vec<(usize, String)> {
    let drawn = plan.drawn_keys();
    plan.axis_names
        .iter()
        .enumerate()
        .filter(|(_, a)| !drawn.contains(a))
        .map(|(i, a)| (i, a.clone()))
        .collect()
}

/// Every group of `plan` (with `replicates` replicates per cell), in cell
/// order. Each search's seed mixes the file's `seed` with the group's
/// variant and cell, so that groups search independently and a group's
/// search does not change when another variant is added.
pub fn groups(plan: &Plan, search: &SearchSpec, replicates: u32) -> Vec<Group> {
    let names = plan.variant_names();
    let axes = grid_axes(plan);
    let mut by_cell: BTreeMap<usize, Group> = BTreeMap::new();
    let r = replicates.max(1) as usize;
    for c in plan.cell_runs() {
        let group_cell = c.cell / r;
        let replicate = c.replicate.unwrap_or(0) as usize;
        let run = &plan.runs[c.run];
        let variant = c.variant.map(|v| names[v as usize].to_string());
        let group = by_cell.entry(group_cell).or_insert_with(|| {
            let json = serde_json::to_value(run.config()).unwrap_or_default();
            let space = search.space_for(&json);
            let variants = names.len().max(1);
            let cell = group_cell % (plan.cells / r / variants).max(1);
            let seed = group_seed(search.seed, variant.as_deref(), cell);
            Group {
                axes: axes
                    .iter()
                    .map(|(i, name)| (name.clone(), run.axes[*i].as_deref().cloned()))
                    .collect(),
                variant: variant.clone(),
                cell,
                replicates: vec![(usize::MAX, usize::MAX); r],
                space,
                settings: Settings {
                    method: search.method,
                    direction: crate::output::summary::metric_direction(&search.objective).0,
                    replicates,
                    budget: search.budget,
                    seed,
                    block: search.block,
                    first_test: search.first_test,
                    population: search.population,
                    alpha: ALPHA,
                },
            }
        });
        if replicate < group.replicates.len() {
            group.replicates[replicate] = (c.run, c.cell);
        }
    }
    by_cell
        .into_values()
        .filter(|g| g.replicates.iter().all(|(run, _)| *run != usize::MAX))
        .collect()
}

/// A group's search seed: the first 8 bytes of SHA-256 over the file's
/// seed, the variant and the cell, below 2⁵³.
fn group_seed(seed: u64, variant: Option<&str>, cell: usize) -> u64 {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(format!(
        "neurointerface search seed {seed}\n{}\n{cell}",
        variant.unwrap_or("")
    ));
    let d = h.finalize();
    u64::from_le_bytes(d[..8].try_into().unwrap_or([0; 8])) >> 11
}
