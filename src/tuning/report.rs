//! The report section of a tune, `search/report.md`, with its plots
//! beside it (`search_convergence.svg`, `search_<k>.svg`): the tuned
//! ablation table (each variant at its tuned best, the held-out mean with
//! its CI, the paired difference against the reference and the verdict),
//! the convergence of each search, and the objective against each searched
//! dimension. `report` copies the section and its plots into the report.

use std::path::PathBuf;

use super::tables::comparison_of;
use super::{TuneError, TuneReport, Tuned};
use crate::atomic::write_bytes_replacing;
use crate::experiment::Plan;
use crate::output::plot::{LinePlot, Marker, Plot, Scale, Series, metric_scale};
use crate::output::text::format_significant;
use crate::results::SEARCH_REPORT;
use crate::search::{DimensionValue, Score};

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 600;

use crate::results::SEARCH_PLOT_PREFIX as PLOT_PREFIX;

fn number(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format_significant(v, 4))
}

fn interval(s: &Score) -> String {
    match (s.mean, s.ci95) {
        (Some(m), Some(ci)) => format!(
            "{} [{}, {}]",
            number(Some(m)),
            number(Some(ci.lo)),
            number(Some(ci.hi))
        ),
        (Some(m), None) => number(Some(m)),
        _ => "—".into(),
    }
}

