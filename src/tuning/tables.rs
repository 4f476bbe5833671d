//! The files of a tune, in `DIR/<name>/search/`:
//!
//! - `trials.parquet`: one row per group × candidate: `variant`, the grid
//!   axes, `cell`, `candidate`, `iteration`, one typed column per searched
//!   dimension (`controller.pd.kp[0]`, …; null where it does not apply to
//!   the variant), `replicates` (evaluated), `n_ok`, `n_diverged`,
//!   `n_failed`, `mean`, `ci_low`, `ci_high` (the objective over the ok
//!   replicates, 95 % t interval), `status` (`alive`, `eliminated`),
//!   `eliminated_iteration`, `eliminated_after` (replicates raced),
//!   `best`.
//! - `tuned.parquet`: one row per group: the winner's values, its search
//!   score, its held-out score, and against the reference on the held-out
//!   replicates: `n_pairs`, `difference` (mean, other − reference) with
//!   its CI, `shift` (Hodges–Lehmann) with its CI, `p`, `p_adjusted`,
//!   `correction`, `family_size`, `verdict`.
//! - `holdout_runs.parquet`: the held-out runs, as `runs.parquet` lists runs.
//! - `best/<group>.yaml`: each winner as a run configuration `simulate`
//!   takes (replicate 0 of the search; the tuned values in its header).

use std::path::PathBuf;

use polars::prelude::*;

use super::{TuneError, TuneReport, Tuned};
use crate::atomic::write_bytes_replacing;
use crate::experiment::Plan;
use crate::output::parquet::{Codec, write_frame};
use crate::results::{HOLDOUT_TABLE, Layout, TRIALS_TABLE, TUNED_TABLE};
use crate::search::{DimensionValue, Score};

/// Write every table and winner file; their paths.
pub(super) fn write_all(
    plan: &Plan,
    report: &TuneReport,
    holdout: &DataFrame,
    with_cell: bool,
) -> Result<Vec<PathBuf>, TuneError> {
    let dir = &report.dir;
    let mut files = Vec::new();
    let write = |name: &str, frame: PolarsResult<DataFrame>| -> Result<PathBuf, TuneError> {
        let path = dir.join(name);
        let error = |message: String| TuneError::Write {
            path: path.clone(),
            message,
        };
        let frame = frame.map_err(|e| error(e.to_string()))?;
        let mut bytes = Vec::new();
        write_frame(&frame, &mut bytes, Codec::Snappy).map_err(|e| error(e.to_string()))?;
        write_bytes_replacing(&path, &bytes).map_err(|e| error(e.to_string()))?;
        Ok(path)
    };
    files.push(write(TRIALS_TABLE, trials_frame(plan, &report.tuned))?);
    files.push(write(TUNED_TABLE, tuned_frame(plan, report))?);
    files.push(write(HOLDOUT_TABLE, Ok(holdout.clone()))?);
    files.extend(write_best(plan, report, with_cell)?);
    Ok(files)
}

/// Every dimension name over the groups, in first-appearance order, and
/// whether it is a choice.
fn dimension_names(tuned: &[Tuned]) -> Vec<(String, bool)> {
    let mut out: Vec<(String, bool)> = Vec::new();
    for t in tuned {
        for d in t.group.space.dimensions() {
            if !out.iter().any(|(n, _)| *n == d.name) {
                out.push((d.name, d.choice));
            }
        }
    }
    out
}

/// A column of JSON values, typed: Int64 when every value is an integer,
/// Float64 when every one is a number, Boolean, else String (the JSON text).
fn json_column(name: &str, values: &[Option<serde_json::Value>]) -> Column {
    let present = || values.iter().flatten();
    if present().all(|v| v.is_i64()) {
        Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.as_ref().and_then(|v| v.as_i64()))
                .collect::<Vec<_>>(),
        )
    } else if present().all(|v| v.is_number()) {
        Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.as_ref().and_then(|v| v.as_f64()))
                .collect::<Vec<_>>(),
        )
    } else if present().all(|v| v.is_boolean()) {
        Column::new(
            name.into(),
            values
                .iter()
                .map(|v| v.as_ref().and_then(|v| v.as_bool()))
                .collect::<Vec<_>>(),
        )
    } else {
        Column::new(
            name.into(),
            values
                .iter()
                .map(|v| {
                    v.as_ref()
                        .map(|v| v.as_str().map_or_else(|| v.to_string(), String::from))
                })
                .collect::<Vec<_>>(),
        )
    }
}

