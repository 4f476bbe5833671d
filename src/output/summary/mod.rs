//! The summary of an experiment's runs (issue 9 §2–4): the runs of
//! `runs.parquet` grouped by the grouping axes, with per-group counts and,
//! per metric, n, mean, std, standard error, the 95 % Student t interval of
//! the mean, median, min and max (`summary.parquet`); paired comparisons of
//! each variant with a reference variant (`comparisons.parquet`); and the
//! markdown tables of the report (summary, pivot, best configuration,
//! comparisons).
//!
//! | concept | items | file |
//! |---|---|---|
//! | what to summarise and how (the `analysis:` section, resolved) | [`Analysis`], [`Resolved`] | `analysis.rs` |
//! | the grouped table | [`summarize`], column names | `mod.rs` |
//! | variant vs reference | [`compare_variants`] → [`VariantComparison`] | `paired.rs` |
//! | markdown | summary table, pivot, best, comparisons | `markdown.rs` |
//!
//! Diverged and failed runs have no metrics: they are counted (`n_diverged`,
//! `n_failed`), never averaged in. The statistics and their assumptions are
//! those of [`crate::stats`] (the interval is computed with
//! [`crate::stats::mean_interval`], i.e. [`crate::stats::t_critical`], so
//! it equals [`crate::stats::describe`]'s).

use std::path::{Path, PathBuf};

use polars::prelude::*;

mod analysis;
mod best;
mod keys;
mod markdown;
mod paired;

pub use analysis::{
    Analysis, AnalysisError, BestSpec, HeatmapSpec, PivotSpec, PlotsSpec, Resolved, ResolvedPivot,
};
use best::best_entries_of_groups;
pub use best::{BestEntry, BestSpecResolved, best_entries};
pub use keys::KeyValue;
pub use markdown::summary_text;
pub(crate) use markdown::{
    best_table, comparisons_table, pivot_table, summary_table, verdicts_list,
};
pub use paired::{
    Adjusted, ComparisonSpec, Effects, MetricVerdict, Unpaired, VariantComparison,
    compare_variants, comparisons_frame, metric_direction,
};

use super::cells_table::cells_frame_of;
use super::provenance::{TableTrust, read_table, write_table_file};
use super::runs_table::{READ_HINT, RUN_INDEX, STATUS, VARIANT};
use crate::metrics::Metrics;
use crate::output::text::markdown_text;
use crate::results::Layout;
use crate::stats::describe;

/// Column: runs in the group (every status).
pub const N_RUNS: &str = "n_runs";
/// Column: runs with status `ok`.
pub const N_OK: &str = "n_ok";
/// Column: runs with status `diverged`.
pub const N_DIVERGED: &str = "n_diverged";
/// Column: runs with status `failed`.
pub const N_FAILED: &str = "n_failed";

/// The statistics of each metric M, as the suffix of the column `M_<stat>`:
/// `n` (UInt32, runs with a value), `mean`, `std` (n − 1 in the
/// denominator), `se` (std/√n), `ci95_low`, `ci95_high` (x̄ ∓ t_{0.975, n−1}
/// se), `median`, `min`, `max` (Float64; null without values, and std, se
/// and the interval null for n < 2).
pub const STATISTICS: [&str; 9] = [
    "n",
    "mean",
    "std",
    "se",
    "ci95_low",
    "ci95_high",
    "median",
    "min",
    "max",
];

/// The column of statistic `stat` (one of [`STATISTICS`]) of `metric`.
pub fn metric_column(metric: &str, stat: &str) -> String {
    format!("{metric}_{stat}")
}

pub use super::runs_table::axis_columns;

/// The metric columns of a `runs.parquet` frame, in docs/model.md §12 order.
pub fn metric_columns(runs: &DataFrame) -> Vec<&'static str> {
    Metrics::NAMES
        .into_iter()
        .filter(|m| runs.column(m).is_ok())
        .collect()
}

/// Name of the constant key used when there is no grouping axis (one group).
const ALL: &str = "__all__";

