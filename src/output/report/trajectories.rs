//! The trajectory part of a report: reading the recorded per-step series
//! (`trajectories/<run_id>.parquet`), verified against the checksum in the
//! run's record (`runs/<run_id>.json`: runs that record trajectories run
//! one by one, so their records are never in a lane batch's pack) before
//! it is used, and the plots drawn from them: the paths against the
//! reference and the position error over time (with a marker at the mass
//! change) of one run per variant (replicate 0, or the variant's first
//! run), and with replicates the mean position error over the replicates
//! of that run's cell with a band of the 95 % confidence interval of the
//! mean, cut at 0.

use std::path::Path;

use super::{ExperimentResults, RunSummary};
use crate::output::parquet::read_parquet;
use crate::output::plot::{ErrorBar, LinePlot, Series, VerticalMarker, decimate};
use crate::output::text::markdown_text;
use crate::results::{Distrust, RecordError, RunRecord, Store, trajectory_name};
use crate::stats::describe;

/// At most this many runs (one per variant) or replicate groups are drawn
/// in one plot (one palette colour each).
const MAX_PLOTTED_RUNS: usize = 8;

/// The axis that names the variant of a run (see `runs_table`).
const VARIANT: &str = "variant";

/// Points kept per plotted line.
const MAX_POINTS: usize = 1500;

/// The axis that numbers the replicates of a cell (see `runs_table`).
const REPLICATE: &str = "replicate";

/// Legend text of the crosses where a diverged run leaves the frame.
const EXIT_LABEL: &str = "diverged, leaves the frame";

/// Per-step series of one run read from its trajectory part file.
#[derive(Debug, Clone)]
pub(super) struct RunTrajectory {
    label: String,
    ok: bool,
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    p: Vec<f64>,
}

/// The recorded trajectories of an experiment, as far as they can be trusted.
pub(super) struct Trajectories {
    /// The runs drawn one by one: one per variant (per cell without a
    /// `variant` axis), the first [`MAX_PLOTTED_RUNS`] variants in run
    /// order, each its replicate 0 (or, without one, its first run) among
    /// the runs with a sound part file.
    runs: Vec<RunTrajectory>,
    /// With replicates: for each drawn run, the ok runs of its cell (every
    /// axis but the replicate and the drawn keys) with a sound part file.
    groups: Vec<(String, Vec<RunTrajectory>)>,
    /// Whether the runs have replicates (a `replicate` axis).
    replicates: bool,
    /// Whether the runs have a `variant` axis.
    variants: bool,
    /// The variants (cells without a variant axis) with a sound part file.
    shown_of: usize,
    /// Runs with a sound part file.
    recorded: usize,
    /// Runs whose record says a part file was written but that have none.
    missing: usize,
    /// Whether the experiment (`record.trajectories`) asks for trajectories.
    asked: bool,
    /// One line per part file that was not used, with the reason.
    skipped: Vec<String>,
    /// The mass changes of the drawn runs: (time [s], factor), distinct.
    mass_changes: Vec<(f64, f64)>,
}

