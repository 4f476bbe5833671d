//! The report's analysis tables in markdown: the summary (mean and 95 %
//! interval per group), the pivot (mean ± std, rows by one axis, columns by
//! another), the best configuration per group, and the paired comparisons.

use std::fmt::Write as _;

use polars::prelude::*;

use super::paired::{VariantComparison, metric_direction};
use super::{N_DIVERGED, N_FAILED, N_OK, N_RUNS, Resolved, metric_column};
use crate::metrics::Metrics;
use crate::output::runs_table::cell_text;
use crate::output::text::{format_number, markdown_text};
use crate::stats::Direction;

/// `name [unit]` of a metric (the unit from [`Metrics::TABLE`]).
fn metric_title(metric: &str) -> String {
    match Metrics::metric(metric) {
        Some(m) => format!("`{metric}` [{}]", m.unit_text()),
        None => format!("`{metric}`"),
    }
}

/// Reads cells of the summary frame by column name.
struct Cells<'a>(&'a DataFrame);

impl Cells<'_> {
    fn text(&self, column: &str, row: usize) -> Option<String> {
        self.0
            .column(column)
            .ok()
            .and_then(|c| c.get(row).ok())
            .and_then(cell_text)
    }

    fn float(&self, column: &str, row: usize) -> Option<f64> {
        self.0
            .column(column)
            .ok()
            .and_then(|c| c.get(row).ok())
            .and_then(|v| v.extract::<f64>())
    }

    fn count(&self, column: &str, row: usize) -> u64 {
        self.0
            .column(column)
            .ok()
            .and_then(|c| c.get(row).ok())
            .and_then(|v| v.extract::<u64>())
            .unwrap_or(0)
    }

    /// The display values of `axes` in a row (None where null).
    fn key(&self, axes: &[String], row: usize) -> Vec<Option<String>> {
        axes.iter().map(|a| self.text(a, row)).collect()
    }

    /// `mean [lo, hi]` of a metric, the mean alone for n = 1, `-` for none.
    fn mean_ci(&self, metric: &str, row: usize) -> String {
        let mean = self.float(&metric_column(metric, "mean"), row);
        let lo = self.float(&metric_column(metric, "ci95_low"), row);
        let hi = self.float(&metric_column(metric, "ci95_high"), row);
        match (mean, lo, hi) {
            (Some(m), Some(l), Some(h)) => format!(
                "{} [{}, {}]",
                format_number(m),
                format_number(l),
                format_number(h)
            ),
            (Some(m), _, _) => format_number(m),
            _ => "-".into(),
        }
    }

    /// `mean ± std`, the mean alone for n = 1, `-` for none.
    fn mean_std(&self, metric: &str, row: usize) -> String {
        let mean = self.float(&metric_column(metric, "mean"), row);
        let std = self.float(&metric_column(metric, "std"), row);
        match (mean, std) {
            (Some(m), Some(s)) => format!("{} ± {}", format_number(m), format_number(s)),
            (Some(m), None) => format_number(m),
            _ => "-".into(),
        }
    }

    /// `8`, or `6 of 8 (2 diverged)` when some runs of the group are not ok.
    fn runs(&self, row: usize) -> String {
        let (n, ok) = (self.count(N_RUNS, row), self.count(N_OK, row));
        let (diverged, failed) = (self.count(N_DIVERGED, row), self.count(N_FAILED, row));
        if ok == n {
            return n.to_string();
        }
        let mut why = Vec::new();
        if diverged > 0 {
            why.push(format!("{diverged} diverged"));
        }
        if failed > 0 {
            why.push(format!("{failed} failed"));
        }
        format!("{ok} of {n} ({})", why.join(", "))
    }
}

fn header(md: &mut String, cells: &[String]) {
    let _ = writeln!(md, "| {} |", cells.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(cells.len()));
}

fn row(md: &mut String, cells: &[String]) {
    let _ = writeln!(md, "| {} |", cells.join(" | "));
}

