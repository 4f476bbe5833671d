//! Markdown reports of an experiment's results: the analysis of the grid
//! (summary per group, pivot, best configuration, paired comparisons:
//! [`super::summary`]), a table of every run's main metrics and SVG plots
//! of the recorded paths and position errors.
//!
//! Reads what `neurointerface run` wrote under `DIR/<name>/` (the paths:
//! [`crate::results::Layout`]): `runs.parquet`, `experiment.yaml` (once, as
//! an [`ExperimentSnapshot`]: the description, the drawn keys; the caller
//! reads its `analysis:` section) and, where present,
//! `trajectories/<run_id>.parquet`; rewrites `summary.parquet` and
//! `comparisons.parquet` there.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use polars::prelude::*;

pub(crate) mod grid_plots;
mod importance;
mod trajectories;

use trajectories::{plot_note, plots, read_trajectories};

use crate::output::plot::Plot;

use super::parquet::read_parquet;
pub use super::runs_table::RunSummary;
use super::runs_table::{READ_HINT, run_summaries};
use super::summary::{Analysis, Summaries, SummaryError, analysis_markdown, summarize_results};
pub(crate) use super::text::format_number;
use super::text::{TABLE_ROW_LIMIT, best_and_worst, cut_note, markdown_text};
use crate::atomic::write_bytes_atomically;
use crate::results::{ExperimentSnapshot, Layout};

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A results file is missing or unreadable.
    #[error("cannot read {}: {message} ({READ_HINT})", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// A file could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// The summary could not be made (see [`SummaryError`]).
    #[error(transparent)]
    Summary(#[from] SummaryError),
}

/// An experiment's results as read back from its directory
/// ([`ExperimentResults::load`]): what a report is made from.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResults {
    /// Experiment name.
    pub name: String,
    /// What its `experiment.yaml` says of it (the description, whether
    /// trajectories were asked for, the drawn keys).
    pub experiment: ExperimentSnapshot,
    /// Every run, in run-index order.
    pub runs: Vec<RunSummary>,
}

fn read_error(path: &Path) -> impl FnOnce(PolarsError) -> ReportError + '_ {
    move |e| ReportError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl ExperimentResults {
    /// Read `DIR/runs.parquet` and `DIR/experiment.yaml`.
    pub fn load(dir: &Path) -> Result<Self, ReportError> {
        let layout = Layout::new(dir);
        let table = layout.runs_table();
        let frame = read_parquet(&table).map_err(read_error(&table))?;
        let name = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "experiment".into());
        let runs = run_summaries(&frame).map_err(read_error(&table))?;
        Ok(Self {
            name,
            experiment: ExperimentSnapshot::read(&layout),
            runs,
        })
    }
}

/// The size of every plot of a report, in pixels (the legend takes up to
/// 270 px at the right of the width).
const PLOT_WIDTH: u32 = 1000;
const PLOT_HEIGHT: u32 = 650;

/// A plot file the report links to.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlotLink {
    /// Heading above it.
    pub(crate) heading: String,
    /// File name relative to the report.
    pub(crate) file: String,
    /// A line under the plot (what it shows), markdown; None: none.
    pub(crate) caption: Option<String>,
}

/// The markdown text of a report.
pub(crate) fn render_markdown(
    results: &ExperimentResults,
    analysis: Option<&str>,
    plots: &[PlotLink],
    note: Option<&str>,
    rank_by: &str,
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", results.name);
    if let Some(d) = &results.experiment.description {
        let _ = writeln!(md, "{d}\n");
    }
    let count = |s: &str| results.runs.iter().filter(|r| r.status == s).count();
    let _ = writeln!(
        md,
        "{} runs: {} ok, {} diverged, {} failed.\n",
        results.runs.len(),
        count("ok"),
        count("diverged"),
        count("failed")
    );
    if let Some(analysis) = analysis {
        let _ = writeln!(md, "{analysis}");
    }
    let _ = writeln!(md, "## Runs\n");
    runs_table(&mut md, results, rank_by);
    let failures: Vec<_> = results.runs.iter().filter(|r| r.error.is_some()).collect();
    if !failures.is_empty() {
        let _ = writeln!(md, "\n### Failures\n");
        if failures.len() > TABLE_ROW_LIMIT {
            let _ = writeln!(
                md,
                "{} runs failed; the first {TABLE_ROW_LIMIT} are listed (every one, with its \
                 error, is in `{}`).\n",
                failures.len(),
                crate::results::RUNS_TABLE
            );
        }
        for r in failures.iter().take(TABLE_ROW_LIMIT) {
            let _ = writeln!(
                md,
                "- `{}`: {}",
                r.run_id,
                r.error.as_deref().unwrap_or_default()
            );
        }
    }
    let _ = writeln!(
        md,
        "\nEvery metric of every run is in `runs.parquet` (docs/model.md §12 names)."
    );
    for plot in plots {
        let _ = writeln!(
            md,
            "\n## {}\n\n![{}]({})",
            plot.heading, plot.heading, plot.file
        );
        if let Some(caption) = &plot.caption {
            let _ = writeln!(md, "\n{caption}");
        }
    }
    if let Some(note) = note {
        let _ = writeln!(md, "\n{note}");
    }
    md
}