/// The summary table: one row per group of `runs` (a `runs.parquet` frame)
/// by the columns `group_by`, in the order the groups first appear (run
/// order). Columns: the grouping axes (names and types as in `runs`), then
/// [`N_RUNS`], [`N_OK`], [`N_DIVERGED`], [`N_FAILED`] (UInt32), then for
/// every metric column of `runs` (docs/model.md §12 order) the [`STATISTICS`]
/// columns. With no grouping axis every run is one group.
///
/// The grouping and the counts are polars' eager group-by (stable: groups
/// in first-appearance order). The statistics of each group's values are
/// [`describe`]'s, on the rows polars grouped, so they are the same bits
/// as a direct call and on every machine: polars' own mean and std are
/// uncompensated sums, up to 1.5·10⁻¹⁴ relative off `describe` on groups
/// with a large common offset (measured with the test
/// `statistics_equal_stats_describe_bit_for_bit_on_random_groups`, which
/// now asserts equal bits).
pub fn summarize(runs: &DataFrame, group_by: &[String]) -> PolarsResult<DataFrame> {
    Ok(summarize_grouped(runs, group_by)?.0)
}

/// The rows of each group of a grouping, in one flat list (at a million
/// groups of one run, two allocations instead of a million): group g's
/// rows are `members[starts[g]..starts[g + 1]]`, ascending, and the groups
/// are in the order they first appear.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct GroupRows {
    starts: Vec<usize>,
    members: Vec<IdxSize>,
}

impl GroupRows {
    fn of(groups: &GroupPositions, rows: usize) -> Self {
        let mut starts: Vec<usize> = Vec::with_capacity(groups.len() + 1);
        let mut members: Vec<IdxSize> = Vec::with_capacity(rows);
        starts.push(0);
        for g in groups.iter() {
            match g {
                GroupsIndicator::Idx((_, idx)) => members.extend_from_slice(idx),
                GroupsIndicator::Slice([first, len]) => members.extend(first..first + len),
            }
            starts.push(members.len());
        }
        Self { starts, members }
    }

    /// The groups of `frame` by the columns `keys` ([`summarize`]'s
    /// grouping: polars' stable group-by); with no key, one group of every
    /// row (none of an empty frame).
    pub(crate) fn group(frame: &DataFrame, keys: &[String]) -> PolarsResult<Self> {
        if keys.is_empty() {
            let rows = IdxSize::try_from(frame.height())
                .map_err(|_| polars_err!(ComputeError: "{} rows", frame.height()))?;
            let starts = if rows == 0 {
                vec![0]
            } else {
                vec![0, rows as usize]
            };
            return Ok(Self {
                starts,
                members: (0..rows).collect(),
            });
        }
        let grouped = frame.group_by_stable(keys.iter().map(String::as_str))?;
        Ok(Self::of(grouped.get_groups(), frame.height()))
    }

    /// Number of groups.
    pub(crate) fn len(&self) -> usize {
        self.starts.len() - 1
    }

    /// The rows of group `g` (ascending).
    pub(crate) fn rows(&self, g: usize) -> &[IdxSize] {
        &self.members[self.starts[g]..self.starts[g + 1]]
    }

    /// Every group's rows, in group order.
    fn iter(&self) -> impl Iterator<Item = &[IdxSize]> {
        self.starts.windows(2).map(|w| &self.members[w[0]..w[1]])
    }
}