/// Every dimension's name and value at a candidate of group `t`.
fn named_values(t: &Tuned, point: &crate::search::Point) -> Vec<(String, serde_json::Value)> {
    t.group
        .space
        .dimensions()
        .into_iter()
        .zip(t.group.space.dimension_values(point))
        .map(|(d, v)| {
            let value = match v {
                DimensionValue::Number(x) => serde_json::json!(x),
                DimensionValue::Choice(c) => c,
            };
            (d.name, value)
        })
        .collect()
}

/// One typed column per dimension of any group (`tuned`'s order), from
/// each row's named values (null where a row's group lacks the dimension).
fn dimension_columns(tuned: &[Tuned], rows: &[Vec<(String, serde_json::Value)>]) -> Vec<Column> {
    dimension_names(tuned)
        .into_iter()
        .map(|(name, _)| {
            let values: Vec<Option<serde_json::Value>> = rows
                .iter()
                .map(|row| row.iter().find(|(n, _)| *n == name).map(|(_, v)| v.clone()))
                .collect();
            json_column(&name, &values)
        })
        .collect()
}

/// Columns shared by both tables: variant, grid axes, cell.
fn group_columns(plan: &Plan, rows: &[&Tuned]) -> Vec<Column> {
    let mut columns = Vec::new();
    if plan.has_variants() {
        columns.push(Column::new(
            "variant".into(),
            rows.iter()
                .map(|t| t.group.variant.clone())
                .collect::<Vec<_>>(),
        ));
    }
    if let Some(first) = rows.first() {
        for (i, (name, _)) in first.group.axes.iter().enumerate() {
            let values: Vec<Option<serde_json::Value>> =
                rows.iter().map(|t| t.group.axes[i].1.clone()).collect();
            columns.push(json_column(name, &values));
        }
    }
    columns.push(Column::new(
        "cell".into(),
        rows.iter().map(|t| t.group.cell as u64).collect::<Vec<_>>(),
    ));
    columns
}

fn score_columns(prefix: &str, scores: &[Option<Score>]) -> Vec<Column> {
    let col = |name: &str, f: &dyn Fn(&Score) -> Option<f64>| {
        Column::new(
            format!("{prefix}{name}").into(),
            scores
                .iter()
                .map(|s| s.as_ref().and_then(f))
                .collect::<Vec<_>>(),
        )
    };
    let count = |name: &str, f: &dyn Fn(&Score) -> usize| {
        Column::new(
            format!("{prefix}{name}").into(),
            scores
                .iter()
                .map(|s| s.as_ref().map(|s| f(s) as u64))
                .collect::<Vec<_>>(),
        )
    };
    vec![
        count("replicates", &|s| s.n),
        count("n_ok", &|s| s.n - s.n_not_ok()),
        count("n_diverged", &|s| s.n_diverged),
        count("n_failed", &|s| s.n_failed),
        col("mean", &|s| s.mean),
        col("ci_low", &|s| s.ci95.map(|c| c.lo)),
        col("ci_high", &|s| s.ci95.map(|c| c.hi)),
    ]
}