fn read_trajectory(path: &Path, run: &RunSummary) -> polars::prelude::PolarsResult<RunTrajectory> {
    let frame = read_parquet(path)?;
    let get = |name: &str| -> polars::prelude::PolarsResult<Vec<f64>> {
        let c = frame.column(name)?.f64()?;
        Ok(c.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    };
    let (e_x, e_y) = (get("e_x")?, get("e_y")?);
    Ok(RunTrajectory {
        label: run.label(),
        ok: run.status == "ok",
        t: get("t")?,
        x: get("x")?,
        y: get("y")?,
        x_ref: get("x_ref")?,
        y_ref: get("y_ref")?,
        p: e_x.iter().zip(&e_y).map(|(a, b)| a.hypot(*b)).collect(),
    })
}

/// A run's label without the axes that differ between the replicates of a
/// cell (`replicate` and the keys drawn per replicate).
fn group_label(run: &RunSummary, replicate_axes: &[String]) -> String {
    RunSummary {
        axes: run
            .axes
            .iter()
            .filter(|(n, _)| !replicate_axes.iter().any(|a| **a == **n))
            .cloned()
            .collect(),
        ..run.clone()
    }
    .label()
}

fn zip_points(a: &[f64], b: &[f64]) -> Vec<(f64, f64)> {
    decimate(
        &a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>(),
        MAX_POINTS,
    )
}

/// Why a part file is skipped for its record, as the report says it.
fn record_problem(error: &RecordError) -> String {
    match error {
        RecordError::Unreadable { source, .. } => format!("its record cannot be read ({source})"),
        RecordError::Untrusted {
            why: Distrust::OtherRun { .. },
            ..
        } => "its record is another run's".into(),
        RecordError::Untrusted { why, .. } => format!("its record: {why}"),
        RecordError::NoLine { .. } => "its record cannot be read".into(),
    }
}

/// What a drawn run stands for: its variant, or without a `variant` axis
/// its cell (the label without the replicate axes).
fn plot_key(run: &RunSummary, replicate_axes: &[String]) -> String {
    match run.axes.iter().find(|(n, _)| &**n == VARIANT) {
        Some((_, v)) => v.clone(),
        None => group_label(run, replicate_axes),
    }
}

/// The legend text of a drawn run: its cell's label (without the replicate
/// and the drawn keys, which the legend's note covers), and its replicate
/// when that is not 0.
fn drawn_label(run: &RunSummary, replicate_axes: &[String]) -> String {
    let cell = group_label(run, replicate_axes);
    match run.axes.iter().find(|(n, _)| &**n == REPLICATE) {
        Some((_, r)) if r != "0" => format!("{cell} (replicate {r})"),
        _ => cell,
    }
}

/// Whether a run is replicate 0 (true without replicates).
fn is_first_replicate(run: &RunSummary) -> bool {
    run.axes
        .iter()
        .find(|(n, _)| &**n == REPLICATE)
        .is_none_or(|(_, v)| v == "0")
}

/// Which runs the plots draw, from the runs with a sound part file (their
/// indices into `runs`, in run order): one per key ([`plot_key`]), replicate 0
/// where there is one, else the key's first run, for the first
/// [`MAX_PLOTTED_RUNS`] keys in order of their first run; and the number of
/// keys.
fn pick_runs(
    runs: &[RunSummary],
    sound: &[usize],
    replicate_axes: &[String],
) -> (Vec<usize>, usize) {
    let mut keys: Vec<(String, usize)> = Vec::new();
    for &i in sound {
        let key = plot_key(&runs[i], replicate_axes);
        match keys.iter_mut().find(|(k, _)| *k == key) {
            Some((_, chosen)) => {
                if !is_first_replicate(&runs[*chosen]) && is_first_replicate(&runs[i]) {
                    *chosen = i;
                }
            }
            None => keys.push((key, i)),
        }
    }
    let count = keys.len();
    (
        keys.into_iter()
            .take(MAX_PLOTTED_RUNS)
            .map(|(_, i)| i)
            .collect(),
        count,
    )
}

/// Read the trajectories of `results` from `results_dir`, each part file
/// checked against the SHA-256 in its run's verified record first; a part
/// that fails (no record, a record that fails its own checksum, a
/// mismatching or unreadable file) is skipped with one line saying why.
/// Only the runs the plots draw ([`pick_runs`]) and, with replicates, the
/// ok runs of their cells are read.
pub(super) fn read_trajectories(results_dir: &Path, results: &ExperimentResults) -> Trajectories {
    let has_replicates = results
        .runs
        .first()
        .is_some_and(|r| r.axes.iter().any(|(n, _)| &**n == REPLICATE));
    let has_variants = results
        .runs
        .first()
        .is_some_and(|r| r.axes.iter().any(|(n, _)| &**n == VARIANT));
    let asked = results.experiment.trajectories;
    // The axes that differ between the replicates of a cell.
    let mut replicate_axes = vec![REPLICATE.to_string()];
    replicate_axes.extend(results.experiment.drawn.iter().cloned());
    // Runs that record trajectories run one by one, so their records are
    // single files, never pack lines.
    let store = Store::at(results_dir);
    let mut out = Trajectories {
        runs: Vec::new(),
        groups: Vec::new(),
        replicates: has_replicates,
        variants: has_variants,
        shown_of: 0,
        recorded: 0,
        missing: 0,
        asked,
        skipped: Vec::new(),
        mass_changes: Vec::new(),
    };
    // The runs with a sound part file, and their records.
    let mut sound: Vec<(usize, RunRecord)> = Vec::new();
    for (index, run) in results.runs.iter().enumerate() {
        let name = trajectory_name(&run.run_id);
        let path = store.trajectory_path(&run.run_id);
        let record: Result<Option<RunRecord>, RecordError> = store.load(&run.run_id);
        let claims_part = matches!(&record, Ok(Some(r)) if r.trajectory.is_some());
        if !path.is_file() {
            out.missing += usize::from(claims_part);
            continue;
        }
        let record = match record {
            Ok(Some(r)) => r,
            Ok(None) => {
                out.skipped.push(format!(
                    "`{name}` skipped: its run has no record to check it against"
                ));
                continue;
            }
            Err(error) => {
                out.skipped
                    .push(format!("`{name}` skipped: {}", record_problem(&error)));
                continue;
            }
        };
        if let Err(error) = store.verify_trajectory(&record) {
            out.skipped.push(format!("`{name}` skipped: {}", error.why));
            continue;
        }
        sound.push((index, record));
    }
    out.recorded = sound.len();
    let indices: Vec<usize> = sound.iter().map(|(i, _)| *i).collect();
    let (picked, keys) = pick_runs(&results.runs, &indices, &replicate_axes);
    out.shown_of = keys;
    // Read each wanted part once: a drawn run may also be in its cell's band.
    let mut cache: Vec<(usize, Option<RunTrajectory>)> = Vec::new();
    let mut read = |out: &mut Trajectories, index: usize| -> Option<RunTrajectory> {
        if let Some((_, t)) = cache.iter().find(|(i, _)| *i == index) {
            return t.clone();
        }
        let run = &results.runs[index];
        let path = store.trajectory_path(&run.run_id);
        let t = match read_trajectory(&path, run) {
            Ok(t) => Some(t),
            Err(e) => {
                out.recorded -= 1;
                out.skipped.push(format!(
                    "`{}` skipped: cannot read it ({e})",
                    trajectory_name(&run.run_id)
                ));
                None
            }
        };
        cache.push((index, t.clone()));
        t
    };
    for &index in &picked {
        let Some(mut trajectory) = read(&mut out, index) else {
            continue;
        };
        trajectory.label = drawn_label(&results.runs[index], &replicate_axes);
        let record = &sound.iter().find(|(i, _)| *i == index).expect("sound").1;
        if let Some(change) = &record.config.disturbance.mass_change
            && !out.mass_changes.contains(&(change.at, change.factor))
        {
            out.mass_changes.push((change.at, change.factor));
        }
        out.runs.push(trajectory);
        if has_replicates {
            let run = &results.runs[index];
            let group = group_label(run, &replicate_axes);
            let members: Vec<usize> = indices
                .iter()
                .copied()
                .filter(|&i| {
                    let other = &results.runs[i];
                    other.status == "ok" && group_label(other, &replicate_axes) == group
                })
                .collect();
            let members: Vec<RunTrajectory> = members
                .into_iter()
                .filter_map(|i| read(&mut out, i))
                .collect();
            if !members.is_empty() && !out.groups.iter().any(|(g, _)| *g == group) {
                out.groups.push((group, members));
            }
        }
    }
    out
}

/// A point of the replicate band: the time [s], the mean position error
/// [m] over the replicates, and the band's lower and upper end [m].
type BandPoint = (f64, f64, f64, f64);

/// The mean position error over the replicates of a group at each
/// recorded time with its 95 % confidence interval, x̄ ± t_{0.975, n−1}·s/√n
/// ([`crate::stats::describe`]'s `ci95`, i.e. [`crate::stats::mean_interval`]),
/// the lower end cut at 0 (a position error is never negative), when at
/// least two replicates share one time grid.
fn replicate_band(members: &[RunTrajectory]) -> Option<Vec<BandPoint>> {
    let first = members.first()?;
    if members.len() < 2 || members.iter().any(|m| m.t != first.t) {
        return None;
    }
    let mut out = Vec::with_capacity(first.t.len());
    let mut sample = Vec::with_capacity(members.len());
    for (k, &t) in first.t.iter().enumerate() {
        sample.clear();
        sample.extend(members.iter().map(|m| m.p[k]));
        let Ok(Some(s)) = describe(&sample) else {
            continue;
        };
        let Some(ci) = s.ci95 else {
            continue;
        };
        out.push((t, s.mean, ci.lo.max(0.0), ci.hi));
    }
    Some(out)
}

fn vertical_markers(mass_changes: &[(f64, f64)]) -> Vec<VerticalMarker> {
    mass_changes
        .iter()
        .take(3)
        .map(|&(at, factor)| VerticalMarker {
            x: at,
            label: format!("mass × {factor} at {at} s"),
        })
        .collect()
}

/// The ranges holding the reference and the ok runs (`points` of each),
/// when some run is not ok and some is: the diverged ones are cut at
/// their edge. None otherwise (every point is in range anyway).
fn ok_frame<'a>(
    all_ok: bool,
    points: impl Iterator<Item = (&'a [f64], &'a [f64])>,
) -> Option<((f64, f64), (f64, f64))> {
    if all_ok {
        return None;
    }
    let mut b: Option<((f64, f64), (f64, f64))> = None;
    for (xs, ys) in points {
        for (&x, &y) in xs.iter().zip(ys) {
            if x.is_finite() && y.is_finite() {
                let ((x0, x1), (y0, y1)) = b.unwrap_or(((x, x), (y, y)));
                b = Some(((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))));
            }
        }
    }
    b
}

