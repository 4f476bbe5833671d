//! The report's analysis tables in markdown: the summary (mean and 95 %
//! interval per group), the pivot (mean ± std, rows by one axis, columns by
//! another), the best configuration per group, and the paired comparisons.

use std::fmt::Write as _;

use polars::prelude::*;

use std::collections::HashMap;

use super::best::BestEntry;
use super::keys::KeyValue;
use super::paired::{VariantComparison, axis_digits, metric_direction, percent};
use super::{N_DIVERGED, N_FAILED, N_OK, N_RUNS, Resolved, metric_column};
use crate::metrics::Metrics;
use crate::output::runs_table::{cell_text_digits, column_digits};
use crate::output::text::{
    DEFAULT_DIGITS, TABLE_ROW_LIMIT, best_and_worst, cut_note, format_number, markdown_text,
};
use crate::stats::{ALPHA, Correction, Direction, Interval, RelativeSet};

/// `name [unit]` of a metric (the unit from [`Metrics::TABLE`]).
fn metric_title(metric: &str) -> String {
    match Metrics::metric(metric) {
        Some(m) => format!("`{metric}` [{}]", m.unit_text()),
        None => format!("`{metric}`"),
    }
}

/// Reads cells of the summary frame by column name; the float values of
/// an axis column print with as many digits as tell its values apart.
struct Cells<'a>(&'a DataFrame, HashMap<String, usize>);

impl<'a> Cells<'a> {
    /// The frame, with the digits of each of its `axes`.
    fn new(frame: &'a DataFrame, axes: &[String]) -> Self {
        let digits = axes
            .iter()
            .map(|a| (a.clone(), column_digits(frame, a)))
            .collect();
        Self(frame, digits)
    }

