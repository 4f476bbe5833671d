//! "Which factor matters" (issue 24 §5): the share of a metric's variance
//! each axis of the grid explains, for every report, with or without an
//! `analysis:` section.
//!
//! The factors are the axis columns of the cells (`variant` among them)
//! with at least two levels; the response is the metric of each ok cell
//! (a diverged or failed one has none). [`crate::stats::factor_importance`]
//! decomposes it: η² of the exact ANOVA sums of squares when the cells form
//! a balanced full factorial, with F tests and bootstrap intervals when
//! there are replicates; first-order Sobol indices from the level means
//! otherwise (exclusions, zips, axes that do not apply to a variant,
//! diverged runs), which the section says. Beside the table: the effects
//! in `importance.parquet`, a main-effect plot per numeric axis (the mean
//! per level, averaged over the other axes, with 95 % CIs), a heatmap of
//! the two most important axes, and the region of low error (the best
//! configurations, and the levels of every axis among the configurations
//! within [`NEAR_BEST`] of the best).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use polars::prelude::*;

use super::grid_plots::axis_label;
use crate::metrics::Direction;
use crate::output::cells_table::CELL;
use crate::output::plot::{ErrorBar, Heatmap, LinePlot, Plot, Series, axis_scale, metric_scale};
use crate::output::runs_table::{REPLICATE, STATUS, axis_columns, cell_text_digits, column_digits};
use crate::output::summary::metric_direction;
use crate::output::text::{format_number, markdown_text};
use crate::stats::{
    BootstrapStatus, Design, EffectKind, Estimator, Factor, Importance, ImportanceOptions,
    NotFactorial, Runs, effect_name, factor_importance, interaction_means, main_effect_means,
};

/// The metric of the section when the analysis names none.
pub(crate) const DEFAULT_METRIC: &str = "rms_position_error";

/// Configurations within this fraction of the best mean are "near the best".
pub(crate) const NEAR_BEST: f64 = 0.10;

/// Configurations listed as the best.
const BEST_LISTED: usize = 5;

/// Main-effect plots drawn (the most important numeric axes first).
const MAX_MAIN_EFFECT_PLOTS: usize = 6;

/// Seed of the bootstrap over replicates.
pub(crate) const BOOTSTRAP_SEED: u64 = 0;

/// One factor: its column and its levels (their text, and their numbers
/// when every level is a number), in order.
struct Levels {
    name: String,
    texts: Vec<String>,
    numbers: Option<Vec<f64>>,
}

/// The section: its markdown, its plots (plot, file, heading) and the
/// `importance.parquet` frame.
pub(crate) struct ImportanceSection {
    pub(crate) markdown: String,
    pub(crate) plots: Vec<(Plot, String, String)>,
    /// Markdown after the plots: the region of low error.
    pub(crate) region: String,
    /// `importance.parquet`; None when the decomposition failed.
    pub(crate) frame: Option<DataFrame>,
}

/// The text of "n/a": a cell where the axis does not apply.
const NOT_APPLICABLE: &str = "n/a";

