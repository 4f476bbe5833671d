//! The best configuration per combination of the `best.per` axes (issue 20
//! §5): every group of the summary with those `per` values is a candidate,
//! including groups where the `over` axis does not apply (a variant without
//! the term `over` tunes). The best is the one with the best mean; it is
//! compared with the runner-up, paired by replicate (mean difference with
//! its t interval, Hodges–Lehmann shift with its interval, Wilcoxon p
//! adjusted over the table's rows), and with a margin every candidate
//! within it of the best is a tie.

use polars::prelude::*;

use super::GroupRows;
use super::keys::KeyValue;
use super::paired::metric_direction;
use super::{N_OK, N_RUNS, Resolved, metric_column};
use crate::output::runs_table::{REPLICATE, STATUS};
use crate::stats::{
    ALPHA, BestVsRunnerUp, Correction, Direction, StatsError, adjust_p_values, best_vs_runner_up,
};

/// What the best table was asked for, resolved.
pub type BestSpecResolved = (String, Option<String>, Vec<String>);

/// The best configuration of one combination of the `per` axes.
#[derive(Debug, Clone, PartialEq)]
pub struct BestEntry {
    /// The values of the `per` axes.
    pub per: Vec<Option<KeyValue>>,
    /// Rows of the summary that were candidates (in summary order).
    pub candidates: Vec<usize>,
    /// Candidates left out of the ranking because some of their runs
    /// diverged or failed (while others had every run ok).
    pub unstable: Vec<usize>,
    /// The summary row of the best.
    pub best: usize,
    /// The summary row of the runner-up, when there are two candidates.
    pub runner_up: Option<usize>,
    /// best − runner-up, paired by replicate.
    pub versus: Option<Result<BestVsRunnerUp, StatsError>>,
    /// The Wilcoxon p of best − runner-up, adjusted over the rows of the table.
    pub p_adjusted: Option<f64>,
    /// The correction used for `p_adjusted`.
    pub correction: Correction,
    /// With a margin: the other candidates shown equivalent to the best
    /// within it (summary rows).
    pub ties: Vec<usize>,
}

/// The best per combination of `analysis.best`'s `per` axes, from the
/// summary (`summary`, over the cells) and the cells (`cells`) it was made
/// of, in the order the combinations first appear in the summary.
///
/// Summary row g is group g of the cells by `analysis.group_by`
/// ([`summarize`](super::summarize)'s grouping).
pub fn best_entries(
    cells: &DataFrame,
    summary: &DataFrame,
    analysis: &Resolved,
) -> PolarsResult<Vec<BestEntry>> {
    let groups = GroupRows::group(cells, &analysis.group_by)?;
    best_entries_of_groups(cells, summary, &groups, analysis)
}