    fn text(&self, column: &str, row: usize) -> Option<String> {
        let sig = self.1.get(column).copied().unwrap_or(DEFAULT_DIGITS);
        self.0
            .column(column)
            .ok()
            .and_then(|c| c.get(row).ok())
            .and_then(|v| cell_text_digits(v, sig))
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
    let cells = Cells::new(summary, &analysis.group_by);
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
    // More than TABLE_ROW_LIMIT groups: the best and worst by the first
    // analysis metric's mean.
    let metric = analysis
        .metrics
        .first()
        .map(String::as_str)
        .unwrap_or_default();
    let means = summary
        .column(&format!("{metric}_mean"))
        .ok()
        .and_then(|c| c.cast(&DataType::Float64).ok())
        .and_then(|c| c.f64().ok().map(|c| c.iter().collect::<Vec<_>>()))
        .unwrap_or_default();
    let higher = metric_direction(metric).0 == Direction::HigherIsBetter;
    let shown = best_and_worst(rows.len(), |i| means.get(i).copied().flatten(), higher);
    if let Some(shown) = &shown {
        let by = format!("mean {}", markdown_text(metric));
        md.push_str(&cut_note(
            rows.len(),
            "group",
            shown.len(),
            higher,
            &by,
            crate::results::SUMMARY_TABLE,
        ));
        md.push('\n');
    }
    header(md, &head);
    match &shown {
        Some(shown) => shown.iter().for_each(|&i| row(md, &rows[i])),
        None => rows.iter().for_each(|line| row(md, line)),
    }
    if incomplete.is_empty() {
        let _ = writeln!(md, "\nEvery run of every group is ok.");
    } else {
        let _ = writeln!(
            md,
            "\nGroups with diverged or failed replicates (their statistics are over the ok runs only):"
        );
        for (label, runs) in incomplete.iter().take(TABLE_ROW_LIMIT) {
            let _ = writeln!(md, "- {label}: {runs}");
        }
        if incomplete.len() > TABLE_ROW_LIMIT {
            let _ = writeln!(
                md,
                "- and {} more groups (`summary.parquet`: `n_diverged`, `n_failed`)",
                incomplete.len() - TABLE_ROW_LIMIT
            );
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
    let cells = Cells::new(summary, &analysis.group_by);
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

/// `estimate [lo, hi]` with [`format_number`], the estimate alone without
/// an interval, `-` without either.
fn with_interval(estimate: Option<f64>, interval: Option<Interval>) -> String {
    match (estimate, interval) {
        (Some(e), Some(ci)) => format!(
            "{} [{}, {}]",
            format_number(e),
            format_number(ci.lo),
            format_number(ci.hi)
        ),
        (Some(e), None) => format_number(e),
        _ => "-".into(),
    }
}

/// A relative change as a signed percentage.
fn signed_percent(r: f64) -> String {
    format!("{:+.1} %", 100.0 * r)
}

/// `+8.7 % [+2.1, +15.3 %]`, `+8.7 % (CI unbounded)`, `-`.
fn relative_text(estimate: Option<f64>, set: Option<RelativeSet>) -> String {
    let Some(e) = estimate else {
        return "-".into();
    };
    match set {
        Some(RelativeSet::Bounded(ci)) => format!(
            "{} [{:+.1}, {:+.1} %]",
            signed_percent(e),
            100.0 * ci.lo,
            100.0 * ci.hi
        ),
        Some(RelativeSet::Outside { .. }) | Some(RelativeSet::All) => {
            format!("{} (CI unbounded)", signed_percent(e))
        }
        None => signed_percent(e),
    }
}

/// The name of a correction in sentences.
fn correction_words(c: Correction) -> &'static str {
    match c {
        Correction::Holm => "Holm's method (family-wise error rate)",
        Correction::Bh => "Benjamini–Hochberg (false discovery rate)",
        Correction::None => "no correction (each p on its own)",
    }
}

/// A row label of a summary group: its `axes` values (`-` groups left out).
fn group_label(cells: &Cells<'_>, axes: &[String], row: usize) -> String {
    label(axes, &cells.key(axes, row))
}

/// The best configuration per combination of the `per` axes
/// ([`BestEntry`]): best and runner-up with their means and 95 %
/// intervals, the paired difference best − runner-up (mean with its t
/// interval, Hodges–Lehmann shift with its interval, Wilcoxon p adjusted
/// over the table's rows), and the ties within a margin.
pub(crate) fn best_table(
    md: &mut String,
    summary: &DataFrame,
    analysis: &Resolved,
    entries: &[BestEntry],
) {
    let (metric, over, per) = &analysis.best;
    let Some(first) = entries.first() else {
        return;
    };
    let cells = Cells::new(summary, &analysis.group_by);
    let rest: Vec<String> = analysis
        .group_by
        .iter()
        .filter(|a| !per.contains(a))
        .cloned()
        .collect();
    let lower = metric_direction(metric).0 == Direction::LowerIsBetter;
    let margin = analysis
        .margin
        .iter()
        .find(|(m, _)| m == metric)
        .map(|(_, d)| *d);
    let per_words = if per.is_empty() {
        "Over the whole experiment".to_string()
    } else {
        format!(
            "For each {}",
            per.iter()
                .map(|p| format!("`{p}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let over_words = match over {
        Some(o) => format!(
            ", including those where `{o}` does not apply (`-`: a configuration that does not \
             depend on it)"
        ),
        None => String::new(),
    };
    let _ = writeln!(
        md,
        "{per_words}, every configuration of the summary is a candidate ({} in the first \
         row{over_words}); the best has the {} mean {}. A configuration with a diverged or \
         failed replicate is ranked only when every candidate has one. The runner-up is the \
         next best; best − runner-up is paired by replicate: mean difference with its 95 % t \
         interval, Hodges–Lehmann shift with its 95 % signed-rank interval, and the Wilcoxon p \
         adjusted by {} over the {} rows of this table.{}\n",
        first.candidates.len(),
        if lower { "lowest" } else { "highest" },
        metric_title(metric),
        correction_words(first.correction),
        entries.len(),
        match margin {
            Some(d) => format!(
                " Ties: candidates shown within ±{} of the best (two one-sided tests).",
                percent(d)
            ),
            None => String::new(),
        }
    );
    let mut head: Vec<String> = per.iter().map(|a| format!("`{a}`")).collect();
    head.extend(
        [
            "best",
            "mean [95 % CI]",
            "runs ok",
            "runner-up",
            "runner-up mean [95 % CI]",
            "best − runner-up [95 % CI]",
            "shift (HL) [95 % CI]",
            "p adjusted",
            "verdict",
        ]
        .map(String::from),
    );
    if entries.len() > TABLE_ROW_LIMIT {
        let _ = writeln!(
            md,
            "The first {TABLE_ROW_LIMIT} of the {} combinations of the `best.per` axes are \
             shown, in summary order; the summary table (`summary.parquet`) has every \
             configuration.\n",
            entries.len()
        );
    }
    header(md, &head);
    for e in entries.iter().take(TABLE_ROW_LIMIT) {
        let sig: Vec<usize> = per
            .iter()
            .map(|a| cells.1.get(a).copied().unwrap_or(DEFAULT_DIGITS))
            .collect();
        let mut line: Vec<String> = e
            .per
            .iter()
            .zip(&sig)
            .map(|(v, &s)| {
                v.as_ref()
                    .map_or_else(|| "-".into(), |v| markdown_text(&v.text(s)))
            })
            .collect();
        line.push(group_label(&cells, &rest, e.best));
        line.push(cells.mean_ci(metric, e.best));
        line.push(cells.runs(e.best));
        match e.runner_up {
            Some(r) => {
                line.push(group_label(&cells, &rest, r));
                line.push(cells.mean_ci(metric, r));
            }
            None => line.extend(["-", "-"].map(String::from)),
        }
        match &e.versus {
            Some(Ok(v)) => {
                line.push(with_interval(
                    v.comparison.mean_difference(),
                    v.comparison.ci95(),
                ));
                line.push(with_interval(
                    v.shift.as_ref().map(|s| s.estimate),
                    v.shift
                        .as_ref()
                        .and_then(|s| s.interval)
                        .map(|i| i.interval),
                ));
                line.push(e.p_adjusted.map_or_else(|| "-".into(), format_p));
            }
            Some(Err(why)) => {
                line.extend(["-", "-"].map(String::from));
                line.push(markdown_text(&why.to_string()));
            }
            None => line.extend(["-", "-", "-"].map(String::from)),
        }
        let ties: Vec<String> = e
            .ties
            .iter()
            .map(|&t| group_label(&cells, &rest, t))
            .collect();
        let verdict = match (&e.versus, e.p_adjusted) {
            _ if !ties.is_empty() => format!(
                "tie within ±{}: {}",
                margin.map_or_else(String::new, percent),
                ties.join("; ")
            ),
            (None, _) => "the only candidate".into(),
            (Some(Ok(v)), Some(p)) if p < ALPHA && v.comparison.mean_difference().is_some() => {
                "better than the runner-up".into()
            }
            (Some(Ok(v)), _) if v.comparison.n_pairs() < 2 => "too few pairs".into(),
            _ => "not distinguishable from the runner-up".into(),
        };
        line.push(verdict);
        row(md, &line);
        if !e.unstable.is_empty() {
            let names: Vec<String> = e
                .unstable
                .iter()
                .map(|&u| format!("{} ({})", group_label(&cells, &rest, u), cells.runs(u)))
                .collect();
            let _ = writeln!(md, "| | not ranked: {} |", names.join("; "));
        }
    }
}

/// The family of the comparisons in words: `36 comparisons (…); p adjusted
/// by Holm's method …`.
pub(crate) fn family_sentence(comparisons: &[VariantComparison]) -> String {
    let Some(first) = comparisons.first() else {
        return String::new();
    };
    let with_margin = comparisons.iter().filter(|c| c.margin.is_some()).count();
    format!(
        "{} paired comparisons with a p-value form the family (every group × variant × metric \
         below); p adjusted by {}, verdicts at α = {ALPHA} on the adjusted p.{}",
        first.family_size,
        correction_words(first.correction),
        if with_margin > 0 {
            format!(
                " The {with_margin} comparisons with a margin form a second family for the \
                 equivalence and beyond-the-margin tests, adjusted the same way."
            )
        } else {
            String::new()
        }
    )
}

/// The axis values of a comparison, each with the digits that tell the
/// comparisons' groups apart.
fn comparison_axes(c: &VariantComparison, digits: &[usize]) -> Vec<String> {
    c.axes
        .iter()
        .zip(digits)
        .map(|((_, v), &sig)| {
            v.as_ref()
                .map_or_else(|| "-".into(), |v: &KeyValue| markdown_text(&v.text(sig)))
        })
        .collect()
}

/// `8/8 vs 8/8 ok`, or with divergences `5/8 (3 diverged) vs 8/8 ok`.
fn outcomes_text(c: &VariantComparison) -> String {
    let Some(d) = &c.divergence else {
        return "-".into();
    };
    let n = d.n();
    let side = |o: &crate::stats::OutcomeCounts| {
        let mut s = format!("{}/{n}", o.ok);
        let mut why = Vec::new();
        if o.diverged > 0 {
            why.push(format!("{} diverged", o.diverged));
        }
        if o.failed > 0 {
            why.push(format!("{} failed", o.failed));
        }
        if !why.is_empty() {
            let _ = write!(s, " ({})", why.join(", "));
        }
        s
    };
    format!("{} vs {} ok", side(&d.variant), side(&d.reference))
}

/// The paired comparisons: per group and metric, the variant minus the
/// reference over the paired replicates — outcomes of both arms, mean
/// difference [95 % t CI], Hodges–Lehmann shift [95 % CI], relative change
/// [95 % Fieller CI], Wilcoxon p, adjusted p, and the verdict.
pub(crate) fn comparisons_table(md: &mut String, comparisons: &[VariantComparison]) {
    let Some(first) = comparisons.first() else {
        return;
    };
    let _ = writeln!(
        md,
        "Each variant minus the reference `{}`, paired by replicate (common random numbers) \
         over the replicates where both runs are ok. Mean difference with its 95 % Student t \
         interval; shift: the Hodges–Lehmann estimate (median of the Walsh averages, the \
         effect the signed-rank test is about) with its 95 % interval from the signed-rank \
         distribution (exact where the p is exact); relative change: mean difference / \
         reference mean with its 95 % Fieller interval; p: two-sided Wilcoxon signed-rank. {} \
         The verdict's direction is the shift's (lower is better for every error metric; \
         effort metrics only say higher or lower). A variant that diverged more or less often \
         than the reference over the paired replicates says so in its verdict, whatever its \
         metric p (exact McNemar p in `comparisons.parquet`).\n",
        markdown_text(&first.reference),
        family_sentence(comparisons)
    );
    let digits = axis_digits(comparisons);
    let mut head: Vec<String> = first.axes.iter().map(|(a, _)| format!("`{a}`")).collect();
    head.extend(
        [
            "variant",
            "metric",
            "pairs",
            "runs ok (variant vs reference)",
            "mean difference [95 % CI]",
            "shift (HL) [95 % CI]",
            "relative change [95 % CI]",
            "p",
            "p adjusted",
            "verdict",
        ]
        .map(String::from),
    );
    // Past TABLE_ROW_LIMIT comparisons: the most decisive (smallest
    // adjusted p) first, the rest in comparisons.parquet.
    let mut shown: Vec<&VariantComparison> = comparisons.iter().collect();
    if shown.len() > TABLE_ROW_LIMIT {
        shown.sort_by(|a, b| {
            let p = |c: &VariantComparison| c.adjusted.p.unwrap_or(f64::INFINITY);
            p(a).total_cmp(&p(b))
        });
        shown.truncate(TABLE_ROW_LIMIT);
        let _ = writeln!(
            md,
            "{} comparisons: the {TABLE_ROW_LIMIT} with the smallest adjusted p are shown; \
             every one is in `comparisons.parquet`.\n",
            comparisons.len()
        );
    }
    header(md, &head);
    let mut notes = Vec::new();
    for c in shown {
        let mut line = comparison_axes(c, &digits);
        line.push(markdown_text(&c.variant));
        line.push(format!("`{}`", c.metric));
        match &c.result {
            Ok(e) => {
                line.push(e.paired.n_pairs().to_string());
                line.push(outcomes_text(c));
                line.push(with_interval(e.paired.mean_difference(), e.paired.ci95()));
                line.push(with_interval(
                    e.shift.as_ref().map(|s| s.estimate),
                    e.shift
                        .as_ref()
                        .and_then(|s| s.interval)
                        .map(|i| i.interval),
                ));
                line.push(relative_text(
                    e.paired.relative_change,
                    e.relative.as_ref().and_then(|r| r.set),
                ));
                line.push(e.paired.p_value().map_or_else(|| "-".into(), format_p));
                line.push(c.adjusted.p.map_or_else(|| "-".into(), format_p));
            }
            Err(why) => {
                line.push("0".into());
                line.push(outcomes_text(c));
                line.extend(["-", "-", "-", "-", "-"].map(String::from));
                notes.push(why.to_string());
            }
        }
        line.push(markdown_text(&c.verdict_text()));
        row(md, &line);
    }
    notes.dedup();
    for n in notes {
        let _ = writeln!(md, "\n- {}", markdown_text(&n));
    }
}

/// The headline: for the first analysis metric, one line per comparison
/// with its verdict, relative change and shift with their intervals, raw
/// and adjusted p, and the outcomes of both arms.
pub(crate) fn verdicts_list(md: &mut String, comparisons: &[VariantComparison]) {
    let Some(first) = comparisons.first() else {
        return;
    };
    let metric = &first.metric;
    let digits = axis_digits(comparisons);
    let unit = Metrics::metric(metric)
        .map(|m| m.unit_text())
        .unwrap_or_default();
    let _ = writeln!(
        md,
        "{} of each variant against `{}`. {}\n",
        metric_title(metric),
        markdown_text(&first.reference),
        family_sentence(comparisons)
    );
    let of_metric: Vec<&VariantComparison> =
        comparisons.iter().filter(|c| &c.metric == metric).collect();
    // Past TABLE_ROW_LIMIT: the best and worst by the relative change.
    let higher = metric_direction(metric).0 == Direction::HigherIsBetter;
    let relative = |i: usize| {
        of_metric[i]
            .result
            .as_ref()
            .ok()
            .and_then(|e| e.paired.relative_change)
    };
    let picked = best_and_worst(of_metric.len(), relative, higher);
    if let Some(picked) = &picked {
        let _ = writeln!(
            md,
            "{} comparisons: the {} with the best relative change and the {} with the worst \
             (or none) are shown; every one is in `comparisons.parquet`.\n",
            of_metric.len(),
            picked.len() / 2,
            picked.len() - picked.len() / 2
        );
    }
    let listed: Vec<&VariantComparison> = match &picked {
        Some(picked) => picked.iter().map(|&i| of_metric[i]).collect(),
        None => of_metric.clone(),
    };
    for c in listed {
        let where_: Vec<String> = c
            .axes
            .iter()
            .zip(comparison_axes(c, &digits))
            .filter(|((_, v), _)| v.is_some())
            .map(|((a, _), text)| {
                format!(
                    "{}={text}",
                    markdown_text(a.rsplit('.').next().unwrap_or(a))
                )
            })
            .collect();
        let mut text = format!(
            "- {}**{}**: **{}**",
            if where_.is_empty() {
                String::new()
            } else {
                format!("{}: ", where_.join(", "))
            },
            markdown_text(&c.variant),
            markdown_text(&c.verdict_text())
        );
        if let Ok(e) = &c.result {
            let shift = e.shift.as_ref().map(|s| s.estimate);
            let _ = write!(
                text,
                "; relative change {}; shift {} {unit}; p = {}, adjusted p = {}; {}",
                relative_text(
                    e.paired.relative_change,
                    e.relative.as_ref().and_then(|r| r.set)
                ),
                with_interval(
                    shift,
                    e.shift
                        .as_ref()
                        .and_then(|s| s.interval)
                        .map(|i| i.interval)
                ),
                e.paired.p_value().map_or_else(|| "-".into(), format_p),
                c.adjusted.p.map_or_else(|| "-".into(), format_p),
                outcomes_text(c)
            );
        }
        let _ = writeln!(md, "{text}");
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