/// [`summarize`], with the rows of each of its groups (summary row g's
/// are `GroupRows::rows(g)` of `runs`).
pub(crate) fn summarize_grouped(
    runs: &DataFrame,
    group_by: &[String],
) -> PolarsResult<(DataFrame, GroupRows)> {
    let status = runs.column(STATUS)?.str()?.clone();
    let indicator = |name: &str, value: &str| -> PolarsResult<Column> {
        let flags = status.equal(value).into_column();
        Ok(flags.cast(&DataType::UInt32)?.with_name(name.into()))
    };
    let metrics = metric_columns(runs);
    let mut columns: Vec<Column> = Vec::new();
    for key in group_by {
        columns.push(runs.column(key)?.clone());
    }
    let keys: Vec<String> = if group_by.is_empty() {
        columns.push(Column::new(ALL.into(), vec![0u32; runs.height()]));
        vec![ALL.to_string()]
    } else {
        group_by.to_vec()
    };
    columns.push(indicator(N_OK, "ok")?);
    columns.push(indicator(N_DIVERGED, "diverged")?);
    columns.push(indicator(N_FAILED, "failed")?);
    let frame = DataFrame::new(runs.height(), columns)?;
    let grouped = frame.group_by_stable(keys.iter().map(String::as_str))?;
    let n_keys = keys.len();
    // Polars' eager aggregations are marked deprecated in favour of the lazy
    // API, whose feature doubles the clean release build (NOTES.md).
    #[allow(deprecated)]
    let counts = grouped.clone().select([N_OK, N_DIVERGED, N_FAILED]).sum()?;
    let groups = grouped.get_groups();
    let height = counts.height();
    let mut out: Vec<Column> = if group_by.is_empty() {
        Vec::new()
    } else {
        counts.columns()[..n_keys].to_vec()
    };
    out.push(Column::new(
        N_RUNS.into(),
        groups
            .group_count()
            .iter()
            .map(|v| v.unwrap_or(0))
            .collect::<Vec<u32>>(),
    ));
    for (i, name) in [N_OK, N_DIVERGED, N_FAILED].iter().enumerate() {
        let c = counts.columns()[n_keys + i].cast(&DataType::UInt32)?;
        out.push(c.with_name((*name).into()));
    }
    let group_rows = GroupRows::of(groups, runs.height());
    // The previous metric's `n` column, which the next one's may equal.
    let mut last_n: Option<Column> = None;
    for m in &metrics {
        let values: Vec<Option<f64>> = runs
            .column(m)?
            .cast(&DataType::Float64)?
            .f64()?
            .iter()
            .collect();
        // Built in their final form (a value and a validity bit a row).
        let mut stats: [PrimitiveChunkedBuilder<Float64Type>; 8] = std::array::from_fn(|k| {
            PrimitiveChunkedBuilder::new(metric_column(m, STATISTICS[k + 1]).into(), height)
        });
        let mut any_value = [false; 8];
        let mut n = Vec::with_capacity(height);
        let mut sample = Vec::new();
        for (g, group) in group_rows.iter().enumerate() {
            sample.clear();
            sample.extend(group.iter().filter_map(|&r| values[r as usize]));
            let summary = describe(&sample)
                .map_err(|e| polars_err!(ComputeError: "{m}, group {}: {e}", g + 1))?;
            n.push(sample.len() as u32);
            let row: [Option<f64>; 8] = match summary {
                None => [None; 8],
                Some(s) => [
                    Some(s.mean),
                    s.std,
                    s.std_error,
                    s.ci95.map(|c| c.lo),
                    s.ci95.map(|c| c.hi),
                    Some(s.median),
                    Some(s.min),
                    Some(s.max),
                ],
            };
            for ((column, any), value) in stats.iter_mut().zip(&mut any_value).zip(row) {
                *any |= value.is_some();
                column.append_option(value);
            }
        }
        drop(values);
        let n = Column::new(metric_column(m, STATISTICS[0]).into(), n);
        let n = shared_if_equal(n, last_n.iter());
        last_n = Some(n.clone());
        out.push(n);
        let first_stat = out.len();
        for ((stat, column), any) in STATISTICS[1..].iter().zip(stats).zip(any_value) {
            let name: PlSmallStr = metric_column(m, stat).into();
            // A statistic null in every group (the std of groups of one
            // run, a metric that never applies) is one null, not a value
            // a row: at a million groups, 8 MB less a column. It reads,
            // writes and hashes as the values would.
            let column = if any {
                shared_if_equal(column.finish().into_column(), out[first_stat..].iter())
            } else {
                Column::full_null(name, height, &DataType::Float64)
            };
            out.push(column);
        }
    }
    Ok((DataFrame::new(height, out)?, group_rows))
}

/// `column`, or, where one of `earlier` holds the same values bit for bit
/// (nulls in the same rows), a copy of that one under `column`'s name,
/// which shares its buffers: in groups of one run the mean, median, min
/// and max are one column, and so are the metrics' `n`, which at a million
/// groups would otherwise take 8 MB (4 for `n`) each. The values, and so
/// what is written and hashed, are the same either way. Full-null columns
/// (already one value) are never compared.
fn shared_if_equal<'c>(column: Column, mut earlier: impl Iterator<Item = &'c Column>) -> Column {
    let same = |a: &Column, b: &Column| -> bool {
        if a.dtype() != b.dtype() || a.len() != b.len() || b.as_scalar_column().is_some() {
            return false;
        }
        match a.dtype() {
            DataType::Float64 => match (a.f64(), b.f64()) {
                (Ok(a), Ok(b)) => a
                    .iter()
                    .zip(b.iter())
                    .all(|(x, y)| x.map(f64::to_bits) == y.map(f64::to_bits)),
                _ => false,
            },
            DataType::UInt32 => match (a.u32(), b.u32()) {
                (Ok(a), Ok(b)) => a.iter().eq(b.iter()),
                _ => false,
            },
            _ => false,
        }
    };
    match earlier.find(|e| same(&column, e)) {
        Some(e) => e.clone().with_name(column.name().clone()),
        None => column,
    }
}

