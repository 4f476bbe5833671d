//! The trajectory part of a report: reading the recorded per-step series
//! (`trajectories/<run_id>.parquet`), verified against the checksum in the
//! run's record (`runs/<run_id>.json`: runs that record trajectories run
//! one by one, so their records are never in a lane batch's pack) before
//! it is used, and the plots drawn from them: the paths against the
//! reference, the position error over time (with a marker at the mass
//! change), and with replicates the mean position error over the replicates
//! of each group with a ±1 std band.

use std::path::Path;

use super::{ExperimentResults, RunSummary};
use crate::output::parquet::read_parquet;
use crate::output::plot::{ErrorBar, LinePlot, Series, VerticalMarker, decimate};
use crate::results::{Distrust, RecordError, RunRecord, Store, trajectory_name};
use crate::stats::describe;

/// At most this many runs (or replicate groups) are drawn in one plot (one
/// palette colour each).
const MAX_PLOTTED_RUNS: usize = 8;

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
    /// The runs drawn one by one: the first [`MAX_PLOTTED_RUNS`] with a
    /// sound part file.
    runs: Vec<RunTrajectory>,
    /// With replicates: the ok runs of the first [`MAX_PLOTTED_RUNS`]
    /// groups that have a sound part file, by group.
    groups: Vec<(String, Vec<RunTrajectory>)>,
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
            .filter(|(n, _)| !replicate_axes.contains(n))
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

/// Read the trajectories of `results` from `results_dir`, each part file
/// checked against the SHA-256 in its run's verified record first; a part
/// that fails (no record, a record that fails its own checksum, a
/// mismatching or unreadable file) is skipped with one line saying why.
pub(super) fn read_trajectories(results_dir: &Path, results: &ExperimentResults) -> Trajectories {
    let has_replicates = results
        .runs
        .first()
        .is_some_and(|r| r.axes.iter().any(|(n, _)| n == REPLICATE));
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
        recorded: 0,
        missing: 0,
        asked,
        skipped: Vec::new(),
        mass_changes: Vec::new(),
    };
    for run in &results.runs {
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
        out.recorded += 1;
        let group = group_label(run, &replicate_axes);
        let group_index = out.groups.iter().position(|(g, _)| *g == group);
        let wanted_alone = out.runs.len() < MAX_PLOTTED_RUNS;
        let wanted_in_group = has_replicates
            && run.status == "ok"
            && (group_index.is_some() || out.groups.len() < MAX_PLOTTED_RUNS);
        if !wanted_alone && !wanted_in_group {
            continue;
        }
        let read = |path: &Path| {
            read_trajectory(path, run)
                .map_err(|e| format!("`{name}` skipped: cannot read it ({e})"))
        };
        let trajectory = match read(&path) {
            Ok(t) => t,
            Err(line) => {
                out.recorded -= 1;
                out.skipped.push(line);
                continue;
            }
        };
        if let Some(change) = &record.config.disturbance.mass_change
            && !out.mass_changes.contains(&(change.at, change.factor))
        {
            out.mass_changes.push((change.at, change.factor));
        }
        if wanted_in_group {
            match group_index {
                Some(k) => out.groups[k].1.push(trajectory.clone()),
                None => out.groups.push((group, vec![trajectory.clone()])),
            }
        }
        if wanted_alone {
            out.runs.push(trajectory);
        }
    }
    out
}

/// The mean and the standard deviation (n − 1) of the position error over
/// the replicates of a group at each recorded time, when at least two
/// replicates share one time grid: (t, mean, std) per step.
fn replicate_band(members: &[RunTrajectory]) -> Option<Vec<(f64, f64, f64)>> {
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
        out.push((t, s.mean, s.std.unwrap_or(0.0)));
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

/// The plots of the report (none without trajectories): the paths against
/// the reference, the position error over time, and with replicates the
/// mean position error per group with a ±1 std band; each with its file
/// name and heading. With a run that is not ok among them, the paths and
/// errors are drawn at the scale of the reference and the ok runs, and a
/// cross marks where a diverged run leaves the frame.
pub(super) fn plots(
    name: &str,
    trajectories: &Trajectories,
) -> Vec<(LinePlot, &'static str, &'static str)> {
    let runs = &trajectories.runs;
    let Some(first) = runs.first() else {
        return Vec::new();
    };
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
        ..LinePlot::default()
    };
    let mut out = vec![
        (paths, "paths.svg", "Paths"),
        (errors, "position_error.svg", "Position error over time"),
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
                    .map(|&(x, m, s)| ErrorBar {
                        x,
                        low: m - s,
                        high: m + s,
                    })
                    .collect(),
                ..Series::line(
                    format!("{group} (n = {})", members.len()),
                    band.iter().map(|&(t, m, _)| (t, m)).collect(),
                )
            })
        })
        .collect();
    if !bands.is_empty() {
        out.push((
            LinePlot {
                title: format!("{name}: position error over the replicates"),
                x_label: "t [s]".into(),
                y_label: "position error [m]".into(),
                series: bands,
                vertical_markers: markers,
                legend_notes: vec!["line: mean of the ok replicates; band: ±1 std".into()],
                ..LinePlot::default()
            },
            "position_error_replicates.svg",
            "Position error over time, mean ± 1 std over the replicates",
        ));
    }
    out
}

fn decimate_band(band: &[(f64, f64, f64)]) -> Vec<(f64, f64, f64)> {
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
    if t.recorded > MAX_PLOTTED_RUNS {
        lines.push(format!(
            "The plots show the first {MAX_PLOTTED_RUNS} of {} runs with a recorded trajectory.",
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
    fn the_band_is_the_mean_and_sample_std_per_step() {
        // Step 0: 1, 2, 3 → mean 2, std 1. Step 1: 0, 0, 6 → mean 2,
        // std √((4 + 4 + 16)/2) = √12.
        let band = replicate_band(&[
            member(&[1.0, 0.0]),
            member(&[2.0, 0.0]),
            member(&[3.0, 6.0]),
        ])
        .unwrap();
        assert_eq!(band[0], (0.0, 2.0, 1.0));
        assert_eq!(band[1].1, 2.0);
        assert!((band[1].2 - 12.0_f64.sqrt()).abs() < 1e-15);
        // One replicate, or different time grids: no band.
        assert!(replicate_band(&[member(&[1.0])]).is_none());
        assert!(replicate_band(&[member(&[1.0]), member(&[1.0, 2.0])]).is_none());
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
