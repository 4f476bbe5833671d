//! The best configuration per combination of the `best.per` axes (issue 20
//! §5): every group of the summary with those `per` values is a candidate,
//! including groups where the `over` axis does not apply (a variant without
//! the term `over` tunes). The best is the one with the best mean; it is
//! compared with the runner-up, paired by replicate (mean difference with
//! its t interval, Hodges–Lehmann shift with its interval, Wilcoxon p
//! adjusted over the table's rows), and with a margin every candidate
//! within it of the best is a tie.

use std::collections::HashMap;

use polars::prelude::*;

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

/// The exact key of `axes` in row `row` of `frame`.
fn key_of(frame: &DataFrame, axes: &[String], row: usize) -> PolarsResult<Vec<Option<String>>> {
    axes.iter()
        .map(|a| Ok(KeyValue::of(frame.column(a)?.get(row)?).map(|v| v.exact())))
        .collect()
}

/// The best per combination of `analysis.best`'s `per` axes, from the
/// summary (`summary`, over the cells) and the cells (`cells`) it was made
/// of, in the order the combinations first appear in the summary.
pub fn best_entries(
    cells: &DataFrame,
    summary: &DataFrame,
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
    // The (replicate, value) of each summary group, from the cells.
    let mut rows_of: HashMap<Vec<Option<String>>, Vec<usize>> = HashMap::new();
    for row in 0..cells.height() {
        rows_of
            .entry(key_of(cells, &analysis.group_by, row)?)
            .or_default()
            .push(row);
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
    let sample = |summary_row: usize| -> PolarsResult<Vec<(u32, f64)>> {
        let key = key_of(summary, &analysis.group_by, summary_row)?;
        let mut out = Vec::new();
        for &row in rows_of.get(&key).map_or(&[][..], Vec::as_slice) {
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
    let mut order: Vec<Vec<Option<String>>> = Vec::new();
    let mut by_per: HashMap<Vec<Option<String>>, Vec<usize>> = HashMap::new();
    for row in 0..summary.height() {
        let key = key_of(summary, per, row)?;
        if !by_per.contains_key(&key) {
            order.push(key.clone());
        }
        by_per.entry(key).or_default().push(row);
    }
    let better = |a: f64, b: f64| match direction {
        Direction::LowerIsBetter => a < b,
        Direction::HigherIsBetter => a > b,
    };
    let mut entries = Vec::new();
    for key in &order {
        let candidates = by_per[key].clone();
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
