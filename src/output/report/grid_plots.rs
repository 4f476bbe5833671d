//! Plots of the grid drawn from the summary table (`summary.parquet`, one
//! row per group of runs): they need no trajectories.
//!
//! - For each numeric axis: a line plot of a metric's mean against it, one
//!   line per value of the series axis (usually `variant`), with error bars
//!   of the 95 % confidence interval of the mean where a group has more than
//!   one ok run. When other axes vary too, there is one plot per value of
//!   them (at most [`MAX_PANELS`]; the heading says when some are left out),
//!   because an average over, say, η would mix a stable and an unstable
//!   setting into a number no run has. A group where such an axis does not
//!   apply (null, e.g. η of a variant without the fuzzy term) belongs to
//!   every one of these plots; a series that does not depend on the plotted
//!   axis itself is drawn as a dashed horizontal line at its mean.
//! - For two axes: a heatmap of the mean per value of the series axis (and
//!   per value of any other varying axis, at most [`MAX_PANELS`] in all);
//!   a series on which one of the two axes does not apply gets none.
//! - The Pareto plots ([`pareto_plots`]): an error metric against
//!   `control_effort`, a point per group with CI crosses, the
//!   non-dominated front marked.
//!
//! A numeric axis whose positive values span ≥ 10× is drawn on a log scale
//! (its ticks at the grid's values), and a metric axis whose plotted means
//! span > 100× too ([`crate::output::plot::scale`]).
//!
//! The summary's columns (written by the summary): the group's axis
//! columns (as in `runs.parquet`: numbers, or text of numbers, or text),
//! `n_runs`, `n_ok`, `n_diverged`, `n_failed`, and per metric `M`: `M_n`,
//! `M_mean`, `M_std`, `M_se`, `M_ci95_low`, `M_ci95_high`, `M_median`,
//! `M_min`, `M_max`.

use std::cmp::Ordering;

use polars::prelude::*;

use crate::output::plot::scale::compact_digits;
use crate::output::plot::{
    ErrorBar, Heatmap, LinePlot, Marker, Plot, Scale, Series, axis_scale, metric_scale,
    pareto_front,
};

/// The most plots per numeric axis (one per value of the other axes), and
/// the most heatmaps in all.
pub(crate) const MAX_PANELS: usize = 6;

/// With at most this many values, an axis has a tick at each one.
const MAX_TICKS: usize = 10;

/// A cell of an axis column: its text (None for null) and its value when
/// it is a number or the text of one.
#[derive(Debug, Clone, PartialEq)]
struct Cell {
    text: Option<String>,
    number: Option<f64>,
}

fn number_text(v: f64) -> String {
    // The shortest text that reads back as v (so two groups never share
    // one), compact: 1, 0.5, 150, 2.0001, 1e7, 2.5e-4.
    compact_digits(v, 17)
}

/// The value of a numeric cell (floats and integers), None for any other.
fn numeric(value: &AnyValue<'_>) -> Option<f64> {
    match *value {
        AnyValue::Float64(v) => Some(v),
        AnyValue::Float32(v) => Some(f64::from(v)),
        AnyValue::Int64(v) => Some(v as f64),
        AnyValue::Int32(v) => Some(f64::from(v)),
        AnyValue::UInt64(v) => Some(v as f64),
        AnyValue::UInt32(v) => Some(f64::from(v)),
        _ => None,
    }
}

/// The number [`cell`] reads `value` as, without making its text (a
/// million-row summary's number columns are read for every plot).
fn cell_number(value: AnyValue<'_>) -> Option<f64> {
    match value {
        AnyValue::Null | AnyValue::Boolean(_) => None,
        other => numeric(&other).or_else(|| cell(other).number),
    }
}

fn cell(value: AnyValue<'_>) -> Cell {
    if let Some(v) = numeric(&value) {
        return Cell {
            text: Some(number_text(v)),
            number: Some(v),
        };
    }
    match value {
        AnyValue::Null => Cell {
            text: None,
            number: None,
        },
        AnyValue::Boolean(b) => Cell {
            text: Some(b.to_string()),
            number: None,
        },
        other => {
            let text = other
                .get_str()
                .map(str::to_owned)
                .unwrap_or_else(|| other.str_value().into_owned());
            let number = text.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            Cell {
                text: Some(text),
                number,
            }
        }
    }
}

/// Why the grid plots of a summary cannot be drawn (the report shows the
/// message in place of the plots).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum GridPlotError {
    /// A column the plots need is not in the summary.
    #[error("the summary has no column `{0}`")]
    MissingColumn(String),
    /// A cell polars could not read.
    #[error("cannot read the summary's column `{column}`: {message}")]
    Unreadable {
        /// The column.
        column: String,
        /// polars' message.
        message: String,
    },
    /// One series has several groups at one point of the plot.
    #[error(
        "the summary has several groups for `{series}` at {at}: group by the axes that vary (or name them in the plot's axes)"
    )]
    SeveralGroups {
        /// The series (variant).
        series: String,
        /// Where (`axis = value`, or the heatmap cell).
        at: String,
    },
}

fn axis_cells(summary: &DataFrame, name: &str) -> Result<Vec<Cell>, GridPlotError> {
    read_column(summary, name, cell)
}

/// The numbers of column `name`, as [`axis_cells`] reads them, without
/// their text.
fn number_column(summary: &DataFrame, name: &str) -> Result<Vec<Option<f64>>, GridPlotError> {
    read_column(summary, name, cell_number)
}