/// The factors of `cells` (its axis columns but the replicate and the
/// drawn keys, which vary between replicates: noise, not factors) and each
/// cell's level indices (row-major).
fn factors(cells: &DataFrame, drawn: &[String]) -> PolarsResult<(Vec<Levels>, Vec<u32>)> {
    let names: Vec<String> = axis_columns(cells)
        .into_iter()
        .filter(|n| n != REPLICATE && n != CELL && !drawn.contains(n))
        .collect();
    let mut found = Vec::new();
    let mut indices: Vec<Vec<u32>> = Vec::new();
    for name in names {
        let column = cells.column(&name)?;
        let digits = column_digits(cells, &name);
        let mut texts: Vec<String> = Vec::with_capacity(cells.height());
        let mut numbers: Vec<Option<f64>> = Vec::with_capacity(cells.height());
        for i in 0..cells.height() {
            let value = column.get(i)?;
            numbers.push(match &value {
                AnyValue::Null => None,
                v => v.extract::<f64>(),
            });
            texts.push(cell_text_digits(value, digits).unwrap_or_else(|| NOT_APPLICABLE.into()));
        }
        // Levels: by number when every present one is a number, else in order of appearance.
        let mut seen: std::collections::HashSet<&str> = std::collections::HashSet::new();
        let mut order: Vec<(Option<f64>, String)> = Vec::new();
        for (text, number) in texts.iter().zip(&numbers) {
            if seen.insert(text.as_str()) {
                order.push((*number, text.clone()));
            }
        }
        if order.len() < 2 {
            continue;
        }
        let all_numbers = order
            .iter()
            .all(|(n, t)| n.is_some() || t == NOT_APPLICABLE);
        if all_numbers {
            order.sort_by(|a, b| match (a.0, b.0) {
                (Some(x), Some(y)) => x.total_cmp(&y),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            });
        }
        let position: BTreeMap<&str, u32> = order
            .iter()
            .enumerate()
            .map(|(k, (_, t))| (t.as_str(), k as u32))
            .collect();
        indices.push(texts.iter().map(|t| position[t.as_str()]).collect());
        let numeric = all_numbers && order.iter().all(|(n, _)| n.is_some());
        found.push(Levels {
            name,
            numbers: numeric.then(|| order.iter().map(|(n, _)| n.unwrap_or(f64::NAN)).collect()),
            texts: order.into_iter().map(|(_, t)| t).collect(),
        });
    }
    let k = found.len();
    let mut levels = vec![0u32; cells.height() * k];
    for (i, column) in indices.iter().enumerate() {
        for (r, &level) in column.iter().enumerate() {
            levels[r * k + i] = level;
        }
    }
    Ok((found, levels))
}

/// The metric of each cell: its value when the cell's run is ok, else NaN
/// (a missing observation); and how many are not ok.
fn responses(cells: &DataFrame, metric: &str) -> PolarsResult<(Vec<f64>, usize)> {
    let status = cells.column(STATUS)?.str()?.clone();
    let values = cells.column(metric)?.cast(&DataType::Float64)?;
    let values = values.f64()?;
    let mut not_ok = 0;
    let out = status
        .iter()
        .zip(values.iter())
        .map(|(s, v)| match (s, v) {
            (Some("ok"), Some(v)) => v,
            _ => {
                not_ok += 1;
                f64::NAN
            }
        })
        .collect();
    Ok((out, not_ok))
}

/// The section for `metric` over the cells of an experiment (`cells`:
/// the cell-expanded runs table; `drawn`: its drawn keys, left out of the
/// factors), `name` the experiment's (for plot files). None when no axis
/// has two levels or the metric is not there.
pub(crate) fn importance_section(
    name: &str,
    cells: &DataFrame,
    drawn: &[String],
    metric: &str,
) -> PolarsResult<Option<ImportanceSection>> {
    if cells.column(metric).is_err() || cells.height() < 2 {
        return Ok(None);
    }
    let (levels, level_index) = factors(cells, drawn)?;
    if levels.is_empty() {
        return Ok(None);
    }
    let (values, not_ok) = responses(cells, metric)?;
    let design = Design {
        factors: levels
            .iter()
            .map(|l| Factor {
                name: l.name.clone(),
                levels: l.texts.len(),
            })
            .collect(),
    };
    let runs = Runs {
        levels: &level_index,
        values: &values,
    };
    let options = ImportanceOptions {
        seed: BOOTSTRAP_SEED,
        ..ImportanceOptions::default()
    };
    let mut md = String::new();
    let _ = writeln!(md, "\n## Which factor matters: {}\n", markdown_text(metric));
    let importance = match factor_importance(&design, runs, &options) {
        Ok(i) => i,
        Err(e) => {
            let _ = writeln!(
                md,
                "No factor importance: {}.",
                markdown_text(&e.to_string())
            );
            return Ok(Some(ImportanceSection {
                markdown: md,
                plots: Vec::new(),
                region: String::new(),
                frame: None,
            }));
        }
    };
    let _ = writeln!(md, "{}\n", estimator_text(&design, &importance, not_ok));
    effects_table(&mut md, &design, &importance);
    let frame = importance_frame(&design, &importance, metric)?;
    let label = super::metric_label(metric);
    let order = by_main_share(&importance);
    let mut plots = main_effect_plots(name, &design, &levels, runs, &order, &label);
    if let [first, second, ..] = order[..]
        && let Some(plot) = interaction_heatmap(&design, &levels, runs, first, second, &label)
    {
        plots.push((
            plot,
            format!("{name}_importance_heatmap.svg"),
            format!(
                "Mean {metric} over {} × {}",
                levels[first].name, levels[second].name
            ),
        ));
    }
    if !plots.is_empty() {
        let _ = writeln!(
            md,
            "\nThe plots below: the mean {} at each level of a numeric axis, averaged over \
             the other axes (ok cells only), with the 95 % t interval of that mean across \
             the cells at the level (so it includes the other axes' spread); and the means \
             over the two most important axes.",
            markdown_text(metric)
        );
    }
    let mut region = String::new();
    low_error_region(&mut region, &levels, runs, metric);
    Ok(Some(ImportanceSection {
        markdown: md,
        plots,
        region,
        frame: Some(frame),
    }))
}