/// The table of every run: its id, axis values, status and the metrics of
/// [`Metrics::TABLE`](crate::metrics::Metrics::TABLE) that have a
/// `report_column`, in that order, headed by their titles (a metric no run
/// has, such as one after a mass change that no run makes, gets no column;
/// the rest are in `runs.parquet`).
///
/// More than [`TABLE_ROW_LIMIT`] runs: only the best and worst by `rank_by`
/// are shown, with a line saying so and where every run is.
fn runs_table(md: &mut String, results: &ExperimentResults, rank_by: &str) {
    let mut metrics: Vec<_> = crate::metrics::Metrics::TABLE
        .iter()
        .filter(|m| m.report_column.is_some())
        .filter(|m| results.runs.iter().any(|r| r.metric(m.name).is_some()))
        .map(|m| (m.report_column, m.name, m.title()))
        .collect();
    metrics.sort_by_key(|(column, _, _)| *column);
    let axis_names: Vec<&str> = results
        .runs
        .first()
        .map(|r| r.axes.iter().map(|(n, _)| &**n).collect())
        .unwrap_or_default();
    let mut header = vec!["run".to_string()];
    header.extend(axis_names.iter().map(|n| format!("`{n}`")));
    header.push("status".into());
    header.extend(metrics.iter().map(|(_, _, title)| title.clone()));
    let higher =
        super::summary::metric_direction(rank_by).0 == crate::metrics::Direction::HigherIsBetter;
    let shown = best_and_worst(
        results.runs.len(),
        |i| results.runs[i].metric(rank_by),
        higher,
    );
    if let Some(shown) = &shown {
        let by = markdown_text(rank_by);
        md.push_str(&cut_note(
            results.runs.len(),
            "run",
            shown.len(),
            higher,
            &by,
            crate::results::RUNS_TABLE,
        ));
        md.push('\n');
    }
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    let rows: Vec<&RunSummary> = match &shown {
        Some(shown) => shown.iter().map(|&i| &results.runs[i]).collect(),
        None => results.runs.iter().collect(),
    };
    for run in rows {
        let mut cells = vec![format!("`{}`", run.run_id)];
        cells.extend(run.axes.iter().map(|(_, v)| markdown_text(v)));
        cells.push(match (run.status.as_str(), run.diverged_at) {
            ("diverged", Some(t)) => format!("diverged at {} s", format_number(t)),
            (s, _) => s.to_string(),
        });
        for (_, name, _) in &metrics {
            cells.push(run.metric(name).map_or_else(|| "-".into(), format_number));
        }
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
}

/// A metric as a plot's axis label: its name and unit (`rms_position_error
/// [m]`), or the name alone for a column that is not a metric of the table.
pub(crate) fn metric_label(metric: &str) -> String {
    match crate::metrics::Metrics::metric(metric) {
        Some(m) => format!("{metric} [{}]", m.unit_text()),
        None => metric.to_string(),
    }
}

/// The grid plots of the analysis (line plots against each numeric
/// grouping axis, one line per variant, and the heatmap), for the pivot
/// metric (else the first analysis metric); a section heading goes into
/// `md` first, and a note instead of plots when they cannot be drawn.
fn grid_plot_files(
    name: &str,
    summaries: &Summaries,
    md: &mut String,
) -> Vec<(Plot, String, String)> {
    let a = &summaries.analysis;
    if !a.group_by.iter().any(|g| g == "variant") {
        return Vec::new();
    }
    let Some(metric) = a
        .pivot
        .as_ref()
        .map(|p| p.metric.clone())
        .or_else(|| a.metrics.first().cloned())
    else {
        return Vec::new();
    };
    let x_axes: Vec<String> = if a.lines {
        a.numeric_axes.clone()
    } else {
        Vec::new()
    };
    let heatmap = a.heatmap.as_ref().map(|(x, y)| (x.as_str(), y.as_str()));
    if x_axes.is_empty() && heatmap.is_none() {
        return Vec::new();
    }
    let label = metric_label(&metric);
    let _ = writeln!(md, "\n## Plots of the grid\n");
    match grid_plots::grid_plots(
        name,
        &summaries.summary,
        &metric,
        &label,
        "variant",
        &x_axes,
        heatmap,
    ) {
        Ok(plots) => plots,
        Err(message) => {
            let _ = writeln!(
                md,
                "No grid plots: {}.",
                markdown_text(&message.to_string())
            );
            Vec::new()
        }
    }
}

/// The Pareto plots of the analysis: its first error metric
/// ([`grid_plots::pareto_error_metric`]) against `control_effort`, one
/// point per group of the summary; a section heading goes into `md` first,
/// and a note instead of plots when they cannot be drawn. None without
/// both metrics in the summary or with fewer than 2 groups.
fn pareto_plot_files(
    name: &str,
    summaries: &Summaries,
    md: &mut String,
) -> Vec<(Plot, String, String)> {
    let a = &summaries.analysis;
    let Some(error) = grid_plots::pareto_error_metric(&a.metrics) else {
        return Vec::new();
    };
    let label = metric_label;
    match grid_plots::pareto_plots(
        name,
        &summaries.summary,
        error,
        (&label(error), &label(grid_plots::EFFORT)),
        "variant",
        &a.group_by,
    ) {
        Ok(plots) => {
            if !plots.is_empty() {
                let _ = writeln!(
                    md,
                    "\n## Trade-off: {} against {}\n\nOne point per configuration (group of the summary) at the means of both metrics, with crosses of their 95 % confidence intervals; the non-dominated front (no other configuration has both lower error and lower effort) is joined by a black line through rings.",
                    markdown_text(error),
                    markdown_text(grid_plots::EFFORT)
                );
            }
            plots
        }
        Err(message) => {
            let _ = writeln!(
                md,
                "\nNo Pareto plot: {}.",
                markdown_text(&message.to_string())
            );
            Vec::new()
        }
    }
}

/// Write `OUT/README.md` and its SVG plots for the results in `results_dir`,
/// with the default analysis (the drawn keys read from its
/// `experiment.yaml`; the experiment's `analysis:` section is read by
/// [`crate::results::ExperimentSnapshot::analysis`], see [`write_report_with`]).
/// Returns the report's path.
pub fn write_report(results_dir: &Path, out_dir: &Path) -> Result<PathBuf, ReportError> {
    check_out_dir(out_dir)?;
    let results = ExperimentResults::load(results_dir)?;
    let analysis = Analysis {
        drawn: results.experiment.drawn.clone(),
        ..Analysis::default()
    };
    report_of(&results, results_dir, out_dir, &analysis)
}

/// As [`write_report`], with this analysis; also rewrites
/// `summary.parquet` and `comparisons.parquet` in `results_dir`.
pub fn write_report_with(
    results_dir: &Path,
    out_dir: &Path,
    analysis: &Analysis,
) -> Result<PathBuf, ReportError> {
    check_out_dir(out_dir)?;
    let results = ExperimentResults::load(results_dir)?;
    report_of(&results, results_dir, out_dir, analysis)
}

/// A report is a directory: refuse a file in its place before reading anything.
fn check_out_dir(out_dir: &Path) -> Result<(), ReportError> {
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(ReportError::Write {
            path: out_dir.to_path_buf(),
            message:
                "it is a file, not a directory (the report is a directory: README.md and its plots)"
                    .into(),
        });
    }
    Ok(())
}

