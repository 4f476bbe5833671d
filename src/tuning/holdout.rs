//! The held-out check: each group's winner re-run on the `holdout`
//! replicates (the file's `replicates:` with the holdout's count and seed,
//! [`Plan::with_replicates`]), and the tuned variants compared with the
//! reference variant's tuned best on them, pair by pair, with the
//! statistics of `analysis` ([`compare_variants`]: signed-rank p adjusted
//! over the family, Hodges–Lehmann shift, divergence counts).

use polars::prelude::DataFrame;

use super::groups::{grid_axes, groups};
use super::{TuneError, TuneObserver, Tuned, derive_into, outcome_of};
use crate::experiment::{Plan, PlannedRun, SearchSpec};
use crate::output::runs_table::{RunRow, TableShape, runs_frame};
use crate::output::summary::{ComparisonSpec, VariantComparison, compare_variants};
use crate::runner::{Evaluator, run_row};

/// The held-out runs and what they say.
pub(super) struct HoldoutResult {
    /// Reference vs every other variant, per grid cell.
    pub(super) comparisons: Vec<VariantComparison>,
    /// The reference variant.
    pub(super) reference: Option<String>,
    /// Runs executed now and reused.
    pub(super) executed: usize,
    pub(super) reused: usize,
    /// The held-out runs as a `runs.parquet` frame (grid axes only).
    pub(super) records: DataFrame,
}

pub(super) fn run_holdout(
    plan: &Plan,
    search: &SearchSpec,
    evaluator: &Evaluator,
    tuned: &mut [Tuned],
    metric: usize,
    observer: &dyn TuneObserver,
) -> Result<HoldoutResult, TuneError> {
    let count = search.holdout.count;
    let held = plan.with_replicates(count, search.holdout.seed)?;
    let held_groups = groups(&held, search, count);
    let deriver = held.deriver();
    let mut runs: Vec<PlannedRun> = Vec::new();
    let mut by_id = Default::default();
    let mut slots: Vec<Vec<Option<usize>>> = Vec::with_capacity(tuned.len());
    for t in tuned.iter() {
        let Some(g) = held_groups
            .iter()
            .find(|h| h.variant == t.group.variant && h.cell == t.group.cell)
        else {
            slots.push(Vec::new());
            continue;
        };
        slots.push(
            (0..count)
                .map(|r| {
                    let (base, cell) = g.base(&held, r);
                    derive_into(
                        &deriver,
                        base,
                        cell,
                        &t.values,
                        Some(r),
                        &mut runs,
                        &mut by_id,
                    )
                })
                .collect(),
        );
    }
    observer.stage(&format!(
        "held-out check: {} winners × {count} fresh replicates ({} runs)",
        tuned.len(),
        runs.len()
    ));
    let derived = held.with_runs(runs);
    let (records, executed) = evaluator.run(&derived, observer)?;
    for (t, slots) in tuned.iter_mut().zip(&slots) {
        t.holdout = slots
            .iter()
            .map(|s| match s {
                Some(i) => outcome_of(&records[*i], metric),
                None => crate::search::Outcome::Failed,
            })
            .collect();
    }
    // One row per group × replicate (runs shared by two groups, e.g. two
    // variants whose winners coincide, appear under each).
    let axes = grid_axes(plan);
    let axis_names: Vec<String> = axes.iter().map(|(_, a)| a.clone()).collect();
    let group_axes: Vec<Vec<Option<std::sync::Arc<serde_json::Value>>>> = tuned
        .iter()
        .map(|t| {
            t.group
                .axes
                .iter()
                .map(|(_, v)| v.clone().map(std::sync::Arc::new))
                .collect()
        })
        .collect();
    let mut rows: Vec<RunRow<'_>> = Vec::new();
    for ((t, slots), axes) in tuned.iter().zip(&slots).zip(&group_axes) {
        for (r, s) in slots.iter().enumerate() {
            if let Some(i) = s {
                let index = rows.len();
                rows.push(run_row(
                    &records[*i],
                    index,
                    t.group.variant.as_deref(),
                    Some(r as u32),
                    axes,
                ));
            }
        }
    }
    let shape = TableShape {
        axis_names: &axis_names,
        variants: plan.has_variants(),
        replicates: true,
    };
    let table_error = |e: polars::prelude::PolarsError| TuneError::Write {
        path: evaluator.dir().join(crate::results::HOLDOUT_TABLE),
        message: e.to_string(),
    };
    let frame = runs_frame(shape, &rows).map_err(table_error)?;
    let names = plan.variant_names();
    let reference = plan
        .analysis()
        .reference
        .clone()
        .or_else(|| names.first().map(|s| s.to_string()));
    let comparisons = match &reference {
        Some(reference) if plan.has_variants() => {
            let metrics = [search.objective.clone()];
            let spec = ComparisonSpec {
                group_by: &axis_names,
                reference,
                metrics: &metrics,
                correction: plan.analysis().correction,
                margins: &plan.analysis().margin,
            };
            compare_variants(&frame, &spec).map_err(table_error)?
        }
        _ => Vec::new(),
    };
    Ok(HoldoutResult {
        comparisons,
        reference: reference.filter(|_| plan.has_variants()),
        executed,
        reused: derived.runs.len() - executed,
        records: frame,
    })
}