/// What the estimator is, in a sentence or two.
fn estimator_text(design: &Design, importance: &Importance, not_ok: usize) -> String {
    let sizes: Vec<String> = design
        .factors
        .iter()
        .map(|f| f.levels.to_string())
        .collect();
    let cells: usize = design.factors.iter().map(|f| f.levels).product();
    let axes = match design.factors.len() {
        1 => "1 axis".to_string(),
        k => format!("{k} axes"),
    };
    let product = if sizes.len() == 1 {
        String::new()
    } else {
        format!("{} = ", sizes.join(" × "))
    };
    if importance.constant_response {
        return format!(
            "Every one of the {} ok cells has the same value: no axis explains anything.",
            importance.n
        );
    }
    match importance.estimator {
        Estimator::FullFactorial { replicates } => {
            let mut text = format!(
                "A full factorial of {axes} ({product}{cells} configurations, {replicates} \
                 run{} each): each share is η² = SS_effect / SS_total of the exact ANOVA \
                 decomposition, and the shares sum to 1.",
                if replicates == 1 { "" } else { "s" }
            );
            if replicates == 1 {
                text.push_str(
                    " With one run per configuration there is no replicate error, so no F \
                     test (with one or two axes the last term also holds any run-to-run noise).",
                );
            } else {
                text.push_str(
                    " F tests each effect against the replicate error (it assumes independent, \
                     normal errors of equal variance within a configuration).",
                );
                match importance.bootstrap {
                    BootstrapStatus::Done { replicates } | BootstrapStatus::Reduced { used: replicates, .. } => {
                        let _ = write!(
                            text,
                            " The 95 % intervals of the shares are percentile intervals of a \
                             bootstrap over replicates ({replicates} resamples, seed {BOOTSTRAP_SEED}): \
                             the spread of η², which is biased upward for small effects."
                        );
                    }
                    BootstrapStatus::TooLarge { .. } => text.push_str(
                        " No bootstrap intervals: the grid is too large for them (its shares are precise).",
                    ),
                    _ => {}
                }
            }
            text
        }
        Estimator::FirstOrderSobol { reason } => {
            let why = match reason {
                NotFactorial::NonFinite { dropped } => format!(
                    "{dropped} of the cells have no value ({not_ok} not ok: diverged or failed), so the \
                     rest is not a balanced full factorial"
                ),
                NotFactorial::MissingCells { expected, observed } => format!(
                    "only {observed} of the {expected} combinations of the axes' levels were run \
                     (exclusions, zipped axes, or an axis that does not apply to a variant)"
                ),
                NotFactorial::UnequalReplicates { min, max } => {
                    format!("the configurations have unequal numbers of runs ({min} to {max})")
                }
            };
            format!(
                "Not a full factorial: {why}. The shares are first-order Sobol indices from the \
                 level means instead, S = Var(E[{metric} | axis]) / Var({metric}) over the {} \
                 ok cells: main effects only, no interactions or tests. Where axes are \
                 confounded they overlap, and the remainder (1 − Σ S) can be negative.",
                importance.n,
                metric = "y"
            )
        }
    }
}