fn trials_frame(plan: &Plan, tuned: &[Tuned]) -> PolarsResult<DataFrame> {
    let mut rows: Vec<(&Tuned, usize)> = Vec::new();
    for t in tuned {
        rows.extend((0..t.candidates.len()).map(|c| (t, c)));
    }
    let groups: Vec<&Tuned> = rows.iter().map(|(t, _)| *t).collect();
    let mut columns = group_columns(plan, &groups);
    columns.push(Column::new(
        "candidate".into(),
        rows.iter().map(|(_, c)| *c as u64).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "iteration".into(),
        rows.iter()
            .map(|(t, c)| t.candidates[*c].iteration)
            .collect::<Vec<_>>(),
    ));
    let values: Vec<Vec<(String, serde_json::Value)>> = rows
        .iter()
        .map(|(t, c)| named_values(t, &t.candidates[*c].point))
        .collect();
    columns.extend(dimension_columns(tuned, &values));
    let scores: Vec<Option<Score>> = rows
        .iter()
        .map(|(t, c)| Some(t.candidates[*c].score()))
        .collect();
    columns.extend(score_columns("", &scores));
    columns.push(Column::new(
        "status".into(),
        rows.iter()
            .map(|(t, c)| {
                if t.candidates[*c].eliminated.is_some() {
                    "eliminated"
                } else {
                    "alive"
                }
            })
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "eliminated_iteration".into(),
        rows.iter()
            .map(|(t, c)| t.candidates[*c].eliminated.map(|e| e.iteration))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "eliminated_after".into(),
        rows.iter()
            .map(|(t, c)| t.candidates[*c].eliminated.map(|e| e.after_replicates))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "best".into(),
        rows.iter()
            .map(|(t, c)| t.winner == Some(*c))
            .collect::<Vec<_>>(),
    ));
    DataFrame::new(rows.len(), columns)
}

/// The comparison of group `t` against the reference, when there is one.
pub(super) fn comparison_of<'a>(
    report: &'a TuneReport,
    t: &Tuned,
) -> Option<&'a crate::output::summary::VariantComparison> {
    let variant = t.group.variant.as_deref()?;
    report.comparisons.iter().find(|c| {
        c.variant == variant
            && c.axes.len() == t.group.axes.len()
            && c.axes
                .iter()
                .zip(&t.group.axes)
                .all(|((_, a), (_, b))| match (a, b) {
                    (Some(a), Some(b)) => same_value(a, b),
                    (None, None) => true,
                    _ => false,
                })
    })
}

/// Does a comparison's axis value stand for this JSON value?
fn same_value(a: &crate::output::summary::KeyValue, b: &serde_json::Value) -> bool {
    use crate::output::summary::KeyValue;
    match a {
        KeyValue::Bool(x) => b.as_bool() == Some(*x),
        KeyValue::Int(x) => b.as_f64() == Some(*x as f64),
        KeyValue::Float(x) => b.as_f64() == Some(*x),
        KeyValue::Text(x) => match b.as_str() {
            Some(s) => s == x,
            None => serde_json::to_string(b).is_ok_and(|t| t == *x),
        },
    }
}