/// Why a summary file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {message}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// The cause.
    pub message: String,
}

/// Write a frame as Parquet at `path`, atomically, through the one writer
/// of every table (`write_frame`: strings as `large_string`), with its
/// content digest and `records`, the records digest of the runs table it
/// was computed from (`output::provenance`). Not forced
/// to the disk (as `runs.parquet`, which it is computed from: both are
/// rewritten by the next `run` or `report`; see
/// `atomic::write_bytes_replacing`), streamed ([`write_table_file`]).
pub(crate) fn write_table(
    frame: &DataFrame,
    path: &Path,
    records: Option<&str>,
) -> Result<(), WriteError> {
    let fail = |message: String| WriteError {
        path: path.to_path_buf(),
        message,
    };
    write_table_file(path, frame, records).map_err(|e| fail(e.to_string()))
}

/// Why an experiment's results could not be summarised.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// `runs.parquet` is missing or unreadable, or polars failed.
    #[error("cannot read {}: {message} ({READ_HINT})", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The analysis names something the results lack.
    #[error("{file}: {message}")]
    Analysis {
        /// The experiment file of the results.
        file: String,
        /// What is wrong.
        message: AnalysisError,
    },
    /// A table could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// The summary of an experiment's results: what the report and `run` show.
#[derive(Debug, Clone)]
pub struct Summaries {
    /// The analysis with its defaults filled in.
    pub analysis: Resolved,
    /// The runs expanded to the cells of the plan (`cells.parquet`): one
    /// row per cell, the row of the run that serves it with the cell's own
    /// variant and replicate. The runs themselves for results written
    /// before `cells.parquet` existed.
    pub cells: DataFrame,
    /// The summary table ([`summarize`] of the cells), as written to
    /// `summary.parquet`.
    pub summary: DataFrame,
    /// The paired comparisons of the analysis metrics (empty without a
    /// reference), their p-values adjusted over all of them.
    pub comparisons: Vec<VariantComparison>,
    /// The best configuration per combination of the `best.per` axes.
    pub best: Vec<BestEntry>,
    /// Variants whose every cell is served by the same run as an earlier
    /// variant's: (variant, the earlier one).
    pub identical: Vec<(String, String)>,
}

/// Summarise the results in `results_dir` as `analysis` says: writes
/// `summary.parquet` and `comparisons.parquet` next to `runs.parquet`
/// (replacing them) and returns the tables. The statistics are over the
/// cells of the plan (`cells.parquet`), so a run merged as a duplicate
/// serves each cell it stands for.
pub fn summarize_results(
    results_dir: &Path,
    analysis: &Analysis,
) -> Result<Summaries, SummaryError> {
    let layout = Layout::new(results_dir);
    let table = layout.runs_table();
    let read_at = |path: &Path| {
        let path = path.to_path_buf();
        move |e: PolarsError| SummaryError::Read {
            path: path.clone(),
            message: e.to_string(),
        }
    };
    let read = read_at(&table);
    let (runs, trust) = read_table(&table).map_err(read_at(&table))?;
    // The summaries carry the records digest of the table they summarise.
    let records = match &trust {
        TableTrust::Intact { records } => records.clone(),
        _ => None,
    };
    let cells_path = layout.cells_table();
    let cells = if cells_path.exists() {
        let map = super::parquet::read_parquet(&cells_path).map_err(read_at(&cells_path))?;
        cells_frame_of(&runs, &map).map_err(read_at(&cells_path))?
    } else {
        runs.clone()
    };
    let resolved = analysis
        .resolve(&cells)
        .map_err(|message| SummaryError::Analysis {
            file: layout.experiment_file().display().to_string(),
            message,
        })?;
    let (summary, groups) = summarize_grouped(&cells, &resolved.group_by).map_err(&read)?;
    write_table(&summary, &layout.summary_table(), records.as_deref())?;
    let comparisons = match &resolved.reference {
        Some(reference) => compare_variants(
            &cells,
            &ComparisonSpec {
                group_by: &resolved.group_by,
                reference,
                metrics: &resolved.metrics,
                correction: resolved.correction,
                margins: &resolved.margin,
            },
        )
        .map_err(&read)?,
        None => Vec::new(),
    };
    let path = layout.comparisons_table();
    if comparisons.is_empty() {
        // No stale table from an earlier analysis.
        let _ = std::fs::remove_file(&path);
    } else {
        write_table(
            &comparisons_frame(&comparisons).map_err(&read)?,
            &path,
            records.as_deref(),
        )?;
    }
    let best = best_entries_of_groups(&cells, &summary, &groups, &resolved).map_err(&read)?;
    drop(groups);
    let identical = identical_variants(&cells).map_err(&read)?;
    Ok(Summaries {
        analysis: resolved,
        cells,
        summary,
        comparisons,
        best,
        identical,
    })
}

