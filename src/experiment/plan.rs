//! The plan: every distinct run of an experiment, resolved and identified.
//!
//! Each non-excluded cell's value tree ([`super::cell`]) is checked as a
//! run configuration (every type and range problem, attributed to the line
//! that wrote the value, [`super::problems`]), then cells whose resolved
//! configurations are equal become one run, identified by a hash of that
//! configuration and [`crate::MODEL_VERSION`].

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use serde_yaml_ng::Value;

use super::cell;
use super::derive::Deriver;
use super::exclusion::excluded_cells;
use super::grid::{Dimension, Grid, axis_value};
use super::key_path::{self, contains, get_path, json_text_at};
pub use super::planned::PlannedRun;
#[cfg(test)]
pub(crate) use super::planned::run_id;
use super::planned::run_id_of_json;
use super::problems::{self, CellProblem, FileProblems};
use super::search::SearchSpec;
use super::spec::{ExperimentSpec, RecordSpec, VARIANT_AXIS};
use crate::config::{ConfigError, ConfigIssue, RunConfig, SharedSections, ValidRunConfig};

/// Attempts at recovering from type errors in one cell (each one found
/// removes the offending value and tries again, so that several type
/// errors are all reported).
const MAX_TYPE_ERRORS_PER_CELL: usize = 20;

/// An experiment file, checked and expanded into its distinct runs.
///
/// Made by [`Plan::load`] (a file) or [`Plan::from_text`] (YAML text); run
/// by [`crate::runner::run_plan`]. Every problem of the file is reported at
/// once, as a [`ConfigError`] with file, line and key path.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The checked experiment.
    pub(crate) spec: ExperimentSpec,
    /// Axis names (grid, then zip), without `variant`.
    pub axis_names: Vec<String>,
    /// Number of cells of the product (before exclusions).
    pub cells: usize,
    /// Number of cells excluded.
    pub excluded: usize,
    /// The distinct runs, in cell order of their first cell.
    pub runs: Vec<PlannedRun>,
}

/// An experiment file's identity before planning ([`Plan::source_of`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlanSource {
    /// The experiment's name (its directory under the results root).
    pub name: String,
    /// SHA-256 (hex) of the file's text and the `--set` strings, each
    /// preceded by its length.
    pub digest: String,
}

impl PlanSource {
    fn of(spec: &ExperimentSpec) -> Self {
        use sha2::Digest;
        let (text, sets) = &*spec.source;
        let mut hasher = sha2::Sha256::new();
        for part in std::iter::once(text).chain(sets) {
            hasher.update((part.len() as u64).to_le_bytes());
            hasher.update(part.as_bytes());
        }
        Self {
            name: spec.name.clone(),
            digest: super::planned::hex(&hasher.finalize()),
        }
    }
}

/// What one cell of the grid gave.
enum Cell {
    /// Skipped by an exclusion.
    Excluded,
    /// Its problems, located in the file.
    Invalid(Vec<CellProblem>),
    /// A run (index still to be assigned, its `axes` still empty) and
    /// the value of each axis, to be shared ([`AxisValues`]).
    Valid(Box<PlannedRun>, Vec<Option<serde_json::Value>>),
}

impl Plan {
    /// Load, check and expand an experiment file; `sets` are `--set
    /// KEY=VALUE` overrides of its base (the value is YAML).
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, ConfigError> {
        Self::load_observed(path, sets, &|_, _| {})
    }