/// The effects, most important first, the remainder rows last.
fn effects_table(md: &mut String, design: &Design, importance: &Importance) {
    let tests = importance.effects.iter().any(|e| e.f.is_some());
    let intervals = importance.effects.iter().any(|e| e.share_ci.is_some());
    let mut header = vec!["effect", "share of variance"];
    if intervals {
        header.push("95 % CI");
    }
    if tests {
        header.extend(["F", "p"]);
    }
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    let mut rows: Vec<_> = importance.effects.iter().collect();
    let rest = |k: EffectKind| matches!(k, EffectKind::HigherOrder | EffectKind::Residual);
    rows.sort_by(|a, b| {
        rest(a.kind)
            .cmp(&rest(b.kind))
            .then(b.share.total_cmp(&a.share))
            .then(a.kind.cmp(&b.kind))
    });
    for e in rows {
        let name = effect_name(design, e.kind);
        let mut cells = vec![
            match e.kind {
                EffectKind::Main(_) | EffectKind::Interaction(..) => {
                    format!("`{}`", markdown_text(&name))
                }
                _ => markdown_text(&name),
            },
            percent(e.share),
        ];
        if intervals {
            cells.push(e.share_ci.map_or("-".into(), |(lo, hi)| {
                format!("{} – {}", percent(lo), percent(hi))
            }));
        }
        if tests {
            cells.push(e.f.map_or("-".into(), format_number));
            cells.push(e.p_value.map_or("-".into(), format_number));
        }
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
}

fn percent(share: f64) -> String {
    format!("{:.1} %", 100.0 * share)
}

/// `importance.parquet`: one row per effect, in canonical order.
fn importance_frame(
    design: &Design,
    importance: &Importance,
    metric: &str,
) -> PolarsResult<DataFrame> {
    let e = &importance.effects;
    let estimator = match importance.estimator {
        Estimator::FullFactorial { .. } => "full_factorial_eta_squared",
        Estimator::FirstOrderSobol { .. } => "first_order_sobol",
    };
    let columns = vec![
        Column::new(
            "effect".into(),
            e.iter()
                .map(|x| effect_name(design, x.kind))
                .collect::<Vec<_>>(),
        ),
        Column::new("metric".into(), vec![metric; e.len()]),
        Column::new(
            "share".into(),
            e.iter().map(|x| x.share).collect::<Vec<_>>(),
        ),
        Column::new("F".into(), e.iter().map(|x| x.f).collect::<Vec<_>>()),
        Column::new(
            "p_value".into(),
            e.iter().map(|x| x.p_value).collect::<Vec<_>>(),
        ),
        Column::new(
            "share_ci95_low".into(),
            e.iter()
                .map(|x| x.share_ci.map(|c| c.0))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "share_ci95_high".into(),
            e.iter()
                .map(|x| x.share_ci.map(|c| c.1))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "sum_of_squares".into(),
            e.iter().map(|x| x.ss).collect::<Vec<_>>(),
        ),
        Column::new("df".into(), e.iter().map(|x| x.df).collect::<Vec<_>>()),
        Column::new("estimator".into(), vec![estimator; e.len()]),
    ];
    DataFrame::new(e.len(), columns)
}

/// Factor indices by their main-effect share, largest first.
fn by_main_share(importance: &Importance) -> Vec<usize> {
    let mut mains: Vec<(usize, f64)> = importance
        .effects
        .iter()
        .filter_map(|e| match e.kind {
            EffectKind::Main(i) => Some((i, e.share)),
            _ => None,
        })
        .collect();
    mains.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    mains.into_iter().map(|(i, _)| i).collect()
}

/// One line plot per numeric axis (most important first): the mean per level.
fn main_effect_plots(
    name: &str,
    design: &Design,
    levels: &[Levels],
    runs: Runs<'_>,
    order: &[usize],
    label: &str,
) -> Vec<(Plot, String, String)> {
    let Ok(means) = main_effect_means(design, runs, 0.95) else {
        return Vec::new();
    };
    let mut plots = Vec::new();
    for &i in order {
        let Some(numbers) = &levels[i].numbers else {
            continue;
        };
        if plots.len() == MAX_MAIN_EFFECT_PLOTS {
            break;
        }
        let mut points = Vec::new();
        let mut bars = Vec::new();
        for (x, m) in numbers.iter().zip(&means[i]) {
            if let Some(mean) = m.mean {
                points.push((*x, mean));
                if let Some((low, high)) = m.ci {
                    bars.push(ErrorBar { x: *x, low, high });
                }
            }
        }
        if points.len() < 2 {
            continue;
        }
        let y_scale = metric_scale(points.iter().map(|p| p.1));
        let series = Series {
            error_bars: bars,
            ..Series::line("mean over the other axes", points)
        };
        let axis = &levels[i].name;
        let plot = LinePlot {
            title: format!("Main effect of {axis}"),
            x_label: axis_label(axis),
            y_label: label.to_string(),
            series: vec![series],
            x_scale: axis_scale(numbers.iter().copied()),
            y_scale,
            x_ticks: numbers.clone(),
            ..LinePlot::default()
        };
        let file = format!("{name}_main_effect_{}.svg", file_part(axis));
        plots.push((Plot::Line(plot), file, format!("Main effect of {axis}")));
    }
    plots
}

/// An axis name as part of a file name.
fn file_part(axis: &str) -> String {
    axis.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// The heatmap of the mean over two axes (x: `first`, y: `second`).
fn interaction_heatmap(
    design: &Design,
    levels: &[Levels],
    runs: Runs<'_>,
    first: usize,
    second: usize,
    label: &str,
) -> Option<Plot> {
    let table = interaction_means(design, runs, first, second).ok()?;
    // table[a][b]: a level of `first`, b of `second`; rows of the heatmap are `second`.
    let values: Vec<Vec<Option<f64>>> = (0..levels[second].texts.len())
        .map(|b| table.iter().map(|row| row[b]).collect())
        .collect();
    let numbers = |l: &Levels| l.numbers.clone().unwrap_or_default();
    let (x, y) = (&levels[first], &levels[second]);
    Some(Plot::Heatmap(Heatmap {
        title: format!("Mean over {} × {}", x.name, y.name),
        x_label: axis_label(&x.name),
        y_label: axis_label(&y.name),
        x_ticks: x.texts.clone(),
        y_ticks: y.texts.clone(),
        values,
        value_label: format!("mean {label}"),
        missing_label: "no ok cell".into(),
        x_scale: axis_scale(numbers(x)),
        y_scale: axis_scale(numbers(y)),
        x_numbers: numbers(x),
        y_numbers: numbers(y),
    }))
}

/// The best configurations and the levels near the best.
fn low_error_region(md: &mut String, levels: &[Levels], runs: Runs<'_>, metric: &str) {
    let k = levels.len();
    let mut groups: BTreeMap<&[u32], (f64, usize)> = BTreeMap::new();
    for (r, &v) in runs.values.iter().enumerate() {
        if v.is_finite() {
            let entry = groups
                .entry(&runs.levels[r * k..(r + 1) * k])
                .or_insert((0.0, 0));
            entry.0 += v;
            entry.1 += 1;
        }
    }
    let lower = metric_direction(metric).0 == Direction::LowerIsBetter;
    let mut configs: Vec<(&[u32], f64, usize)> = groups
        .into_iter()
        .map(|(key, (sum, n))| (key, sum / n as f64, n))
        .collect();
    if configs.is_empty() {
        return;
    }
    configs.sort_by(|a, b| {
        let order = a.1.total_cmp(&b.1);
        if lower { order } else { order.reverse() }
    });
    let best = configs[0].1;
    let near = |mean: f64| {
        if lower {
            mean <= best + NEAR_BEST * best.abs()
        } else {
            mean >= best - NEAR_BEST * best.abs()
        }
    };
    let _ = writeln!(
        md,
        "\n### Where the {} is {}\n\nThe best configurations (mean over their ok cells):\n",
        markdown_text(metric),
        if lower { "low" } else { "high" }
    );
    let mut header: Vec<String> = levels
        .iter()
        .map(|l| format!("`{}`", markdown_text(&l.name)))
        .collect();
    header.extend([format!("mean {}", markdown_text(metric)), "cells".into()]);
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for (key, mean, n) in configs.iter().take(BEST_LISTED) {
        let mut cells: Vec<String> = key
            .iter()
            .zip(levels)
            .map(|(&l, f)| markdown_text(&f.texts[l as usize]))
            .collect();
        cells.extend([format_number(*mean), n.to_string()]);
        let _ = writeln!(md, "| {} |", cells.join(" | "));
    }
    let close: Vec<&(&[u32], f64, usize)> = configs.iter().filter(|c| near(c.1)).collect();
    let _ = writeln!(
        md,
        "\n{} of the {} configurations {} within {:.0} % of the best ({}); their levels:\n",
        close.len(),
        configs.len(),
        if close.len() == 1 { "is" } else { "are" },
        100.0 * NEAR_BEST,
        format_number(best)
    );
    for (i, factor) in levels.iter().enumerate() {
        let mut present: Vec<u32> = close.iter().map(|c| c.0[i]).collect();
        present.sort_unstable();
        present.dedup();
        let text = match (&factor.numbers, present.len() == factor.texts.len()) {
            (_, true) => "every level".to_string(),
            (Some(_), false)
                if present.windows(2).all(|w| w[1] == w[0] + 1) && present.len() > 1 =>
            {
                format!(
                    "{} to {}",
                    factor.texts[present[0] as usize],
                    factor.texts[*present.last().unwrap_or(&0) as usize]
                )
            }
            _ => present
                .iter()
                .map(|&l| factor.texts[l as usize].as_str())
                .collect::<Vec<_>>()
                .join(", "),
        };
        let _ = writeln!(
            md,
            "- `{}`: {}",
            markdown_text(&factor.name),
            markdown_text(&text)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cells frame over `a` (numeric, 2 levels) × `b` (text, 3 levels),
    /// `replicates` per cell, with y = f(a) + g(b) + noise(r).
    fn grid(replicates: usize, noise: &[f64], skip_last: bool) -> DataFrame {
        let (fa, gb) = ([0.0, 3.0], [1.0, 2.0, 6.0]);
        let (mut a, mut b, mut r, mut status, mut y) = (vec![], vec![], vec![], vec![], vec![]);
        for (i, fa) in fa.iter().enumerate() {
            for (j, gb) in gb.iter().enumerate() {
                if skip_last && i == 1 && j == 2 {
                    continue;
                }
                for k in 0..replicates {
                    a.push([10.0, 20.0][i]);
                    b.push(["x", "y", "z"][j]);
                    r.push(k as i64);
                    status.push("ok");
                    y.push(fa + gb + noise[k % noise.len()]);
                }
            }
        }
        let n = a.len();
        DataFrame::new(
            n,
            vec![
                Column::new(
                    "run_id".into(),
                    (0..n).map(|i| format!("id{i}")).collect::<Vec<_>>(),
                ),
                Column::new("a".into(), a),
                Column::new("b".into(), b),
                Column::new(REPLICATE.into(), r),
                Column::new(STATUS.into(), status),
                Column::new(DEFAULT_METRIC.into(), y),
            ],
        )
        .unwrap()
    }

    fn share(frame: &DataFrame, effect: &str) -> f64 {
        let effects = frame.column("effect").unwrap().str().unwrap().clone();
        let row = effects.iter().position(|e| e == Some(effect)).unwrap();
        frame
            .column("share")
            .unwrap()
            .f64()
            .unwrap()
            .get(row)
            .unwrap()
    }

    #[test]
    fn an_additive_grid_gives_the_variance_shares_of_its_terms() {
        // Without noise: Var(f) = 2.25, Var(g) = 14/3 (values 1, 2, 6:
        // mean 3, deviations −2, −1, 3), total 2.25 + 14/3 = 83/12.
        let section = importance_section("t", &grid(1, &[0.0], false), &[], DEFAULT_METRIC)
            .unwrap()
            .unwrap();
        let total = 2.25 + 14.0 / 3.0;
        assert!((share(section.frame.as_ref().unwrap(), "a") - 2.25 / total).abs() < 1e-12);
        assert!((share(section.frame.as_ref().unwrap(), "b") - 14.0 / 3.0 / total).abs() < 1e-12);
        assert!(
            section
                .markdown
                .contains("A full factorial of 2 axes (2 × 3 = 6 configurations, 1 run each)")
        );
        assert!(
            section.markdown.contains("| `b` | 67.5 % |"),
            "{}",
            section.markdown
        );
        // The numeric axis gets a main-effect plot; the text one does not;
        // the two axes a heatmap.
        let files: Vec<&str> = section.plots.iter().map(|p| p.1.as_str()).collect();
        assert_eq!(files, ["t_main_effect_a.svg", "t_importance_heatmap.svg"]);
        // Best: a = 10, b = x (y = 1); within 10 % of it: that one only.
        assert!(
            section.region.contains("| 10.00 | x | 1.000 | 1 |"),
            "{}",
            section.region
        );
        assert!(
            section
                .region
                .contains("1 of the 6 configurations is within 10 %"),
            "{}",
            section.region
        );
        let columns: Vec<String> = section
            .frame
            .as_ref()
            .unwrap()
            .get_column_names()
            .iter()
            .map(|c| c.to_string())
            .collect();
        for c in [
            "effect",
            "metric",
            "share",
            "F",
            "p_value",
            "share_ci95_low",
            "share_ci95_high",
        ] {
            assert!(columns.iter().any(|x| x == c), "{c} in {columns:?}");
        }
    }

    #[test]
    fn replicates_give_f_tests_and_intervals() {
        // A drawn key (one value per replicate) is noise, not a factor.
        let mut cells = grid(4, &[-0.1, 0.1, 0.05, -0.05], false);
        let seeds: Vec<i64> = (0..cells.height() as i64).map(|i| 1000 + i % 4).collect();
        cells
            .with_column(Column::new("seed".into(), seeds))
            .unwrap();
        let section = importance_section("t", &cells, &["seed".to_string()], DEFAULT_METRIC)
            .unwrap()
            .unwrap();
        assert!(section.markdown.contains("4 runs each"));
        assert!(
            section
                .markdown
                .contains("| effect | share of variance | 95 % CI | F | p |")
        );
        let f = section
            .frame
            .as_ref()
            .unwrap()
            .column("F")
            .unwrap()
            .f64()
            .unwrap()
            .get(0);
        assert!(f.is_some_and(|f| f > 100.0), "{f:?}");
        let low = section
            .frame
            .as_ref()
            .unwrap()
            .column("share_ci95_low")
            .unwrap()
            .f64()
            .unwrap()
            .get(0);
        assert!(low.is_some());
    }

    #[test]
    fn a_missing_configuration_or_a_diverged_run_falls_back_to_sobol_indices() {
        let section = importance_section("t", &grid(1, &[0.0], true), &[], DEFAULT_METRIC)
            .unwrap()
            .unwrap();
        assert!(
            section
                .markdown
                .contains("Not a full factorial: only 5 of the 6 combinations"),
            "{}",
            section.markdown
        );
        assert!(section.markdown.contains("first-order Sobol indices"));
        // By hand: y = 1, 2, 6, 4, 5 (a = 10: 1, 2, 6; a = 20: 4, 5); mean 3.6;
        // SS_total = 6.76 + 2.56 + 5.76 + 0.16 + 1.96 = 17.2; level means of a:
        // 3 (n 3), 4.5 (n 2): SS_a = 3·0.36 + 2·0.81 = 2.7.
        assert!((share(section.frame.as_ref().unwrap(), "a") - 2.7 / 17.2).abs() < 1e-12);
        let mut diverged = grid(1, &[0.0], false);
        let mut status: Vec<&str> = vec!["ok"; 6];
        status[0] = "diverged";
        diverged
            .with_column(Column::new(STATUS.into(), status))
            .unwrap();
        let section = importance_section("t", &diverged, &[], DEFAULT_METRIC)
            .unwrap()
            .unwrap();
        assert!(
            section.markdown.contains("1 not ok: diverged or failed"),
            "{}",
            section.markdown
        );
    }

    #[test]
    fn one_level_or_no_metric_gives_no_section() {
        let one = grid(1, &[0.0], false).slice(0, 1);
        assert!(
            importance_section("t", &one, &[], DEFAULT_METRIC)
                .unwrap()
                .is_none()
        );
        assert!(
            importance_section("t", &grid(1, &[0.0], false), &[], "no_such_metric")
                .unwrap()
                .is_none()
        );
    }
}