fn shown(value: &Option<String>) -> String {
    value.as_deref().map_or_else(|| "-".into(), markdown_text)
}

/// The summary table's cells: header, rows, and the groups with diverged
/// or failed replicates (label, runs). `markdown` escapes the axis values.
#[allow(clippy::type_complexity)]
fn summary_cells(
    summary: &DataFrame,
    analysis: &Resolved,
    markdown: bool,
) -> (Vec<String>, Vec<Vec<String>>, Vec<(String, String)>) {
    let cells = Cells(summary);
    let mut head: Vec<String> = analysis
        .group_by
        .iter()
        .map(|a| {
            if markdown {
                format!("`{a}`")
            } else {
                a.clone()
            }
        })
        .collect();
    head.push("runs ok".into());
    head.extend(analysis.metrics.iter().map(|m| {
        let title = metric_title(m);
        let title = if markdown {
            title
        } else {
            title.replace('`', "")
        };
        format!("{title} mean [95 % CI]")
    }));
    let mut rows = Vec::new();
    let mut incomplete = Vec::new();
    for r in 0..summary.height() {
        let key = cells.key(&analysis.group_by, r);
        let mut line: Vec<String> = key
            .iter()
            .map(|v| {
                if markdown {
                    shown(v)
                } else {
                    v.clone().unwrap_or_else(|| "-".into())
                }
            })
            .collect();
        line.push(cells.runs(r));
        if cells.count(N_OK, r) < cells.count(N_RUNS, r) {
            incomplete.push((label(&analysis.group_by, &key), cells.runs(r)));
        }
        for m in &analysis.metrics {
            line.push(cells.mean_ci(m, r));
        }
        rows.push(line);
    }
    (head, rows, incomplete)
}

/// The summary table: a row per group with its axis values, the runs (ok
/// of all, and how many diverged or failed), and mean [95 % CI] of each
/// analysis metric; a sentence naming the groups with diverged or failed
/// replicates.
pub(crate) fn summary_table(md: &mut String, summary: &DataFrame, analysis: &Resolved) {
    let (head, rows, incomplete) = summary_cells(summary, analysis, true);
    header(md, &head);
    for line in &rows {
        row(md, line);
    }
    if incomplete.is_empty() {
        let _ = writeln!(md, "\nEvery run of every group is ok.");
    } else {
        let _ = writeln!(
            md,
            "\nGroups with diverged or failed replicates (their statistics are over the ok runs only):"
        );
        for (label, runs) in incomplete {
            let _ = writeln!(md, "- {label}: {runs}");
        }
    }
}

/// The summary table as aligned plain text (for a terminal), with a line
/// per group that lost replicates.
pub fn summary_text(summary: &DataFrame, analysis: &Resolved) -> String {
    let (head, rows, incomplete) = summary_cells(summary, analysis, false);
    let mut widths: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for line in &rows {
        for (w, cell) in widths.iter_mut().zip(line) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for line in std::iter::once(&head).chain(&rows) {
        let cells: Vec<String> = line
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect();
        let _ = writeln!(out, "  {}", cells.join("  ").trim_end());
    }
    for (label, runs) in incomplete {
        let _ = writeln!(out, "  not all ok: {label}: {runs}");
    }
    out
}

/// `axis=value, …` with short axis names (the last path segment), `variant`
/// shown as its value.
fn label(axes: &[String], key: &[Option<String>]) -> String {
    let parts: Vec<String> = axes
        .iter()
        .zip(key)
        .filter_map(|(a, v)| {
            let v = v.as_ref()?;
            Some(if a == "variant" {
                markdown_text(v)
            } else {
                format!(
                    "{}={}",
                    markdown_text(a.rsplit('.').next().unwrap_or(a)),
                    markdown_text(v)
                )
            })
        })
        .collect();
    if parts.is_empty() {
        "all runs".into()
    } else {
        parts.join(", ")
    }
}

/// Whether two keys agree wherever both have a value.
fn compatible(a: &[Option<String>], b: &[Option<String>]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| x.is_none() || y.is_none() || x == y)
}