    /// As [`Plan::load`], telling `progress(cells_resolved, cells)` after
    /// each chunk of cells is resolved (of 8,192; the library prints
    /// nothing: the caller shows it, e.g. when planning takes a while).
    pub fn load_observed(
        path: &Path,
        sets: &[String],
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, ConfigError> {
        let (spec, issues) = ExperimentSpec::load(path, sets)?;
        Self::build_observed(spec, issues, progress)
    }

    /// What [`Plan::load`] would plan, without expanding the grid: the
    /// experiment's name and a digest of everything the plan depends on
    /// (the file's text and the `--set` strings), for a rerun to find its
    /// directory and trust its completion stamp (`runner::stamp`).
    /// `Ok(None)` when the file has problems ([`Plan::load`] reports them).
    pub fn source_of(path: &Path, sets: &[String]) -> Result<Option<PlanSource>, ConfigError> {
        let (spec, issues) = ExperimentSpec::load(path, sets)?;
        Ok(issues.is_empty().then(|| PlanSource::of(&spec)))
    }

    /// The plan's [`PlanSource`]: what [`Plan::source_of`] gives for the
    /// text it was planned from.
    pub fn source(&self) -> PlanSource {
        PlanSource::of(&self.spec)
    }

    /// As [`Plan::load`], from YAML text: `file` names it in messages,
    /// `default_name` is the experiment's name when the text gives none.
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
    pub(super) fn build(
        spec: ExperimentSpec,
        issues: Vec<ConfigIssue>,
    ) -> Result<Self, ConfigError> {
        Self::build_observed(spec, issues, &|_, _| {})
    }

    /// [`Plan::build`], telling `progress` after each chunk of cells.
    fn build_observed(
        spec: ExperimentSpec,
        mut issues: Vec<ConfigIssue>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, ConfigError> {
        let grid = Grid::of(&spec);
        let cells = match grid.checked_cell_count() {
            Ok(n) => n,
            Err(issue) => {
                issues.push(issue);
                return Err(spec.error(issues));
            }
        };
        let (excluded, exclusion_issues) = excluded_cells(&spec, &grid, cells);
        issues.extend(exclusion_issues);
        let mut problems = FileProblems::new(issues);
        // The base as written (with `--set`) is a run configuration itself
        // and is checked whole, also where every cell overrides it: a
        // `sim.dt: .nan` that an axis always replaces is still refused.
        let base_writers = cell::base_writers(&spec);
        if let Err(found) = check_tree(cell::build_tree(&base_writers)) {
            problems.add_cell(problems::locate_base(found, &base_writers));
        }
        // Each cell is resolved and checked on its own, in parallel, a
        // chunk of cells at a time; each chunk is merged in cell order
        // before the next is resolved, so the plan is the same whatever the
        // number of threads, and memory holds the distinct runs (with each
        // one's cell indices) and one chunk, never a resolved copy of every
        // cell (a million cells that merge into one run took 1.5 GB).
        //
        // The merge is serial (about a fifth of planning), so the next
        // chunk is resolved while one is merged: the order of the merges,
        // and so the plan, is the same.
        let resolve = |start: usize| -> Vec<Cell> {
            let end = (start + CHUNK_CELLS).min(cells);
            (start..end)
                .into_par_iter()
                .map(|n| {
                    if excluded[n] {
                        Cell::Excluded
                    } else {
                        resolve_cell(&spec, &grid, n, cells > 1)
                    }
                })
                .collect()
        };
        let mut distinct = Distinct::default();
        let mut start = 0;
        let mut resolved = (cells > 0).then(|| resolve(0));
        while let Some(outcomes) = resolved.take() {
            let next = start + CHUNK_CELLS;
            let ((), following) = rayon::join(
                || distinct.merge(start, outcomes, &mut problems),
                || (next < cells).then(|| resolve(next)),
            );
            progress(next.min(cells), cells);
            resolved = following;
            start = next;
        }
        let runs = distinct.runs;
        if !problems.is_empty() {
            return Err(problems.into_error(&spec));
        }
        let plan = Plan {
            axis_names: spec.axes().map(|a| a.path.clone()).collect(),
            cells,
            excluded: excluded.iter().filter(|e| **e).count(),
            runs,
            spec,
        };
        let search_issues = super::derive::check_search(&plan.spec, &plan.runs);
        if !search_issues.is_empty() {
            return Err(plan.spec.error(search_issues));
        }
        Ok(plan)
    }

    /// True when the experiment has named variants (and so a `variant` column).
    pub fn has_variants(&self) -> bool {
        !self.spec.variants.is_empty()
    }

    /// Number of replicates of each cell, when the experiment has `replicates:`.
    pub fn replicates(&self) -> Option<u32> {
        self.spec.replicates.as_ref().map(|r| r.count)
    }

    /// What to store of each run.
    pub fn record(&self) -> RecordSpec {
        self.spec.record
    }

    /// The `analysis:` section, checked (defaults where absent).
    pub fn analysis(&self) -> &super::analysis::Analysis {
        &self.spec.analysis
    }

    /// The experiment file as named by the user (for messages).
    pub fn file(&self) -> &str {
        &self.spec.file
    }

    /// The experiment name (its output directory).
    pub fn name(&self) -> &str {
        &self.spec.name
    }
}

/// Build and check the run of cell `n`: a run, or its problems.
fn resolve_cell(spec: &ExperimentSpec, grid: &Grid, n: usize, several_cells: bool) -> Cell {
    let choice = grid.cell(n);
    let tree = cell::build_tree_of(cell::writes(spec, grid, &choice).map(|w| (w.path, w.value)));
    // Which axes the tree holds as written, before serde takes the tree: a
    // valid cell's tree is never cloned.
    let kept = kept_axes(spec, grid, &choice, &tree);
    let config = match RunConfig::from_value_unlocated(tree) {
        Some(config) => config,
        // A problem: the writers in full, with their sources, and every
        // issue of the cell, located.
        None => {
            let writers = cell::writers(spec, grid, &choice);
            match check_tree(cell::build_tree(&writers)) {
                Ok(config) => config,
                Err(found) => {
                    return Cell::Invalid(problems::locate(
                        found,
                        &writers,
                        spec,
                        grid,
                        &choice,
                        several_cells,
                    ));
                }
            }
        }
    };
    // Text, not a tree: the id hashes the text, and the axis values are
    // read off it.
    let json = serde_json::to_string(&config).unwrap_or_default();
    let id = run_id_of_json(&json);
    // The value of each kept axis in the resolved configuration, all read
    // in one pass over the text.
    let paths: Vec<&str> = spec.axes().map(|axis| axis.path.as_str()).collect();
    // A kept axis whose key the text leaves out holds its field's default
    // (a reading of Eq. 23 at its default is not written, so that run ids
    // stay what they were): its value is the one written.
    let axes: Vec<Option<serde_json::Value>> = json_text_at(&json, &paths)
        .into_iter()
        .zip(kept)
        .zip(&paths)
        .map(|((value, kept), path)| match (value, kept) {
            (_, false) => None,
            (Some(value), true) => Some(value),
            (None, true) => axis_value(spec, grid, &choice, path)
                .and_then(|written| serde_json::to_value(written).ok()),
        })
        .collect();
    let variant =
        axis_value(spec, grid, &choice, VARIANT_AXIS).and_then(|v| v.as_str().map(String::from));
    let replicate = spec.replicate_group.and_then(|g| {
        grid.dimensions
            .iter()
            .position(|d| *d == Dimension::Zip(g))
            .map(|d| choice[d] as u32)
    });
    Cell::Valid(
        Box::new(PlannedRun {
            index: 0,
            id,
            variant,
            replicate,
            axes: Vec::new(),
            config: Some(config),
            cells: vec![n],
        }),
        axes,
    )
}

/// Per axis, whether the cell's tree still holds what the axis wrote: false
/// where a later writer replaced or switched it off (the run's value of that
/// axis is then None).
fn kept_axes(spec: &ExperimentSpec, grid: &Grid, choice: &[usize], tree: &Value) -> Vec<bool> {
    spec.axes()
        .map(|axis| {
            axis_value(spec, grid, choice, &axis.path)
                .is_some_and(|written| contains(get_path(tree, &axis.path), &written))
        })
        .collect()
}

/// Cells resolved at a time, in parallel, before they are merged: enough to
/// keep both cores busy, small enough that a chunk of resolved cells is a
/// few tens of MB at most.
const CHUNK_CELLS: usize = 8192;

/// The distinct runs found so far, in cell order of their first cell.
#[derive(Default)]
struct Distinct {
    by_id: HashMap<String, usize>,
    runs: Vec<PlannedRun>,
    axis_values: AxisValues,
    /// The configuration sections the runs have the same, held once.
    sections: SharedSections,
}

/// Most distinct values of one axis that are shared between runs: past
/// it (a drawn key, whose every value differs), each run's value is its
/// own, and the values seen are forgotten.
const MAX_SHARED_AXIS_VALUES: usize = 4096;

/// One copy of each distinct value of each axis, for the runs to share
/// (at a million runs of four axes, 8 bytes a value instead of 72: about
/// 0.3 GB less). Values are keyed exactly ([`ValueKey`]): two runs share a
/// value only when it is the same JSON value.
#[derive(Default)]
struct AxisValues {
    /// Per axis, the values seen, or None once past [`MAX_SHARED_AXIS_VALUES`].
    seen: Vec<Option<HashMap<ValueKey, Arc<serde_json::Value>>>>,
}

/// A JSON value as a hash key: a number by its exact representation
/// (an integer as itself, a float by its bits), anything else (text, a
/// list, a mapping) by its compact JSON text, which the serialiser writes
/// the same for the same value.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum ValueKey {
    Null,
    Bool(bool),
    Signed(i64),
    Unsigned(u64),
    Float(u64),
    Text(String),
}

impl ValueKey {
    fn of(value: &serde_json::Value) -> Self {
        use serde_json::Value as J;
        match value {
            J::Null => Self::Null,
            J::Bool(b) => Self::Bool(*b),
            J::Number(n) => match (n.as_i64(), n.as_u64(), n.as_f64()) {
                (Some(i), _, _) => Self::Signed(i),
                (None, Some(u), _) => Self::Unsigned(u),
                (None, None, Some(f)) => Self::Float(f.to_bits()),
                (None, None, None) => Self::Text(value.to_string()),
            },
            other => Self::Text(other.to_string()),
        }
    }
}

impl AxisValues {
    /// The shared copies of `values` (one per axis, in axis order).
    fn share(
        &mut self,
        values: Vec<Option<serde_json::Value>>,
    ) -> Vec<Option<Arc<serde_json::Value>>> {
        if self.seen.len() < values.len() {
            self.seen.resize_with(values.len(), || Some(HashMap::new()));
        }
        // A vector of its own, of exactly the axes' length: collecting
        // `values.into_iter()` would reuse its allocation in place, and so
        // keep 72 bytes a value where 8 are used.
        let mut shared = Vec::with_capacity(values.len());
        for (value, seen) in values.into_iter().zip(&mut self.seen) {
            shared.push(value.map(|value| {
                let Some(map) = seen else {
                    return Arc::new(value);
                };
                if map.len() >= MAX_SHARED_AXIS_VALUES {
                    *seen = None;
                    return Arc::new(value);
                }
                Arc::clone(
                    map.entry(ValueKey::of(&value))
                        .or_insert_with(|| Arc::new(value)),
                )
            }));
        }
        shared
    }
}

impl Distinct {
    /// Merge the outcomes of cells `start`, `start + 1`, … in cell order:
    /// the first cell of each distinct run id becomes a run (numbered in
    /// that order), later ones add their cell to it and are dropped; the
    /// problems of invalid cells go to `problems`.
    fn merge(&mut self, start: usize, outcomes: Vec<Cell>, problems: &mut FileProblems) {
        for (n, outcome) in (start..).zip(outcomes) {
            match outcome {
                Cell::Excluded => {}
                Cell::Invalid(found) => problems.add_cell(found),
                Cell::Valid(run, axes) => {
                    if let Some(&existing) = self.by_id.get(&run.id) {
                        self.runs[existing].cells.push(n);
                        continue;
                    }
                    let mut run = *run;
                    run.index = self.runs.len();
                    run.axes = self.axis_values.share(axes);
                    if let Some(config) = &mut run.config {
                        self.sections.share(config);
                    }
                    self.by_id.insert(run.id.clone(), self.runs.len());
                    self.runs.push(run);
                }
            }
        }
    }
}

/// Check a cell's tree as a run configuration. A type error stops serde, so
/// the offending value is removed and the check repeated, collecting every
/// type error, then the range problems of what remains.
fn check_tree(mut tree: Value) -> Result<ValidRunConfig, Vec<ConfigIssue>> {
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
                let removed =
                    !issue.path.is_empty() && key_path::remove_path(&mut tree, &issue.path);
                found.push(issue);
                if !removed {
                    return Err(found);
                }
            }
        }
    }
    Err(found)
}