/// Every value of column `name` of `summary`, as `read` takes it.
fn read_column<T>(
    summary: &DataFrame,
    name: &str,
    read: impl Fn(AnyValue<'_>) -> T,
) -> Result<Vec<T>, GridPlotError> {
    let column = summary
        .column(name)
        .map_err(|_| GridPlotError::MissingColumn(name.into()))?;
    (0..summary.height())
        .map(|i| {
            column
                .get(i)
                .map(&read)
                .map_err(|e| GridPlotError::Unreadable {
                    column: name.into(),
                    message: e.to_string(),
                })
        })
        .collect()
}

/// A label for an axis: its key with a unit where the key is known
/// (`disturbance.mass_change.factor [-]`, `… .at [s]`, `robot.mass [kg]`),
/// otherwise the key as written in the experiment file.
pub(crate) fn axis_label(name: &str) -> String {
    const UNITS: [(&str, &str); 9] = [
        ("disturbance.mass_change.factor", "[-]"),
        ("disturbance.mass_change.at", "[s]"),
        ("sim.dt", "[s]"),
        ("sim.duration", "[s]"),
        ("robot.mass", "[kg]"),
        ("robot.inertia", "[kg m²]"),
        ("robot.offset", "[m]"),
        ("controller.fuzzy.eta", "(learning rate η) [-]"),
        ("replicate", "[index]"),
    ];
    match UNITS.iter().find(|(key, _)| *key == name) {
        Some((_, unit)) => format!("{name} {unit}"),
        None => name.to_string(),
    }
}

fn short(name: &str) -> &str {
    name.rsplit('.').next().unwrap_or(name)
}

fn slug(text: &str) -> String {
    text.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// Order of axis values: numbers by value, before texts by text.
fn cell_order(a: &Cell, b: &Cell) -> Ordering {
    match (a.number, b.number) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => Ordering::Less,
        (None, Some(_)) => Ordering::Greater,
        (None, None) => a.text.cmp(&b.text),
    }
}

/// The distinct non-null values of a column, in [`cell_order`].
fn distinct(cells: &[Cell]) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::new();
    for c in cells.iter().filter(|c| c.text.is_some()) {
        if !out.iter().any(|o| o.text == c.text) {
            out.push(c.clone());
        }
    }
    out.sort_by(cell_order);
    out
}

/// The summary's columns that the plots use, row by row.
struct Rows {
    series: Vec<String>,
    /// The series values in order of first appearance (their colour index).
    series_order: Vec<String>,
    axes: Vec<(String, Vec<Cell>)>,
    mean: Vec<Option<f64>>,
    low: Vec<Option<f64>>,
    high: Vec<Option<f64>>,
    n: Vec<Option<f64>>,
}

impl Rows {
    fn axis(&self, name: &str) -> &[Cell] {
        &self
            .axes
            .iter()
            .find(|(n, _)| n == name)
            .expect("every axis is read")
            .1
    }

    /// The axes among `names` with at least two distinct values.
    fn varying<'a>(&self, names: impl Iterator<Item = &'a String>) -> Vec<String> {
        names
            .filter(|n| distinct(self.axis(n)).len() >= 2)
            .cloned()
            .collect()
    }

    /// The combinations of values of `axes` (sorted), and for each the rows
    /// that belong to it: a row belongs where each axis has the value or
    /// is null there (the axis does not apply to it).
    fn panels(&self, axes: &[String]) -> Vec<Panel> {
        let height = self.series.len();
        let columns: Vec<&[Cell]> = axes.iter().map(|a| self.axis(a)).collect();
        let texts = |i: usize| -> Vec<Option<&str>> {
            columns.iter().map(|c| c[i].text.as_deref()).collect()
        };
        // The distinct complete combinations, each with a row that has it
        // (a hash set: linear in the rows, whatever the number of panels).
        let mut seen: std::collections::HashMap<Vec<Option<&str>>, usize> =
            std::collections::HashMap::new();
        for i in 0..height {
            let key = texts(i);
            if key.iter().all(Option::is_some) {
                seen.entry(key).or_insert(i);
            }
        }
        let mut combos: Vec<(Vec<Cell>, Vec<Option<&str>>)> = seen
            .into_iter()
            .map(|(key, i)| (columns.iter().map(|c| c[i].clone()).collect(), key))
            .collect();
        combos.sort_by(|(a, _), (b, _)| {
            a.iter()
                .zip(b)
                .map(|(x, y)| cell_order(x, y))
                .find(|o| o.is_ne())
                .unwrap_or(Ordering::Equal)
        });
        if combos.is_empty() {
            combos.push((Vec::new(), Vec::new()));
        }
        // A complete row belongs to its own combination; a row with a null
        // (an axis that does not apply to it) to every one it agrees with.
        let position: std::collections::HashMap<&Vec<Option<&str>>, usize> = combos
            .iter()
            .enumerate()
            .map(|(k, (_, key))| (key, k))
            .collect();
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); combos.len()];
        for i in 0..height {
            let key = texts(i);
            if let Some(&k) = position.get(&key) {
                rows[k].push(i);
            } else {
                for (k, (_, combo)) in combos.iter().enumerate() {
                    if key.iter().zip(combo).all(|(v, c)| v.is_none() || v == c) {
                        rows[k].push(i);
                    }
                }
            }
        }
        combos
            .into_iter()
            .zip(rows)
            .map(|((combo, _), rows)| {
                let named = axes
                    .iter()
                    .zip(combo)
                    .map(|(a, c)| (a.clone(), c.text.unwrap_or_default()))
                    .collect();
                (named, rows)
            })
            .collect()
    }
}

/// A panel: the values of the other axes that it shows (axis, value), and
/// the rows in it.
type Panel = (Vec<(String, String)>, Vec<usize>);

fn read_rows(
    summary: &DataFrame,
    metric: &str,
    series_axis: &str,
    axes: &[&str],
) -> Result<Rows, GridPlotError> {
    let height = summary.height();
    let series: Vec<String> = if summary.column(series_axis).is_ok() {
        axis_cells(summary, series_axis)?
            .into_iter()
            .map(|c| c.text.unwrap_or_else(|| "-".into()))
            .collect()
    } else {
        vec!["mean".to_string(); height]
    };
    let mut series_order: Vec<String> = Vec::new();
    for s in &series {
        if !series_order.contains(s) {
            series_order.push(s.clone());
        }
    }
    let mut axis_columns = Vec::new();
    for a in axes {
        if !axis_columns
            .iter()
            .any(|(n, _): &(String, Vec<Cell>)| n == a)
        {
            axis_columns.push((a.to_string(), axis_cells(summary, a)?));
        }
    }
    Ok(Rows {
        series,
        series_order,
        axes: axis_columns,
        mean: number_column(summary, &format!("{metric}_mean"))?,
        low: number_column(summary, &format!("{metric}_ci95_low"))?,
        high: number_column(summary, &format!("{metric}_ci95_high"))?,
        n: number_column(summary, &format!("{metric}_n"))?,
    })
}