/// The report of `results`, read from `results_dir`, into `out_dir`.
fn report_of(
    results: &ExperimentResults,
    results_dir: &Path,
    out_dir: &Path,
    analysis: &Analysis,
) -> Result<PathBuf, ReportError> {
    let summaries = summarize_results(results_dir, analysis)?;
    let trajectories = read_trajectories(results_dir, results);
    let write = |file: &str, text: &str| -> Result<(), ReportError> {
        let path = out_dir.join(file);
        write_bytes_atomically(&path, text.as_bytes()).map_err(|e| ReportError::Write {
            path,
            message: e.to_string(),
        })
    };
    let mut links = Vec::new();
    for t in plots(&results.name, &trajectories) {
        let svg = t
            .plot
            .to_svg(PLOT_WIDTH, PLOT_HEIGHT)
            .map_err(|e| ReportError::Write {
                path: out_dir.join(t.file),
                message: e.to_string(),
            })?;
        write(t.file, &svg)?;
        links.push(PlotLink {
            heading: t.heading,
            file: t.file.into(),
            caption: Some(t.caption),
        });
    }
    let mut analysis_md = analysis_markdown(&summaries);
    let summary_plots = |md: &mut String, plots: Vec<(Plot, String, String)>| {
        for (plot, file, heading) in plots {
            let svg = plot
                .to_svg(PLOT_WIDTH, PLOT_HEIGHT)
                .map_err(|e| ReportError::Write {
                    path: out_dir.join(&file),
                    message: e.to_string(),
                })?;
            write(&file, &svg)?;
            // Plain text: the axis names lose their code quotes.
            let heading = markdown_text(&heading.replace('`', ""));
            let _ = writeln!(md, "\n### {heading}\n\n![{heading}]({file})");
        }
        Ok::<(), ReportError>(())
    };
    let grid = grid_plot_files(&results.name, &summaries, &mut analysis_md);
    summary_plots(&mut analysis_md, grid)?;
    let pareto = pareto_plot_files(&results.name, &summaries, &mut analysis_md);
    summary_plots(&mut analysis_md, pareto)?;
    let metric = summaries
        .analysis
        .metrics
        .first()
        .map_or(importance::DEFAULT_METRIC, String::as_str);
    let section = importance::importance_section(
        &results.name,
        &summaries.cells,
        &results.experiment.drawn,
        metric,
    )
    .map_err(read_error(&Layout::new(results_dir).cells_table()))?;
    let table = Layout::new(results_dir).importance_table();
    let frame = section.as_ref().and_then(|s| s.frame.as_ref());
    match frame {
        Some(frame) => {
            crate::output::summary::write_table(frame, &table, None).map_err(|e| {
                ReportError::Write {
                    path: table.clone(),
                    message: e.message,
                }
            })?;
        }
        // No stale table from an earlier grid (or one whose decomposition failed).
        None => {
            let _ = std::fs::remove_file(&table);
        }
    }
    if let Some(section) = section {
        analysis_md.push_str(&section.markdown);
        summary_plots(&mut analysis_md, section.plots)?;
        analysis_md.push_str(&section.region);
    }
    let mut md = render_markdown(
        results,
        Some(&analysis_md),
        &links,
        plot_note(&trajectories).as_deref(),
        metric,
    );
    if let Some(section) = search_section(results_dir, out_dir)? {
        md.push('\n');
        md.push_str(&section);
    }
    write("README.md", &md)?;
    Ok(out_dir.join("README.md"))
}