fn values_text(t: &Tuned) -> String {
    if t.values.is_empty() {
        return "(nothing searched)".into();
    }
    let Some(w) = t.winner else {
        return "—".into();
    };
    let dims = t.group.space.dimensions();
    let values = t.group.space.dimension_values(&t.candidates[w].point);
    dims.iter()
        .zip(values)
        .map(|(d, v)| {
            let short = d.name.rsplit('.').next().unwrap_or(&d.name).to_string();
            let text = match v {
                DimensionValue::Number(x) => format_significant(x, 3),
                DimensionValue::Choice(c) => c.to_string(),
            };
            format!("{short} {text}")
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn escape(text: &str) -> String {
    text.replace('|', "\\|")
}

/// Write `search/report.md` and its plots; their paths.
pub(super) fn write_section(
    plan: &Plan,
    report: &TuneReport,
    with_cell: bool,
) -> Result<Vec<PathBuf>, TuneError> {
    let Some(search) = plan.search() else {
        return Ok(Vec::new());
    };
    let mut files = Vec::new();
    let write = |name: &str, bytes: &[u8], files: &mut Vec<PathBuf>| -> Result<(), TuneError> {
        let path = report.dir.join(name);
        write_bytes_replacing(&path, bytes).map_err(|e| TuneError::Write {
            path: path.clone(),
            message: e.to_string(),
        })?;
        files.push(path);
        Ok(())
    };
    let (direction, _) = crate::output::summary::metric_direction(&report.objective);
    let lower = direction == crate::stats::Direction::LowerIsBetter;
    let mut md = String::new();
    md.push_str("## Tuned ablation\n\n");
    md.push_str(&format!(
        "`neurointerface tune` searched each variant{} on its own budget of {} runs \
         (method `{}`, seed {}), every candidate on the same {} search replicates of \
         `replicates:` (common random numbers), then re-ran each winner on {} fresh \
         held-out replicates (`replicates:` with seed {}). Objective: `{}`, the mean over \
         the ok replicates ({} is better); a run that diverges ranks last and is counted, \
         never averaged in.\n\n",
        if with_cell { " × grid cell" } else { "" },
        search.budget,
        search.method.name(),
        search.seed,
        plan.replicates().unwrap_or(1),
        search.holdout.count,
        search.holdout.seed,
        report.objective,
        if lower { "lower" } else { "higher" },
    ));
    let axis_names: Vec<String> = report
        .tuned
        .first()
        .map(|t| t.group.axes.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let mut header = vec!["variant".to_string()];
    header.extend(axis_names.iter().map(|a| format!("`{a}`")));
    header.extend(
        [
            "tuned values",
            "runs",
            "search mean",
            "held-out mean [95 % CI]",
            "held-out not ok",
            "Δ vs reference [95 % CI]",
            "p (adjusted)",
            "verdict",
        ]
        .map(String::from),
    );
    md.push_str(&format!("| {} |\n", header.join(" | ")));
    md.push_str(&format!("|{}\n", "---|".repeat(header.len())));
    let mut optimism = Vec::new();
    for t in &report.tuned {
        let held = t.holdout_score();
        let search_score = t.winner.map(|w| t.candidates[w].score());
        if let (Some(s), Some(h)) = (search_score.as_ref().and_then(|s| s.mean), held.mean)
            && s != 0.0
        {
            optimism.push(h / s - 1.0);
        }
        let mut row = vec![escape(&crate::config::printable(
            t.group.variant.as_deref().unwrap_or("(experiment)"),
            false,
        ))];
        for (_, v) in &t.group.axes {
            row.push(v.as_ref().map_or("—".into(), |v| match v.as_f64() {
                Some(x) => format_significant(x, 4),
                None => escape(&v.to_string()),
            }));
        }
        row.push(escape(&values_text(t)));
        row.push(t.spent.to_string());
        row.push(search_score.as_ref().map_or("—".into(), |s| number(s.mean)));
        row.push(interval(&held));
        row.push(format!("{} of {}", held.n_not_ok(), held.n));
        match comparison_of(report, t) {
            Some(c) => {
                let diff = c.result.as_ref().ok().map(|e| {
                    let d = e.paired.mean_difference();
                    match e.paired.ci95() {
                        Some(ci) => format!(
                            "{} [{}, {}]",
                            number(d),
                            number(Some(ci.lo)),
                            number(Some(ci.hi))
                        ),
                        None => number(d),
                    }
                });
                row.push(diff.unwrap_or_else(|| "—".into()));
                row.push(format!(
                    "{} ({})",
                    number(c.adjusted.p),
                    c.correction.name()
                ));
                row.push(escape(&c.verdict_text()));
            }
            None => {
                let is_reference = t.group.variant.is_some() && t.group.variant == report.reference;
                row.push(if is_reference {
                    "reference".into()
                } else {
                    "—".into()
                });
                row.push("—".into());
                row.push("—".into());
            }
        }
        md.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    md.push('\n');
    if let Some(c) = report.comparisons.first() {
        md.push_str(&format!(
            "Paired over the held-out replicates (replicate r of every variant sees the same draws); \
             {} comparison{}, p adjusted by {} over the family.\n",
            c.family_size,
            if c.family_size == 1 { "" } else { "s" },
            c.correction.name()
        ));
    }
    if !optimism.is_empty() {
        let mean = optimism.iter().sum::<f64>() / optimism.len() as f64;
        md.push_str(&format!(
            "On the held-out replicates the winners' means are {:+.1} % from what their own \
             search replicates promised (mean over the {} searches): quote the held-out column.\n",
            100.0 * mean,
            optimism.len()
        ));
    }
    md.push('\n');
    // Convergence.
    let convergence = LinePlot {
        title: format!("The current best candidate's {}", report.objective),
        x_label: "runs spent".into(),
        y_label: format!("{} (mean over the replicates it has run)", report.objective),
        series: report
            .tuned
            .iter()
            .filter(|t| !t.trace.is_empty())
            .map(|t| Series {
                label: t.group.label(with_cell),
                points: t
                    .trace
                    .iter()
                    .filter_map(|(spent, s)| s.mean.map(|m| (*spent as f64, m)))
                    .collect(),
                marker: Marker::Dot,
                ..Series::default()
            })
            .collect(),
        y_scale: metric_scale(
            report
                .tuned
                .iter()
                .flat_map(|t| t.trace.iter().filter_map(|(_, s)| s.mean)),
        ),
        ..LinePlot::default()
    };
    let mut plots: Vec<(String, String, Plot)> = Vec::new();
    if !convergence.series.is_empty() {
        plots.push((
            format!("{PLOT_PREFIX}convergence.svg"),
            "Convergence: the best candidate's mean objective against the runs spent, per search"
                .into(),
            Plot::Line(convergence),
        ));
    }
    // The objective against each dimension, every evaluated candidate.
    let mut names: Vec<(String, bool)> = Vec::new();
    for t in &report.tuned {
        for d in t.group.space.dimensions() {
            if !names.iter().any(|(n, _)| *n == d.name) {
                names.push((d.name, d.log));
            }
        }
    }
    for (k, (name, log)) in names.iter().enumerate() {
        let mut series = Vec::new();
        let mut all_y = Vec::new();
        for t in &report.tuned {
            let dims = t.group.space.dimensions();
            let Some(at) = dims.iter().position(|d| d.name == *name) else {
                continue;
            };
            let points: Vec<(f64, f64)> = t
                .candidates
                .iter()
                .filter_map(|c| {
                    let x = match &t.group.space.dimension_values(&c.point)[at] {
                        DimensionValue::Number(x) => *x,
                        DimensionValue::Choice(v) => v.as_f64()?,
                    };
                    c.score().mean.map(|y| (x, y))
                })
                .collect();
            all_y.extend(points.iter().map(|p| p.1));
            if !points.is_empty() {
                series.push(Series {
                    label: t.group.label(with_cell),
                    points,
                    no_line: true,
                    marker: Marker::Dot,
                    ..Series::default()
                });
            }
        }
        if series.is_empty() {
            continue;
        }
        plots.push((
            format!("{PLOT_PREFIX}{k}.svg"),
            format!(
                "`{}` against `{name}`: every evaluated candidate (mean over its replicates)",
                report.objective
            ),
            Plot::Line(LinePlot {
                title: format!("{} against {name}", report.objective),
                x_label: name.clone(),
                y_label: format!("{} (mean over the replicates evaluated)", report.objective),
                series,
                x_scale: if *log { Scale::Log } else { Scale::Linear },
                y_scale: metric_scale(all_y),
                ..LinePlot::default()
            }),
        ));
    }
    for (file, caption, plot) in &plots {
        match plot.to_svg(WIDTH, HEIGHT) {
            Ok(svg) => {
                write(file, svg.as_bytes(), &mut files)?;
                md.push_str(&format!(
                    "{caption}:\n\n![{}]({file})\n\n",
                    file.trim_end_matches(".svg")
                ));
            }
            Err(e) => md.push_str(&format!("({caption}: not drawn, {e})\n\n")),
        }
    }
    md.push_str(
        "Every candidate is a row of `search/trials.parquet` (its values, replicates evaluated, \
         mean and CI, whether racing eliminated it and when); the winners and their held-out \
         comparison are `search/tuned.parquet`; each winner is a run configuration in \
         `search/best/`.\n",
    );
    write(SEARCH_REPORT, md.as_bytes(), &mut files)?;
    Ok(files)
}