/// The pivot: mean ± std of the pivot metric, a row per value of the rows
/// axis (with the other grouping axes, so no groups are pooled), a column
/// per value of the column axis. A group whose runs lack an axis (it does
/// not apply to them, e.g. η without the fuzzy term) fills every row that
/// agrees with it on the other axes.
pub(crate) fn pivot_table(md: &mut String, summary: &DataFrame, analysis: &Resolved) {
    let Some(super::ResolvedPivot {
        rows: rows_axis,
        columns: columns_axis,
        metric,
    }) = &analysis.pivot
    else {
        return;
    };
    let cells = Cells(summary);
    let mut row_axes: Vec<String> = rows_axis.iter().cloned().collect();
    row_axes.extend(
        analysis
            .group_by
            .iter()
            .filter(|a| *a != columns_axis && Some(*a) != rows_axis.as_ref())
            .cloned(),
    );
    let mut column_values: Vec<Option<String>> = Vec::new();
    let mut row_keys: Vec<Vec<Option<String>>> = Vec::new();
    for r in 0..summary.height() {
        let c = cells.text(columns_axis, r);
        if !column_values.contains(&c) {
            column_values.push(c);
        }
        let k = cells.key(&row_axes, r);
        if !row_keys.contains(&k) {
            row_keys.push(k);
        }
    }
    // A key with a null is dropped when a more specific key agrees with it.
    let specific = |k: &Vec<Option<String>>| {
        !row_keys.iter().any(|other| {
            other != k
                && compatible(k, other)
                && k.iter().zip(other).all(|(x, y)| x.is_some() <= y.is_some())
        })
    };
    let row_keys: Vec<Vec<Option<String>>> =
        row_keys.iter().filter(|k| specific(k)).cloned().collect();
    let rows_by = if row_axes.is_empty() {
        String::new()
    } else {
        let names: Vec<String> = row_axes.iter().map(|a| format!("`{a}`")).collect();
        format!("rows by {}, ", names.join(", "))
    };
    let _ = writeln!(
        md,
        "{} mean ± std (n − 1), {rows_by}columns by `{columns_axis}`:\n",
        metric_title(metric),
    );
    let mut head: Vec<String> = row_axes.iter().map(|a| format!("`{a}`")).collect();
    head.extend(column_values.iter().map(shown));
    header(md, &head);
    for key in &row_keys {
        let mut line: Vec<String> = key.iter().map(shown).collect();
        for c in &column_values {
            let matches: Vec<usize> = (0..summary.height())
                .filter(|&r| {
                    &cells.text(columns_axis, r) == c && compatible(&cells.key(&row_axes, r), key)
                })
                .collect();
            line.push(match matches.as_slice() {
                [r] => {
                    let mut text = cells.mean_std(metric, *r);
                    if cells.count(N_OK, *r) < cells.count(N_RUNS, *r) {
                        let _ = write!(text, " ({})", cells.runs(*r));
                    }
                    text
                }
                [] => "-".into(),
                _ => "(several groups)".into(),
            });
        }
        row(md, &line);
    }
}