/// [`best_entries`] with the cells' groups already known: `groups.rows(g)`
/// are the cells of summary row g.
pub(crate) fn best_entries_of_groups(
    cells: &DataFrame,
    summary: &DataFrame,
    groups: &GroupRows,
    analysis: &Resolved,
) -> PolarsResult<Vec<BestEntry>> {
    let (metric, _over, per) = &analysis.best;
    let mean_column = metric_column(metric, "mean");
    if summary.height() < 2 || summary.column(&mean_column).is_err() {
        return Ok(Vec::new());
    }
    let direction = metric_direction(metric).0;
    let margin = analysis
        .margin
        .iter()
        .find(|(m, _)| m == metric)
        .map(|(_, d)| *d);
    let means: Vec<Option<f64>> = summary
        .column(&mean_column)?
        .cast(&DataType::Float64)?
        .f64()?
        .iter()
        .collect();
    let count = |name: &str| -> PolarsResult<Vec<u64>> {
        Ok(summary
            .column(name)?
            .cast(&DataType::UInt64)?
            .u64()?
            .iter()
            .map(|v| v.unwrap_or(0))
            .collect())
    };
    let (n_runs, n_ok) = (count(N_RUNS)?, count(N_OK)?);
    if groups.len() != summary.height() {
        polars_bail!(ComputeError: "{} groups of cells for {} summary rows", groups.len(), summary.height());
    }
    let values: Vec<Option<f64>> = cells
        .column(metric)?
        .cast(&DataType::Float64)?
        .f64()?
        .iter()
        .collect();
    let ok: Vec<bool> = cells
        .column(STATUS)?
        .str()?
        .iter()
        .map(|s| s == Some("ok"))
        .collect();
    let replicates: Option<Vec<Option<i64>>> = match cells.column(REPLICATE) {
        Ok(c) => Some(c.cast(&DataType::Int64)?.i64()?.iter().collect()),
        Err(_) => None,
    };
    // The (replicate, value) of each cell of a summary group.
    let sample = |summary_row: usize| -> PolarsResult<Vec<(u32, f64)>> {
        let mut out = Vec::new();
        for row in groups.rows(summary_row).iter().map(|&r| r as usize) {
            let replicate = match &replicates {
                None => 0,
                Some(r) => match r[row].and_then(|r| u32::try_from(r).ok()) {
                    Some(r) => r,
                    None => continue,
                },
            };
            let v = values[row].filter(|_| ok[row]).unwrap_or(f64::NAN);
            out.push((replicate, v));
        }
        Ok(out)
    };
    // Candidates by combination of the per axes, in summary order.
    let by_per = GroupRows::group(summary, per)?;
    let better = |a: f64, b: f64| match direction {
        Direction::LowerIsBetter => a < b,
        Direction::HigherIsBetter => a > b,
    };
    let mut entries = Vec::new();
    for g in 0..by_per.len() {
        let candidates: Vec<usize> = by_per.rows(g).iter().map(|&r| r as usize).collect();
        let with_mean: Vec<usize> = candidates
            .iter()
            .copied()
            .filter(|&r| means[r].is_some())
            .collect();
        if with_mean.is_empty() {
            continue;
        }
        let stable: Vec<usize> = with_mean
            .iter()
            .copied()
            .filter(|&r| n_ok[r] == n_runs[r])
            .collect();
        let (mut ranked, unstable) = if stable.is_empty() {
            (with_mean.clone(), Vec::new())
        } else {
            // Not stable: some replicate diverged or failed (a test per row,
            // not a search of `stable`: linear in the groups).
            let unstable = with_mean
                .iter()
                .copied()
                .filter(|&r| n_ok[r] != n_runs[r])
                .collect();
            (stable, unstable)
        };
        // Stable: equal means keep summary order.
        ranked.sort_by(|&a, &b| {
            let (x, y) = (means[a].unwrap_or(f64::NAN), means[b].unwrap_or(f64::NAN));
            if better(x, y) {
                std::cmp::Ordering::Less
            } else if better(y, x) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        let best = ranked[0];
        let runner_up = ranked.get(1).copied();
        let best_sample = sample(best)?;
        let versus = match runner_up {
            Some(r) => Some(best_vs_runner_up(
                &best_sample,
                &sample(r)?,
                direction,
                ALPHA,
                margin,
            )),
            None => None,
        };
        let mut ties = Vec::new();
        if margin.is_some() {
            for &other in &ranked[1..] {
                let tie =
                    best_vs_runner_up(&best_sample, &sample(other)?, direction, ALPHA, margin);
                if tie.is_ok_and(|t| t.is_tie()) {
                    ties.push(other);
                }
            }
        }
        entries.push(BestEntry {
            per: per
                .iter()
                .map(|a| Ok(KeyValue::of(summary.column(a)?.get(best)?)))
                .collect::<PolarsResult<_>>()?,
            candidates,
            unstable,
            best,
            runner_up,
            versus,
            p_adjusted: None,
            correction: analysis.correction,
            ties,
        });
    }
    let raw: Vec<Option<f64>> = entries
        .iter()
        .map(|e| match &e.versus {
            Some(Ok(v)) => v.comparison.p_value(),
            _ => None,
        })
        .collect();
    if let Ok(adjusted) = adjust_p_values(&raw, analysis.correction) {
        for (e, p) in entries.iter_mut().zip(adjusted.adjusted) {
            e.p_adjusted = p;
        }
    }
    Ok(entries)
}