/// What the path and error plots show, for their headings and legends:
/// "one run per variant (replicate 0)" and the like.
fn shown(t: &Trajectories) -> String {
    let per = if t.variants { "variant" } else { "cell" };
    let which = if t.replicates {
        "replicate 0"
    } else {
        "its first run"
    };
    format!("one run per {per} ({which})")
}

/// The plots of the report (none without trajectories): the paths against
/// the reference and the position error over time of one run per variant
/// ([`Trajectories::runs`]), and with replicates the mean position error of
/// each drawn run's cell with the 95 % CI of the mean over its replicates
/// (cut at 0); each with its file name and heading. With a run that is not
/// ok among them, the paths and errors are drawn at the scale of the
/// reference and the ok runs, and a cross marks where a diverged run
/// leaves the frame. Each with its file name, heading and a caption
/// saying what is drawn.
pub(super) fn plots(name: &str, trajectories: &Trajectories) -> Vec<TrajectoryPlot> {
    let runs = &trajectories.runs;
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let shown = shown(trajectories);
    let all_ok = runs.iter().all(|r| r.ok);
    let mut series = vec![Series {
        is_reference: true,
        ..Series::line("reference", zip_points(&first.x_ref, &first.y_ref))
    }];
    series.extend(
        runs.iter()
            .map(|t| Series::line(t.label.clone(), zip_points(&t.x, &t.y))),
    );
    let path_frame = ok_frame(
        all_ok,
        std::iter::once((first.x_ref.as_slice(), first.y_ref.as_slice())).chain(
            runs.iter()
                .filter(|r| r.ok)
                .map(|r| (r.x.as_slice(), r.y.as_slice())),
        ),
    );
    let paths = LinePlot {
        title: format!("{name}: paths of the centre of mass"),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series,
        equal_aspect: true,
        frame: path_frame.filter(|_| runs.iter().any(|r| r.ok)),
        exit_label: Some(EXIT_LABEL.into()),
        legend_notes: vec![shown.clone()],
        ..LinePlot::default()
    };
    let markers = vertical_markers(&trajectories.mass_changes);
    // Errors: the time axis of every run, the error range of the ok ones.
    let error_frame = ok_frame(
        all_ok,
        runs.iter()
            .filter(|r| r.ok)
            .map(|r| (r.t.as_slice(), r.p.as_slice())),
    )
    .map(|(_, (_, y1))| {
        let t1 = runs
            .iter()
            .flat_map(|r| r.t.last())
            .fold(0.0_f64, |a, &b| a.max(b));
        let t0 = runs
            .iter()
            .flat_map(|r| r.t.first())
            .fold(t1, |a, &b| a.min(b));
        ((t0, t1), (0.0, y1))
    });
    let errors = LinePlot {
        title: format!("{name}: position error"),
        x_label: "t [s]".into(),
        y_label: "position error [m]".into(),
        series: runs
            .iter()
            .map(|t| Series::line(t.label.clone(), zip_points(&t.t, &t.p)))
            .collect(),
        vertical_markers: markers.clone(),
        frame: error_frame,
        exit_label: Some(EXIT_LABEL.into()),
        legend_notes: vec![shown.clone()],
        ..LinePlot::default()
    };
    let caption = format!("{}: {}.", upper_first(&shown), drawn_names(runs));
    let mut out = vec![
        TrajectoryPlot {
            plot: paths,
            file: "paths.svg",
            heading: "Paths".into(),
            caption: caption.clone(),
        },
        TrajectoryPlot {
            plot: errors,
            file: "position_error.svg",
            heading: "Position error over time".into(),
            caption,
        },
    ];
    let bands: Vec<Series> = trajectories
        .groups
        .iter()
        .filter_map(|(group, members)| {
            let band = replicate_band(members)?;
            let band = decimate_band(&band);
            Some(Series {
                band: band
                    .iter()
                    .map(|&(x, _, low, high)| ErrorBar { x, low, high })
                    .collect(),
                ..Series::line(
                    format!("{group} (n = {})", members.len()),
                    band.iter().map(|&(t, m, _, _)| (t, m)).collect(),
                )
            })
        })
        .collect();
    if !bands.is_empty() {
        let caption = format!(
            "Per drawn cell, the mean position error over its ok replicates at each recorded time; the band is the 95 % confidence interval of that mean (x̄ ± t_{{0.975, n−1}}·s/√n over the n replicates), cut at 0 (a position error is never negative): {}.",
            trajectories
                .groups
                .iter()
                .map(|(g, m)| format!("{} (n = {})", markdown_text(g), m.len()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        out.push(TrajectoryPlot {
            plot: LinePlot {
                title: format!("{name}: position error over the replicates"),
                x_label: "t [s]".into(),
                y_label: "position error [m]".into(),
                series: bands,
                vertical_markers: markers,
                legend_notes: vec![
                    "line: mean of the n ok replicates".into(),
                    "band: 95 % CI of the mean over the n replicates (Student t), cut at 0".into(),
                ],
                ..LinePlot::default()
            },
            file: "position_error_replicates.svg",
            heading: "Position error over time, mean and 95 % CI of the mean over the replicates"
                .into(),
            caption,
        });
    }
    out
}

/// A plot of the trajectories as the report lists it.
pub(super) struct TrajectoryPlot {
    /// The plot.
    pub(super) plot: LinePlot,
    /// Its file name.
    pub(super) file: &'static str,
    /// The heading above it.
    pub(super) heading: String,
    /// The line under it: what is drawn.
    pub(super) caption: String,
}

fn upper_first(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// The labels of the drawn runs (markdown text), joined by commas.
fn drawn_names(runs: &[RunTrajectory]) -> String {
    runs.iter()
        .map(|r| markdown_text(&r.label))
        .collect::<Vec<_>>()
        .join(", ")
}

fn decimate_band(band: &[BandPoint]) -> Vec<BandPoint> {
    if band.len() <= MAX_POINTS {
        return band.to_vec();
    }
    let stride = band.len().div_ceil(MAX_POINTS - 1);
    let mut out: Vec<_> = band.iter().step_by(stride).copied().collect();
    if out.last() != band.last() {
        out.extend(band.last());
    }
    out
}

/// What the report says about its trajectories: how many are drawn, which
/// are missing or were skipped and why, or that none were recorded.
pub(super) fn plot_note(t: &Trajectories) -> Option<String> {
    let mut lines = Vec::new();
    if t.recorded > t.runs.len() && !t.runs.is_empty() {
        let plural = if t.variants { "variants" } else { "cells" };
        let of = if t.shown_of > t.runs.len() {
            format!(" (the first {} of {} {plural})", t.runs.len(), t.shown_of)
        } else {
            String::new()
        };
        lines.push(format!(
            "The path and error plots show {}{of}: {} of the {} runs with a recorded trajectory.",
            shown(t),
            t.runs.len(),
            t.recorded
        ));
    }
    if t.missing > 0 {
        lines.push(format!(
            "The trajectories of {} run{} are missing from `trajectories/` (deleted or moved){}; `neurointerface run` on the experiment writes them again (it reruns the runs whose part file is missing).",
            t.missing,
            if t.missing == 1 { "" } else { "s" },
            if t.recorded == 0 { ", so there are no plots" } else { "" }
        ));
    } else if t.recorded == 0 && t.skipped.is_empty() {
        if t.asked {
            lines.push("The experiment records trajectories, but `trajectories/` holds none of its runs, so there are no plots; `neurointerface run` on the experiment writes them.".into());
        } else {
            lines.push("No trajectories were recorded (`record: {trajectories: true}` in the experiment), so there are no plots.".into());
        }
    }
    for s in &t.skipped {
        lines.push(format!("- {s}."));
    }
    (!lines.is_empty()).then(|| lines.join("\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(p: &[f64]) -> RunTrajectory {
        RunTrajectory {
            label: "a".into(),
            ok: true,
            t: (0..p.len()).map(|k| k as f64 * 0.1).collect(),
            x: vec![0.0; p.len()],
            y: vec![0.0; p.len()],
            x_ref: vec![0.0; p.len()],
            y_ref: vec![0.0; p.len()],
            p: p.to_vec(),
        }
    }

    #[test]
    fn the_band_is_the_95_percent_ci_of_the_mean_cut_at_zero() {
        // n = 3, t_{0.975, 2} = 4.302652729749464 (printed tables: 4.303).
        // Step 0: 1, 2, 3 → mean 2, s = 1, half width 4.30265/√3 = 2.48414:
        // [−0.484, 4.484], cut to [0, 4.484].
        // Step 1: 0, 0, 6 → mean 2, s = √12, half width 4.30265·√12/√3 =
        // 8.60531: [0, 10.60531].
        // Step 2: 10, 11, 12 → mean 11, s = 1: [8.51586, 13.48414], not cut.
        let t = 4.302652729749464_f64;
        let band = replicate_band(&[
            member(&[1.0, 0.0, 10.0]),
            member(&[2.0, 0.0, 11.0]),
            member(&[3.0, 6.0, 12.0]),
        ])
        .unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let half = t / 3f64.sqrt();
        assert_eq!((band[0].0, band[0].1, band[0].2), (0.0, 2.0, 0.0));
        assert!(close(band[0].3, 2.0 + half), "{band:?}");
        assert_eq!((band[1].1, band[1].2), (2.0, 0.0));
        assert!(close(band[1].3, 2.0 + 2.0 * t), "{band:?}");
        assert_eq!(band[2].1, 11.0);
        assert!(close(band[2].2, 11.0 - half) && close(band[2].3, 11.0 + half));
        assert!((band[2].2 - 8.515_862_29).abs() < 1e-8, "{band:?}");
        // One replicate, or different time grids: no band.
        assert!(replicate_band(&[member(&[1.0])]).is_none());
        assert!(replicate_band(&[member(&[1.0]), member(&[1.0, 2.0])]).is_none());
    }

    fn summary(axes: &[(&str, &str)]) -> RunSummary {
        RunSummary {
            run_id: "r".into(),
            axes: axes
                .iter()
                .map(|(n, v)| ((*n).into(), v.to_string()))
                .collect(),
            status: "ok".into(),
            error: None,
            diverged_at: None,
            metrics: [None; crate::metrics::Metrics::NAMES.len()],
        }
    }

    #[test]
    fn one_run_per_variant_is_drawn_replicate_0_first() {
        let replicate_axes = vec![REPLICATE.to_string()];
        // Run order: every replicate of nn+pd first, then of nn+pd+fuzzy;
        // nn+pd+fuzzy's replicate 0 has no sound part file (not in `sound`).
        let runs: Vec<RunSummary> = [
            ("nn+pd", "0"),
            ("nn+pd", "1"),
            ("fz", "0"),
            ("fz", "1"),
            ("fz", "2"),
        ]
        .iter()
        .map(|(v, r)| summary(&[("variant", v), ("replicate", r)]))
        .collect();
        let (picked, keys) = pick_runs(&runs, &[0, 1, 3, 4], &replicate_axes);
        assert_eq!((picked, keys), (vec![0, 3], 2));
        // Replicate 0 of a variant later in run order still wins.
        let (picked, _) = pick_runs(&runs, &[1, 0, 2], &replicate_axes);
        assert_eq!(picked, vec![0, 2]);
        assert_eq!(drawn_label(&runs[3], &replicate_axes), "fz (replicate 1)");
        assert_eq!(drawn_label(&runs[0], &replicate_axes), "nn+pd");
        // More variants than colours: the first 8 in run order.
        let many: Vec<RunSummary> = (0..10)
            .map(|k| summary(&[("variant", &format!("v{k}"))]))
            .collect();
        let all: Vec<usize> = (0..10).collect();
        let (picked, keys) = pick_runs(&many, &all, &replicate_axes);
        assert_eq!((picked.len(), keys), (MAX_PLOTTED_RUNS, 10));
        // Without a variant axis: one run per cell.
        let cells: Vec<RunSummary> = [("1", "0"), ("1", "1"), ("2", "0"), ("2", "1")]
            .iter()
            .map(|(f, r)| summary(&[("disturbance.mass_change.factor", f), ("replicate", r)]))
            .collect();
        assert_eq!(
            pick_runs(&cells, &[0, 1, 2, 3], &replicate_axes).0,
            vec![0, 2]
        );
    }

    #[test]
    fn the_frame_holds_the_reference_and_the_ok_runs_only_when_one_is_not_ok() {
        let (xs, ys) = ([0.0, 2.0], [-1.0, 1.0]);
        let f = ok_frame(false, [(&xs[..], &ys[..])].into_iter());
        assert_eq!(f, Some(((0.0, 2.0), (-1.0, 1.0))));
        assert_eq!(ok_frame(true, [(&xs[..], &ys[..])].into_iter()), None);
    }

    #[test]
    fn the_marker_label_names_the_factor_and_the_time() {
        let m = vertical_markers(&[(20.0, 2.0), (10.0, 1.5)]);
        assert_eq!(m[0].label, "mass × 2 at 20 s");
        assert_eq!((m[1].x, m[1].label.as_str()), (10.0, "mass × 1.5 at 10 s"));
    }
}