/// The best configuration per combination of the `per` axes: the group
/// with the lowest (or, for a higher-is-better metric, highest) mean of the
/// metric among the groups where `over` applies, with its 95 % interval.
pub(crate) fn best_table(md: &mut String, summary: &DataFrame, analysis: &Resolved) {
    let (metric, over, per) = &analysis.best;
    let cells = Cells(summary);
    let mean_column = metric_column(metric, "mean");
    let lower = metric_direction(metric).0 == Direction::LowerIsBetter;
    let rest: Vec<String> = analysis
        .group_by
        .iter()
        .filter(|a| !per.contains(a))
        .cloned()
        .collect();
    let mut best: Vec<(Vec<Option<String>>, usize, f64)> = Vec::new();
    for r in 0..summary.height() {
        if over.as_ref().is_some_and(|o| cells.text(o, r).is_none()) {
            continue;
        }
        let Some(mean) = cells.float(&mean_column, r) else {
            continue;
        };
        let key = cells.key(per, r);
        match best.iter_mut().find(|(k, _, _)| *k == key) {
            Some(entry) => {
                if (lower && mean < entry.2) || (!lower && mean > entry.2) {
                    *entry = (key, r, mean);
                }
            }
            None => best.push((key, r, mean)),
        }
    }
    let what = match over {
        Some(o) => format!("the `{o}`"),
        None => "the configuration".into(),
    };
    let _ = writeln!(
        md,
        "{what} with the {} mean {}{}:\n",
        if lower { "lowest" } else { "highest" },
        metric_title(metric),
        if per.is_empty() {
            String::new()
        } else {
            format!(
                ", for each {}",
                per.iter()
                    .map(|p| format!("`{p}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let mut head: Vec<String> = per.iter().map(|a| format!("`{a}`")).collect();
    head.extend(rest.iter().map(|a| format!("best `{a}`")));
    head.push("mean [95 % CI]".into());
    head.push("runs ok".into());
    header(md, &head);
    for (key, r, _) in &best {
        let mut line: Vec<String> = key.iter().map(shown).collect();
        line.extend(cells.key(&rest, *r).iter().map(shown));
        line.push(cells.mean_ci(metric, *r));
        line.push(cells.runs(*r));
        row(md, &line);
    }
}

/// The paired comparisons: per group and metric, the variant minus the
/// reference over the paired replicates — mean difference [95 % CI],
/// relative change, Wilcoxon p and the verdict at α = 0.05.
pub(crate) fn comparisons_table(md: &mut String, comparisons: &[VariantComparison]) {
    let Some(first) = comparisons.first() else {
        return;
    };
    let _ = writeln!(
        md,
        "Each variant minus the reference `{}`, paired by replicate over the replicates where \
         both runs are ok: mean difference with its 95 % Student t interval, relative change \
         (mean difference / reference mean), two-sided Wilcoxon signed-rank p, and the verdict \
         at α = 0.05 (lower is better for every error metric; effort metrics only say higher \
         or lower).\n",
        markdown_text(&first.reference)
    );
    let mut head: Vec<String> = first.axes.iter().map(|(a, _)| format!("`{a}`")).collect();
    head.extend(
        [
            "variant",
            "metric",
            "pairs",
            "mean difference [95 % CI]",
            "relative change",
            "Wilcoxon p",
            "verdict",
        ]
        .map(String::from),
    );
    header(md, &head);
    let mut notes = Vec::new();
    for c in comparisons {
        let mut line: Vec<String> = c.axes.iter().map(|(_, v)| shown(v)).collect();
        line.push(markdown_text(&c.variant));
        line.push(format!("`{}`", c.metric));
        match &c.result {
            Ok(p) => {
                line.push(p.n_pairs().to_string());
                line.push(match (p.mean_difference(), p.ci95()) {
                    (Some(d), Some(ci)) => format!(
                        "{} [{}, {}]",
                        format_number(d),
                        format_number(ci.lo),
                        format_number(ci.hi)
                    ),
                    (Some(d), None) => format_number(d),
                    _ => "-".into(),
                });
                line.push(
                    p.relative_change
                        .map_or_else(|| "-".into(), |r| format!("{:+.1} %", 100.0 * r)),
                );
                line.push(p.p_value().map_or_else(|| "-".into(), format_p));
            }
            Err(why) => {
                line.extend(["0", "-", "-", "-"].map(String::from));
                notes.push(why.to_string());
            }
        }
        line.push(c.verdict_text().into());
        row(md, &line);
    }
    notes.dedup();
    for n in notes {
        let _ = writeln!(md, "\n- {}", markdown_text(&n));
    }
}

/// A p-value: three significant digits, scientific below 10⁻³.
fn format_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.3}")
    }
}