fn tuned_frame(plan: &Plan, report: &TuneReport) -> PolarsResult<DataFrame> {
    let rows: Vec<&Tuned> = report.tuned.iter().collect();
    let mut columns = group_columns(plan, &rows);
    let values: Vec<Vec<(String, serde_json::Value)>> = rows
        .iter()
        .map(|t| {
            t.winner
                .map(|w| named_values(t, &t.candidates[w].point))
                .unwrap_or_default()
        })
        .collect();
    columns.extend(dimension_columns(&report.tuned, &values));
    columns.push(Column::new(
        "search_runs".into(),
        rows.iter().map(|t| t.spent).collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "candidates".into(),
        rows.iter()
            .map(|t| t.candidates.len() as u64)
            .collect::<Vec<_>>(),
    ));
    let search: Vec<Option<Score>> = rows
        .iter()
        .map(|t| t.winner.map(|w| t.candidates[w].score()))
        .collect();
    columns.extend(score_columns("search_", &search));
    let held: Vec<Option<Score>> = rows.iter().map(|t| Some(t.holdout_score())).collect();
    columns.extend(score_columns("holdout_", &held));
    let comparisons: Vec<Option<&crate::output::summary::VariantComparison>> =
        rows.iter().map(|t| comparison_of(report, t)).collect();
    let effect = |f: &dyn Fn(&crate::output::summary::Effects) -> Option<f64>| -> Vec<Option<f64>> {
        comparisons
            .iter()
            .map(|c| c.and_then(|c| c.result.as_ref().ok()).and_then(f))
            .collect()
    };
    columns.push(Column::new(
        "reference".into(),
        comparisons
            .iter()
            .map(|c| c.map(|c| c.reference.clone()))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "n_pairs".into(),
        effect(&|e| Some(e.paired.n_pairs() as f64))
            .into_iter()
            .map(|v| v.map(|v| v as u64))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "difference".into(),
        effect(&|e| e.paired.mean_difference()),
    ));
    columns.push(Column::new(
        "difference_ci_low".into(),
        effect(&|e| e.paired.ci95().map(|c| c.lo)),
    ));
    columns.push(Column::new(
        "difference_ci_high".into(),
        effect(&|e| e.paired.ci95().map(|c| c.hi)),
    ));
    columns.push(Column::new(
        "shift".into(),
        effect(&|e| e.shift.as_ref().map(|s| s.estimate)),
    ));
    columns.push(Column::new("p".into(), effect(&|e| e.paired.p_value())));
    columns.push(Column::new(
        "p_adjusted".into(),
        comparisons
            .iter()
            .map(|c| c.and_then(|c| c.adjusted.p))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "correction".into(),
        comparisons
            .iter()
            .map(|c| c.map(|c| c.correction.name()))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "family_size".into(),
        comparisons
            .iter()
            .map(|c| c.map(|c| c.family_size as u64))
            .collect::<Vec<_>>(),
    ));
    columns.push(Column::new(
        "verdict".into(),
        comparisons
            .iter()
            .map(|c| c.map(|c| c.verdict_text()))
            .collect::<Vec<_>>(),
    ));
    DataFrame::new(rows.len(), columns)
}

/// `best/<group>.yaml` for every group with a winner (or with nothing to
/// search: its configuration as written).
fn write_best(
    plan: &Plan,
    report: &TuneReport,
    with_cell: bool,
) -> Result<Vec<PathBuf>, TuneError> {
    let layout = Layout::new(report.dir.parent().unwrap_or(&report.dir));
    let dir = layout.best_dir();
    let deriver = plan.deriver();
    let mut files = Vec::new();
    for t in &report.tuned {
        let (base, cell) = t.group.base(plan, 0);
        let Ok(run) = deriver.run(base, Some(cell), &t.values) else {
            continue;
        };
        let mut header = format!(
            "# The tuned best of {} ({} of {}), found by `neurointerface tune` ({} search, \
             {} runs, seed {}),\n# as a run configuration `simulate` takes: search replicate 0 \
             of the file's `replicates:`.\n",
            t.group.label(with_cell),
            report.objective,
            plan.file(),
            report.method.name(),
            t.spent,
            plan.search().map_or(0, |s| s.seed),
        );
        for (key, value) in &t.values {
            header.push_str(&format!("# tuned: {key} = {value}\n"));
        }
        if t.values.is_empty() {
            header
                .push_str("# nothing was searched: no key of the space applies to this variant\n");
        }
        if let Some(score) = t.winner.map(|w| t.candidates[w].score()) {
            header.push_str(&format!(
                "# search score: mean {} over {} replicates ({} not ok)\n",
                score.mean.map_or("—".into(), |m| format!("{m:.6e}")),
                score.n,
                score.n_not_ok()
            ));
        }
        let body = serde_yaml_ng::to_string(run.config()).map_err(|e| TuneError::Write {
            path: dir.clone(),
            message: e.to_string(),
        })?;
        let path = dir.join(format!("{}.yaml", t.group.label(with_cell)));
        write_bytes_replacing(&path, format!("{header}{body}").as_bytes()).map_err(|e| {
            TuneError::Write {
                path: path.clone(),
                message: e.to_string(),
            }
        })?;
        files.push(path);
    }
    Ok(files)
}