/// The report section a `tune` left in `results_dir/search/` (its
/// `report.md`), with its plots copied into `out_dir`; None without one.
fn search_section(results_dir: &Path, out_dir: &Path) -> Result<Option<String>, ReportError> {
    let search = crate::results::Layout::new(results_dir).search_dir();
    let section = search.join(crate::results::SEARCH_REPORT);
    let Ok(text) = crate::config::read_input(&section) else {
        return Ok(None);
    };
    let entries = std::fs::read_dir(&search).map_err(|e| ReportError::Read {
        path: search.clone(),
        message: e.to_string(),
    })?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with(crate::results::SEARCH_PLOT_PREFIX) && name.ends_with(".svg") {
            let bytes =
                crate::atomic::read_regular(&entry.path()).map_err(|e| ReportError::Read {
                    path: entry.path(),
                    message: e.to_string(),
                })?;
            let path = out_dir.join(&name);
            write_bytes_atomically(&path, &bytes).map_err(|e| ReportError::Write {
                path,
                message: e.to_string(),
            })?;
        }
    }
    Ok(Some(text))
}

/// The report of a results directory that holds only a search (`tune`
/// without `run`): a title, the experiment's description, and the search's
/// section. None when `results_dir` has runs or no search.
pub fn write_search_report(
    results_dir: &Path,
    out_dir: &Path,
) -> Result<Option<PathBuf>, ReportError> {
    check_out_dir(out_dir)?;
    let layout = crate::results::Layout::new(results_dir);
    if layout.runs_table().exists() {
        return Ok(None);
    }
    let Some(section) = search_section(results_dir, out_dir)? else {
        return Ok(None);
    };
    let name = results_dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into());
    let description = ExperimentSnapshot::read(&Layout::new(layout.search_dir()))
        .description
        .map(|d| format!("{}\n\n", markdown_text(&d)))
        .unwrap_or_default();
    let md = format!(
        "# {}\n\n{description}The experiment's runs as written were not run (`run`); this \
         report is its tuned comparison (`tune`).\n\n{section}",
        markdown_text(&name)
    );
    let path = out_dir.join("README.md");
    write_bytes_atomically(&path, md.as_bytes()).map_err(|e| ReportError::Write {
        path: path.clone(),
        message: e.to_string(),
    })?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;

    /// A run table past TABLE_ROW_LIMIT rows keeps its best and worst, and a
    /// long failure list its first TABLE_ROW_LIMIT, each saying so.
    #[test]
    fn long_run_tables_and_failure_lists_are_cut_and_say_so() {
        let mut results = sample();
        let template = results.runs[0].clone();
        results.runs.clear();
        for k in 0..120 {
            let mut run = template.clone();
            run.run_id = format!("r{k:03}");
            run.metrics = run.metrics.map(|v| v.map(|_| 1.0 + k as f64));
            if k >= 60 {
                run.status = "failed".into();
                run.error = Some(format!("error {k}"));
                run.metrics = [None; Metrics::NAMES.len()];
            }
            results.runs.push(run);
        }
        let md = render_markdown(&results, None, &[], None, "rms_position_error");
        assert!(
            md.contains("120 runs: the 25 with the lowest rms\\_position\\_error and the 25 with the highest (or none) are shown"),
            "{md}"
        );
        let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| `r")).collect();
        assert_eq!(rows.len(), 50);
        assert!(rows[0].starts_with("| `r000`"), "{}", rows[0]);
        assert!(
            md.contains("60 runs failed; the first 50 are listed"),
            "{md}"
        );
        assert_eq!(md.lines().filter(|l| l.starts_with("- `r")).count(), 50);
    }

    fn sample() -> ExperimentResults {
        let metrics = |rms: Option<f64>| -> [Option<f64>; Metrics::NAMES.len()] {
            Metrics::NAMES.map(|n| if n == "rms_position_error" { rms } else { None })
        };
        ExperimentResults {
            name: "fig9".into(),
            experiment: ExperimentSnapshot {
                description: Some("NN+PD vs NN+PD+fuzzy".into()),
                ..ExperimentSnapshot::default()
            },
            runs: vec![
                RunSummary {
                    run_id: "aaaa".into(),
                    axes: vec![
                        ("variant".into(), "nn+pd".into()),
                        ("controller.fuzzy.eta".into(), "-".into()),
                    ],
                    status: "ok".into(),
                    error: None,
                    diverged_at: None,
                    metrics: metrics(Some(0.012345)),
                },
                RunSummary {
                    run_id: "bbbb".into(),
                    axes: vec![
                        ("variant".into(), "nn+pd+fuzzy".into()),
                        ("controller.fuzzy.eta".into(), "50".into()),
                    ],
                    status: "diverged".into(),
                    error: None,
                    diverged_at: Some(21.5),
                    metrics: metrics(None),
                },
            ],
        }
    }

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(format_number(0.012345), "0.01235");
        assert_eq!(format_number(1.5), "1.500");
        assert_eq!(format_number(1234.5), "1234");
        assert_eq!(format_number(2.5e-5), "2.500e-5");
        assert_eq!(format_number(0.0), "0");
    }

    #[test]
    fn labels_use_the_variant_and_short_axis_names() {
        let r = &sample().runs[1];
        assert_eq!(r.label(), "nn+pd+fuzzy, eta=50");
    }

    #[test]
    fn markdown_has_counts_a_row_per_run_and_plot_links() {
        let plots = [PlotLink {
            heading: "Paths".into(),
            file: "paths.svg".into(),
            caption: None,
        }];
        let md = render_markdown(&sample(), None, &plots, None, importance::DEFAULT_METRIC);
        assert!(md.contains("2 runs: 1 ok, 1 diverged, 0 failed."));
        assert!(
            md.contains("| `aaaa` | nn+pd | - | ok | 0.01235 |\n"),
            "{md}"
        );
        assert!(md.contains("diverged at 21.50 s"));
        assert!(!md.contains("NN validation"), "no NN column without an NN");
        assert!(
            !md.contains("RMS after change"),
            "no column that no run has"
        );
        assert!(md.contains("![Paths](paths.svg)"));
        insta::assert_snapshot!(md);
    }
}