impl Plan {
    /// The `search:` section, when the file has one.
    pub fn search(&self) -> Option<&SearchSpec> {
        self.spec.search.as_ref()
    }

    /// The key paths the `replicates:` section draws (axes of the plan too).
    pub fn drawn_keys(&self) -> Vec<String> {
        self.spec
            .replicates
            .iter()
            .flat_map(|r| r.draws.iter().map(|(k, _)| k.clone()))
            .collect()
    }

    /// The seed of the `replicates:` section, when there is one.
    pub fn replicate_seed(&self) -> Option<u64> {
        self.spec.replicates.as_ref().map(|r| r.seed)
    }

    /// The same file planned with the `replicates:` section's count and
    /// seed replaced by `count` and `seed` (a search's held-out replicates:
    /// `run` on the file with those two numbers edited plans the same runs).
    pub fn with_replicates(&self, count: u32, seed: u64) -> Result<Plan, ConfigError> {
        let (text, sets) = &*self.spec.source;
        let default_name = self.spec.name.clone();
        let (spec, issues) = ExperimentSpec::parse_with(
            text,
            &self.spec.file,
            &default_name,
            sets,
            Some((count, seed)),
        )?;
        Plan::build(spec, issues)
    }

    /// A [`Deriver`] of runs from this plan's cells.
    pub fn deriver(&self) -> Deriver<'_> {
        Deriver::new(&self.spec)
    }

    /// A plan of `runs` (derived from this one's cells), under this plan's
    /// name, record and axes: what a search hands to the runner. The runs
    /// are renumbered in order.
    pub fn with_runs(&self, mut runs: Vec<PlannedRun>) -> Plan {
        for (i, r) in runs.iter_mut().enumerate() {
            r.index = i;
        }
        Plan {
            spec: self.spec.clone(),
            axis_names: self.axis_names.clone(),
            cells: runs.len(),
            excluded: 0,
            runs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        Plan::from_text(text, "t.yaml", "t", &[]).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Planning tells its progress after each chunk of cells, in order,
    /// ending at the cell count; the plan is the one `load` gives.
    #[test]
    fn runs_with_one_value_of_an_axis_share_one_copy_of_it() {
        let p = Plan::from_text(
            "base: {sim: {duration: 0.1}}\ngrid:\n  robot.mass: [10, 11.5]\n  sim.dt: [0.001, 0.002, 0.004]\n",
            "t.yaml",
            "t",
            &[],
        )
        .unwrap();
        assert_eq!(p.runs.len(), 6);
        // The values are the resolved ones, in axis order.
        let mass = |r: &PlannedRun| r.axes[0].as_deref().cloned();
        assert_eq!(mass(&p.runs[0]), Some(serde_json::json!(10.0)));
        assert_eq!(mass(&p.runs[3]), Some(serde_json::json!(11.5)));
        // One copy of each value: the mass 10 of the first three runs is
        // one allocation, the time steps are three.
        let same = |a: &PlannedRun, b: &PlannedRun, axis: usize| {
            Arc::ptr_eq(
                a.axes[axis].as_ref().unwrap(),
                b.axes[axis].as_ref().unwrap(),
            )
        };
        assert!(same(&p.runs[0], &p.runs[1], 0) && same(&p.runs[0], &p.runs[2], 0));
        assert!(!same(&p.runs[0], &p.runs[3], 0));
        assert!(same(&p.runs[0], &p.runs[3], 1) && !same(&p.runs[0], &p.runs[1], 1));
    }

    #[test]
    fn runs_with_the_same_network_section_share_one_copy_and_write_the_same_json() {
        let p = plan(
            "base: {sim: {duration: 0.1}}\ngrid:\n  robot.mass: [10, 11.5]\n  controller.nn.learning_rate: [0.01, 0.02]\n",
        );
        assert_eq!(p.runs.len(), 4);
        let nn = |i: usize| &p.runs[i].config().controller.nn;
        // Mass outer, learning rate inner: runs 0 and 2 have one section.
        assert!(Arc::ptr_eq(nn(0), nn(2)) && Arc::ptr_eq(nn(1), nn(3)));
        assert!(!Arc::ptr_eq(nn(0), nn(1)));
        assert_eq!((nn(0).learning_rate, nn(1).learning_rate), (0.01, 0.02));
        // Sharing changes no byte: each configuration still hashes to its
        // run id, as it did when it was resolved on its own.
        for run in &p.runs {
            let json = serde_json::to_string(run.config()).unwrap();
            assert_eq!(super::super::planned::run_id_of_json(&json), run.id);
        }
    }

    #[test]
    fn axis_values_are_shared_only_when_equal_and_past_the_limit_each_is_its_own() {
        use serde_json::json;
        let mut shared = AxisValues::default();
        let a = shared.share(vec![Some(json!(1)), Some(json!(1.0)), None]);
        let b = shared.share(vec![Some(json!(1)), Some(json!(1.0)), Some(json!("x"))]);
        // 1 and 1.0 are different JSON values, and keyed apart.
        assert_eq!(a[0].as_deref(), Some(&json!(1)));
        assert_eq!(a[1].as_deref(), Some(&json!(1.0)));
        assert!(Arc::ptr_eq(a[0].as_ref().unwrap(), b[0].as_ref().unwrap()));
        assert!(Arc::ptr_eq(a[1].as_ref().unwrap(), b[1].as_ref().unwrap()));
        assert_eq!((a[2].as_ref(), b[2].as_deref()), (None, Some(&json!("x"))));
        assert_ne!(ValueKey::of(&json!(-0.0)), ValueKey::of(&json!(0.0)));
        assert_eq!(ValueKey::of(&json!([1, 2])), ValueKey::Text("[1,2]".into()));
        // An axis of ever new values (a drawn key) stops being remembered.
        for k in 0..MAX_SHARED_AXIS_VALUES + 10 {
            let v = shared.share(vec![None, None, Some(json!(k as f64 + 0.5))]);
            assert_eq!(v[2].as_deref(), Some(&json!(k as f64 + 0.5)));
        }
        assert!(shared.seen[2].is_none() && shared.seen[0].is_some());
        // Each run's vector holds its values and no more.
        assert_eq!(a.capacity(), 3);
    }

    #[test]
    fn planning_tells_its_progress_chunk_by_chunk() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.yaml");
        let masses: Vec<String> = (0..100)
            .map(|i| format!("{}", 5.0 + 0.01 * i as f64))
            .collect();
        let inertias: Vec<String> = (0..200)
            .map(|i| format!("{}", 2.0 + 0.01 * i as f64))
            .collect();
        std::fs::write(
            &path,
            format!(
                "base: {{sim: {{duration: 0.5}}}}\ngrid:\n  robot.mass: [{}]\n  robot.inertia: [{}]\n",
                masses.join(", "),
                inertias.join(", ")
            ),
        )
        .unwrap();
        let told = std::sync::Mutex::new(Vec::new());
        let observed = Plan::load_observed(&path, &[], &|done, total| {
            told.lock().unwrap().push((done, total))
        })
        .unwrap();
        let told = told.into_inner().unwrap();
        assert_eq!(
            told,
            [(8192, 20_000), (16_384, 20_000), (20_000, 20_000)],
            "chunks of CHUNK_CELLS = {CHUNK_CELLS}"
        );
        let plain = Plan::load(&path, &[]).unwrap();
        assert_eq!(observed.runs.len(), 20_000);
        assert!(
            observed
                .runs
                .iter()
                .zip(&plain.runs)
                .all(|(a, b)| a.id == b.id)
        );
    }

    /// A reading of Eq. 23 at its default is not written into the resolved
    /// text (the run id is the one without the key), yet an axis over it
    /// shows the value written.
    #[test]
    fn an_axis_over_a_reading_at_its_default_keeps_its_value_and_the_old_run_id() {
        let p = plan(
            "base:
  sim: {duration: 0.5}
  controller: {pd: {}, fuzzy: {}}
grid:
  controller.fuzzy.jacobian_dt: [2, 1, 0]
  controller.fuzzy.length_unit: [m, cm]
",
        );
        assert_eq!(p.runs.len(), 6);
        let values: Vec<(serde_json::Value, serde_json::Value)> = p
            .runs
            .iter()
            .map(|r| {
                let value = |a: usize| r.axes[a].as_deref().cloned().unwrap();
                (value(0), value(1))
            })
            .collect();
        assert_eq!(values[0], (serde_json::json!(2), serde_json::json!("m")));
        assert_eq!(values[3], (serde_json::json!(1), serde_json::json!("cm")));
        let plain = plan("base:\n  sim: {duration: 0.5}\n  controller: {pd: {}, fuzzy: {}}\n");
        assert_eq!(p.runs[0].id, plain.runs[0].id);
        assert!(p.runs[1..].iter().all(|r| r.id != plain.runs[0].id));
    }

    const REPLICATED: &str = "base: {sim: {duration: 1}}\n\
        grid: {robot.mass: [10.0, 12.0]}\n\
        variants: {a: {controller.pd.kp: [10, 10, 10]}, b: {controller.pd.kp: [20, 20, 20]}}\n\
        replicates:\n  count: COUNT\n  seed: 7\n  draw:\n    controller.nn.seed: seed\n    \
        initial.offset: {uniform: {lo: [-0.1, -0.1, 0.0], hi: [0.1, 0.1, 0.0]}}\n";

    fn replicated(count: u32) -> Plan {
        plan(&REPLICATED.replace("COUNT", &count.to_string()))
    }

    fn drawn(run: &PlannedRun) -> (u64, Vec<f64>) {
        let json = serde_json::to_value(run.config()).unwrap();
        let seed = json["controller"]["nn"]["seed"].as_u64().unwrap();
        let offset = json["initial"]["offset"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        (seed, offset)
    }

    #[test]
    fn replicate_draws_are_common_to_every_cell_and_variant_and_match_the_draw_function() {
        let p = replicated(5);
        // 2 variants × 2 factors × 5 replicates, the replicate fastest.
        assert_eq!(p.runs.len(), 20);
        assert_eq!(p.replicates(), Some(5));
        let seed = crate::stats::Distribution::Seed;
        for run in &p.runs {
            let r = run.replicate.unwrap();
            assert_eq!(r as usize, run.index % 5);
            let (s, offset) = drawn(run);
            // Independent value: the draw function on (experiment seed, key, r).
            assert_eq!(
                crate::stats::draw(7, "controller.nn.seed", r, &seed).unwrap(),
                crate::stats::Drawn::Seed(s)
            );
            // Same replicate, same draws: the first cell's run of this replicate.
            assert_eq!(drawn(&p.runs[r as usize]), (s, offset.clone()));
            assert!(offset[0].abs() <= 0.1 && offset[1].abs() <= 0.1 && offset[2] == 0.0);
        }
        // Replicates differ from each other.
        assert_ne!(drawn(&p.runs[0]).0, drawn(&p.runs[1]).0);
    }

    #[test]
    fn growing_the_replicates_keeps_the_existing_run_ids() {
        let five: std::collections::HashSet<String> =
            replicated(5).runs.into_iter().map(|r| r.id).collect();
        let ten = replicated(10);
        let kept = ten.runs.iter().filter(|r| five.contains(&r.id)).count();
        assert_eq!((five.len(), ten.runs.len(), kept), (20, 40, 20));
        for run in &ten.runs {
            assert_eq!(five.contains(&run.id), run.replicate.unwrap() < 5);
        }
        // The resolved experiment plans the same runs again.
        let again = Plan::from_text(&ten.resolved_yaml(), "r.yaml", "t", &[]).unwrap();
        let ids = |p: &Plan| p.runs.iter().map(|r| r.id.clone()).collect::<Vec<_>>();
        assert_eq!(ids(&again), ids(&ten));
    }

    #[test]
    fn bad_distributions_are_refused_with_their_location_and_key_path() {
        let bad = |draw: &str| {
            let text = format!(
                "base: {{sim: {{duration: 1}}}}\nreplicates:\n  count: 3\n  draw:\n    {draw}\n"
            );
            Plan::from_text(&text, "t.yaml", "t", &[])
                .unwrap_err()
                .to_string()
        };
        let e = bad("robot.mass: {normal: {mean: 10, std: -1}}");
        assert!(
            e.contains("t.yaml:5:")
                && e.contains("replicates.draw.robot.mass")
                && e.contains("negative"),
            "{e}"
        );
        let e = bad("initial.offset: {uniform: {lo: [0, 0, 1], hi: [0, 0, 0]}}");
        assert!(
            e.contains("t.yaml:5:") && e.contains("replicates.draw.initial.offset"),
            "{e}"
        );
        // A key that cannot take the drawn value: a mass drawn negative.
        let e = bad("robot.mass: {uniform: {lo: -2, hi: -1}}");
        assert!(e.contains("t.yaml:5:") && e.contains("robot.mass"), "{e}");
        let e = bad("robot.nope: seed");
        assert!(e.contains("t.yaml:5:") && e.contains("robot.nope"), "{e}");
    }

    #[test]
    fn run_ids_are_stable_hex_and_follow_the_resolved_configuration() {
        // The id from the JSON tree is the id of the configuration's own
        // compact text (what it was before planning serialised once).
        let config = RunConfig::default().resolved();
        let text = serde_json::to_string(&config).unwrap();
        assert_eq!(serde_json::to_value(&config).unwrap().to_string(), text);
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
            p.runs[0].config().reference,
            crate::config::ReferenceConfig::Eight {
                size: 3.0,
                period: 20.0
            }
        );
        assert_eq!(
            p.runs[1].config().reference,
            crate::config::ReferenceConfig::Circle {
                speed: 0.5,
                radius: 2.0
            }
        );
        assert_eq!(p.runs[0].axes[0].as_deref(), Some(&serde_json::json!(20.0)));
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
        assert!(p.runs[0].config().controller.pd.is_none());
        assert_eq!(p.runs[0].axes, [None]);
        assert_eq!(
            p.runs[1].config().controller.pd.as_ref().unwrap().kp,
            [3.0; 3]
        );
        assert_eq!(p.runs[1].config().sim.duration, 2.0);
    }

    /// The base is a run configuration as written (issue 10 §5): a value
    /// that every cell overrides is checked all the same.
    #[test]
    fn the_base_as_written_is_checked_even_where_every_cell_overrides_it() {
        let err = Plan::from_text(
            "base:\n  sim: {dt: .nan}\ngrid:\n  sim.dt: [0.01]\n",
            "t.yaml",
            "t",
            &[],
        )
        .unwrap_err();
        assert_eq!(err.problems.len(), 1, "{err}");
        assert_eq!(err.problems[0].path, "base.sim.dt");
        assert_eq!(err.problems[0].location.unwrap().line, 2);
        assert!(err.problems[0].message.contains("finite"), "{err}");
        // A --set is part of the base as written.
        let err = Plan::from_text(
            "base: {}\ngrid:\n  robot.mass: [10.0]\n",
            "t.yaml",
            "t",
            &["robot.mass=-1".to_string()],
        )
        .unwrap_err();
        assert_eq!(err.problems[0].path, "--set robot.mass", "{err}");
        // A type error of the base as written, overridden by every cell.
        let err = Plan::from_text(
            "base:\n  robot: {mass: heavy}\ngrid:\n  robot.mass: [10.0, 12.0]\n",
            "t.yaml",
            "t",
            &[],
        )
        .unwrap_err();
        assert_eq!(err.problems[0].path, "base.robot.mass", "{err}");
        // The same base, valid, plans as before.
        assert_eq!(
            plan("base:\n  sim: {dt: 0.02}\ngrid:\n  sim.dt: [0.01]\n")
                .runs
                .len(),
            1
        );
    }
}