fn panel_suffix(combo: &[(String, String)]) -> String {
    combo
        .iter()
        .map(|(a, v)| format!("{}={v}", short(a)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn duplicate_error(series: &str, at: &str) -> GridPlotError {
    GridPlotError::SeveralGroups {
        series: series.into(),
        at: at.into(),
    }
}

/// The line plot of one panel (`rows`) against `axis`.
fn line_panel(
    data: &Rows,
    rows: &[usize],
    axis: &str,
    metric_label: &str,
) -> Result<(LinePlot, bool), GridPlotError> {
    let xs = data.axis(axis);
    let x_values: Vec<f64> = rows.iter().filter_map(|&i| xs[i].number).collect();
    let (x_lo, x_hi) = x_values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let mut series = Vec::new();
    let (mut n_lo, mut n_hi) = (f64::INFINITY, 0.0_f64);
    let mut no_value = 0;
    let mut any_bar = false;
    for (k, name) in data.series_order.iter().enumerate() {
        let mine: Vec<usize> = rows
            .iter()
            .copied()
            .filter(|&i| data.series[i] == *name)
            .collect();
        let mut points: Vec<(f64, f64, usize)> = Vec::new();
        let mut flat: Option<usize> = None;
        for &i in &mine {
            let Some(mean) = data.mean[i].filter(|m| m.is_finite()) else {
                no_value += 1;
                continue;
            };
            match xs[i].number {
                Some(x) => {
                    if points.iter().any(|p| p.0 == x) {
                        return Err(duplicate_error(name, &format!("{axis} = {x}")));
                    }
                    points.push((x, mean, i));
                }
                None if flat.is_none() => flat = Some(i),
                None => return Err(duplicate_error(name, &format!("{axis} = null"))),
            }
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let bar = |x: f64, i: usize| {
            let n = data.n[i].unwrap_or(0.0);
            match (data.low[i], data.high[i]) {
                (Some(low), Some(high)) if n > 1.0 && low.is_finite() && high.is_finite() => {
                    Some(ErrorBar { x, low, high })
                }
                _ => None,
            }
        };
        for &(_, _, i) in &points {
            if let Some(n) = data.n[i] {
                (n_lo, n_hi) = (n_lo.min(n), n_hi.max(n));
            }
        }
        if !points.is_empty() {
            let error_bars: Vec<ErrorBar> =
                points.iter().filter_map(|&(x, _, i)| bar(x, i)).collect();
            any_bar |= !error_bars.is_empty();
            series.push(Series {
                colour: Some(k),
                error_bars,
                ..Series::line(name.clone(), points.iter().map(|p| (p.0, p.1)).collect())
            });
        }
        if let Some(i) = flat
            && x_lo <= x_hi
        {
            let mean = data.mean[i].unwrap_or(f64::NAN);
            if let Some(n) = data.n[i] {
                (n_lo, n_hi) = (n_lo.min(n), n_hi.max(n));
            }
            let error_bars: Vec<ErrorBar> =
                [bar(x_lo, i), bar(x_hi, i)].into_iter().flatten().collect();
            any_bar |= !error_bars.is_empty();
            series.push(Series {
                colour: Some(k),
                dashed: true,
                error_bars,
                ..Series::line(
                    format!("{name} (does not depend on {})", short(axis)),
                    vec![(x_lo, mean), (x_hi, mean)],
                )
            });
        }
    }
    let mut notes = Vec::new();
    let n_text = if n_lo == n_hi {
        format!("n = {n_lo}")
    } else {
        format!("n = {n_lo}–{n_hi}")
    };
    if any_bar {
        notes.push(format!(
            "error bars: 95 % CI of the mean ({n_text} ok runs)"
        ));
    } else if n_hi >= 1.0 {
        notes.push(format!("{n_text} ok run per point: no error bars"));
    }
    if no_value > 0 {
        notes.push(format!(
            "{no_value} group{} without an ok run not drawn",
            if no_value == 1 { "" } else { "s" }
        ));
    }
    // The grid's values of the axis are its ticks (when they are few).
    let mut ticks: Vec<f64> = x_values.clone();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    if ticks.len() > MAX_TICKS {
        ticks.clear();
    }
    let y_scale = metric_scale(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    if y_scale == Scale::Log {
        notes.push(format!(
            "log scale: the means span more than {}×",
            crate::output::plot::scale::METRIC_LOG_RATIO
        ));
    }
    let plot = LinePlot {
        x_label: axis_label(axis),
        y_label: metric_label.to_string(),
        series,
        legend_notes: notes,
        x_scale: axis_scale(x_values.iter().copied()),
        y_scale,
        x_ticks: ticks,
        ..LinePlot::default()
    };
    let drawable = !plot.series.is_empty();
    Ok((plot, drawable))
}

/// The heatmap of one series and panel over (`x_axis`, `y_axis`); None
/// when one of the axes does not apply to the series.
fn heatmap_panel(
    data: &Rows,
    rows: &[usize],
    series: &str,
    x_axis: &str,
    y_axis: &str,
    metric_label: &str,
) -> Result<Option<Heatmap>, GridPlotError> {
    let (xs, ys) = (data.axis(x_axis), data.axis(y_axis));
    let mine: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| data.series[i] == series && xs[i].text.is_some() && ys[i].text.is_some())
        .collect();
    if mine.is_empty() {
        return Ok(None);
    }
    let pick =
        |cells: &[Cell]| distinct(&mine.iter().map(|&i| cells[i].clone()).collect::<Vec<_>>());
    let (x_values, y_values) = (pick(xs), pick(ys));
    let mut values = vec![vec![None; x_values.len()]; y_values.len()];
    let mut seen = vec![vec![false; x_values.len()]; y_values.len()];
    for &i in &mine {
        let ix = x_values
            .iter()
            .position(|c| c.text == xs[i].text)
            .expect("listed");
        let iy = y_values
            .iter()
            .position(|c| c.text == ys[i].text)
            .expect("listed");
        if seen[iy][ix] {
            let at = format!(
                "{x_axis} = {}, {y_axis} = {}",
                xs[i].text.as_deref().unwrap_or_default(),
                ys[i].text.as_deref().unwrap_or_default()
            );
            return Err(duplicate_error(series, &at));
        }
        seen[iy][ix] = true;
        values[iy][ix] = data.mean[i].filter(|m| m.is_finite());
    }
    let not_in_grid = seen.iter().flatten().any(|s| !s);
    let texts = |cells: &[Cell]| {
        cells
            .iter()
            .map(|c| c.text.clone().unwrap_or_default())
            .collect()
    };
    let numbers = |cells: &[Cell]| -> Vec<f64> {
        let numbers: Vec<f64> = cells.iter().filter_map(|c| c.number).collect();
        if numbers.len() == cells.len() {
            numbers
        } else {
            Vec::new()
        }
    };
    let (x_numbers, y_numbers) = (numbers(&x_values), numbers(&y_values));
    Ok(Some(Heatmap {
        x_label: axis_label(x_axis),
        y_label: axis_label(y_axis),
        x_scale: axis_scale(x_numbers.iter().copied()),
        y_scale: axis_scale(y_numbers.iter().copied()),
        x_numbers,
        y_numbers,
        x_ticks: texts(&x_values),
        y_ticks: texts(&y_values),
        values,
        value_label: format!("mean {metric_label}"),
        missing_label: if not_in_grid {
            "no ok run, or not in the grid".into()
        } else {
            "no ok run (all diverged or failed)".into()
        },
        ..Heatmap::default()
    }))
}

/// The plots of the grid for `metric` (its label `metric_label`, with
/// unit, e.g. `RMS position error [m]`) from the summary table: a line plot
/// per numeric axis of `x_axes` (non-numeric axes and axes with one value
/// get none; see the module's text for the panels), and with `heatmap`
/// `(x axis, y axis)` a heatmap per series. Each with its file name and
/// heading. `Err` names a column the summary lacks or a summary the plots
/// cannot read (several groups at one point).
pub(crate) fn grid_plots(
    name: &str,
    summary: &DataFrame,
    metric: &str,
    metric_label: &str,
    series_axis: &str,
    x_axes: &[String],
    heatmap: Option<(&str, &str)>,
) -> Result<Vec<(Plot, String, String)>, GridPlotError> {
    let x_axes: Vec<String> = x_axes
        .iter()
        .filter(|a| a.as_str() != series_axis)
        .cloned()
        .collect();
    let mut all_axes: Vec<&str> = x_axes.iter().map(String::as_str).collect();
    if let Some((a, b)) = heatmap {
        all_axes.extend([a, b]);
    }
    let data = read_rows(summary, metric, series_axis, &all_axes)?;
    let mut out = Vec::new();
    for axis in &x_axes {
        let cells = data.axis(axis);
        let values = distinct(cells);
        if values.len() < 2 || values.iter().any(|c| c.number.is_none()) {
            continue;
        }
        let others = data.varying(x_axes.iter().filter(|a| *a != axis));
        let panels = data.panels(&others);
        let total = panels.len();
        for (k, (combo, rows)) in panels.into_iter().take(MAX_PANELS).enumerate() {
            let (mut plot, drawable) = line_panel(&data, &rows, axis, metric_label)?;
            if !drawable {
                continue;
            }
            let suffix = panel_suffix(&combo);
            plot.title = if suffix.is_empty() {
                format!("{name}: {metric_label} vs {}", short(axis))
            } else {
                format!("{name}: {metric_label} vs {} ({suffix})", short(axis))
            };
            let mut heading = format!("{metric_label} vs `{axis}`");
            if !suffix.is_empty() {
                heading.push_str(&format!(", {suffix}"));
            }
            if total > MAX_PANELS && k == 0 {
                heading.push_str(&format!(
                    " (plots for the first {MAX_PANELS} of {total} values of the other axes)"
                ));
            }
            let file = if total > 1 {
                format!("{}_vs_{}_{}.svg", slug(metric), slug(axis), k + 1)
            } else {
                format!("{}_vs_{}.svg", slug(metric), slug(axis))
            };
            out.push((Plot::Line(plot), file, heading));
        }
    }
    if let Some((xa, ya)) = heatmap {
        let others = data.varying(x_axes.iter().filter(|a| *a != xa && *a != ya));
        let panels = data.panels(&others);
        let mut count = 0;
        let mut total = 0;
        for series in &data.series_order {
            for (combo, rows) in &panels {
                let Some(mut map) = heatmap_panel(&data, rows, series, xa, ya, metric_label)?
                else {
                    continue;
                };
                total += 1;
                if count == MAX_PANELS {
                    continue;
                }
                count += 1;
                let mut what = series.clone();
                let suffix = panel_suffix(combo);
                if !suffix.is_empty() {
                    what.push_str(&format!(", {suffix}"));
                }
                map.title = format!("{name}: {metric_label}, {what}");
                let file = format!(
                    "{}_heatmap_{}{}.svg",
                    slug(metric),
                    slug(series),
                    if panels.len() > 1 {
                        format!(
                            "_{}",
                            panels.iter().position(|p| p.0 == *combo).unwrap_or(0) + 1
                        )
                    } else {
                        String::new()
                    }
                );
                out.push((
                    Plot::Heatmap(map),
                    file,
                    format!("{metric_label} over `{xa}` × `{ya}`: {what}"),
                ));
            }
        }
        if total > count
            && let Some(last) = out.last_mut()
        {
            last.2.push_str(&format!(
                " (the first {count} of {total} heatmaps are drawn)"
            ));
        }
    }
    Ok(out)
}

/// The metric of effort the Pareto plot trades against.
pub(crate) const EFFORT: &str = "control_effort";

/// The error metric of the Pareto plot: the first of `metrics` that
/// measures a tracking error (its name has `error`, or it is
/// `iae_position`); None when there is none.
pub(crate) fn pareto_error_metric(metrics: &[String]) -> Option<&str> {
    metrics
        .iter()
        .map(String::as_str)
        .find(|m| m.contains("error") || *m == "iae_position")
}

/// A metric's mean and 95 % CI columns, None when the summary lacks one.
fn metric_stats(
    summary: &DataFrame,
    metric: &str,
) -> Result<Option<[Vec<Option<f64>>; 3]>, GridPlotError> {
    let mut out = Vec::new();
    for stat in ["mean", "ci95_low", "ci95_high"] {
        let name = format!("{metric}_{stat}");
        if summary.column(&name).is_err() {
            return Ok(None);
        }
        out.push(number_column(summary, &name)?);
    }
    Ok(out.try_into().ok())
}

/// The Pareto plots of the summary: `error` (y, label `error_label`)
/// against [`EFFORT`] (x, label `effort_label`), one point per group
/// (configuration) with 95 % CI crosses where the summary has the
/// intervals, coloured by the series axis (one legend entry per variant),
/// and the non-dominated front ([`pareto_front`]: no other group has lower
/// or equal error and effort, one of them lower) joined by a black line
/// through rings. Groups are compared under the same conditions: one plot
/// per combination of the varying grouping axes that are not controller
/// settings (`controller.*`, e.g. one per mass factor); a group where
/// such an axis does not apply is in every plot. None without both
/// metrics in the summary, and a plot only where ≥ 2 groups have both
/// means. Each plot with its file name (`pareto.svg`, or `pareto_K.svg`
/// for several) and heading.
pub(crate) fn pareto_plots(
    name: &str,
    summary: &DataFrame,
    error: &str,
    (error_label, effort_label): (&str, &str),
    series_axis: &str,
    group_by: &[String],
) -> Result<Vec<(Plot, String, String)>, GridPlotError> {
    let (Some(err), Some(eff)) = (
        metric_stats(summary, error)?,
        metric_stats(summary, EFFORT)?,
    ) else {
        return Ok(Vec::new());
    };
    let axes: Vec<&str> = group_by
        .iter()
        .map(String::as_str)
        .filter(|a| *a != series_axis)
        .collect();
    let data = read_rows(summary, error, series_axis, &axes)?;
    let conditions = data.varying(
        group_by
            .iter()
            .filter(|a| *a != series_axis && !a.starts_with("controller.")),
    );
    let settings = data.varying(
        group_by
            .iter()
            .filter(|a| *a != series_axis && a.starts_with("controller.")),
    );
    let panels = data.panels(&conditions);
    let total = panels.len();
    let mut plots = Vec::new();
    for (combo, rows) in panels.iter().take(MAX_PANELS) {
        let rows: Vec<usize> = rows
            .iter()
            .copied()
            .filter(|&i| {
                err[0][i].is_some_and(f64::is_finite) && eff[0][i].is_some_and(f64::is_finite)
            })
            .collect();
        if rows.len() < 2 {
            continue;
        }
        let point = |i: usize| (eff[0][i].unwrap_or(f64::NAN), err[0][i].unwrap_or(f64::NAN));
        let bar =
            |stats: &[Vec<Option<f64>>; 3], at: f64, i: usize| match (stats[1][i], stats[2][i]) {
                (Some(low), Some(high)) if low.is_finite() && high.is_finite() => {
                    Some(ErrorBar { x: at, low, high })
                }
                _ => None,
            };
        let mut series = Vec::new();
        for (k, variant) in data.series_order.iter().enumerate() {
            let mine: Vec<usize> = rows
                .iter()
                .copied()
                .filter(|&i| data.series[i] == *variant)
                .collect();
            if mine.is_empty() {
                continue;
            }
            // Several configurations of one variant: each point says which.
            let point_labels = if mine.len() > 1 {
                mine.iter()
                    .map(|&i| {
                        settings
                            .iter()
                            .filter_map(|a| {
                                let text = data.axis(a)[i].text.as_ref()?;
                                Some(format!("{}={text}", short(a)))
                            })
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .collect()
            } else {
                Vec::new()
            };
            series.push(Series {
                colour: Some(k),
                marker: Marker::Dot,
                no_line: true,
                error_bars: mine
                    .iter()
                    .filter_map(|&i| bar(&err, point(i).0, i))
                    .collect(),
                x_error_bars: mine
                    .iter()
                    .filter_map(|&i| bar(&eff, point(i).1, i))
                    .collect(),
                point_labels,
                ..Series::line(variant.clone(), mine.iter().map(|&i| point(i)).collect())
            });
        }
        let points: Vec<(f64, f64)> = rows.iter().map(|&i| point(i)).collect();
        let front = pareto_front(&points);
        series.push(Series {
            is_reference: true,
            marker: Marker::Ring,
            ..Series::line(
                format!(
                    "non-dominated front ({} of {} configurations)",
                    front.len(),
                    points.len()
                ),
                front.iter().map(|&k| points[k]).collect(),
            )
        });
        let suffix = panel_suffix(combo);
        let title = if suffix.is_empty() {
            format!("{name}: {error} vs {EFFORT}")
        } else {
            format!("{name}: {error} vs {EFFORT} ({suffix})")
        };
        let mut heading = format!(
            "Pareto: {error} against {EFFORT}, one point per configuration, the non-dominated front marked"
        );
        if !suffix.is_empty() {
            heading.push_str(&format!(", {suffix}"));
        }
        if total > MAX_PANELS && plots.is_empty() {
            heading.push_str(&format!(
                " (plots for the first {MAX_PANELS} of {total} combinations of the other axes)"
            ));
        }
        let plot = LinePlot {
            title,
            x_label: effort_label.to_string(),
            y_label: error_label.to_string(),
            x_scale: metric_scale(points.iter().map(|p| p.0)),
            y_scale: metric_scale(points.iter().map(|p| p.1)),
            legend_notes: vec![
                "lower is better on both axes".into(),
                "crosses: 95 % CI of the mean of each metric".into(),
            ],
            series,
            ..LinePlot::default()
        };
        plots.push((Plot::Line(plot), heading));
    }
    let several = plots.len() > 1;
    Ok(plots
        .into_iter()
        .enumerate()
        .map(|(k, (plot, heading))| {
            let file = if several {
                format!("pareto_{}.svg", k + 1)
            } else {
                "pareto.svg".to_string()
            };
            (plot, file, heading)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::plot::{has_text, has_words};

    const FACTOR: &str = "disturbance.mass_change.factor";
    const ETA: &str = "controller.fuzzy.eta";

    /// The ablation's shape: ff and ff+pd have no η (null), ff+pd+fuzzy
    /// has η = 30 and 150; mass factor 1 and 2. The metric `m`: mean,
    /// CI, n per group; ff+pd+fuzzy at (2, 150) has no ok run.
    fn summary() -> DataFrame {
        let variant = [
            "ff",
            "ff",
            "ff+pd",
            "ff+pd",
            "ff+pd+fuzzy",
            "ff+pd+fuzzy",
            "ff+pd+fuzzy",
            "ff+pd+fuzzy",
        ];
        let factor = [1.0, 2.0, 1.0, 2.0, 1.0, 1.0, 2.0, 2.0];
        let eta = [
            None,
            None,
            None,
            None,
            Some(30.0),
            Some(150.0),
            Some(30.0),
            Some(150.0),
        ];
        let mean = [
            Some(2.0),
            Some(3.0),
            Some(0.5),
            Some(0.9),
            Some(0.1),
            Some(0.2),
            Some(0.3),
            None,
        ];
        let low = [
            Some(1.5),
            Some(2.5),
            Some(0.4),
            Some(0.8),
            None,
            Some(0.1),
            Some(0.25),
            None,
        ];
        let high = [
            Some(2.5),
            Some(3.5),
            Some(0.6),
            Some(1.0),
            None,
            Some(0.3),
            Some(0.35),
            None,
        ];
        let n: [u32; 8] = [5, 5, 5, 5, 1, 5, 4, 0];
        DataFrame::new(
            8,
            vec![
                Column::new("variant".into(), variant),
                Column::new(FACTOR.into(), factor),
                Column::new(ETA.into(), eta),
                Column::new("m_mean".into(), mean),
                Column::new("m_ci95_low".into(), low),
                Column::new("m_ci95_high".into(), high),
                Column::new("m_n".into(), n),
            ],
        )
        .unwrap()
    }

    fn axes() -> Vec<String> {
        vec![FACTOR.to_string(), ETA.to_string()]
    }

    fn lines(plots: &[(Plot, String, String)]) -> Vec<(&LinePlot, &str)> {
        plots
            .iter()
            .filter_map(|(p, f, _)| match p {
                Plot::Line(l) => Some((l, f.as_str())),
                _ => None,
            })
            .collect()
    }

    fn series<'a>(plot: &'a LinePlot, label: &str) -> &'a Series {
        plot.series
            .iter()
            .find(|s| s.label == label)
            .unwrap_or_else(|| panic!("no series {label} in {:?}", plot.series))
    }

    #[test]
    fn a_number_column_reads_the_numbers_its_cells_read() {
        let values = [
            AnyValue::Null,
            AnyValue::Boolean(true),
            AnyValue::Float64(0.25),
            AnyValue::Float32(1.5),
            AnyValue::Int64(-3),
            AnyValue::Int32(7),
            AnyValue::UInt64(9),
            AnyValue::UInt32(11),
            AnyValue::String("2.5"),
            AnyValue::String("inf"),
            AnyValue::String("x"),
        ];
        for v in values {
            assert_eq!(cell_number(v.clone()), cell(v.clone()).number, "{v:?}");
        }
    }

    #[test]
    fn one_plot_per_value_of_the_other_axis_with_ci_error_bars() {
        let plots = grid_plots(
            "ablation",
            &summary(),
            "m",
            "RMS [m]",
            "variant",
            &axes(),
            None,
        )
        .unwrap();
        let lines = lines(&plots);
        // vs factor: one plot per η (30, 150); vs η: one plot per factor (1, 2).
        let files: Vec<&str> = lines.iter().map(|l| l.1).collect();
        assert_eq!(
            files,
            [
                "m_vs_disturbance_mass_change_factor_1.svg",
                "m_vs_disturbance_mass_change_factor_2.svg",
                "m_vs_controller_fuzzy_eta_1.svg",
                "m_vs_controller_fuzzy_eta_2.svg",
            ]
        );
        let (at30, _) = lines[0];
        assert_eq!(at30.title, "ablation: RMS [m] vs factor (eta=30)");
        assert_eq!(at30.x_label, "disturbance.mass_change.factor [-]");
        assert_eq!(at30.y_label, "RMS [m]");
        // ff and ff+pd have no η: they belong to every η plot.
        let ff = series(at30, "ff");
        assert_eq!(ff.points, vec![(1.0, 2.0), (2.0, 3.0)]);
        assert_eq!(
            ff.error_bars,
            vec![
                ErrorBar {
                    x: 1.0,
                    low: 1.5,
                    high: 2.5
                },
                ErrorBar {
                    x: 2.0,
                    low: 2.5,
                    high: 3.5
                },
            ]
        );
        assert_eq!(ff.colour, Some(0));
        assert_eq!(series(at30, "ff+pd").colour, Some(1));
        // η = 30: factor 1 has n = 1 (no bar), factor 2 has its CI.
        let fuzzy = series(at30, "ff+pd+fuzzy");
        assert_eq!(fuzzy.points, vec![(1.0, 0.1), (2.0, 0.3)]);
        assert_eq!(
            fuzzy.error_bars,
            vec![ErrorBar {
                x: 2.0,
                low: 0.25,
                high: 0.35
            }]
        );
        assert_eq!(fuzzy.colour, Some(2));
        assert_eq!(
            at30.legend_notes,
            vec!["error bars: 95 % CI of the mean (n = 1–5 ok runs)"]
        );
        // η = 150: the group without an ok run is left out and said so.
        let (at150, _) = lines[1];
        assert_eq!(series(at150, "ff+pd+fuzzy").points, vec![(1.0, 0.2)]);
        assert!(
            at150
                .legend_notes
                .contains(&"1 group without an ok run not drawn".to_string())
        );
        // vs η at factor 1: ff and ff+pd do not depend on η: dashed flat lines.
        let (eta1, _) = lines[2];
        let flat = series(eta1, "ff+pd (does not depend on eta)");
        assert!(flat.dashed);
        assert_eq!(flat.points, vec![(30.0, 0.5), (150.0, 0.5)]);
        assert_eq!(
            series(eta1, "ff+pd+fuzzy").points,
            vec![(30.0, 0.1), (150.0, 0.2)]
        );
        // The SVG carries it all.
        let svg = Plot::Line(at30.clone()).to_svg(900, 650).unwrap();
        for t in [
            "ablation: RMS [m] vs factor (eta=30)",
            "disturbance.mass_change.factor [-]",
            "RMS [m]",
            "ff",
            "ff+pd",
            "ff+pd+fuzzy",
        ] {
            assert!(has_text(&svg, t), "{t}");
        }
        assert!(has_words(
            &svg,
            "error bars: 95 % CI of the mean (n = 1–5 ok runs)"
        ));
    }

    #[test]
    fn heatmap_per_series_that_has_both_axes() {
        let plots = grid_plots(
            "ablation",
            &summary(),
            "m",
            "RMS [m]",
            "variant",
            &axes(),
            Some((ETA, FACTOR)),
        )
        .unwrap();
        let maps: Vec<_> = plots
            .iter()
            .filter_map(|(p, f, h)| match p {
                Plot::Heatmap(m) => Some((m, f, h)),
                _ => None,
            })
            .collect();
        // Only ff+pd+fuzzy has η.
        assert_eq!(maps.len(), 1);
        let (map, file, heading) = maps[0];
        assert_eq!(file, "m_heatmap_ff_pd_fuzzy.svg");
        assert_eq!(
            heading,
            "RMS [m] over `controller.fuzzy.eta` × `disturbance.mass_change.factor`: ff+pd+fuzzy"
        );
        assert_eq!(map.x_ticks, ["30", "150"]);
        assert_eq!(map.y_ticks, ["1", "2"]);
        assert_eq!(
            map.values,
            vec![vec![Some(0.1), Some(0.2)], vec![Some(0.3), None]]
        );
        assert_eq!(map.value_label, "mean RMS [m]");
        assert_eq!(map.missing_label, "no ok run (all diverged or failed)");
        let svg = Plot::Heatmap(map.clone()).to_svg(900, 650).unwrap();
        assert!(
            has_text(&svg, "no ok run")
                && has_text(&svg, "(all diverged or failed)")
                && has_text(&svg, "mean RMS [m]")
        );
    }

    #[test]
    fn axis_values_as_text_of_numbers_are_numeric_and_text_axes_get_no_line_plot() {
        let mut s = summary();
        let text: Vec<String> = ["1", "2", "1", "2", "1", "1", "2", "2"]
            .iter()
            .map(|v| v.to_string())
            .collect();
        s.replace(FACTOR, Column::new(FACTOR.into(), text)).unwrap();
        // η is not among the axes: the fuzzy rows at one factor are two groups.
        let err = grid_plots(
            "a",
            &s,
            "m",
            "RMS [m]",
            "variant",
            &[FACTOR.to_string()],
            None,
        );
        // Several fuzzy groups at factor 1 (η 30 and 150) cannot be one point.
        assert!(
            err.unwrap_err().to_string().contains("several groups"),
            "ambiguous summary"
        );
        let plots = grid_plots("a", &s, "m", "RMS [m]", "variant", &axes(), None).unwrap();
        assert_eq!(
            series(lines(&plots)[0].0, "ff").points,
            vec![(1.0, 2.0), (2.0, 3.0)]
        );
        // A text axis: no line plot against it.
        let mut s = summary();
        s.replace(
            ETA,
            Column::new(ETA.into(), ["a", "a", "a", "a", "x", "y", "x", "y"]),
        )
        .unwrap();
        let plots = grid_plots("a", &s, "m", "RMS [m]", "variant", &axes(), None).unwrap();
        assert!(lines(&plots).iter().all(|l| !l.1.contains("eta")));
    }

    /// ff, ff+pd and ff+pd+fuzzy at η = 30, 150, 600 (ff and ff+pd without
    /// η), one mass factor; rms: ff's 1.1 m against ≈ 0.003 m; effort.
    fn eta_summary() -> DataFrame {
        let variant = ["ff", "ff+pd", "ff+pd+fuzzy", "ff+pd+fuzzy", "ff+pd+fuzzy"];
        let eta = [None, None, Some(30.0), Some(150.0), Some(600.0)];
        let rms = [1.1, 0.0034, 0.0031, 0.0030, 0.0032];
        let rms_low = [1.0, 0.0030, 0.0028, 0.0027, 0.0029];
        let rms_high = [1.2, 0.0038, 0.0034, 0.0033, 0.0035];
        // Effort: ff cheapest (and worst); each step to more effort lowers
        // the error up to η 150, the lowest; η 600 costs more for more error.
        let effort = [1.0, 2.0, 2.5, 3.0, 6.0];
        let effort_low = [0.9, 1.9, 2.4, 2.9, 5.5];
        let effort_high = [1.1, 2.1, 2.6, 3.1, 6.5];
        DataFrame::new(
            5,
            vec![
                Column::new("variant".into(), variant),
                Column::new(ETA.into(), eta),
                Column::new("rms_mean".into(), rms),
                Column::new("rms_ci95_low".into(), rms_low),
                Column::new("rms_ci95_high".into(), rms_high),
                Column::new("rms_n".into(), [8u32; 5]),
                Column::new("control_effort_mean".into(), effort),
                Column::new("control_effort_ci95_low".into(), effort_low),
                Column::new("control_effort_ci95_high".into(), effort_high),
            ],
        )
        .unwrap()
    }

    #[test]
    fn eta_spanning_ten_times_is_a_log_axis_and_one_far_variant_makes_y_log() {
        let plots = grid_plots(
            "ablation",
            &eta_summary(),
            "rms",
            "RMS [m]",
            "variant",
            &[ETA.to_string()],
            None,
        )
        .unwrap();
        let (plot, file) = lines(&plots)[0];
        assert_eq!(file, "rms_vs_controller_fuzzy_eta.svg");
        assert_eq!(plot.x_scale, Scale::Log);
        assert_eq!(plot.x_ticks, vec![30.0, 150.0, 600.0]);
        // 1.1 / 0.003 = 367 > 100: log.
        assert_eq!(plot.y_scale, Scale::Log);
        let svg = Plot::Line(plot.clone()).to_svg(1000, 650).unwrap();
        for t in [
            "30",
            "150",
            "600",
            "controller.fuzzy.eta (learning rate η) [-] (log scale)",
        ] {
            assert!(has_text(&svg, t), "{t} missing");
        }
        assert!(has_text(&svg, "RMS [m] (log scale)"));
        // Without ff the means span 0.0030 … 0.0034: linear.
        let without_ff = eta_summary().slice(1, 4);
        let plots = grid_plots(
            "a",
            &without_ff,
            "rms",
            "RMS [m]",
            "variant",
            &[ETA.to_string()],
            None,
        )
        .unwrap();
        assert_eq!(lines(&plots)[0].0.y_scale, Scale::Linear);
        // η = 30, 150 (5×): linear, as in `summary()`.
        let plots = grid_plots("a", &summary(), "m", "RMS [m]", "variant", &axes(), None).unwrap();
        assert_eq!(lines(&plots)[2].0.x_scale, Scale::Linear);
    }

    #[test]
    fn pareto_plot_has_a_point_per_configuration_crosses_and_the_front() {
        assert_eq!(
            pareto_error_metric(&[
                "control_effort".into(),
                "rms_position_error_after_change".into()
            ]),
            Some("rms_position_error_after_change")
        );
        assert_eq!(pareto_error_metric(&["control_effort".into()]), None);
        let plots = pareto_plots(
            "ablation",
            &eta_summary(),
            "rms",
            ("RMS [m]", "effort [N² m² s]"),
            "variant",
            &["variant".into(), ETA.into()],
        )
        .unwrap();
        assert_eq!(plots.len(), 1);
        let (Plot::Line(plot), file, heading) = &plots[0] else {
            panic!("a line plot")
        };
        assert_eq!(file, "pareto.svg");
        assert!(
            heading.starts_with("Pareto: rms against control_effort"),
            "{heading}"
        );
        assert_eq!(
            (plot.x_label.as_str(), plot.y_label.as_str()),
            ("effort [N² m² s]", "RMS [m]")
        );
        // One series per variant, points only, with both bars.
        let fuzzy = series(plot, "ff+pd+fuzzy");
        assert!(fuzzy.no_line && fuzzy.marker == Marker::Dot);
        assert_eq!(
            fuzzy.points,
            vec![(2.5, 0.0031), (3.0, 0.0030), (6.0, 0.0032)]
        );
        assert_eq!(fuzzy.point_labels, ["eta=30", "eta=150", "eta=600"]);
        assert_eq!(
            fuzzy.error_bars[0],
            ErrorBar {
                x: 2.5,
                low: 0.0028,
                high: 0.0034
            }
        );
        assert_eq!(
            fuzzy.x_error_bars[2],
            ErrorBar {
                x: 0.0032,
                low: 5.5,
                high: 6.5
            }
        );
        assert!(series(plot, "ff").point_labels.is_empty());
        // Front: ff (least effort), ff+pd, η 30 and η 150 (the least
        // error) each trade effort for error; η 600 is dominated by η 150
        // (6 > 3 and 0.0032 > 0.0030).
        let front = series(plot, "non-dominated front (4 of 5 configurations)");
        assert_eq!(
            front.points,
            vec![(1.0, 1.1), (2.0, 0.0034), (2.5, 0.0031), (3.0, 0.0030)]
        );
        assert_eq!(front.marker, Marker::Ring);
        // The errors span 367×: log; effort 1 … 6: linear.
        assert_eq!((plot.x_scale, plot.y_scale), (Scale::Linear, Scale::Log));
        let svg = Plot::Line(plot.clone()).to_svg(1000, 650).unwrap();
        for t in ["ff", "ff+pd", "ff+pd+fuzzy", "eta=600"] {
            assert!(has_text(&svg, t), "{t} missing");
        }
        assert!(has_words(
            &svg,
            "non-dominated front (4 of 5 configurations)"
        ));
        // Without control_effort, or with one group: no plot.
        let no_effort = eta_summary().drop("control_effort_mean").unwrap();
        let groups = ["variant".to_string(), ETA.to_string()];
        assert!(
            pareto_plots("a", &no_effort, "rms", ("", ""), "variant", &groups)
                .unwrap()
                .is_empty()
        );
        let one = eta_summary().slice(0, 1);
        assert!(
            pareto_plots("a", &one, "rms", ("", ""), "variant", &groups)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn pareto_plots_compare_configurations_under_one_condition_at_a_time() {
        // `summary()` has two mass factors: one Pareto plot per factor;
        // ff and ff+pd (no η) are in both.
        let mut s = summary();
        for stat in ["mean", "ci95_low", "ci95_high"] {
            let c = s.column(&format!("m_{stat}")).unwrap().clone();
            s.with_column(c.with_name(format!("control_effort_{stat}").into()))
                .unwrap();
        }
        let groups = ["variant".to_string(), FACTOR.to_string(), ETA.to_string()];
        let plots = pareto_plots("a", &s, "m", ("", ""), "variant", &groups).unwrap();
        let files: Vec<&str> = plots.iter().map(|p| p.1.as_str()).collect();
        assert_eq!(files, ["pareto_1.svg", "pareto_2.svg"]);
        assert!(plots[1].2.ends_with(", factor=2"), "{}", plots[1].2);
        let Plot::Line(second) = &plots[1].0 else {
            panic!()
        };
        // Factor 2: ff (3, 3), ff+pd (0.9, 0.9), fuzzy η 30 (0.3, 0.3); η 150 has no mean.
        assert_eq!(series(second, "ff").points, vec![(3.0, 3.0)]);
        assert_eq!(series(second, "ff+pd+fuzzy").points, vec![(0.3, 0.3)]);
    }

    #[test]
    fn pareto_plots_stop_at_max_panels_and_say_how_many_there_were() {
        // 20 mass factors × 2 variants × 2 configurations: 20 conditions.
        let n = 20 * 4;
        let factor: Vec<f64> = (0..n).map(|i| 1.0 + (i / 4) as f64 * 0.1).collect();
        let variant: Vec<&str> = (0..n).map(|i| ["a", "b"][i % 2]).collect();
        let eta: Vec<f64> = (0..n).map(|i| [30.0, 150.0][(i / 2) % 2]).collect();
        let value: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut columns = vec![
            Column::new("variant".into(), variant),
            Column::new(FACTOR.into(), factor),
            Column::new(ETA.into(), eta),
            Column::new("m_n".into(), vec![1u32; n]),
        ];
        for metric in ["m", "control_effort"] {
            for stat in ["mean", "ci95_low", "ci95_high"] {
                columns.push(Column::new(
                    format!("{metric}_{stat}").into(),
                    value.clone(),
                ));
            }
        }
        let s = DataFrame::new(n, columns).unwrap();
        let groups = ["variant".to_string(), FACTOR.to_string(), ETA.to_string()];
        let plots = pareto_plots("a", &s, "m", ("", ""), "variant", &groups).unwrap();
        assert_eq!(plots.len(), MAX_PANELS);
        assert!(
            plots[0].2.ends_with(&format!(
                "(plots for the first {MAX_PANELS} of 20 combinations of the other axes)"
            )),
            "{}",
            plots[0].2
        );
        assert!(!plots[1].2.contains("plots for the first"));
        // Each condition holds its own 4 configurations, in factor order.
        let Plot::Line(first) = &plots[0].0 else {
            panic!()
        };
        assert_eq!(series(first, "a").points, vec![(1.0, 1.0), (3.0, 3.0)]);
    }

    #[test]
    fn a_missing_column_is_named() {
        let err =
            grid_plots("a", &summary(), "rms", "RMS [m]", "variant", &axes(), None).unwrap_err();
        assert_eq!(err, GridPlotError::MissingColumn("rms_mean".into()));
        let err = grid_plots(
            "a",
            &summary(),
            "m",
            "RMS [m]",
            "variant",
            &["robot.mass".into()],
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("`robot.mass`"), "{err}");
    }
}