/// Variants of the cell frame whose cells (in cell order) are served by
/// the same runs as an earlier variant's: (variant, the earlier one).
fn identical_variants(cells: &DataFrame) -> PolarsResult<Vec<(String, String)>> {
    let (Ok(variants), Ok(runs)) = (cells.column(VARIANT), cells.column(RUN_INDEX)) else {
        return Ok(Vec::new());
    };
    let variants = variants.str()?;
    let runs = runs.cast(&DataType::UInt64)?;
    let mut names: Vec<String> = Vec::new();
    let mut runs_of: Vec<Vec<Option<u64>>> = Vec::new();
    for (v, r) in variants.iter().zip(runs.u64()?.iter()) {
        let Some(v) = v else { continue };
        let at = match names.iter().position(|n| n == v) {
            Some(at) => at,
            None => {
                names.push(v.to_string());
                runs_of.push(Vec::new());
                names.len() - 1
            }
        };
        runs_of[at].push(r);
    }
    let mut out = Vec::new();
    for b in 0..names.len() {
        if let Some(a) = (0..b).find(|&a| runs_of[a] == runs_of[b]) {
            out.push((names[b].clone(), names[a].clone()));
        }
    }
    Ok(out)
}

/// The analysis sections of the report, in markdown: the headline
/// verdicts, summary, pivot, best configuration, paired comparisons.
pub(crate) fn analysis_markdown(s: &Summaries) -> String {
    use std::fmt::Write as _;
    let mut md = String::new();
    if !s.comparisons.is_empty() {
        let _ = writeln!(md, "## Verdicts\n");
        verdicts_list(&mut md, &s.comparisons);
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "## Summary\n\nCells grouped by {}; per group the cells whose run is ok of all \
         (diverged and failed runs are counted, never averaged), and the mean of each metric \
         over the ok runs with its 95 % Student t confidence interval. A run that several \
         cells share (merged as a duplicate, e.g. a variant that does not depend on a drawn \
         key) counts once for each cell it serves. Every statistic (n, mean, std, SE, CI, \
         median, min, max) of every metric is in `summary.parquet`.\n",
        if s.analysis.group_by.is_empty() {
            "nothing (one group)".to_string()
        } else {
            s.analysis
                .group_by
                .iter()
                .map(|a| format!("`{a}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    for (b, a) in &s.identical {
        let _ = writeln!(
            md,
            "Variant `{}` has the same runs as `{}` (its settings resolve to the same \
             configurations); it is listed under its own name.\n",
            markdown_text(b),
            markdown_text(a)
        );
    }
    summary_table(&mut md, &s.summary, &s.analysis);
    if s.analysis.pivot.is_some() {
        let _ = writeln!(md, "\n## Pivot\n");
        pivot_table(&mut md, &s.summary, &s.analysis);
    }
    if !s.best.is_empty() {
        let _ = writeln!(md, "\n## Best configuration\n");
        best_table(&mut md, &s.summary, &s.analysis, &s.best);
    }
    if !s.comparisons.is_empty() {
        let _ = writeln!(md, "\n## Paired comparisons\n");
        comparisons_table(&mut md, &s.comparisons);
        let _ = writeln!(md, "\nAlso in `comparisons.parquet`.");
    }
    md
}

#[cfg(test)]
mod tests;
